//! How a system's sprites are drawn ([`DrawPath`]), and the screen-space
//! parts the compute paths share: the scene's depth copied into a buffer
//! they depth-test against (`SceneDepth`), the copy soft quads read
//! (`SoftDepth`), the render pass their
//! resolves composite in (`overlay_pass`), the per-view buffers of their
//! group 1 (`ViewBuffers`) and their compute stages (`Stage`).

use crate::codegen::CompiledPass;
use crate::codegen::CompiledSystem;
use crate::codegen::desc::{Dispatch, PassRole, Resource};
use crate::runtime::pipelines::ComputePipeline;
use crate::runtime::{Gpu, RunningSystem};

use super::RenderError;

/// How sprites are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DrawPath {
    /// Instanced camera-facing quads through the rasteriser (every blend).
    Quads,
    /// Compute splat for sprites up to 8 px of radius, quads for larger
    /// ones (additive systems, and alpha ones with `order: Weighted`).
    Splat,
    /// The tile compositor for ordered `blend: Alpha` (render/tiles.rs):
    /// sprites up to 8 px of radius binned into tiles in draw order and
    /// composited front to back per tile (in the [`super::TileForm`] of
    /// `DrawPaths::tile_form`); a frame with a larger visible sprite is
    /// drawn by the quads.
    Tiles,
    /// `Splat` where the system has it (additive, or alpha with `order:
    /// Weighted`), `Tiles` for other untextured alpha sprites, else
    /// `Quads`.
    #[default]
    Auto,
}

impl DrawPath {
    /// The path used for `system`: `Auto` resolved; `Splat` or `Tiles` on
    /// a system without those passes is an error ([`RenderError::Path`]).
    /// Pure.
    pub fn resolve(self, system: &CompiledSystem) -> Result<DrawPath, RenderError> {
        let splat = system.pass_with_role(PassRole::Splat).is_some();
        let tiles = system.pass_with_role(PassRole::TileBin).is_some();
        match self {
            DrawPath::Auto if splat => Ok(DrawPath::Splat),
            DrawPath::Auto if tiles => Ok(DrawPath::Tiles),
            DrawPath::Auto => Ok(DrawPath::Quads),
            DrawPath::Splat if !splat => Err(RenderError::Path(format!(
                "system `{}` cannot be splatted: only additive sprites and `blend: Alpha` with \
                 `order: Weighted` are (order matters for sorted alpha blending)",
                system.name()
            ))),
            DrawPath::Tiles if !tiles => Err(RenderError::Path(format!(
                "system `{}` has no tile compositor: only untextured `blend: Alpha` sprites \
                 without `order: Weighted` do",
                system.name()
            ))),
            p => Ok(p),
        }
    }

    /// Its name on the command line and in the benchmark tables.
    pub fn name(self) -> &'static str {
        match self {
            DrawPath::Quads => "quads",
            DrawPath::Splat => "splat",
            DrawPath::Tiles => "tiles",
            DrawPath::Auto => "auto",
        }
    }
}

/// Where a frame is cut into separately submitted parts, for the
/// benchmarks' per-pass table: each cut hands the encoder of the part that
/// ends there (named) to a callback, which may submit it, wait for it and
/// replace it with a fresh one. Without a callback ([`Cuts::none`]) a frame
/// is recorded as usual (the tiles' compute passes in one pass).
pub(crate) struct Cuts<'a>(Option<&'a mut CutFn<'a>>);

/// What a cut calls: the part's name and the encoder that holds it.
pub(crate) type CutFn<'a> = dyn FnMut(&'static str, &mut wgpu::CommandEncoder) + 'a;

impl<'a> Cuts<'a> {
    /// No cuts.
    pub(crate) fn none() -> Cuts<'static> {
        Cuts(None)
    }

    /// Cuts that call `f` at the end of each part.
    #[cfg(feature = "bench")]
    pub(crate) fn with(f: &'a mut CutFn<'a>) -> Cuts<'a> {
        Cuts(Some(f))
    }

    /// Whether the frame is cut (passes are then ended at each cut).
    pub(crate) fn active(&self) -> bool {
        self.0.is_some()
    }

    /// The part `name` ends here.
    pub(crate) fn cut(&mut self, name: &'static str, enc: &mut wgpu::CommandEncoder) {
        if let Some(f) = &mut self.0 {
            f(name, enc);
        }
    }
}

/// The scene's depth (what was drawn into the depth attachment before the
/// sprites: the colliders, or an app's own meshes) as rows of `f32` in a
/// storage buffer, copied each frame: what the compute paths depth-test
/// against. Without anything drawn before the sprites there is no copy,
/// and the buffer is a stub the paths are told not to read.
pub(crate) struct SceneDepth {
    /// Rows of `row` bytes (padded as a texture-to-buffer copy needs).
    pub(crate) buffer: wgpu::Buffer,
    /// Bytes per row.
    pub(crate) row: u32,
    /// The attachment copied, when anything is drawn into it first.
    source: Option<wgpu::Texture>,
    size: (u32, u32),
}

impl SceneDepth {
    /// The buffer for a `size` target; `source` the depth attachment when
    /// something is drawn into it before the sprites. Allocates the
    /// buffer (16 bytes without a source).
    pub(crate) fn new(gpu: &Gpu, size: (u32, u32), source: Option<&wgpu::Texture>) -> SceneDepth {
        let row = (size.0 * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let bytes = match source {
            Some(_) => row as u64 * size.1 as u64,
            None => 16,
        };
        let buffer = gpu.device().create_buffer(&wgpu::BufferDescriptor {
            label: Some("scene depth"),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        SceneDepth {
            buffer,
            row,
            source: source.cloned(),
            size,
        }
    }

    /// Whether the paths test against it (something is drawn first).
    pub(crate) fn tested(&self) -> bool {
        self.source.is_some()
    }

    /// Floats per row, what the paths index rows by.
    pub(crate) fn stride(&self) -> u32 {
        self.row / 4
    }

    /// Records the copy of the attachment into the buffer (nothing without
    /// a source).
    pub(crate) fn copy(&self, enc: &mut wgpu::CommandEncoder) {
        let Some(texture) = &self.source else {
            return;
        };
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::DepthOnly,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.row),
                    rows_per_image: Some(self.size.1),
                },
            },
            wgpu::Extent3d {
                width: self.size.0,
                height: self.size.1,
                depth_or_array_layers: 1,
            },
        );
    }
}

/// The scene's depth behind soft sprites drawn as quads: a texture of the
/// depth attachment's format and size that the sprites read while the
/// attachment itself stays bound for their depth test (a pass cannot read
/// its own attachment). Copied after the scene's pass each frame when
/// something is drawn into the attachment first; cleared to the far plane
/// once otherwise, so nothing fades.
pub(crate) struct SoftDepth {
    texture: wgpu::Texture,
    pub(crate) view: wgpu::TextureView,
    source: Option<wgpu::Texture>,
}

impl SoftDepth {
    /// The copy for a `size` target of `depth`; `source` the attachment
    /// when something is drawn into it before the sprites. Allocates the
    /// texture; without a source, clears it to the far plane (submitted
    /// now).
    pub(crate) fn new(
        gpu: &Gpu,
        size: (u32, u32),
        depth: crate::runtime::pipelines::DepthTarget,
        source: Option<&wgpu::Texture>,
    ) -> SoftDepth {
        let texture = gpu.device().create_texture(&wgpu::TextureDescriptor {
            label: Some("soft depth"),
            size: wgpu::Extent3d {
                width: size.0,
                height: size.1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: depth.format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_DST
                | wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        if source.is_none() {
            let mut enc = gpu.device().create_command_encoder(&Default::default());
            enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("soft depth clear"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(if depth.reversed { 0.0 } else { 1.0 }),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            gpu.queue().submit([enc.finish()]);
        }
        SoftDepth {
            texture,
            view,
            source: source.cloned(),
        }
    }

    /// Records the copy of the attachment (nothing without a source).
    pub(crate) fn copy(&self, enc: &mut wgpu::CommandEncoder) {
        if let Some(source) = &self.source {
            enc.copy_texture_to_texture(
                source.as_image_copy(),
                self.texture.as_image_copy(),
                self.texture.size(),
            );
        }
    }
}

/// A frame's first render pass: `color` cleared to `background` (linear)
/// and `depth` to the far plane (1.0), both kept.
pub(crate) fn cleared_pass<'e>(
    enc: &'e mut wgpu::CommandEncoder,
    label: &str,
    color: &wgpu::TextureView,
    [r, g, b]: [f32; 3],
    depth: &wgpu::TextureView,
) -> wgpu::RenderPass<'e> {
    enc.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: color,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color {
                    r: r as f64,
                    g: g as f64,
                    b: b as f64,
                    a: 1.0,
                }),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// A render pass over what the frame drew (colour and depth loaded and
/// kept), where a compute path's resolve adds its picture.
pub(crate) fn overlay_pass<'e>(
    enc: &'e mut wgpu::CommandEncoder,
    label: &str,
    color: &wgpu::TextureView,
    depth: Option<&wgpu::TextureView>,
) -> wgpu::RenderPass<'e> {
    enc.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: color,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Load,
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: depth.map(|view| wgpu::RenderPassDepthStencilAttachment {
            view,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Load,
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// A compute path's own buffers by the registry role each plays (its
/// per-view group 1 and what it adds to group 0, such as the splat's
/// accumulation).
#[derive(Default)]
pub(crate) struct ViewBuffers(Vec<(Resource, wgpu::Buffer)>);

impl ViewBuffers {
    /// Adds `buffer` as `role` (buffers are handles: a clone is the same
    /// buffer).
    pub(crate) fn with(mut self, role: Resource, buffer: &wgpu::Buffer) -> Self {
        self.0.push((role, buffer.clone()));
        self
    }

    /// The buffer that plays `role`.
    pub(crate) fn get(&self, role: Resource) -> Option<&wgpu::Buffer> {
        self.0.iter().find(|(r, _)| *r == role).map(|(_, b)| b)
    }

    /// What plays `role` in a bind group.
    pub(crate) fn binding(&self, role: Resource) -> Option<wgpu::BindingResource<'_>> {
        self.get(role).map(|b| b.as_entire_binding())
    }
}

/// What sizes a compute path's dispatches this draw.
#[derive(Clone, Copy, Debug)]
pub(crate) struct DrawSize {
    /// Slots the draw covers (the system's draw range).
    pub(crate) slots: u32,
    /// Draw positions (`RunningSystem::draw_instances()`).
    pub(crate) positions: u32,
    /// The tile grid (tiles across and down) and its runs of draw
    /// positions (the tile compositor).
    pub(crate) tiles: (u32, u32),
    pub(crate) runs: u32,
}

/// One compute stage of a draw path: its pipeline (from the compiled pass)
/// and its group 1 over the path's buffers, made once.
pub(crate) struct Stage {
    pub(crate) pipeline: ComputePipeline,
    view_group: Option<wgpu::BindGroup>,
}

impl Stage {
    /// The stage of `pass`, its group 1 over `view`. Creates the pipeline
    /// and the group; submits nothing.
    pub(crate) fn new(
        gpu: &Gpu,
        pass: &CompiledPass,
        view: &ViewBuffers,
    ) -> Result<Stage, RenderError> {
        let pipeline = ComputePipeline::new(gpu, pass).map_err(RenderError::runtime)?;
        let view_group = pipeline
            .group(gpu, 1, |r| view.binding(r))
            .map_err(RenderError::runtime)?;
        Ok(Stage {
            pipeline,
            view_group,
        })
    }

    /// Group 0 over the system's buffers (the state its last step wrote)
    /// and the path's own; `None` when the stage binds no group 0.
    pub(crate) fn system_group(
        &self,
        gpu: &Gpu,
        sys: &RunningSystem,
        view: &ViewBuffers,
    ) -> Result<Option<wgpu::BindGroup>, RenderError> {
        self.pipeline
            .group(gpu, 0, |r| sys.binding(r).or_else(|| view.binding(r)))
            .map_err(RenderError::runtime)
    }

    /// Records the stage with `group0` into `pass`, as many workgroups as
    /// its description's dispatch asks for at `size`.
    pub(crate) fn record(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        group0: Option<&wgpu::BindGroup>,
        size: DrawSize,
    ) -> Result<(), RenderError> {
        let wg = self.pipeline.workgroup;
        let per = |n: u32| {
            let groups = n.div_ceil(wg);
            let x = groups.clamp(1, 65535);
            (x, groups.div_ceil(x).max(1))
        };
        let (x, y) = match self.pipeline.desc.dispatch() {
            Some(Dispatch::DrawRange) => per(size.slots),
            Some(Dispatch::DrawPositions) => per(size.positions),
            Some(Dispatch::TileRuns) => per(size.runs),
            Some(Dispatch::PerTile) => per(size.tiles.0 * size.tiles.1),
            Some(Dispatch::TileGrid) => size.tiles,
            Some(Dispatch::Single) => (1, 1),
            other => {
                return Err(RenderError::Gpu(format!(
                    "internal error: draw stage `{}` has dispatch {other:?}",
                    self.pipeline.desc.name
                )));
            }
        };
        pass.set_pipeline(&self.pipeline.pipeline);
        if let Some(g) = group0 {
            pass.set_bind_group(0, g, &[]);
        }
        if let Some(g) = &self.view_group {
            pass.set_bind_group(1, g, &[]);
        }
        pass.dispatch_workgroups(x, y, 1);
        Ok(())
    }
}
