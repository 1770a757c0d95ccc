//! The compute splat draw path, wgpu side: small additive sprites are
//! accumulated by the `Splat` pass into a `u32` buffer (fixed point at
//! `codegen::wgsl::splat_scale_for` units per 1.0, so no sum can wrap) and
//! added to the target by the `SplatResolve` pass; sprites too large to
//! splat are drawn as quads by the `RenderLarge` pass in the frame's render
//! pass. All three shaders come
//! from codegen (naga-validated, `ShaderSource::Naga`).
//!
//! Order in a frame: clear and solids (a render pass); a copy of the solids'
//! depth into a storage buffer (when there are solids); the splat
//! (compute), which depth-tests against that buffer and lists the sprites
//! too large to splat; then a second render pass: the large quads (drawn
//! indirect over that list) and the resolve (a full-screen triangle,
//! additive blend), which also clears the buffer.

use std::borrow::Cow;

use crate::codegen::desc::{PassDesc, PassKind, PassRole, Resource};
use crate::codegen::{Compiled, CompiledPass, wgsl};
use crate::runtime::pipelines::{self, RenderPipeline};
use crate::runtime::{Gpu, Simulation};

use super::RenderError;

/// How sprites are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DrawPath {
    /// Instanced camera-facing quads through the rasteriser (every blend).
    Quads,
    /// Compute splat for sprites up to 8 px of radius, quads for larger
    /// ones (additive effects, and alpha ones with `order: Weighted`).
    Splat,
    /// The tile compositor for ordered `blend: Alpha` (render/tiles.rs):
    /// sprites up to 8 px of radius binned into 16x16 tiles in draw order
    /// and composited front to back per tile; a frame with a larger
    /// visible sprite is drawn by the quads.
    Tiles,
    /// `Splat` where the effect has it (additive, or alpha with `order:
    /// Weighted`), `Tiles` for other untextured alpha sprites, else
    /// `Quads`.
    #[default]
    Auto,
}

impl DrawPath {
    /// The path used for `compiled`: `Auto` resolved; `Splat` or `Tiles`
    /// on an effect without those passes is an error
    /// ([`RenderError::Gpu`]). Pure.
    pub fn resolve(self, compiled: &Compiled) -> Result<DrawPath, RenderError> {
        let splat = find(compiled, PassRole::Splat).is_some();
        let tiles = find(compiled, PassRole::TileBin).is_some();
        match self {
            DrawPath::Auto if splat => Ok(DrawPath::Splat),
            DrawPath::Auto if tiles => Ok(DrawPath::Tiles),
            DrawPath::Auto => Ok(DrawPath::Quads),
            DrawPath::Splat if !splat => Err(RenderError::Gpu(format!(
                "effect `{}` cannot be splatted: only additive sprites and `blend: Alpha` with \
                 `order: Weighted` are (order matters for sorted alpha blending)",
                compiled.desc.effect
            ))),
            DrawPath::Tiles if !tiles => Err(RenderError::Gpu(format!(
                "effect `{}` has no tile compositor: only untextured `blend: Alpha` sprites \
                 without `order: Weighted` do",
                compiled.desc.effect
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

fn find(compiled: &Compiled, role: PassRole) -> Option<&CompiledPass> {
    compiled.passes.iter().find(|p| p.desc.role == role)
}

fn gpu_err(e: impl std::fmt::Display) -> RenderError {
    RenderError::Gpu(e.to_string())
}

use crate::structs::SplatTarget as SplatTargetUniform;

pub(crate) struct SplatPath {
    compute: wgpu::ComputePipeline,
    compute_desc: PassDesc,
    compute_layout0: wgpu::BindGroupLayout,
    compute_group1: wgpu::BindGroup,
    workgroup: u32,
    resolve: RenderPipeline,
    resolve_groups: Vec<wgpu::BindGroup>,
    /// The quads for large sprites, and their group 1.
    large: RenderPipeline,
    large_group1: wgpu::BindGroup,
    large_desc: PassDesc,
    accum: wgpu::Buffer,
    large_draw: wgpu::Buffer,
    /// The scene's depth as `f32` rows of `depth_row` bytes, copied from
    /// the depth attachment each frame; `None`: nothing is drawn before the
    /// sprites (no solids), so no copy and no test.
    depth_copy: Option<(wgpu::Texture, wgpu::Buffer, u32)>,
    size: (u32, u32),
    /// The `SplatTarget` uniform (its `weight_depth` is written per draw).
    target: wgpu::Buffer,
    /// `order: Weighted`: the depth weight needs the camera each draw.
    weighted: bool,
}

impl SplatPath {
    /// Pipelines and buffers for a `width` x `height` target whose depth
    /// (the solids') is `depth`, drawing with `camera`. `solids`: whether
    /// anything is drawn into the depth before the sprites (else the splat
    /// skips the depth test).
    pub(crate) fn new(
        gpu: &Gpu,
        compiled: &Compiled,
        (width, height): (u32, u32),
        color: wgpu::TextureFormat,
        depth: (wgpu::TextureFormat, &wgpu::Texture),
        solids: bool,
        camera: &wgpu::Buffer,
    ) -> Result<SplatPath, RenderError> {
        let device = &gpu.device();
        let missing = |what: &str| {
            RenderError::Gpu(format!(
                "internal error: effect `{}` has no `{what}` pass",
                compiled.desc.effect
            ))
        };
        let splat = find(compiled, PassRole::Splat).ok_or_else(|| missing("splat"))?;
        let resolve = find(compiled, PassRole::SplatResolve).ok_or_else(|| missing("resolve"))?;
        let large = find(compiled, PassRole::RenderLarge).ok_or_else(|| missing("render_large"))?;
        let PassKind::Compute {
            entry_point,
            workgroup_size,
            ..
        } = &splat.desc.kind
        else {
            return Err(missing("compute splat"));
        };

        let accum = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("splat accumulation"),
            size: (width as u64 * height as u64 * wgsl::splat_channels(&compiled.ir) as u64 * 4)
                .max(16),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        // Rows padded as a texture-to-buffer copy needs them.
        let depth_row = (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let depth_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("splat scene depth"),
            size: if solids {
                depth_row as u64 * height as u64
            } else {
                16
            },
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let target = SplatTargetUniform {
            width,
            height,
            scale: wgsl::splat_scale_for(
                compiled.desc.capacity,
                wgsl::splat_sample_bound(&compiled.ir),
            ),
            max_radius: wgsl::SPLAT_MAX_RADIUS_PX,
            depth_stride: depth_row / 4,
            depth_test: solids as u32,
            // Set per draw from the camera (`order: Weighted` only).
            weight_depth: 1.0,
            pad1: 0,
        };
        let large_list = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("splat large list"),
            size: (compiled.desc.capacity.max(1) as u64) * 4,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let large_draw = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("splat large draw"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::INDIRECT
                | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        use wgpu::util::DeviceExt as _;
        let target = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("splat target"),
            contents: bytemuck::bytes_of(&target),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });

        // The compute splat.
        let layouts = pipelines::bind_group_layouts(gpu, &splat.desc);
        let refs: Vec<Option<&wgpu::BindGroupLayout>> = layouts.iter().map(Some).collect();
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("splat"),
            bind_group_layouts: &refs,
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("splat"),
            source: wgpu::ShaderSource::Naga(Cow::Owned(splat.validated.module.clone())),
        });
        let compute = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("splat"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some(entry_point),
            compilation_options: Default::default(),
            cache: None,
        });
        let view_group = |desc: &PassDesc, layout: &wgpu::BindGroupLayout, group: u32| {
            let entries = desc
                .group(group)
                .map(|b| {
                    let resource = match b.resource {
                        Resource::Camera => camera.as_entire_binding(),
                        Resource::SplatTarget => target.as_entire_binding(),
                        Resource::SplatAccum => accum.as_entire_binding(),
                        Resource::SceneDepth => depth_buffer.as_entire_binding(),
                        Resource::LargeList | Resource::LargeListRead => {
                            large_list.as_entire_binding()
                        }
                        Resource::LargeDraw => large_draw.as_entire_binding(),
                        other => {
                            return Err(RenderError::Gpu(format!(
                                "internal error: pass `{}` binds {other:?} in a per-view group",
                                desc.name
                            )));
                        }
                    };
                    Ok(wgpu::BindGroupEntry {
                        binding: b.binding,
                        resource,
                    })
                })
                .collect::<Result<Vec<_>, RenderError>>()?;
            Ok::<_, RenderError>(device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(&desc.name),
                layout,
                entries: &entries,
            }))
        };
        let (Some(compute_layout0), Some(layout1)) = (layouts.first(), layouts.get(1)) else {
            return Err(missing("splat with two groups"));
        };
        let compute_group1 = view_group(&splat.desc, layout1, 1)?;

        // The resolve: groups 0 (the buffer) and 1 (the target's size).
        let resolve_pipeline =
            pipelines::render_pipeline(gpu, resolve, color, Some(depth.0)).map_err(gpu_err)?;
        let resolve_groups = resolve_pipeline
            .layouts
            .iter()
            .enumerate()
            .map(|(g, l)| view_group(&resolve.desc, l, g as u32))
            .collect::<Result<Vec<_>, _>>()?;

        // The large quads.
        let large_pipeline =
            pipelines::render_pipeline(gpu, large, color, Some(depth.0)).map_err(gpu_err)?;
        let large_layout1 = large_pipeline
            .layouts
            .get(1)
            .ok_or_else(|| missing("render_large with a camera"))?;
        let large_group1 = view_group(&large.desc, large_layout1, 1)?;

        Ok(SplatPath {
            compute,
            compute_desc: splat.desc.clone(),
            compute_layout0: compute_layout0.clone(),
            compute_group1,
            workgroup: workgroup_size[0].max(1),
            resolve: resolve_pipeline,
            resolve_groups,
            large: large_pipeline,
            large_group1,
            large_desc: large.desc.clone(),
            accum,
            large_draw,
            depth_copy: solids.then(|| (depth.1.clone(), depth_buffer, depth_row)),
            size: (width, height),
            target,
            weighted: wgsl::splat_weighted(&compiled.ir),
        })
    }

    /// `order: Weighted`: the view depth where a sample's weight reaches
    /// its least, for the next draw (twice the camera's distance to its
    /// target, so the scene it looks at spans the weights). Writes 4 bytes
    /// through the queue.
    /// Does nothing for an additive effect.
    pub(crate) fn set_weight_depth(&self, gpu: &Gpu, camera: &super::Camera) {
        if !self.weighted {
            return;
        }
        let depth = (2.0 * camera.eye.distance(camera.target)).max(1e-3);
        let offset = std::mem::offset_of!(SplatTargetUniform, weight_depth) as u64;
        gpu.queue()
            .write_buffer(&self.target, offset, bytemuck::bytes_of(&depth));
    }

    /// Group 0 of a pass that reads the simulation (globals, params, the
    /// state buffer the last step wrote) and the accumulation buffer.
    fn sim_group(
        &self,
        gpu: &Gpu,
        sim: &Simulation,
        desc: &PassDesc,
        layout: &wgpu::BindGroupLayout,
    ) -> Result<wgpu::BindGroup, RenderError> {
        let (globals, params) = sim.uniform_buffers();
        let entries = desc
            .group(0)
            .map(|b| {
                let buffer = match b.resource {
                    Resource::Globals => Some(globals),
                    Resource::Params => params,
                    Resource::StateCurrent => Some(sim.state_buffer()),
                    Resource::SplatAccum => Some(&self.accum),
                    _ => None,
                }
                .ok_or_else(|| {
                    RenderError::Gpu(format!(
                        "internal error: pass `{}` binds {:?}, which the renderer lacks",
                        desc.name, b.resource
                    ))
                })?;
                Ok(wgpu::BindGroupEntry {
                    binding: b.binding,
                    resource: buffer.as_entire_binding(),
                })
            })
            .collect::<Result<Vec<_>, RenderError>>()?;
        Ok(gpu.device().create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(&desc.name),
            layout,
            entries: &entries,
        }))
    }

    /// Group 0 of the large quads.
    fn large_group0(&self, gpu: &Gpu, sim: &Simulation) -> Result<wgpu::BindGroup, RenderError> {
        let layout = self.large.layouts.first().ok_or_else(|| {
            RenderError::Gpu("internal error: the large quads bind no group 0".into())
        })?;
        self.sim_group(gpu, sim, &self.large_desc, layout)
    }

    /// Records the splat over `instances` slots, then the large quads and
    /// the resolve into `color` (after the render pass of the solids, whose
    /// depth is `depth`).
    pub(crate) fn encode(
        &self,
        gpu: &Gpu,
        sim: &Simulation,
        enc: &mut wgpu::CommandEncoder,
        instances: u32,
        (color, depth): (&wgpu::TextureView, &wgpu::TextureView),
    ) -> Result<(), RenderError> {
        // No large sprites yet: 6 vertices per instance, 0 instances.
        gpu.queue()
            .write_buffer(&self.large_draw, 0, bytemuck::cast_slice(&[6u32, 0, 0, 0]));
        let large = self.large_group0(gpu, sim)?;
        if let (Some((texture, buffer, row)), true) = (&self.depth_copy, instances > 0) {
            copy_scene_depth(enc, texture, buffer, *row, self.size);
        }
        if instances > 0 {
            let group0 = self.sim_group(gpu, sim, &self.compute_desc, &self.compute_layout0)?;
            let groups = instances.div_ceil(self.workgroup);
            let x = groups.min(65535);
            let y = groups.div_ceil(x);
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("splat"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.compute);
            pass.set_bind_group(0, &group0, &[]);
            pass.set_bind_group(1, &self.compute_group1, &[]);
            pass.dispatch_workgroups(x, y, 1);
        }
        let mut pass = overlay_pass(enc, "splat resolve", color, depth);
        if instances > 0 {
            pass.set_pipeline(&self.large.pipeline);
            pass.set_bind_group(0, &large, &[]);
            pass.set_bind_group(1, &self.large_group1, &[]);
            pass.draw_indirect(&self.large_draw, 0);
        }
        pass.set_pipeline(&self.resolve.pipeline);
        for (g, group) in self.resolve_groups.iter().enumerate() {
            pass.set_bind_group(g as u32, group, &[]);
        }
        pass.draw(0..3, 0..1);
        Ok(())
    }
}

/// Copies the solids' depth (the depth attachment) into the storage buffer
/// the compute passes depth-test against: `row` bytes a row, `size` pixels.
pub(super) fn copy_scene_depth(
    enc: &mut wgpu::CommandEncoder,
    texture: &wgpu::Texture,
    buffer: &wgpu::Buffer,
    row: u32,
    size: (u32, u32),
) {
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::DepthOnly,
        },
        wgpu::TexelCopyBufferInfo {
            buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(size.1),
            },
        },
        wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        },
    );
}

/// A render pass over what the frame drew (colour and depth loaded and
/// kept), where a compute path's resolve adds its picture.
pub(super) fn overlay_pass<'e>(
    enc: &'e mut wgpu::CommandEncoder,
    label: &str,
    color: &wgpu::TextureView,
    depth: &wgpu::TextureView,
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
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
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
