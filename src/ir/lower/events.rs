//! `SubEmitter` nodes: what causes an event, how many newborns each gives,
//! the parent filter, and `parent.NAME` in their `init`. Must not know how
//! the GPU records events (that is codegen's).

use super::*;
use crate::effect::InputKind;
use crate::ir::{MAX_EVENT_COUNT, SubEmitter, Trigger};

impl<'a> Lowerer<'a> {
    /// A `SubEmitter` node. `update` is the effect's update list (a
    /// `Contact` names one of its `Collide` nodes).
    pub(super) fn sub_emitter(
        &mut self,
        name: &str,
        span: Span,
        s: &'a fx::SubEmitter,
        update: &[(&'a str, Span, &'a fx::Node)],
    ) -> Option<SubEmitter> {
        let on = match &s.on.value {
            fx::Event::Death => Some(Trigger::Death),
            fx::Event::Continuous(rate) => Some(Trigger::Continuous {
                rate: self.non_negative(rate, "a continuous event's rate"),
            }),
            fx::Event::Contact(collider) => self.contact_collider(collider, update),
        };
        let count = match &s.count {
            None => Some((1, 1)),
            Some(c) => self.event_count(c),
        };
        let when = s
            .when
            .as_ref()
            .and_then(|w| self.input(w, Some(Ty::Bool), Ctx::Update, "the `when` of a SubEmitter"));
        self.parent_inputs = true;
        let init = self.inits(name, &s.init);
        self.parent_inputs = false;
        Some(SubEmitter {
            name: name.to_string(),
            span,
            on: on?,
            count: count?,
            when: match (&s.when, when) {
                (Some(_), None) => return None,
                (_, w) => w,
            },
            init: init?,
        })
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
        let mut d = match self.node_kinds.get(name) {
            Some(("Collide", at)) => {
                Diagnostic::error(collider.span, format!("collider `{name}` is not in `update`"))
                    .with_label("it never collides, so no contact happens")
                    .with_related(*at, "defined here")
                    .with_help(format!("add \"{name}\" to `update`"))
            }
            Some((kind, at)) => Diagnostic::error(
                collider.span,
                format!("`{name}` is a {kind} node, not a collider"),
            )
            .with_label("a contact event names a `Collide` node")
            .with_related(*at, "defined here"),
            None => Diagnostic::error(collider.span, format!("unknown collider `{name}`"))
                .with_label("no `Collide` node has this name"),
        };
        let colliders: Vec<&str> = self
            .node_kinds
            .iter()
            .filter(|(_, (k, _))| *k == "Collide")
            .map(|(n, _)| *n)
            .collect();
        if !self.node_kinds.contains_key(name) {
            d = d.with_help(name_help_sorted("colliders", name, colliders));
        }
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
                        Diagnostic::error(i.span, format!("an event's count must be a whole number from 1 to {MAX_EVENT_COUNT}, found {x}"))
                            .with_label("newborns per event"),
                    );
                    None
                }
                _ => {
                    this.error(
                        Diagnostic::error(i.span, "an event's count is a number or `Uniform(a, b)`")
                            .with_label("not a number")
                            .with_help("newborns per event are decided when the event happens: write `count: 8` or `count: Uniform(4, 12)`"),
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

    /// `parent.NAME` in a `SubEmitter`'s `init`: the parent's attribute.
    pub(super) fn parent_ref(
        &mut self,
        field: &str,
        fspan: Span,
        span: Span,
    ) -> Option<Handle<Expr>> {
        if !self.parent_inputs || !self.value_stack.is_empty() {
            let mut d = Diagnostic::error(span, "`parent` exists only in a SubEmitter's `init`")
                .with_label(if self.value_stack.is_empty() {
                    "no parent here"
                } else {
                    "read in a value node"
                });
            d = d.with_help(if self.value_stack.is_empty() {
                "only births caused by an event have a parent: read it in the `init` of a `SubEmitter` node"
            } else {
                "write the expression that reads `parent` in the SubEmitter's `init` itself"
            });
            self.error(d);
            return None;
        }
        let Some(h) = self.attr_named(field) else {
            self.unknown_attribute(field, fspan);
            return None;
        };
        let ty = self.attrs[h].ty;
        Some(self.add(ExprKind::Builtin(Builtin::Parent(h)), ty, span))
    }

    /// Sub-emitters' births are made on the GPU: the effect must allocate
    /// there.
    pub(super) fn check_event_allocator(&mut self, src: &fx::Effect, subs: &[SubEmitter]) {
        let Some(first) = subs.first() else {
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
            .with_help("write `allocator: GpuFreeList` in the effect"),
        );
    }
}

/// "did you mean" over names listed in a stable order.
fn name_help_sorted(what: &str, name: &str, mut names: Vec<&str>) -> String {
    names.sort_unstable();
    crate::diag::name_help(what, name, names.into_iter())
}
