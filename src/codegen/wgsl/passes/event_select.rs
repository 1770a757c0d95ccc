//! Which births from events fit, when their records ask for more than the
//! slots the child system has free: the same ones in every run.
//!
//! Appending records and popping slots follows the order the GPU's threads
//! run in, so "the first births to find a slot" would differ from run to
//! run. Instead each birth's key (its random stream: seed, step, parent,
//! index within the event) orders them, and the births with the smallest
//! keys are kept, exactly as many as are free. Per sub-emitter, before its
//! births:
//!
//! 1. `event_select_N` (one invocation) compares the births asked for with
//!    the free slots. When they fit, every birth is kept and the passes
//!    below are dispatched with no workgroups.
//! 2. Three rounds of a histogram of the keys and a pick over it, a radix
//!    select: `event_hist1_N` counts the keys by their top 12 bits,
//!    `event_pick1_N` (one workgroup) finds the bucket where the count
//!    passes the free slots and how many of that bucket still fit;
//!    `event_hist2_N`/`event_pick2_N` do the same within it by the next
//!    12 bits, `event_hist3_N`/`event_pick3_N` by the last 8. Each pick
//!    clears the histogram as it reads it.
//!
//! The picks end with a threshold key: births below it are kept, and of
//! the births whose key is the threshold, as many as are still free. Equal
//! keys come from equal parents (a parent's key hashes its whole record),
//! so those births are the same particles, and which of them takes a slot
//! makes no difference. The particles are the same set in every run; their
//! slots may differ.

use super::super::*;
use super::events::{EventArg, HIST_BUCKETS, birth_key, event_args};
use crate::codegen::blocks::Block;
use crate::codegen::desc::ParticleLayout;
use crate::codegen::registry::Resource;

/// The select pass's entry point.
pub const EVENT_SELECT_ENTRY: &str = "event_select";
/// The histogram passes' entry point.
pub const EVENT_HIST_ENTRY: &str = "event_hist";
/// The pick passes' entry point.
pub const EVENT_PICK_ENTRY: &str = "event_pick";
/// Invocations of a pick's one workgroup.
const PICK: u32 = 256;
/// The picks, coarse to fine: each histogram's bucket is these bits of the
/// key (shift, mask), of the births whose higher bits the picks before
/// fixed.
pub const LEVELS: [(u32, u32); 3] = [(20, 4095), (8, 4095), (0, 255)];
const _: () = assert!(1 << 12 == HIST_BUCKETS && HIST_BUCKETS.is_multiple_of(PICK));

/// Before the births of this system's `SubEmitter` number `i`: all kept
/// when they fit, else the histograms and picks dispatched.
pub fn event_select_module(s: SystemRef<'_>, layout: &ParticleLayout, i: usize) -> Module {
    let e = s.fx.event_births[i].edge;
    let mut w = Writer::new(s, layout);
    let binds = [Resource::FreeList, Resource::Events, Resource::EventArgs];
    let pass = format!("event_select_{i}");
    w.header(&pass);
    w.alloc_structs(&binds);
    w.bindings(&binds);
    w.line("@compute @workgroup_size(1)");
    w.open(format!("fn {EVENT_SELECT_ENTRY}() {{"));
    w.line(format!(
        "let births = atomicLoad(&events.heads[{e}u].births);"
    ));
    w.line(format!("atomicStore(&events.heads[{e}u].births, 0u);"));
    w.line("let free = u32(max(atomicLoad(&free_list.count), 0));");
    let (births, hist, pick) = (
        event_args(e, EventArg::Births),
        event_args(e, EventArg::Histogram),
        event_args(e, EventArg::Pick),
    );
    w.open("if (births <= free) {");
    w.line("// Every one: below the largest key, or one of as many ties.");
    w.line(format!("events.heads[{e}u].threshold = 0xffffffffu;"));
    w.line(format!("events.heads[{e}u].ties = 0xffffffffu;"));
    w.line(format!("atomicStore(&events.heads[{e}u].tied, 0u);"));
    w.line(format!("event_args[{hist}u] = DispatchArgs(0u, 1u, 1u);"));
    w.line(format!("event_args[{pick}u] = DispatchArgs(0u, 1u, 1u);"));
    w.line("return;");
    w.close();
    w.line("// More than fit: the smallest keys are kept, `free` of them.");
    w.line(format!("events.heads[{e}u].quota = free;"));
    w.line(format!("events.heads[{e}u].bucket = 0u;"));
    w.line(format!("atomicStore(&events.heads[{e}u].tied, 0u);"));
    w.line(format!("event_args[{hist}u] = event_args[{births}u];"));
    w.line(format!("event_args[{pick}u] = DispatchArgs(1u, 1u, 1u);"));
    w.close();
    w.finish(&pass, EVENT_SELECT_ENTRY)
}

/// Pick `level` (1 to 3, [`LEVELS`])'s histogram of the births' keys of
/// `SubEmitter` number `i`: one invocation per (record, newborn index), as
/// the births.
pub fn event_hist_module(
    s: SystemRef<'_>,
    layout: &ParticleLayout,
    i: usize,
    level: u32,
) -> Module {
    let b = &s.fx.event_births[i];
    let edge = &s.events.edges[b.edge as usize];
    let e = b.edge;
    let mut w = Writer::new(s, layout);
    let binds = [Resource::Globals, Resource::Events];
    w.use_block(Block::Random);
    let pass = format!("event_hist{level}_{i}");
    w.header(&pass);
    w.globals_struct();
    w.alloc_structs(&binds);
    w.bindings(&binds);
    w.newborn_entry(EVENT_HIST_ENTRY, e, edge);
    w.line(format!("let key = {};", birth_key(e)));
    let (shift, mask) = LEVELS[level as usize - 1];
    let bucket = format!("(key >> {shift}u) & {mask}u");
    if level == 1 {
        w.line(format!("atomicAdd(&events.hist[{bucket}], 1u);"));
    } else {
        let (fixed, _) = LEVELS[level as usize - 2];
        w.line("// Only the births whose bits the picks before fixed.");
        w.open(format!(
            "if ((key >> {fixed}u) == events.heads[{e}u].bucket) {{"
        ));
        w.line(format!("atomicAdd(&events.hist[{bucket}], 1u);"));
        w.close();
    }
    w.close();
    w.finish(&pass, EVENT_HIST_ENTRY)
}

/// Pick `level` (1 to 3, [`LEVELS`]) of `SubEmitter` number `i`: the
/// bucket of the histogram where the births counted pass the quota of free
/// slots, and what of the quota is left in it (the bits fixed and the
/// quota the next pick refines; at the last, the threshold and its ties).
/// One workgroup; it clears the histogram for the next pick.
pub fn event_pick_module(
    s: SystemRef<'_>,
    layout: &ParticleLayout,
    i: usize,
    level: u32,
) -> Module {
    let e = s.fx.event_births[i].edge;
    let mut w = Writer::new(s, layout);
    let binds = [Resource::Events];
    let pass = format!("event_pick{level}_{i}");
    w.header(&pass);
    w.alloc_structs(&binds);
    w.bindings(&binds);
    let (shift, mask) = LEVELS[level as usize - 1];
    let each = (mask + 1) / PICK;
    let bits = (mask + 1).trailing_zeros();
    w.line(format!("const PICK: u32 = {PICK}u;"));
    w.line(format!("const EACH: u32 = {each}u;"));
    w.line("var<workgroup> sums: array<u32, PICK>;");
    w.blank();
    w.line("@compute @workgroup_size(PICK)");
    w.open(format!(
        "fn {EVENT_PICK_ENTRY}(@builtin(local_invocation_index) t: u32) {{"
    ));
    w.line("// This invocation's buckets, read and cleared.");
    w.line("var mine: array<u32, EACH>;");
    w.line("var total = 0u;");
    w.open("for (var j = 0u; j < EACH; j++) {");
    w.line("let c = atomicLoad(&events.hist[t * EACH + j]);");
    w.line("mine[j] = c;");
    w.line("total += c;");
    w.line("atomicStore(&events.hist[t * EACH + j], 0u);");
    w.close();
    w.line("sums[t] = total;");
    w.line("workgroupBarrier();");
    w.line("// An inclusive scan of the invocations' totals.");
    w.open("for (var d = 1u; d < PICK; d <<= 1u) {");
    w.line("let v = select(0u, sums[max(t, d) - d], t >= d);");
    w.line("workgroupBarrier();");
    w.line("sums[t] += v;");
    w.line("workgroupBarrier();");
    w.close();
    w.line("let before = sums[t] - total;");
    w.line(format!("let quota = events.heads[{e}u].quota;"));
    w.line("// The one invocation whose buckets the quota ends in.");
    w.open("if (before <= quota && quota < before + total) {");
    w.line("var c = before;");
    w.open("for (var j = 0u; j < EACH; j++) {");
    w.open("if (quota < c + mine[j]) {");
    w.line("let bucket = t * EACH + j;");
    let fixed = if level == 1 {
        "bucket".to_string()
    } else {
        format!("(events.heads[{e}u].bucket << {bits}u) | bucket")
    };
    if shift > 0 {
        w.line(format!("events.heads[{e}u].bucket = {fixed};"));
        w.line(format!("events.heads[{e}u].quota = quota - c;"));
    } else {
        w.line(format!("events.heads[{e}u].threshold = {fixed};"));
        w.line(format!("events.heads[{e}u].ties = quota - c;"));
    }
    w.line("return;");
    w.close();
    w.line("c += mine[j];");
    w.close();
    w.close();
    w.close();
    w.finish(&pass, EVENT_PICK_ENTRY)
}
