//! One file per pass: each builds its module from the writer's parts.

mod birth;
mod evaluate;
pub(crate) mod event_select;
pub(crate) mod events;
mod meshes;
mod neighbors;
mod prepare;
mod render;
mod splat;
mod tiles;
mod tiles_composite;
mod trail;
mod update;

pub use birth::birth_module;
pub use evaluate::evaluate_module;
pub use event_select::{
    LEVELS as EVENT_SELECT_LEVELS, event_hist_module, event_pick_module, event_select_module,
};
pub use events::{
    EVENT_ARGS_PER_EDGE, EVENT_BIRTH_ENTRY, EVENT_PREPARE_ENTRY, EventArg, HEADS_BYTES,
    HIST_BUCKETS, event_args, event_args_bytes, event_birth_module, event_prepare_module,
    events_bytes,
};
pub use neighbors::{
    grid_block_scan_module, grid_count_module, grid_offsets_module, grid_place_module,
    grid_scan_module, grid_scatter_module, grid_sort_module, neighbors_module,
};
pub use prepare::prepare_module;
pub use render::{render_large_module, render_module};
pub use splat::{
    CHANNELS as SPLAT_CHANNELS, MAX_RADIUS_PX as SPLAT_MAX_RADIUS_PX, RESOLVE_FS, RESOLVE_VS,
    SAMPLE_MAX as SPLAT_SAMPLE_MAX, SCALE as SPLAT_SCALE, SPLAT_ENTRY, channels as splat_channels,
    sample_bound as splat_sample_bound, scale_for as splat_scale_for, splat_module,
    splat_resolve_module, splats, tint as splat_tint, weighted as splat_weighted,
};
pub use tiles::{
    BIN_ENTRY as TILES_BIN_ENTRY, EMIT_ENTRY as TILES_EMIT_ENTRY,
    MIN_TRANSMITTANCE as TILES_MIN_TRANSMITTANCE, OFFSETS_ENTRY as TILES_OFFSETS_ENTRY,
    PAINT_PACK_WGSL as TILE_PAINT_PACK_WGSL, PAINT_UNPACK_WGSL as TILE_PAINT_UNPACK_WGSL,
    PROJECT_ENTRY as TILES_PROJECT_ENTRY, RECORD_VEC4S as TILE_RECORD_VEC4S,
    SCAN_ENTRY as TILES_SCAN_ENTRY, TILE_RESOLVE_FS, TILE_RESOLVE_VS,
    composites as tiles_composite, max_tiles_per_sprite as tiles_max_per_sprite, tiles_bin_module,
    tiles_emit_module, tiles_offsets_module, tiles_project_module, tiles_resolve_module,
    tiles_scan_module,
};
pub use tiles_composite::{
    COMPOSITE_ENTRY as TILES_COMPOSITE_ENTRY, DIRECT_ENTRY as TILES_DIRECT_ENTRY, DIRECT_TILE_PX,
    REGISTERS_ENTRY as TILES_REGISTERS_ENTRY, TILE_PX, tiles_composite_direct_module,
    tiles_composite_module, tiles_composite_registers_module,
};
pub use update::update_module;

use crate::codegen::blocks::Block;
use crate::codegen::registry::Resource;
use crate::ir::{Contact, OpKind, System};

pub(crate) fn death_binds(fx: &System) -> Vec<Resource> {
    let any_kill = fx.ops.iter().any(|o| {
        o.kind.is_kill() || matches!(&o.kind, OpKind::Collide(c) if c.contact == Contact::Kill)
    });
    match fx.allocator {
        crate::ir::Allocator::CpuHeap if fx.gpu_deaths => {
            vec![Resource::Counters, Resource::DeadList]
        }
        crate::ir::Allocator::GpuFreeList if any_kill => {
            vec![Resource::Counters, Resource::FreeList]
        }
        _ => vec![],
    }
}

pub(crate) fn death_block(fx: &System) -> Option<Block> {
    match fx.allocator {
        crate::ir::Allocator::CpuHeap if fx.gpu_deaths => Some(Block::HeapDeath),
        crate::ir::Allocator::GpuFreeList => Some(Block::FreeListDeath),
        _ => None,
    }
}

pub(crate) fn range_guard(fx: &System) -> &'static str {
    match fx.allocator {
        crate::ir::Allocator::CpuHeap => "globals.range",
        crate::ir::Allocator::GpuFreeList => "globals.capacity",
    }
}
