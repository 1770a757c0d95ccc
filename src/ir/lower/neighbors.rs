//! `Neighbors(..)`: the grid's radius and bounds checked against the
//! memory the system may give it, the sums lowered where `other.NAME`,
//! `offset` and `distance` exist, and `NODE.NAME` resolved in the update.
//! Must not write the loop (that is codegen's `neighbors` pass).

use super::*;
use crate::diag::name_help;
use crate::ir::expr;

/// What expressions see of the system's `Neighbors` node while the rest
/// of it lowers: its name, every sum's name and pass, and each sum lowered
/// so far with its type.
pub(super) struct NeighborTable {
    pub(super) node: String,
    pub(super) declared: Vec<(String, usize)>,
    pub(super) sums: Vec<(String, Ty, usize)>,
}

/// A node that gives its system a neighbour grid.
#[derive(Clone, Copy)]
pub(super) enum Grid<'a> {
    /// `Neighbors(..)`: the author's sums.
    Sums(&'a fx::Neighbors),
    /// `Flock(..)`: the sums a flock steers by ([`FLOCK_SUMS`]).
    Flock(&'a fx::Flock),
    /// `Fluid(..)`: an SPH fluid's density, then its forces
    /// ([`FLUID_SUMS`]).
    Fluid(&'a fx::Fluid),
}

/// The sums of a `Flock`, by name: how many flockmates, the separation's
/// push (each neighbour's away from it, as 1 / distance), their velocities
/// and their offsets (their centre is `mid / n` away).
pub const FLOCK_SUMS: &[(&str, &str)] = &[
    ("n", "1.0"),
    ("away", "-offset / max(distance * distance, 1e-6)"),
    ("heading", "other.velocity"),
    ("mid", "offset"),
];

/// A `Flock`'s velocity after one step: its acceleration over `dt`, the
/// speed kept under `max_speed`; `grid` reads its sums, `{s}`, `{a}`,
/// `{c}`, `{m}` are its numbers.
pub const FLOCK_VELOCITY: &str = "clamp_length(velocity + ({s} * grid.away + (grid.n > 0.0 ? {a} * (grid.heading / grid.n - velocity) + {c} * grid.mid / grid.n : vec3(0.0))) * dt, {m})";

/// The sums of a `Fluid` (weakly compressible SPH, Müller et al. 2003,
/// with the symmetric pressure force of Monaghan 1992), by name and pass:
/// the density less the particle's own share `{own}` (= `{m}` poly6(0)),
/// then the pressure's and the viscosity's accelerations, which read both
/// particles' densities. The pressure is `{k}` (ρ - `{rho}`), never below 0
/// (no tension, so a free surface does not clump); `{m}` is the mass that
/// gives particles `{h}` / 2 apart on a lattice the density `{rho}`, `{nu}`
/// the viscosity.
pub const FLUID_SUMS: &[(&str, &str, usize)] = &[
    ("density", "{m} * poly6(distance, {h})", 0),
    (
        "pressure",
        "-{k} * {m} * (max(grid.density + {own} - {rho}, 0.0) / ((grid.density + {own}) * (grid.density + {own})) + max(other.grid.density + {own} - {rho}, 0.0) / ((other.grid.density + {own}) * (other.grid.density + {own}))) * spiky_grad(offset, {h})",
        1,
    ),
    (
        "viscosity",
        "{nu} * {m} * (other.velocity - velocity) * visc_lap(distance, {h}) / (other.grid.density + {own})",
        1,
    ),
];

/// A `Fluid`'s acceleration: its pressure and viscosity sums.
pub const FLUID_FORCE: &str = "grid.pressure + grid.viscosity";

/// Snowdrift's text `template` with each `{key}` replaced by its number,
/// written as Rust's shortest `f32` that reads back the same.
fn fill(template: &str, numbers: &[(&str, f32)]) -> String {
    numbers.iter().fold(template.to_string(), |t, (key, v)| {
        t.replace(key, &format!("{v:?}"))
    })
}

/// Where a sum's expression comes from.
enum Source<'a> {
    /// The author's.
    Input(&'a fx::Input),
    /// Snowdrift's, for a `Flock` or a `Fluid`.
    Text(String),
}

impl<'a> Lowerer<'a> {
    /// The system's `Neighbors` node (at most one), checked and lowered.
    pub(super) fn neighbors(
        &mut self,
        nodes: &[(&'a str, Span, Grid<'a>)],
        capacity: u32,
    ) -> Option<Neighbors> {
        let (&(name, span, grid), rest) = nodes.split_first()?;
        for &(_, other, _) in rest {
            self.error(
                Diagnostic::error(other, "a system has at most one `Neighbors` node")
                    .with_related(span, "the first is here")
                    .with_help("put every sum into the first node's `sums` (or its `then`)"),
            );
        }
        let (radius_num, bounds) = match grid {
            Grid::Sums(n) => (&n.radius, &n.bounds),
            Grid::Flock(f) => (&f.radius, &f.bounds),
            Grid::Fluid(f) => (&f.radius, &f.bounds),
        };
        let radius = self.positive(radius_num, "the neighbour radius");
        let (min, dims) = self.grid_cells(radius_num, radius, bounds, capacity)?;
        let written = self.written_sums(grid, span, radius)?;
        self.neighbor_table = Some(NeighborTable {
            node: name.to_string(),
            declared: written.iter().map(|(n, _, _, p)| (n.clone(), *p)).collect(),
            sums: Vec::new(),
        });
        let mut sums = Vec::new();
        for (sum, at, source, pass) in &written {
            self.neighbor_pass = Some(*pass);
            let h = match source {
                Source::Input(i) => self.input_any(i, Ctx::Neighbor),
                Source::Text(t) => self.generated(t, span, Ctx::Neighbor),
            };
            self.neighbor_pass = None;
            let Some(h) = h else { continue };
            let ty = self.exprs[h].ty;
            if ty == Ty::Bool {
                self.error(
                    Diagnostic::error(*at, format!("sum `{sum}` is a bool"))
                        .with_label("a sum adds numbers")
                        .with_help("count with `x ? 1.0 : 0.0`"),
                );
                continue;
            }
            let mut random = false;
            walk::each(&self.exprs, &self.values, &[h], |e| {
                random |= matches!(e.kind, ExprKind::Rand { .. })
            });
            if random {
                self.error(
                    Diagnostic::error(
                        *at,
                        "a sum draws no random numbers: each pair would see another",
                    )
                    .with_label("in this sum"),
                );
                continue;
            }
            if let Some(t) = self.neighbor_table.as_mut() {
                t.sums.push((sum.clone(), ty, *pass));
            }
            sums.push(NeighborSum {
                name: sum.clone(),
                ty,
                expr: h,
            });
        }
        if sums.len() != written.len() {
            return None;
        }
        let mut passes: Vec<usize> = Vec::new();
        for (k, (_, _, _, pass)) in written.iter().enumerate() {
            if *pass == passes.len() {
                passes.push(k + 1);
            } else {
                passes[*pass] = k + 1;
            }
        }
        Some(Neighbors {
            name: name.to_string(),
            span,
            radius,
            min,
            dims,
            sums,
            passes,
        })
    }

    /// The grid's minimum corner and cells across, the bounds and the cell
    /// count checked (a radius that makes too many cells is an error at
    /// `radius`, with the count).
    fn grid_cells(
        &mut self,
        radius_num: &fx::Num,
        radius: f32,
        bounds: &fx::Spanned<(fx::V3, fx::V3)>,
        capacity: u32,
    ) -> Option<([f32; 3], [u32; 3])> {
        let (lo, hi) = (&bounds.value.0, &bounds.value.1);
        let (min, max) = (Self::vec3(lo), Self::vec3(hi));
        if (0..3).any(|i| max[i] <= min[i]) {
            self.error(
                Diagnostic::error(bounds.span, "the grid's bounds are empty")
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
        // Saturating: a tiny radius over wide bounds is an error below,
        // with the count, not an overflow.
        let across = |i: usize| (((max[i] - min[i]) / radius).ceil() as u64).max(1);
        let cells = across(0)
            .saturating_mul(across(1))
            .saturating_mul(across(2));
        let limit = crate::ir::cell_limit(capacity);
        if cells > limit {
            let fits =
                ((max[0] - min[0]) * (max[1] - min[1]) * (max[2] - min[2]) / limit as f32).cbrt();
            self.error(
                Diagnostic::error(
                    radius_num.span,
                    format!(
                        "a radius of {:?} makes {} grid cells over the bounds; at most {limit} fit ({} per particle slot, never fewer than {})",
                        radius_num.value,
                        if cells == u64::MAX { "more than 10^19".to_string() } else { cells.to_string() },
                        crate::ir::CELLS_PER_SLOT,
                        crate::ir::MIN_CELL_LIMIT
                    ),
                )
                .with_label("too small for these bounds")
                .with_help(format!(
                    "make the radius at least {}, or the bounds smaller",
                    if fits < 1000.0 { format!("{fits:.4}") } else { format!("{fits:.3e}") }
                )),
            );
            return None;
        }
        Some((min, [0, 1, 2].map(|i| across(i) as u32)))
    }

    /// Every sum of the grid's node with where it is written, its source
    /// and its pass; `None` (and an error) when there are none, or a
    /// `Fluid`'s numbers are out of range. `h` is the checked radius.
    fn written_sums(
        &mut self,
        grid: Grid<'a>,
        span: Span,
        h: f32,
    ) -> Option<Vec<(String, Span, Source<'a>, usize)>> {
        let written: Vec<_> = match grid {
            Grid::Sums(n) => {
                let first = n.sums.0.iter().map(|e| (e, 0));
                let then = n.then.0.iter().map(|e| (e, 1));
                first
                    .chain(then)
                    .map(|((k, v), p)| (k.value.clone(), v.span, Source::Input(v), p))
                    .collect()
            }
            Grid::Flock(_) => FLOCK_SUMS
                .iter()
                .map(|(k, t)| (k.to_string(), span, Source::Text(t.to_string()), 0))
                .collect(),
            Grid::Fluid(f) => {
                let rho = self.positive(&f.rest_density, "rest_density");
                let k = self.positive(&f.stiffness, "stiffness");
                let nu = self.non_negative(&f.viscosity, "viscosity");
                if rho <= 0.0 {
                    return None;
                }
                let m = crate::ir::kernels::lattice_mass(rho, h);
                let own = m * crate::ir::kernels::poly6(0.0, h);
                let numbers = [
                    ("{m}", m),
                    ("{h}", h),
                    ("{k}", k),
                    ("{rho}", rho),
                    ("{own}", own),
                    ("{nu}", nu),
                ];
                FLUID_SUMS
                    .iter()
                    .map(|(n, t, p)| {
                        let text = Source::Text(fill(t, &numbers));
                        (n.to_string(), span, text, *p)
                    })
                    .collect()
            }
        };
        if let Grid::Sums(n) = grid
            && n.sums.0.is_empty()
        {
            self.error(
                Diagnostic::error(span, "this `Neighbors` node has no sums")
                    .with_label("nothing to compute")
                    .with_help("add one: `sums: {\"count\": 1.0}`"),
            );
            return None;
        }
        Some(written)
    }

    /// A grid whose sums no operation reads would be built every step for
    /// nothing: it is dropped, with a warning at a `Neighbors` node (a
    /// `Flock` or `Fluid` reads its own sums, so it is unread only when it
    /// is not in `update`, which is warned already).
    pub(super) fn drop_unread_grid(&mut self, system: &mut System) {
        let Some(n) = &system.neighbors else { return };
        let mut read = false;
        for op in &system.ops {
            for root in system.op_exprs(op) {
                system.visit(root, &mut |e| {
                    read |= matches!(e.kind, ExprKind::Builtin(Builtin::NeighborSum(_)))
                });
            }
        }
        if read {
            return;
        }
        let sums = self
            .node_kinds
            .get(n.name.as_str())
            .is_some_and(|(kind, _)| *kind == "Neighbors");
        if sums {
            self.diags.push(
                Diagnostic::warning(n.span, format!("the sums of `{}` are never read", n.name))
                    .with_label("no node in `update` reads them: no grid is built")
                    .with_help(format!(
                        "read them in a node in `update`, as `{}.{}`, or remove the node",
                        n.name, n.sums[0].name
                    )),
            );
        }
        system.neighbors = None;
    }

    /// Whether `name` is the system's neighbour grid's node (in text a
    /// `Flock` generates, `grid` is).
    pub(super) fn is_neighbors(&self, name: &str) -> bool {
        (self.generated_text && name == "grid")
            || self
                .node_kinds
                .get(name)
                .is_some_and(|(kind, _)| matches!(*kind, "Neighbors" | "Flock" | "Fluid"))
    }

    /// An expression snowdrift writes for a node (a `Flock`'s), lowered
    /// as if the author had written it at `span`. It names only what
    /// every system has, so it never fails on an author's file.
    pub(super) fn generated(&mut self, text: &str, span: Span, ctx: Ctx) -> Option<Handle<Expr>> {
        let ast = match expr::parse(text) {
            Ok(a) => a,
            Err(e) => {
                self.error(Diagnostic::error(
                    span,
                    format!(
                        "internal error: snowdrift's own expression `{text}` does not parse: {}",
                        e.message
                    ),
                ));
                return None;
            }
        };
        self.generated_text = true;
        let h = self.check(&ast, ctx, TextSpan(span));
        self.generated_text = false;
        h
    }

    /// A `Flock` as the one operation it stands for: `Set` of the
    /// velocity ([`FLOCK_VELOCITY`]), its numbers checked.
    pub(super) fn flock_op(&mut self, f: &fx::Flock, span: Span) -> Option<OpKind> {
        let s = self.non_negative(&f.separation, "separation");
        let a = self.non_negative(&f.alignment, "alignment");
        let c = self.non_negative(&f.cohesion, "cohesion");
        let m = self.positive(&f.max_speed, "max_speed");
        let text = fill(
            FLOCK_VELOCITY,
            &[("{s}", s), ("{a}", a), ("{c}", c), ("{m}", m)],
        );
        let value = self.generated(&text, span, Ctx::Update)?;
        let attr = self.attr_named("velocity")?;
        Some(OpKind::Set { attr, value })
    }

    /// `NODE.NAME` (`other` false): sum `NAME` of the `Neighbors` node, in
    /// the update or in a sum of a later pass; `other.NODE.NAME` (`other`
    /// true): the other particle's, in a sum of a later pass.
    pub(super) fn neighbor_sum_ref(
        &mut self,
        (field, fspan): (&str, Span),
        span: Span,
        ctx: Ctx,
        other: bool,
    ) -> Option<Handle<Expr>> {
        let pass = self.neighbor_pass;
        let placed = match pass {
            Some(_) => true,
            None => ctx == Ctx::Update && !other,
        };
        if !placed || !self.value_stack.is_empty() {
            let here = if !self.value_stack.is_empty() {
                "read in a value node"
            } else if other {
                "no other particle here"
            } else {
                "not in the update"
            };
            let (what, help) = if other {
                (
                    "another particle's sums exist only in a `then` sum",
                    "read `other.NODE.NAME` in one of the node's `then` sums",
                )
            } else {
                (
                    "neighbour sums exist only in the update's nodes and in `then` sums",
                    "read them in a node listed in `update` (a `Force`, a `Set`), in its own expression",
                )
            };
            self.error(
                Diagnostic::error(span, what)
                    .with_label(here)
                    .with_help(help),
            );
            return None;
        }
        let table = self.neighbor_table.as_ref()?;
        let found = table.sums.iter().position(|(n, _, _)| n == field);
        let later = match (found, pass) {
            (Some(k), Some(p)) => table.sums[k].2 >= p,
            (None, Some(_)) => table.declared.iter().any(|(n, _)| n == field),
            _ => false,
        };
        if later {
            self.error(
                Diagnostic::error(span, "a sum reads only the sums of an earlier pass")
                    .with_label(format!("`{field}` is summed in this pass or after it"))
                    .with_help("read it in a `then` sum, which runs after `sums`"),
            );
            return None;
        }
        let Some(k) = found else {
            let names: Vec<String> = table.declared.iter().map(|(n, _)| n.clone()).collect();
            let node = table.node.clone();
            self.error(
                Diagnostic::error(fspan, format!("`{node}` has no sum `{field}`"))
                    .with_label("not one of its sums")
                    .with_help(name_help("sums", field, names.iter().map(String::as_str))),
            );
            return None;
        };
        let ty = table.sums[k].1;
        let read = if other {
            Builtin::OtherSum(k as u32)
        } else {
            Builtin::NeighborSum(k as u32)
        };
        Some(self.add(ExprKind::Builtin(read), ty, span))
    }

    /// `other.NAME`, `offset` and `distance`: only in a sum, outside value
    /// nodes. `None` (and an error) elsewhere.
    pub(super) fn neighbor_builtin(
        &mut self,
        what: &str,
        field: Option<(&str, Span)>,
        span: Span,
    ) -> Option<Handle<Expr>> {
        if self.neighbor_pass.is_none() || !self.value_stack.is_empty() {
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
