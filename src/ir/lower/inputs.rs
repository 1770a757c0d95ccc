//! Inputs: the forms a node reads (numbers, vectors, `Param`, `Node`,
//! `Attr`, expression strings, `Uniform`, `Gradient`), the random-number
//! sites they draw, and spans inside expression strings. Must not type-check
//! expression syntax itself (that is `types`).

use super::*;
use crate::effect::{InputKind, tree::string_content_offset};
use crate::ir::expr;

/// The most keys one gradient may have.
const MAX_GRADIENT_KEYS: usize = 256;

impl<'a> Lowerer<'a> {
    /// Lowers an input and checks it has the expected type.
    pub(super) fn input(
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

    /// Lowers an input of any type (one level of nesting; see `enter`).
    pub(super) fn input_any(&mut self, i: &'a fx::Input, ctx: Ctx) -> Option<Handle<Expr>> {
        if !self.enter(i.span) {
            return None;
        }
        let r = self.input_form(i, ctx);
        self.nesting -= 1;
        r
    }

    fn input_form(&mut self, i: &'a fx::Input, ctx: Ctx) -> Option<Handle<Expr>> {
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
                if ctx.per_frame() {
                    self.error(no_random_in_render(ctx, i.span));
                    return None;
                }
                Some(self.uniform(a, b, ta, i.span))
            }
            InputKind::Gradient(keys) => self.gradient(i, keys, ctx),
        }
    }

    /// a + (b - a) * r (a (1 - r) + b r when `a` is not a leaf), with one
    /// random number per component.
    pub(super) fn uniform(
        &mut self,
        a: Handle<Expr>,
        b: Handle<Expr>,
        ty: Ty,
        span: Span,
    ) -> Handle<Expr> {
        let r = self.rand_of_width(ty.width(), span);
        let leaf = matches!(
            self.exprs[a].kind,
            ExprKind::Const(_)
                | ExprKind::Attr(_)
                | ExprKind::Param(_)
                | ExprKind::Value(_)
                | ExprKind::Builtin(_)
        );
        if !leaf {
            // a (1 - r) + b r: reads `a` once, so a range whose low end is
            // itself a range stays linear in size when written out.
            let one = self.add(ExprKind::Const([1.0, 0.0, 0.0, 0.0]), Ty::F32, span);
            let rest = self.add(ExprKind::Binary(BinOp::Sub, one, r), ty, span);
            let low = self.add(ExprKind::Binary(BinOp::Mul, a, rest), ty, span);
            let high = self.add(ExprKind::Binary(BinOp::Mul, b, r), ty, span);
            return self.add(ExprKind::Binary(BinOp::Add, low, high), ty, span);
        }
        let d = self.add(ExprKind::Binary(BinOp::Sub, b, a), ty, span);
        let m = self.add(ExprKind::Binary(BinOp::Mul, d, r), ty, span);
        self.add(ExprKind::Binary(BinOp::Add, a, m), ty, span)
    }

    pub(super) fn rand_of_width(&mut self, width: usize, span: Span) -> Handle<Expr> {
        let parts: Vec<Handle<Expr>> = (0..width).map(|_| self.rand(span)).collect();
        if width == 1 {
            parts[0]
        } else {
            self.add(ExprKind::Construct(parts), Ty::vector(width), span)
        }
    }

    pub(super) fn rand(&mut self, span: Span) -> Handle<Expr> {
        let site = self.next_site;
        self.next_site += 1;
        self.add(ExprKind::Rand { site }, Ty::F32, span)
    }

    pub(super) fn gradient(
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
        if keys.len() > MAX_GRADIENT_KEYS {
            self.error(
                Diagnostic::error(
                    keys[MAX_GRADIENT_KEYS].0.span,
                    format!("a gradient has at most {MAX_GRADIENT_KEYS} keys"),
                )
                .with_label(format!("key {}", MAX_GRADIENT_KEYS + 1)),
            );
            return None;
        }
        // Each key blends over the ones before it: a level of nesting each.
        let mut entered = 0;
        while entered < keys.len() && self.enter(i.span) {
            entered += 1;
        }
        let r = if entered == keys.len() {
            self.gradient_keys(i, keys, ctx)
        } else {
            None
        };
        self.nesting -= entered as u32;
        r
    }

    fn gradient_keys(
        &mut self,
        i: &'a fx::Input,
        keys: &'a [(fx::Num, fx::Input)],
        ctx: Ctx,
    ) -> Option<Handle<Expr>> {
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
    pub(super) fn life(&mut self, span: Span) -> Handle<Expr> {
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

    pub(super) fn splat(&mut self, h: Handle<Expr>, width: usize, span: Span) -> Handle<Expr> {
        if width == 1 || self.exprs[h].ty.width() == width {
            h
        } else {
            self.add(ExprKind::Construct(vec![h]), Ty::vector(width), span)
        }
    }

    pub(super) fn text_span(&self, map: TextSpan, range: std::ops::Range<usize>) -> Span {
        let TextSpan(lit) = map;
        let text = self.file.text();
        if lit.end as usize > text.len() {
            return lit;
        }
        let start = string_content_offset(text, lit, range.start);
        let end = string_content_offset(text, lit, range.end);
        Span::new(start, end)
    }
}

pub(super) fn no_random_in_render(ctx: Ctx, span: Span) -> Diagnostic {
    let place = if ctx == Ctx::Sort {
        "a sort `key`"
    } else {
        "`render`"
    };
    Diagnostic::error(span, format!("random numbers are not allowed in {place}"))
        .with_label("they would change every frame")
        .with_help("draw them at birth into an attribute, and read that")
}

pub(super) fn example_vector(width: usize) -> &'static str {
    match width {
        2 => "(x, y)",
        3 => "(x, y, z)",
        _ => "(r, g, b, a)",
    }
}
