//! Number checks: positive, non-negative, unit-range and integer-range
//! values, directions and box extents, each reported at the number in the
//! file. Must not resolve names or build expressions (except reading a
//! folded constant back).

use super::*;
use crate::effect::Spanned;

impl<'a> Lowerer<'a> {
    pub(super) fn positive(&mut self, n: &fx::Num, what: &str) -> f32 {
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

    pub(super) fn non_negative(&mut self, n: &fx::Num, what: &str) -> f32 {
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

    pub(super) fn unit_range(&mut self, n: &fx::Num, what: &str) -> f32 {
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

    pub(super) fn count(&mut self, n: &Spanned<i64>, what: &str, min: i64, max: i64) -> u32 {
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

    pub(super) fn vec3(v: &fx::V3) -> [f32; 3] {
        [v.value[0] as f32, v.value[1] as f32, v.value[2] as f32]
    }

    pub(super) fn direction(&mut self, v: &fx::V3, what: &str) -> [f32; 3] {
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

    pub(super) fn half_extents(&mut self, v: &fx::V3, what: &str) -> [f32; 3] {
        let h = Self::vec3(v);
        if h.iter().any(|c| *c <= 0.0) {
            self.error(
                Diagnostic::error(v.span, format!("{what} must be positive on every axis"))
                    .with_label("half extents of a box"),
            );
        }
        h
    }

    pub(super) fn const_non_negative(&mut self, h: Handle<Expr>, span: Span, what: &str) {
        if let ExprKind::Const(c) = self.exprs[h].kind
            && c[0] < 0.0
        {
            self.error(
                Diagnostic::error(span, format!("{what} must not be negative, found {}", c[0]))
                    .with_label("negative"),
            );
        }
    }
}
