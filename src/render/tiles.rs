//! The tile compositor's draw path, wgpu side ([`super::DrawPath::Tiles`]):
//! the five compute passes of `codegen::wgsl::passes::tiles` (bin, scan,
//! offsets, emit, composite) over this renderer's buffers, the resolve
//! (a full-screen triangle, premultiplied "over"), and the fallback: the
//! effect's own sorted quads, drawn indirect with an instance count the
//! offsets pass leaves at every sprite when any visible sprite is too large
//! for the tiles, and sets to 0 otherwise. Every shader comes from codegen
//! (naga-validated, `ShaderSource::Naga`).
//!
//! Order in a frame: clear and solids (the frame's render pass); a copy of
//! the solids' depth into a storage buffer (when there are solids); the
//! histogram and the counts cleared; the five dispatches in one compute
//! pass; then a render pass: the resolve and the fallback quads.

use std::borrow::Cow;

use crate::codegen::desc::{PassDesc, PassKind, PassRole, Resource};
use crate::codegen::{Compiled, CompiledPass, wgsl};
use crate::runtime::pipelines::{self, RenderPipeline};
use crate::runtime::{Gpu, Simulation};
use crate::structs::{SplatTarget, TileGrid, TileState};

use super::RenderError;
use super::splat::{copy_scene_depth, overlay_pass};

/// The histogram's counters at most (tiles x runs): the runs per tile are
/// as many as fit, up to [`MAX_RUNS`].
const HIST_COUNTERS: u32 = 1 << 20;
/// Runs of draw positions at most (invocations of the bin and emit passes).
const MAX_RUNS: u32 = 1024;
/// The bin, scan and emit passes' workgroup size.
const WORKGROUP: u32 = 64;

/// What the last draw counted (read back for tests and benchmarks).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TileStats {
    /// Visible sprites too large to composite: when not 0, the frame's
    /// sprites were drawn by the quads.
    pub large: u32,
    /// (tile, sprite) pairs listed.
    pub pairs: u32,
    /// The longest tile list.
    pub longest: u32,
    /// Tiles across and down.
    pub tiles: (u32, u32),
}

impl TileStats {
    /// Whether the frame was drawn by the quads instead of the tiles.
    pub fn fell_back(&self) -> bool {
        self.large > 0
    }
}

struct Stage {
    pipeline: wgpu::ComputePipeline,
    desc: PassDesc,
    layouts: Vec<wgpu::BindGroupLayout>,
    /// Group 1 (this renderer's buffers), made once.
    view_group: Option<wgpu::BindGroup>,
}

pub(crate) struct TilesPath {
    stages: Vec<Stage>,
    resolve: RenderPipeline,
    resolve_groups: Vec<wgpu::BindGroup>,
    grid: wgpu::Buffer,
    state: wgpu::Buffer,
    draw: wgpu::Buffer,
    hist: wgpu::Buffer,
    stats_staging: wgpu::Buffer,
    depth_copy: Option<(wgpu::Texture, wgpu::Buffer, u32)>,
    size: (u32, u32),
    tiles: (u32, u32),
    runs: u32,
}

fn gpu_err(e: impl std::fmt::Display) -> RenderError {
    RenderError::Gpu(e.to_string())
}

fn find(compiled: &Compiled, role: PassRole) -> Option<&CompiledPass> {
    compiled.passes.iter().find(|p| p.desc.role == role)
}

impl TilesPath {
    /// Pipelines and buffers for a `width` x `height` target whose depth
    /// (the solids') is `depth`, drawing with `camera`; `solids`: whether
    /// anything is drawn into the depth before the sprites.
    ///
    /// Allocates: per draw position (the capacity rounded up to a power of
    /// two, the sort's largest size) 48 bytes of projected sprite; per slot
    /// of the capacity [`wgsl::tiles_max_per_sprite`] pair indices; per
    /// tile 8 bytes and a histogram row; 16 bytes per pixel of composited
    /// colour and 4 of copied depth.
    pub(crate) fn new(
        gpu: &Gpu,
        compiled: &Compiled,
        (width, height): (u32, u32),
        color: wgpu::TextureFormat,
        depth: (wgpu::TextureFormat, &wgpu::Texture),
        solids: bool,
        camera: &wgpu::Buffer,
    ) -> Result<TilesPath, RenderError> {
        let device = &gpu.device();
        let missing = |what: &str| {
            RenderError::Gpu(format!(
                "internal error: effect `{}` has no `{what}` pass",
                compiled.desc.effect
            ))
        };
        let tiles = (
            width.div_ceil(wgsl::TILE_PX),
            height.div_ceil(wgsl::TILE_PX),
        );
        let tile_count = tiles.0 * tiles.1;
        let runs = (HIST_COUNTERS / tile_count).clamp(1, MAX_RUNS);
        let positions = compiled.desc.capacity.max(1).next_power_of_two() as u64;
        let buffer = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage,
                mapped_at_creation: false,
            })
        };
        use wgpu::BufferUsages as U;
        let records = buffer("tile records", positions * 48, U::STORAGE);
        let pairs = buffer(
            "tile pairs",
            compiled.desc.capacity.max(1) as u64 * wgsl::tiles_max_per_sprite() as u64 * 4,
            U::STORAGE,
        );
        let hist = buffer(
            "tile histogram",
            tile_count as u64 * runs as u64 * 4,
            U::STORAGE | U::COPY_DST,
        );
        let lists = buffer("tile lists", tile_count as u64 * 8, U::STORAGE);
        let out = buffer("tile colour", width as u64 * height as u64 * 16, U::STORAGE);
        let state = buffer(
            "tile state",
            std::mem::size_of::<TileState>() as u64,
            U::STORAGE | U::COPY_DST | U::COPY_SRC,
        );
        let draw = buffer(
            "tile fallback draw",
            16,
            U::STORAGE | U::INDIRECT | U::COPY_DST,
        );
        let stats_staging = buffer(
            "tile stats readback",
            std::mem::size_of::<TileState>() as u64,
            U::MAP_READ | U::COPY_DST,
        );
        let grid = buffer(
            "tile grid",
            std::mem::size_of::<TileGrid>() as u64,
            U::UNIFORM | U::COPY_DST,
        );
        let depth_row = (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let depth_buffer = buffer(
            "tile scene depth",
            if solids {
                depth_row as u64 * height as u64
            } else {
                16
            },
            U::STORAGE | U::COPY_DST,
        );
        use wgpu::util::DeviceExt as _;
        let target = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("tile target"),
            contents: bytemuck::bytes_of(&SplatTarget {
                width,
                height,
                scale: 1.0,
                max_radius: wgsl::SPLAT_MAX_RADIUS_PX,
                depth_stride: depth_row / 4,
                depth_test: solids as u32,
                weight_depth: 1.0,
                pad1: 0,
            }),
            usage: U::UNIFORM,
        });

        let view_group = |desc: &PassDesc, layout: &wgpu::BindGroupLayout| {
            let entries = desc
                .group(1)
                .map(|b| {
                    let resource = match b.resource {
                        Resource::Camera => camera,
                        Resource::SplatTarget => &target,
                        Resource::SceneDepth => &depth_buffer,
                        Resource::TileGrid => &grid,
                        Resource::TileRecords => &records,
                        Resource::TileHist => &hist,
                        Resource::TileLists => &lists,
                        Resource::TilePairs => &pairs,
                        Resource::TileState => &state,
                        Resource::TileDraw => &draw,
                        Resource::TileOut => &out,
                        other => {
                            return Err(RenderError::Gpu(format!(
                                "internal error: pass `{}` binds {other:?} in a per-view group",
                                desc.name
                            )));
                        }
                    };
                    Ok(wgpu::BindGroupEntry {
                        binding: b.binding,
                        resource: resource.as_entire_binding(),
                    })
                })
                .collect::<Result<Vec<_>, RenderError>>()?;
            Ok::<_, RenderError>(device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(&desc.name),
                layout,
                entries: &entries,
            }))
        };

        let mut stages = Vec::new();
        for (role, name) in [
            (PassRole::TileBin, "tiles_bin"),
            (PassRole::TileScan, "tiles_scan"),
            (PassRole::TileOffsets, "tiles_offsets"),
            (PassRole::TileEmit, "tiles_emit"),
            (PassRole::TileComposite, "tiles_composite"),
        ] {
            let pass = find(compiled, role).ok_or_else(|| missing(name))?;
            let PassKind::Compute { entry_point, .. } = &pass.desc.kind else {
                return Err(missing(name));
            };
            let layouts = pipelines::bind_group_layouts(gpu, &pass.desc);
            let refs: Vec<Option<&wgpu::BindGroupLayout>> = layouts.iter().map(Some).collect();
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(name),
                bind_group_layouts: &refs,
                immediate_size: 0,
            });
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(name),
                source: wgpu::ShaderSource::Naga(Cow::Owned(pass.validated.module.clone())),
            });
            let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(name),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry_point),
                compilation_options: Default::default(),
                cache: None,
            });
            let view_group = match layouts.get(1) {
                Some(l) => Some(view_group(&pass.desc, l)?),
                None => None,
            };
            stages.push(Stage {
                pipeline,
                desc: pass.desc.clone(),
                layouts,
                view_group,
            });
        }

        let resolve = find(compiled, PassRole::TileResolve).ok_or_else(|| missing("resolve"))?;
        let resolve_pipeline =
            pipelines::render_pipeline(gpu, resolve, color, Some(depth.0)).map_err(gpu_err)?;
        let resolve_groups = resolve_pipeline
            .layouts
            .iter()
            .enumerate()
            .map(|(g, l)| {
                if g == 1 {
                    view_group(&resolve.desc, l)
                } else {
                    Ok(device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("tiles resolve group 0"),
                        layout: l,
                        entries: &[],
                    }))
                }
            })
            .collect::<Result<Vec<_>, _>>()?;

        Ok(TilesPath {
            stages,
            resolve: resolve_pipeline,
            resolve_groups,
            grid,
            state,
            draw,
            hist,
            stats_staging,
            depth_copy: solids.then(|| (depth.1.clone(), depth_buffer, depth_row)),
            size: (width, height),
            tiles,
            runs,
        })
    }

    /// Group 0 of a stage: the simulation's globals, params, the state the
    /// last step wrote and the sort's order (empty for the stages that bind
    /// none of them).
    fn sim_group(
        &self,
        gpu: &Gpu,
        sim: &Simulation,
        stage: &Stage,
    ) -> Result<Option<wgpu::BindGroup>, RenderError> {
        let Some(layout) = stage.layouts.first() else {
            return Ok(None);
        };
        let (globals, params) = sim.uniform_buffers();
        let entries = stage
            .desc
            .group(0)
            .map(|b| {
                let buffer = match b.resource {
                    Resource::Globals => Some(globals),
                    Resource::Params => params,
                    Resource::StateCurrent => Some(sim.state_buffer()),
                    Resource::SortOrder => sim.sort_order_buffer(),
                    _ => None,
                }
                .ok_or_else(|| {
                    RenderError::Gpu(format!(
                        "internal error: pass `{}` binds {:?}, which the renderer lacks",
                        stage.desc.name, b.resource
                    ))
                })?;
                Ok(wgpu::BindGroupEntry {
                    binding: b.binding,
                    resource: buffer.as_entire_binding(),
                })
            })
            .collect::<Result<Vec<_>, RenderError>>()?;
        Ok(Some(gpu.device().create_bind_group(
            &wgpu::BindGroupDescriptor {
                label: Some(&stage.desc.name),
                layout,
                entries: &entries,
            },
        )))
    }

    /// Records the tiles over the simulation's `sim.draw_instances()` draw
    /// positions into `color` (after the frame's render pass of the solids,
    /// whose depth is `depth`), then the fallback quads: `quads` is the
    /// effect's sprite pipeline with its groups 0 and 1, drawn indirect
    /// (every sprite when the frame falls back, else none). Writes the grid
    /// and the fallback's arguments through the queue.
    pub(crate) fn encode(
        &self,
        gpu: &Gpu,
        sim: &Simulation,
        enc: &mut wgpu::CommandEncoder,
        (color, depth): (&wgpu::TextureView, &wgpu::TextureView),
        quads: (&RenderPipeline, &wgpu::BindGroup, &wgpu::BindGroup),
    ) -> Result<(), RenderError> {
        let positions = sim.draw_instances();
        if positions == 0 {
            return Ok(());
        }
        let grid = TileGrid {
            tiles_x: self.tiles.0,
            tiles_y: self.tiles.1,
            runs: self.runs,
            run_len: positions.div_ceil(self.runs).max(1),
            positions,
            pad0: 0,
            pad1: 0,
            pad2: 0,
        };
        let queue = gpu.queue();
        queue.write_buffer(&self.grid, 0, bytemuck::bytes_of(&grid));
        let per_instance = quads.0.state.vertices_per_instance;
        queue.write_buffer(
            &self.draw,
            0,
            bytemuck::cast_slice(&[per_instance, positions, 0, 0]),
        );
        enc.clear_buffer(&self.hist, 0, None);
        enc.clear_buffer(&self.state, 0, None);
        if let Some((texture, buffer, row)) = &self.depth_copy {
            copy_scene_depth(enc, texture, buffer, *row, self.size);
        }
        let groups: Vec<Option<wgpu::BindGroup>> = self
            .stages
            .iter()
            .map(|s| self.sim_group(gpu, sim, s))
            .collect::<Result<_, _>>()?;
        let tile_count = self.tiles.0 * self.tiles.1;
        let sizes = [
            (self.runs.div_ceil(WORKGROUP), 1),
            (tile_count.div_ceil(WORKGROUP), 1),
            (1, 1),
            (self.runs.div_ceil(WORKGROUP), 1),
            self.tiles,
        ];
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("tiles"),
                timestamp_writes: None,
            });
            for ((stage, group0), (x, y)) in self.stages.iter().zip(&groups).zip(sizes) {
                pass.set_pipeline(&stage.pipeline);
                if let Some(g) = group0 {
                    pass.set_bind_group(0, g, &[]);
                }
                if let Some(g) = &stage.view_group {
                    pass.set_bind_group(1, g, &[]);
                }
                pass.dispatch_workgroups(x, y, 1);
            }
        }
        let mut pass = overlay_pass(enc, "tiles resolve", color, depth);
        pass.set_pipeline(&self.resolve.pipeline);
        for (g, group) in self.resolve_groups.iter().enumerate() {
            pass.set_bind_group(g as u32, group, &[]);
        }
        pass.draw(0..3, 0..1);
        // The fallback: every sprite as a sorted quad, or none.
        pass.set_pipeline(&quads.0.pipeline);
        pass.set_bind_group(0, quads.1, &[]);
        pass.set_bind_group(1, quads.2, &[]);
        pass.draw_indirect(&self.draw, 0);
        Ok(())
    }

    /// What the last draw counted; blocks until the GPU is done with it.
    #[cfg(not(target_arch = "wasm32"))]
    pub(crate) fn stats(&self, gpu: &Gpu) -> Result<TileStats, RenderError> {
        let mut readback = self.request_stats(gpu);
        crate::runtime::blocking::wait(gpu, &mut readback).map_err(gpu_err)
    }

    /// Asks for what the last draw counted; never waits (take it with
    /// `Readback::try_take`). Submits a copy into this path's staging
    /// buffer, which must be taken before the next request.
    pub(crate) fn request_stats(&self, gpu: &Gpu) -> crate::runtime::readback::Readback<TileStats> {
        let mut enc = gpu.device().create_command_encoder(&Default::default());
        let bytes = std::mem::size_of::<TileState>() as u64;
        enc.copy_buffer_to_buffer(&self.state, 0, &self.stats_staging, 0, bytes);
        let tiles = self.tiles;
        crate::runtime::readback::Readback::submit(
            gpu,
            enc,
            &self.stats_staging,
            bytes,
            move |view| {
                let s: TileState = bytemuck::pod_read_unaligned(view);
                TileStats {
                    large: s.large,
                    pairs: s.pairs,
                    longest: s.longest,
                    tiles,
                }
            },
        )
    }
}
