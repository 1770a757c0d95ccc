//! Drawing an effect into an app's own frame, by every draw path.
//!
//! The app owns the window, the surface, the camera, the colour target
//! (any format) and the depth buffer. snowdrift records the sprites of the
//! systems drawn by quads into the app's render pass, after the app's own
//! meshes and depth-tested against them, then, after that pass, the
//! systems drawn by a compute path (the splat, the tiles) into the app's
//! encoder, composited onto the app's colour and tested against its
//! depth:
//!
//! ```no_run
//! # fn frame(gpu: &snowdrift::runtime::Gpu, compiled: &snowdrift::Compiled,
//! #          sim: &mut snowdrift::runtime::Simulation, encoder: &mut wgpu::CommandEncoder,
//! #          depth_texture: &wgpu::Texture,
//! #          color: &wgpu::TextureView, depth: &wgpu::TextureView,
//! #          view: glam::Mat4, proj: glam::Mat4, eye: glam::Vec3)
//! #          -> Result<(), snowdrift::render::RenderError> {
//! use snowdrift::render::{AppTarget, CameraMatrices, EffectRenderer, EmbedOptions};
//! // Once, for the app's target (and again after a resize: `resize`):
//! let target = AppTarget {
//!     size: (1280, 720),
//!     color: wgpu::TextureFormat::Rgba16Float,
//!     depth: Some(depth_texture), // Depth32Float, RENDER_ATTACHMENT | COPY_SRC
//!     reversed_depth: false,      // cleared to 1, nearer is smaller
//! };
//! let mut effect = EffectRenderer::new(gpu, compiled, target, &EmbedOptions::default())?;
//! // Each frame: step, draw inside the app's pass, composite after it.
//! sim.step(compiled.time_step).map_err(snowdrift::render::RenderError::runtime)?;
//! let camera = CameraMatrices { view, proj, eye };
//! {
//!     let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
//!         label: Some("app"),
//!         color_attachments: &[Some(wgpu::RenderPassColorAttachment {
//!             view: color, depth_slice: None, resolve_target: None,
//!             ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
//!         })],
//!         depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
//!             view: depth,
//!             depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
//!             stencil_ops: None,
//!         }),
//!         timestamp_writes: None, occlusion_query_set: None, multiview_mask: None,
//!     });
//!     // ... the app's own meshes, writing depth ...
//!     effect.draw(&mut pass, sim, &camera)?;
//! }
//! effect.composite(encoder, sim, &camera, color, depth)?;
//! // ... the app's tone map, bloom, UI ...
//! # Ok(()) }
//! ```
//!
//! The pipelines are the effect's compiled passes built by the runtime for
//! the app's formats, the same as `snowdrift run` and `view` draw with:
//! the quads' depth state is the one codegen described (blended sprites
//! test depth and do not write it, opaque ones write it); the splat and
//! the tiles copy the app's depth into a buffer they test against, so that
//! texture must be `Depth32Float` with `COPY_SRC`. The camera is the
//! app's: `proj` maps to wgpu's clip space (depth 0..1, as
//! `glam::camera::rh::proj::directx::perspective` does); the sprites face
//! the camera, their plane taken from `view`.
//!
//! The sprites write linear colour, as the offscreen renderer writes its
//! HDR target: the tone map and the effect's `bloom:` ([`super::post`])
//! are the app's to apply.
//!
//! `draw` and `composite` write the camera, the globals and the paths'
//! uniforms through the queue, so they take effect at the app's next
//! `queue.submit`, the one that carries the frame: draw one effect with
//! one camera per submit (a second camera needs a second
//! `EffectRenderer`).

use glam::{Mat4, Vec3};

use super::RenderError;
use super::camera::{Camera, CameraUniform};
use super::draw_path::{Cuts, DrawPath, overlay_pass};
use super::frame::{DrawTarget, FrameGroups, SystemDraws};
use super::gpu::DrawPaths;
use super::solids::Solids;
use crate::codegen::Compiled;
use crate::runtime::pipelines::DepthTarget;
use crate::runtime::{Gpu, Simulation};

/// The app's camera, as matrices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraMatrices {
    /// World to view (a rigid transform: rotation and translation).
    pub view: Mat4,
    /// View to wgpu clip space (depth 0..1).
    pub proj: Mat4,
    /// The eye in world space.
    pub eye: Vec3,
}

impl CameraMatrices {
    /// The matrices of one of snowdrift's own cameras (pure).
    pub fn of(camera: &Camera) -> CameraMatrices {
        CameraMatrices {
            view: camera.view(),
            proj: camera.proj(),
            eye: camera.eye,
        }
    }

    /// The uniform the sprite shader reads: `proj * view`, and the sprite
    /// plane (camera right and up in world space) from `view`'s rows
    /// (pure).
    pub fn uniform(&self) -> CameraUniform {
        let right = self.view.row(0).truncate().normalize_or(Vec3::X);
        let up = self.view.row(1).truncate().normalize_or(Vec3::Y);
        let view_proj = self.proj * self.view;
        CameraUniform {
            view_proj: view_proj.to_cols_array_2d(),
            right: right.extend(0.0).to_array(),
            up: up.extend(0.0).to_array(),
            depth: crate::scene::depth_row(view_proj),
        }
    }
}

/// The app's target an effect is drawn into.
#[derive(Clone, Copy, Debug)]
pub struct AppTarget<'a> {
    /// Width and height in pixels of the colour and depth attachments.
    pub size: (u32, u32),
    /// The colour attachment's format (any renderable one; an HDR format
    /// such as `Rgba16Float` keeps additive light past 1.0 for the app's
    /// tone map and bloom).
    pub color: wgpu::TextureFormat,
    /// The depth attachment the app draws its meshes into, `None` without
    /// one. The compute paths depth-test against it by copying it each
    /// frame: it must be `Depth32Float` with `COPY_SRC` among its usages
    /// when any system is drawn by the splat or the tiles.
    pub depth: Option<&'a wgpu::Texture>,
    /// The depth's convention: `true` when nearer is larger (reverse-Z:
    /// cleared to 0, tested `GreaterEqual`, as Bevy draws), `false` when
    /// nearer is smaller (cleared to 1).
    pub reversed_depth: bool,
}

/// How an effect is drawn into an app's frame.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct EmbedOptions {
    /// The path of each system ([`DrawPath::Auto`] by default: the splat
    /// for additive systems, the tiles for sorted alpha, quads otherwise;
    /// quads for every system when the target has no depth).
    pub paths: DrawPaths,
    /// Also draw the effect's colliders as solids (as `snowdrift run
    /// --png` does), in the app's pass before the sprites.
    pub colliders: bool,
}

/// One effect, ready to be drawn into an app's frame by every draw path
/// `snowdrift run` has. A frame is two calls, in this order:
///
/// 1. [`EffectRenderer::draw`] inside the app's render pass, after the
///    app's own meshes: the systems drawn by quads (and the colliders,
///    when asked for);
/// 2. [`EffectRenderer::composite`] after that pass ends, into the same
///    encoder: the systems drawn by the compute splat or the tile
///    compositor, which read the pass's depth and composite onto its
///    colour.
///
/// An effect with several systems draws each that renders, in file
/// order, each by its own path.
pub struct EffectRenderer {
    gpu: Gpu,
    compiled: Compiled,
    options: EmbedOptions,
    camera: wgpu::Buffer,
    draws: SystemDraws,
    solids: Option<Solids>,
}

// Kept by an engine per camera in its resources: natively `Send + Sync`.
#[cfg(not(target_arch = "wasm32"))]
const _: fn() = || {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<EffectRenderer>();
};

impl EffectRenderer {
    /// The pipelines for the app's `target`, each system drawn as
    /// `options` says. Fails when no system has a `render`, when a path
    /// asked for a system cannot draw it ([`RenderError::Path`], naming
    /// the system), or when a compute path is drawn over a depth texture
    /// it cannot copy (naming what to change). `gpu` is the app's device
    /// ([`Gpu::from_device`]) or one snowdrift opened; the simulations
    /// drawn must live on the same device. Allocates each system's sprite
    /// pipeline and groups (decoding and uploading a sprite texture), the
    /// compute paths' pipelines and buffers for `target.size`, the camera
    /// uniform and, with `colliders`, the solids' meshes; submits nothing,
    /// never waits.
    pub fn new(
        gpu: &Gpu,
        compiled: &Compiled,
        target: AppTarget<'_>,
        options: &EmbedOptions,
    ) -> Result<EffectRenderer, RenderError> {
        let camera = gpu.device().create_buffer(&wgpu::BufferDescriptor {
            label: Some("embedded effect camera"),
            size: std::mem::size_of::<CameraUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let (draws, solids) = Self::build(gpu, compiled, target, options, &camera)?;
        gpu.check().map_err(RenderError::runtime)?;
        Ok(EffectRenderer {
            gpu: gpu.clone(),
            compiled: compiled.clone(),
            options: options.clone(),
            camera,
            draws,
            solids,
        })
    }

    /// The same effect for a new target (a resized window, other formats):
    /// the pipelines and the compute paths' buffers made again.
    pub fn resize(&mut self, target: AppTarget<'_>) -> Result<(), RenderError> {
        let (draws, solids) = Self::build(
            &self.gpu,
            &self.compiled,
            target,
            &self.options,
            &self.camera,
        )?;
        self.draws = draws;
        self.solids = solids;
        Ok(())
    }

    fn build(
        gpu: &Gpu,
        compiled: &Compiled,
        target: AppTarget<'_>,
        options: &EmbedOptions,
        camera: &wgpu::Buffer,
    ) -> Result<(SystemDraws, Option<Solids>), RenderError> {
        let (w, h) = target.size;
        if w == 0 || h == 0 {
            return Err(RenderError::Size(format!(
                "the app's target is {w}x{h}: width and height must be at least 1 pixel"
            )));
        }
        let depth = target.depth;
        if let Some(d) = depth
            && (d.width(), d.height()) != (w, h)
        {
            return Err(RenderError::Size(format!(
                "the app's depth texture is {}x{} but its target is {w}x{h}: give both the same size",
                d.width(),
                d.height()
            )));
        }
        let frame = DrawTarget {
            size: (w, h),
            color: target.color,
            depth: depth.map(|d| DepthTarget {
                format: d.format(),
                reversed: target.reversed_depth,
            }),
            drawn_first: depth,
        };
        let draws = SystemDraws::new(gpu, compiled, &options.paths, frame, camera)?;
        if let Some(d) = depth
            && draws.composites()
            && (d.format() != wgpu::TextureFormat::Depth32Float
                || !d.usage().contains(wgpu::TextureUsages::COPY_SRC))
        {
            return Err(RenderError::Path(format!(
                "the splat, the tiles and soft sprites read the app's depth by copying it: \
                 create it as Depth32Float with COPY_SRC usage (it is {:?} with {:?}), or draw \
                 every system by quads (EmbedOptions::paths = DrawPath::Quads) and remove \
                 `soft` from the effect",
                d.format(),
                d.usage()
            )));
        }
        let solids = match (options.colliders, depth) {
            (false, _) => None,
            (true, Some(d)) => {
                let depth = DepthTarget {
                    format: d.format(),
                    reversed: target.reversed_depth,
                };
                Solids::new(gpu, compiled, camera, target.color, depth)?
            }
            (true, None) => {
                return Err(RenderError::Path(
                    "colliders are drawn as depth-tested solids: give the target a depth texture"
                        .into(),
                ));
            }
        };
        Ok((draws, solids))
    }

    /// How each system that renders is drawn, by name, in file order.
    pub fn paths(&self) -> Vec<(&str, DrawPath)> {
        self.draws.paths()
    }

    /// Whether the sprites write depth (only opaque ones do).
    pub fn writes_depth(&self) -> bool {
        self.draws.writes_depth()
    }

    /// Records the colliders (when asked for) and the systems drawn by
    /// quads into the app's `pass`, seen by `camera`. Sets the pass's
    /// pipeline and bind groups 0 and 1: the app sets its own again for
    /// draws after this one. Writes the camera, the effect's globals and
    /// the colliders' placements through the queue (applied at the app's
    /// next submit: one camera per submit), re-uploads the colliders'
    /// meshes after a rebake, and creates a bind group per system; submits
    /// nothing, never waits.
    pub fn draw(
        &mut self,
        pass: &mut wgpu::RenderPass<'_>,
        sim: &Simulation,
        camera: &CameraMatrices,
    ) -> Result<(), RenderError> {
        let groups = self.prepare(sim, camera)?;
        self.draw_in(pass, sim, &groups);
        Ok(())
    }

    /// [`Self::draw`] and [`Self::composite`] at once, for an app whose own
    /// pass has ended: a pass of its own over `color` and `depth` (both
    /// loaded and kept) for the quads and the colliders, then the compute
    /// paths. `depth` is the view of the target's depth texture (`None`
    /// for a target made without one). Each system's bind groups are made
    /// once for both. Submits nothing, never waits.
    pub fn draw_over(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        sim: &Simulation,
        camera: &CameraMatrices,
        color: &wgpu::TextureView,
        depth: Option<&wgpu::TextureView>,
    ) -> Result<(), RenderError> {
        let groups = self.prepare(sim, camera)?;
        {
            let mut pass = overlay_pass(encoder, "snowdrift effect", color, depth);
            self.draw_in(&mut pass, sim, &groups);
        }
        if !self.draws.composites() {
            return Ok(());
        }
        let depth = depth.ok_or_else(|| {
            RenderError::Path(
                "the splat and the tiles composite over the target's depth: pass its view".into(),
            )
        })?;
        self.draws.composite(
            &self.gpu,
            sim.systems(),
            encoder,
            &groups,
            (color, depth),
            camera.eye,
            &mut Cuts::none(),
        )
    }

    /// The camera and the effect's globals written, the systems' bind
    /// groups made.
    fn prepare(
        &self,
        sim: &Simulation,
        camera: &CameraMatrices,
    ) -> Result<FrameGroups, RenderError> {
        self.gpu
            .queue()
            .write_buffer(&self.camera, 0, bytemuck::bytes_of(&camera.uniform()));
        sim.prepare_draw().map_err(RenderError::runtime)?;
        self.draws.groups(sim.systems())
    }

    /// The colliders (when asked for) and the quads into `pass`.
    fn draw_in(&mut self, pass: &mut wgpu::RenderPass<'_>, sim: &Simulation, groups: &FrameGroups) {
        if let Some(s) = &mut self.solids {
            s.update(&self.gpu, sim.systems());
            s.draw(pass);
        }
        self.draws.draw_quads(pass, groups);
    }

    /// Records the systems drawn by the compute splat or the tiles into
    /// `encoder`, after the app's pass that [`Self::draw`] drew into has
    /// ended: they test the pass's `depth` and composite onto its `color`
    /// (the target's views). Nothing when every system is drawn by quads.
    /// Writes the paths' uniforms through the queue and creates their
    /// bind groups; submits nothing, never waits.
    pub fn composite(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        sim: &Simulation,
        camera: &CameraMatrices,
        color: &wgpu::TextureView,
        depth: &wgpu::TextureView,
    ) -> Result<(), RenderError> {
        if !self.draws.composites() {
            return Ok(());
        }
        let groups = self.draws.groups(sim.systems())?;
        self.draws.composite(
            &self.gpu,
            sim.systems(),
            encoder,
            &groups,
            (color, depth),
            camera.eye,
            &mut Cuts::none(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrices_give_the_cameras_own_uniform() {
        let c = Camera::look_at(Vec3::new(3.0, 2.0, 5.0), Vec3::new(0.0, 1.0, 0.0), 1.6);
        let a = CameraMatrices::of(&c).uniform();
        let b = c.uniform();
        let close = |x: &[f32], y: &[f32]| x.iter().zip(y).all(|(p, q)| (p - q).abs() < 1e-5);
        assert!(close(
            a.view_proj.as_flattened(),
            b.view_proj.as_flattened()
        ));
        assert!(close(&a.right, &b.right), "{:?} vs {:?}", a.right, b.right);
        assert!(close(&a.up, &b.up), "{:?} vs {:?}", a.up, b.up);
    }
}
