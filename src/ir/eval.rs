//! Evaluates IR expressions on the CPU, with the GPU's random numbers.
//!
//! Used to fold constants at compile time and, at run time, to compute the
//! lifetime of each newborn particle on the CPU, so the CPU heap knows when
//! a slot comes free without reading anything back. The random functions
//! here are bit-for-bit those of `shaders/random.wgsl`.

use std::collections::HashMap;

use super::{BinOp, Builtin, Expr, ExprKind, Func, Handle, System, UnOp};

/// PCG hash (Jarkko and Olano, "Hash Functions for GPU Rendering", 2020).
pub fn pcg(v: u32) -> u32 {
    let state = v.wrapping_mul(747796405).wrapping_add(2891336453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277803737);
    (word >> 22) ^ word
}

/// The random stream of a particle born as number `index` of step `step`.
pub fn birth_key(seed: u32, step: u32, index: u32) -> u32 {
    pcg(pcg(pcg(index) ^ step) ^ seed)
}

/// Random number in [0, 1) for a call site of a stream.
pub fn rand01(key: u32, site: u32) -> f32 {
    let bits = pcg(key.wrapping_add(site.wrapping_mul(0x9E37_79B9)));
    (bits >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// What an expression can read while being evaluated.
///
/// Every method defaults to `None` (not known here), which makes the whole
/// evaluation return `None`. Values are four components, the unused ones
/// zero.
pub trait Env {
    /// The value of attribute `h` for the particle being evaluated.
    fn attr(&self, _h: Handle<super::Attribute>) -> Option<[f32; 4]> {
        None
    }
    /// The current value of parameter `h`.
    fn param(&self, _h: Handle<super::Param>) -> Option<[f32; 4]> {
        None
    }
    /// The value of a built-in (`time`, `dt`, `direction`).
    fn builtin(&self, _b: Builtin) -> Option<[f32; 4]> {
        None
    }
    /// The random number in [0, 1) drawn at random site `site` (see
    /// [`rand01`] for the GPU's numbers).
    fn rand(&self, _site: u32) -> Option<f32> {
        None
    }
}

/// No environment: evaluation succeeds only for constant expressions.
pub struct Constants;
impl Env for Constants {}

/// Evaluates `h`; `None` when it reads something the environment lacks.
pub fn eval(effect: &System, h: Handle<Expr>, env: &dyn Env) -> Option<[f32; 4]> {
    eval_in(&effect.exprs, &|v| effect.values[v].expr, h, env)
}

/// Evaluation over a bare expression arena (used before the effect is complete).
///
/// Each value node is evaluated once per call, however often it is read.
/// The recursion is bounded by the IR's nesting limits (expression depth
/// and [`super::MAX_NESTING`]).
pub fn eval_in(
    exprs: &super::Arena<Expr>,
    value_expr: &dyn Fn(Handle<super::ValueNode>) -> Handle<Expr>,
    h: Handle<Expr>,
    env: &dyn Env,
) -> Option<[f32; 4]> {
    let mut memo = ValueMemo::new();
    eval_memo(exprs, value_expr, h, env, &mut memo)
}

/// Values already evaluated in one call (or why not).
type ValueMemo = HashMap<Handle<super::ValueNode>, Option<[f32; 4]>>;

fn eval_memo(
    exprs: &super::Arena<Expr>,
    value_expr: &dyn Fn(Handle<super::ValueNode>) -> Handle<Expr>,
    h: Handle<Expr>,
    env: &dyn Env,
    memo: &mut ValueMemo,
) -> Option<[f32; 4]> {
    let e = &exprs[h];
    let n = e.ty.width();
    let mut ev = |h: Handle<Expr>| eval_memo(exprs, value_expr, h, env, memo);
    Some(match &e.kind {
        ExprKind::Const(c) => *c,
        ExprKind::Attr(a) => env.attr(*a)?,
        ExprKind::Param(p) => env.param(*p)?,
        ExprKind::Value(v) => {
            if let Some(known) = memo.get(v) {
                return *known;
            }
            let r = eval_memo(exprs, value_expr, value_expr(*v), env, memo);
            memo.insert(*v, r);
            r?
        }
        ExprKind::Builtin(b) => env.builtin(*b)?,
        ExprKind::Rand { site } => [env.rand(*site)?, 0.0, 0.0, 0.0],
        ExprKind::Unary(op, a) => {
            let a = ev(*a)?;
            match op {
                UnOp::Neg => map(n, |i| -a[i]),
                UnOp::Not => [bool_f(a[0] == 0.0), 0.0, 0.0, 0.0],
            }
        }
        ExprKind::Binary(op, a, b) => {
            let (wa, wb) = (exprs[*a].ty.width(), exprs[*b].ty.width());
            let (x, y) = (ev(*a)?, ev(*b)?);
            let x = widen(x, wa, n);
            let y = widen(y, wb, n);
            match op {
                BinOp::Add => map(n, |i| x[i] + y[i]),
                BinOp::Sub => map(n, |i| x[i] - y[i]),
                BinOp::Mul => map(n, |i| x[i] * y[i]),
                BinOp::Div => map(n, |i| x[i] / y[i]),
                BinOp::Rem => map(n, |i| x[i] % y[i]),
                BinOp::Lt => [bool_f(x[0] < y[0]), 0.0, 0.0, 0.0],
                BinOp::Le => [bool_f(x[0] <= y[0]), 0.0, 0.0, 0.0],
                BinOp::Gt => [bool_f(x[0] > y[0]), 0.0, 0.0, 0.0],
                BinOp::Ge => [bool_f(x[0] >= y[0]), 0.0, 0.0, 0.0],
                BinOp::Eq => [bool_f(x[0] == y[0]), 0.0, 0.0, 0.0],
                BinOp::Ne => [bool_f(x[0] != y[0]), 0.0, 0.0, 0.0],
                BinOp::And => [bool_f(x[0] != 0.0 && y[0] != 0.0), 0.0, 0.0, 0.0],
                BinOp::Or => [bool_f(x[0] != 0.0 || y[0] != 0.0), 0.0, 0.0, 0.0],
            }
        }
        ExprKind::Call(f, args) => {
            let mut vals = Vec::with_capacity(args.len());
            for a in args {
                vals.push((ev(*a)?, exprs[*a].ty.width()));
            }
            call(*f, &vals, n)?
        }
        ExprKind::Swizzle(a, comps) => {
            let v = ev(*a)?;
            map(n, |i| v[comps[i] as usize])
        }
        ExprKind::Construct(parts) => {
            let mut out = [0.0; 4];
            let mut k = 0;
            for p in parts {
                let w = exprs[*p].ty.width();
                let v = ev(*p)?;
                if parts.len() == 1 && w == 1 {
                    return Some(map(n, |_| v[0]));
                }
                for c in v.iter().take(w) {
                    if k < 4 {
                        out[k] = *c;
                    }
                    k += 1;
                }
            }
            out
        }
        ExprKind::Select {
            cond,
            accept,
            reject,
        } => {
            if ev(*cond)?[0] != 0.0 {
                widen(ev(*accept)?, exprs[*accept].ty.width(), n)
            } else {
                widen(ev(*reject)?, exprs[*reject].ty.width(), n)
            }
        }
    })
}

fn bool_f(b: bool) -> f32 {
    if b { 1.0 } else { 0.0 }
}

fn map(n: usize, f: impl Fn(usize) -> f32) -> [f32; 4] {
    let mut out = [0.0; 4];
    for (i, o) in out.iter_mut().enumerate().take(n) {
        *o = f(i);
    }
    out
}

/// A scalar widened to n components; vectors unchanged.
fn widen(v: [f32; 4], width: usize, n: usize) -> [f32; 4] {
    if width == 1 && n > 1 {
        map(n, |_| v[0])
    } else {
        v
    }
}

fn call(f: Func, args: &[([f32; 4], usize)], n: usize) -> Option<[f32; 4]> {
    let a = |k: usize| widen(args[k].0, args[k].1, n);
    let w = args.first().map_or(1, |x| x.1);
    let unary = |g: fn(f32) -> f32| {
        let x = a(0);
        map(n, |i| g(x[i]))
    };
    let dot = |x: [f32; 4], y: [f32; 4], w: usize| (0..w).map(|i| x[i] * y[i]).sum::<f32>();
    Some(match f {
        Func::Abs => unary(f32::abs),
        Func::Sign => unary(|x| {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            }
        }),
        Func::Floor => unary(f32::floor),
        Func::Ceil => unary(f32::ceil),
        Func::Fract => unary(|x| x - x.floor()),
        Func::Round => unary(f32::round_ties_even),
        Func::Sqrt => unary(f32::sqrt),
        Func::InverseSqrt => unary(|x| 1.0 / x.sqrt()),
        Func::Exp => unary(f32::exp),
        Func::Exp2 => unary(f32::exp2),
        Func::Log => unary(f32::ln),
        Func::Log2 => unary(f32::log2),
        Func::Sin => unary(f32::sin),
        Func::Cos => unary(f32::cos),
        Func::Tan => unary(f32::tan),
        Func::Asin => unary(f32::asin),
        Func::Acos => unary(f32::acos),
        Func::Atan => unary(f32::atan),
        Func::Sinh => unary(f32::sinh),
        Func::Cosh => unary(f32::cosh),
        Func::Tanh => unary(f32::tanh),
        Func::Saturate => unary(|x| x.clamp(0.0, 1.0)),
        Func::Normalize => {
            let x = args[0].0;
            let len = dot(x, x, w).sqrt();
            map(n, |i| x[i] / len)
        }
        Func::Min => {
            let (x, y) = (a(0), a(1));
            map(n, |i| x[i].min(y[i]))
        }
        Func::Max => {
            let (x, y) = (a(0), a(1));
            map(n, |i| x[i].max(y[i]))
        }
        Func::Pow => {
            let (x, y) = (a(0), a(1));
            map(n, |i| x[i].powf(y[i]))
        }
        Func::Step => {
            let (e, x) = (a(0), a(1));
            map(n, |i| bool_f(x[i] >= e[i]))
        }
        Func::Atan2 => {
            let (y, x) = (a(0), a(1));
            map(n, |i| y[i].atan2(x[i]))
        }
        Func::Mod => {
            let (x, y) = (a(0), a(1));
            map(n, |i| x[i] - y[i] * (x[i] / y[i]).floor())
        }
        Func::Clamp => {
            let (x, lo, hi) = (a(0), a(1), a(2));
            map(n, |i| x[i].max(lo[i]).min(hi[i]))
        }
        Func::Mix => {
            let (x, y, t) = (a(0), a(1), a(2));
            map(n, |i| x[i] * (1.0 - t[i]) + y[i] * t[i])
        }
        Func::Smoothstep => {
            let (e0, e1, x) = (a(0), a(1), a(2));
            map(n, |i| {
                let t = ((x[i] - e0[i]) / (e1[i] - e0[i])).clamp(0.0, 1.0);
                t * t * (3.0 - 2.0 * t)
            })
        }
        Func::Length => [dot(args[0].0, args[0].0, w).sqrt(), 0.0, 0.0, 0.0],
        Func::Distance => {
            let (x, y) = (args[0].0, args[1].0);
            let d = map(w, |i| x[i] - y[i]);
            [dot(d, d, w).sqrt(), 0.0, 0.0, 0.0]
        }
        Func::Dot => [dot(args[0].0, args[1].0, w), 0.0, 0.0, 0.0],
        Func::Cross => {
            let (x, y) = (args[0].0, args[1].0);
            [
                x[1] * y[2] - x[2] * y[1],
                x[2] * y[0] - x[0] * y[2],
                x[0] * y[1] - x[1] * y[0],
                0.0,
            ]
        }
        Func::Reflect => {
            let (i, nn) = (args[0].0, args[1].0);
            let d = 2.0 * dot(nn, i, w);
            map(n, |k| i[k] - d * nn[k])
        }
        // Noise stays on the GPU; nothing folds it.
        Func::Noise | Func::Curl => return None,
        Func::Poly6 => [
            super::kernels::poly6(args[0].0[0], args[1].0[0]),
            0.0,
            0.0,
            0.0,
        ],
        Func::ViscLap => [
            super::kernels::visc_lap(args[0].0[0], args[1].0[0]),
            0.0,
            0.0,
            0.0,
        ],
        Func::ClampLength => {
            let v = args[0].0;
            let m = args[1].0[0];
            let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            let k = if len > m { m / len } else { 1.0 };
            [v[0] * k, v[1] * k, v[2] * k, 0.0]
        }
        Func::SpikyGrad => {
            let o = args[0].0;
            let g = super::kernels::spiky_grad([o[0], o[1], o[2]], args[1].0[0]);
            [g[0], g[1], g[2], 0.0]
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rand01_is_in_unit_interval_and_spread() {
        let mut sum = 0.0;
        for i in 0..10_000 {
            let r = rand01(birth_key(7, 3, i), 0);
            assert!((0.0..1.0).contains(&r));
            sum += r as f64;
        }
        let mean = sum / 10_000.0;
        assert!((mean - 0.5).abs() < 0.02, "mean {mean}");
    }

    #[test]
    fn pcg_matches_reference_values() {
        // Values computed independently (Python) from the published PCG hash.
        assert_eq!(pcg(0), 129708002);
        assert_eq!(pcg(1), 2831084092);
        assert_eq!(pcg(12345), 4099845390);
    }
}
