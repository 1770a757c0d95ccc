//! The tile compositor: small `blend: Alpha` sprites composited in depth
//! order by compute, one workgroup per screen tile, instead of drawn as
//! quads.
//!
//! Six compute passes and a resolve, all over the renderer's per-view
//! resources (group 1) and the simulation's state (group 0):
//!
//! 1. `tiles_project`: one invocation per draw position (the sort's order
//!    buffer, back to front, when the effect is sorted; else the slots,
//!    the quads' order) projects its slot's sprite once, by the splat's
//!    own writer of the sprite's size, colour and projected radius
//!    (`sprite_values`, `sprite_extent`), into the position's record in
//!    `tile_records` (two `vec4`s in two halves of the buffer: the shape,
//!    centre and radius, at `pos`, which is all the binning passes read;
//!    the paint, colour packed and depth key, at `positions + pos`; an
//!    empty radius for none). Every lane is busy, and the state is read
//!    through the draw order once, so that every later pass reads the
//!    records in order (snow at 2^20 on lavapipe: the project pass 18 →
//!    26 ms, bin 15 → 7, emit 22 → 14, composite 30 → 22, against records
//!    by slot). A visible sprite larger than the splat's radius is counted
//!    in `tile_state.large`.
//! 2. `tiles_bin`: the draw positions are cut into `tile_grid.runs` runs
//!    of consecutive positions, one invocation per run walking its run in
//!    order and reading each sprite's shape from its record. A run counts,
//!    per tile, the sprites of the run that cover the tile
//!    (`tile_hist[tile * runs + run]`, written by that run's invocation
//!    only, so no atomics).
//! 3. `tiles_scan`: per tile, the runs' counts become each run's first
//!    index within the tile's list (an exclusive scan over the runs, in
//!    place), and the total is the tile's list length.
//! 4. `tiles_offsets`: one invocation places the tiles' lists one after
//!    another in `tile_pairs` and records the longest; with a large sprite
//!    it leaves the quads' indirect draw as the renderer wrote it (every
//!    sprite), else sets its instance count to 0.
//! 5. `tiles_emit`: each run walks its positions in order again and writes
//!    each sprite's draw position (its record) into the lists of the tiles
//!    it covers, at the run's index. So each tile's list holds its sprites
//!    in draw order (back to front), whatever order the invocations ran in:
//!    a counting sort by tile, stable because a run is walked by one
//!    invocation and the runs' places follow their order.
//! 6. `tiles_composite`: one workgroup per tile, one invocation per pixel,
//!    walks the tile's list from its end (front to back) in batches of
//!    [`BATCH`] sprites staged in workgroup memory. Each staged sprite marks
//!    the pixels of the tile its disc covers in a per-pixel bit mask of the
//!    batch (`atomicOr`); each pixel then takes its mask (clearing it) and
//!    visits only its own sprites, in order, so a pixel's work is the
//!    sprites that cover it, not the tile's whole list. Each composites
//!    premultiplied "under" (`c += t * a * rgb; t *= 1 - a`) with the quads'
//!    kernel (`a = color.a (1 - r^2)`) and their depth test (nearer or equal
//!    against the solids' depth), and stops when `t` falls below
//!    [`MIN_TRANSMITTANCE`]; the workgroup
//!    stops when every pixel has. It writes `(c, 1 - t)` per pixel into
//!    `tile_out`, or zero when the frame falls back to the quads.
//!
//! The resolve (a full-screen triangle) composites `tile_out` "over" the
//! target with the premultiplied alpha blend.
//!
//! A sprite covers at most [`max_tiles_per_sprite`] tiles (its radius is
//! at most the splat's), so the pair buffer, sized for that many per
//! draw position, cannot overflow, and a tile's list has no budget: a list
//! of any length is walked in batches. Sprites larger than the radius are
//! the one fallback: when any is visible, the whole frame's sprites are
//! drawn by the sorted quads (decided on the GPU, by the indirect draw),
//! so the picture is always the quads' order.

use super::super::*;
use crate::codegen::desc::ParticleLayout;
use crate::codegen::registry::{self, Resource};
use crate::ir::{Blend, Sort, System};

/// The binning passes' workgroup size (invocations are runs or tiles; the
/// renderer reads it back from naga, as every pass's).
pub(super) const WORKGROUP: u32 = 64;
/// The run passes' workgroup size (bin and emit: an invocation walks a
/// whole run, and the runs are at most a thousand). Small, so that a CPU
/// adapter, which runs a workgroup on one thread, spreads the runs over
/// its threads (64 put 72 runs on one thread of two on lavapipe).
pub(super) const RUN_WORKGROUP: u32 = 8;
/// `vec4<u32>`s of one projected sprite in `TileRecords`: its shape
/// (centre and radius in pixels) in the buffer's first half, at its draw
/// position, and its paint (colour and depth key, [`PAINT_PACK_WGSL`])
/// in the second, at `tile_grid.positions` past it. The binning passes and
/// a composite's pixel test read the shapes alone, 16 bytes apart (snow at
/// 2^20 on lavapipe: the draw 79 → 69 ms against three `vec4`s a record,
/// the colour unpacked and the depth in one of its own).
pub const RECORD_VEC4S: u32 = 2;
/// The record word holding the shape of draw position `pos` (a WGSL
/// expression): the records buffer's first half, as [`RECORD_VEC4S`] lays
/// it out.
fn shape_at(pos: &str) -> String {
    format!("tile_records[{pos}]")
}
/// The record word holding the paint of draw position `pos`: the records
/// buffer's second half.
pub(super) fn paint_at(pos: &str) -> String {
    format!("tile_records[tile_grid.positions + {pos}]")
}
/// A sprite's paint, its record's second `vec4`: the colour as 16-bit
/// signed fractions of its largest magnitude (x: r and g, y: b and a),
/// that magnitude (z), the depth key (w). The fractions' error is half a
/// 16-bit step, 1/65534 of the largest channel (and f32 rounding): under
/// half an 8-bit step for colours up to 100 (`tests/render_tiles.rs` runs
/// both functions on the GPU).
pub const PAINT_PACK_WGSL: &str = "\
// A sprite's colour and depth key as its record's paint.
fn pack_paint(c: vec4<f32>, depth: f32) -> vec4<u32> {
    let m = max(max(abs(c.r), abs(c.g)), max(abs(c.b), abs(c.a)));
    // No colour, or not a finite one: none.
    let ok = m > 0.0 && m < 3.0e38;
    let k = select(0.0, 1.0 / m, ok);
    return vec4<u32>(pack2x16snorm(c.rg * k), pack2x16snorm(c.ba * k), bitcast<u32>(select(0.0, m, ok)), bitcast<u32>(depth));
}";
/// The colour of a paint ([`PAINT_PACK_WGSL`]).
pub const PAINT_UNPACK_WGSL: &str = "\
// The colour of a sprite's paint (its depth key is `bitcast<f32>(q.w)`).
fn paint_color(q: vec4<u32>) -> vec4<f32> {
    return vec4<f32>(unpack2x16snorm(q.x), unpack2x16snorm(q.y)) * bitcast<f32>(q.z);
}";
/// A pixel whose transmittance falls below this is done: the sprites
/// behind it could add at most this much of their colour, under half an
/// 8-bit step for colours up to 1 (an HDR colour c: at most c / 510). 3DGS
/// stops at 1e-4; this stops 17% sooner for snow at 2^20 on lavapipe.
pub const MIN_TRANSMITTANCE: f32 = 1.0 / 510.0;

/// The entry points, in dispatch order.
pub const PROJECT_ENTRY: &str = "tiles_project";
/// Per run of draw positions: its sprites per tile.
pub const BIN_ENTRY: &str = "tiles_bin";
/// Per tile: the runs' places within its list.
pub const SCAN_ENTRY: &str = "tiles_scan";
/// The lists' places in the pair buffer.
pub const OFFSETS_ENTRY: &str = "tiles_offsets";
/// The pairs.
pub const EMIT_ENTRY: &str = "tiles_emit";
/// The resolve's vertex entry point.
pub const TILE_RESOLVE_VS: &str = "tiles_resolve_vs";
/// The resolve's fragment entry point.
pub const TILE_RESOLVE_FS: &str = "tiles_resolve_fs";

/// Whether an effect gets the tile compositor's passes: alpha-blended
/// round sprites composited in order (not `order: Weighted`): untextured,
/// unshaped camera-facing discs, not trails.
pub fn composites(fx: &System) -> bool {
    fx.render
        .as_ref()
        .is_some_and(|r| r.blend == Blend::Alpha && !r.weighted && r.round_disc())
}

/// The most tiles a sprite of projected radius at most the splat's
/// [`super::splat::MAX_RADIUS_PX`] covers: its pixels span at most
/// `floor(2 r) + 1` columns (and rows), so that many pixels touch at most
/// `ceil(floor(2 r) / TILE_PX) + 1` tiles a side.
pub fn max_tiles_per_sprite(tile_px: u32) -> u32 {
    let span = (2.0 * super::splat::MAX_RADIUS_PX).floor() as u32;
    let side = span.div_ceil(tile_px) + 1;
    side * side
}

impl Writer<'_> {
    pub(super) fn tile_structs(&mut self) {
        self.line("// The tile grid (set by the renderer per view and per draw).");
        self.gpu_struct::<crate::structs::TileGrid>();
        self.line("// The draw's counts, cleared before it.");
        self.gpu_struct::<crate::structs::TileState>();
    }

    /// `tile_rect`: the tiles (first x, first y, last x, last y) whose
    /// pixels' centres a disc may cover; empty (x > z) when none.
    fn tile_rect_fn(&mut self) {
        self.line("// The tiles holding the pixels of the sprite's box (pixel centres within");
        self.line("// the radius of the centre, clipped to the target); x > z when none.");
        self.open("fn tile_rect(centre_px: vec2<f32>, radius_px: vec2<f32>) -> vec4<i32> {");
        self.line(
            "let lo = clamp(ceil(centre_px - radius_px - 0.5), vec2<f32>(-1.0), vec2<f32>(1e6));",
        );
        self.line(
            "let hi = clamp(floor(centre_px + radius_px - 0.5), vec2<f32>(-1.0), vec2<f32>(1e6));",
        );
        self.line("let first = max(vec2<i32>(lo), vec2<i32>(0));");
        self.line("let last = min(vec2<i32>(hi), vec2<i32>(i32(splat_target.width), i32(splat_target.height)) - 1);");
        self.open("if (first.x > last.x || first.y > last.y) {");
        self.line("return vec4<i32>(1, 1, 0, 0);");
        self.close();
        self.line("let px = i32(tile_grid.tile_px);");
        self.line("return vec4<i32>(first / px, last / px);");
        self.close();
        self.blank();
    }

    /// The paint's functions: [`PAINT_PACK_WGSL`] with `pack` (the
    /// project pass), else [`PAINT_UNPACK_WGSL`] (the compositing passes).
    pub(super) fn paint_fns(&mut self, pack: bool) {
        let text = if pack {
            PAINT_PACK_WGSL
        } else {
            PAINT_UNPACK_WGSL
        };
        for l in text.lines() {
            self.line(l);
        }
        self.blank();
    }

    /// `sprite_shape(pos)`: the centre and radius of the sprite at draw
    /// position `pos` (a pair holds it), from its record (a tile's records
    /// are in draw order, so its list reads them in address order; a copy
    /// of the shapes in list order, written by the emit pass, cost snow at
    /// 2^20 on lavapipe 13 ms more there than it saved the composite).
    pub(super) fn sprite_shape_fn(&mut self) {
        self.line("// The sprite at draw position pos: centre and radius in pixels.");
        self.open("fn sprite_shape(pos: u32) -> vec4<f32> {");
        self.line(format!("return bitcast<vec4<f32>>({});", shape_at("pos")));
        self.close();
        self.blank();
    }

    /// A compute entry point over `what` (`let {var}`), leaving past `guard`,
    /// in workgroups of `size`.
    fn linear_entry(&mut self, name: &str, var: &str, guard: &str, size: u32) {
        self.line(format!("@compute @workgroup_size({size})"));
        self.open(format!(
            "fn {name}(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {{"
        ));
        self.line(format!("let {var} = gid.x + gid.y * groups.x * {size}u;"));
        self.open(format!("if ({var} >= {guard}) {{"));
        self.line("return;");
        self.close();
    }
}

pub(super) fn sorted(fx: &System) -> bool {
    fx.sort != Sort::None
}

/// Pass 1: project every draw position's sprite once (every lane busy),
/// into the position's record.
pub fn tiles_project_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Option<Module> {
    let fx = s.fx;
    if !composites(fx) {
        return None;
    }
    let mut w = Writer::new(s, layout);
    w.header("tiles_project");
    w.particle_struct();
    w.globals_struct();
    w.params_struct();
    w.camera_struct();
    w.splat_target_struct();
    w.tile_structs();
    w.bindings(&[Resource::Globals, Resource::Params, Resource::StateCurrent]);
    if sorted(fx) {
        w.line("// Draw order from the sort (back to front; the network writes it).");
        w.line(registry::read_only_declaration(Resource::SortOrder).unwrap_or_default());
    }
    for r in [
        Resource::Camera,
        Resource::SplatTarget,
        Resource::TileGrid,
        Resource::TileRecords,
        Resource::TileState,
    ] {
        w.line(registry::declaration(r));
    }
    w.blank();
    w.depth_key_fn();
    w.paint_fns(true);
    // The projection is a function whose every exit returns the record,
    // and the entry point stores each half once: one store site each (on
    // lavapipe a store site is a loop over the SIMD lanes). Five early
    // stores of an empty record, the form before, measured the same (28
    // against 29 ms at 2^20): the time is in the gather, not the stores.
    w.line("// A draw position's record: its sprite's centre and radius in pixels,");
    w.line("// colour and depth key. A radius of -1: nothing to composite there.");
    w.open("struct Record {");
    w.line("shape: vec4<f32>,");
    w.line("color: vec4<f32>,");
    w.line("depth: f32,");
    w.close();
    w.blank();
    w.line(
        "const NO_SPRITE: Record = Record(vec4<f32>(0.0, 0.0, -1.0, -1.0), vec4<f32>(0.0), 0.0);",
    );
    w.blank();
    w.line("// The record of draw position `pos`.");
    w.open("fn project(pos: u32) -> Record {");
    if sorted(fx) {
        w.line("// The state is read through the draw order, so that the run passes");
        w.line("// read the records in order.");
        w.line("let slot = sort_order[pos];");
    } else {
        w.line("let slot = pos;");
    }
    w.open(format!("if (slot >= {}) {{", super::range_guard(fx)));
    w.line("return NO_SPRITE;");
    w.close();
    w.sprite_values("return NO_SPRITE;");
    w.sprite_extent();
    w.line("let ndc = centre_clip.xyz / centre_clip.w;");
    w.line("// Behind the eye, before the near or past the far plane: the quad");
    w.line("// (all of it at the centre's view depth) is clipped away.");
    w.open("if (!(centre_clip.w > 0.0) || ndc.z < 0.0 || ndc.z > 1.0) {");
    w.line("return NO_SPRITE;");
    w.close();
    w.line("// Pixel coordinates, y down, as the rasteriser's framebuffer.");
    w.line("let centre_px = vec2<f32>(ndc.x + 1.0, 1.0 - ndc.y) * half_px;");
    w.line("// Whether any pixel centre of the target is within the sprite's box.");
    w.line("let lo = max(ceil(centre_px - radius_px - 0.5), vec2<f32>(0.0));");
    w.line("let hi = min(floor(centre_px + radius_px - 0.5), vec2<f32>(f32(splat_target.width), f32(splat_target.height)) - 1.0);");
    w.line("let visible = lo.x <= hi.x && lo.y <= hi.y;");
    w.open("if (!small) {");
    w.open("if (visible) {");
    w.line("// Visible and too large: the frame is drawn by the quads.");
    w.line("atomicAdd(&tile_state.large, 1u);");
    w.close();
    w.line("return NO_SPRITE;");
    w.close();
    w.open("if (!(min(radius_px.x, radius_px.y) > 0.0) || !visible) {");
    w.line("return NO_SPRITE;");
    w.close();
    w.line("return Record(vec4<f32>(centre_px, radius_px), color, depth_key(ndc.z));");
    w.close();
    w.blank();
    w.linear_entry(PROJECT_ENTRY, "pos", "tile_grid.positions", WORKGROUP);
    w.line("let r = project(pos);");
    w.line(format!(
        "{} = bitcast<vec4<u32>>(r.shape);",
        shape_at("pos")
    ));
    w.line(format!(
        "{} = pack_paint(r.color, r.depth);",
        paint_at("pos")
    ));
    w.close();
    Some(w.finish("tiles_project", PROJECT_ENTRY))
}

impl Writer<'_> {
    /// A binning pass's walk of its run of draw positions in order: `s`,
    /// each composited sprite's shape (centre, radius) from the record of
    /// its draw position `pos`, and `rect`, its tiles.
    fn run_walk(&mut self) {
        self.line("let first = run * tile_grid.run_len;");
        self.line("let end = min(first + tile_grid.run_len, tile_grid.positions);");
        self.line("// The run's positions in draw order, by this invocation alone.");
        self.open("for (var pos = first; pos < end; pos = pos + 1u) {");
        self.line(format!("let s = bitcast<vec4<f32>>({});", shape_at("pos")));
        self.open("if (!(s.z > 0.0)) {");
        self.line("continue;");
        self.close();
        self.line("let rect = tile_rect(s.xy, s.zw);");
    }
}

/// A run pass (bin, emit) up to its walk's body (see `run_walk`): the
/// target, the grid, the records and the histogram, then `more`
/// resources; the entry point `entry`.
fn run_pass<'a>(
    s: SystemRef<'a>,
    layout: &'a ParticleLayout,
    name: &str,
    entry: &str,
    more: &[Resource],
) -> Option<Writer<'a>> {
    if !composites(s.fx) {
        return None;
    }
    let mut w = Writer::new(s, layout);
    w.header(name);
    w.splat_target_struct();
    w.tile_structs();
    let common = [
        Resource::SplatTarget,
        Resource::TileGrid,
        Resource::TileRecords,
        Resource::TileHist,
    ];
    for r in common.iter().chain(more) {
        w.line(registry::declaration(*r));
    }
    w.blank();
    w.tile_rect_fn();
    w.linear_entry(entry, "run", "tile_grid.runs", RUN_WORKGROUP);
    w.run_walk();
    Some(w)
}

/// Pass 2: count each run's sprites per tile.
pub fn tiles_bin_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Option<Module> {
    let mut w = run_pass(s, layout, "tiles_bin", BIN_ENTRY, &[])?;
    w.open("for (var ty = rect.y; ty <= rect.w; ty = ty + 1) {");
    w.open("for (var tx = rect.x; tx <= rect.z; tx = tx + 1) {");
    w.line("let h = (u32(ty) * tile_grid.tiles_x + u32(tx)) * tile_grid.runs + run;");
    w.line("tile_hist[h] = tile_hist[h] + 1u;");
    w.close();
    w.close();
    w.close();
    w.close();
    Some(w.finish("tiles_bin", BIN_ENTRY))
}

/// Pass 3: per tile, the runs' first indices within its list.
pub fn tiles_scan_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Option<Module> {
    let fx = s.fx;
    if !composites(fx) {
        return None;
    }
    let mut w = Writer::new(s, layout);
    w.header("tiles_scan");
    w.tile_structs();
    for r in [Resource::TileGrid, Resource::TileHist, Resource::TileLists] {
        w.line(registry::declaration(r));
    }
    w.blank();
    w.linear_entry(
        SCAN_ENTRY,
        "tile",
        "tile_grid.tiles_x * tile_grid.tiles_y",
        WORKGROUP,
    );
    w.line("var total = 0u;");
    w.line("let row = tile * tile_grid.runs;");
    w.open("for (var run = 0u; run < tile_grid.runs; run = run + 1u) {");
    w.line("let n = tile_hist[row + run];");
    w.line("tile_hist[row + run] = total;");
    w.line("total = total + n;");
    w.close();
    w.line("tile_lists[tile] = vec2<u32>(0u, total);");
    w.close();
    Some(w.finish("tiles_scan", SCAN_ENTRY))
}

/// Pass 4: the lists' places, one after another; the fallback's draw.
pub fn tiles_offsets_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Option<Module> {
    let fx = s.fx;
    if !composites(fx) {
        return None;
    }
    let mut w = Writer::new(s, layout);
    w.header("tiles_offsets");
    w.tile_structs();
    w.draw_args_struct();
    for r in [
        Resource::TileGrid,
        Resource::TileLists,
        Resource::TileState,
        Resource::TileDraw,
    ] {
        w.line(registry::declaration(r));
    }
    w.blank();
    w.line("// One invocation: the tiles' lists one after another.");
    w.line("@compute @workgroup_size(1)");
    w.open(format!("fn {OFFSETS_ENTRY}() {{"));
    w.line("var start = 0u;");
    w.line("var longest = 0u;");
    w.line("let tiles = tile_grid.tiles_x * tile_grid.tiles_y;");
    w.open("for (var tile = 0u; tile < tiles; tile = tile + 1u) {");
    w.line("let n = tile_lists[tile].y;");
    w.line("tile_lists[tile].x = start;");
    w.line("start = start + n;");
    w.line("longest = max(longest, n);");
    w.close();
    w.line("tile_state.pairs = start;");
    w.line("tile_state.longest = longest;");
    w.line("tile_state.overflow = select(0u, 1u, start > tile_grid.pair_room);");
    w.open("if (atomicLoad(&tile_state.large) == 0u && start <= tile_grid.pair_room) {");
    w.line("// Every sprite is composited: the quads draw none.");
    w.line("tile_draw.instance_count = 0u;");
    w.close();
    w.close();
    Some(w.finish("tiles_offsets", OFFSETS_ENTRY))
}

/// Pass 5: the pairs (each a sprite's draw position), each tile's list in
/// draw order.
pub fn tiles_emit_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Option<Module> {
    let more = [Resource::TileLists, Resource::TilePairs];
    let mut w = run_pass(s, layout, "tiles_emit", EMIT_ENTRY, &more)?;
    w.open("for (var ty = rect.y; ty <= rect.w; ty = ty + 1) {");
    w.open("for (var tx = rect.x; tx <= rect.z; tx = tx + 1) {");
    w.line("let tile = u32(ty) * tile_grid.tiles_x + u32(tx);");
    w.line("let h = tile * tile_grid.runs + run;");
    w.line("let at = tile_hist[h];");
    w.line("tile_hist[h] = at + 1u;");
    w.line("let k = tile_lists[tile].x + at;");
    w.open("if (k >= tile_grid.pair_room) {");
    w.line("// Past the pair buffer: the frame is drawn by the quads.");
    w.line("continue;");
    w.close();
    w.line("tile_pairs[k] = pos;");
    w.close();
    w.close();
    w.close();
    w.close();
    Some(w.finish("tiles_emit", EMIT_ENTRY))
}

/// The resolve: the composited tiles "over" the target.
pub fn tiles_resolve_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Option<Module> {
    let fx = s.fx;
    if !composites(fx) {
        return None;
    }
    let mut w = Writer::new(s, layout);
    w.header("tiles_resolve");
    w.splat_target_struct();
    w.line(registry::declaration(Resource::SplatTarget));
    w.line(registry::read_only_declaration(Resource::TileOut).unwrap_or_default());
    w.blank();
    w.line("// One triangle covering the target.");
    w.line("@vertex");
    w.open(format!(
        "fn {TILE_RESOLVE_VS}(@builtin(vertex_index) v: u32) -> @builtin(position) vec4<f32> {{"
    ));
    w.line("let uv = vec2<f32>(f32((v << 1u) & 2u), f32(v & 2u));");
    w.line("return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);");
    w.close();
    w.blank();
    w.line("@fragment");
    w.open(format!(
        "fn {TILE_RESOLVE_FS}(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {{"
    ));
    w.line("let px = vec2<u32>(frag.xy);");
    w.line("// Premultiplied colour and coverage; the blend composites it \"over\".");
    w.line("return tile_out[px.y * splat_target.width + px.x];");
    w.close();
    Some(w.finish("tiles_resolve", TILE_RESOLVE_VS))
}
