//! Drawing an effect into an app's own render pass.
//!
//! The app owns the window, the surface, the camera and the depth buffer;
//! snowdrift records its sprites into the app's `wgpu::RenderPass`, after
//! (or between) the app's own draws, depth-tested against what the app drew:
//!
//! ```no_run
//! # fn frame(gpu: &snowdrift::runtime::Gpu, compiled: &snowdrift::Compiled,
//! #          sim: &mut snowdrift::runtime::Simulation, encoder: &mut wgpu::CommandEncoder,
//! #          color: &wgpu::TextureView, depth: &wgpu::TextureView,
//! #          view: glam::Mat4, proj: glam::Mat4, eye: glam::Vec3)
//! #          -> Result<(), snowdrift::render::RenderError> {
//! use snowdrift::render::{CameraMatrices, EffectRenderer};
//! // Once, for the app's target formats:
//! let sprites = EffectRenderer::new(
//!     gpu,
//!     compiled,
//!     wgpu::TextureFormat::Bgra8Unorm,
//!     Some(wgpu::TextureFormat::Depth32Float),
//! )?;
//! // Each frame: step, then draw inside the app's pass.
//! sim.step(compiled.time_step).map_err(snowdrift::render::RenderError::runtime)?;
//! let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
//!     label: Some("app"),
//!     color_attachments: &[Some(wgpu::RenderPassColorAttachment {
//!         view: color, depth_slice: None, resolve_target: None,
//!         ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
//!     })],
//!     depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
//!         view: depth,
//!         depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
//!         stencil_ops: None,
//!     }),
//!     timestamp_writes: None, occlusion_query_set: None, multiview_mask: None,
//! });
//! // ... the app's own meshes, writing depth ...
//! sprites.draw(&mut pass, sim, &CameraMatrices { view, proj, eye })?;
//! # Ok(()) }
//! ```
//!
//! The pipeline is the effect's compiled `Render` pass built by the runtime
//! for the app's formats; its depth state is the one codegen described:
//! blended sprites (`Additive`, `Alpha`) test depth and do not write it,
//! opaque ones write it. The camera is the app's: `proj` maps to wgpu's
//! clip space (depth 0..1, as
//! `glam::camera::rh::proj::directx::perspective` does); the sprites
//! face the camera, their plane taken from `view`.
//!
//! The sprites write linear colour into the app's target, as the
//! offscreen renderer writes its HDR target: the tone map and the effect's
//! `bloom:` ([`super::post`]) are the app's to apply (an app that wants
//! additive light past 1.0 to glow passes an HDR format, such as
//! `Rgba16Float`, and tone-maps it its own way).
//!
//! `draw` writes the camera and the effect's globals through the queue, so
//! they take effect at the app's next `queue.submit`, the one that carries
//! the pass: draw one effect with one camera per submit (a second camera
//! needs a second `EffectRenderer`).

use glam::{Mat4, Vec3};

use super::RenderError;
use super::camera::{Camera, CameraUniform};
use crate::codegen::Compiled;
use crate::runtime::pipelines::RenderPipeline;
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
        CameraUniform {
            view_proj: (self.proj * self.view).to_cols_array_2d(),
            right: right.extend(0.0).to_array(),
            up: up.extend(0.0).to_array(),
        }
    }
}

/// One effect's sprites, ready to be recorded into an app's render pass
/// whose colour target has `color_format` and whose depth attachment, if
/// any, has `depth_format`. An effect with several systems draws each
/// system that renders, in file order.
pub struct EffectRenderer {
    gpu: Gpu,
    camera: wgpu::Buffer,
    /// Per system that renders: its index in the effect, its sprite
    /// pipeline and camera group.
    systems: Vec<(usize, RenderPipeline, wgpu::BindGroup)>,
}

impl EffectRenderer {
    /// The sprite pipelines for the app's formats. Fails when no system of
    /// the effect has a `render`. `gpu` is the app's device
    /// ([`Gpu::from_device`]) or one snowdrift opened; the simulations drawn
    /// must live on the same device. Allocates per system that renders a
    /// render pipeline (shader module and layouts) and the bind group of
    /// the camera uniform (one for all) and the sprite texture when it has
    /// one (decoded on the CPU, uploaded through the queue); submits
    /// nothing, never waits.
    pub fn new(
        gpu: &Gpu,
        compiled: &Compiled,
        color_format: wgpu::TextureFormat,
        depth_format: Option<wgpu::TextureFormat>,
    ) -> Result<EffectRenderer, RenderError> {
        let camera = gpu.device().create_buffer(&wgpu::BufferDescriptor {
            label: Some("embedded sprites camera"),
            size: std::mem::size_of::<CameraUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut systems = Vec::new();
        for (i, c) in compiled.systems.iter().enumerate() {
            let sprites =
                super::texture::sprite_pipeline(gpu, c, color_format, depth_format, &camera)?;
            if let Some((pipeline, group)) = sprites {
                systems.push((i, pipeline, group));
            }
        }
        if systems.is_empty() {
            return Err(RenderError::NoSprites);
        }
        gpu.check().map_err(RenderError::runtime)?;
        Ok(EffectRenderer {
            gpu: gpu.clone(),
            camera,
            systems,
        })
    }

    /// Whether the sprites write depth (only opaque ones do).
    pub fn writes_depth(&self) -> bool {
        self.systems.iter().any(|(_, p, _)| p.state.depth_write)
    }

    /// Records the simulation's current sprites into `pass` with the app's
    /// camera. Sets the pass's pipeline and bind groups 0 and 1: the app
    /// sets its own again for draws after this one. Writes the globals and
    /// the camera through the queue (applied at the app's next submit) and
    /// creates a bind group per system and call; submits nothing, never
    /// waits.
    pub fn draw(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        sim: &Simulation,
        camera: &CameraMatrices,
    ) -> Result<(), RenderError> {
        self.gpu
            .queue()
            .write_buffer(&self.camera, 0, bytemuck::bytes_of(&camera.uniform()));
        sim.prepare_draw().map_err(RenderError::runtime)?;
        for (i, sys) in sim.systems().iter().enumerate() {
            let Some((_, pipeline, camera_group)) = self.systems.iter().find(|(k, ..)| *k == i)
            else {
                continue;
            };
            let instances = sys.draw_instances();
            if instances == 0 {
                continue;
            }
            // Group 0 over the buffer the last step wrote; the pass keeps
            // it alive until it has run.
            let group = sys
                .render_bind_group(pipeline)
                .map_err(RenderError::runtime)?
                .ok_or(RenderError::NoSprites)?;
            pass.set_pipeline(&pipeline.pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.set_bind_group(1, camera_group, &[]);
            pass.draw(0..pipeline.state.vertices_per_instance, 0..instances);
        }
        Ok(())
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
