//! WGSL text for each pass, written from the IR.
//!
//! Every line of node code is recorded in a [`Region`] naming the node that
//! produced it, so a naga failure in generated code can name the node. All
//! iteration is over arenas and vectors in IR order, so the same IR always
//! gives the same bytes.
//!
//! The writer is split by concern: `writer` (the text, regions and the
//! module's header: structs, bindings, entry-point heads), `expr`
//! (expressions and value lets), `particle` (particle storage),
//! `ops` (forces, `Set`, kill rules, integration), `collide`
//! (colliders), and one file per pass under `passes`.

mod collide;
mod expr;
mod ops;
mod particle;
mod passes;
mod writer;

use std::ops::Range;

use super::desc::FieldDesc;
use crate::diag::Span;

pub use expr::lit;
pub(crate) use expr::{konst, konst3};
pub use passes::{
    DIRECT_TILE_PX, TILE_PAINT_PACK_WGSL, TILE_PAINT_UNPACK_WGSL, TILE_PX, TILE_RECORD_VEC4S,
    TILE_RESOLVE_FS, TILE_RESOLVE_VS, TILES_BIN_ENTRY, TILES_COMPOSITE_ENTRY, TILES_DIRECT_ENTRY,
    TILES_EMIT_ENTRY, TILES_MIN_TRANSMITTANCE, TILES_OFFSETS_ENTRY, TILES_PROJECT_ENTRY,
    TILES_REGISTERS_ENTRY, TILES_SCAN_ENTRY, tiles_bin_module, tiles_composite,
    tiles_composite_direct_module, tiles_composite_module, tiles_composite_registers_module,
    tiles_emit_module, tiles_max_per_sprite, tiles_offsets_module, tiles_project_module,
    tiles_resolve_module, tiles_scan_module,
};
pub use passes::{
    EVENT_ARGS_PER_EDGE, EVENT_SELECT_LEVELS, EventArg, HIST_BUCKETS, event_args, event_args_bytes,
    event_hist_module, event_pick_module, event_select_module,
};
pub use passes::{
    EVENT_BIRTH_ENTRY, EVENT_PREPARE_ENTRY, HEADS_BYTES, RESOLVE_FS, RESOLVE_VS, SPLAT_CHANNELS,
    SPLAT_ENTRY, SPLAT_MAX_RADIUS_PX, SPLAT_SAMPLE_MAX, SPLAT_SCALE, birth_module, evaluate_module,
    event_birth_module, event_prepare_module, events_bytes, prepare_module, render_large_module,
    render_module, splat_channels, splat_module, splat_resolve_module, splat_sample_bound,
    splat_scale_for, splat_tint, splat_weighted, splats, update_module,
};
pub use passes::{
    grid_block_scan_module, grid_count_module, grid_offsets_module, grid_place_module,
    grid_scan_module, grid_scatter_module, grid_sort_module, neighbors_module,
};
pub(crate) use writer::{CachedValue, Writer};

/// One system of an effect as its passes are written: the system, and
/// what its passes read of the effect around it.
#[derive(Clone, Copy, Debug)]
pub struct SystemRef<'a> {
    /// The effect's name (each module's header names it).
    pub effect: &'a str,
    /// The file's form (the names of the files `build` writes).
    pub form: crate::ir::Form,
    /// The system.
    pub fx: &'a crate::ir::System,
    /// Where the effect's events go: the records a parent's update pass
    /// writes and a child's event births read.
    pub events: &'a crate::ir::EventLayout,
}

/// Threads per workgroup of the per-particle passes. 256 rather than 64:
/// on lavapipe 64 ran the fountain at half the speed at 2^20 particles
/// (`snowdrift bench`), and 256 suits GPUs as well.
pub const WORKGROUP: u32 = 256;

/// The sprite shader's vertex entry point.
pub const SPRITE_VS: &str = "sprite_vs";
/// The sprite shader's fragment entry point.
pub const SPRITE_FS: &str = "sprite_fs";

/// Generated source of one pass and where each node's code is.
#[derive(Clone, Debug)]
pub struct Module {
    /// The pass's name (`birth`, `update`, ...): what the description,
    /// diagnostics and written file names call it.
    pub pass: String,
    /// The compute entry point, or a render module's vertex entry point.
    pub entry_point: String,
    /// The whole WGSL text, the building blocks it uses appended.
    pub source: String,
    /// Where each node's code is in `source`.
    pub regions: Vec<Region>,
}

/// A stretch of generated text and the effect node that produced it: how a
/// naga error in generated code is blamed on a node (the innermost region
/// covering the error wins).
#[derive(Clone, Debug)]
pub struct Region {
    /// Byte range in [`Module::source`].
    pub range: Range<usize>,
    /// The node's name in the effect file.
    pub node: String,
    /// Where the node is in the effect file.
    pub span: Span,
}

/// Which part of the step a simulation module runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Velocity and position operations in one pass.
    Fused,
    /// Forces and collisions (the paper's velocity pass).
    Velocity,
    /// Integration and death rules (the paper's position pass).
    Position,
}

/// What the velocity lanes hold in a buffer a module reads or writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum VelLanes {
    Velocity,
    PreviousPosition,
}

/// The WGSL name of a particle field's local variable, `a_<name>`.
pub fn particle_wgsl_name(f: &FieldDesc) -> String {
    format!("a_{}", f.name)
}
