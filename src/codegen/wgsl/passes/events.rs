//! Events and sub-emitters on the GPU: where the update pass records a
//! parent's events, and the passes that turn them into births.
//!
//! Each `SubEmitter` owns one [`EventHead`](crate::structs::EventHead) of
//! the registry's `Events` buffer and a range of its records, one per slot
//! of its parent (a parent records at most one event of a sub-emitter a
//! step: it dies once, a contact fires once, a continuous trigger records
//! one count). The update pass appends a record where the event happens:
//! the parent's slot, how many newborns it gives (drawn there, keyed by
//! seed, step and the parent), and the parent's position and age,
//! velocity and lifetime, and author attributes, one `vec4` each, as its
//! [`RecordLayout`] says. After the update, `event_prepare` (one
//! invocation) counts the events, writes the births' indirect dispatch (in
//! `EventArgs`) and clears the count for the next step; then for each
//! sub-emitter, [`super::event_select`] chooses which births fit when more
//! are asked for than slots are free, and `event_birth_N` runs one
//! invocation per (record, newborn index), pops a slot off the GPU free
//! list for each birth chosen and runs the node's `init`. No CPU round
//! trip.
//!
//! A newborn's random numbers are keyed by (seed, step, parent, index
//! within the event), never by where its record landed, so one seed gives
//! one set of particles whatever order the events were appended in; the
//! births kept when they overflow are chosen by the same key. The parent
//! is known by a hash of its state (position, age, velocity, lifetime),
//! not by its slot: the GPU free list hands slots out in thread order, so a
//! slot differs from run to run where the state does not.

use super::super::*;
use crate::codegen::blocks::Block;
use crate::codegen::desc::ParticleLayout;
use crate::codegen::registry::Resource;
use crate::ir::{EventBirth, EventEdge, MAX_SUB_EMITTERS, RecordLayout, SubEmitter, Trigger};

/// The event-prepare pass's entry point.
pub const EVENT_PREPARE_ENTRY: &str = "event_prepare";
/// The event-birth passes' entry point.
pub const EVENT_BIRTH_ENTRY: &str = "event_birth";
/// Buckets of the histogram the choice of births that fit counts keys in
/// (a key's 12 bits at each of its two picks).
pub const HIST_BUCKETS: u32 = 4096;
/// Bytes of the `Events` buffer before the records: one
/// [`EventHead`](crate::structs::EventHead) per sub-emitter the effect may
/// have, then the histogram.
pub const HEADS_BYTES: u64 = (MAX_SUB_EMITTERS * std::mem::size_of::<crate::structs::EventHead>())
    as u64
    + HIST_BUCKETS as u64 * 4;
/// Entries of `EventArgs` per sub-emitter: its births', its histograms'
/// and its picks' workgroup counts ([`event_args`]).
pub const EVENT_ARGS_PER_EDGE: u32 = 3;

/// What an entry of `EventArgs` dispatches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventArg {
    /// The births (one invocation per record and newborn index).
    Births = 0,
    /// A histogram of the births' keys (as many invocations).
    Histogram = 1,
    /// A pick over the histogram (one workgroup, or none).
    Pick = 2,
}

/// The entry of `EventArgs` that dispatches `arg` of sub-emitter `edge`.
pub fn event_args(edge: u32, arg: EventArg) -> u32 {
    edge * EVENT_ARGS_PER_EDGE + arg as u32
}

/// Bytes of an effect's `Events` buffer, which all its systems share (0:
/// the effect has no sub-emitter).
pub fn events_bytes(events: &crate::ir::EventLayout) -> u64 {
    if events.edges.is_empty() {
        return 0;
    }
    HEADS_BYTES + events.record_vec4s() * 16
}

/// Bytes of the `EventArgs` buffer (every sub-emitter the effect may have).
pub fn event_args_bytes() -> u64 {
    (MAX_SUB_EMITTERS as u64)
        * EVENT_ARGS_PER_EDGE as u64
        * std::mem::size_of::<crate::structs::DispatchArgs>() as u64
}

impl Writer<'_> {
    /// The `Events` buffer's struct and constants (after `EventHead`).
    pub(crate) fn events_struct(&mut self) {
        self.gpu_struct::<crate::structs::EventHead>();
        self.line("// Heads of the effect's sub-emitters, the histogram their births are");
        self.line("// chosen by when they overflow, then their records.");
        self.open("struct Events {");
        self.line(format!("heads: array<EventHead, {MAX_SUB_EMITTERS}>,"));
        self.line(format!("hist: array<atomic<u32>, {HIST_BUCKETS}>,"));
        self.line("records: array<vec4<f32>>,");
        self.close();
        self.blank();
    }

    /// The functions the update pass records events with, one per
    /// sub-emitter (the pass's step calls them where events happen).
    pub(crate) fn record_event_fns(&mut self) {
        self.use_block(Block::Random);
        let record = &self.fx.record;
        let vec4s = record.vec4s();
        self.line("// A particle's identity for its events' random numbers: a hash of");
        self.line("// the bits of its record (position, age, velocity, lifetime and its");
        self.line("// attributes). Two runs give a particle the same state but maybe not");
        self.line("// the same slot; equal keys mean equal parents.");
        let params: Vec<String> = (1..vec4s).map(|k| format!("r{k}: vec4<f32>")).collect();
        self.open(format!("fn particle_key({}) -> u32 {{", params.join(", ")));
        self.line("var h = pcg(bitcast<u32>(r1.x));");
        for k in 1..vec4s {
            for c in ["x", "y", "z", "w"] {
                if (k, c) != (1, "x") {
                    self.line(format!("h = pcg(h ^ bitcast<u32>(r{k}.{c}));"));
                }
            }
        }
        self.line("return h;");
        self.close();
        self.blank();
        for s in &self.fx.sub_emitters {
            self.line(format!(
                "// SubEmitter `{}`: one event of the particle in `slot`.",
                s.name.escape_default()
            ));
            let edge = &self.events.edges[s.edge as usize];
            let (cap, base, n) = (edge.capacity, edge.base, edge.vec4s);
            let e = s.edge;
            let mut params = vec![
                "slot: u32".to_string(),
                "key: u32".to_string(),
                "count: u32".to_string(),
            ];
            params.extend((1..vec4s).map(|k| format!("r{k}: vec4<f32>")));
            self.open(format!("fn record_event_{e}({}) {{", params.join(", ")));
            self.line(format!("let i = atomicAdd(&events.heads[{e}u].count, 1u);"));
            self.line("// Past the capacity: counted dropped by `event_prepare`.");
            self.open(format!("if (i >= {cap}u) {{"));
            self.line("return;");
            self.close();
            self.line(format!("atomicAdd(&events.heads[{e}u].births, count);"));
            self.line(format!("let r = {base}u + i * {n}u;"));
            self.line(format!(
                "events.records[r + {}u] = vec4<f32>(bitcast<f32>(slot), bitcast<f32>(count), bitcast<f32>(key), 0.0);",
                RecordLayout::HEADER
            ));
            for k in 1..vec4s {
                self.line(format!("events.records[r + {k}u] = r{k};"));
            }
            self.close();
            self.blank();
        }
    }

    /// The record's `vec4`s after the header, packed from the particle's
    /// locals as the system's [`RecordLayout`] says.
    fn record_args(&self) -> Vec<String> {
        let record = &self.fx.record;
        (1..record.vec4s())
            .map(|k| {
                let fields = record.in_vec4(k);
                let mut parts = Vec::new();
                let mut width = 0;
                for f in fields {
                    let h = self
                        .fx
                        .attributes
                        .find(|a| a.name == f.name)
                        .expect("a record holds attributes of its system");
                    parts.push(self.attr_name(h));
                    width = f.at.first as usize + f.ty.width();
                }
                if width == 4 && parts.len() == 1 {
                    return parts.remove(0);
                }
                parts.extend((width..4).map(|_| "0.0".to_string()));
                format!("vec4<f32>({})", parts.join(", "))
            })
            .collect()
    }

    /// Records the events `fires` selects at this point of the step, from
    /// the particle's locals. The sub-emitters' `when` values must have
    /// been written at an enclosing scope ([`Self::event_roots`]).
    pub(crate) fn record_events(&mut self, fires: impl Fn(&Trigger) -> bool) {
        let subs: Vec<SubEmitter> = self
            .fx
            .sub_emitters
            .iter()
            .filter(|s| fires(&s.on))
            .cloned()
            .collect();
        if subs.is_empty() {
            return;
        }
        self.use_block(Block::Random);
        let args = self.record_args();
        // The parent's identity for random numbers: its state's bits, not
        // its slot (the GPU free list hands slots out in thread order).
        self.line(format!(
            "let ev_parent = particle_key({});",
            args.join(", ")
        ));
        let args = args.join(", ");
        for s in subs {
            let e = s.edge;
            self.line(format!("// SubEmitter `{}`", s.name.escape_default()));
            self.open("{");
            self.line(format!(
                "let ev_key = stream_key(globals.seed ^ {}u, globals.step, ev_parent);",
                event_salt(e as usize)
            ));
            let (lo, hi) = s.count;
            let count = if lo == hi {
                format!("{lo}u")
            } else {
                format!(
                    "{lo}u + min(u32(rand01(ev_key, 0u) * {}.0), {}u)",
                    hi - lo + 1,
                    hi - lo
                )
            };
            let mut cond = match &s.on {
                Trigger::Continuous { rate, most } => {
                    // rate * dt events on average: rounded down, plus one
                    // with the fraction's probability.
                    self.line(format!(
                        "let ev_n = min(u32(floor({} * globals.dt + rand01(ev_key, 1u))), {}u);",
                        lit(*rate),
                        most
                    ));
                    self.line(format!("let ev_count = ev_n * ({count});"));
                    "ev_count > 0u".to_string()
                }
                _ => {
                    self.line(format!("let ev_count = {count};"));
                    String::new()
                }
            };
            if let Some(w) = s.when {
                let w = self.expr(w);
                cond = if cond.is_empty() {
                    w
                } else {
                    format!("{cond} && ({w})")
                };
            }
            if cond.is_empty() {
                self.line(format!(
                    "record_event_{e}(slot, ev_parent, ev_count, {args});"
                ));
            } else {
                self.open(format!("if ({cond}) {{"));
                self.line(format!(
                    "record_event_{e}(slot, ev_parent, ev_count, {args});"
                ));
                self.close();
            }
            self.close();
        }
    }

    /// The expressions the events recorded at a site read (their `when`),
    /// to be written at the site's enclosing scope.
    pub(crate) fn event_roots(
        &self,
        fires: impl Fn(&Trigger) -> bool,
    ) -> Vec<crate::ir::Handle<crate::ir::Expr>> {
        self.fx
            .sub_emitters
            .iter()
            .filter(|s| fires(&s.on))
            .filter_map(|s| s.when)
            .collect()
    }
}

/// Salt of sub-emitter `e`'s random streams, apart from the particles'.
fn event_salt(e: usize) -> u32 {
    0x6a09_e667u32.wrapping_add((e as u32).wrapping_mul(0x9e37_79b9))
}

/// The key of the birth of sub-emitter `e` from the record whose parent
/// key is `parent_key`, newborn `k` of it: its random stream, and what the
/// births that fit are chosen by (the smallest keys).
pub(super) fn birth_key(e: u32) -> String {
    format!(
        "stream_key(globals.seed ^ {}u, globals.step, pcg(parent_key) ^ k)",
        event_salt(e as usize)
    )
}

/// Before this system's event births: caps each of its sub-emitters'
/// counts, counts events and those dropped, writes the births' dispatches
/// and clears the counts for the parents' next records.
pub fn event_prepare_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Module {
    let fx = s.fx;
    let mut w = Writer::new(s, layout);
    let binds = [Resource::Counters, Resource::Events, Resource::EventArgs];
    w.header("event_prepare");
    w.alloc_structs(&binds);
    w.bindings(&binds);
    w.line(format!("const WORKGROUP: u32 = {WORKGROUP}u;"));
    w.blank();
    w.line("@compute @workgroup_size(1)");
    w.open(format!("fn {EVENT_PREPARE_ENTRY}() {{"));
    for b in &fx.event_births {
        let (e, edge) = (b.edge, &s.events.edges[b.edge as usize]);
        w.line(format!("// SubEmitter `{}`", b.name.escape_default()));
        w.open("{");
        w.line(format!(
            "let total = atomicLoad(&events.heads[{e}u].count);"
        ));
        w.line(format!("let n = min(total, {}u);", edge.capacity));
        w.line(format!("atomicStore(&events.heads[{e}u].count, 0u);"));
        w.line(format!("events.heads[{e}u].n = n;"));
        w.line("atomicAdd(&counters.events, n);");
        w.line("atomicAdd(&counters.events_dropped, total - n);");
        w.line(format!(
            "let groups = (n * {}u + WORKGROUP - 1u) / WORKGROUP;",
            edge.per
        ));
        let a = event_args(e, EventArg::Births);
        w.line(format!("event_args[{a}u].x = min(groups, 65535u);"));
        w.line(format!(
            "event_args[{a}u].y = select(1u, (groups + 65534u) / 65535u, groups > 65535u);"
        ));
        w.line(format!("event_args[{a}u].z = 1u;"));
        w.close();
    }
    w.close();
    w.finish("event_prepare", EVENT_PREPARE_ENTRY)
}

/// The births of this system's `SubEmitter` number `i` (in
/// [`crate::ir::System::event_births`]): one invocation per (record, newborn index),
/// into the buffer the step's simulation wrote.
pub fn event_birth_module(s: SystemRef<'_>, layout: &ParticleLayout, i: usize) -> Module {
    let fx = s.fx;
    let b = &fx.event_births[i];
    let edge = &s.events.edges[b.edge as usize];
    let mut w = Writer::new(s, layout);
    let binds = vec![
        Resource::Globals,
        Resource::Params,
        Resource::StateNext,
        Resource::Counters,
        Resource::FreeList,
        Resource::Events,
    ];
    w.use_block(Block::FreeListBirth);
    w.use_block(Block::Random);
    w.use_block(Block::Spawn);
    let pass = format!("event_birth_{i}");
    w.header(&pass);
    w.particle_struct();
    w.globals_struct();
    w.params_struct();
    w.alloc_structs(&binds);
    w.bindings(&binds);
    let trail = w.trail_binding(false);
    let e = b.edge;
    w.newborn_entry(EVENT_BIRTH_ENTRY, e, edge);
    w.line("// Keyed by the parent and the newborn's index within its event.");
    w.line(format!("let rng = {};", birth_key(e)));
    w.line("// Kept when its key is below the threshold `event_select` chose, or");
    w.line("// one of as many at it as still fit (equal keys: equal newborns).");
    w.line(format!("let threshold = events.heads[{e}u].threshold;"));
    w.line("let kept = rng < threshold || (rng == threshold");
    w.line(format!(
        "    && atomicAdd(&events.heads[{e}u].tied, 1u) < events.heads[{e}u].ties);"
    ));
    w.open("if (!kept) {");
    w.line("atomicAdd(&counters.dropped, 1u);");
    w.line("return;");
    w.close();
    w.line("let target_slot = pop_slot();");
    w.line("dst[target_slot] = sub_spawn(rng, r);");
    if trail.is_some() {
        w.line(format!(
            "let born_at = vec4<f32>(dst[target_slot].{}, 1.0);",
            w.position_lane()
        ));
        w.open("for (var t = 0u; t < TRAIL_LENGTH; t++) {");
        w.line("trail[target_slot * TRAIL_LENGTH + t] = born_at;");
        w.close();
    }
    w.close();
    w.blank();
    w.sub_spawn_fn(b, edge.vec4s);
    w.finish(&pass, EVENT_BIRTH_ENTRY)
}

impl Writer<'_> {
    /// The entry point of a pass of one invocation per (record, newborn
    /// index) of sub-emitter `e` (its births, the histograms of their
    /// keys): `record`, `k`, the record at `r`, its `head` and
    /// `parent_key`; an invocation past its event's count returns.
    pub(super) fn newborn_entry(&mut self, entry: &str, e: u32, edge: &EventEdge) {
        let per = edge.per;
        self.entry_point(entry, "index", &format!("events.heads[{e}u].n * {per}u"));
        self.line(format!("let record = index / {per}u;"));
        self.line(format!("let k = index % {per}u;"));
        self.line(format!(
            "let r = {}u + record * {}u;",
            edge.base, edge.vec4s
        ));
        self.line("let head = events.records[r];");
        self.line("let parent_key = bitcast<u32>(head.z);");
        self.open("if (k >= bitcast<u32>(head.y)) {");
        self.line("return;");
        self.close();
    }

    /// `sub_spawn(rng, r)`: a newborn of `s` from the record at `r`
    /// (`parent.NAME` reads `parent_recN`, the record's `vec4`s).
    fn sub_spawn_fn(&mut self, s: &EventBirth, vec4s: u32) {
        self.reset_values();
        let start = self.out.len();
        self.line(format!("// SubEmitter `{}`", s.name.escape_default()));
        self.open("fn sub_spawn(rng: u32, r: u32) -> Particle {");
        for k in 1..vec4s {
            self.line(format!("let parent_rec{k} = events.records[r + {k}u];"));
        }
        // A random direction, as a `Point` shape's.
        let r = |k: u32| format!("rand01(rng, {}u)", 0x10000 + k);
        self.line(format!(
            "let direction = spawn_point(vec3<f32>(0.0), {}, {}).direction;",
            r(0),
            r(1)
        ));
        // A newborn starts at its parent's position.
        self.newborn("parent_rec1.xyz", &s.name, s.span, start, &s.init);
    }
}
