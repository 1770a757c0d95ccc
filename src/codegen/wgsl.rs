//! WGSL text for each pass, written from the IR.
//!
//! Every line of node code is recorded in a [`Region`] naming the node that
//! produced it, so a naga failure in generated code can name the node. All
//! iteration is over arenas and vectors in IR order, so the same IR always
//! gives the same bytes.

use std::collections::{BTreeSet, HashMap};
use std::fmt::Write as _;
use std::ops::Range;

use super::blocks::Block;
use super::desc::{AgeStorage, FieldDesc, ParticleLayout};
use super::layout::swizzle;
use super::registry::{self, Resource};
use crate::diag::Span;
use crate::ir::{
    AttrRole, Attribute, Builtin, ClosedForm, Collide, Contact, Effect, Emitter, Expr, ExprKind,
    Falloff, Func, Handle, Integrator, KillRule, NoiseKind, Op, OpKind, Shape, SpawnShape,
    Statefulness, Ty, UnOp, ValueNode,
};

/// Threads per workgroup of the per-particle passes. 256 rather than 64:
/// on lavapipe 64 ran the fountain at half the speed at 2^20 particles
/// (`snowdrift bench`), and 256 suits GPUs as well.
pub const WORKGROUP: u32 = 256;

/// The sprite shader's vertex and fragment entry points.
pub const SPRITE_VS: &str = "sprite_vs";
pub const SPRITE_FS: &str = "sprite_fs";

/// Generated source of one pass and where each node's code is.
#[derive(Clone, Debug)]
pub struct Module {
    pub pass: String,
    pub entry_point: String,
    pub source: String,
    pub regions: Vec<Region>,
}

#[derive(Clone, Debug)]
pub struct Region {
    pub range: Range<usize>,
    pub node: String,
    pub span: Span,
}

/// Which part of the step a simulation module runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Velocity and position operations in one pass.
    Fused,
    /// Forces and collisions (the paper's velocity pass).
    Velocity,
    /// Integration and death rules (the paper's position pass).
    Position,
}

/// What the velocity lanes hold in a buffer a module reads or writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum VelLanes {
    Velocity,
    PreviousPosition,
}

struct CachedValue {
    name: String,
    versions: Vec<(Handle<Attribute>, u32)>,
}

struct Writer<'a> {
    fx: &'a Effect,
    layout: &'a ParticleLayout,
    out: String,
    indent: usize,
    regions: Vec<Region>,
    blocks: BTreeSet<Block>,
    math: BTreeSet<Ty>,
    values: HashMap<Handle<ValueNode>, CachedValue>,
    value_count: HashMap<Handle<ValueNode>, u32>,
    attr_version: HashMap<Handle<Attribute>, u32>,
    temp: u32,
}

pub fn particle_wgsl_name(f: &FieldDesc) -> String {
    format!("a_{}", f.name)
}

impl<'a> Writer<'a> {
    fn new(fx: &'a Effect, layout: &'a ParticleLayout) -> Self {
        Writer {
            fx,
            layout,
            out: String::new(),
            indent: 0,
            regions: Vec::new(),
            blocks: BTreeSet::new(),
            math: BTreeSet::new(),
            values: HashMap::new(),
            value_count: HashMap::new(),
            attr_version: HashMap::new(),
            temp: 0,
        }
    }

    fn line(&mut self, text: impl AsRef<str>) {
        for _ in 0..self.indent {
            self.out.push_str("    ");
        }
        self.out.push_str(text.as_ref());
        self.out.push('\n');
    }

    fn blank(&mut self) {
        self.out.push('\n');
    }

    fn open(&mut self, text: impl AsRef<str>) {
        self.line(text);
        self.indent += 1;
    }

    fn close(&mut self) {
        self.indent -= 1;
        self.line("}");
    }

    fn fresh(&mut self, stem: &str) -> String {
        self.temp += 1;
        format!("{stem}{}", self.temp)
    }

    fn use_block(&mut self, b: Block) {
        for r in b.requires() {
            self.blocks.insert(*r);
        }
        self.blocks.insert(b);
    }

    fn attr_name(&self, h: Handle<Attribute>) -> String {
        format!("a_{}", self.fx.attributes[h].name)
    }

    fn attr_role(&self, role: AttrRole) -> String {
        self.attr_name(self.fx.builtin_attr(role))
    }

    fn wrote(&mut self, h: Handle<Attribute>) {
        *self.attr_version.entry(h).or_insert(0) += 1;
    }

    fn wrote_role(&mut self, role: AttrRole) {
        if let Some(h) = self.fx.attr(role) {
            self.wrote(h);
        }
    }

    fn reset_values(&mut self) {
        self.values.clear();
        self.attr_version.clear();
    }

    // ----- expressions -----------------------------------------------------

    fn expr(&mut self, h: Handle<Expr>) -> String {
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
    fn ensure_values(&mut self, roots: &[Handle<Expr>]) {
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
    fn value_deps(&self, root: Handle<Expr>, order: &mut Vec<Handle<ValueNode>>) {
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

    fn value_reads(&self, v: Handle<ValueNode>) -> Vec<Handle<Attribute>> {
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

    // ----- particle storage --------------------------------------------------

    /// Locals `a_*` from the particle `p`.
    fn load_particle(&mut self, vel: VelLanes, age: AgeStorage) {
        let fields = self.layout.fields.clone();
        for f in &fields {
            let lane = format!("p.l{}", f.lane);
            let read = if f.ty.width() == 4 {
                lane
            } else {
                format!("{lane}.{}", swizzle(f.component, f.ty.width()))
            };
            let name = particle_wgsl_name(f);
            match f.role {
                AttrRole::Velocity if vel == VelLanes::PreviousPosition => self.line(format!(
                    "var {name} = (a_position - {read}) / globals.dt_prev;"
                )),
                AttrRole::Age if age == AgeStorage::BirthTime => {
                    self.line(format!("var {name} = globals.time - {read};"))
                }
                _ => self.line(format!("var {name} = {read};")),
            }
        }
    }

    /// `Particle(...)` from the locals.
    fn particle_value(&self, vel: VelLanes, age: AgeStorage) -> String {
        let mut lanes = Vec::new();
        for lane in 0..self.layout.lanes {
            let mut parts: Vec<(u32, String, usize)> = self
                .layout
                .fields
                .iter()
                .filter(|f| f.lane == lane)
                .map(|f| {
                    let name = particle_wgsl_name(f);
                    let v = match f.role {
                        AttrRole::Velocity if vel == VelLanes::PreviousPosition => {
                            "a_position - a_velocity * globals.dt".to_string()
                        }
                        AttrRole::Age if age == AgeStorage::BirthTime => "globals.time".to_string(),
                        _ => name,
                    };
                    (f.component, v, f.ty.width())
                })
                .collect();
            parts.sort_by_key(|p| p.0);
            if let [(0, v, 4)] = parts.as_slice() {
                lanes.push(v.clone());
                continue;
            }
            let mut args = Vec::new();
            let mut at = 0;
            for (c, v, w) in parts {
                while at < c {
                    args.push("0.0".to_string());
                    at += 1;
                }
                args.push(v);
                at += w as u32;
            }
            while at < 4 {
                args.push("0.0".to_string());
                at += 1;
            }
            lanes.push(format!("vec4<f32>({})", args.join(", ")));
        }
        format!("Particle({})", lanes.join(", "))
    }

    fn lifetime_lane(&self) -> String {
        let f = self
            .layout
            .field(AttrRole::Lifetime)
            .expect("lifetime is always stored");
        format!("l{}.{}", f.lane, swizzle(f.component, 1))
    }

    // ----- operations --------------------------------------------------------

    fn region<T>(&mut self, op: &Op, body: impl FnOnce(&mut Self) -> T) -> T {
        let start = self.out.len();
        let r = body(self);
        self.regions.push(Region {
            range: start..self.out.len(),
            node: op.name.clone(),
            span: op.span,
        });
        r
    }

    /// The acceleration of a force op as an expression, after any lines it needs.
    fn acceleration(&mut self, op: &Op) -> String {
        let pos = self.attr_role(AttrRole::Position);
        match &op.kind {
            OpKind::Accelerate(a) => self.expr(*a),
            OpKind::Attractor {
                center,
                strength,
                falloff,
                radius,
            } => {
                let (c, s) = (self.expr(*center), self.expr(*strength));
                let d = self.fresh("d");
                let r = self.fresh("r");
                let acc = self.fresh("acc");
                self.line(format!("let {d} = {c} - {pos};"));
                self.line(format!("let {r} = length({d});"));
                let mut f = format!("{s}{}", self.falloff(*falloff, &r));
                if let Some(rad) = radius {
                    f = format!("select(0.0, {f}, {r} < {})", lit(*rad));
                }
                self.line(format!(
                    "let {acc} = select(vec3<f32>(0.0), {d} / {r}, {r} > 1e-6) * {f};"
                ));
                acc
            }
            OpKind::Vortex {
                center,
                axis,
                strength,
                falloff,
                radius,
                pull,
            } => {
                let (c, s) = (self.expr(*center), self.expr(*strength));
                let axis = konst3(*axis);
                let d = self.fresh("d");
                let radial = self.fresh("radial");
                let r = self.fresh("r");
                let acc = self.fresh("acc");
                self.line(format!("let {d} = {pos} - {c};"));
                self.line(format!("let {radial} = {d} - dot({d}, {axis}) * {axis};"));
                self.line(format!("let {r} = max(length({radial}), 1e-6);"));
                let mask = match radius {
                    Some(rad) => format!(" * select(0.0, 1.0, {r} < {})", lit(*rad)),
                    None => String::new(),
                };
                let mut a = format!(
                    "cross({axis}, {radial}) / {r} * ({s}{}){mask}",
                    self.falloff(*falloff, &r)
                );
                if let Some(p) = pull {
                    let p = self.expr(*p);
                    a = format!("{a} - {radial} / {r} * ({p}){mask}");
                }
                self.line(format!("let {acc} = {a};"));
                acc
            }
            OpKind::Turbulence {
                strength,
                scale,
                noise,
                speed,
            } => {
                self.use_block(Block::Noise);
                let s = self.expr(*strength);
                let drift = if *speed != 0.0 {
                    format!(
                        " + vec3<f32>(0.0, globals.time * {}, 0.0)",
                        lit(*speed / *scale)
                    )
                } else {
                    String::new()
                };
                let f = match noise {
                    NoiseKind::Curl => "curl_noise",
                    NoiseKind::Value => "value_noise3",
                };
                format!("{f}({pos} * {}{drift}) * {s}", lit(1.0 / *scale))
            }
            _ => unreachable!("only force ops have an acceleration"),
        }
    }

    fn falloff(&self, f: Falloff, r: &str) -> String {
        match f {
            Falloff::Constant => String::new(),
            Falloff::Linear => format!(" * falloff_linear({r})"),
            Falloff::InverseSquare => format!(" * falloff_inverse_square({r})"),
        }
    }

    /// The velocity phase: every force, `Set` and collision in order. A
    /// particle a `Stick` collider caught skips them all.
    fn velocity_phase(&mut self) {
        let stuck = self.fx.attr(AttrRole::Stuck).map(|h| self.attr_name(h));
        if let Some(s) = &stuck {
            self.open(format!("if ({s} == 0.0) {{"));
        }
        let ops: Vec<Op> = self.fx.velocity_ops().cloned().collect();
        for op in &ops {
            self.velocity_op(op);
        }
        if stuck.is_some() {
            self.close();
            // Lets written inside the guard are out of scope after it.
            self.values.clear();
        }
    }

    /// One velocity-phase op, with its value lets first.
    fn velocity_op(&mut self, op: &Op) {
        let roots = self.fx.op_exprs(op);
        self.region(op, |w| {
            w.line(format!(
                "// {} ({})",
                op.name.escape_default(),
                op.kind_name
            ));
            w.ensure_values(&roots);
            w.open("{");
            w.velocity_op_body(op);
            w.close();
        });
    }

    fn velocity_op_body(&mut self, op: &Op) {
        let vel = self.attr_role(AttrRole::Velocity);
        match &op.kind {
            OpKind::Drag(k) => {
                let k = self.expr(*k);
                self.line(format!("{vel} *= exp(-({k}) * globals.dt);"));
            }
            OpKind::Wind { velocity, coupling } => {
                let (w, c) = (self.expr(*velocity), self.expr(*coupling));
                self.line(format!(
                    "{vel} += ({w} - {vel}) * (1.0 - exp(-({c}) * globals.dt));"
                ));
            }
            OpKind::Set { attr, value } => {
                let v = self.expr(*value);
                let name = self.attr_name(*attr);
                self.line(format!("{name} = {v};"));
                self.wrote(*attr);
            }
            OpKind::Collide(c) => self.collide(c),
            k if k.is_acceleration() => {
                if let OpKind::Attractor { falloff, .. } | OpKind::Vortex { falloff, .. } = k
                    && *falloff != Falloff::Constant
                {
                    self.use_block(Block::Math);
                }
                let a = self.acceleration(op);
                self.line(format!("{vel} += {a} * globals.dt;"));
            }
            _ => unreachable!("kills are not velocity operations"),
        }
        if !matches!(op.kind, OpKind::Set { .. }) {
            self.wrote_role(AttrRole::Velocity);
        }
        if matches!(op.kind, OpKind::Collide(_)) {
            self.wrote_role(AttrRole::Position);
            self.wrote_role(AttrRole::Stuck);
        }
    }

    /// Signed distance and normal of a shape at `p` (world space).
    fn sdf(&mut self, shape: &Shape, p: &str) -> String {
        self.use_block(Block::Shapes);
        let hit = match shape {
            Shape::Plane { normal, offset } => {
                format!("sd_plane({p}, {}, {})", konst3(*normal), lit(*offset))
            }
            Shape::Sphere { center, radius, .. } => {
                format!("sd_sphere({p}, {}, {})", konst3(*center), lit(*radius))
            }
            Shape::Box { center, half, .. } => {
                format!("sd_box({p}, {}, {})", konst3(*center), konst3(*half))
            }
        };
        let inside = matches!(
            shape,
            Shape::Sphere { inside: true, .. } | Shape::Box { inside: true, .. }
        );
        if inside {
            format!("inverted({hit})")
        } else {
            hit
        }
    }

    fn collide(&mut self, c: &Collide) {
        let pos = self.attr_role(AttrRole::Position);
        let vel = self.attr_role(AttrRole::Velocity);
        self.line(format!("let pred = {pos} + {vel} * globals.dt;"));
        if let (None, Shape::Plane { normal, offset }) = (c.movable, &c.shape)
            && let Some((axis, sign)) = axis_of(*normal)
        {
            return self.collide_axis_plane(c, axis, sign, *offset);
        }
        // A container box keeps particles `radius` off its walls by colliding
        // with the box shrunk by the radius. Testing the nearest wall against
        // the radius instead left a particle near an edge, pushed off one
        // wall, inside the other wall's band.
        let shrink = c.radius > 0.0 && matches!(c.shape, Shape::Box { inside: true, .. });
        let local_radius = match c.movable {
            Some(_) => format!("{} / xf.scale", lit(c.radius)),
            None => lit(c.radius),
        };
        let sdf = |w: &mut Self, p: &str| match &c.shape {
            Shape::Box { center, half, .. } if shrink => {
                w.use_block(Block::Shapes);
                format!(
                    "inverted(sd_box({p}, {}, max({} - vec3<f32>({local_radius}), vec3<f32>(0.0))))",
                    konst3(*center),
                    konst3(*half)
                )
            }
            shape => w.sdf(shape, p),
        };
        match c.movable {
            Some(i) => {
                self.line(format!("let xf = globals.colliders[{i}u];"));
                self.line("let local = (xf.local_from_world * vec4<f32>(pred, 1.0)).xyz;");
                let hit = sdf(self, "local");
                self.line(format!("let hit_local = {hit};"));
                self.line(
                    "let hit = vec4<f32>(normalize((xf.world_from_local * vec4<f32>(hit_local.xyz, 0.0)).xyz), hit_local.w * xf.scale);",
                );
            }
            None => {
                let hit = sdf(self, "pred");
                self.line(format!("let hit = {hit};"));
            }
        }
        let radius = if shrink { lit(0.0) } else { lit(c.radius) };
        self.open(format!("if (hit.w < {radius}) {{"));
        self.line("let n = hit.xyz;");
        self.line(format!("let depth = {radius} - hit.w;"));
        match c.contact {
            Contact::Bounce => {
                let e = lit(c.restitution);
                self.line(format!("let vn = dot({vel}, n);"));
                self.line(format!("var v = {vel};"));
                self.open("if (vn < 0.0) {");
                let keep = if c.friction == 0.0 {
                    String::new()
                } else {
                    format!("{} * ", lit(1.0 - c.friction))
                };
                self.line(format!("v = {keep}({vel} - vn * n) - {e} * vn * n;"));
                self.close();
                // Reflect the penetration (scaled by restitution), then place
                // the particle so that integration lands it there.
                let push = lit(1.0 + c.restitution);
                self.line(format!("{vel} = v;"));
                self.line(format!(
                    "{pos} = pred + n * (depth * {push}) - v * globals.dt;"
                ));
            }
            Contact::Stick => {
                self.line(format!("{vel} = vec3<f32>(0.0);"));
                self.line(format!("{pos} = pred + n * depth;"));
                let stuck = self.attr_role(AttrRole::Stuck);
                self.line(format!("{stuck} = 1.0;"));
            }
            Contact::Kill => self.kill_now(false),
        }
        self.close();
    }

    /// A fixed plane whose normal is an axis (the ground, a wall): the same
    /// response as [`Self::collide`], written per component. Shaders are
    /// compiled without fast-math, so `dot(v, vec3(0, 1, 0))` keeps its
    /// multiplications by zero; on a CPU adapter those are real work.
    fn collide_axis_plane(&mut self, c: &Collide, axis: usize, positive: bool, offset: f32) {
        let pos = self.attr_role(AttrRole::Position);
        let vel = self.attr_role(AttrRole::Velocity);
        let k = ["x", "y", "z"][axis];
        let (neg, add) = if positive { ("", "+=") } else { ("-", "-=") };
        let radius = lit(c.radius);
        self.line(format!(
            "// plane normal {neg}{k}: distance and normal speed are one component"
        ));
        self.line(format!("let dist = {neg}pred.{k} - {};", lit(offset)));
        self.open(format!("if (dist < {radius}) {{"));
        self.line(format!("let depth = {radius} - dist;"));
        self.line("var q = pred;");
        match c.contact {
            Contact::Bounce => {
                self.line(format!("var v = {vel};"));
                self.open(format!("if ({neg}{vel}.{k} < 0.0) {{"));
                if c.friction != 0.0 {
                    self.line(format!("v = {} * v;", lit(1.0 - c.friction)));
                }
                self.line(format!("v.{k} = {} * {vel}.{k};", lit(-c.restitution)));
                self.close();
                self.line(format!("q.{k} {add} depth * {};", lit(1.0 + c.restitution)));
                self.line(format!("{vel} = v;"));
                self.line(format!("{pos} = q - v * globals.dt;"));
            }
            Contact::Stick => {
                self.line(format!("q.{k} {add} depth;"));
                self.line(format!("{vel} = vec3<f32>(0.0);"));
                self.line(format!("{pos} = q;"));
                let stuck = self.attr_role(AttrRole::Stuck);
                self.line(format!("{stuck} = 1.0;"));
            }
            Contact::Kill => self.kill_now(false),
        }
        self.close();
    }

    /// Marks the particle dead and leaves the pass. `known` deaths (by age,
    /// with lifetimes the CPU computed) need no report.
    fn kill_now(&mut self, known: bool) {
        let lane = self.lifetime_lane();
        if known {
            self.line(format!("dst[slot].{lane} = 0.0;"));
            self.line("return;");
        } else {
            self.open("if (report_death(slot)) {");
            self.line(format!("dst[slot].{lane} = 0.0;"));
            self.line("return;");
            self.close();
        }
    }

    fn kill_op(&mut self, op: &Op) {
        let OpKind::Kill(rule) = &op.kind else {
            unreachable!("kill ops only")
        };
        let roots = self.fx.op_exprs(op);
        self.region(op, |w| {
            w.line(format!(
                "// {} ({})",
                op.name.escape_default(),
                op.kind_name
            ));
            w.ensure_values(&roots);
            let pos = w.attr_role(AttrRole::Position);
            let cond = match rule {
                KillRule::Age => format!(
                    "{} > {}",
                    w.attr_role(AttrRole::Age),
                    w.attr_role(AttrRole::Lifetime)
                ),
                KillRule::Volume { shape, inside } => {
                    let hit = w.sdf(shape, &pos);
                    if *inside {
                        format!("{hit}.w < 0.0")
                    } else {
                        format!("{hit}.w > 0.0")
                    }
                }
                KillRule::SpeedBelow(e) => {
                    let e = w.expr(*e);
                    format!("length({}) < {e}", w.attr_role(AttrRole::Velocity))
                }
                KillRule::When(e) => w.expr(*e),
            };
            w.open(format!("if ({cond}) {{"));
            let known = matches!(rule, KillRule::Age) && w.fx.cpu_lifetimes;
            w.kill_now(known);
            w.close();
        });
    }

    fn integrate(&mut self) {
        let pos = self.attr_role(AttrRole::Position);
        let vel = self.attr_role(AttrRole::Velocity);
        let age = self.attr_role(AttrRole::Age);
        let name = match self.fx.integrator {
            Integrator::SemiImplicitEuler => "semi-implicit Euler",
            Integrator::Verlet => "Verlet: x' = 2x - x_prev + a dt^2",
        };
        self.line(format!("// integrate ({name})"));
        self.line(format!("{pos} += {vel} * globals.dt;"));
        self.line(format!("{age} += globals.dt;"));
        self.wrote_role(AttrRole::Position);
        self.wrote_role(AttrRole::Age);
    }

    // ----- passes ------------------------------------------------------------

    fn header(&mut self, pass: &str) {
        self.line(format!(
            "// snowdrift: effect \"{}\", pass \"{pass}\". Generated; do not edit.",
            self.fx.name.escape_default()
        ));
        self.blank();
    }

    fn particle_struct(&mut self) {
        self.line("// One particle: vec4 lanes, as the paper's RGBA float textures.");
        self.open("struct Particle {");
        for lane in 0..self.layout.lanes {
            let names: Vec<String> = self
                .layout
                .fields
                .iter()
                .filter(|f| f.lane == lane)
                .map(|f| {
                    let w = f.ty.width();
                    format!("{}.{}", f.name, swizzle(f.component, w))
                })
                .collect();
            self.line(format!("l{lane}: vec4<f32>, // {}", names.join(", ")));
        }
        self.close();
        self.blank();
    }

    fn globals_struct(&mut self) {
        self.open("struct Emitter {");
        self.line("transform: mat4x4<f32>,");
        self.line("start: u32,");
        self.line("count: u32,");
        self.line("pad0: u32,");
        self.line("pad1: u32,");
        self.close();
        self.blank();
        let colliders = self.fx.movable_colliders.len();
        if colliders > 0 {
            self.open("struct Collider {");
            self.line("world_from_local: mat4x4<f32>,");
            self.line("local_from_world: mat4x4<f32>,");
            self.line("scale: f32,");
            self.close();
            self.blank();
        }
        self.open("struct Globals {");
        for f in [
            "time: f32",
            "dt: f32",
            "dt_prev: f32",
            "step: u32",
            "seed: u32",
            "range: u32",
            "spawn_total: u32",
            "capacity: u32",
        ] {
            self.line(format!("{f},"));
        }
        self.line(format!(
            "emitters: array<Emitter, {}>,",
            self.fx.emitters.len().max(1)
        ));
        if colliders > 0 {
            self.line(format!("colliders: array<Collider, {colliders}>,"));
        }
        self.close();
        self.blank();
    }

    fn params_struct(&mut self) {
        if self.fx.params.is_empty() {
            return;
        }
        self.open("struct Params {");
        let lines: Vec<String> = self
            .fx
            .params
            .iter()
            .map(|(_, p)| format!("p_{}: {},", p.name, p.ty.wgsl()))
            .collect();
        for l in lines {
            self.line(l);
        }
        self.close();
        self.blank();
    }

    fn bindings(&mut self, list: &[Resource]) {
        for r in list {
            if *r == Resource::Params && self.fx.params.is_empty() {
                continue;
            }
            self.line(registry::declaration(*r));
        }
        self.blank();
    }

    fn alloc_structs(&mut self, list: &[Resource]) {
        if list.contains(&Resource::Counters) {
            self.line("// Per-step counts, cleared before each step and read back by the CPU.");
            self.open("struct Counters {");
            for f in ["dead_count", "spawned", "dropped", "died"] {
                self.line(format!("{f}: atomic<u32>,"));
            }
            self.close();
            self.blank();
        }
        if list.contains(&Resource::FreeList) {
            self.line("// A stack of free slot indices; `count` of them are free.");
            self.open("struct FreeList {");
            self.line("count: atomic<i32>,");
            self.line("high_water: atomic<u32>,");
            self.line("pad0: u32,");
            self.line("pad1: u32,");
            self.line("slots: array<u32>,");
            self.close();
            self.blank();
        }
        if list.contains(&Resource::Indirect) {
            self.open("struct DispatchArgs {");
            self.line("x: u32,");
            self.line("y: u32,");
            self.line("z: u32,");
            self.close();
            self.blank();
        }
    }

    /// The entry point's head: the invocation's linear index as `var`, and
    /// an early return past `guard`.
    fn entry_point(&mut self, name: &str, var: &str, guard: &str) {
        self.line(format!("const WORKGROUP: u32 = {WORKGROUP}u;"));
        self.blank();
        self.line(format!("@compute @workgroup_size({WORKGROUP})"));
        self.open(format!(
            "fn {name}(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {{"
        ));
        // Two dimensions, so a dispatch can pass the 65535-workgroup limit.
        self.line(format!("let {var} = gid.x + gid.y * groups.x * WORKGROUP;"));
        self.line(format!("if ({var} >= {guard}) {{"));
        self.line("    return;");
        self.line("}");
    }

    /// Loads `p` and leaves early for a dead slot.
    fn skip_dead(&mut self) {
        let lane = self.lifetime_lane();
        self.line("let p = src[slot];");
        self.line("// A dead slot stays dead in the buffer this step writes.");
        self.open(format!("if (!(p.{lane} > 0.0)) {{"));
        self.line(format!("dst[slot].{lane} = 0.0;"));
        self.line("return;");
        self.close();
    }

    fn finish(mut self, pass: &str, entry: &str) -> Module {
        self.blank();
        if !self.math.is_empty() {
            self.blocks.insert(Block::Math);
        }
        let blocks: Vec<Block> = self.blocks.iter().copied().collect();
        for b in blocks {
            let _ = writeln!(self.out, "// ---- shaders/{} ----", b.file());
            self.out.push_str(b.source());
            self.out.push('\n');
        }
        Module {
            pass: pass.into(),
            entry_point: entry.into(),
            source: self.out,
            regions: self.regions,
        }
    }
}

fn collect_direct_values(fx: &Effect, root: Handle<Expr>, out: &mut Vec<Handle<ValueNode>>) {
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

/// `Some((axis, positive))` when `n` is exactly a coordinate axis.
fn axis_of(n: [f32; 3]) -> Option<(usize, bool)> {
    let axis = n.iter().position(|c| c.abs() == 1.0)?;
    let others_zero = (0..3).filter(|i| *i != axis).all(|i| n[i] == 0.0);
    others_zero.then_some((axis, n[axis] > 0.0))
}

fn sanitize(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// An f32 literal WGSL accepts, shortest round-trip form.
pub fn lit(v: f32) -> String {
    let s = format!("{v:?}");
    if v < 0.0 { format!("({s})") } else { s }
}

fn konst3(v: [f32; 3]) -> String {
    konst([v[0], v[1], v[2], 0.0], Ty::Vec3)
}

fn konst(c: [f32; 4], ty: Ty) -> String {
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

fn wgsl_func(f: Func) -> &'static str {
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

fn death_binds(fx: &Effect) -> Vec<Resource> {
    let any_kill = fx.ops.iter().any(|o| {
        o.kind.is_kill() || matches!(&o.kind, OpKind::Collide(c) if c.contact == Contact::Kill)
    });
    match fx.allocator {
        crate::ir::Allocator::CpuHeap if fx.gpu_deaths => {
            vec![Resource::Counters, Resource::DeadList]
        }
        crate::ir::Allocator::GpuFreeList if any_kill => {
            vec![Resource::Counters, Resource::FreeList]
        }
        _ => vec![],
    }
}

fn death_block(fx: &Effect) -> Option<Block> {
    match fx.allocator {
        crate::ir::Allocator::CpuHeap if fx.gpu_deaths => Some(Block::HeapDeath),
        crate::ir::Allocator::GpuFreeList => Some(Block::FreeListDeath),
        _ => None,
    }
}

fn range_guard(fx: &Effect) -> &'static str {
    match fx.allocator {
        crate::ir::Allocator::CpuHeap => "globals.range",
        crate::ir::Allocator::GpuFreeList => "globals.capacity",
    }
}

/// The simulation pass (or one half of it, for the split layout).
pub fn update_module(fx: &Effect, layout: &ParticleLayout, phase: Phase) -> Module {
    let (pass, entry) = match phase {
        Phase::Fused => ("update", "update"),
        Phase::Velocity => ("velocity", "velocity"),
        Phase::Position => ("position", "position"),
    };
    let mut w = Writer::new(fx, layout);
    let mut binds = vec![
        Resource::Globals,
        Resource::Params,
        Resource::StateCurrent,
        Resource::StateNext,
    ];
    let kills_here = phase != Phase::Velocity
        || fx
            .ops
            .iter()
            .any(|o| matches!(&o.kind, OpKind::Collide(c) if c.contact == Contact::Kill));
    if kills_here {
        binds.extend(death_binds(fx));
    }
    w.header(pass);
    w.particle_struct();
    w.globals_struct();
    w.params_struct();
    w.alloc_structs(&binds);
    w.bindings(&binds);
    if kills_here
        && let Some(b) = death_block(fx)
        && binds.contains(&Resource::Counters)
    {
        w.use_block(b);
    }
    w.entry_point(entry, "slot", range_guard(fx));
    w.skip_dead();
    let verlet = fx.integrator == Integrator::Verlet;
    let (vel_in, vel_out) = match (phase, verlet) {
        (_, false) => (VelLanes::Velocity, VelLanes::Velocity),
        (Phase::Fused, true) => (VelLanes::PreviousPosition, VelLanes::PreviousPosition),
        (Phase::Velocity, true) => (VelLanes::PreviousPosition, VelLanes::Velocity),
        (Phase::Position, true) => (VelLanes::Velocity, VelLanes::PreviousPosition),
    };
    w.load_particle(vel_in, AgeStorage::Age);
    if fx
        .ops
        .iter()
        .flat_map(|o| fx.op_exprs(o))
        .any(|h| fx.uses_random(h))
    {
        w.use_block(Block::Random);
        let id = w.attr_role(AttrRole::RandomId);
        w.line(format!(
            "let rng = stream_key(globals.seed, globals.step, u32({id}));"
        ));
    }
    if phase != Phase::Position {
        w.velocity_phase();
    }
    if phase != Phase::Velocity {
        w.integrate();
        for op in fx.kill_ops() {
            w.kill_op(op);
        }
    }
    let value = w.particle_value(vel_out, AgeStorage::Age);
    w.line(format!("dst[slot] = {value};"));
    w.close();
    w.finish(pass, entry)
}

/// The birth pass: one invocation per newborn, each running its emitter.
pub fn birth_module(fx: &Effect, layout: &ParticleLayout) -> Module {
    let mut w = Writer::new(fx, layout);
    let mut binds = vec![Resource::Globals, Resource::Params, Resource::StateNext];
    match fx.allocator {
        crate::ir::Allocator::CpuHeap => {
            binds.push(Resource::SpawnSlots);
            w.use_block(Block::HeapBirth);
        }
        crate::ir::Allocator::GpuFreeList => {
            binds.extend([Resource::Counters, Resource::FreeList]);
            w.use_block(Block::FreeListBirth);
        }
    }
    w.use_block(Block::Random);
    w.use_block(Block::Spawn);
    w.header("birth");
    w.particle_struct();
    w.globals_struct();
    w.params_struct();
    w.alloc_structs(&binds);
    w.bindings(&binds);
    w.entry_point("birth", "index", "globals.spawn_total");
    w.line("let target_slot = acquire_slot(index);");
    w.line("if (target_slot == NO_SLOT) {");
    w.line("    return;");
    w.line("}");
    w.line("let rng = stream_key(globals.seed, globals.step, index);");
    let n = fx.emitters.len();
    if n == 1 {
        w.line("dst[target_slot] = spawn_0(rng);");
    } else {
        w.line("var particle: Particle;");
        // Emitters own consecutive ranges of this step's births.
        w.line("var emitter = 0u;");
        for i in 1..n {
            w.line(format!("if (index >= globals.emitters[{i}u].start) {{"));
            w.line(format!("    emitter = {i}u;"));
            w.line("}");
        }
        w.open("switch emitter {");
        for i in 0..n {
            if i + 1 == n {
                w.line(format!("default: {{ particle = spawn_{i}(rng); }}"));
            } else {
                w.line(format!("case {i}u: {{ particle = spawn_{i}(rng); }}"));
            }
        }
        w.close();
        w.line("dst[target_slot] = particle;");
    }
    w.close();
    w.blank();
    for (i, e) in fx.emitters.iter().enumerate() {
        w.emitter_fn(i, e);
    }
    w.finish("birth", "birth")
}

impl Writer<'_> {
    fn emitter_fn(&mut self, i: usize, e: &Emitter) {
        self.reset_values();
        let start = self.out.len();
        self.line(format!("// emitter `{}`", e.name.escape_default()));
        self.open(format!("fn spawn_{i}(rng: u32) -> Particle {{"));
        self.line(format!("let xf = globals.emitters[{i}u].transform;"));
        // Shape samples use their own sites, far from the expressions' ones.
        let r = |k: u32| format!("rand01(rng, {}u)", 0x10000 + k);
        let sample = match &e.shape {
            SpawnShape::Point { at } => format!("spawn_point({}, {}, {})", konst3(*at), r(0), r(1)),
            SpawnShape::Sphere {
                center,
                radius,
                surface,
            } => format!(
                "spawn_sphere({}, {}, {surface}, {}, {}, {})",
                konst3(*center),
                lit(*radius),
                r(0),
                r(1),
                r(2)
            ),
            SpawnShape::Box { center, half } => format!(
                "spawn_box({}, {}, {}, {}, {})",
                konst3(*center),
                konst3(*half),
                r(0),
                r(1),
                r(2)
            ),
            SpawnShape::Disc {
                center,
                normal,
                radius,
            } => format!(
                "spawn_disc({}, {}, {}, {}, {})",
                konst3(*center),
                konst3(*normal),
                lit(*radius),
                r(0),
                r(1)
            ),
            SpawnShape::Cone {
                apex,
                axis,
                angle,
                radius,
            } => format!(
                "spawn_cone({}, {}, {}, {}, {}, {}, {}, {})",
                konst3(*apex),
                konst3(*axis),
                lit(*angle),
                lit(*radius),
                r(0),
                r(1),
                r(2),
                r(3)
            ),
        };
        self.line(format!("let s = {sample};"));
        self.line("let direction = normalize((xf * vec4<f32>(s.direction, 0.0)).xyz);");
        let fields = self.layout.fields.clone();
        for f in &fields {
            let name = particle_wgsl_name(f);
            let init = match f.role {
                AttrRole::Position => "(xf * vec4<f32>(s.position, 1.0)).xyz".to_string(),
                AttrRole::Lifetime => "3.4028235e38".to_string(),
                AttrRole::RandomId => "f32(pcg(rng ^ 0x5bd1e995u) >> 8u)".to_string(),
                _ => konst([0.0; 4], f.ty),
            };
            self.line(format!("var {name} = {init};"));
        }
        self.regions.push(Region {
            range: start..self.out.len(),
            node: e.name.clone(),
            span: e.span,
        });
        for (attr, value) in &e.init {
            let start = self.out.len();
            self.ensure_values(&[*value]);
            let v = self.expr(*value);
            let name = self.attr_name(*attr);
            self.line(format!("{name} = {v};"));
            self.wrote(*attr);
            self.regions.push(Region {
                range: start..self.out.len(),
                node: e.name.clone(),
                span: e.span,
            });
        }
        let lifetime = self.attr_role(AttrRole::Lifetime);
        self.line("// A lifetime that is not positive would read as a dead slot.");
        self.line(format!("{lifetime} = max({lifetime}, 1e-6);"));
        let verlet = self.fx.integrator == Integrator::Verlet && !self.fx.is_stateless();
        if verlet {
            self.verlet_start();
        }
        let age = if self.fx.is_stateless() {
            AgeStorage::BirthTime
        } else {
            AgeStorage::Age
        };
        if verlet {
            // Taylor start: x_prev = x0 - v0 dt + a0 dt^2 / 2, so Verlet follows
            // x0 + v0 t + a t^2 / 2 exactly under constant acceleration. The
            // velocity lanes hold the previous position under Verlet.
            let v = self.attr_role(AttrRole::Velocity);
            self.line(format!(
                "{v} = a_position - ({v} - 0.5 * accel * globals.dt) * globals.dt_prev;"
            ));
        }
        let value = self.particle_value(VelLanes::Velocity, age);
        self.line(format!("return {value};"));
        self.close();
        self.blank();
    }

    /// `accel`: the acceleration forces give a newborn, for the Verlet start.
    fn verlet_start(&mut self) {
        self.line("var accel = vec3<f32>(0.0);");
        let ops: Vec<Op> = self
            .fx
            .velocity_ops()
            .filter(|o| o.kind.is_acceleration())
            .cloned()
            .collect();
        for op in &ops {
            let roots = self.fx.op_exprs(op);
            self.region(op, |w| {
                if roots.iter().any(|r| w.fx.uses_random(*r)) {
                    // Forces that draw random numbers start from zero instead.
                    return;
                }
                w.ensure_values(&roots);
                w.open("{");
                if let OpKind::Attractor { falloff, .. } | OpKind::Vortex { falloff, .. } = &op.kind
                    && *falloff != Falloff::Constant
                {
                    w.use_block(Block::Math);
                }
                let a = w.acceleration(op);
                w.line(format!("accel += {a};"));
                w.close();
            });
        }
    }
}

/// The GPU free list's indirect-dispatch pass: covers slots up to the
/// highest ever used.
pub fn prepare_module(fx: &Effect, layout: &ParticleLayout) -> Module {
    let mut w = Writer::new(fx, layout);
    let binds = [Resource::FreeList, Resource::Indirect];
    w.header("prepare");
    w.alloc_structs(&binds);
    w.bindings(&binds);
    w.line(format!("const WORKGROUP: u32 = {WORKGROUP}u;"));
    w.blank();
    w.line("@compute @workgroup_size(1)");
    w.open("fn prepare() {");
    w.line("let n = atomicLoad(&free_list.high_water);");
    w.line("let groups = (n + WORKGROUP - 1u) / WORKGROUP;");
    w.line("let x = min(groups, 65535u);");
    w.line("indirect.x = x;");
    w.line("indirect.y = select(1u, (groups + 65534u) / 65535u, groups > 65535u);");
    w.line("indirect.z = 1u;");
    w.close();
    w.finish("prepare", "prepare")
}

/// Stateless effects: the particles' state now, from their birth records.
pub fn evaluate_module(fx: &Effect, layout: &ParticleLayout) -> Module {
    let Statefulness::Stateless(form) = &fx.statefulness else {
        unreachable!("only stateless effects are evaluated")
    };
    let mut w = Writer::new(fx, layout);
    let binds = [
        Resource::Globals,
        Resource::StateCurrent,
        Resource::StateNext,
    ];
    w.header("evaluate");
    w.particle_struct();
    w.globals_struct();
    w.bindings(&binds);
    w.entry_point("evaluate", "slot", "globals.range");
    w.skip_dead();
    w.load_particle(VelLanes::Velocity, AgeStorage::BirthTime);
    w.closed_form(form);
    if fx.has_kill_age() {
        w.line("if (a_age > a_lifetime) {");
        let lane = w.lifetime_lane();
        w.line(format!("    dst[slot].{lane} = 0.0;"));
        w.line("    return;");
        w.line("}");
    }
    let value = w.particle_value(VelLanes::Velocity, AgeStorage::Age);
    w.line(format!("dst[slot] = {value};"));
    w.close();
    w.finish("evaluate", "evaluate")
}

impl Writer<'_> {
    /// Position and velocity at age `a_age` from birth values, for
    /// v' = accel + wind - damping v.
    fn closed_form(&mut self, form: &ClosedForm) {
        let a = konst3(form.accel);
        self.line("let t = a_age;");
        if form.damping == 0.0 {
            self.line("// x = x0 + v0 t + a t^2 / 2");
            self.line(format!(
                "a_position = a_position + a_velocity * t + 0.5 * {a} * t * t;"
            ));
            self.line(format!("a_velocity = a_velocity + {a} * t;"));
        } else {
            let k = lit(form.damping);
            let wind = konst3(form.wind_term);
            self.line("// v -> v_inf exponentially at rate k; x integrates it.");
            self.line(format!("let v_inf = ({a} + {wind}) / {k};"));
            self.line(format!("let decay = exp(-{k} * t);"));
            self.line(format!(
                "a_position = a_position + v_inf * t + (a_velocity - v_inf) * ((1.0 - decay) / {k});"
            ));
            self.line("a_velocity = v_inf + (a_velocity - v_inf) * decay;");
        }
    }
}

/// Sprites: one camera-facing quad per live particle, read straight from
/// the particle buffer (the paper's "vertex texture" path). Stateless
/// effects evaluate their closed form here, as the paper's vertex program.
pub fn render_module(fx: &Effect, layout: &ParticleLayout) -> Option<Module> {
    let render = fx.render.as_ref()?;
    let mut w = Writer::new(fx, layout);
    w.header("render");
    w.particle_struct();
    w.globals_struct();
    w.params_struct();
    w.line("// Set by the app each frame; right/up span the sprite plane.");
    w.open("struct Camera {");
    w.line("view_proj: mat4x4<f32>,");
    w.line("right: vec4<f32>,");
    w.line("up: vec4<f32>,");
    w.close();
    w.blank();
    w.open("struct VertexOut {");
    w.line("@builtin(position) clip: vec4<f32>,");
    w.line("@location(0) uv: vec2<f32>,");
    w.line("@location(1) color: vec4<f32>,");
    w.close();
    w.blank();
    w.bindings(&[Resource::Globals, Resource::Params, Resource::StateCurrent]);
    w.line(registry::declaration(Resource::Camera));
    w.blank();
    w.line("@vertex");
    w.open(format!("fn {SPRITE_VS}(@builtin(vertex_index) vertex: u32, @builtin(instance_index) slot: u32) -> VertexOut {{"));
    w.line("var out: VertexOut;");
    w.line("let p = src[slot];");
    let lane = w.lifetime_lane();
    w.open(format!("if (!(p.{lane} > 0.0)) {{"));
    w.line("// Dead: a point outside the clip volume, so nothing is drawn.");
    w.line("out.clip = vec4<f32>(2.0, 2.0, 2.0, 1.0);");
    w.line("return out;");
    w.close();
    let stateless = fx.is_stateless();
    let age = if stateless {
        AgeStorage::BirthTime
    } else {
        AgeStorage::Age
    };
    let vel = if fx.integrator == Integrator::Verlet && !stateless {
        VelLanes::PreviousPosition
    } else {
        VelLanes::Velocity
    };
    w.load_particle(vel, age);
    if let Statefulness::Stateless(form) = &fx.statefulness {
        w.closed_form(form);
        if fx.has_kill_age() {
            w.open("if (a_age > a_lifetime) {");
            w.line("out.clip = vec4<f32>(2.0, 2.0, 2.0, 1.0);");
            w.line("return out;");
            w.close();
        }
    }
    let start = w.out.len();
    w.ensure_values(&[render.size, render.color]);
    let size = w.expr(render.size);
    let color = w.expr(render.color);
    w.line(format!("let size = {size};"));
    w.line(format!("let color = {color};"));
    w.regions.push(Region {
        range: start..w.out.len(),
        node: "render".into(),
        span: fx.exprs[render.size].span,
    });
    w.line("// Two triangles: corners (-1,-1) (1,-1) (-1,1) / (-1,1) (1,-1) (1,1).");
    w.line("let corner_index = array<u32, 6>(0u, 1u, 2u, 2u, 1u, 3u)[vertex % 6u];");
    w.line("let corner = vec2<f32>(f32(corner_index & 1u), f32(corner_index >> 1u)) * 2.0 - 1.0;");
    w.line(
        "let world = a_position + (camera.right.xyz * corner.x + camera.up.xyz * corner.y) * size;",
    );
    w.line("out.clip = camera.view_proj * vec4<f32>(world, 1.0);");
    w.line("out.uv = corner;");
    w.line("out.color = color;");
    w.line("return out;");
    w.close();
    w.blank();
    w.line("@fragment");
    w.open(format!(
        "fn {SPRITE_FS}(in: VertexOut) -> @location(0) vec4<f32> {{"
    ));
    w.line("let r2 = dot(in.uv, in.uv);");
    w.open("if (r2 > 1.0) {");
    w.line("discard;");
    w.close();
    w.line("// A soft round sprite: alpha falls to zero at the rim.");
    w.line("let a = in.color.a * (1.0 - r2);");
    w.line("return vec4<f32>(in.color.rgb * a, a);");
    w.close();
    Some(w.finish("render", SPRITE_VS))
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
