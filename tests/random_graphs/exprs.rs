//! The expression grammar of the random graphs: total functions on
//! bounded values only (see the test's module doc for the rules), typed,
//! per context (birth, update, per frame).

use super::{Ctx, Gen, Ty, f};

impl Gen {
    // ----- expressions ------------------------------------------------------

    /// Whether `ctx` may read attribute `base` (see `forbidden`).
    pub(crate) fn can_read(&self, ctx: Ctx, base: &str) -> bool {
        ctx != Ctx::Birth || !self.forbidden.iter().any(|f| f == base)
    }

    /// Value nodes of type `ty` that `ctx` may read.
    pub(crate) fn values_for(&self, ty: Ty, ctx: Ctx) -> Vec<String> {
        self.values
            .iter()
            .filter(|v| v.1 == ty && !(v.2 && ctx == Ctx::Frame))
            .filter(|v| v.3.iter().all(|r| self.can_read(ctx, r)))
            .map(|v| v.0.clone())
            .collect()
    }

    /// Reading value node `name`: its attribute reads become ours.
    pub(crate) fn read_value(&mut self, name: &str) {
        let reads = self
            .values
            .iter()
            .find(|v| v.0 == name)
            .map(|v| v.3.clone());
        self.reads.extend(reads.unwrap_or_default());
    }

    /// A state read, clamped so arithmetic on it stays bounded.
    pub(crate) fn state(&mut self, ty: Ty, ctx: Ctx) -> Option<String> {
        // (attribute read, text)
        let mut reads: Vec<(String, String)> = Vec::new();
        for (n, t) in &self.attrs {
            if *t == ty {
                reads.push((n.clone(), n.clone()));
            }
        }
        let b = |base: &str, text: &str| (base.to_string(), text.to_string());
        match ty {
            Ty::F32 => {
                reads.extend([
                    b("age", "age"),
                    b("position", "position.x"),
                    b("velocity", "velocity.y"),
                    b("position", "position.z"),
                ]);
                for (n, t) in &self.attrs {
                    if *t != Ty::F32 {
                        reads.push((n.clone(), format!("{n}.x")));
                    }
                }
            }
            Ty::V2 => reads.extend([b("position", "position.xz"), b("velocity", "velocity.yx")]),
            Ty::V3 => reads.extend([
                b("position", "position"),
                b("velocity", "velocity"),
                b("position", "position.zyx"),
            ]),
            Ty::V4 => reads.push(b("position", "vec4(position, age)")),
        }
        reads.retain(|(base, _)| self.can_read(ctx, base));
        if reads.is_empty() {
            return None;
        }
        let (base, r) = self.rng.pick(&reads).clone();
        self.reads.push(base);
        Some(format!("clamp({r}, -50.0, 50.0)"))
    }

    pub(crate) fn vec_const(&mut self, ty: Ty, lo: f64, hi: f64) -> String {
        match ty.width() {
            1 => self.num(lo, hi),
            n if self.rng.chance(40) => format!("vec{n}({})", self.num(lo, hi)),
            n => {
                let c: Vec<String> = (0..n).map(|_| self.num(lo, hi)).collect();
                format!("vec{n}({})", c.join(", "))
            }
        }
    }

    /// A leaf of magnitude at most 1.
    pub(crate) fn unit_leaf(&mut self, ty: Ty, ctx: Ctx) -> String {
        let n = ty.width();
        let wide = |s: String| {
            if n == 1 { s } else { format!("vec{n}({s})") }
        };
        match self.rng.below(7) {
            0 if ctx != Ctx::Frame => wide("rand()".into()),
            1 if ctx != Ctx::Frame && n == 3 => "rand_dir()".into(),
            2 if ctx == Ctx::Birth && n == 3 => "direction".into(),
            3 if self.can_read(ctx, "lifetime") => {
                self.reads.push("lifetime".into());
                wide("saturate(life)".into())
            }
            4 => wide("dt".into()),
            5 => self.vec_const(ty, -1.0, 1.0),
            _ => {
                let s = self
                    .state(ty, ctx)
                    .unwrap_or_else(|| self.vec_const(ty, -1.0, 1.0));
                format!("sin({s})")
            }
        }
    }

    /// An expression of magnitude at most 1.
    pub(crate) fn unit_expr(&mut self, ty: Ty, ctx: Ctx, depth: u32) -> String {
        if depth == 0 || self.rng.chance(20) {
            return self.unit_leaf(ty, ctx);
        }
        let d = depth - 1;
        let n = ty.width();
        match self.rng.below(12) {
            0 => format!("sin({})", self.bounded(ty, ctx, d)),
            1 => format!("cos({})", self.bounded(ty, ctx, d)),
            2 => format!("tanh({})", self.bounded(ty, ctx, d)),
            3 => format!("saturate({})", self.bounded(ty, ctx, d)),
            4 => format!("fract({})", self.bounded(ty, ctx, d)),
            5 => {
                let (a, b) = (self.unit_expr(ty, ctx, d), self.unit_expr(ty, ctx, d));
                format!("({a} * {b})")
            }
            6 => {
                let (e0, e1) = {
                    let a = self.rng.range(-5.0, 4.0);
                    (a, a + self.rng.range(0.1, 3.0))
                };
                format!(
                    "smoothstep({}, {}, {})",
                    f(e0),
                    f(e1),
                    self.bounded(ty, ctx, d)
                )
            }
            7 => format!(
                "step({}, {})",
                self.bounded(ty, ctx, d),
                self.bounded(ty, ctx, d)
            ),
            8 if n == 1 => format!("noise({})", self.bounded(Ty::V3, ctx, d)),
            9 if n == 3 => format!(
                "normalize(vec3({}) + 0.1 * {})",
                self.rng
                    .pick(&["1.0, 2.0, 3.0", "0.0, -1.0, 0.0", "0.5, 0.5, -0.5"]),
                self.unit_expr(Ty::V3, ctx, d)
            ),
            10 => format!("sin(asin({}))", self.unit_expr(ty, ctx, d)),
            _ => {
                let c = self.cond(ctx, d);
                let (a, b) = (self.unit_expr(ty, ctx, d), self.unit_expr(ty, ctx, d));
                format!("({c} ? {a} : {b})")
            }
        }
    }

    /// An expression of magnitude at most a few thousand.
    pub(crate) fn bounded(&mut self, ty: Ty, ctx: Ctx, depth: u32) -> String {
        if depth == 0 || self.rng.chance(15) {
            return self.bounded_leaf(ty, ctx);
        }
        let d = depth - 1;
        let n = ty.width();
        match self.rng.below(22) {
            0 | 1 => {
                let op = *self.rng.pick(&["+", "-"]);
                let (a, b) = (self.bounded(ty, ctx, d), self.bounded(ty, ctx, d));
                format!("({a} {op} {b})")
            }
            2 | 3 => {
                let (a, b) = (self.bounded(ty, ctx, d), self.unit_expr(ty, ctx, d));
                if self.rng.chance(50) {
                    format!("({a} * {b})")
                } else {
                    format!("({b} * {a})")
                }
            }
            4 => format!("({} * {})", self.bounded(ty, ctx, d), self.num(-3.0, 3.0)),
            5 => format!("-{}", self.bounded(ty, ctx, d)),
            6 => {
                let fun = *self
                    .rng
                    .pick(&["abs", "floor", "ceil", "round", "sign", "atan"]);
                format!("{fun}({})", self.bounded(ty, ctx, d))
            }
            7 => {
                let fun = *self.rng.pick(&["min", "max"]);
                let (a, b) = (self.bounded(ty, ctx, d), self.bounded(ty, ctx, d));
                format!("{fun}({a}, {b})")
            }
            8 => {
                let t_ty = if self.rng.chance(50) { Ty::F32 } else { ty };
                let (a, b, t) = (
                    self.bounded(ty, ctx, d),
                    self.bounded(ty, ctx, d),
                    self.unit_expr(t_ty, ctx, d),
                );
                format!("mix({a}, {b}, {t})")
            }
            9 => format!("sqrt(abs({}))", self.bounded(ty, ctx, d)),
            10 => format!("log(1.0 + abs({}))", self.bounded(ty, ctx, d)),
            11 => {
                let fun = *self.rng.pick(&["exp", "exp2", "sinh", "cosh"]);
                format!("{fun}({})", self.unit_expr(ty, ctx, d))
            }
            12 => {
                let (a, b) = (self.bounded(ty, ctx, d), self.bounded(ty, ctx, d));
                let divisor = if self.rng.chance(30) { Ty::F32 } else { ty };
                let b = if divisor == ty {
                    b
                } else {
                    self.bounded(Ty::F32, ctx, d)
                };
                if self.rng.chance(50) {
                    format!("({a} / (1.0 + abs({b})))")
                } else {
                    format!("mod({a}, 1.0 + abs({b}))")
                }
            }
            13 => format!(
                "({} % (0.5 + abs({})))",
                self.bounded(ty, ctx, d),
                self.bounded(ty, ctx, d)
            ),
            14 => format!(
                "atan2({}, 1.0 + abs({}))",
                self.bounded(ty, ctx, d),
                self.bounded(ty, ctx, d)
            ),
            15 => format!(
                "pow(1.0 + abs({}), {})",
                self.unit_expr(ty, ctx, d),
                self.unit_expr(ty, ctx, d)
            ),
            16 => format!("inverse_sqrt(1.0 + abs({}))", self.bounded(ty, ctx, d)),
            17 => {
                let lo = self.rng.range(-20.0, 10.0);
                let hi = lo + self.rng.range(0.0, 20.0);
                format!("clamp({}, {}, {})", self.bounded(ty, ctx, d), f(lo), f(hi))
            }
            18 => {
                let fun = *self.rng.pick(&["asin", "acos", "sin", "cos", "tanh"]);
                format!("{fun}({})", self.unit_expr(ty, ctx, d))
            }
            19 => self.reduce_or_vector(ty, ctx, d),
            20 => {
                let c = self.cond(ctx, d);
                let (a, b) = (self.bounded(ty, ctx, d), self.bounded(ty, ctx, d));
                format!("({c} ? {a} : {b})")
            }
            _ if n > 1 && self.rng.chance(50) => {
                // Pieces that add up to the width.
                let mut parts = Vec::new();
                let mut left = n;
                while left > 0 {
                    let k = 1 + self.rng.below(left);
                    parts.push(self.bounded(Ty::of_width(k), ctx, d));
                    left -= k;
                }
                format!("vec{n}({})", parts.join(", "))
            }
            _ => {
                // A swizzle of a wider (or same) vector.
                let from = Ty::of_width((n + self.rng.below(2)).clamp(2, 4));
                let set = *self.rng.pick(&["xyzw", "rgba"]);
                let sw: String = (0..n)
                    .map(|_| set.as_bytes()[self.rng.below(from.width())] as char)
                    .collect();
                format!("({}).{sw}", self.bounded(from, ctx, d))
            }
        }
    }

    /// Functions that are not component-wise.
    pub(crate) fn reduce_or_vector(&mut self, ty: Ty, ctx: Ctx, d: u32) -> String {
        let v = Ty::of_width(2 + self.rng.below(3));
        match (ty, self.rng.below(4)) {
            (Ty::F32, 0) => format!("length({})", self.bounded(v, ctx, d)),
            (Ty::F32, 1) => {
                let (a, b) = (self.bounded(v, ctx, d), self.unit_expr(v, ctx, d));
                format!("dot({a}, {b})")
            }
            (Ty::F32, 2) => {
                let (a, b) = (self.bounded(v, ctx, d), self.bounded(v, ctx, d));
                format!("distance({a}, {b})")
            }
            (Ty::F32, _) => format!("noise({})", self.bounded(Ty::V3, ctx, d)),
            (Ty::V3, 0) => {
                let (a, b) = (self.bounded(ty, ctx, d), self.unit_expr(ty, ctx, d));
                format!("cross({a}, {b})")
            }
            (Ty::V3, 1) => format!("curl({})", self.bounded(ty, ctx, d)),
            (Ty::V3, 2) => format!(
                "reflect({}, normalize(vec3(0.0, 1.0, 0.0) + 0.5 * {}))",
                self.bounded(ty, ctx, d),
                self.unit_expr(ty, ctx, d)
            ),
            _ => self.bounded_leaf(ty, ctx),
        }
    }

    pub(crate) fn cond(&mut self, ctx: Ctx, d: u32) -> String {
        match self.rng.below(5) {
            0 => "true".into(),
            1 => format!("!({})", self.cond(ctx, d.saturating_sub(1))),
            2 => {
                let op = *self.rng.pick(&["&&", "||"]);
                let (a, b) = (
                    self.cond(ctx, d.saturating_sub(1)),
                    self.cond(ctx, d.saturating_sub(1)),
                );
                format!("({a}) {op} ({b})")
            }
            _ => {
                let op = *self.rng.pick(&["<", "<=", ">", ">=", "==", "!="]);
                let (a, b) = (
                    self.bounded(Ty::F32, ctx, d.saturating_sub(1)),
                    self.bounded(Ty::F32, ctx, d.saturating_sub(1)),
                );
                format!("{a} {op} {b}")
            }
        }
    }

    pub(crate) fn bounded_leaf(&mut self, ty: Ty, ctx: Ctx) -> String {
        let n = ty.width();
        match self.rng.below(8) {
            0 => self.vec_const(ty, -10.0, 10.0),
            1 => {
                let params: Vec<String> = self
                    .params
                    .iter()
                    .filter(|p| p.1 == ty)
                    .map(|p| format!("params.{}", p.0))
                    .collect();
                if params.is_empty() {
                    self.vec_const(ty, -10.0, 10.0)
                } else {
                    self.rng.pick(&params).clone()
                }
            }
            2 => {
                let vals = self.values_for(ty, ctx);
                if vals.is_empty() {
                    self.unit_leaf(ty, ctx)
                } else {
                    let v = self.rng.pick(&vals).clone();
                    self.read_value(&v);
                    v
                }
            }
            3 if n == 1 => "time".into(),
            3 => format!("vec{n}(pi)"),
            4 if ctx != Ctx::Frame => {
                let (a, b) = (self.rng.range(-5.0, 5.0), self.rng.range(0.0, 5.0));
                let u = format!("uniform({}, {})", f(a), f(a + b));
                if n == 1 { u } else { format!("vec{n}({u})") }
            }
            5 | 6 => self
                .state(ty, ctx)
                .unwrap_or_else(|| self.vec_const(ty, -10.0, 10.0)),
            _ => self.unit_leaf(ty, ctx),
        }
    }

    pub(crate) fn expr_string(&mut self, ty: Ty, ctx: Ctx) -> String {
        let depth = 1 + self.rng.below(3) as u32;
        self.bounded(ty, ctx, depth)
    }
}
