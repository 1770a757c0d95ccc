//! Which passes a system gets: one table of roles ([`ROLES`]), each with
//! the rule that plans its modules from the IR. Stateless systems get a
//! birth pass and an evaluation pass and no simulation at all; stateful
//! ones get birth and either one fused update pass or the paper's
//! separate velocity and position passes; the GPU free list adds a
//! one-thread `prepare` pass for its indirect dispatch; sub-emitters add
//! their event passes; a sorted system the sort's; a system that renders
//! the sprite shader and the draw paths its blend allows.
//!
//! Must not validate or describe (that is [`super::generate`]'s): a rule
//! only writes modules and says how each is run.

use super::desc::{Dispatch, ParticleLayout, PassRole, RenderState, Topology};
use super::wgsl::{self, Module, Phase, SystemRef};
use super::{StateIo, sort};
use crate::ir::{Allocator, Blend, PassLayout};

/// A pass before validation: its module and what the description needs.
pub(super) struct Planned {
    pub(super) module: Module,
    pub(super) role: PassRole,
    pub(super) kind: PlannedKind,
    pub(super) io: StateIo,
}

/// How a planned pass runs.
pub(super) enum PlannedKind {
    /// A compute dispatch of this many invocations.
    Compute(Dispatch),
    /// A render pipeline with this state.
    Render(RenderState),
}

/// The rule of one role: the modules it adds to a system (none when the
/// system has no such pass).
type Rule = fn(SystemRef<'_>, &ParticleLayout) -> Vec<Planned>;

/// Every role a system's passes may have, in the order the passes run:
/// the step's, then evaluation, then drawing. (The split layout's
/// `Velocity` and `Position` passes come from the `Update` row; each
/// sub-emitter's `EventSelect`, `EventHistogram` and `EventPick` passes
/// from the `EventBirth` row, before its births.)
pub(super) const ROLES: &[(PassRole, Rule)] = &[
    (PassRole::Birth, birth),
    (PassRole::Evaluate, evaluate),
    (PassRole::Prepare, prepare),
    (PassRole::GridCount, grid_count),
    (PassRole::GridScan, grid_scan),
    (PassRole::GridBlockScan, grid_block_scan),
    (PassRole::GridOffsets, grid_offsets),
    (PassRole::GridScatter, grid_scatter),
    (PassRole::GridSort, grid_sort),
    (PassRole::GridPlace, grid_place),
    (PassRole::NeighborSums, neighbor_sums),
    (PassRole::Update, update),
    (PassRole::EventPrepare, event_prepare),
    (PassRole::EventBirth, event_births),
    (PassRole::SortStage, sort_stages),
    (PassRole::Render, render),
    (PassRole::Splat, splat),
    (PassRole::SplatResolve, splat_resolve),
    (PassRole::RenderLarge, render_large),
    (PassRole::TileProject, tile_project),
    (PassRole::TileBin, tile_bin),
    (PassRole::TileScan, tile_scan),
    (PassRole::TileOffsets, tile_offsets),
    (PassRole::TileEmit, tile_emit),
    (PassRole::TileComposite, tile_composite),
    (PassRole::TileCompositeDirect, tile_composite_direct),
    (PassRole::TileCompositeRegisters, tile_composite_registers),
    (PassRole::TileResolve, tile_resolve),
];

/// Every pass of one system, in [`ROLES`] order.
pub(super) fn plan(s: SystemRef<'_>, layout: &ParticleLayout) -> Vec<Planned> {
    ROLES.iter().flat_map(|(_, rule)| rule(s, layout)).collect()
}

fn compute(module: Module, role: PassRole, dispatch: Dispatch, io: StateIo) -> Planned {
    Planned {
        module,
        role,
        kind: PlannedKind::Compute(dispatch),
        io,
    }
}

/// A render pass of `module`'s `(vertex, fragment)` entry points.
fn draw(module: Module, role: PassRole, entries: (&str, &str), state: DrawState) -> Planned {
    Planned {
        module,
        role,
        kind: PlannedKind::Render(RenderState {
            vertex_entry: entries.0.into(),
            fragment_entry: entries.1.into(),
            blend: state.blend,
            depth_test: state.depth_test,
            depth_write: state.depth_write,
            topology: Topology::TriangleList,
            vertices_per_instance: state.vertices,
            premultiplied: true,
            cull_back: state.cull_back,
        }),
        io: StateIo::FORWARD,
    }
}

/// The parts of a render pass's state that differ between roles.
struct DrawState {
    blend: Blend,
    depth_test: bool,
    depth_write: bool,
    vertices: u32,
    cull_back: bool,
}

impl DrawState {
    /// A full-screen triangle compositing a compute path's picture.
    fn resolve(blend: Blend) -> DrawState {
        DrawState {
            blend,
            depth_test: false,
            depth_write: false,
            vertices: 3,
            cull_back: false,
        }
    }
}

/// Per-slot passes cover the live range (CPU heap) or what `prepare`
/// wrote (GPU free list).
fn per_slot(s: SystemRef<'_>) -> Dispatch {
    match s.fx.allocator {
        Allocator::CpuHeap => Dispatch::LiveRange,
        Allocator::GpuFreeList => Dispatch::Indirect,
    }
}

fn birth(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    vec![compute(
        wgsl::birth_module(s, l),
        PassRole::Birth,
        Dispatch::Births,
        StateIo::BIRTH,
    )]
}

fn evaluate(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    if !s.fx.is_stateless() {
        return vec![];
    }
    vec![compute(
        wgsl::evaluate_module(s, l),
        PassRole::Evaluate,
        Dispatch::LiveRange,
        StateIo::FORWARD,
    )]
}

fn prepare(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    if s.fx.allocator != Allocator::GpuFreeList {
        return vec![];
    }
    vec![compute(
        wgsl::prepare_module(s, l),
        PassRole::Prepare,
        Dispatch::Single,
        StateIo::FORWARD,
    )]
}

// The neighbour grid, before the update that reads its sums: a counting
// sort of the live particles into cells, then the sums over it
// (`wgsl::passes::neighbors`).

fn grid_pass(
    s: SystemRef<'_>,
    role: PassRole,
    module: impl FnOnce() -> Module,
    dispatch: impl FnOnce(&crate::ir::Neighbors) -> Dispatch,
) -> Vec<Planned> {
    let Some(n) = &s.fx.neighbors else {
        return vec![];
    };
    vec![compute(module(), role, dispatch(n), StateIo::FORWARD)]
}

fn grid_count(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let m = || wgsl::grid_count_module(s, l);
    grid_pass(s, PassRole::GridCount, m, |_| per_slot(s))
}

fn grid_scan(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let m = || wgsl::grid_scan_module(s, l);
    grid_pass(s, PassRole::GridScan, m, |n| {
        Dispatch::Fixed(n.blocks() * wgsl::WORKGROUP)
    })
}

fn grid_block_scan(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let m = || wgsl::grid_block_scan_module(s, l);
    grid_pass(s, PassRole::GridBlockScan, m, |_| {
        Dispatch::Fixed(wgsl::WORKGROUP)
    })
}

fn grid_offsets(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let m = || wgsl::grid_offsets_module(s, l);
    grid_pass(s, PassRole::GridOffsets, m, |n| Dispatch::Fixed(n.cells()))
}

fn grid_scatter(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let m = || wgsl::grid_scatter_module(s, l);
    grid_pass(s, PassRole::GridScatter, m, |_| per_slot(s))
}

fn grid_sort(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let m = || wgsl::grid_sort_module(s, l);
    grid_pass(s, PassRole::GridSort, m, |_| per_slot(s))
}

fn grid_place(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let m = || wgsl::grid_place_module(s, l);
    grid_pass(s, PassRole::GridPlace, m, |_| per_slot(s))
}

/// One pass per pass of sums (`sums`, then `then`), in order.
fn neighbor_sums(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let passes = s.fx.neighbors.as_ref().map_or(0, |n| n.passes.len());
    (0..passes)
        .map(|p| {
            let m = wgsl::neighbors_module(s, l, p);
            compute(m, PassRole::NeighborSums, per_slot(s), StateIo::FORWARD)
        })
        .collect()
}

/// The fused update, or the split layout's velocity then position pass
/// (roles `Velocity` and `Position`, which the split layout's row stands
/// for).
fn update(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    if s.fx.is_stateless() {
        return vec![];
    }
    let run = |phase, role, io| compute(wgsl::update_module(s, l, phase), role, per_slot(s), io);
    match s.fx.layout {
        PassLayout::Fused => vec![run(Phase::Fused, PassRole::Update, StateIo::FORWARD)],
        PassLayout::Split => vec![
            run(Phase::Velocity, PassRole::Velocity, StateIo::FORWARD),
            run(Phase::Position, PassRole::Position, StateIo::BACK),
        ],
    }
}

/// Events become births after the simulation, into the buffer it wrote
/// (the split layout's position pass writes back to current).
fn event_io(s: SystemRef<'_>) -> StateIo {
    match s.fx.layout {
        PassLayout::Fused => StateIo::FORWARD,
        PassLayout::Split => StateIo::BIRTH,
    }
}

fn event_prepare(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    if s.fx.event_births.is_empty() {
        return vec![];
    }
    vec![compute(
        wgsl::event_prepare_module(s, l),
        PassRole::EventPrepare,
        Dispatch::Single,
        event_io(s),
    )]
}

/// Each `SubEmitter`'s births, after the choice of those that fit
/// (`wgsl::passes::event_select`): select, the three histograms and picks,
/// then the births, sub-emitter by sub-emitter (each sees the slots the
/// one before took).
fn event_births(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    use wgsl::EventArg;
    let mut out = Vec::new();
    for (i, b) in s.fx.event_births.iter().enumerate() {
        let io = event_io(s);
        let args = |a| Dispatch::EventArgs(wgsl::event_args(b.edge, a));
        let select = wgsl::event_select_module(s, l, i);
        out.push(compute(select, PassRole::EventSelect, Dispatch::Single, io));
        for level in 1..=wgsl::EVENT_SELECT_LEVELS.len() as u32 {
            let hist = wgsl::event_hist_module(s, l, i, level);
            out.push(compute(
                hist,
                PassRole::EventHistogram,
                args(EventArg::Histogram),
                io,
            ));
            let pick = wgsl::event_pick_module(s, l, i, level);
            out.push(compute(pick, PassRole::EventPick, args(EventArg::Pick), io));
        }
        let birth = wgsl::event_birth_module(s, l, i);
        out.push(compute(
            birth,
            PassRole::EventBirth,
            args(EventArg::Births),
            io,
        ));
    }
    out
}

/// The sort ends the step: keys of the state it wrote, then passes of the
/// network (run by the runtime's sort with dynamic offsets).
fn sort_stages(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    if s.fx.sort == crate::ir::Sort::None {
        return vec![];
    }
    let stage = |module, dispatch| compute(module, PassRole::SortStage, dispatch, StateIo::FORWARD);
    vec![
        stage(sort::key_module(s, l), Dispatch::SortPositions),
        stage(sort::entry_module(sort::GLOBAL), Dispatch::SortPairs),
        stage(sort::entry_module(sort::LOCAL), Dispatch::SortBlocks),
    ]
}

fn render(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let (Some(module), Some(r)) = (wgsl::render_module(s, l), &s.fx.render) else {
        return vec![];
    };
    let state = DrawState {
        blend: r.blend,
        // Sprites are tested against the scene's depth; only opaque ones
        // write it (blended ones are translucent).
        depth_test: true,
        depth_write: r.blend == Blend::Opaque,
        // A trail: two triangles per segment between its points; a mesh:
        // its corners.
        vertices: match (&r.trail, &r.mesh) {
            (Some(t), _) => 6 * t.length,
            (_, Some(m)) => 3 * m.triangles(),
            _ => 6,
        },
        // A closed mesh's back faces are behind its front ones.
        cull_back: r.mesh.as_ref().is_some_and(|m| m.closed),
    };
    vec![draw(
        module,
        PassRole::Render,
        (wgsl::SPRITE_VS, wgsl::SPRITE_FS),
        state,
    )]
}

// Additive systems (and alpha with `order: Weighted`): the compute splat
// for small sprites, its resolve, and the quads for the rest (the renderer
// picks these or `Render`).

fn splat(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    wgsl::splat_module(s, l)
        .map(|m| compute(m, PassRole::Splat, Dispatch::DrawRange, StateIo::FORWARD))
        .into_iter()
        .collect()
}

fn splat_resolve(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let (Some(m), Some(r)) = (wgsl::splat_resolve_module(s, l), &s.fx.render) else {
        return vec![];
    };
    let entries = (wgsl::RESOLVE_VS, wgsl::RESOLVE_FS);
    vec![draw(
        m,
        PassRole::SplatResolve,
        entries,
        DrawState::resolve(r.blend),
    )]
}

fn render_large(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let (Some(m), Some(r)) = (wgsl::render_large_module(s, l), &s.fx.render) else {
        return vec![];
    };
    let state = DrawState {
        blend: r.blend,
        depth_test: true,
        depth_write: false,
        vertices: 6,
        cull_back: false,
    };
    let entries = (wgsl::SPRITE_VS, wgsl::SPRITE_FS);
    vec![draw(m, PassRole::RenderLarge, entries, state)]
}

// Ordered alpha: the tile compositor's passes and its resolve (the
// renderer picks these or `Render`; `Render` is its fallback).

fn tile(module: Option<Module>, role: PassRole, dispatch: Dispatch) -> Vec<Planned> {
    module
        .map(|m| compute(m, role, dispatch, StateIo::FORWARD))
        .into_iter()
        .collect()
}

fn tile_project(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let m = wgsl::tiles_project_module(s, l);
    tile(m, PassRole::TileProject, Dispatch::DrawPositions)
}

fn tile_bin(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let m = wgsl::tiles_bin_module(s, l);
    tile(m, PassRole::TileBin, Dispatch::TileRuns)
}

fn tile_scan(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let m = wgsl::tiles_scan_module(s, l);
    tile(m, PassRole::TileScan, Dispatch::PerTile)
}

fn tile_offsets(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let m = wgsl::tiles_offsets_module(s, l);
    tile(m, PassRole::TileOffsets, Dispatch::Single)
}

fn tile_emit(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let m = wgsl::tiles_emit_module(s, l);
    tile(m, PassRole::TileEmit, Dispatch::TileRuns)
}

fn tile_composite(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let m = wgsl::tiles_composite_module(s, l);
    tile(m, PassRole::TileComposite, Dispatch::TileGrid)
}

fn tile_composite_direct(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let m = wgsl::tiles_composite_direct_module(s, l);
    tile(m, PassRole::TileCompositeDirect, Dispatch::PerTile)
}

fn tile_composite_registers(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let m = wgsl::tiles_composite_registers_module(s, l);
    tile(m, PassRole::TileCompositeRegisters, Dispatch::PerTile)
}

fn tile_resolve(s: SystemRef<'_>, l: &ParticleLayout) -> Vec<Planned> {
    let (Some(m), Some(r)) = (wgsl::tiles_resolve_module(s, l), &s.fx.render) else {
        return vec![];
    };
    let entries = (wgsl::TILE_RESOLVE_VS, wgsl::TILE_RESOLVE_FS);
    vec![draw(
        m,
        PassRole::TileResolve,
        entries,
        DrawState::resolve(r.blend),
    )]
}
