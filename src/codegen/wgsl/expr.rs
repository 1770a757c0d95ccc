//! Expressions as WGSL text, and the `let`s of value nodes (written once,
//! again only when an attribute they read has changed).

use super::super::blocks::Block;
use super::*;
use crate::ir::{Attribute, Builtin, Effect, Expr, ExprKind, Func, Handle, Ty, UnOp, ValueNode};

impl Writer<'_> {
    pub(crate) fn expr(&mut self, h: Handle<Expr>) -> String {
        let e = &self.fx.exprs[h];
        match &e.kind {
            ExprKind::Const(c) => konst(*c, e.ty),
            ExprKind::Attr(a) => self.attr_name(*a),
            ExprKind::Param(p) => format!("params.p_{}", self.fx.params[*p].name),
            ExprKind::Value(v) => match self.values.get(v) {
                Some(c) => c.name.clone(),
                None => unreachable!("value lets are written before the code that reads them"),
            },
            ExprKind::Builtin(Builtin::Time) => "globals.time".into(),
            ExprKind::Builtin(Builtin::Dt) => "globals.dt".into(),
            ExprKind::Builtin(Builtin::Direction) => "direction".into(),
            ExprKind::Rand { site } => {
                self.use_block(Block::Random);
                format!("rand01(rng, {site}u)")
            }
            ExprKind::Unary(op, a) => {
                let a = self.expr(*a);
                match op {
                    UnOp::Neg => format!("(-{a})"),
                    UnOp::Not => format!("(!{a})"),
                }
            }
            ExprKind::Binary(op, a, b) => {
                let (a, b) = (self.expr(*a), self.expr(*b));
                format!("({a} {} {b})", op.symbol())
            }
            ExprKind::Call(f, args) => {
                let (f, args, ty) = (*f, args.clone(), e.ty);
                let parts: Vec<String> = args.iter().map(|a| self.expr(*a)).collect();
                let joined = parts.join(", ");
                match f {
                    Func::Mod => {
                        self.use_block(Block::Math);
                        self.math.insert(ty);
                        format!("mod_{}({joined})", ty.name())
                    }
                    Func::Noise => {
                        self.use_block(Block::Noise);
                        format!("value_noise({joined})")
                    }
                    Func::Curl => {
                        self.use_block(Block::Noise);
                        format!("curl_noise({joined})")
                    }
                    _ => format!("{}({joined})", wgsl_func(f)),
                }
            }
            ExprKind::Swizzle(a, comps) => {
                let n = e.ty.width();
                let a = self.expr(*a);
                let s: String = comps[..n]
                    .iter()
                    .map(|c| ['x', 'y', 'z', 'w'][*c as usize])
                    .collect();
                format!("{a}.{s}")
            }
            ExprKind::Construct(parts) => {
                let ty = e.ty;
                let parts = parts.clone();
                let args: Vec<String> = parts.iter().map(|p| self.expr(*p)).collect();
                format!("{}({})", ty.wgsl(), args.join(", "))
            }
            ExprKind::Select {
                cond,
                accept,
                reject,
            } => {
                let (c, a, r) = (*cond, *accept, *reject);
                let (c, a, r) = (self.expr(c), self.expr(a), self.expr(r));
                format!("select({r}, {a}, {c})")
            }
        }
    }

    /// Writes `let`s for the value nodes `roots` read that are missing or stale.
    pub(crate) fn ensure_values(&mut self, roots: &[Handle<Expr>]) {
        let mut order = Vec::new();
        for r in roots {
            self.value_deps(*r, &mut order);
        }
        for v in order {
            let reads = self.value_reads(v);
            let fresh = self.values.get(&v).is_some_and(|c| {
                c.versions
                    .iter()
                    .all(|(a, ver)| self.attr_version.get(a).copied().unwrap_or(0) == *ver)
            });
            if fresh {
                continue;
            }
            let n = self.value_count.entry(v).or_insert(0);
            *n += 1;
            let node = &self.fx.values[v];
            let name = if *n == 1 {
                format!("v{}_{}", v.index(), sanitize(&node.name))
            } else {
                format!("v{}_{}_{}", v.index(), sanitize(&node.name), n)
            };
            let text = self.expr(node.expr);
            let start = self.out.len();
            self.line(format!("let {name} = {text};"));
            self.regions.push(Region {
                range: start..self.out.len(),
                node: node.name.clone(),
                span: node.span,
            });
            let versions = reads
                .into_iter()
                .map(|a| (a, self.attr_version.get(&a).copied().unwrap_or(0)))
                .collect();
            self.values.insert(v, CachedValue { name, versions });
        }
    }

    /// Value nodes reachable from `root`, dependencies first, each once.
    pub(crate) fn value_deps(&self, root: Handle<Expr>, order: &mut Vec<Handle<ValueNode>>) {
        let mut direct = Vec::new();
        collect_direct_values(self.fx, root, &mut direct);
        for v in direct {
            if order.contains(&v) {
                continue;
            }
            self.value_deps(self.fx.values[v].expr, order);
            if !order.contains(&v) {
                order.push(v);
            }
        }
    }

    pub(crate) fn value_reads(&self, v: Handle<ValueNode>) -> Vec<Handle<Attribute>> {
        let mut reads = Vec::new();
        self.fx.visit(self.fx.values[v].expr, &mut |e| {
            if let ExprKind::Attr(a) = e.kind
                && !reads.contains(&a)
            {
                reads.push(a);
            }
        });
        reads
    }
}

pub(crate) fn collect_direct_values(
    fx: &Effect,
    root: Handle<Expr>,
    out: &mut Vec<Handle<ValueNode>>,
) {
    // Like `Effect::visit`, but stops at value nodes (their insides are
    // handled by `value_deps`).
    let e = &fx.exprs[root];
    match &e.kind {
        ExprKind::Value(v) if !out.contains(v) => out.push(*v),
        ExprKind::Unary(_, a) | ExprKind::Swizzle(a, _) => collect_direct_values(fx, *a, out),
        ExprKind::Binary(_, a, b) => {
            collect_direct_values(fx, *a, out);
            collect_direct_values(fx, *b, out);
        }
        ExprKind::Call(_, args) | ExprKind::Construct(args) => {
            for a in args {
                collect_direct_values(fx, *a, out);
            }
        }
        ExprKind::Select {
            cond,
            accept,
            reject,
        } => {
            collect_direct_values(fx, *cond, out);
            collect_direct_values(fx, *accept, out);
            collect_direct_values(fx, *reject, out);
        }
        _ => {}
    }
}

pub(crate) fn sanitize(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// An f32 literal WGSL accepts, shortest round-trip form.
pub fn lit(v: f32) -> String {
    let s = format!("{v:?}");
    if v < 0.0 { format!("({s})") } else { s }
}

pub(crate) fn konst3(v: [f32; 3]) -> String {
    konst([v[0], v[1], v[2], 0.0], Ty::Vec3)
}

pub(crate) fn konst(c: [f32; 4], ty: Ty) -> String {
    match ty {
        Ty::Bool => (if c[0] != 0.0 { "true" } else { "false" }).into(),
        Ty::F32 => lit(c[0]),
        _ => {
            let n = ty.width();
            let parts: Vec<String> = c[..n].iter().map(|x| format!("{x:?}")).collect();
            if parts.iter().all(|p| *p == parts[0]) {
                format!("{}({})", ty.wgsl(), parts[0])
            } else {
                format!("{}({})", ty.wgsl(), parts.join(", "))
            }
        }
    }
}

pub(crate) fn wgsl_func(f: Func) -> &'static str {
    match f {
        Func::Abs => "abs",
        Func::Sign => "sign",
        Func::Floor => "floor",
        Func::Ceil => "ceil",
        Func::Fract => "fract",
        Func::Round => "round",
        Func::Sqrt => "sqrt",
        Func::InverseSqrt => "inverseSqrt",
        Func::Exp => "exp",
        Func::Exp2 => "exp2",
        Func::Log => "log",
        Func::Log2 => "log2",
        Func::Sin => "sin",
        Func::Cos => "cos",
        Func::Tan => "tan",
        Func::Asin => "asin",
        Func::Acos => "acos",
        Func::Atan => "atan",
        Func::Sinh => "sinh",
        Func::Cosh => "cosh",
        Func::Tanh => "tanh",
        Func::Saturate => "saturate",
        Func::Normalize => "normalize",
        Func::Min => "min",
        Func::Max => "max",
        Func::Pow => "pow",
        Func::Step => "step",
        Func::Atan2 => "atan2",
        Func::Clamp => "clamp",
        Func::Mix => "mix",
        Func::Smoothstep => "smoothstep",
        Func::Length => "length",
        Func::Distance => "distance",
        Func::Dot => "dot",
        Func::Cross => "cross",
        Func::Reflect => "reflect",
        Func::Mod | Func::Noise | Func::Curl => unreachable!("written through helpers"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_are_valid_wgsl_floats() {
        assert_eq!(lit(1.0), "1.0");
        assert_eq!(lit(-9.81), "(-9.81)");
        assert_eq!(lit(1e-7), "1e-7");
        assert_eq!(
            konst([0.0, -9.81, 0.0, 0.0], Ty::Vec3),
            "vec3<f32>(0.0, -9.81, 0.0)"
        );
        assert_eq!(konst([2.0; 4], Ty::Vec4), "vec4<f32>(2.0)");
    }
}
