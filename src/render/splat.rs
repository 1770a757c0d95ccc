//! The compute splat draw path, wgpu side: small additive sprites are
//! accumulated by the `Splat` pass into a `u32` buffer (fixed point at the
//! description's [`SplatDesc::scale`] units per 1.0, so no sum can wrap)
//! and added to the target by the `SplatResolve` pass; sprites too large
//! to splat are drawn as quads by the `RenderLarge` pass. All three
//! shaders come from codegen (naga-validated), their pipelines and groups
//! from the runtime's toolkit.
//!
//! Order in a frame: clear and solids (a render pass); a copy of the
//! solids' depth into a storage buffer (when there are solids); the splat
//! (compute), which depth-tests against that buffer and lists the sprites
//! too large to splat; then a second render pass: the large quads (drawn
//! indirect over that list) and the resolve (a full-screen triangle,
//! additive blend), which also clears the buffer.

use crate::codegen::CompiledSystem;
use crate::codegen::desc::{PassRole, Resource, SplatDesc};
use crate::runtime::pipelines::{self, DepthTarget, RenderPipeline};
use crate::runtime::{Gpu, RunningSystem};
use crate::structs::{DrawArgs, SplatTarget};

use super::RenderError;
use super::draw_path::{DrawSize, SceneDepth, Stage, ViewBuffers, overlay_pass};

pub(crate) struct SplatPath {
    splat: Stage,
    resolve: RenderPipeline,
    resolve_groups: Vec<wgpu::BindGroup>,
    /// The quads for large sprites, and their group 1.
    large: RenderPipeline,
    large_group1: wgpu::BindGroup,
    view: ViewBuffers,
    depth: SceneDepth,
    desc: SplatDesc,
}

impl SplatPath {
    /// Pipelines and buffers for a target of `size` whose depth (what is
    /// drawn before the sprites, `None`: nothing) is `depth`, drawing with
    /// `camera` (and `soft`, the scene depth's copy soft large quads
    /// read). Allocates the accumulation buffer (`channels` `u32`s a
    /// pixel), the scene depth's copy, a list of the capacity's slots and
    /// the uniforms; creates three pipelines and their groups.
    pub(crate) fn new(
        gpu: &Gpu,
        system: &CompiledSystem,
        size: (u32, u32),
        color: wgpu::TextureFormat,
        depth: (DepthTarget, Option<&wgpu::Texture>),
        camera: &wgpu::Buffer,
        soft: Option<&wgpu::TextureView>,
    ) -> Result<SplatPath, RenderError> {
        let missing = |what: &str| {
            RenderError::Gpu(format!(
                "internal error: system `{}` has no `{what}` pass",
                system.name()
            ))
        };
        let desc = system.desc.draw.splat.ok_or_else(|| missing("splat"))?;
        let pass = |role| system.pass_with_role(role);
        let splat = pass(PassRole::Splat).ok_or_else(|| missing("splat"))?;
        let resolve = pass(PassRole::SplatResolve).ok_or_else(|| missing("resolve"))?;
        let large = pass(PassRole::RenderLarge).ok_or_else(|| missing("render_large"))?;

        let device = gpu.device();
        let buffer = |label: &str, size: u64, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage,
                mapped_at_creation: false,
            })
        };
        use wgpu::BufferUsages as U;
        let pixels = size.0 as u64 * size.1 as u64;
        let accum = buffer(
            "splat accumulation",
            pixels * desc.channels as u64 * 4,
            U::STORAGE | U::COPY_DST,
        );
        let scene = SceneDepth::new(gpu, size, depth.1);
        let target = SplatTarget {
            width: size.0,
            height: size.1,
            scale: desc.scale,
            max_radius: desc.max_radius_px,
            depth_stride: scene.stride(),
            depth_test: match (scene.tested(), depth.0.reversed) {
                (false, _) => 0,
                (true, false) => 1,
                (true, true) => 2,
            },
            // Set per draw from the camera (`order: Weighted` only).
            weight_depth: 1.0,
            pad1: 0,
        };
        let large_list = buffer(
            "splat large list",
            system.desc.capacity.max(1) as u64 * 4,
            U::STORAGE,
        );
        let large_draw = buffer(
            "splat large draw",
            std::mem::size_of::<DrawArgs>() as u64,
            U::STORAGE | U::INDIRECT | U::COPY_DST,
        );
        let target_buffer = buffer(
            "splat target",
            std::mem::size_of::<SplatTarget>() as u64,
            U::UNIFORM | U::COPY_DST,
        );
        gpu.queue()
            .write_buffer(&target_buffer, 0, bytemuck::bytes_of(&target));
        let view = ViewBuffers::default()
            .with(Resource::Camera, camera)
            .with(Resource::SplatTarget, &target_buffer)
            .with(Resource::SplatAccum, &accum)
            .with(Resource::SceneDepth, &scene.buffer)
            .with(Resource::LargeList, &large_list)
            .with(Resource::LargeListRead, &large_list)
            .with(Resource::LargeDraw, &large_draw);

        let splat = Stage::new(gpu, splat, &view)?;
        let resolve_pipeline = pipelines::render_pipeline(gpu, resolve, color, Some(depth.0))
            .map_err(RenderError::runtime)?;
        let resolve_groups = resolve_pipeline
            .groups(gpu, |r| view.binding(r))
            .map_err(RenderError::runtime)?;
        let large_pipeline = pipelines::render_pipeline(gpu, large, color, Some(depth.0))
            .map_err(RenderError::runtime)?;
        let large_group1 = large_pipeline
            .group(gpu, 1, |r| match r {
                // Soft large quads fade against the scene's depth's copy.
                Resource::SoftDepth => soft.map(wgpu::BindingResource::TextureView),
                r => view.binding(r),
            })
            .map_err(RenderError::runtime)?
            .ok_or_else(|| missing("render_large with a camera"))?;

        Ok(SplatPath {
            splat,
            resolve: resolve_pipeline,
            resolve_groups,
            large: large_pipeline,
            large_group1,
            view,
            depth: scene,
            desc,
        })
    }

    /// `order: Weighted`: the view depth where a sample's weight reaches
    /// its least, for the next draw (the renderers give twice the camera's
    /// distance to what it looks at, so the scene spans the weights).
    /// Writes 4 bytes through the queue. Does nothing for an additive
    /// system.
    pub(crate) fn set_weight_depth(&self, gpu: &Gpu, depth: f32) {
        let (true, Some(target)) = (self.desc.weighted, self.view.get(Resource::SplatTarget))
        else {
            return;
        };
        let depth = depth.max(1e-3);
        let offset = std::mem::offset_of!(SplatTarget, weight_depth) as u64;
        gpu.queue()
            .write_buffer(target, offset, bytemuck::bytes_of(&depth));
    }

    /// Records the splat over the system's draw range, then the large
    /// quads and the resolve into `color` (after the render pass of what
    /// is drawn before the sprites, whose depth is `depth`). Writes the
    /// large quads' draw arguments through the queue.
    pub(crate) fn encode(
        &self,
        gpu: &Gpu,
        sys: &RunningSystem,
        enc: &mut wgpu::CommandEncoder,
        (color, depth): (&wgpu::TextureView, &wgpu::TextureView),
    ) -> Result<(), RenderError> {
        let slots = sys.draw_range();
        // No large sprites yet: a quad per instance, none counted.
        let no_large = DrawArgs {
            vertex_count: self.large.state.vertices_per_instance,
            instance_count: 0,
            first_vertex: 0,
            first_instance: 0,
        };
        if let Some(draw) = self.view.get(Resource::LargeDraw) {
            gpu.queue()
                .write_buffer(draw, 0, bytemuck::bytes_of(&no_large));
        }
        let large_group0 = self
            .large
            .group(gpu, 0, |r| sys.binding(r).or_else(|| self.view.binding(r)))
            .map_err(RenderError::runtime)?;
        if slots > 0 {
            self.depth.copy(enc);
            let group0 = self.splat.system_group(gpu, sys, &self.view)?;
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("splat"),
                timestamp_writes: None,
            });
            let size = DrawSize {
                slots,
                positions: slots,
                tiles: (0, 0),
                runs: 0,
            };
            self.splat.record(&mut pass, group0.as_ref(), size)?;
        }
        let mut pass = overlay_pass(enc, "splat resolve", color, Some(depth));
        if let (true, Some(group0), Some(draw)) =
            (slots > 0, &large_group0, self.view.get(Resource::LargeDraw))
        {
            pass.set_pipeline(&self.large.pipeline);
            pass.set_bind_group(0, group0, &[]);
            pass.set_bind_group(1, &self.large_group1, &[]);
            pass.draw_indirect(draw, 0);
        }
        pass.set_pipeline(&self.resolve.pipeline);
        for (g, group) in self.resolve_groups.iter().enumerate() {
            pass.set_bind_group(g as u32, group, &[]);
        }
        pass.draw(0..3, 0..1);
        Ok(())
    }
}
