//! Appending an expression with constant folding and identity removal.
//! The only place that appends to the expression arena. Must not report
//! anything but constant expressions that are not finite.

use super::*;
use crate::ir::eval::{Constants, eval_in};

impl<'a> Lowerer<'a> {
    /// Appends an expression, folding it when all its inputs are constant
    /// and dropping identities (x + 0, x - 0, x * 1, x / 1).
    pub(super) fn add(&mut self, kind: ExprKind, ty: Ty, span: Span) -> Handle<Expr> {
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
