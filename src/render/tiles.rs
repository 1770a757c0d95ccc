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

use crate::codegen::CompiledSystem;
use crate::codegen::desc::{PassRole, Resource};
use crate::runtime::pipelines::{self, DepthTarget, RenderPipeline};
use crate::runtime::{Gpu, RunningSystem};
use crate::structs::{DrawArgs, SplatTarget, TileGrid, TileState};

use super::RenderError;
use super::draw_path::{Cuts, DrawSize, SceneDepth, Stage, ViewBuffers, overlay_pass};

/// The histogram's counters at most (tiles x runs): the runs per tile are
/// as many as fit, up to [`MAX_RUNS`].
const HIST_COUNTERS: u32 = 1 << 20;
/// The most pairs the pair buffer holds per slot of the capacity: the
/// staged form's worst case (a sprite of the largest radius covers 9 of
/// its tiles); the direct form's smaller tiles would need 36, and a frame
/// with more pairs than this in all is drawn by the quads.
const PAIRS_PER_SLOT: u32 = 9;
/// Runs of draw positions the direct form's tile size keeps at least.
const MIN_RUNS: u32 = 64;
/// Draw positions one run holds at most: an invocation walks its run in
/// one loop, and llvmpipe ends a loop after 65535 iterations.
const MAX_RUN_LEN: u32 = 1 << 15;
/// Runs of draw positions at most (invocations of the bin and emit passes).
const MAX_RUNS: u32 = 1024;
/// The compositor's stages, in dispatch order, but the last (the form's).
const STAGES: [PassRole; 5] = [
    PassRole::TileProject,
    PassRole::TileBin,
    PassRole::TileScan,
    PassRole::TileOffsets,
    PassRole::TileEmit,
];

/// The form of the tile compositor's last pass (both give the same
/// picture; see `codegen::wgsl::passes::tiles_composite`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TileForm {
    /// 16x16 tiles, batches of sprites staged in workgroup memory between
    /// barriers: for GPUs.
    Staged,
    /// 4x4 tiles, one invocation walking each tile's list and compositing
    /// each sprite into the pixels it covers, with no workgroup memory and
    /// no barriers: for CPU adapters, where a barrier switches between
    /// every SIMD group of a workgroup.
    Direct,
    /// `Direct` on a CPU adapter (lavapipe, llvmpipe, WARP), `Staged`
    /// elsewhere (an app's own device included).
    #[default]
    Auto,
}

impl TileForm {
    /// The form used on `gpu`: `Auto` resolved. Pure.
    pub fn resolve(self, gpu: &Gpu) -> TileForm {
        match self {
            TileForm::Auto if gpu.is_cpu() => TileForm::Direct,
            TileForm::Auto => TileForm::Staged,
            form => form,
        }
    }

    /// Its name on the command line and in the benchmark tables.
    pub fn name(self) -> &'static str {
        match self {
            TileForm::Staged => "staged",
            TileForm::Direct => "direct",
            TileForm::Auto => "auto",
        }
    }

    /// The composite's pass for tiles of `tile_px` (`least`: the direct
    /// form's least size, whose pixels fit in registers).
    fn role(self, tile_px: u32, least: u32) -> PassRole {
        match self {
            TileForm::Direct if tile_px == least => PassRole::TileCompositeRegisters,
            TileForm::Direct => PassRole::TileCompositeDirect,
            _ => PassRole::TileComposite,
        }
    }
}

/// The direct form's tile size on a target of `size` for `positions` draw
/// positions: `least`, doubled up to `most` while the tiles are too many
/// for enough runs of the histogram: `MIN_RUNS` (the binning passes'
/// lanes), and runs of at most `MAX_RUN_LEN` positions (one loop each).
fn direct_tile_px(size: (u32, u32), positions: u32, least: u32, most: u32) -> u32 {
    // In u64: a large capacity on a large target passes u32.
    let min_runs = MIN_RUNS.max(positions.div_ceil(MAX_RUN_LEN)) as u64;
    let tiles = |px: u32| size.0.div_ceil(px) as u64 * size.1.div_ceil(px) as u64;
    let mut px = least;
    while px < most && tiles(px) * min_runs > HIST_COUNTERS as u64 {
        px *= 2;
    }
    px
}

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
    /// The pairs were more than the pair buffer holds: the frame's sprites
    /// were drawn by the quads.
    pub overflow: bool,
    /// Tiles across and down.
    pub tiles: (u32, u32),
    /// The composite's form.
    pub form: TileForm,
}

impl TileStats {
    /// Whether the frame was drawn by the quads instead of the tiles.
    pub fn fell_back(&self) -> bool {
        self.large > 0 || self.overflow
    }
}

pub(crate) struct TilesPath {
    stages: Vec<Stage>,
    resolve: RenderPipeline,
    resolve_groups: Vec<wgpu::BindGroup>,
    view: ViewBuffers,
    stats_staging: wgpu::Buffer,
    depth: SceneDepth,
    tiles: (u32, u32),
    tile_px: u32,
    pair_room: u32,
    runs: u32,
    form: TileForm,
}

impl TilesPath {
    /// Pipelines and buffers for a target of `size` whose depth (what is
    /// drawn before the sprites, `None`: nothing) is `depth`, drawing with
    /// `camera`.
    ///
    /// Allocates: per draw position (the capacity, padded to a power of
    /// two when sorted) the description's record of projected sprite; per
    /// slot of the capacity up to `PAIRS_PER_SLOT` pair indices
    /// (the most tiles a sprite covers); per tile 8 bytes and a histogram row; 16 bytes per
    /// pixel of composited colour and 4 of copied depth. The direct form's
    /// tiles are its least size, doubled for large targets so the histogram
    /// keeps at least `MIN_RUNS` runs, and runs of at most `MAX_RUN_LEN`
    /// positions.
    pub(crate) fn new(
        gpu: &Gpu,
        system: &CompiledSystem,
        size: (u32, u32),
        color: wgpu::TextureFormat,
        depth: (DepthTarget, Option<&wgpu::Texture>),
        camera: &wgpu::Buffer,
        form: TileForm,
    ) -> Result<TilesPath, RenderError> {
        let form = form.resolve(gpu);
        let missing = |what: String| {
            RenderError::Gpu(format!(
                "internal error: system `{}` has no `{what}` pass",
                system.name()
            ))
        };
        let desc = system
            .desc
            .draw
            .tiles
            .ok_or_else(|| missing("tiles".into()))?;
        let grid = |px: u32| (size.0.div_ceil(px), size.1.div_ceil(px));
        let (tile_px, max_tiles) = match form {
            TileForm::Direct => {
                let positions = system.desc.capacity.max(1).next_power_of_two();
                let px = direct_tile_px(size, positions, desc.direct_tile_px, desc.tile_px);
                (px, desc.direct_max_tiles_per_sprite)
            }
            _ => (desc.tile_px, desc.max_tiles_per_sprite),
        };
        let tiles = grid(tile_px);
        let tile_count = tiles.0 * tiles.1;
        let runs = (HIST_COUNTERS / tile_count).clamp(1, MAX_RUNS);
        let capacity = system.desc.capacity.max(1) as u64;
        // Every sprite's most tiles, up to PAIRS_PER_SLOT a slot (more:
        // the frame is drawn by the quads).
        let pair_room = capacity * max_tiles.min(PAIRS_PER_SLOT) as u64;
        let device = gpu.device();
        let buffer = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage,
                mapped_at_creation: false,
            })
        };
        use wgpu::BufferUsages as U;
        let state_bytes = std::mem::size_of::<TileState>() as u64;
        // A record per draw position: a sorted effect's positions are its
        // occupied range padded to a power of two.
        let positions = match system.ir.sort != crate::ir::Sort::None {
            true => capacity.next_power_of_two(),
            false => capacity,
        };
        let records = buffer(
            "tile records",
            positions * desc.record_bytes as u64,
            U::STORAGE,
        );
        let pairs = buffer("tile pairs", pair_room * 4, U::STORAGE);
        let hist = buffer(
            "tile histogram",
            tile_count as u64 * runs as u64 * 4,
            U::STORAGE | U::COPY_DST,
        );
        let lists = buffer("tile lists", tile_count as u64 * 8, U::STORAGE);
        let out = buffer(
            "tile colour",
            size.0 as u64 * size.1 as u64 * 16,
            U::STORAGE,
        );
        let state = buffer(
            "tile state",
            state_bytes,
            U::STORAGE | U::COPY_DST | U::COPY_SRC,
        );
        let draw = buffer(
            "tile fallback draw",
            std::mem::size_of::<DrawArgs>() as u64,
            U::STORAGE | U::INDIRECT | U::COPY_DST,
        );
        let stats_staging = buffer(
            "tile stats readback",
            state_bytes,
            U::MAP_READ | U::COPY_DST,
        );
        let grid = buffer(
            "tile grid",
            std::mem::size_of::<TileGrid>() as u64,
            U::UNIFORM | U::COPY_DST,
        );
        let scene = SceneDepth::new(gpu, size, depth.1);
        let target = buffer(
            "tile target",
            std::mem::size_of::<SplatTarget>() as u64,
            U::UNIFORM | U::COPY_DST,
        );
        let uniform = SplatTarget {
            width: size.0,
            height: size.1,
            scale: 1.0,
            max_radius: desc.max_radius_px,
            depth_stride: scene.stride(),
            depth_test: match (scene.tested(), depth.0.reversed) {
                (false, _) => 0,
                (true, false) => 1,
                (true, true) => 2,
            },
            weight_depth: 1.0,
            pad1: 0,
        };
        gpu.queue()
            .write_buffer(&target, 0, bytemuck::bytes_of(&uniform));
        let view = ViewBuffers::default()
            .with(Resource::Camera, camera)
            .with(Resource::SplatTarget, &target)
            .with(Resource::SceneDepth, &scene.buffer)
            .with(Resource::TileGrid, &grid)
            .with(Resource::TileRecords, &records)
            .with(Resource::TileHist, &hist)
            .with(Resource::TileLists, &lists)
            .with(Resource::TilePairs, &pairs)
            .with(Resource::TileState, &state)
            .with(Resource::TileDraw, &draw)
            .with(Resource::TileOut, &out);
        let stages = STAGES
            .iter()
            .chain([form.role(tile_px, desc.direct_tile_px)].iter())
            .map(|role| {
                let pass = system
                    .pass_with_role(*role)
                    .ok_or_else(|| missing(format!("{role:?}")))?;
                Stage::new(gpu, pass, &view)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let resolve = system
            .pass_with_role(PassRole::TileResolve)
            .ok_or_else(|| missing("tiles resolve".into()))?;
        let resolve_pipeline = pipelines::render_pipeline(gpu, resolve, color, Some(depth.0))
            .map_err(RenderError::runtime)?;
        let resolve_groups = resolve_pipeline
            .groups(gpu, |r| view.binding(r))
            .map_err(RenderError::runtime)?;
        Ok(TilesPath {
            stages,
            resolve: resolve_pipeline,
            resolve_groups,
            view,
            stats_staging,
            depth: scene,
            tiles,
            tile_px,
            pair_room: pair_room.min(u32::MAX as u64) as u32,
            runs,
            form,
        })
    }

    /// Records the tiles over the system's `draw_instances()` draw
    /// positions into `color` (after the frame's render pass of what is
    /// drawn before the sprites, whose depth is `depth`), then the
    /// fallback quads: `quads` is the system's sprite pipeline with its
    /// groups 0 and 1, drawn indirect (every sprite when the frame falls
    /// back, else none). Writes the grid and the fallback's arguments
    /// through the queue.
    pub(crate) fn encode(
        &self,
        gpu: &Gpu,
        sys: &RunningSystem,
        enc: &mut wgpu::CommandEncoder,
        (color, depth): (&wgpu::TextureView, &wgpu::TextureView),
        quads: (&RenderPipeline, &wgpu::BindGroup, &wgpu::BindGroup),
        cuts: &mut Cuts<'_>,
    ) -> Result<(), RenderError> {
        let positions = sys.draw_instances();
        if positions == 0 {
            return Ok(());
        }
        let buffer = |r: Resource| {
            self.view
                .get(r)
                .ok_or_else(|| RenderError::Gpu(format!("internal error: the tiles have no {r:?}")))
        };
        let grid = TileGrid {
            tiles_x: self.tiles.0,
            tiles_y: self.tiles.1,
            runs: self.runs,
            run_len: positions.div_ceil(self.runs).max(1),
            positions,
            tile_px: self.tile_px,
            pair_room: self.pair_room,
        };
        let queue = gpu.queue();
        queue.write_buffer(buffer(Resource::TileGrid)?, 0, bytemuck::bytes_of(&grid));
        // Every sprite, should the offsets pass find one too large (it
        // sets the count to 0 otherwise).
        let fallback = DrawArgs {
            vertex_count: quads.0.state.vertices_per_instance,
            instance_count: positions,
            first_vertex: 0,
            first_instance: 0,
        };
        queue.write_buffer(
            buffer(Resource::TileDraw)?,
            0,
            bytemuck::bytes_of(&fallback),
        );
        enc.clear_buffer(buffer(Resource::TileHist)?, 0, None);
        enc.clear_buffer(buffer(Resource::TileState)?, 0, None);
        self.depth.copy(enc);
        let groups: Vec<Option<wgpu::BindGroup>> = self
            .stages
            .iter()
            .map(|s| s.system_group(gpu, sys, &self.view))
            .collect::<Result<_, _>>()?;
        let size = DrawSize {
            slots: sys.draw_range(),
            positions,
            tiles: self.tiles,
            runs: self.runs,
        };
        // The parts a cut frame is split into (the per-pass table's rows):
        // the stages in one compute pass otherwise.
        let parts: &[(&'static str, std::ops::Range<usize>)] = if cuts.active() {
            &[
                ("tiles binning", 0..2),
                ("tiles ordering", 2..5),
                ("tiles compositing", 5..6),
            ]
        } else {
            &[("tiles", 0..6)]
        };
        for (name, stages) in parts {
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some(name),
                    timestamp_writes: None,
                });
                for i in stages.clone() {
                    self.stages[i].record(&mut pass, groups[i].as_ref(), size)?;
                }
            }
            cuts.cut(name, enc);
        }
        let mut pass = overlay_pass(enc, "tiles resolve", color, Some(depth));
        pass.set_pipeline(&self.resolve.pipeline);
        for (g, group) in self.resolve_groups.iter().enumerate() {
            pass.set_bind_group(g as u32, group, &[]);
        }
        pass.draw(0..3, 0..1);
        // The fallback: every sprite as a sorted quad, or none.
        pass.set_pipeline(&quads.0.pipeline);
        pass.set_bind_group(0, quads.1, &[]);
        pass.set_bind_group(1, quads.2, &[]);
        pass.draw_indirect(buffer(Resource::TileDraw)?, 0);
        drop(pass);
        cuts.cut("tiles resolve", enc);
        Ok(())
    }

    /// What the last draw counted; blocks until the GPU is done with it.
    #[cfg(not(target_arch = "wasm32"))]
    pub(crate) fn stats(&self, gpu: &Gpu) -> Result<TileStats, RenderError> {
        let mut readback = self.request_stats(gpu);
        crate::runtime::blocking::wait(gpu, &mut readback).map_err(RenderError::runtime)
    }

    /// Asks for what the last draw counted; never waits (take it with
    /// `Readback::try_take`). Submits a copy into this path's staging
    /// buffer, which must be taken before the next request.
    pub(crate) fn request_stats(&self, gpu: &Gpu) -> crate::runtime::readback::Readback<TileStats> {
        let mut enc = gpu.device().create_command_encoder(&Default::default());
        let bytes = std::mem::size_of::<TileState>() as u64;
        if let Some(state) = self.view.get(Resource::TileState) {
            enc.copy_buffer_to_buffer(state, 0, &self.stats_staging, 0, bytes);
        }
        let (tiles, form) = (self.tiles, self.form);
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
                    overflow: s.overflow != 0,
                    tiles,
                    form,
                }
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_direct_tiles_keep_enough_runs_short_enough_for_one_loop() {
        let runs = |size: (u32, u32), px: u32| {
            (HIST_COUNTERS / (size.0.div_ceil(px) * size.1.div_ceil(px))).min(MAX_RUNS)
        };
        // 4x4 at 640x360 (14400 tiles, 72 runs) up to 2^21 positions.
        for positions in [1 << 16, 1 << 20, 1 << 21] {
            assert_eq!(direct_tile_px((640, 360), positions, 4, 16), 4);
        }
        // 2^22 positions need 128 runs of 2^15: 8x8 tiles (3600, 291 runs).
        assert_eq!(direct_tile_px((640, 360), 1 << 22, 4, 16), 8);
        // 8x8 at 1280x720 (14400 tiles), 16x16 at 4K.
        assert_eq!(direct_tile_px((1280, 720), 1 << 20, 4, 16), 8);
        assert_eq!(direct_tile_px((3840, 2160), 1 << 20, 4, 16), 16);
        // 2^30 positions at 4K: the product passes u32, and stays 16x16.
        assert_eq!(direct_tile_px((3840, 2160), 1 << 30, 4, 16), 16);
        // Wherever the size stops short of the staged form's, every run
        // fits one loop.
        for size in [(640, 360), (1280, 720), (1920, 1080)] {
            for log in 10..=24 {
                let positions = 1u32 << log;
                let px = direct_tile_px(size, positions, 4, 16);
                if px < 16 {
                    assert!(
                        positions.div_ceil(runs(size, px)) <= MAX_RUN_LEN,
                        "{size:?} 2^{log}: {px}"
                    );
                }
            }
        }
    }
}
