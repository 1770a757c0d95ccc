//! The one walker over expressions and the value nodes they read.
//!
//! Every question of the form "what does this expression read?" (which
//! value nodes, in what order they must be computed, which attributes,
//! whether it draws random numbers or reads `direction`) is answered here.
//! A value node is summarised once, when it is lowered: it only reads value
//! nodes lowered before it, so its summary is its own expression tree plus
//! the summaries of the values it names. A root expression's answer is its
//! own tree plus those summaries. Walks are iterative and visit each
//! expression handle at most once, so the time is linear in the IR however
//! much the value nodes share, and the stack does not grow with the input.
//!
//! Must not: recurse, enter a value node's expression again once it is
//! summarised, or produce text (codegen asks, then writes).

use std::collections::HashSet;

use super::{Arena, Attribute, Builtin, Expr, ExprKind, Func, Handle, ValueNode};

/// Calls `f` on the expressions `kind` reads directly, left to right (a
/// value node's expression is not among them).
pub fn for_each_child(kind: &ExprKind, mut f: impl FnMut(Handle<Expr>)) {
    match kind {
        ExprKind::Const(_)
        | ExprKind::Attr(_)
        | ExprKind::Param(_)
        | ExprKind::Value(_)
        | ExprKind::Builtin(_)
        | ExprKind::Rand { .. } => {}
        ExprKind::Unary(_, a) | ExprKind::Swizzle(a, _) => f(*a),
        ExprKind::Binary(_, a, b) => {
            f(*a);
            f(*b);
        }
        ExprKind::Call(_, args) | ExprKind::Construct(args) => args.iter().for_each(|a| f(*a)),
        ExprKind::Select {
            cond,
            accept,
            reject,
        } => {
            f(*cond);
            f(*accept);
            f(*reject);
        }
    }
}

/// Calls `f` once on each expression reachable from `roots` without
/// entering value nodes, in pre-order (an expression before its operands,
/// operands left to right); `seen` carries the handles already visited.
pub fn each_local(
    exprs: &Arena<Expr>,
    roots: &[Handle<Expr>],
    seen: &mut HashSet<Handle<Expr>>,
    mut f: impl FnMut(Handle<Expr>, &Expr),
) {
    let mut stack: Vec<Handle<Expr>> = roots.iter().rev().copied().collect();
    let mut kids = Vec::new();
    while let Some(h) = stack.pop() {
        if !seen.insert(h) {
            continue;
        }
        let e = &exprs[h];
        f(h, e);
        kids.clear();
        for_each_child(&e.kind, |c| kids.push(c));
        stack.extend(kids.iter().rev());
    }
}

/// What a set of expressions reads, through the value nodes they name.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Reads {
    /// Value nodes, each after every value node it reads, each once: the
    /// order to compute them in. Among independent values, the order in
    /// which the expressions first name them.
    pub values: Vec<Handle<ValueNode>>,
    /// Attributes read, each once, in order of first appearance.
    pub attrs: Vec<Handle<Attribute>>,
    /// Draws random numbers.
    pub random: bool,
    /// Reads the emitter's `direction` (birth only).
    pub direction: bool,
    /// Calls `noise` or `curl`.
    pub noise: bool,
}

impl Reads {
    /// Whether the CPU can evaluate it at birth (no attribute, no
    /// `direction`, no noise).
    pub fn cpu_evaluable(&self) -> bool {
        self.attrs.is_empty() && !self.direction && !self.noise
    }
}

/// One value node's summary.
#[derive(Clone, Debug, PartialEq)]
struct Summary {
    /// The value nodes its expression names, in order of first appearance.
    direct: Vec<Handle<ValueNode>>,
    /// Attributes read, through the values it reads too.
    attrs: Vec<Handle<Attribute>>,
    random: bool,
    direction: bool,
    noise: bool,
    /// 1 + the depth of the deepest value it reads.
    depth: u32,
}

/// The summaries of every value node of an effect, by handle.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summaries {
    values: Vec<Summary>,
}

impl Summaries {
    /// Summarises `value`, whose expression is `expr`: it must be the next
    /// value node (handles are summarised in arena order) and may only read
    /// value nodes summarised before it.
    pub fn push(&mut self, exprs: &Arena<Expr>, value: Handle<ValueNode>, expr: Handle<Expr>) {
        assert_eq!(
            value.index(),
            self.values.len(),
            "value nodes are summarised in arena order"
        );
        let r = self.local(exprs, &[expr]);
        let depth = 1 + r
            .direct
            .iter()
            .map(|v| self.get(*v).depth)
            .max()
            .unwrap_or(0);
        self.values.push(Summary {
            direct: r.direct,
            attrs: r.attrs,
            random: r.random,
            direction: r.direction,
            noise: r.noise,
            depth,
        });
    }

    fn get(&self, v: Handle<ValueNode>) -> &Summary {
        &self.values[v.index()]
    }

    /// How many value nodes deep `v` is: 1 when it reads none.
    pub fn depth(&self, v: Handle<ValueNode>) -> u32 {
        self.get(v).depth
    }

    /// Whether `v` draws random numbers, through the values it reads too.
    pub fn random(&self, v: Handle<ValueNode>) -> bool {
        self.get(v).random
    }

    /// Whether `v` reads `direction`, through the values it reads too.
    pub fn direction(&self, v: Handle<ValueNode>) -> bool {
        self.get(v).direction
    }

    /// Attributes `v` reads, through the values it reads too.
    pub fn attrs(&self, v: Handle<ValueNode>) -> &[Handle<Attribute>] {
        &self.get(v).attrs
    }

    /// The value nodes `v`'s expression names directly.
    pub fn direct(&self, v: Handle<ValueNode>) -> &[Handle<ValueNode>] {
        &self.get(v).direct
    }

    /// What `roots` read, through value nodes.
    pub fn reads(&self, exprs: &Arena<Expr>, roots: &[Handle<Expr>]) -> Reads {
        let local = self.local(exprs, roots);
        Reads {
            values: self.order(&local.direct),
            attrs: local.attrs,
            random: local.random,
            direction: local.direction,
            noise: local.noise,
        }
    }

    /// `direct` and every value they read, dependencies first.
    fn order(&self, direct: &[Handle<ValueNode>]) -> Vec<Handle<ValueNode>> {
        let mut order = Vec::new();
        let mut placed: HashSet<Handle<ValueNode>> = HashSet::new();
        // Post-order over the value graph (acyclic: a value reads only
        // earlier ones), with an explicit stack of (value, next dependency).
        let mut stack: Vec<(Handle<ValueNode>, usize)> = Vec::new();
        for &root in direct {
            if placed.contains(&root) {
                continue;
            }
            stack.push((root, 0));
            while let Some((v, next)) = stack.last_mut() {
                let deps = &self.get(*v).direct;
                if let Some(&d) = deps.get(*next) {
                    *next += 1;
                    if !placed.contains(&d) {
                        stack.push((d, 0));
                    }
                } else {
                    let v = *v;
                    stack.pop();
                    if placed.insert(v) {
                        order.push(v);
                    }
                }
            }
        }
        order
    }

    /// The trees of `roots`, with the summaries of the values they name.
    fn local(&self, exprs: &Arena<Expr>, roots: &[Handle<Expr>]) -> Summary {
        let mut s = Summary {
            direct: Vec::new(),
            attrs: Vec::new(),
            random: false,
            direction: false,
            noise: false,
            depth: 0,
        };
        let mut values_seen = HashSet::new();
        let mut attrs_seen = HashSet::new();
        let mut add_attr = |s: &mut Summary, a: Handle<Attribute>| {
            if attrs_seen.insert(a) {
                s.attrs.push(a);
            }
        };
        each_local(exprs, roots, &mut HashSet::new(), |_, e| match &e.kind {
            ExprKind::Attr(a) => add_attr(&mut s, *a),
            ExprKind::Rand { .. } => s.random = true,
            ExprKind::Builtin(Builtin::Direction) => s.direction = true,
            ExprKind::Call(Func::Noise | Func::Curl, _) => s.noise = true,
            ExprKind::Value(v) if values_seen.insert(*v) => {
                s.direct.push(*v);
                let inner = self.get(*v);
                s.random |= inner.random;
                s.direction |= inner.direction;
                s.noise |= inner.noise;
                for a in &inner.attrs {
                    add_attr(&mut s, *a);
                }
            }
            _ => {}
        });
        s
    }
}

/// Calls `f` once on each expression reachable from `roots`, entering each
/// value node once (a value's expression after the expression naming it).
pub fn each(
    exprs: &Arena<Expr>,
    values: &Arena<ValueNode>,
    roots: &[Handle<Expr>],
    mut f: impl FnMut(&Expr),
) {
    let mut seen = HashSet::new();
    let mut stack: Vec<Handle<Expr>> = roots.iter().rev().copied().collect();
    let mut kids = Vec::new();
    while let Some(h) = stack.pop() {
        if !seen.insert(h) {
            continue;
        }
        let e = &exprs[h];
        f(e);
        kids.clear();
        if let ExprKind::Value(v) = e.kind {
            kids.push(values[v].expr);
        }
        for_each_child(&e.kind, |c| kids.push(c));
        stack.extend(kids.iter().rev());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::Span;
    use crate::ir::{AttrRole, BinOp, Ty};

    #[test]
    fn values_come_dependencies_first_each_once() {
        let mut exprs: Arena<Expr> = Arena::new();
        let mut values: Arena<ValueNode> = Arena::new();
        let mut attrs: Arena<Attribute> = Arena::new();
        let mut summaries = Summaries::default();
        let e = |exprs: &mut Arena<Expr>, kind| {
            exprs.append(Expr {
                kind,
                ty: Ty::F32,
                span: Span::default(),
            })
        };
        let mut attr = |name: &str| {
            attrs.append(Attribute {
                name: name.into(),
                ty: Ty::F32,
                role: AttrRole::Author,
                span: Span::default(),
            })
        };
        let (a0, a1) = (attr("a0"), attr("a1"));
        let mut value = |exprs: &Arena<Expr>, summaries: &mut Summaries, expr| {
            let h = values.append(ValueNode {
                name: format!("v{}", values.len()),
                expr,
                span: Span::default(),
            });
            summaries.push(exprs, h, expr);
            h
        };
        let add = |a, b| ExprKind::Binary(BinOp::Add, a, b);
        // v0 = a0 + rand; v1 = v0 * v0; v2 = (v1 + v0) + direction
        let x = e(&mut exprs, ExprKind::Attr(a0));
        let r = e(&mut exprs, ExprKind::Rand { site: 0 });
        let v0e = e(&mut exprs, add(x, r));
        let v0 = value(&exprs, &mut summaries, v0e);
        let r0 = e(&mut exprs, ExprKind::Value(v0));
        let v1e = e(&mut exprs, ExprKind::Binary(BinOp::Mul, r0, r0));
        let v1 = value(&exprs, &mut summaries, v1e);
        let r1 = e(&mut exprs, ExprKind::Value(v1));
        let r0b = e(&mut exprs, ExprKind::Value(v0));
        let s = e(&mut exprs, add(r1, r0b));
        let d = e(&mut exprs, ExprKind::Builtin(Builtin::Direction));
        let v2e = e(&mut exprs, add(s, d));
        let v2 = value(&exprs, &mut summaries, v2e);
        // root = (v2 + v1) + a1
        let r2 = e(&mut exprs, ExprKind::Value(v2));
        let r1b = e(&mut exprs, ExprKind::Value(v1));
        let t = e(&mut exprs, add(r2, r1b));
        let y = e(&mut exprs, ExprKind::Attr(a1));
        let root = e(&mut exprs, add(t, y));

        let reads = summaries.reads(&exprs, &[root]);
        assert_eq!(reads.values, vec![v0, v1, v2]);
        assert_eq!(reads.attrs, vec![a0, a1]);
        assert!(reads.random && reads.direction && !reads.noise);
        assert!(!reads.cpu_evaluable());
        assert_eq!(
            [v0, v1, v2].map(|v| summaries.depth(v)),
            [1, 2, 3],
            "depth counts value nodes"
        );
        assert_eq!(summaries.direct(v2), &[v1, v0]);
        assert_eq!(summaries.attrs(v1), &[a0]);
        let only_v0 = summaries.reads(&exprs, &[r0]);
        assert_eq!(only_v0.values, vec![v0]);
        // `each` enters a shared value once.
        let mut seen = 0;
        each(&exprs, &values, &[root], |_| seen += 1);
        assert_eq!(seen, exprs.len(), "every expression handle once");
    }
}
