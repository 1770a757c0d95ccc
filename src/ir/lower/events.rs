//! `SubEmitter` nodes, from both sides: the system they give birth to
//! lowers their `init` (where `parent.NAME` reads the parent's record),
//! the parent system lowers what causes an event, how many newborns each
//! gives and the `when` filter (expressions of the parent). [`Systems`]
//! holds what one system's lowering needs of the rest of the effect, each system's
//! [`RecordLayout`] among them (where `parent.NAME` is). Must not know
//! how the GPU records events (that is codegen's).

use super::*;
use crate::effect::InputKind;
use crate::ir::{
    EventBirth, MAX_EVENT_COUNT, MAX_SUB_EMITTERS, RecordLayout, SubEmitter, Trigger,
    continuous_max,
};

/// One `SubEmitter` node of the effect.
pub struct EdgeSource<'a> {
    /// The index of the system whose particles cause the events.
    pub parent: usize,
    /// The index of the system the node is in (the one born).
    pub child: usize,
    /// The node's name.
    pub name: &'a str,
    /// The node's name in the file.
    pub span: Span,
    /// The node.
    pub node: &'a fx::SubEmitter,
}

/// The effect-wide facts one system's lowering needs: the systems' names
/// and the layouts of their event records, and every `SubEmitter` (an
/// edge), in file order.
pub struct Systems<'a> {
    /// Each system's name.
    pub names: Vec<&'a str>,
    /// The file's form (a one-system effect has no other system to name).
    pub form: fx::Form,
    /// Each system's event record, from its declared attributes.
    pub records: Vec<RecordLayout>,
    /// Every `SubEmitter`; its index is its edge.
    pub edges: Vec<EdgeSource<'a>>,
}

impl<'a> Systems<'a> {
    /// The systems of `effect`: `parent` names resolved (an unknown one
    /// is an error at it, with the names there are), at most
    /// [`MAX_SUB_EMITTERS`] sub-emitters in all.
    pub fn new(effect: &'a fx::Effect) -> Result<Systems<'a>, Vec<Diagnostic>> {
        let names: Vec<&str> = effect
            .systems
            .iter()
            .map(|s| s.name.value.as_str())
            .collect();
        let mut errors = Vec::new();
        let mut edges = Vec::new();
        for (child, src) in effect.systems.iter().enumerate() {
            for (name, node) in src.system.nodes.iter() {
                let fx::Node::SubEmitter(sub) = &node.value else {
                    continue;
                };
                let parent = match &sub.parent {
                    None => child,
                    Some(p) => match names.iter().position(|n| *n == p.value.as_str()) {
                        Some(i) if effect.form == fx::Form::Systems => i,
                        _ => {
                            let mut d =
                                Diagnostic::error(p.span, format!("unknown system `{}`", p.value))
                                    .with_label("the parent is a system of this effect");
                            d = if effect.form == fx::Form::OneSystem {
                                d.with_help(
                                    "this effect is one system: leave `parent` out, or declare `systems: {..}`",
                                )
                            } else {
                                d.with_help(crate::diag::name_help(
                                    "systems",
                                    &p.value,
                                    names.iter().copied(),
                                ))
                            };
                            errors.push(d);
                            continue;
                        }
                    },
                };
                if edges.len() == MAX_SUB_EMITTERS {
                    errors.push(
                        Diagnostic::error(name.span, format!("more than {MAX_SUB_EMITTERS} SubEmitter nodes in one effect"))
                            .with_label("one too many")
                            .with_help("merge sub-emitters that share a parent and a trigger: `when` and the init's expressions can tell the cases apart"),
                    );
                    continue;
                }
                edges.push(EdgeSource {
                    parent,
                    child,
                    name: &name.value,
                    span: name.span,
                    node: sub,
                });
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let records = effect
            .systems
            .iter()
            .map(|s| {
                RecordLayout::of(
                    s.system
                        .attributes
                        .iter()
                        .map(|(n, t)| (n.value.as_str(), attr_ty(t.value))),
                )
            })
            .collect();
        Ok(Systems {
            names,
            form: effect.form,
            records,
            edges,
        })
    }
}

fn attr_ty(t: fx::AttrType) -> Ty {
    match t {
        fx::AttrType::F32 => Ty::F32,
        fx::AttrType::Vec2 => Ty::Vec2,
        fx::AttrType::Vec3 => Ty::Vec3,
        fx::AttrType::Vec4 => Ty::Vec4,
    }
}

impl<'a> Lowerer<'a> {
    /// This system's `SubEmitter` node `name`: the births its events cause.
    pub(super) fn event_birth(
        &mut self,
        name: &str,
        span: Span,
        s: &'a fx::SubEmitter,
    ) -> Option<EventBirth> {
        let edge = self
            .systems
            .edges
            .iter()
            .position(|e| Some(e.child) == self.this && e.name == name)?;
        self.parent_inputs = Some(self.systems.edges[edge].parent);
        let init = self.inits(name, &s.init);
        self.parent_inputs = None;
        Some(EventBirth {
            name: name.to_string(),
            span,
            edge: edge as u32,
            init: init?,
        })
    }

    /// The events this system records: every `SubEmitter` of the effect
    /// whose parent it is. `update` is this system's update list (a
    /// `Contact` names one of its `Collide` nodes).
    pub(super) fn recorded_events(
        &mut self,
        update: &[(&'a str, Span, &'a fx::Node)],
    ) -> Vec<SubEmitter> {
        let systems = self.systems;
        let mut out = Vec::new();
        for (edge, e) in systems.edges.iter().enumerate() {
            if Some(e.parent) != self.this {
                continue;
            }
            let s = e.node;
            let on = match &s.on.value {
                fx::Event::Death => Some(Trigger::Death),
                fx::Event::Continuous(rate) => {
                    let rate = self.non_negative(rate, "a continuous event's rate");
                    Some(Trigger::Continuous {
                        rate,
                        most: continuous_max(self.time_step, rate),
                    })
                }
                fx::Event::Contact(collider) => self.contact_collider(collider, update),
            };
            let count = match &s.count {
                None => Some((1, 1)),
                Some(c) => self.event_count(c),
            };
            let when = match &s.when {
                None => Some(None),
                Some(w) => self
                    .input(w, Some(Ty::Bool), Ctx::Update, "the `when` of a SubEmitter")
                    .map(Some),
            };
            if let (Some(on), Some(count), Some(when)) = (on, count, when) {
                out.push(SubEmitter {
                    name: e.name.to_string(),
                    span: e.span,
                    edge: edge as u32,
                    on,
                    count,
                    when,
                });
            }
        }
        out
    }

    /// The `Collide` node a `Contact(..)` names: it must be in `update`.
    fn contact_collider(
        &mut self,
        collider: &fx::Name,
        update: &[(&'a str, Span, &'a fx::Node)],
    ) -> Option<Trigger> {
        let name = collider.value.as_str();
        if update
            .iter()
            .any(|(n, _, node)| *n == name && matches!(node, fx::Node::Collide(_)))
        {
            return Some(Trigger::Contact {
                collider: name.to_string(),
            });
        }
        let d = match self.node_kinds.get(name) {
            Some(("Collide", at)) => Diagnostic::error(
                collider.span,
                format!("collider `{name}` is not in `update`"),
            )
            .with_label("it never collides, so no contact happens")
            .with_related(*at, "defined here")
            .with_help(format!("add \"{name}\" to `update`")),
            Some((kind, at)) => Diagnostic::error(
                collider.span,
                format!("`{name}` is a {kind} node, not a collider"),
            )
            .with_label("a contact event names a `Collide` node")
            .with_related(*at, "defined here"),
            None => {
                let mut colliders: Vec<&str> = self
                    .node_kinds
                    .iter()
                    .filter(|(_, (k, _))| *k == "Collide")
                    .map(|(n, _)| *n)
                    .collect();
                colliders.sort_unstable();
                Diagnostic::error(collider.span, format!("unknown collider `{name}`"))
                    .with_label("no `Collide` node of the parent system has this name")
                    .with_help(crate::diag::name_help("colliders", name, colliders))
            }
        };
        self.error(d);
        None
    }

    /// `count`: a whole number, or `Uniform(a, b)` of whole numbers, each
    /// 1 to [`MAX_EVENT_COUNT`].
    fn event_count(&mut self, c: &fx::Input) -> Option<(u32, u32)> {
        let whole = |this: &mut Self, i: &fx::Input| -> Option<u32> {
            match &i.value {
                InputKind::Number(x)
                    if x.fract() == 0.0 && *x >= 1.0 && *x <= MAX_EVENT_COUNT as f64 =>
                {
                    Some(*x as u32)
                }
                InputKind::Number(x) => {
                    this.error(
                        Diagnostic::error(
                            i.span,
                            format!("an event's count must be a whole number from 1 to {MAX_EVENT_COUNT}, found {x}"),
                        )
                        .with_label("newborns per event"),
                    );
                    None
                }
                _ => {
                    this.error(
                        Diagnostic::error(i.span, "an event's count is a number or `Uniform(a, b)`")
                            .with_label("not a number")
                            .with_help("newborns per event are drawn when the event happens: write `count: 8` or `count: Uniform(4, 12)`"),
                    );
                    None
                }
            }
        };
        match &c.value {
            InputKind::Uniform(lo, hi) => {
                let (a, b) = (whole(self, lo), whole(self, hi));
                let (a, b) = (a?, b?);
                if a > b {
                    self.error(
                        Diagnostic::error(c.span, format!("`Uniform({a}, {b})` is empty"))
                            .with_label("the low end is above the high end"),
                    );
                    return None;
                }
                Some((a, b))
            }
            _ => whole(self, c).map(|n| (n, n)),
        }
    }

    /// `parent.NAME` in a `SubEmitter`'s `init`: where the parent's
    /// attribute is in the event's record.
    pub(super) fn parent_ref(
        &mut self,
        field: &str,
        fspan: Span,
        span: Span,
    ) -> Option<Handle<Expr>> {
        let parent = match self.parent_inputs {
            Some(p) if self.value_stack.is_empty() => p,
            _ => {
                let in_value = !self.value_stack.is_empty();
                self.error(
                    Diagnostic::error(span, "`parent` exists only in a SubEmitter's `init`")
                        .with_label(if in_value { "read in a value node" } else { "no parent here" })
                        .with_help(if in_value {
                            "write the expression that reads `parent` in the SubEmitter's `init` itself"
                        } else {
                            "only births caused by an event have a parent: read it in the `init` of a `SubEmitter` node"
                        }),
                );
                return None;
            }
        };
        let record = &self.systems.records[parent];
        let Some(field) = record.find(field) else {
            let names: Vec<&str> = record.fields.iter().map(|f| f.name.as_str()).collect();
            let of = match self.systems.form {
                fx::Form::Systems => format!("system `{}`", self.systems.names[parent]),
                fx::Form::OneSystem => "the effect".to_string(),
            };
            self.error(
                Diagnostic::error(fspan, format!("the parent has no attribute `{field}`"))
                    .with_label(format!("not an attribute of {of}"))
                    .with_help(crate::diag::name_help("attributes", field, names)),
            );
            return None;
        };
        let (read, ty) = (field.at, field.ty);
        Some(self.add(ExprKind::Builtin(Builtin::Parent(read)), ty, span))
    }

    /// A system born from events makes its births on the GPU: it must
    /// allocate there.
    pub(super) fn check_event_allocator(&mut self, src: &fx::System, births: &[EventBirth]) {
        let Some(first) = births.first() else {
            return;
        };
        if src
            .allocator
            .as_ref()
            .is_some_and(|a| a.value == fx::Allocator::GpuFreeList)
        {
            return;
        }
        let span = src.allocator.as_ref().map_or(first.span, |a| a.span);
        self.error(
            Diagnostic::error(
                span,
                format!(
                    "SubEmitter `{}` makes its births on the GPU, which needs `allocator: GpuFreeList`",
                    first.name
                ),
            )
            .with_label(if src.allocator.is_some() {
                "the CPU heap cannot see births the GPU decides"
            } else {
                "the default allocator is `CpuHeap`"
            })
            .with_help("write `allocator: GpuFreeList` in the system born from the events"),
        );
    }
}
