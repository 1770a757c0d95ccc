//! File-format types to IR: resolution, type checking, range checks,
//! cycle detection, dead-node removal and the analyses the back end needs.
//!
//! Every problem found is collected, so one `check` run reports them all;
//! each diagnostic points at the name or value in the author's file.
//!
//! This file holds the [`Lowerer`]'s state and the walk over the effect as
//! a whole (settings, then emitters, operations, `render`, `view`, unused
//! nodes); each concern has a file of its own: `numbers` (range checks),
//! `names` (declarations, the node table, `update`), `emitters`, `ops`,
//! `inputs` (input forms and random sites), `values` (value nodes: first-use
//! lowering, cycles, depth), `types` (expression type checking), `fold`
//! (appending with constant folding), `view`, and `analyses` (lifetimes,
//! deaths, the stateless form, hidden attributes).
//!
//! Must not: produce text other than diagnostics, see codegen or the
//! runtime, or walk expressions through value nodes itself (that is
//! [`super::walk`], once per node). Lowering is linear in the file: names
//! are found through maps, and a value node is lowered and summarised once.

mod analyses;
mod emitters;
mod events;
mod fold;
mod inputs;
mod meshes;
mod names;
mod neighbors;
mod numbers;
mod ops;
mod spawn_mesh;
mod sprites;
mod types;
mod values;
mod view;

use std::collections::{HashMap, HashSet};

use super::*;
use crate::diag::{Diagnostic, SourceFile, Span};
use crate::effect as fx;

use events::Systems;

/// Lowers a parsed effect: its shared settings, then each system (every
/// problem of every system reported), then where their events go
/// ([`link`]). On success returns the IR and any warnings; on failure
/// every error found, in file order (warnings are left out then: with
/// errors present they are mostly their echoes, as a misspelt reference
/// leaves its target unused).
pub fn lower(
    src: &fx::Effect,
    file: &SourceFile,
    assets: &dyn crate::assets::AssetSource,
) -> Result<(Effect, Vec<Diagnostic>), Vec<Diagnostic>> {
    let systems = Systems::new(src)?;
    let mut shared = Lowerer::new(file, assets, &systems, None);
    let settings = shared.shared(&src.shared);
    let mut diags = std::mem::take(&mut shared.diags);
    let mut lowered = Vec::new();
    for (i, s) in src.systems.iter().enumerate() {
        let mut l = Lowerer::new(file, assets, &systems, Some(i));
        l.time_step = settings.time_step;
        l.light = settings.light;
        let system = l.system(&src.shared, s);
        diags.append(&mut l.diags);
        lowered.extend(system);
    }
    if diags.iter().any(Diagnostic::is_error) {
        diags.retain(Diagnostic::is_error);
    }
    diags.sort_by_key(|d| d.span.start);
    // A problem of the shared parameters is found by every system that
    // declares them: report it once.
    let mut seen = Vec::new();
    diags.retain(|d| {
        let key = (d.span, d.message.clone());
        let new = !seen.contains(&key);
        seen.push(key);
        new
    });
    if diags.iter().any(Diagnostic::is_error) || lowered.len() != src.systems.len() {
        return Err(diags);
    }
    let events = link(&lowered);
    // The effect's parameters: each with every system's ranges.
    let mut params: Vec<Param> = shared.params.iter().map(|(_, p)| p.clone()).collect();
    for s in &lowered {
        for (p, (_, q)) in params.iter_mut().zip(s.params.iter()) {
            p.ranges.extend(q.ranges.iter().cloned());
        }
    }
    Ok((
        Effect {
            name: src.shared.name.value.clone(),
            form: src.form,
            seed: settings.seed,
            time_step: settings.time_step,
            params,
            systems: lowered,
            events,
            view: settings.view,
            bloom: settings.bloom,
            light: settings.light,
        },
        diags,
    ))
}

/// The effect's own settings, checked.
struct Settings {
    seed: u32,
    time_step: f32,
    view: Option<View>,
    bloom: Option<Bloom>,
    light: Light,
}

/// Where an expression is evaluated; some names exist only in some places.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ctx {
    Birth,
    Update,
    Render,
    /// The sort's `key` (per frame, like `render`).
    Sort,
    /// A `Neighbors` sum: once per pair, in the step.
    Neighbor,
}

impl Ctx {
    /// Per-frame contexts, where a random number would change every frame.
    fn per_frame(self) -> bool {
        matches!(self, Ctx::Render | Ctx::Sort)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum ValueState {
    Pending,
    InProgress,
    Done(Handle<ValueNode>),
    Failed,
}

/// The string literal an expression was written in: offsets in the
/// expression map to the file through the literal's escapes.
#[derive(Clone, Copy)]
struct TextSpan(Span);

const RESERVED: &[&str] = &[
    "position",
    "velocity",
    "age",
    "lifetime",
    "time",
    "dt",
    "life",
    "direction",
    "pi",
    "tau",
    "params",
    "parent",
    "emitter",
    "true",
    "false",
];

pub(super) struct Lowerer<'a> {
    file: &'a SourceFile,
    /// The effect's systems as this one's lowering sees them.
    systems: &'a Systems<'a>,
    /// This system's index among them; `None` while lowering the
    /// effect's shared settings.
    this: Option<usize>,
    /// The effect's time step, once checked (what a continuous event's
    /// most events a step are counted in).
    time_step: f32,
    /// The effect's light, once checked (what mesh particles are shaded
    /// by).
    light: Light,
    /// Where named files come from (the compiler opens none itself).
    assets: &'a dyn crate::assets::AssetSource,
    diags: Vec<Diagnostic>,
    attrs: Arena<Attribute>,
    params: Arena<Param>,
    values: Arena<ValueNode>,
    exprs: Arena<Expr>,
    /// Value nodes by name: definition and lowering state.
    value_defs: Vec<(&'a str, Span, &'a fx::Input)>,
    value_state: Vec<ValueState>,
    value_stack: Vec<usize>,
    /// Attributes and parameters by name.
    attr_index: HashMap<String, Handle<Attribute>>,
    param_index: HashMap<String, Handle<Param>>,
    /// Levels of inputs and expressions being lowered now (see `enter`).
    nesting: u32,
    /// For each value on `value_stack`: `nesting` when it began, and the
    /// deepest it has reached since (with the costs of the values it read).
    value_frames: Vec<(u32, u32)>,
    /// An input outside value nodes was reported as nested too deeply.
    deep_input_reported: bool,
    /// Each lowered value's nesting, by index into `value_defs`.
    value_cost: Vec<u32>,
    /// Index into `value_defs` by name.
    value_index: HashMap<&'a str, usize>,
    /// What each lowered value node reads.
    summaries: walk::Summaries,
    /// Every node's kind and name span, for messages about wrong references.
    node_kinds: HashMap<&'a str, (&'static str, Span)>,
    next_site: u32,
    used_values: HashSet<Handle<ValueNode>>,
    /// Depth maps of the mesh colliders lowered so far (all colliders
    /// share one pass's `depth_map_n` bindings).
    depth_maps: u32,
    /// Lowering a trail's `width` or `color`: `u` is the place along it.
    trail_inputs: bool,
    /// Lowering a `SubEmitter`'s `init`: the system `parent.NAME` reads.
    parent_inputs: Option<usize>,
    /// Set while lowering a `Spawn`'s `init`, where `emitter.velocity`
    /// can be read.
    emitter_inputs: bool,
    /// The triangles of the mesh emitters lowered so far
    /// ([`System::spawn_meshes`]).
    spawn_meshes: Vec<[f32; 4]>,
    /// The effect's capacity once checked (what a trail's ring is sized by).
    capacity: Option<u32>,
    /// Lowering a `Neighbors` sum of this pass: `other.NAME`, `offset` and
    /// `distance` exist, and the sums of earlier passes can be read.
    neighbor_pass: Option<usize>,
    /// The system's `Neighbors` sums by name, once lowered (what
    /// `NODE.NAME` reads).
    neighbor_table: Option<neighbors::NeighborTable>,
    /// Lowering an expression snowdrift wrote (a `Flock`'s, a `Fluid`'s): `grid` names
    /// the system's neighbour grid.
    generated_text: bool,
}

impl<'a> Lowerer<'a> {
    pub(super) fn new(
        file: &'a SourceFile,
        assets: &'a dyn crate::assets::AssetSource,
        systems: &'a Systems<'a>,
        this: Option<usize>,
    ) -> Self {
        Lowerer {
            file,
            systems,
            this,
            time_step: 1.0 / 60.0,
            light: Light::default(),
            assets,
            diags: Vec::new(),
            attrs: Arena::new(),
            params: Arena::new(),
            values: Arena::new(),
            exprs: Arena::new(),
            value_defs: Vec::new(),
            value_state: Vec::new(),
            value_stack: Vec::new(),
            value_index: HashMap::new(),
            nesting: 0,
            value_frames: Vec::new(),
            value_cost: Vec::new(),
            deep_input_reported: false,
            attr_index: HashMap::new(),
            param_index: HashMap::new(),
            summaries: walk::Summaries::default(),
            node_kinds: HashMap::new(),
            next_site: 0,
            used_values: HashSet::new(),
            depth_maps: 0,
            trail_inputs: false,
            parent_inputs: None,
            emitter_inputs: false,
            spawn_meshes: Vec::new(),
            capacity: None,
            neighbor_pass: None,
            neighbor_table: None,
            generated_text: false,
        }
    }

    fn error(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn err(&mut self, span: Span, msg: impl Into<String>) {
        self.diags.push(Diagnostic::error(span, msg));
    }

    // ----- the effect ----------------------------------------------------

    /// The settings every system shares.
    fn shared(&mut self, src: &'a fx::Shared) -> Settings {
        if src.name.value.trim().is_empty() {
            self.err(src.name.span, "the effect's name must not be empty");
        }
        let seed = src
            .seed
            .as_ref()
            .map_or(0, |s| self.count(s, "seed", 0, u32::MAX as i64));
        let time_step = match &src.time_step {
            Some(t) => {
                let v = self.positive(t, "time_step");
                if t.value > 1.0 {
                    self.error(
                        Diagnostic::error(
                            t.span,
                            format!("time_step of {} s is too long", t.value),
                        )
                        .with_label("at most 1 second")
                        .with_help("a step is usually 1/60 s (0.016667)"),
                    );
                }
                v
            }
            None => 1.0 / 60.0,
        };
        self.declare_params(src);
        Settings {
            seed,
            time_step,
            view: src.view.as_ref().map(|v| self.view(v)),
            bloom: src.bloom.as_ref().map(|b| self.bloom(&b.value)),
            light: src
                .light
                .as_ref()
                .map_or(Light::default(), |l| self.light(&l.value)),
        }
    }

    /// One system, with the effect's parameters.
    fn system(&mut self, shared: &'a fx::Shared, named: &'a fx::NamedSystem) -> Option<System> {
        let src = &named.system;
        let capacity = self.count(&src.capacity, "capacity", 1, 1 << 26);
        self.capacity = Some(capacity);
        let allocator = src
            .allocator
            .as_ref()
            .map_or(Allocator::CpuHeap, |a| a.value);
        let layout = src.passes.as_ref().map_or(PassLayout::Fused, |p| p.value);
        let integrator = src
            .integrate
            .as_ref()
            .map_or(Integrator::SemiImplicitEuler, |i| i.value);

        self.declare_attributes(src);
        self.declare_params(shared);
        let (emitter_nodes, nodes) = self.classify_nodes(src);
        let (sub_nodes, op_nodes): (Vec<_>, Vec<_>) = nodes
            .into_iter()
            .partition(|(_, _, n)| matches!(n, fx::Node::SubEmitter(_)));
        let (grid_nodes, op_nodes): (Vec<_>, Vec<_>) = op_nodes
            .into_iter()
            .partition(|(_, _, n)| matches!(n, fx::Node::Neighbors(_)));
        let update = self.resolve_update(src, &op_nodes);
        // The sums first: the update's nodes read them by name. A `Flock`
        // is an operation with a grid of its own.
        let grid_nodes: Vec<_> = grid_nodes
            .into_iter()
            .chain(op_nodes.iter().copied())
            .filter_map(|(name, span, n)| match n {
                fx::Node::Neighbors(g) => Some((name, span, neighbors::Grid::Sums(g))),
                fx::Node::Flock(f) => Some((name, span, neighbors::Grid::Flock(f))),
                fx::Node::Fluid(f) => Some((name, span, neighbors::Grid::Fluid(f))),
                _ => None,
            })
            .collect();
        let neighbors = self.neighbors(&grid_nodes, capacity);

        // Emitters first, so rand sites of births come before updates.
        let mut emitters = Vec::new();
        for (name, node_span, spawn) in &emitter_nodes {
            if let Some(e) = self.emitter(name, *node_span, spawn) {
                emitters.push(e);
            }
        }
        // This system's births from events, then the events it records
        // for any system's `SubEmitter` whose parent it is.
        let mut event_births = Vec::new();
        for &(name, span, node) in &sub_nodes {
            if let fx::Node::SubEmitter(sub) = node
                && let Some(e) = self.event_birth(name, span, sub)
            {
                event_births.push(e);
            }
        }
        self.check_event_allocator(src, &event_births);
        let sub_emitters = self.recorded_events(&update);
        if emitter_nodes.is_empty() && sub_nodes.is_empty() {
            self.error(
                Diagnostic::error(
                    src.nodes
                        .iter()
                        .next()
                        .map_or(named.name.span, |(n, _)| n.span),
                    "this effect has no `Spawn` or `SubEmitter` node",
                )
                .with_label("no particle is ever born")
                .with_help(
                    "add an emitter: `\"emit\": Spawn(rate: 100.0, shape: Point((0, 0, 0)))`",
                ),
            );
        }

        let mut movable = Vec::new();
        let mut ops = Vec::new();
        for &(name, span, node) in &update {
            if let Some(op) = self.op(name, span, node, &mut movable) {
                ops.push(op);
            }
        }
        // Unused operation nodes: checked for errors, then dropped.
        let in_update: HashSet<&str> = update.iter().map(|(n, _, _)| *n).collect();
        for (name, span, node) in &op_nodes {
            if !in_update.contains(name) {
                let mut scratch = Vec::new();
                self.op(name, *span, node, &mut scratch);
                self.diags.push(
                    Diagnostic::warning(*span, format!("node `{name}` is not used"))
                        .with_label("not listed in `update`")
                        .with_help("add it to `update`, or remove it"),
                );
            }
        }

        let mut sort_key = SortKey::Distance;
        let sort = match &src.sort {
            None => Sort::None,
            Some(s) => match &s.value {
                fx::Sort::Full => Sort::Full,
                fx::Sort::OddEvenMerge {
                    passes_per_frame,
                    key,
                } => {
                    if let Some(k) = key
                        && let Some(h) = self.input(k, Some(Ty::F32), Ctx::Sort, "the sort `key`")
                    {
                        sort_key = SortKey::Expr(h);
                    }
                    Sort::OddEvenMerge {
                        passes_per_frame: self.count(passes_per_frame, "passes_per_frame", 1, 1024),
                    }
                }
            },
        };
        let render = src.render.as_ref().and_then(|r| self.render(r));
        if let (Some(r), Some(fr), Sort::None) = (&render, &src.render, &sort)
            && r.blend == Blend::Alpha
            && !r.weighted
        {
            let span = match &fr.value {
                fx::Render::Sprites { blend, .. } | fx::Render::Trails { blend, .. } => {
                    blend.as_ref().map_or(fr.span, |b| b.span)
                }
                fx::Render::Meshes { .. } => fr.span,
            };
            self.diags.push(
                Diagnostic::warning(
                    span,
                    "`blend: Alpha` without `sort:` is drawn unsorted: overlapping sprites may composite in the wrong order",
                )
                .with_label("drawn in slot order")
                .with_help("add `sort: OddEvenMerge(passes_per_frame: 4)` or use `blend: Additive`"),
            );
        }
        if let (Some(r), Some(s)) = (&render, &src.sort)
            && r.weighted
        {
            self.diags.push(
                Diagnostic::warning(
                    s.span,
                    "`order: Weighted` draws without an order, so the sort is not used",
                )
                .with_label("sorted every step for nothing")
                .with_help("remove `sort:`, or `order: Weighted` to draw back to front"),
            );
        }

        // Value nodes nobody reads: report their errors, then drop them.
        for i in 0..self.value_defs.len() {
            if self.value_state[i] == ValueState::Pending {
                self.lower_value(i);
            }
            if let ValueState::Done(h) = self.value_state[i]
                && !self.used_values.contains(&h)
            {
                let (name, span, _) = self.value_defs[i];
                self.diags.push(
                    Diagnostic::warning(span, format!("value `{name}` is not used"))
                        .with_label("no node reads it")
                        .with_help(
                            "use it by name in an expression or with `Node(..)`, or remove it",
                        ),
                );
            }
        }

        if self.diags.iter().any(Diagnostic::is_error) {
            return None;
        }
        let this = self.this?;
        let mut system = System {
            name: named.name.value.clone(),
            capacity,
            allocator,
            layout,
            integrator,
            attributes: std::mem::take(&mut self.attrs),
            params: std::mem::take(&mut self.params),
            values: std::mem::take(&mut self.values),
            exprs: std::mem::take(&mut self.exprs),
            emitters,
            spawn_meshes: std::mem::take(&mut self.spawn_meshes),
            sub_emitters,
            record: self.systems.records[this].clone(),
            event_births,
            ops,
            sort,
            sort_key,
            render,
            statefulness: Statefulness::Stateful {
                reason: String::new(),
            },
            cpu_lifetimes: false,
            gpu_deaths: false,
            movable_colliders: movable,
            neighbors,
            summaries: std::mem::take(&mut self.summaries),
        };
        self.drop_unread_grid(&mut system);
        self.check_lifetimes(&system, &emitter_nodes);
        analyses::analyze(&mut system);
        analyses::add_hidden_attributes(&mut system);
        Some(system)
    }
}
