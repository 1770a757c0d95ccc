//! Emitters: rates, bursts, spawn shapes, initial values and the order
//! they are computed in, and the check that an emitter killed by age sets a
//! lifetime. Must not know how expressions are type-checked (it calls
//! `input`).

use super::*;
use crate::effect::InputKind;

impl<'a> Lowerer<'a> {
    pub(super) fn emitter(&mut self, name: &str, span: Span, s: &'a fx::Spawn) -> Option<Emitter> {
        let rate = s.rate.as_ref().and_then(|r| self.rate(r, name, "rate"));
        let per_meter = s
            .per_meter
            .as_ref()
            .and_then(|r| self.rate(r, name, "per_meter"));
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
        if s.rate.is_none() && s.per_meter.is_none() && s.bursts.is_empty() {
            self.diags.push(
                Diagnostic::warning(span, format!("emitter `{name}` never spawns"))
                    .with_label("no `rate`, `per_meter` or `bursts`"),
            );
        }
        let shape = self.spawn_shape(&s.shape);
        self.emitter_inputs = true;
        let init = self.inits(name, &s.init);
        self.emitter_inputs = false;
        let init = init?;
        Some(Emitter {
            name: name.to_string(),
            span,
            rate,
            per_meter,
            bursts,
            shape,
            init,
        })
    }

    /// An emitter's `init`: each attribute's initial value, in the order
    /// they must be computed in.
    pub(super) fn inits(
        &mut self,
        name: &str,
        init: &'a fx::Entries<fx::Name, fx::Input>,
    ) -> Option<Vec<(Handle<Attribute>, Handle<Expr>)>> {
        // Initial values, then the order they must be computed in.
        let mut inits: Vec<(Handle<Attribute>, Span, Handle<Expr>)> = Vec::new();
        let mut seen: HashMap<Handle<Attribute>, Span> = HashMap::new();
        for (attr_name, input) in init.iter() {
            let Some(attr) = self.attr_named(&attr_name.value) else {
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
        self.order_inits(name, inits)
    }

    /// A `rate` or a `per_meter` (`field`): a number 0 or more or an f32
    /// parameter, counted on the CPU each step.
    pub(super) fn rate(&mut self, r: &fx::Input, emitter: &str, field: &str) -> Option<Rate> {
        let unit = if field == "rate" {
            "particles per second"
        } else {
            "particles per metre moved"
        };
        match &r.value {
            InputKind::Number(x) => {
                if *x < 0.0 {
                    self.error(
                        Diagnostic::error(
                            r.span,
                            format!("{field} must not be negative, found {x}"),
                        )
                        .with_label(unit),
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
                            format!("{field} parameter `{}` must be f32", p.value),
                        )
                        .with_label(format!("is {}", self.params[h].ty.name())),
                    );
                }
                let range = ParamRange {
                    min: 0.0,
                    max: f32::MAX,
                    place: format!("the {field} of emitter `{emitter}`"),
                };
                let param = &mut self.params[h];
                if let Some(why) = range.check(param.default[0]) {
                    let d = Diagnostic::error(
                        param.default_span,
                        format!(
                            "parameter `{}` defaults to {}, {why}",
                            param.name, param.default[0]
                        ),
                    )
                    .with_label("the default")
                    .with_related(p.span, "read here");
                    self.error(d);
                }
                self.params[h].ranges.push(range);
                Some(Rate::Param(h))
            }
            _ => {
                self.error(
                    Diagnostic::error(
                        r.span,
                        format!("the {field} of `{emitter}` must be a number or `Param(..)`"),
                    )
                    .with_label("the CPU counts births each step, so this cannot be an expression"),
                );
                None
            }
        }
    }

    pub(super) fn spawn_shape(&mut self, s: &fx::Spanned<fx::Shape>) -> SpawnShape {
        match &s.value {
            fx::Shape::Mesh {
                file,
                scale,
                rotate,
                translate,
                on,
            } => {
                let placement = self.placement(scale, rotate, translate);
                let volume = on
                    .as_ref()
                    .is_some_and(|o| o.value == fx::MeshSpawn::Volume);
                self.spawn_mesh(file, &placement, volume, on.as_ref().map(|o| o.span))
            }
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

    /// Orders initial values so each one's inputs are computed before it:
    /// at each step the first (in the file) whose inputs are all computed.
    pub(super) fn order_inits(
        &mut self,
        emitter: &str,
        inits: Vec<(Handle<Attribute>, Span, Handle<Expr>)>,
    ) -> Option<Vec<(Handle<Attribute>, Handle<Expr>)>> {
        use std::cmp::Reverse;
        use std::collections::BinaryHeap;
        let index_of: HashMap<Handle<Attribute>, usize> = inits
            .iter()
            .enumerate()
            .map(|(i, (a, _, _))| (*a, i))
            .collect();
        // deps[i]: the other inits that init i reads (in order of first
        // reading; reading yourself means the default value).
        let deps: Vec<Vec<usize>> = inits
            .iter()
            .enumerate()
            .map(|(i, (_, _, e))| {
                let reads = self.summaries.reads(&self.exprs, &[*e]);
                reads
                    .attrs
                    .iter()
                    .filter_map(|r| index_of.get(r).copied())
                    .filter(|&j| j != i)
                    .collect()
            })
            .collect();
        let mut waiting: Vec<usize> = deps.iter().map(Vec::len).collect();
        let mut readers: Vec<Vec<usize>> = vec![Vec::new(); inits.len()];
        for (i, ds) in deps.iter().enumerate() {
            for &j in ds {
                readers[j].push(i);
            }
        }
        let mut ready: BinaryHeap<Reverse<usize>> = (0..inits.len())
            .filter(|&i| waiting[i] == 0)
            .map(Reverse)
            .collect();
        let mut done = vec![false; inits.len()];
        let mut order = Vec::new();
        while let Some(Reverse(i)) = ready.pop() {
            done[i] = true;
            order.push((inits[i].0, inits[i].2));
            for &r in &readers[i] {
                waiting[r] -= 1;
                if waiting[r] == 0 {
                    ready.push(Reverse(r));
                }
            }
        }
        if let Some(i) = (0..inits.len()).find(|&i| !done[i]) {
            let (a, span, _) = inits[i];
            let names: Vec<String> = deps[i]
                .iter()
                .filter(|&&j| !done[j])
                .map(|&j| format!("`{}`", self.attrs[inits[j].0].name))
                .collect();
            self.error(
                Diagnostic::error(
                    span,
                    format!("the initial values of `{emitter}` depend on each other in a cycle"),
                )
                .with_label(format!(
                    "`{}` reads {}, which read it back",
                    self.attrs[a].name,
                    names.join(", ")
                )),
            );
            return None;
        }
        Some(order)
    }

    pub(super) fn check_lifetimes(
        &mut self,
        effect: &System,
        emitters: &[(&str, Span, &fx::Spawn)],
    ) {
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
}
