//! The neighbour grid, rebuilt every step as a counting sort, and the
//! `Neighbors` sums over it: `grid_count` (each live particle's cell and
//! its place in it), `grid_scan` and `grid_block_scan` (the cells' exclusive
//! sums, in blocks of [`SCAN_BLOCK`] cells, then over the blocks),
//! `grid_offsets` (the block's sum added to each cell's start),
//! `grid_scatter` (the slots in cell order), `grid_sort` and `grid_place`
//! (each cell's slots, and their positions, in slot order, so the sums add
//! in one order) and `neighbors` and `neighbors_then` (each particle, in
//! cell order, walks the 27 cells around its own; the second pass reads
//! the first's sums).
//!
//! No cell has a cap: a cell holds every particle counted into it, so an
//! overcrowded cell costs time, never a neighbour; a loop an adapter ends
//! early (llvmpipe's limit) is counted and fails the step. A table index
//! outside the bounds is a hash and may hold several cells: the loop takes
//! a particle only from the cell it lies in, so none is counted twice.

use super::super::*;
use super::range_guard;
use crate::codegen::desc::{AgeStorage, ParticleLayout};
use crate::codegen::registry::{self, Resource};
use crate::ir::{AttrRole, Integrator, Neighbors, SCAN_BLOCK};

/// The grid's geometry as constants, and the cell helpers.
fn grid_consts(w: &mut Writer<'_>, n: &Neighbors) {
    let [x, y, z] = n.min;
    let [dx, dy, dz] = n.dims;
    w.line(format!(
        "const GRID_MIN: vec3<f32> = vec3<f32>({}, {}, {});",
        lit(x),
        lit(y),
        lit(z)
    ));
    w.line(format!("const GRID_RADIUS: f32 = {};", lit(n.radius)));
    w.line(format!(
        "const GRID_DIMS: vec3<u32> = vec3<u32>({dx}u, {dy}u, {dz}u);"
    ));
    w.line(format!("const GRID_CELLS: u32 = {}u;", n.cells()));
    w.blank();
    w.use_block(crate::codegen::blocks::Block::Grid);
}

fn grid(s: SystemRef<'_>) -> &Neighbors {
    s.fx.neighbors
        .as_ref()
        .expect("grid passes are planned only for a system with `Neighbors`")
}

/// A per-slot pass over the state: its header, particle struct, the
/// bindings it writes and those it only reads (declared read-only), and
/// the grid's constants.
fn per_slot_start<'a>(
    s: SystemRef<'a>,
    layout: &'a ParticleLayout,
    pass: &str,
    writes: &[Resource],
    reads: &[Resource],
) -> Writer<'a> {
    let mut w = Writer::new(s, layout);
    w.header(pass);
    w.particle_struct();
    w.globals_struct();
    if reads.contains(&Resource::Params) {
        w.params_struct();
    }
    for r in reads {
        if *r == Resource::Params && s.fx.params.is_empty() {
            continue;
        }
        w.line(registry::read_only_declaration(*r).unwrap_or_else(|| registry::declaration(*r)));
    }
    w.alloc_structs(writes);
    w.bindings(writes);
    grid_consts(&mut w, grid(s));
    w
}

/// A per-slot pass that, for each live particle `p` at `slot`, finds its
/// cell `cell` and writes `body` (what each per-slot grid pass does with
/// it; `body` is given the position's field of `p`).
fn per_live_cell(
    s: SystemRef<'_>,
    layout: &ParticleLayout,
    pass: &str,
    (writes, reads): (&[Resource], &[Resource]),
    body: impl FnOnce(&mut Writer<'_>, &str),
) -> Module {
    let mut w = per_slot_start(s, layout, pass, writes, reads);
    let (lane, pos) = (w.lifetime_lane(), w.position_lane());
    w.entry_point(pass, "slot", range_guard(s.fx));
    w.line("let p = &src[slot];");
    w.open(format!("if (!(p.{lane} > 0.0)) {{"));
    w.line("return;");
    w.close();
    w.line(format!("let cell = grid_bucket(grid_cell(p.{pos}));"));
    body(&mut w, &pos);
    w.close();
    w.finish(pass, pass)
}

/// Each live particle counted into its cell; its place there kept.
pub fn grid_count_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Module {
    let reads = [Resource::Globals, Resource::StateCurrent];
    let writes = [Resource::GridCounts, Resource::GridRanks];
    per_live_cell(s, layout, "grid_count", (&writes, &reads), |w, _| {
        w.line("grid_ranks[slot] = atomicAdd(&grid_counts[cell], 1u);")
    })
}

/// The workgroup's inclusive scan of `v` over its 256 invocations
/// (Hillis and Steele in workgroup memory); every invocation calls it.
fn workgroup_scan(w: &mut Writer<'_>) {
    w.line(format!("var<workgroup> scan: array<u32, {WORKGROUP}>;"));
    w.blank();
    w.line("// The sum of `v` over invocations 0..=t (every invocation calls it).");
    w.open("fn inclusive_scan(t: u32, v: u32) -> u32 {");
    w.line("scan[t] = v;");
    w.line("workgroupBarrier();");
    w.open(format!(
        "for (var step = 1u; step < {WORKGROUP}u; step = step * 2u) {{"
    ));
    w.line("let add = select(0u, scan[t - step], t >= step);");
    w.line("workgroupBarrier();");
    w.line("scan[t] = scan[t] + add;");
    w.line("workgroupBarrier();");
    w.close();
    w.line("return scan[t];");
    w.close();
    w.blank();
}

const PER_INVOCATION: u32 = SCAN_BLOCK / WORKGROUP;

/// Each block of `SCAN_BLOCK` cells: its cells' exclusive sums and its
/// total; the counts are zeroed as they are read, ready for the next step.
pub fn grid_scan_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Module {
    let mut w = Writer::new(s, layout);
    let binds = [
        Resource::GridCounts,
        Resource::GridStarts,
        Resource::GridBlocks,
    ];
    w.header("grid_scan");
    w.bindings(&binds);
    w.line(format!("const GRID_CELLS: u32 = {}u;", grid(s).cells()));
    w.line(format!("const PER_INVOCATION: u32 = {PER_INVOCATION}u;"));
    workgroup_scan(&mut w);
    w.line(format!("@compute @workgroup_size({WORKGROUP})"));
    w.open("fn grid_scan(@builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) t: u32) {");
    w.line("// Two dimensions, so a dispatch can pass the 65535-workgroup limit.");
    w.line("let block = group.x + group.y * groups.x;");
    w.line(format!(
        "let first = block * {SCAN_BLOCK}u + t * PER_INVOCATION;"
    ));
    w.line("var counts: array<u32, PER_INVOCATION>;");
    w.line("var total = 0u;");
    w.open("for (var i = 0u; i < PER_INVOCATION; i = i + 1u) {");
    w.line("let c = first + i;");
    w.open("if (c < GRID_CELLS) {");
    w.line("counts[i] = atomicExchange(&grid_counts[c], 0u);");
    w.close();
    w.line("total = total + counts[i];");
    w.close();
    w.line("let inclusive = inclusive_scan(t, total);");
    w.line("var start = inclusive - total;");
    w.open("for (var i = 0u; i < PER_INVOCATION; i = i + 1u) {");
    w.line("let c = first + i;");
    w.open("if (c < GRID_CELLS) {");
    w.line("grid_starts[c] = start;");
    w.close();
    w.line("start = start + counts[i];");
    w.close();
    w.open(format!("if (t == {}u) {{", WORKGROUP - 1));
    w.open(
        "if (block * {SCAN_BLOCK}u < GRID_CELLS) {"
            .replace("{SCAN_BLOCK}", &SCAN_BLOCK.to_string()),
    );
    w.line("grid_blocks[block] = inclusive;");
    w.close();
    w.close();
    w.close();
    w.finish("grid_scan", "grid_scan")
}

/// One workgroup: the blocks' totals turned into their exclusive sums, and
/// the grand total written one past the last cell's start.
pub fn grid_block_scan_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Module {
    let n = grid(s);
    let mut w = Writer::new(s, layout);
    let binds = [Resource::GridStarts, Resource::GridBlocks];
    w.header("grid_block_scan");
    w.bindings(&binds);
    w.line(format!("const GRID_CELLS: u32 = {}u;", n.cells()));
    w.line(format!("const BLOCKS: u32 = {}u;", n.blocks()));
    w.line(format!(
        "const PER_INVOCATION: u32 = {}u;",
        n.blocks().div_ceil(WORKGROUP)
    ));
    workgroup_scan(&mut w);
    w.line(format!("@compute @workgroup_size({WORKGROUP})"));
    w.open("fn grid_block_scan(@builtin(local_invocation_index) t: u32) {");
    w.line("let first = t * PER_INVOCATION;");
    w.line("var total = 0u;");
    w.open("for (var i = 0u; i < PER_INVOCATION; i = i + 1u) {");
    w.open("if (first + i < BLOCKS) {");
    w.line("total = total + grid_blocks[first + i];");
    w.close();
    w.close();
    w.line("let inclusive = inclusive_scan(t, total);");
    w.line("var start = inclusive - total;");
    w.open("for (var i = 0u; i < PER_INVOCATION; i = i + 1u) {");
    w.open("if (first + i < BLOCKS) {");
    w.line("let b = grid_blocks[first + i];");
    w.line("grid_blocks[first + i] = start;");
    w.line("start = start + b;");
    w.close();
    w.close();
    w.open(format!("if (t == {}u) {{", WORKGROUP - 1));
    w.line("grid_starts[GRID_CELLS] = inclusive;");
    w.close();
    w.close();
    w.finish("grid_block_scan", "grid_block_scan")
}

/// Each cell's start made global: its block's exclusive sum added.
pub fn grid_offsets_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Module {
    let mut w = Writer::new(s, layout);
    w.header("grid_offsets");
    w.line(registry::declaration(Resource::GridStarts));
    w.line(registry::read_only_declaration(Resource::GridBlocks).unwrap_or_default());
    w.blank();
    w.line(format!("const GRID_CELLS: u32 = {}u;", grid(s).cells()));
    w.entry_point("grid_offsets", "c", "GRID_CELLS");
    w.line(format!(
        "grid_starts[c] = grid_starts[c] + grid_blocks[c / {SCAN_BLOCK}u];"
    ));
    w.close();
    w.finish("grid_offsets", "grid_offsets")
}

/// Each live particle's slot written at its cell's start plus its rank.
pub fn grid_scatter_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Module {
    let reads = [
        Resource::Globals,
        Resource::StateCurrent,
        Resource::GridStarts,
        Resource::GridRanks,
    ];
    let writes = [Resource::GridOrder];
    per_live_cell(s, layout, "grid_scatter", (&writes, &reads), |w, _| {
        w.line("grid_order[grid_starts[cell] + grid_ranks[slot]] = slot;")
    })
}

/// Each live slot's place in cell order, its cell's slots in slot order:
/// its cell's start plus the count of the slots `grid_scatter` put in the
/// cell that are smaller than it (kept in `grid_ranks`, whose atomic ranks
/// are spent). The atomic adds of `grid_count` give places in thread
/// order, which varies from run to run; in slot order the sums add their
/// terms in the same order every run, so one file and seed give the same
/// particles. Each invocation reads its own cell once, so a crowded cell
/// costs each of its particles one pass over it (no invocation sorts a
/// whole cell).
pub fn grid_sort_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Module {
    let reads = [
        Resource::Globals,
        Resource::StateCurrent,
        Resource::GridStarts,
    ];
    let writes = [Resource::Counters, Resource::GridOrder, Resource::GridRanks];
    per_live_cell(s, layout, "grid_sort", (&writes, &reads), |w, _| {
        w.line("let hi = grid_starts[cell + 1u];");
        w.line("var place = grid_starts[cell];");
        w.line("var j = grid_starts[cell];");
        w.open("for (; j < hi; j = j + 1u) {");
        w.line("place = place + select(0u, 1u, grid_order[j] < slot);");
        w.close();
        w.line("grid_ranks[slot] = place;");
        cut_check(w, "j < hi");
    })
}

/// Counts this invocation in `neighbors_cut` when `cut` holds: its loop
/// ended before its cell did (an adapter's loop limit; no GPU has one, but
/// llvmpipe stops every loop of an invocation after 65535 iterations).
fn cut_check(w: &mut Writer<'_>, cut: &str) {
    w.line("// The adapter ended a loop early (llvmpipe's limit): the step fails.");
    w.open(format!("if ({cut}) {{"));
    w.line("atomicAdd(&counters.neighbors_cut, 1u);");
    w.close();
}

/// Each live slot, and its position, written at its place in cell order.
pub fn grid_place_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Module {
    let reads = [
        Resource::Globals,
        Resource::StateCurrent,
        Resource::GridRanks,
    ];
    let writes = [Resource::GridOrder, Resource::GridPositions];
    per_live_cell(s, layout, "grid_place", (&writes, &reads), |w, pos| {
        w.line("let place = grid_ranks[slot];");
        w.line("grid_order[place] = slot;");
        w.line(format!("grid_positions[place] = vec4<f32>(p.{pos}, 0.0);"));
    })
}

/// The name of the sums' pass `pass`: `neighbors`, then `neighbors_then`.
pub fn neighbors_pass_name(pass: usize) -> &'static str {
    ["neighbors", "neighbors_then"][pass]
}

/// The sums of pass `pass` (`sums`, then `then`): invocation `i` takes
/// the `i`-th particle in cell order (so neighbouring invocations read
/// neighbouring cells), and adds each sum's term for every other particle
/// closer than the radius in the 27 cells around its own. A later pass
/// reads the earlier passes' sums, of both particles, from the same
/// buffer it writes its own into (other places of it).
pub fn neighbors_module(s: SystemRef<'_>, layout: &ParticleLayout, pass: usize) -> Module {
    let n = grid(s);
    let name = neighbors_pass_name(pass);
    let range = n.pass(pass);
    let reads = [
        Resource::Globals,
        Resource::Params,
        Resource::StateCurrent,
        Resource::GridStarts,
        Resource::GridOrder,
        Resource::GridPositions,
    ];
    let writes = [Resource::Counters, Resource::NeighborSums];
    let mut w = per_slot_start(s, layout, name, &writes, &reads);
    let k = n.sums.len();
    w.line(format!("const NEIGHBOR_SUMS: u32 = {k}u;"));
    w.neighbor_sums_bound = true;
    w.line(format!(
        "const RADIUS2: f32 = {};",
        lit(n.radius * n.radius)
    ));
    w.blank();
    w.entry_point(name, "i", "grid_starts[GRID_CELLS]");
    w.line("let slot = grid_order[i];");
    w.line("let p = src[slot];");
    let vel = if s.fx.integrator == Integrator::Verlet {
        VelLanes::PreviousPosition
    } else {
        VelLanes::Velocity
    };
    w.load_particle(vel, AgeStorage::Age);
    let sums = &n.sums[range.clone()];
    let roots: Vec<_> = sums.iter().map(|x| x.expr).collect();
    w.ensure_values(&roots);
    for (j, sum) in sums.iter().enumerate() {
        w.line(format!("var sum{j} = {}(0.0);", sum.ty.wgsl()));
    }
    // This particle's sums of earlier passes, read once (not once a
    // neighbour: the loop's loads of a buffer it writes are not hoisted).
    let mut own = std::collections::BTreeSet::new();
    crate::ir::walk::each(&s.fx.exprs, &s.fx.values, &roots, |e| {
        if let crate::ir::ExprKind::Builtin(crate::ir::Builtin::NeighborSum(k)) = e.kind {
            own.insert(k);
        }
    });
    for k in &own {
        w.line(format!(
            "let own_sum{k} = neighbor_sums[slot * NEIGHBOR_SUMS + {k}u];"
        ));
    }
    w.own_sums_hoisted = true;
    w.line("let home = grid_cell(a_position);");
    w.line("var cut = false;");
    w.line("var dz = -1;");
    w.open("for (; dz <= 1; dz = dz + 1) {");
    w.open("for (var dy = -1; dy <= 1; dy = dy + 1) {");
    w.line("let row = home + vec3<i32>(0, dy, dz);");
    w.line("// Three cells along x inside the bounds are one run of the order (their");
    w.line("// table indices follow each other); elsewhere each cell is a run.");
    w.line("let whole = all(row.yz >= vec2<i32>(0)) && all(vec2<u32>(row.yz) < GRID_DIMS.yz) && row.x >= 1 && u32(row.x) + 1u < GRID_DIMS.x;");
    w.line("let runs = select(3, 1, whole);");
    w.line("let wide = select(0, 2, whole);");
    w.open("for (var r = 0; r < runs; r = r + 1) {");
    w.line("let first = row + vec3<i32>(select(r - 1, -1, whole), 0, 0);");
    w.line("let bucket = grid_bucket(first);");
    w.line("let end = grid_starts[bucket + u32(wide) + 1u];");
    w.line("var j = grid_starts[bucket];");
    w.open("for (; j < end; j = j + 1u) {");
    w.line("// The candidates' positions lie in a row in cell order; the other");
    w.line("// particle's slot and state are read only for a neighbour.");
    w.line("let o_position = grid_positions[j].xyz;");
    w.line("let offset = o_position - a_position;");
    w.line("let d2 = dot(offset, offset);");
    w.line("let oc = grid_cell(o_position);");
    w.line("// Not itself (its place `i`), within the radius, and from the run's");
    w.line("// cells (a hashed bucket may hold other cells' particles too).");
    w.open("if (j == i || d2 >= RADIUS2 || any(oc.yz != first.yz) || oc.x < first.x || oc.x > first.x + wide) {");
    w.line("continue;");
    w.close();
    w.line("let o = grid_order[j];");
    w.line("let q = &src[o];");
    w.line("let distance = sqrt(d2);");
    for (j, sum) in sums.iter().enumerate() {
        let start = w.out.len();
        let term = w.expr(sum.expr);
        w.line(format!("sum{j} = sum{j} + {term};"));
        w.regions.push(Region {
            range: start..w.out.len(),
            node: n.name.clone(),
            span: n.span,
        });
    }
    w.close();
    w.line("cut = cut || j < end;");
    w.close();
    w.close();
    w.close();
    // An outer loop ended early by the limit leaves `dz` short.
    cut_check(&mut w, "cut || dz <= 1");
    for (j, sum) in sums.iter().enumerate() {
        let at = range.start + j;
        let pad = match sum.ty.width() {
            4 => format!("sum{j}"),
            1 => format!("vec4<f32>(sum{j}, 0.0, 0.0, 0.0)"),
            2 => format!("vec4<f32>(sum{j}, 0.0, 0.0)"),
            _ => format!("vec4<f32>(sum{j}, 0.0)"),
        };
        w.line(format!(
            "neighbor_sums[slot * NEIGHBOR_SUMS + {at}u] = {pad};"
        ));
    }
    w.close();
    w.finish(name, name)
}

impl Writer<'_> {
    /// `other.NAME` inside the neighbour loop: read from the other
    /// particle `q` (its position is `o_position`; under Verlet its
    /// velocity from the previous position it stores).
    pub(crate) fn other_attr(&self, a: crate::ir::Handle<crate::ir::Attribute>) -> String {
        let attr = &self.fx.attributes[a];
        let role = attr.role;
        let field = self
            .layout
            .fields
            .iter()
            .find(|f| f.name == attr.name)
            .expect("every attribute a sum reads is stored");
        let read = format!(
            "q.l{}.{}",
            field.lane,
            crate::codegen::layout::swizzle(field.component, field.ty.width())
        );
        match role {
            AttrRole::Position => "o_position".into(),
            AttrRole::Velocity if self.fx.integrator == Integrator::Verlet => {
                format!("((o_position - {read}) / globals.dt_prev)")
            }
            _ => read,
        }
    }

    /// `NODE.NAME` in the update: sum `k` of this slot. In the birth
    /// pass's Verlet start (forces at birth, before this step's grid
    /// exists) a newborn has no neighbours yet: zero.
    pub(crate) fn neighbor_sum(&self, k: u32, ty: crate::ir::Ty) -> String {
        if !self.neighbor_sums_bound {
            return super::super::expr::konst([0.0; 4], ty);
        }
        let comps = &"xyzw"[..ty.width()];
        if self.own_sums_hoisted {
            return format!("own_sum{k}.{comps}");
        }
        format!("neighbor_sums[slot * NEIGHBOR_SUMS + {k}u].{comps}")
    }

    /// `other.NODE.NAME` inside the neighbour loop: the other particle
    /// `o`'s sum `k`, of an earlier pass.
    pub(crate) fn other_sum(&self, k: u32, ty: crate::ir::Ty) -> String {
        let comps = &"xyzw"[..ty.width()];
        format!("neighbor_sums[o * NEIGHBOR_SUMS + {k}u].{comps}")
    }

    /// The update's read of the sums: their binding and count.
    pub(crate) fn neighbor_sums_binding(&mut self) {
        if let Some(n) = &self.fx.neighbors {
            let k = n.sums.len();
            self.line(registry::read_only_declaration(Resource::NeighborSums).unwrap_or_default());
            self.line(format!("const NEIGHBOR_SUMS: u32 = {k}u;"));
            self.blank();
            self.neighbor_sums_bound = true;
        }
    }
}
