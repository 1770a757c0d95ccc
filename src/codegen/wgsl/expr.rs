//! Expressions as WGSL text, and the `let`s of value nodes (written once,
//! again only when an attribute they read has changed).

use super::super::blocks::Block;
use super::*;
use crate::ir::{Builtin, Expr, ExprKind, Func, Handle, Ty, UnOp};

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
            ExprKind::Builtin(Builtin::EmitterVelocity) => "emitter_velocity".into(),
            ExprKind::Builtin(Builtin::TrailU) => "trail_u".into(),
            ExprKind::Builtin(Builtin::Parent(p)) => {
                let comps = &"xyzw"[p.first as usize..p.first as usize + e.ty.width()];
                format!("parent_rec{}.{comps}", p.vec4)
            }
            ExprKind::Builtin(Builtin::Other(a)) => self.other_attr(*a),
            ExprKind::Builtin(Builtin::Offset) => "offset".into(),
            ExprKind::Builtin(Builtin::Distance) => "distance".into(),
            ExprKind::Builtin(Builtin::NeighborSum(k)) => self.neighbor_sum(*k, e.ty),
            ExprKind::Builtin(Builtin::OtherSum(k)) => self.other_sum(*k, e.ty),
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
                        format!("{}{}({joined})", f.wgsl_name(), ty.name())
                    }
                    Func::Noise => {
                        self.use_block(Block::Noise);
                        format!("{}({joined})", f.wgsl_name())
                    }
                    Func::Curl => {
                        self.use_block(Block::Noise);
                        format!("{}({joined})", f.wgsl_name())
                    }
                    Func::Poly6 | Func::SpikyGrad | Func::ViscLap | Func::ClampLength => {
                        self.use_block(Block::Kernels);
                        format!("{}({joined})", f.wgsl_name())
                    }
                    _ => format!("{}({joined})", f.wgsl_name()),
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
        let order = self.fx.value_order(roots);
        for v in order {
            let reads = self.fx.value_reads(v).to_vec();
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
