//! `Neighbors(..)`: the grid's radius and bounds checked against the
//! memory the system may give it, the sums lowered where `other.NAME`,
//! `offset` and `distance` exist, and `NODE.NAME` resolved in the update.
//! Must not write the loop (that is codegen's `neighbors` pass).

use super::*;
use crate::diag::name_help;

/// What expressions see of the system's `Neighbors` node while the rest
/// of it lowers: its name and each sum's name and type.
pub(super) struct NeighborTable {
    pub(super) node: String,
    pub(super) sums: Vec<(String, Ty)>,
}

impl<'a> Lowerer<'a> {
    /// The system's `Neighbors` node (at most one), checked and lowered.
    pub(super) fn neighbors(
        &mut self,
        nodes: &[(&'a str, Span, &'a fx::Neighbors)],
        capacity: u32,
    ) -> Option<Neighbors> {
        let (&(name, span, n), rest) = nodes.split_first()?;
        for &(_, other, _) in rest {
            self.error(
                Diagnostic::error(other, "a system has at most one `Neighbors` node")
                    .with_related(span, "the first is here")
                    .with_help("put every sum into the first node's `sums`"),
            );
        }
        let radius = self.positive(&n.radius, "the neighbour radius");
        let (lo, hi) = (&n.bounds.value.0, &n.bounds.value.1);
        let (min, max) = (Self::vec3(lo), Self::vec3(hi));
        if (0..3).any(|i| max[i] <= min[i]) {
            self.error(
                Diagnostic::error(n.bounds.span, "the grid's bounds are empty")
                    .with_label(format!(
                        "max {max:?} is not above min {min:?} on every axis"
                    ))
                    .with_help("write `bounds: ((min x, y, z), (max x, y, z))`"),
            );
            return None;
        }
        if radius <= 0.0 {
            return None;
        }
        let across = |i: usize| (((max[i] - min[i]) / radius).ceil() as u64).max(1);
        let cells = across(0) * across(1) * across(2);
        let limit = crate::ir::cell_limit(capacity);
        if cells > limit {
            let fits =
                ((max[0] - min[0]) * (max[1] - min[1]) * (max[2] - min[2]) / limit as f32).cbrt();
            self.error(
                Diagnostic::error(
                    n.radius.span,
                    format!(
                        "a radius of {} makes {cells} grid cells over the bounds; at most {limit} fit ({} per particle slot, never fewer than {})",
                        n.radius.value,
                        crate::ir::CELLS_PER_SLOT,
                        crate::ir::MIN_CELL_LIMIT
                    ),
                )
                .with_label("too small for these bounds")
                .with_help(format!(
                    "make the radius at least {fits:.4}, or the bounds smaller"
                )),
            );
            return None;
        }
        let mut sums = Vec::new();
        let mut table = Vec::new();
        for (sum, input) in &n.sums.0 {
            self.neighbor_inputs = true;
            let h = self.input_any(input, Ctx::Neighbor);
            self.neighbor_inputs = false;
            let Some(h) = h else { continue };
            let ty = self.exprs[h].ty;
            if ty == Ty::Bool {
                self.error(
                    Diagnostic::error(input.span, format!("sum `{}` is a bool", sum.value))
                        .with_label("a sum adds numbers")
                        .with_help("count with `x ? 1.0 : 0.0`"),
                );
                continue;
            }
            let mut random = false;
            let mut nested = false;
            walk::each(&self.exprs, &self.values, &[h], |e| match &e.kind {
                ExprKind::Rand { .. } => random = true,
                ExprKind::Builtin(Builtin::NeighborSum(_)) => nested = true,
                _ => {}
            });
            if random || nested {
                let why = if random {
                    "a sum draws no random numbers: each pair would see another"
                } else {
                    "a sum cannot read the sums it is part of"
                };
                self.error(Diagnostic::error(input.span, why).with_label("in this sum"));
                continue;
            }
            table.push((sum.value.clone(), ty));
            sums.push(NeighborSum {
                name: sum.value.clone(),
                ty,
                expr: h,
            });
        }
        if sums.is_empty() && !n.sums.0.is_empty() {
            return None;
        }
        if sums.is_empty() {
            self.error(
                Diagnostic::error(span, "this `Neighbors` node has no sums")
                    .with_label("nothing to compute")
                    .with_help("add one: `sums: {\"count\": 1.0}`"),
            );
            return None;
        }
        self.neighbor_table = Some(NeighborTable {
            node: name.to_string(),
            sums: table,
        });
        Some(Neighbors {
            name: name.to_string(),
            span,
            radius,
            min,
            dims: [0, 1, 2].map(|i| across(i) as u32),
            sums,
        })
    }

    /// Whether `name` is the system's `Neighbors` node.
    pub(super) fn is_neighbors(&self, name: &str) -> bool {
        self.node_kinds
            .get(name)
            .is_some_and(|(kind, _)| *kind == "Neighbors")
    }

    /// `NODE.NAME`: sum `NAME` of the `Neighbors` node, in the update.
    pub(super) fn neighbor_sum_ref(
        &mut self,
        field: &str,
        fspan: Span,
        span: Span,
        ctx: Ctx,
    ) -> Option<Handle<Expr>> {
        if ctx != Ctx::Update || !self.value_stack.is_empty() || self.neighbor_inputs {
            let here = if !self.value_stack.is_empty() {
                "read in a value node"
            } else if self.neighbor_inputs {
                "read in a sum"
            } else {
                "not in the update"
            };
            self.error(
                Diagnostic::error(span, "neighbour sums exist only in the update's nodes")
                    .with_label(here)
                    .with_help("read them in a node listed in `update` (a `Force`, a `Set`), in its own expression"),
            );
            return None;
        }
        let table = self.neighbor_table.as_ref()?;
        let Some(k) = table.sums.iter().position(|(n, _)| n == field) else {
            let names: Vec<String> = table.sums.iter().map(|(n, _)| n.clone()).collect();
            let node = table.node.clone();
            self.error(
                Diagnostic::error(fspan, format!("`{node}` has no sum `{field}`"))
                    .with_label("not one of its sums")
                    .with_help(name_help("sums", field, names.iter().map(String::as_str))),
            );
            return None;
        };
        let ty = table.sums[k].1;
        Some(self.add(ExprKind::Builtin(Builtin::NeighborSum(k as u32)), ty, span))
    }

    /// `other.NAME`, `offset` and `distance`: only in a sum, outside value
    /// nodes. `None` (and an error) elsewhere.
    pub(super) fn neighbor_builtin(
        &mut self,
        what: &str,
        field: Option<(&str, Span)>,
        span: Span,
    ) -> Option<Handle<Expr>> {
        if !self.neighbor_inputs || !self.value_stack.is_empty() {
            let in_value = !self.value_stack.is_empty();
            self.error(
                Diagnostic::error(span, format!("`{what}` exists only in a `Neighbors` sum"))
                    .with_label(if in_value {
                        "read in a value node"
                    } else {
                        "no other particle here"
                    })
                    .with_help(
                        "write it in one of the `sums` of a `Neighbors` node, in the sum itself",
                    ),
            );
            return None;
        }
        match (what, field) {
            ("offset", _) => Some(self.add(ExprKind::Builtin(Builtin::Offset), Ty::Vec3, span)),
            ("distance", _) => Some(self.add(ExprKind::Builtin(Builtin::Distance), Ty::F32, span)),
            (_, Some((field, fspan))) => {
                let Some(a) = self.attr_named(field) else {
                    let names: Vec<String> =
                        self.attrs.iter().map(|(_, a)| a.name.clone()).collect();
                    self.error(
                        Diagnostic::error(
                            fspan,
                            format!("the other particle has no attribute `{field}`"),
                        )
                        .with_label("not an attribute")
                        .with_help(name_help(
                            "attributes",
                            field,
                            names.iter().map(String::as_str),
                        )),
                    );
                    return None;
                };
                let ty = self.attrs[a].ty;
                Some(self.add(ExprKind::Builtin(Builtin::Other(a)), ty, span))
            }
            (_, None) => {
                self.error(
                    Diagnostic::error(span, "`other` needs an attribute name")
                        .with_label("write `other.NAME`, as `other.velocity`"),
                );
                None
            }
        }
    }
}
