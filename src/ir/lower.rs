//! File-format types to IR: resolution, type checking, range checks,
//! cycle detection, dead-node removal and the analyses the back end needs.
//!
//! Every problem found is collected, so one `check` run reports them all;
//! each diagnostic points at the name or value in the author's file.

use std::collections::{HashMap, HashSet};

use super::eval::{Constants, eval_in};
use super::expr::{self, Ast, AstKind, Signature};
use super::*;
use crate::diag::{self, Diagnostic, SourceFile, Span, name_help};
use crate::effect::{self as fx, InputKind, Spanned, tree::string_content_offset};

/// Lowers a parsed effect. On success returns the IR and any warnings; on
/// failure every error (and warning) found, in file order.
pub fn lower(
    src: &fx::Effect,
    file: &SourceFile,
) -> Result<(Effect, Vec<Diagnostic>), Vec<Diagnostic>> {
    let mut l = Lowerer::new(file);
    let effect = l.effect(src);
    let mut diags = l.diags;
    // With errors present, "not used" warnings are mostly their echoes
    // (a misspelt reference leaves its target unused): keep errors only.
    if diags.iter().any(Diagnostic::is_error) {
        diags.retain(Diagnostic::is_error);
    }
    diags.sort_by_key(|d| d.span.start);
    match effect {
        Some(e) if !diags.iter().any(Diagnostic::is_error) => Ok((e, diags)),
        _ => Err(diags),
    }
}

/// Where an expression is evaluated; some names exist only in some places.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ctx {
    Birth,
    Update,
    Render,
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
    "true",
    "false",
];

pub(super) struct Lowerer<'a> {
    file: &'a SourceFile,
    diags: Vec<Diagnostic>,
    attrs: Arena<Attribute>,
    params: Arena<Param>,
    values: Arena<ValueNode>,
    exprs: Arena<Expr>,
    /// Value nodes by name: definition and lowering state.
    value_defs: Vec<(&'a str, Span, &'a fx::Input)>,
    value_state: Vec<ValueState>,
    value_stack: Vec<usize>,
    /// Every node's kind and name span, for messages about wrong references.
    node_kinds: HashMap<&'a str, (&'static str, Span)>,
    next_site: u32,
    used_values: HashSet<Handle<ValueNode>>,
}

impl<'a> Lowerer<'a> {
    fn new(file: &'a SourceFile) -> Self {
        Lowerer {
            file,
            diags: Vec::new(),
            attrs: Arena::new(),
            params: Arena::new(),
            values: Arena::new(),
            exprs: Arena::new(),
            value_defs: Vec::new(),
            value_state: Vec::new(),
            value_stack: Vec::new(),
            node_kinds: HashMap::new(),
            next_site: 0,
            used_values: HashSet::new(),
        }
    }

    fn error(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn err(&mut self, span: Span, msg: impl Into<String>) {
        self.diags.push(Diagnostic::error(span, msg));
    }

    // ----- numbers -------------------------------------------------------

    fn positive(&mut self, n: &fx::Num, what: &str) -> f32 {
        if n.value <= 0.0 {
            self.error(
                Diagnostic::error(
                    n.span,
                    format!("{what} must be greater than 0, found {}", n.value),
                )
                .with_label("not positive"),
            );
        }
        n.value as f32
    }

    fn non_negative(&mut self, n: &fx::Num, what: &str) -> f32 {
        if n.value < 0.0 {
            self.error(
                Diagnostic::error(
                    n.span,
                    format!("{what} must not be negative, found {}", n.value),
                )
                .with_label("negative"),
            );
        }
        n.value as f32
    }

    fn unit_range(&mut self, n: &fx::Num, what: &str) -> f32 {
        if !(0.0..=1.0).contains(&n.value) {
            self.error(
                Diagnostic::error(
                    n.span,
                    format!("{what} must be between 0 and 1, found {}", n.value),
                )
                .with_label("out of range"),
            );
        }
        n.value as f32
    }

    fn count(&mut self, n: &Spanned<i64>, what: &str, min: i64, max: i64) -> u32 {
        if n.value < min || n.value > max {
            self.error(
                Diagnostic::error(
                    n.span,
                    format!("{what} must be between {min} and {max}, found {}", n.value),
                )
                .with_label("out of range"),
            );
            return min.max(0) as u32;
        }
        n.value as u32
    }

    fn vec3(v: &fx::V3) -> [f32; 3] {
        [v.value[0] as f32, v.value[1] as f32, v.value[2] as f32]
    }

    fn direction(&mut self, v: &fx::V3, what: &str) -> [f32; 3] {
        let [x, y, z] = Self::vec3(v);
        let len = (x * x + y * y + z * z).sqrt();
        if len < 1e-6 {
            self.error(
                Diagnostic::error(v.span, format!("{what} must not be the zero vector"))
                    .with_label("has no direction"),
            );
            return [0.0, 1.0, 0.0];
        }
        [x / len, y / len, z / len]
    }

    fn half_extents(&mut self, v: &fx::V3, what: &str) -> [f32; 3] {
        let h = Self::vec3(v);
        if h.iter().any(|c| *c <= 0.0) {
            self.error(
                Diagnostic::error(v.span, format!("{what} must be positive on every axis"))
                    .with_label("half extents of a box"),
            );
        }
        h
    }

    // ----- names ---------------------------------------------------------

    fn identifier(&mut self, name: &fx::Name, what: &str) -> bool {
        let ok = name
            .value
            .starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
            && name
                .value
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !ok {
            self.error(
                Diagnostic::error(
                    name.span,
                    format!("`{}` is not a valid {what} name", name.value),
                )
                .with_label("letters, digits and `_`, not starting with a digit"),
            );
            return false;
        }
        if RESERVED.contains(&name.value.as_str()) {
            self.error(
                Diagnostic::error(name.span, format!("`{}` is a built-in name", name.value))
                    .with_label(format!("choose another {what} name")),
            );
            return false;
        }
        true
    }

    // ----- the effect ----------------------------------------------------

    fn effect(&mut self, src: &'a fx::Effect) -> Option<Effect> {
        if src.name.value.trim().is_empty() {
            self.err(src.name.span, "the effect's name must not be empty");
        }
        let capacity = self.count(&src.capacity, "capacity", 1, 1 << 26);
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
        self.declare_params(src);
        let (emitter_nodes, op_nodes) = self.classify_nodes(src);
        let update = self.resolve_update(src, &op_nodes);

        // Emitters first, so rand sites of births come before updates.
        let mut emitters = Vec::new();
        for (name, node_span, spawn) in &emitter_nodes {
            if let Some(e) = self.emitter(name, *node_span, spawn) {
                emitters.push(e);
            }
        }
        if emitter_nodes.is_empty() {
            self.error(
                Diagnostic::error(src.nodes_span(), "this effect has no `Spawn` node")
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

        let sort = match &src.sort {
            None => Sort::None,
            Some(s) => match &s.value {
                fx::Sort::Full => Sort::Full,
                fx::Sort::OddEvenMerge { passes_per_frame } => Sort::OddEvenMerge {
                    passes_per_frame: self.count(passes_per_frame, "passes_per_frame", 1, 1024),
                },
            },
        };
        let render = src.render.as_ref().and_then(|r| self.render(r));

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
        let mut effect = Effect {
            name: src.name.value.clone(),
            capacity,
            seed,
            time_step,
            allocator,
            layout,
            integrator,
            attributes: std::mem::take(&mut self.attrs),
            params: std::mem::take(&mut self.params),
            values: std::mem::take(&mut self.values),
            exprs: std::mem::take(&mut self.exprs),
            emitters,
            ops,
            sort,
            render,
            statefulness: Statefulness::Stateful {
                reason: String::new(),
            },
            cpu_lifetimes: false,
            gpu_deaths: false,
            movable_colliders: movable,
        };
        self.check_lifetimes(&effect, &emitter_nodes);
        analyze(&mut effect);
        add_hidden_attributes(&mut effect);
        Some(effect)
    }

    fn declare_attributes(&mut self, src: &fx::Effect) {
        for (role, name, ty) in [
            (AttrRole::Position, "position", Ty::Vec3),
            (AttrRole::Velocity, "velocity", Ty::Vec3),
            (AttrRole::Age, "age", Ty::F32),
            (AttrRole::Lifetime, "lifetime", Ty::F32),
        ] {
            self.attrs.append(Attribute {
                name: name.into(),
                ty,
                role,
                span: Span::default(),
            });
        }
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for (name, ty) in src.attributes.iter() {
            if let Some(first) = seen.get(name.value.as_str()) {
                self.error(
                    Diagnostic::error(
                        name.span,
                        format!("attribute `{}` is declared twice", name.value),
                    )
                    .with_related(*first, "first declared here"),
                );
                continue;
            }
            seen.insert(&name.value, name.span);
            if !self.identifier(name, "attribute") {
                continue;
            }
            self.attrs.append(Attribute {
                name: name.value.clone(),
                ty: match ty.value {
                    fx::AttrType::F32 => Ty::F32,
                    fx::AttrType::Vec2 => Ty::Vec2,
                    fx::AttrType::Vec3 => Ty::Vec3,
                    fx::AttrType::Vec4 => Ty::Vec4,
                },
                role: AttrRole::Author,
                span: name.span,
            });
        }
    }

    fn declare_params(&mut self, src: &fx::Effect) {
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for (name, value) in src.params.iter() {
            if let Some(first) = seen.get(name.value.as_str()) {
                self.error(
                    Diagnostic::error(
                        name.span,
                        format!("parameter `{}` is declared twice", name.value),
                    )
                    .with_related(*first, "first declared here"),
                );
                continue;
            }
            seen.insert(&name.value, name.span);
            if !self.identifier(name, "parameter") {
                continue;
            }
            let (ty, v, color) = match value.value {
                fx::ParamValue::F32(x) => (Ty::F32, [x, 0.0, 0.0, 0.0], false),
                fx::ParamValue::Vec2(x, y) => (Ty::Vec2, [x, y, 0.0, 0.0], false),
                fx::ParamValue::Vec3(x, y, z) => (Ty::Vec3, [x, y, z, 0.0], false),
                fx::ParamValue::Vec4(x, y, z, w) => (Ty::Vec4, [x, y, z, w], false),
                fx::ParamValue::Color(r, g, b, a) => (Ty::Vec4, [r, g, b, a], true),
            };
            self.params.append(Param {
                name: name.value.clone(),
                ty,
                default: v.map(|x| x as f32),
                color,
                span: name.span,
            });
        }
    }

    /// Splits nodes into emitters, value nodes and operations; reports duplicates.
    #[allow(clippy::type_complexity)] // three plain lists; a struct would only name them
    fn classify_nodes(
        &mut self,
        src: &'a fx::Effect,
    ) -> (
        Vec<(&'a str, Span, &'a fx::Spawn)>,
        Vec<(&'a str, Span, &'a fx::Node)>,
    ) {
        let mut emitters = Vec::new();
        let mut ops = Vec::new();
        for (name, node) in src.nodes.iter() {
            if let Some((_, first)) = self.node_kinds.get(name.value.as_str()) {
                let first = *first;
                self.error(
                    Diagnostic::error(name.span, format!("node `{}` is defined twice", name.value))
                        .with_related(first, "first defined here"),
                );
                continue;
            }
            if name.value.is_empty() {
                self.err(name.span, "a node name must not be empty");
                continue;
            }
            self.node_kinds
                .insert(&name.value, (node.value.kind_name(), name.span));
            match &node.value {
                fx::Node::Spawn(s) => emitters.push((name.value.as_str(), name.span, s)),
                fx::Node::Value(input) => {
                    if self.attrs.find(|a| a.name == name.value).is_some()
                        || RESERVED.contains(&name.value.as_str())
                    {
                        self.error(
                            Diagnostic::error(
                                name.span,
                                format!(
                                    "value `{}` has the name of an attribute or built-in",
                                    name.value
                                ),
                            )
                            .with_label("expressions could not tell them apart"),
                        );
                        continue;
                    }
                    self.value_defs.push((&name.value, name.span, input));
                    self.value_state.push(ValueState::Pending);
                }
                _ => ops.push((name.value.as_str(), name.span, &node.value)),
            }
        }
        (emitters, ops)
    }

    fn resolve_update(
        &mut self,
        src: &'a fx::Effect,
        ops: &[(&'a str, Span, &'a fx::Node)],
    ) -> Vec<(&'a str, Span, &'a fx::Node)> {
        let mut out = Vec::new();
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for name in &src.update {
            if let Some(first) = seen.get(name.value.as_str()) {
                self.error(
                    Diagnostic::error(
                        name.span,
                        format!("`{}` is listed twice in `update`", name.value),
                    )
                    .with_related(*first, "first listed here"),
                );
                continue;
            }
            seen.insert(&name.value, name.span);
            if let Some((n, span, node)) = ops.iter().find(|(n, _, _)| *n == name.value) {
                out.push((*n, *span, *node));
                continue;
            }
            match self.node_kinds.get(name.value.as_str()) {
                Some(("Spawn", _)) => self.error(
                    Diagnostic::error(name.span, format!("`{}` is a Spawn node", name.value))
                        .with_label("emitters run every step without being listed")
                        .with_help("remove it from `update`"),
                ),
                Some(("Value", _)) => self.error(
                    Diagnostic::error(name.span, format!("`{}` is a Value node", name.value))
                        .with_label("values are computed where they are read")
                        .with_help("remove it from `update`; use it by name in an expression"),
                ),
                _ => {
                    let names: Vec<&str> = ops.iter().map(|(n, _, _)| *n).collect();
                    self.error(
                        Diagnostic::error(name.span, format!("unknown node `{}`", name.value))
                            .with_label("not a node of this effect")
                            .with_help(name_help(
                                "operation nodes",
                                &name.value,
                                names.iter().copied(),
                            )),
                    );
                }
            }
        }
        out
    }

    // ----- emitters ------------------------------------------------------

    fn emitter(&mut self, name: &str, span: Span, s: &'a fx::Spawn) -> Option<Emitter> {
        let rate = s.rate.as_ref().and_then(|r| self.rate(r, name));
        let mut bursts = Vec::new();
        for b in &s.bursts {
            let at = self.non_negative(&b.value.at, "a burst's `at`");
            let count = self.count(&b.value.count, "a burst's `count`", 1, 1 << 26);
            let every = b
                .value
                .every
                .as_ref()
                .map(|e| self.positive(e, "a burst's `every`"));
            let times = b
                .value
                .times
                .as_ref()
                .map(|t| self.count(t, "a burst's `times`", 1, u32::MAX as i64));
            if times.is_some() && every.is_none() {
                self.error(
                    Diagnostic::error(b.span, "a burst with `times` needs `every`")
                        .with_help("say how many seconds apart the bursts are: `every: 1.0`"),
                );
            }
            bursts.push(Burst {
                at,
                count,
                every,
                times,
            });
        }
        if s.rate.is_none() && s.bursts.is_empty() {
            self.diags.push(
                Diagnostic::warning(span, format!("emitter `{name}` never spawns"))
                    .with_label("no `rate` and no `bursts`"),
            );
        }
        let shape = self.spawn_shape(&s.shape);

        // Initial values, then the order they must be computed in.
        let mut inits: Vec<(Handle<Attribute>, Span, Handle<Expr>)> = Vec::new();
        let mut seen: HashMap<Handle<Attribute>, Span> = HashMap::new();
        for (attr_name, input) in s.init.iter() {
            let Some(attr) = self.attrs.find(|a| a.name == attr_name.value) else {
                self.unknown_attribute(&attr_name.value, attr_name.span);
                continue;
            };
            if let Some(first) = seen.get(&attr) {
                self.error(
                    Diagnostic::error(
                        attr_name.span,
                        format!("`{}` is initialised twice", attr_name.value),
                    )
                    .with_related(*first, "first initialised here"),
                );
                continue;
            }
            seen.insert(attr, attr_name.span);
            if self.attrs[attr].role == AttrRole::Age {
                self.error(
                    Diagnostic::error(attr_name.span, "`age` cannot be initialised")
                        .with_label("every particle is born at age 0"),
                );
                continue;
            }
            let ty = self.attrs[attr].ty;
            let what = format!("the initial `{}` of `{name}`", attr_name.value);
            if let Some(h) = self.input(input, Some(ty), Ctx::Birth, &what) {
                if self.attrs[attr].role == AttrRole::Lifetime
                    && let ExprKind::Const(c) = self.exprs[h].kind
                    && c[0] <= 0.0
                {
                    self.error(
                        Diagnostic::error(
                            input.span,
                            format!("lifetime must be greater than 0, found {}", c[0]),
                        )
                        .with_label("a particle must live for some time"),
                    );
                }
                if let InputKind::Uniform(lo, _) = &input.value
                    && self.attrs[attr].role == AttrRole::Lifetime
                    && matches!(lo.value, InputKind::Number(x) if x <= 0.0)
                {
                    self.error(
                        Diagnostic::error(lo.span, "lifetime must be greater than 0")
                            .with_label("the low end of the range is not positive"),
                    );
                }
                inits.push((attr, attr_name.span, h));
            }
        }
        let init = self.order_inits(name, inits)?;
        Some(Emitter {
            name: name.to_string(),
            span,
            rate,
            bursts,
            shape,
            init,
        })
    }

    fn rate(&mut self, r: &fx::Input, emitter: &str) -> Option<Rate> {
        match &r.value {
            InputKind::Number(x) => {
                if *x < 0.0 {
                    self.error(
                        Diagnostic::error(r.span, format!("rate must not be negative, found {x}"))
                            .with_label("particles per second"),
                    );
                }
                Some(Rate::Const(*x as f32))
            }
            InputKind::Param(p) => {
                let h = self.param(p)?;
                if self.params[h].ty != Ty::F32 {
                    self.error(
                        Diagnostic::error(
                            p.span,
                            format!("rate parameter `{}` must be f32", p.value),
                        )
                        .with_label(format!("is {}", self.params[h].ty.name())),
                    );
                }
                Some(Rate::Param(h))
            }
            _ => {
                self.error(
                    Diagnostic::error(
                        r.span,
                        format!("the rate of `{emitter}` must be a number or `Param(..)`"),
                    )
                    .with_label("the CPU counts births each step, so this cannot be an expression"),
                );
                None
            }
        }
    }

    fn spawn_shape(&mut self, s: &fx::Spanned<fx::Shape>) -> SpawnShape {
        match &s.value {
            fx::Shape::Point(at) => SpawnShape::Point { at: Self::vec3(at) },
            fx::Shape::Sphere {
                center,
                radius,
                surface,
            } => SpawnShape::Sphere {
                center: Self::vec3(center),
                radius: self.positive(radius, "the sphere's radius"),
                surface: *surface,
            },
            fx::Shape::Box { center, half } => SpawnShape::Box {
                center: Self::vec3(center),
                half: Self::vec3(half).map(|h| {
                    if h < 0.0 {
                        self.error(
                            Diagnostic::error(half.span, "box half extents must not be negative")
                                .with_label("negative extent"),
                        );
                    }
                    h
                }),
            },
            fx::Shape::Disc {
                center,
                normal,
                radius,
            } => SpawnShape::Disc {
                center: Self::vec3(center),
                normal: self.direction(normal, "the disc's normal"),
                radius: self.positive(radius, "the disc's radius"),
            },
            fx::Shape::Cone {
                apex,
                axis,
                angle,
                radius,
            } => {
                if !(0.0..=180.0).contains(&angle.value) {
                    self.error(
                        Diagnostic::error(
                            angle.span,
                            format!(
                                "cone angle must be between 0 and 180 degrees, found {}",
                                angle.value
                            ),
                        )
                        .with_label("half-angle in degrees"),
                    );
                }
                SpawnShape::Cone {
                    apex: Self::vec3(apex),
                    axis: self.direction(axis, "the cone's axis"),
                    angle: (angle.value as f32).to_radians(),
                    radius: radius
                        .as_ref()
                        .map_or(0.0, |r| self.non_negative(r, "the cone's radius")),
                }
            }
        }
    }

    /// Orders initial values so each one's inputs are computed before it.
    fn order_inits(
        &mut self,
        emitter: &str,
        inits: Vec<(Handle<Attribute>, Span, Handle<Expr>)>,
    ) -> Option<Vec<(Handle<Attribute>, Handle<Expr>)>> {
        let reads: Vec<HashSet<Handle<Attribute>>> = inits
            .iter()
            .map(|(a, _, e)| {
                let mut set = HashSet::new();
                self.collect_attr_reads(*e, &mut set);
                set.remove(a); // reading yourself means the default value
                set
            })
            .collect();
        let mut done: Vec<bool> = vec![false; inits.len()];
        let mut order = Vec::new();
        while order.len() < inits.len() {
            let ready = (0..inits.len()).find(|&i| {
                !done[i]
                    && reads[i].iter().all(|r| {
                        inits
                            .iter()
                            .enumerate()
                            .all(|(j, (a, _, _))| a != r || done[j])
                    })
            });
            match ready {
                Some(i) => {
                    done[i] = true;
                    order.push((inits[i].0, inits[i].2));
                }
                None => {
                    let i = (0..inits.len())
                        .find(|&i| !done[i])
                        .expect("some init is left");
                    let (a, span, _) = inits[i];
                    let names: Vec<String> = reads[i]
                        .iter()
                        .filter(|r| {
                            inits
                                .iter()
                                .enumerate()
                                .any(|(j, (x, _, _))| x == *r && !done[j])
                        })
                        .map(|r| format!("`{}`", self.attrs[*r].name))
                        .collect();
                    self.error(
                        Diagnostic::error(
                            span,
                            format!(
                                "the initial values of `{emitter}` depend on each other in a cycle"
                            ),
                        )
                        .with_label(format!(
                            "`{}` reads {}, which read it back",
                            self.attrs[a].name,
                            names.join(", ")
                        )),
                    );
                    return None;
                }
            }
        }
        Some(order)
    }

    fn collect_attr_reads(&self, h: Handle<Expr>, out: &mut HashSet<Handle<Attribute>>) {
        let values = &self.values;
        walk(&self.exprs, &|v| values[v].expr, h, &mut |e| {
            if let ExprKind::Attr(a) = e.kind {
                out.insert(a);
            }
        });
    }

    fn check_lifetimes(&mut self, effect: &Effect, emitters: &[(&str, Span, &fx::Spawn)]) {
        let Some(kill) = effect
            .ops
            .iter()
            .find(|o| matches!(o.kind, OpKind::Kill(KillRule::Age)))
        else {
            return;
        };
        let lifetime = effect.builtin_attr(AttrRole::Lifetime);
        for e in &effect.emitters {
            if !e.init.iter().any(|(a, _)| *a == lifetime) {
                let span = emitters
                    .iter()
                    .find(|(n, _, _)| *n == e.name)
                    .map_or(e.span, |(_, s, _)| *s);
                self.error(
                    Diagnostic::error(span, format!("emitter `{}` sets no lifetime", e.name))
                        .with_related(kill.span, "but this node kills particles by age")
                        .with_help("add `\"lifetime\": 2.0` (or `Uniform(a, b)`) to its `init`"),
                );
            }
        }
    }

    // ----- operations ----------------------------------------------------

    fn op(
        &mut self,
        name: &str,
        span: Span,
        node: &'a fx::Node,
        movable: &mut Vec<String>,
    ) -> Option<Op> {
        let u = Ctx::Update;
        let of = |field: &str| format!("`{field}` of `{name}`");
        let kind = match node {
            fx::Node::Gravity(i) => {
                OpKind::Accelerate(self.input(i, Some(Ty::Vec3), u, &of("Gravity"))?)
            }
            fx::Node::Force(i) => {
                OpKind::Accelerate(self.input(i, Some(Ty::Vec3), u, &of("Force"))?)
            }
            fx::Node::Drag(i) => {
                let k = self.input(i, Some(Ty::F32), u, &of("Drag"))?;
                self.const_non_negative(k, i.span, "drag");
                OpKind::Drag(k)
            }
            fx::Node::Wind(w) => {
                let velocity = self.input(&w.velocity, Some(Ty::Vec3), u, &of("velocity"));
                let coupling = self.input(&w.coupling, Some(Ty::F32), u, &of("coupling"));
                let coupling = coupling?;
                self.const_non_negative(coupling, w.coupling.span, "coupling");
                OpKind::Wind {
                    velocity: velocity?,
                    coupling,
                }
            }
            fx::Node::Attractor(a) => {
                let center = self.input(&a.center, Some(Ty::Vec3), u, &of("center"));
                let strength = self.input(&a.strength, Some(Ty::F32), u, &of("strength"));
                let radius = a.radius.as_ref().map(|r| self.positive(r, "radius"));
                OpKind::Attractor {
                    center: center?,
                    strength: strength?,
                    falloff: a
                        .falloff
                        .as_ref()
                        .map_or(Falloff::InverseSquare, |f| f.value),
                    radius,
                }
            }
            fx::Node::Vortex(v) => {
                let center = self.input(&v.center, Some(Ty::Vec3), u, &of("center"));
                let strength = self.input(&v.strength, Some(Ty::F32), u, &of("strength"));
                let pull = match &v.pull {
                    Some(p) => Some(self.input(p, Some(Ty::F32), u, &of("pull"))?),
                    None => None,
                };
                OpKind::Vortex {
                    center: center?,
                    axis: self.direction(&v.axis, "the vortex axis"),
                    strength: strength?,
                    falloff: v.falloff.as_ref().map_or(Falloff::Constant, |f| f.value),
                    radius: v.radius.as_ref().map(|r| self.positive(r, "radius")),
                    pull,
                }
            }
            fx::Node::Turbulence(t) => {
                let scale = self.positive(&t.scale, "turbulence scale");
                let speed = t.speed.as_ref().map_or(0.0, |s| s.value as f32);
                // The shader samples the noise at position / scale and
                // drifts it at speed / scale: both must be f32 numbers.
                if scale > 0.0 && !(1.0 / scale).is_finite() {
                    self.error(
                        Diagnostic::error(t.scale.span, "the turbulence scale is too small")
                            .with_label("swirls this small cannot be represented"),
                    );
                } else if let Some(s) = &t.speed
                    && scale > 0.0
                    && !(speed / scale).is_finite()
                {
                    self.error(
                        Diagnostic::error(
                            s.span,
                            "the turbulence speed is too large for its scale",
                        )
                        .with_label("speed / scale does not fit in an f32"),
                    );
                }
                OpKind::Turbulence {
                    strength: self.input(&t.strength, Some(Ty::F32), u, &of("strength"))?,
                    scale,
                    noise: t.noise.as_ref().map_or(NoiseKind::Curl, |n| n.value),
                    speed,
                }
            }
            fx::Node::Set(s) => {
                let Some(attr) = self.attrs.find(|a| a.name == s.attr.value) else {
                    self.unknown_attribute(&s.attr.value, s.attr.span);
                    return None;
                };
                let ty = self.attrs[attr].ty;
                OpKind::Set {
                    attr,
                    value: self.input(&s.value, Some(ty), u, &of("value"))?,
                }
            }
            fx::Node::Collide(c) => {
                let shape = self.collider(&c.shape);
                let restitution = c
                    .restitution
                    .as_ref()
                    .map_or(0.5, |r| self.unit_range(r, "restitution"));
                let friction = c
                    .friction
                    .as_ref()
                    .map_or(0.0, |f| self.unit_range(f, "friction"));
                let radius = c
                    .radius
                    .as_ref()
                    .map_or(0.0, |r| self.non_negative(r, "radius"));
                let index = if c.movable {
                    movable.push(name.to_string());
                    Some(movable.len() as u32 - 1)
                } else {
                    None
                };
                OpKind::Collide(Collide {
                    shape,
                    restitution,
                    friction,
                    contact: c.on_contact.as_ref().map_or(Contact::Bounce, |k| k.value),
                    radius,
                    movable: index,
                })
            }
            fx::Node::Kill(rule) => OpKind::Kill(match &rule.value {
                fx::KillRule::Age => KillRule::Age,
                fx::KillRule::Outside(v) => KillRule::Volume {
                    shape: self.volume(v),
                    inside: false,
                },
                fx::KillRule::Inside(v) => KillRule::Volume {
                    shape: self.volume(v),
                    inside: true,
                },
                fx::KillRule::SpeedBelow(i) => {
                    KillRule::SpeedBelow(self.input(i, Some(Ty::F32), u, &of("SpeedBelow"))?)
                }
                fx::KillRule::When(i) => {
                    KillRule::When(self.input(i, Some(Ty::Bool), u, &of("When"))?)
                }
            }),
            fx::Node::Spawn(_) | fx::Node::Value(_) => {
                unreachable!("classified as emitters and values")
            }
        };
        Some(Op {
            name: name.to_string(),
            kind_name: node.kind_name(),
            span,
            kind,
        })
    }

    fn const_non_negative(&mut self, h: Handle<Expr>, span: Span, what: &str) {
        if let ExprKind::Const(c) = self.exprs[h].kind
            && c[0] < 0.0
        {
            self.error(
                Diagnostic::error(span, format!("{what} must not be negative, found {}", c[0]))
                    .with_label("negative"),
            );
        }
    }

    fn collider(&mut self, s: &fx::Spanned<fx::Collider>) -> Shape {
        match &s.value {
            fx::Collider::Plane { normal, offset } => Shape::Plane {
                normal: self.direction(normal, "the plane's normal"),
                offset: offset.value as f32,
            },
            fx::Collider::Sphere {
                center,
                radius,
                inside,
            } => Shape::Sphere {
                center: Self::vec3(center),
                radius: self.positive(radius, "the sphere's radius"),
                inside: *inside,
            },
            fx::Collider::Box {
                center,
                half,
                inside,
            } => Shape::Box {
                center: Self::vec3(center),
                half: self.half_extents(half, "the box's half extents"),
                inside: *inside,
            },
        }
    }

    fn volume(&mut self, v: &fx::Spanned<fx::Volume>) -> Shape {
        match &v.value {
            fx::Volume::Box { center, half } => Shape::Box {
                center: Self::vec3(center),
                half: self.half_extents(half, "the box's half extents"),
                inside: false,
            },
            fx::Volume::Sphere { center, radius } => Shape::Sphere {
                center: Self::vec3(center),
                radius: self.positive(radius, "the sphere's radius"),
                inside: false,
            },
        }
    }

    fn render(&mut self, r: &'a fx::Spanned<fx::Render>) -> Option<Render> {
        let fx::Render::Sprites { size, color, blend } = &r.value;
        let size = match size {
            Some(s) => {
                let h = self.input(s, Some(Ty::F32), Ctx::Render, "the sprite `size`")?;
                self.const_non_negative(h, s.span, "sprite size");
                h
            }
            None => self.add(ExprKind::Const([0.05, 0.0, 0.0, 0.0]), Ty::F32, r.span),
        };
        let color = match color {
            Some(c) => self.input(c, Some(Ty::Vec4), Ctx::Render, "the sprite `color`")?,
            None => self.add(ExprKind::Const([1.0; 4]), Ty::Vec4, r.span),
        };
        Some(Render {
            size,
            color,
            blend: blend.as_ref().map_or(Blend::Alpha, |b| b.value),
        })
    }

    // ----- inputs and expressions ----------------------------------------

    /// Lowers an input and checks it has the expected type.
    fn input(
        &mut self,
        i: &'a fx::Input,
        expected: Option<Ty>,
        ctx: Ctx,
        what: &str,
    ) -> Option<Handle<Expr>> {
        let h = self.input_any(i, ctx)?;
        let ty = self.exprs[h].ty;
        if let Some(want) = expected
            && ty != want
        {
            let mut d = Diagnostic::error(
                i.span,
                format!("{what} must be {}, found {}", want.name(), ty.name()),
            )
            .with_label(format!("this is {}", ty.name()));
            if want.width() > 1 && ty == Ty::F32 {
                d = d.with_help(format!(
                    "write a vector: `{}`",
                    example_vector(want.width())
                ));
            }
            self.error(d);
            return None;
        }
        Some(h)
    }

    fn input_any(&mut self, i: &'a fx::Input, ctx: Ctx) -> Option<Handle<Expr>> {
        match &i.value {
            InputKind::Number(x) => {
                Some(self.add(ExprKind::Const([*x as f32, 0.0, 0.0, 0.0]), Ty::F32, i.span))
            }
            InputKind::Vector(v) => {
                if !(2..=4).contains(&v.len()) {
                    self.error(
                        Diagnostic::error(
                            i.span,
                            format!("a vector has 2, 3 or 4 components, found {}", v.len()),
                        )
                        .with_label("not a vector"),
                    );
                    return None;
                }
                let mut c = [0.0; 4];
                for (k, x) in v.iter().enumerate() {
                    c[k] = *x as f32;
                }
                Some(self.add(ExprKind::Const(c), Ty::vector(v.len()), i.span))
            }
            InputKind::Param(p) => {
                let h = self.param(p)?;
                let ty = self.params[h].ty;
                Some(self.add(ExprKind::Param(h), ty, p.span))
            }
            InputKind::Node(n) => self.value_ref(&n.value, n.span, ctx),
            InputKind::Attr(a) => self.attr_ref(&a.value, a.span),
            InputKind::Expr(text) => {
                let map = TextSpan(text.span);
                match expr::parse(&text.value) {
                    Ok(ast) => self.check(&ast, ctx, map),
                    Err(e) => {
                        let span = self.text_span(map, e.range.clone());
                        let mut d = Diagnostic::error(span, e.message);
                        if !e.label.is_empty() {
                            d = d.with_label(e.label);
                        }
                        self.error(d);
                        None
                    }
                }
            }
            InputKind::Uniform(lo, hi) => {
                let a = self.input_any(lo, ctx);
                let b = self.input_any(hi, ctx);
                let (a, b) = (a?, b?);
                let (ta, tb) = (self.exprs[a].ty, self.exprs[b].ty);
                if ta != tb || !ta.is_numeric() {
                    self.error(
                        Diagnostic::error(
                            i.span,
                            format!(
                                "`Uniform` needs two values of one type, found {} and {}",
                                ta.name(),
                                tb.name()
                            ),
                        )
                        .with_label("low and high differ"),
                    );
                    return None;
                }
                if let (ExprKind::Const(x), ExprKind::Const(y)) =
                    (&self.exprs[a].kind, &self.exprs[b].kind)
                    && (0..ta.width()).any(|k| x[k] > y[k])
                {
                    self.error(
                        Diagnostic::error(i.span, "`Uniform(low, high)` has low above high")
                            .with_label("swap the two values"),
                    );
                    return None;
                }
                if ctx == Ctx::Render {
                    self.error(no_random_in_render(i.span));
                    return None;
                }
                Some(self.uniform(a, b, ta, i.span))
            }
            InputKind::Gradient(keys) => self.gradient(i, keys, ctx),
        }
    }

    /// a + (b - a) * r, with one random number per component.
    fn uniform(&mut self, a: Handle<Expr>, b: Handle<Expr>, ty: Ty, span: Span) -> Handle<Expr> {
        let r = self.rand_of_width(ty.width(), span);
        let d = self.add(ExprKind::Binary(BinOp::Sub, b, a), ty, span);
        let m = self.add(ExprKind::Binary(BinOp::Mul, d, r), ty, span);
        self.add(ExprKind::Binary(BinOp::Add, a, m), ty, span)
    }

    fn rand_of_width(&mut self, width: usize, span: Span) -> Handle<Expr> {
        let parts: Vec<Handle<Expr>> = (0..width).map(|_| self.rand(span)).collect();
        if width == 1 {
            parts[0]
        } else {
            self.add(ExprKind::Construct(parts), Ty::vector(width), span)
        }
    }

    fn rand(&mut self, span: Span) -> Handle<Expr> {
        let site = self.next_site;
        self.next_site += 1;
        self.add(ExprKind::Rand { site }, Ty::F32, span)
    }

    fn gradient(
        &mut self,
        i: &'a fx::Input,
        keys: &'a [(fx::Num, fx::Input)],
        ctx: Ctx,
    ) -> Option<Handle<Expr>> {
        if keys.is_empty() {
            self.error(
                Diagnostic::error(i.span, "a gradient needs at least one key")
                    .with_label("empty gradient"),
            );
            return None;
        }
        let mut vals = Vec::new();
        let mut ty = None;
        for (k, (t, v)) in keys.iter().enumerate() {
            if k > 0 && t.value <= keys[k - 1].0.value {
                self.error(
                    Diagnostic::error(t.span, "gradient keys must be in increasing order of life")
                        .with_label(format!("not after {}", keys[k - 1].0.value)),
                );
                return None;
            }
            let h = self.input(v, ty, ctx, "a gradient value")?;
            ty = Some(self.exprs[h].ty);
            vals.push((t.value as f32, h));
        }
        let ty = ty.expect("at least one key");
        let life = self.life(i.span);
        let mut acc = vals[0].1;
        for (k, w) in vals.windows(2).enumerate() {
            let ((t0, _), (t1, v1)) = (w[0], w[1]);
            if !(1.0 / (t1 - t0)).is_finite() {
                self.error(
                    Diagnostic::error(keys[k + 1].0.span, "gradient keys are too close together")
                        .with_label(format!("no room to blend after {}", keys[k].0.value)),
                );
                return None;
            }
            // saturate((life - t0) / (t1 - t0)) blends toward the next key.
            let t0c = self.add(ExprKind::Const([t0, 0.0, 0.0, 0.0]), Ty::F32, i.span);
            let inv = self.add(
                ExprKind::Const([1.0 / (t1 - t0), 0.0, 0.0, 0.0]),
                Ty::F32,
                i.span,
            );
            let d = self.add(ExprKind::Binary(BinOp::Sub, life, t0c), Ty::F32, i.span);
            let s = self.add(ExprKind::Binary(BinOp::Mul, d, inv), Ty::F32, i.span);
            let f = self.add(ExprKind::Call(Func::Saturate, vec![s]), Ty::F32, i.span);
            let f = self.splat(f, ty.width(), i.span);
            acc = self.add(ExprKind::Call(Func::Mix, vec![acc, v1, f]), ty, i.span);
        }
        Some(acc)
    }

    /// saturate(age / lifetime)
    fn life(&mut self, span: Span) -> Handle<Expr> {
        let age = self
            .attrs
            .find(|a| a.role == AttrRole::Age)
            .expect("built-in");
        let lifetime = self
            .attrs
            .find(|a| a.role == AttrRole::Lifetime)
            .expect("built-in");
        let a = self.add(ExprKind::Attr(age), Ty::F32, span);
        let l = self.add(ExprKind::Attr(lifetime), Ty::F32, span);
        let q = self.add(ExprKind::Binary(BinOp::Div, a, l), Ty::F32, span);
        self.add(ExprKind::Call(Func::Saturate, vec![q]), Ty::F32, span)
    }

    fn splat(&mut self, h: Handle<Expr>, width: usize, span: Span) -> Handle<Expr> {
        if width == 1 || self.exprs[h].ty.width() == width {
            h
        } else {
            self.add(ExprKind::Construct(vec![h]), Ty::vector(width), span)
        }
    }

    fn param(&mut self, p: &fx::Name) -> Option<Handle<Param>> {
        self.param_named(&p.value, p.span)
    }

    fn param_named(&mut self, name: &str, span: Span) -> Option<Handle<Param>> {
        if let Some(h) = self.params.find(|x| x.name == name) {
            return Some(h);
        }
        let names: Vec<String> = self.params.iter().map(|(_, p)| p.name.clone()).collect();
        self.error(
            Diagnostic::error(span, format!("unknown parameter `{name}`"))
                .with_label("not a parameter of this effect")
                .with_help(name_help(
                    "parameters",
                    name,
                    names.iter().map(String::as_str),
                )),
        );
        None
    }

    fn attr_ref(&mut self, name: &str, span: Span) -> Option<Handle<Expr>> {
        if let Some(h) = self.attrs.find(|a| a.name == name) {
            let ty = self.attrs[h].ty;
            return Some(self.add(ExprKind::Attr(h), ty, span));
        }
        self.unknown_attribute(name, span);
        None
    }

    /// "unknown attribute", with a close name or how to declare one.
    fn unknown_attribute(&mut self, name: &str, span: Span) {
        let names: Vec<String> = self.attrs.iter().map(|(_, a)| a.name.clone()).collect();
        let mut d = Diagnostic::error(span, format!("unknown attribute `{name}`"))
            .with_label("not an attribute of this effect")
            .with_help(name_help(
                "attributes",
                name,
                names.iter().map(String::as_str),
            ));
        if diag::suggest(name, names.iter().map(String::as_str)).is_empty() {
            d = d.with_help(format!(
                "declare it, e.g. `attributes: {{ \"{name}\": F32 }}`"
            ));
        }
        self.error(d);
    }

    /// A reference to a `Value` node, lowering it first if need be.
    fn value_ref(&mut self, name: &str, span: Span, ctx: Ctx) -> Option<Handle<Expr>> {
        let Some(index) = self.value_defs.iter().position(|(n, _, _)| *n == name) else {
            let mut d = match self.node_kinds.get(name) {
                Some((kind, _)) => {
                    Diagnostic::error(span, format!("`{name}` is a {kind} node, not a Value node"))
                        .with_label("only Value nodes can be read")
                }
                None => Diagnostic::error(span, format!("unknown node `{name}`"))
                    .with_label("no Value node has this name"),
            };
            let names: Vec<&str> = self.value_defs.iter().map(|(n, _, _)| *n).collect();
            d = d.with_help(name_help("Value nodes", name, names.iter().copied()));
            self.error(d);
            return None;
        };
        let h = match self.value_state[index] {
            ValueState::Done(h) => h,
            ValueState::Failed => return None,
            ValueState::InProgress => {
                let start = self
                    .value_stack
                    .iter()
                    .position(|&i| i == index)
                    .unwrap_or(0);
                let mut path: Vec<&str> = self.value_stack[start..]
                    .iter()
                    .map(|&i| self.value_defs[i].0)
                    .collect();
                path.push(name);
                let (_, def_span, _) = self.value_defs[index];
                self.error(
                    Diagnostic::error(span, format!("value `{name}` depends on itself"))
                        .with_label(format!("cycle: {}", path.join(" -> ")))
                        .with_related(def_span, "defined here"),
                );
                // Mark the cycle's members failed so each is reported once.
                for &i in &self.value_stack[start..] {
                    self.value_state[i] = ValueState::Failed;
                }
                return None;
            }
            ValueState::Pending => self.lower_value(index)?,
        };
        self.used_values.insert(h);
        self.mark_used_values(self.values[h].expr);
        let expr = self.values[h].expr;
        let ty = self.exprs[expr].ty;
        let mut uses_direction = false;
        let mut uses_rand = false;
        let values = &self.values;
        walk(
            &self.exprs,
            &|v| values[v].expr,
            expr,
            &mut |e| match e.kind {
                ExprKind::Builtin(Builtin::Direction) => uses_direction = true,
                ExprKind::Rand { .. } => uses_rand = true,
                _ => {}
            },
        );
        if uses_direction && ctx != Ctx::Birth {
            self.error(
                Diagnostic::error(
                    span,
                    format!("value `{name}` reads `direction`, which exists only at birth"),
                )
                .with_label("used outside a Spawn's `init`"),
            );
            return None;
        }
        if uses_rand && ctx == Ctx::Render {
            self.error(no_random_in_render(span));
            return None;
        }
        Some(self.add(ExprKind::Value(h), ty, span))
    }

    fn mark_used_values(&mut self, root: Handle<Expr>) {
        let mut found = Vec::new();
        let values = &self.values;
        walk(&self.exprs, &|v| values[v].expr, root, &mut |e| {
            if let ExprKind::Value(v) = e.kind {
                found.push(v);
            }
        });
        self.used_values.extend(found);
    }

    fn lower_value(&mut self, index: usize) -> Option<Handle<ValueNode>> {
        self.value_state[index] = ValueState::InProgress;
        self.value_stack.push(index);
        let (name, span, input) = self.value_defs[index];
        // A value is typed once; its context restrictions are checked where it is used.
        let result = self.input_any(input, Ctx::Birth);
        self.value_stack.pop();
        if self.value_state[index] == ValueState::Failed {
            return None;
        }
        match result {
            Some(expr) => {
                let h = self.values.append(ValueNode {
                    name: name.to_string(),
                    expr,
                    span,
                });
                self.value_state[index] = ValueState::Done(h);
                Some(h)
            }
            None => {
                self.value_state[index] = ValueState::Failed;
                None
            }
        }
    }

    fn text_span(&self, map: TextSpan, range: std::ops::Range<usize>) -> Span {
        let TextSpan(lit) = map;
        let text = self.file.text();
        if lit.end as usize > text.len() {
            return lit;
        }
        let start = string_content_offset(text, lit, range.start);
        let end = string_content_offset(text, lit, range.end);
        Span::new(start, end)
    }

    /// Type-checks an expression's syntax tree into the arena.
    fn check(&mut self, ast: &Ast, ctx: Ctx, map: TextSpan) -> Option<Handle<Expr>> {
        let span = self.text_span(map, ast.range.clone());
        match &ast.kind {
            AstKind::Num(n) => {
                Some(self.add(ExprKind::Const([*n as f32, 0.0, 0.0, 0.0]), Ty::F32, span))
            }
            AstKind::Name(name) => self.name(name, span, ctx),
            AstKind::Member(base, field, frange) => {
                let fspan = self.text_span(map, frange.clone());
                if let AstKind::Name(b) = &base.kind
                    && b == "params"
                {
                    let h = self.param_named(field, fspan)?;
                    let ty = self.params[h].ty;
                    return Some(self.add(ExprKind::Param(h), ty, span));
                }
                let b = self.check(base, ctx, map)?;
                self.swizzle(b, field, fspan, span)
            }
            AstKind::Call(name, nrange, args) => {
                let nspan = self.text_span(map, nrange.clone());
                let mut hs = Vec::new();
                let mut failed = false;
                for a in args {
                    match self.check(a, ctx, map) {
                        Some(h) => hs.push(h),
                        None => failed = true,
                    }
                }
                if failed {
                    return None;
                }
                self.call(name, nspan, span, hs, ctx)
            }
            AstKind::Unary(op, inner) => {
                let a = self.check(inner, ctx, map)?;
                let ty = self.exprs[a].ty;
                let ok = match op {
                    UnOp::Neg => ty.is_numeric(),
                    UnOp::Not => ty == Ty::Bool,
                };
                if !ok {
                    let sym = if *op == UnOp::Neg { "-" } else { "!" };
                    self.error(
                        Diagnostic::error(span, format!("cannot apply `{sym}` to {}", ty.name()))
                            .with_label(format!("this is {}", ty.name())),
                    );
                    return None;
                }
                Some(self.add(ExprKind::Unary(*op, a), ty, span))
            }
            AstKind::Binary(op, x, y) => {
                let a = self.check(x, ctx, map);
                let b = self.check(y, ctx, map);
                let (a, b) = (a?, b?);
                self.binary(*op, a, b, span)
            }
            AstKind::Ternary(c, x, y) => {
                let cond = self.check(c, ctx, map);
                let a = self.check(x, ctx, map);
                let b = self.check(y, ctx, map);
                let (cond, a, b) = (cond?, a?, b?);
                if self.exprs[cond].ty != Ty::Bool {
                    let t = self.exprs[cond].ty;
                    self.error(
                        Diagnostic::error(
                            self.exprs[cond].span,
                            format!("the condition of `?:` must be bool, found {}", t.name()),
                        )
                        .with_label("compare it: `x > 0.0`"),
                    );
                    return None;
                }
                let (ta, tb) = (self.exprs[a].ty, self.exprs[b].ty);
                let ty = if ta == tb {
                    ta
                } else if ta.is_numeric() && tb.is_numeric() && (ta == Ty::F32 || tb == Ty::F32) {
                    if ta == Ty::F32 { tb } else { ta }
                } else {
                    self.error(
                        Diagnostic::error(
                            span,
                            format!(
                                "the branches of `?:` differ: {} and {}",
                                ta.name(),
                                tb.name()
                            ),
                        )
                        .with_label("both must have one type"),
                    );
                    return None;
                };
                let a = self.splat(a, ty.width(), span);
                let b = self.splat(b, ty.width(), span);
                Some(self.add(
                    ExprKind::Select {
                        cond,
                        accept: a,
                        reject: b,
                    },
                    ty,
                    span,
                ))
            }
        }
    }

    fn name(&mut self, name: &str, span: Span, ctx: Ctx) -> Option<Handle<Expr>> {
        let c = |v: f32| ExprKind::Const([v, 0.0, 0.0, 0.0]);
        match name {
            "time" => return Some(self.add(ExprKind::Builtin(Builtin::Time), Ty::F32, span)),
            "dt" => return Some(self.add(ExprKind::Builtin(Builtin::Dt), Ty::F32, span)),
            "pi" => return Some(self.add(c(std::f32::consts::PI), Ty::F32, span)),
            "tau" => return Some(self.add(c(std::f32::consts::TAU), Ty::F32, span)),
            "true" => return Some(self.add(c(1.0), Ty::Bool, span)),
            "false" => return Some(self.add(c(0.0), Ty::Bool, span)),
            "life" => return Some(self.life(span)),
            "direction" => {
                if ctx != Ctx::Birth {
                    self.error(
                        Diagnostic::error(span, "`direction` exists only at birth")
                            .with_label("use it in a Spawn's `init`"),
                    );
                    return None;
                }
                return Some(self.add(ExprKind::Builtin(Builtin::Direction), Ty::Vec3, span));
            }
            "params" => {
                self.error(
                    Diagnostic::error(span, "`params` needs a parameter name")
                        .with_label("write `params.NAME`"),
                );
                return None;
            }
            _ => {}
        }
        if self.attrs.find(|a| a.name == name).is_some() {
            return self.attr_ref(name, span);
        }
        if self.value_defs.iter().any(|(n, _, _)| *n == name) {
            return self.value_ref(name, span, ctx);
        }
        let mut names: Vec<String> = self.attrs.iter().map(|(_, a)| a.name.clone()).collect();
        names.extend(self.value_defs.iter().map(|(n, _, _)| n.to_string()));
        names.extend(["time", "dt", "life", "pi", "tau"].map(String::from));
        if ctx == Ctx::Birth {
            names.push("direction".into());
        }
        let mut d = Diagnostic::error(span, format!("unknown name `{name}`"))
            .with_label("not an attribute, value or built-in");
        if self.params.find(|p| p.name == name).is_some() {
            d = d.with_help(format!("`{name}` is a parameter: write `params.{name}`"));
        } else if expr::function(name).is_some() || expr::FUNCTION_NAMES.contains(&name) {
            d = d.with_help(format!("`{name}` is a function: write `{name}(..)`"));
        } else {
            d = d.with_help(name_help("names", name, names.iter().map(String::as_str)));
        }
        self.error(d);
        None
    }

    fn swizzle(
        &mut self,
        base: Handle<Expr>,
        field: &str,
        fspan: Span,
        span: Span,
    ) -> Option<Handle<Expr>> {
        let ty = self.exprs[base].ty;
        let sets = ["xyzw", "rgba"];
        let comps: Option<Vec<u8>> = sets.iter().find_map(|set| {
            field
                .chars()
                .map(|c| set.find(c).map(|i| i as u8))
                .collect::<Option<Vec<u8>>>()
        });
        let bad = |this: &mut Self, label: String| {
            this.error(
                Diagnostic::error(fspan, format!("no component `{field}` on {}", ty.name()))
                    .with_label(label),
            );
            None
        };
        if ty.width() < 2 || ty == Ty::Bool {
            return bad(self, format!("{} has no components", ty.name()));
        }
        let Some(comps) = comps else {
            return bad(self, "swizzles use `xyzw` or `rgba`".into());
        };
        if comps.len() > 4 {
            return bad(self, "at most four components".into());
        }
        if comps.iter().any(|c| *c as usize >= ty.width()) {
            return bad(
                self,
                format!("{} has only {} components", ty.name(), ty.width()),
            );
        }
        let mut idx = [0u8; 4];
        idx[..comps.len()].copy_from_slice(&comps);
        Some(self.add(ExprKind::Swizzle(base, idx), Ty::vector(comps.len()), span))
    }

    fn binary(
        &mut self,
        op: BinOp,
        a: Handle<Expr>,
        b: Handle<Expr>,
        span: Span,
    ) -> Option<Handle<Expr>> {
        let (ta, tb) = (self.exprs[a].ty, self.exprs[b].ty);
        let mismatch = |this: &mut Self, why: &str| {
            this.error(
                Diagnostic::error(
                    span,
                    format!(
                        "cannot apply `{}` to {} and {}",
                        op.symbol(),
                        ta.name(),
                        tb.name()
                    ),
                )
                .with_label(why.to_string()),
            );
            None
        };
        match op {
            BinOp::Add | BinOp::Sub | BinOp::Mul | BinOp::Div | BinOp::Rem => {
                if !ta.is_numeric() || !tb.is_numeric() {
                    return mismatch(self, "arithmetic needs numbers");
                }
                let ty = if ta == tb || tb == Ty::F32 {
                    ta
                } else if ta == Ty::F32 {
                    tb
                } else {
                    return mismatch(self, "vectors of different sizes");
                };
                Some(self.add(ExprKind::Binary(op, a, b), ty, span))
            }
            BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge | BinOp::Eq | BinOp::Ne => {
                if ta != Ty::F32 || tb != Ty::F32 {
                    return mismatch(self, "comparisons take two f32 values");
                }
                Some(self.add(ExprKind::Binary(op, a, b), Ty::Bool, span))
            }
            BinOp::And | BinOp::Or => {
                if ta != Ty::Bool || tb != Ty::Bool {
                    return mismatch(self, "`&&` and `||` take two bool values");
                }
                Some(self.add(ExprKind::Binary(op, a, b), Ty::Bool, span))
            }
        }
    }

    fn call(
        &mut self,
        name: &str,
        nspan: Span,
        span: Span,
        args: Vec<Handle<Expr>>,
        ctx: Ctx,
    ) -> Option<Handle<Expr>> {
        let tys: Vec<Ty> = args.iter().map(|h| self.exprs[*h].ty).collect();
        let arity = |this: &mut Self, n: usize| {
            if args.len() != n {
                this.error(
                    Diagnostic::error(
                        span,
                        format!(
                            "`{name}` takes {n} argument{}, found {}",
                            if n == 1 { "" } else { "s" },
                            args.len()
                        ),
                    )
                    .with_label("wrong number of arguments"),
                );
                false
            } else {
                true
            }
        };
        let random = |this: &mut Self| {
            if ctx == Ctx::Render {
                this.error(no_random_in_render(nspan));
                false
            } else {
                true
            }
        };
        match name {
            "vec2" | "vec3" | "vec4" => {
                let n = (name.as_bytes()[3] - b'0') as usize;
                if tys.iter().any(|t| !t.is_numeric()) {
                    self.error(
                        Diagnostic::error(span, format!("`{name}` takes numbers"))
                            .with_label("found bool"),
                    );
                    return None;
                }
                let total: usize = tys.iter().map(|t| t.width()).sum();
                if !(total == n || (args.len() == 1 && total == 1)) {
                    self.error(
                        Diagnostic::error(
                            span,
                            format!("`{name}` needs {n} components, found {total}"),
                        )
                        .with_label("components do not add up"),
                    );
                    return None;
                }
                return Some(self.add(ExprKind::Construct(args), Ty::vector(n), span));
            }
            "rand" => {
                if !arity(self, 0) || !random(self) {
                    return None;
                }
                return Some(self.rand(span));
            }
            "uniform" => {
                if !arity(self, 2) || !random(self) {
                    return None;
                }
                let (ta, tb) = (tys[0], tys[1]);
                if ta != tb || !ta.is_numeric() {
                    self.error(
                        Diagnostic::error(
                            span,
                            format!(
                                "`uniform` needs two values of one type, found {} and {}",
                                ta.name(),
                                tb.name()
                            ),
                        )
                        .with_label("low and high differ"),
                    );
                    return None;
                }
                return Some(self.uniform(args[0], args[1], ta, span));
            }
            "rand_dir" => {
                if !arity(self, 0) || !random(self) {
                    return None;
                }
                return Some(self.rand_dir(span));
            }
            _ => {}
        }
        let Some((func, sig)) = expr::function(name) else {
            let mut d = Diagnostic::error(nspan, format!("unknown function `{name}`"))
                .with_label("not a built-in function");
            d = d.with_help(name_help(
                "functions",
                name,
                expr::FUNCTION_NAMES.iter().copied(),
            ));
            self.error(d);
            return None;
        };
        let wrong = |this: &mut Self, want: &str| {
            let found: Vec<&str> = tys.iter().map(|t| t.name()).collect();
            this.error(
                Diagnostic::error(
                    span,
                    format!("`{name}` takes {want}, found ({})", found.join(", ")),
                )
                .with_label("wrong argument types"),
            );
            None
        };
        match sig {
            Signature::Componentwise(n) => {
                if !arity(self, n) {
                    return None;
                }
                if tys.iter().any(|t| !t.is_numeric()) {
                    return wrong(self, "numbers");
                }
                let width = tys.iter().map(|t| t.width()).max().unwrap_or(1);
                if tys.iter().any(|t| t.width() != 1 && t.width() != width) {
                    return wrong(self, "f32 or vectors of one size");
                }
                let args: Vec<_> = args
                    .into_iter()
                    .map(|a| self.splat(a, width, span))
                    .collect();
                Some(self.add(ExprKind::Call(func, args), Ty::vector(width), span))
            }
            Signature::Reduce1 => {
                if !arity(self, 1) {
                    return None;
                }
                if !tys[0].is_numeric() {
                    return wrong(self, "a number or vector");
                }
                Some(self.add(ExprKind::Call(func, args), Ty::F32, span))
            }
            Signature::Reduce2 => {
                if !arity(self, 2) {
                    return None;
                }
                if tys[0] != tys[1]
                    || !tys[0].is_numeric()
                    || (func == Func::Dot && tys[0] == Ty::F32)
                {
                    return wrong(self, "two vectors of one size");
                }
                Some(self.add(ExprKind::Call(func, args), Ty::F32, span))
            }
            Signature::VectorUnary => {
                if !arity(self, 1) {
                    return None;
                }
                if tys[0].width() < 2 || tys[0] == Ty::Bool {
                    return wrong(self, "a vector");
                }
                Some(self.add(ExprKind::Call(func, args), tys[0], span))
            }
            Signature::VectorBinary => {
                if !arity(self, 2) {
                    return None;
                }
                if tys[0] != tys[1] || tys[0].width() < 2 || tys[0] == Ty::Bool {
                    return wrong(self, "two vectors of one size");
                }
                Some(self.add(ExprKind::Call(func, args), tys[0], span))
            }
            Signature::Cross => {
                if !arity(self, 2) {
                    return None;
                }
                if tys[0] != Ty::Vec3 || tys[1] != Ty::Vec3 {
                    return wrong(self, "(vec3, vec3)");
                }
                Some(self.add(ExprKind::Call(func, args), Ty::Vec3, span))
            }
            Signature::NoiseScalar | Signature::NoiseVector => {
                if !arity(self, 1) {
                    return None;
                }
                if tys[0] != Ty::Vec3 {
                    return wrong(self, "a vec3 point");
                }
                let ty = if sig == Signature::NoiseScalar {
                    Ty::F32
                } else {
                    Ty::Vec3
                };
                Some(self.add(ExprKind::Call(func, args), ty, span))
            }
        }
    }

    /// A uniformly distributed unit vector from two random numbers.
    fn rand_dir(&mut self, span: Span) -> Handle<Expr> {
        let c =
            |this: &mut Self, v: f32| this.add(ExprKind::Const([v, 0.0, 0.0, 0.0]), Ty::F32, span);
        let f = Ty::F32;
        let r1 = self.rand(span);
        let r2 = self.rand(span);
        let two = c(self, 2.0);
        let one = c(self, 1.0);
        let tau = c(self, std::f32::consts::TAU);
        // z = 2 r1 - 1; phi = tau r2; rho = sqrt(max(1 - z², 0))
        let z2 = self.add(ExprKind::Binary(BinOp::Mul, two, r1), f, span);
        let z = self.add(ExprKind::Binary(BinOp::Sub, z2, one), f, span);
        let phi = self.add(ExprKind::Binary(BinOp::Mul, tau, r2), f, span);
        let zz = self.add(ExprKind::Binary(BinOp::Mul, z, z), f, span);
        let rr = self.add(ExprKind::Binary(BinOp::Sub, one, zz), f, span);
        let zero = c(self, 0.0);
        let rr = self.add(ExprKind::Call(Func::Max, vec![rr, zero]), f, span);
        let rho = self.add(ExprKind::Call(Func::Sqrt, vec![rr]), f, span);
        let cp = self.add(ExprKind::Call(Func::Cos, vec![phi]), f, span);
        let sp = self.add(ExprKind::Call(Func::Sin, vec![phi]), f, span);
        let x = self.add(ExprKind::Binary(BinOp::Mul, rho, cp), f, span);
        let y = self.add(ExprKind::Binary(BinOp::Mul, rho, sp), f, span);
        self.add(ExprKind::Construct(vec![x, y, z]), Ty::Vec3, span)
    }

    /// Appends an expression, folding it when all its inputs are constant
    /// and dropping identities (x + 0, x - 0, x * 1, x / 1).
    fn add(&mut self, kind: ExprKind, ty: Ty, span: Span) -> Handle<Expr> {
        if let ExprKind::Binary(op, a, b) = &kind {
            let is = |h: Handle<Expr>, v: f32| matches!(self.exprs[h].kind, ExprKind::Const(c) if self.exprs[h].ty == Ty::F32 && c[0] == v);
            let same = |h: Handle<Expr>| self.exprs[h].ty == ty;
            match op {
                BinOp::Add if is(*b, 0.0) && same(*a) => return *a,
                BinOp::Add if is(*a, 0.0) && same(*b) => return *b,
                BinOp::Sub if is(*b, 0.0) && same(*a) => return *a,
                BinOp::Mul | BinOp::Div if is(*b, 1.0) && same(*a) => return *a,
                BinOp::Mul if is(*a, 1.0) && same(*b) => return *b,
                _ => {}
            }
        }
        let foldable = {
            let is_const = |h: &Handle<Expr>| matches!(self.exprs[*h].kind, ExprKind::Const(_));
            match &kind {
                ExprKind::Unary(_, a) | ExprKind::Swizzle(a, _) => is_const(a),
                ExprKind::Binary(_, a, b) => is_const(a) && is_const(b),
                ExprKind::Call(f, args) => {
                    !matches!(f, Func::Noise | Func::Curl) && args.iter().all(is_const)
                }
                ExprKind::Construct(args) => args.iter().all(is_const),
                ExprKind::Select {
                    cond,
                    accept,
                    reject,
                } => is_const(cond) && is_const(accept) && is_const(reject),
                _ => false,
            }
        };
        let h = self.exprs.append(Expr { kind, ty, span });
        if foldable {
            let values = &self.values;
            if let Some(v) = eval_in(&self.exprs, &|v| values[v].expr, h, &Constants) {
                if v.iter().take(ty.width()).all(|x| x.is_finite()) {
                    self.exprs[h].kind = ExprKind::Const(v);
                } else {
                    self.error(
                        Diagnostic::error(span, "this constant expression is not a finite number")
                            .with_label("division by zero, or a value out of range"),
                    );
                }
            }
        }
        h
    }
}

fn no_random_in_render(span: Span) -> Diagnostic {
    Diagnostic::error(span, "random numbers are not allowed in `render`")
        .with_label("they would change every frame")
        .with_help("draw them at birth into an attribute, and read that")
}

fn example_vector(width: usize) -> &'static str {
    match width {
        2 => "(x, y)",
        3 => "(x, y, z)",
        _ => "(r, g, b, a)",
    }
}

/// Visits every expression reachable from `root` through value nodes.
fn walk(
    exprs: &Arena<Expr>,
    value_expr: &dyn Fn(Handle<ValueNode>) -> Handle<Expr>,
    root: Handle<Expr>,
    f: &mut dyn FnMut(&Expr),
) {
    let e = &exprs[root];
    f(e);
    match &e.kind {
        ExprKind::Value(v) => walk(exprs, value_expr, value_expr(*v), f),
        ExprKind::Unary(_, a) | ExprKind::Swizzle(a, _) => walk(exprs, value_expr, *a, f),
        ExprKind::Binary(_, a, b) => {
            walk(exprs, value_expr, *a, f);
            walk(exprs, value_expr, *b, f);
        }
        ExprKind::Call(_, args) | ExprKind::Construct(args) => {
            for a in args {
                walk(exprs, value_expr, *a, f);
            }
        }
        ExprKind::Select {
            cond,
            accept,
            reject,
        } => {
            walk(exprs, value_expr, *cond, f);
            walk(exprs, value_expr, *accept, f);
            walk(exprs, value_expr, *reject, f);
        }
        _ => {}
    }
}

impl fx::Effect {
    /// Where to point when the problem is the node table as a whole.
    fn nodes_span(&self) -> Span {
        self.nodes
            .iter()
            .next()
            .map_or(self.name.span, |(n, _)| n.span)
    }
}

/// Death bookkeeping and the stateless test.
fn analyze(effect: &mut Effect) {
    let age = effect.builtin_attr(AttrRole::Age);
    let lifetime = effect.builtin_attr(AttrRole::Lifetime);
    let writes_life = effect
        .ops
        .iter()
        .any(|o| matches!(o.kind, OpKind::Set { attr, .. } if attr == age || attr == lifetime));
    let kill_age = effect.has_kill_age();
    let cpu_evaluable = |e: &Effect, h: Handle<Expr>| {
        let mut ok = true;
        e.visit(h, &mut |x| match x.kind {
            ExprKind::Attr(_) | ExprKind::Builtin(Builtin::Direction) => ok = false,
            ExprKind::Call(Func::Noise | Func::Curl, _) => ok = false,
            _ => {}
        });
        ok
    };
    effect.cpu_lifetimes = kill_age
        && !writes_life
        && effect.allocator == Allocator::CpuHeap
        && effect.emitters.iter().all(|em| {
            em.init
                .iter()
                .find(|(a, _)| *a == lifetime)
                .is_some_and(|(_, h)| cpu_evaluable(effect, *h))
        });
    effect.gpu_deaths = effect.ops.iter().any(|o| match &o.kind {
        OpKind::Kill(KillRule::Age) => !effect.cpu_lifetimes,
        OpKind::Kill(_) => true,
        OpKind::Collide(c) => c.contact == Contact::Kill,
        _ => false,
    });
    effect.statefulness = stateless(effect);
}

fn stateless(effect: &Effect) -> Statefulness {
    let stateful = |reason: String| Statefulness::Stateful { reason };
    if effect.allocator != Allocator::CpuHeap {
        return stateful("the GPU free list frees slots on the GPU, which takes a pass".into());
    }
    if effect.has_kill_age() && !effect.cpu_lifetimes {
        return stateful("lifetimes are only known on the GPU".into());
    }
    let konst = |h: Handle<Expr>| match effect.exprs[h].kind {
        ExprKind::Const(c) => Some(c),
        _ => None,
    };
    let mut form = ClosedForm {
        accel: [0.0; 3],
        damping: 0.0,
        wind_term: [0.0; 3],
    };
    for op in &effect.ops {
        let why = |what: &str| format!("node `{}` ({}) {what}", op.name, op.kind_name);
        match &op.kind {
            OpKind::Accelerate(a) => match konst(*a) {
                Some(c) => (0..3).for_each(|i| form.accel[i] += c[i]),
                None => return stateful(why("is not a constant acceleration")),
            },
            OpKind::Drag(k) => match konst(*k) {
                Some(c) => form.damping += c[0],
                None => return stateful(why("is not a constant drag")),
            },
            OpKind::Wind { velocity, coupling } => match (konst(*velocity), konst(*coupling)) {
                (Some(w), Some(c)) => {
                    form.damping += c[0];
                    (0..3).for_each(|i| form.wind_term[i] += c[0] * w[i]);
                }
                _ => return stateful(why("is not a constant wind")),
            },
            OpKind::Kill(KillRule::Age) => {}
            OpKind::Collide(_) => return stateful(why("reacts to where the particle is")),
            OpKind::Kill(_) => return stateful(why("decides deaths from the particle's state")),
            OpKind::Set { .. } => return stateful(why("writes an attribute every step")),
            _ => return stateful(why("depends on the particle's state")),
        }
    }
    if !closed_form_is_finite(&form) {
        return stateful(
            "its closed form would overflow f32 (extreme acceleration or drag)".into(),
        );
    }
    Statefulness::Stateless(form)
}

/// Whether the closed form's constants, as the shader computes them from
/// literals, stay finite: naga folds constant expressions and rejects an
/// infinite result, so such an effect is simulated step by step instead.
fn closed_form_is_finite(form: &ClosedForm) -> bool {
    let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
    if !finite(&form.accel) || !finite(&form.wind_term) || !form.damping.is_finite() {
        return false;
    }
    form.damping == 0.0
        || (0..3).all(|i| ((form.accel[i] + form.wind_term[i]) / form.damping).is_finite())
}

/// Adds storage the back end needs but the author never sees.
fn add_hidden_attributes(effect: &mut Effect) {
    let mut update_rand = effect
        .ops
        .iter()
        .flat_map(|o| effect.op_exprs(o))
        .any(|h| effect.uses_random(h));
    update_rand |= effect.is_stateless()
        && effect
            .render
            .as_ref()
            .is_some_and(|r| effect.uses_random(r.size) || effect.uses_random(r.color));
    if update_rand && !effect.is_stateless() {
        effect.attributes.append(Attribute {
            name: "random_id".into(),
            ty: Ty::F32,
            role: AttrRole::RandomId,
            span: Span::default(),
        });
    }
    let sticks = effect
        .ops
        .iter()
        .any(|o| matches!(&o.kind, OpKind::Collide(c) if c.contact == Contact::Stick));
    if sticks {
        effect.attributes.append(Attribute {
            name: "stuck".into(),
            ty: Ty::F32,
            role: AttrRole::Stuck,
            span: Span::default(),
        });
    }
}
