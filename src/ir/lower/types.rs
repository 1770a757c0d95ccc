//! Type checking of expression syntax into IR expressions: names,
//! swizzles, operators, function calls and their signatures. Must not fold
//! constants (that is `fold`) nor range-check file values.

use super::inputs::no_random_in_render;
use super::*;
use crate::diag::name_help;
use crate::ir::expr::{self, Ast, AstKind, Signature};

impl<'a> Lowerer<'a> {
    /// Type-checks an expression's syntax tree into the arena.
    pub(super) fn check(&mut self, ast: &Ast, ctx: Ctx, map: TextSpan) -> Option<Handle<Expr>> {
        let span = self.text_span(map, ast.range.clone());
        if !self.enter(span) {
            return None;
        }
        let r = self.check_node(ast, span, ctx, map);
        self.nesting -= 1;
        r
    }

    fn check_node(
        &mut self,
        ast: &Ast,
        span: Span,
        ctx: Ctx,
        map: TextSpan,
    ) -> Option<Handle<Expr>> {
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
                if let AstKind::Name(b) = &base.kind
                    && b == "parent"
                {
                    return self.parent_ref(field, fspan, span);
                }
                if let AstKind::Name(b) = &base.kind
                    && b == "emitter"
                {
                    return self.emitter_ref(field, fspan, span);
                }
                if let AstKind::Member(inner, node, _) = &base.kind
                    && let AstKind::Name(o) = &inner.kind
                    && o == "other"
                    && self.is_neighbors(node)
                {
                    return self.neighbor_sum_ref((field, fspan), span, ctx, true);
                }
                if let AstKind::Name(b) = &base.kind
                    && b == "other"
                {
                    return self.neighbor_builtin("other", Some((field, fspan)), span);
                }
                if let AstKind::Name(b) = &base.kind
                    && self.is_neighbors(b)
                {
                    return self.neighbor_sum_ref((field, fspan), span, ctx, false);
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

    /// `emitter.FIELD`: what the emitter was doing at a birth, in a
    /// `Spawn`'s `init` only.
    fn emitter_ref(&mut self, field: &str, fspan: Span, span: Span) -> Option<Handle<Expr>> {
        if !self.emitter_inputs || !self.value_stack.is_empty() {
            let in_value = !self.value_stack.is_empty();
            self.error(
                Diagnostic::error(span, "`emitter` exists only in a Spawn's `init`")
                    .with_label(if in_value {
                        "read in a value node"
                    } else {
                        "no emitter here"
                    })
                    .with_help(if in_value {
                        "write the expression that reads `emitter` in the Spawn's `init` itself"
                    } else {
                        "only a Spawn's births have an emitter (a SubEmitter's have `parent`)"
                    }),
            );
            return None;
        }
        if field != "velocity" {
            self.error(
                Diagnostic::error(fspan, format!("an emitter has no `{field}`"))
                    .with_label("the emitter has `velocity` (how fast it moved over the step)"),
            );
            return None;
        }
        Some(self.add(ExprKind::Builtin(Builtin::EmitterVelocity), Ty::Vec3, span))
    }

    pub(super) fn name(&mut self, name: &str, span: Span, ctx: Ctx) -> Option<Handle<Expr>> {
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
            "u" if self.trail_inputs => {
                if !self.value_stack.is_empty() {
                    self.error(
                        Diagnostic::error(span, "`u` exists only in a trail's `width` and `color`")
                            .with_label("read in a value node")
                            .with_help("write the expression that reads `u` in the trail's `width` or `color` itself"),
                    );
                    return None;
                }
                return Some(self.add(ExprKind::Builtin(Builtin::TrailU), Ty::F32, span));
            }
            "parent" => {
                self.error(
                    Diagnostic::error(span, "`parent` needs an attribute name")
                        .with_label("write `parent.NAME`, as `parent.velocity`"),
                );
                return None;
            }
            "params" => {
                self.error(
                    Diagnostic::error(span, "`params` needs a parameter name")
                        .with_label("write `params.NAME`"),
                );
                return None;
            }
            "emitter" => {
                self.error(
                    Diagnostic::error(span, "`emitter` needs a field")
                        .with_label("write `emitter.velocity`"),
                );
                return None;
            }
            "other" => return self.neighbor_builtin("other", None, span),
            "offset" | "distance"
                if self.neighbor_pass.is_some() || self.attr_named(name).is_none() =>
            {
                return self.neighbor_builtin(name, None, span);
            }
            _ => {}
        }
        if self.attr_named(name).is_some() {
            return self.attr_ref(name, span);
        }
        if self.value_index.contains_key(name) {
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
        if name == "u" {
            d = d.with_help("`u`, the place along a trail, exists only in `render: Trails(..)`'s `width` and `color`");
        } else if self.param_index.get(name).copied().is_some() {
            d = d.with_help(format!("`{name}` is a parameter: write `params.{name}`"));
        } else if expr::function_names().any(|f| f == name) {
            d = d.with_help(format!("`{name}` is a function: write `{name}(..)`"));
        } else {
            d = d.with_help(name_help("names", name, names.iter().map(String::as_str)));
        }
        self.error(d);
        None
    }

    pub(super) fn swizzle(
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

    pub(super) fn binary(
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

    pub(super) fn call(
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
            if ctx.per_frame() {
                this.error(no_random_in_render(ctx, nspan));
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
            d = d.with_help(name_help("functions", name, expr::function_names()));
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
            Signature::Kernel => {
                if !arity(self, 2) {
                    return None;
                }
                if tys[0] != Ty::F32 || tys[1] != Ty::F32 {
                    return wrong(self, "(f32 distance, f32 radius)");
                }
                Some(self.add(ExprKind::Call(func, args), Ty::F32, span))
            }
            Signature::KernelGrad => {
                if !arity(self, 2) {
                    return None;
                }
                if tys[0] != Ty::Vec3 || tys[1] != Ty::F32 {
                    return wrong(self, "(vec3, f32)");
                }
                Some(self.add(ExprKind::Call(func, args), Ty::Vec3, span))
            }
        }
    }

    /// A uniformly distributed unit vector from two random numbers.
    pub(super) fn rand_dir(&mut self, span: Span) -> Handle<Expr> {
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
}
