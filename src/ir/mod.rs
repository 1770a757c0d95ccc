//! The effect IR: a checked, resolved graph with the order of operations
//! made explicit.
//!
//! [`lower`] turns the file-format types of [`crate::effect`] into an
//! [`Effect`] of [`System`]s: names are resolved to typed [`Handle`]s, expressions are
//! parsed and type-checked, value nodes are checked for cycles, nodes nothing
//! uses are reported (with a warning), constants are folded, and every
//! update operation has its place in the step. The IR takes the format's
//! types as its input and keeps only their plain enums (re-exported below:
//! allocator, blend, contact, falloff, form, integrator, noise, pass
//! layout); it never produces text: [`crate::codegen`] reads it to write WGSL. The
//! types are split by concern: this file the effect and its systems, attributes,
//! parameters, values and expressions; `ops.rs` emitters, colliders and
//! update operations; `draw.rs` sorting, sprites and the default view.
//!
//! The order within one step, which every pass layout keeps:
//! 1. birth (emitters run their shape and `init`),
//! 2. velocity operations (forces, `Set`, collisions) in `update` order,
//! 3. integration (`integrate`), age += dt,
//! 4. death rules (`Kill`) in `update` order.
//!
//! Value nodes only read value nodes before them in [`System::values`], and
//! none nests deeper than [`MAX_NESTING`] levels counting the values it
//! reads, which bounds every recursive walk over the IR. What expressions
//! read is answered by [`walk`], once per node.

pub mod arena;
mod draw;
pub mod eval;
pub mod expr;
mod lower;
mod neighbors;
mod ops;
pub mod walk;

pub use arena::{Arena, Handle};
pub use draw::*;
pub use lower::lower;
pub use neighbors::*;
pub use ops::*;

use crate::diag::Span;
pub use crate::effect::{
    Allocator, Blend, Contact, Falloff, Form, Integrator, NoiseKind, PassLayout,
};

/// The most levels a value node may nest: its inputs and expression
/// operators, counting through the value nodes it reads (a chain of plain
/// references costs two levels a value). Lowering recurses through such a
/// chain; the limit keeps that recursion within a 2 MiB thread stack in a
/// debug build (tested with every limit reached at once), while a real
/// effect nests a few dozen levels.
pub const MAX_NESTING: u32 = 512;

/// The value types of the expression language and of attributes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub enum Ty {
    /// A 32-bit float.
    F32,
    /// Two f32 components (`vec2<f32>`).
    Vec2,
    /// Three f32 components (`vec3<f32>`).
    Vec3,
    /// Four f32 components (`vec4<f32>`).
    Vec4,
    /// A boolean: conditions, `When(..)`, comparisons (held as 0.0 or 1.0
    /// on the CPU).
    Bool,
}

impl Ty {
    /// Number of f32 components (bool counts as one).
    pub fn width(self) -> usize {
        match self {
            Ty::F32 | Ty::Bool => 1,
            Ty::Vec2 => 2,
            Ty::Vec3 => 3,
            Ty::Vec4 => 4,
        }
    }

    /// The numeric type of `width` components: 1 is `F32`, 2 and 3 the
    /// vectors, anything else `Vec4`.
    pub fn vector(width: usize) -> Ty {
        match width {
            1 => Ty::F32,
            2 => Ty::Vec2,
            3 => Ty::Vec3,
            _ => Ty::Vec4,
        }
    }

    /// Whether arithmetic applies: every type but `Bool`.
    pub fn is_numeric(self) -> bool {
        self != Ty::Bool
    }

    /// The WGSL spelling of the type (`vec3<f32>`).
    pub fn wgsl(self) -> &'static str {
        match self {
            Ty::F32 => "f32",
            Ty::Vec2 => "vec2<f32>",
            Ty::Vec3 => "vec3<f32>",
            Ty::Vec4 => "vec4<f32>",
            Ty::Bool => "bool",
        }
    }

    /// The name authors write, for messages.
    pub fn name(self) -> &'static str {
        match self {
            Ty::F32 => "f32",
            Ty::Vec2 => "vec2",
            Ty::Vec3 => "vec3",
            Ty::Vec4 => "vec4",
            Ty::Bool => "bool",
        }
    }
}

/// What an attribute is for; the built-ins have fixed places in storage.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub enum AttrRole {
    /// `position`: vec3, world units.
    Position,
    /// `velocity`: vec3, units per second.
    Velocity,
    /// `age`: f32, seconds since birth (starts at 0).
    Age,
    /// `lifetime`: f32, seconds; unlimited unless an emitter sets it.
    Lifetime,
    /// Declared by the author.
    Author,
    /// Hidden: a per-particle random stream id (only when updates use random numbers).
    RandomId,
    /// Hidden: 1.0 once a `Stick` collider caught the particle.
    Stuck,
    /// Hidden: which colliders with contact events the particle touched in
    /// its last step, one bit each (as an f32 of a small whole number), so
    /// a contact fires once, not on every step it lasts.
    Contacts,
}

/// A per-particle attribute: stored in the particle buffer, read by name in
/// expressions.
#[derive(Clone, Debug, PartialEq)]
pub struct Attribute {
    /// The name expressions use (built-ins `position`, `velocity`, `age`,
    /// `lifetime`; hidden ones `random_id`, `stuck`).
    pub name: String,
    /// Its type.
    pub ty: Ty,
    /// Built-in, declared by the author, or hidden.
    pub role: AttrRole,
    /// Its name in `attributes`; empty at offset 0 for built-in and hidden
    /// attributes.
    pub span: Span,
}

/// A parameter: a uniform the app or `--set` changes between steps
/// without recompiling.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// The name in `params`, read as `params.NAME` or `Param("NAME")`.
    pub name: String,
    /// Its type (`Color(..)` is a `Vec4`).
    pub ty: Ty,
    /// The value in the file, components beyond the type's width zero.
    pub default: [f32; 4],
    /// Declared as `Color(..)`: a UI would show a colour picker.
    pub color: bool,
    /// Its name in `params`.
    pub span: Span,
    /// Where the default value is written.
    pub default_span: Span,
    /// The ranges of the places that read it (an emitter's rate: 0 or
    /// more): a value outside one is an error at the default, on the
    /// command line and from `Simulation::set_param`.
    pub ranges: Vec<ParamRange>,
}

/// A range a parameter's value must lie in, and the place that needs it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ParamRange {
    /// The smallest value allowed.
    pub min: f32,
    /// The largest value allowed.
    pub max: f32,
    /// What reads it, for messages ("the rate of emitter `jet`").
    pub place: String,
}

impl ParamRange {
    /// Why `v` is outside the range ("outside 0 or more, which the rate
    /// of emitter `jet` takes"), or `None` inside it.
    pub fn check(&self, v: f32) -> Option<String> {
        (!(self.min..=self.max).contains(&v)).then(|| {
            let range = if self.max == f32::MAX {
                format!("{} or more", self.min)
            } else {
                format!("{} to {}", self.min, self.max)
            };
            format!("outside {range}, which {} takes", self.place)
        })
    }
}

/// A `Value` node: a named expression other inputs read by name.
#[derive(Clone, Debug, PartialEq)]
pub struct ValueNode {
    /// The node's name in `nodes`.
    pub name: String,
    /// What it computes.
    pub expr: Handle<Expr>,
    /// Its name in `nodes`.
    pub span: Span,
}

/// Values known without a particle: only meaningful in some contexts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Builtin {
    /// Seconds since the effect started.
    Time,
    /// This step's time step, in seconds.
    Dt,
    /// The emitter shape's direction at the birth point (birth only).
    Direction,
    /// `emitter.velocity`: how fast the birth point moved with its emitter
    /// over the step, world units a second (a `Spawn`'s `init` only).
    EmitterVelocity,
    /// Where along a trail a vertex is: 0 at the particle, 1 at the oldest
    /// position kept (a trail's `width` and `color` only).
    TrailU,
    /// `parent.NAME`: the attribute of the particle whose event caused
    /// this birth, as it was at the event (a `SubEmitter`'s `init` only).
    Parent(ParentRead),
    /// `other.NAME`: the other particle's attribute (a `Neighbors` sum
    /// only).
    Other(Handle<Attribute>),
    /// `offset`: the other particle's position minus this one's (a
    /// `Neighbors` sum only).
    Offset,
    /// `distance`: the length of `offset` (a `Neighbors` sum only).
    Distance,
    /// `NODE.NAME`: sum number `n` of the system's `Neighbors` node, this
    /// step's (in the update, and in a sum of a later pass than its own).
    NeighborSum(u32),
    /// `other.NODE.NAME`: the other particle's sum number `n`, from an
    /// earlier pass (a `Neighbors` sum of a later pass only).
    OtherSum(u32),
}

/// A prefix operator of the expression language.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UnOp {
    /// `-a`, component-wise.
    Neg,
    /// `!a` on a bool.
    Not,
}

/// A binary operator of the expression language. Arithmetic is
/// component-wise (a scalar operand widens to the other's width);
/// comparisons take f32 and give bool; `&&` and `||` take bools.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// Truncated remainder, as WGSL's `%`.
    Rem,
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
    /// `==`
    Eq,
    /// `!=`
    Ne,
    /// `&&`
    And,
    /// `||`
    Or,
}

impl BinOp {
    /// The operator as written, in expressions and in WGSL.
    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Rem => "%",
            BinOp::Lt => "<",
            BinOp::Le => "<=",
            BinOp::Gt => ">",
            BinOp::Ge => ">=",
            BinOp::Eq => "==",
            BinOp::Ne => "!=",
            BinOp::And => "&&",
            BinOp::Or => "||",
        }
    }
}

/// Built-in functions of the expression language.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Func {
    /// `abs(x)`, component-wise (as are the functions down to `Saturate`).
    Abs,
    /// `sign(x)`: -1, 0 or 1.
    Sign,
    /// `floor(x)`
    Floor,
    /// `ceil(x)`
    Ceil,
    /// `fract(x)`: x - floor(x).
    Fract,
    /// `round(x)`: to the nearest whole number, ties to even (as WGSL).
    Round,
    /// `sqrt(x)`
    Sqrt,
    /// `inverse_sqrt(x)`: 1 / sqrt(x).
    InverseSqrt,
    /// `exp(x)`: e^x.
    Exp,
    /// `exp2(x)`: 2^x.
    Exp2,
    /// `log(x)`: natural logarithm.
    Log,
    /// `log2(x)`
    Log2,
    /// `sin(x)`, x in radians (as every trigonometric function).
    Sin,
    /// `cos(x)`
    Cos,
    /// `tan(x)`
    Tan,
    /// `asin(x)`
    Asin,
    /// `acos(x)`
    Acos,
    /// `atan(x)`
    Atan,
    /// `sinh(x)`
    Sinh,
    /// `cosh(x)`
    Cosh,
    /// `tanh(x)`
    Tanh,
    /// `saturate(x)`: clamped to [0, 1].
    Saturate,
    /// `normalize(v)`: v / length(v), vectors only.
    Normalize,
    /// `min(a, b)`, component-wise.
    Min,
    /// `max(a, b)`, component-wise.
    Max,
    /// `pow(x, y)`: x^y, component-wise.
    Pow,
    /// `step(edge, x)`: 1 where x >= edge, else 0.
    Step,
    /// `atan2(y, x)`: the angle of (x, y), in radians.
    Atan2,
    /// Floored modulo: x - y * floor(x / y).
    Mod,
    /// `clamp(x, low, high)`
    Clamp,
    /// `mix(a, b, t)`: a (1 - t) + b t.
    Mix,
    /// `smoothstep(e0, e1, x)`: Hermite step from 0 at e0 to 1 at e1.
    Smoothstep,
    /// `length(v)`: Euclidean length, an f32.
    Length,
    /// `distance(a, b)`: length(a - b).
    Distance,
    /// `dot(a, b)`
    Dot,
    /// `cross(a, b)`, vec3 only.
    Cross,
    /// `reflect(i, n)`: i - 2 dot(n, i) n.
    Reflect,
    /// Value noise in [-1, 1] at a point.
    Noise,
    /// Curl of a noise potential at a point (vec3 to vec3, divergence free).
    Curl,
    /// `poly6(d, h)`: the SPH density kernel ([`kernels::poly6`]).
    Poly6,
    /// `spiky_grad(offset, h)`: the spiky kernel's gradient
    /// ([`kernels::spiky_grad`]).
    SpikyGrad,
    /// `visc_lap(d, h)`: the viscosity kernel's Laplacian
    /// ([`kernels::visc_lap`]).
    ViscLap,
    /// `clamp_length(v, max)`: `v` shortened to `max` when longer (vec3).
    ClampLength,
}

/// What an expression node computes. Operands are handles into
/// [`System::exprs`].
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A constant of the expression's type (unused components are zero).
    Const([f32; 4]),
    /// The particle's attribute.
    Attr(Handle<Attribute>),
    /// A parameter's current value.
    Param(Handle<Param>),
    /// A value node's result (its expression is computed once, before).
    Value(Handle<ValueNode>),
    /// `time`, `dt` or `direction`.
    Builtin(Builtin),
    /// A random number in [0, 1); each site draws its own stream.
    Rand {
        /// The site's number: unique in the effect, births' sites first.
        site: u32,
    },
    /// A prefix operator applied to an operand.
    Unary(UnOp, Handle<Expr>),
    /// A binary operator; either operand may be a scalar widened to the
    /// other's width.
    Binary(BinOp, Handle<Expr>, Handle<Expr>),
    /// A built-in function and its arguments, in order.
    Call(Func, Vec<Handle<Expr>>),
    /// Components picked by index (0..4), as many as the type's width.
    Swizzle(Handle<Expr>, [u8; 4]),
    /// A vector built from scalars and vectors whose widths add up.
    Construct(Vec<Handle<Expr>>),
    /// `cond ? accept : reject`
    Select {
        /// A bool.
        cond: Handle<Expr>,
        /// The value when `cond` is true.
        accept: Handle<Expr>,
        /// The value when `cond` is false.
        reject: Handle<Expr>,
    },
}

/// One typed expression node.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    /// What it computes.
    pub kind: ExprKind,
    /// Its type, checked during lowering.
    pub ty: Ty,
    /// Where it is written in the file (inside an expression string: the
    /// characters of that part of the string; a default the file leaves
    /// out points at the node it belongs to).
    pub span: Span,
}

/// Why an effect needs (or does not need) stored state.
#[derive(Clone, Debug, PartialEq)]
pub enum Statefulness {
    /// Closed form from birth values: p0 + v0 t + a t²/2 (with drag: exponential).
    Stateless(ClosedForm),
    /// Simulated step by step from stored state.
    Stateful {
        /// Why, for `check`'s summary: usually the node that makes it so
        /// ("node `rock` (Collide) reacts to where the particle is").
        reason: String,
    },
}

/// The motion of a stateless particle: v' = accel - damping (v - target).
#[derive(Clone, Debug, PartialEq)]
pub struct ClosedForm {
    /// Sum of the constant accelerations (`Gravity`, `Force`), units/s².
    pub accel: [f32; 3],
    /// Sum of drag and wind coupling, 1/s.
    pub damping: f32,
    /// coupling-weighted wind velocity (coupling * wind), summed.
    pub wind_term: [f32; 3],
}

/// A checked effect: what its systems share, the systems, and where their
/// events go.
#[derive(Clone, Debug)]
pub struct Effect {
    /// The effect's `name`.
    pub name: String,
    /// Which form the file is written in (the one-system form's only
    /// system is named after the effect).
    pub form: Form,
    /// The random seed (default 0).
    pub seed: u32,
    /// Seconds per step, more than 0 and at most 1 (default 1/60).
    pub time_step: f32,
    /// The parameters, in file order, each with the ranges of the places
    /// in every system that read it (each system has them all too, with
    /// its own places' ranges).
    pub params: Vec<Param>,
    /// The systems, in file order.
    pub systems: Vec<System>,
    /// Every `SubEmitter` of the effect and where its records are in the
    /// `Events` buffer the systems share ([`link`]).
    pub events: EventLayout,
    /// The default camera, when the file gives one (`view: View(..)`).
    pub view: Option<View>,
    /// The picture's bloom, when the file asks for one.
    pub bloom: Option<Bloom>,
    /// The light that shades mesh particles and the colliders.
    pub light: Light,
}

impl Effect {
    /// The system called `name`, if there is one.
    pub fn system(&self, name: &str) -> Option<&System> {
        self.systems.iter().find(|s| s.name == name)
    }
}

/// One checked particle system of an effect.
#[derive(Clone, Debug)]
pub struct System {
    /// The system's name: its key in `systems`, or in the one-system form
    /// the effect's `name`.
    pub name: String,
    /// Most particles alive at once, 1 to 2^26.
    pub capacity: u32,
    /// How births find free slots (default `CpuHeap`).
    pub allocator: Allocator,
    /// One update pass or two (`passes`; default `Fused`).
    pub layout: PassLayout,
    /// The integration scheme (`integrate`; default `SemiImplicitEuler`).
    pub integrator: Integrator,
    /// The four built-ins (position, velocity, age, lifetime), then the
    /// author's in file order, then the hidden ones the system needs.
    pub attributes: Arena<Attribute>,
    /// The effect's parameters, in file order (every system has them all,
    /// each with the ranges of the places in this system that read it).
    pub params: Arena<Param>,
    /// The value nodes, each after the values it reads (unused ones too:
    /// lowered for their errors, then read by nothing).
    pub values: Arena<ValueNode>,
    /// Every expression node of the system.
    pub exprs: Arena<Expr>,
    /// The `Spawn` nodes, in file order.
    pub emitters: Vec<Emitter>,
    /// The triangles of the emitters with a `Mesh` shape, three `vec4`s
    /// each (the corners, in emitter space; the first's `w` is the
    /// cumulative share of the mesh's area up to and including this
    /// triangle, 1 at its last). The birth pass reads them as
    /// `spawn_meshes`.
    pub spawn_meshes: Vec<[f32; 4]>,
    /// The events this system's particles record: every `SubEmitter` of
    /// the effect whose parent this system is, in edge order.
    pub sub_emitters: Vec<SubEmitter>,
    /// What one of this system's event records holds, where (the parent's
    /// side of every `SubEmitter` whose parent it is).
    pub record: RecordLayout,
    /// This system's `SubEmitter` nodes: its births from events, in file
    /// order.
    pub event_births: Vec<EventBirth>,
    /// Operations in `update` order (velocity operations and death rules as
    /// listed); [`System::velocity_ops`] and [`System::kill_ops`] give each
    /// phase of the step, in that order.
    pub ops: Vec<Op>,
    /// How particles are ordered for drawing.
    pub sort: Sort,
    /// What the sort orders by (when `sort` is not `None`).
    pub sort_key: SortKey,
    /// How particles are drawn; `None`: the system only simulates.
    pub render: Option<Render>,
    /// Whether the system runs stateless, in closed form, and if not why.
    pub statefulness: Statefulness,
    /// Every emitter's lifetime can be computed on the CPU at birth and no
    /// operation changes age or lifetime: the CPU heap frees those slots on
    /// time, without a readback.
    pub cpu_lifetimes: bool,
    /// Some death is decided on the GPU (a kill other than by known age).
    pub gpu_deaths: bool,
    /// Names of movable colliders, by index.
    pub movable_colliders: Vec<String>,
    /// The system's neighbour grid and sums, when it has a `Neighbors`
    /// node.
    pub neighbors: Option<Neighbors>,
    /// What each value node reads, summarised once when it was lowered.
    pub summaries: walk::Summaries,
}

impl System {
    /// `soft: d` of the system's sprites, when they are soft.
    pub fn soft(&self) -> Option<f32> {
        self.render.as_ref().and_then(|r| r.soft)
    }

    /// The first attribute with this role, if the system has one.
    pub fn attr(&self, role: AttrRole) -> Option<Handle<Attribute>> {
        self.attributes.find(|a| a.role == role)
    }

    /// The attribute with this role, for roles known to exist: the four
    /// built-ins always do, a hidden role only when the effect needs it.
    ///
    /// Panics if there is none.
    pub fn builtin_attr(&self, role: AttrRole) -> Handle<Attribute> {
        self.attr(role)
            .expect("position, velocity, age and lifetime always exist")
    }

    /// Every expression a simulation step evaluates: the operations' and
    /// the sub-emitters' `when`.
    pub fn step_roots(&self) -> Vec<Handle<Expr>> {
        self.ops
            .iter()
            .flat_map(|o| self.op_exprs(o))
            .chain(self.sub_emitters.iter().filter_map(|s| s.when))
            .collect()
    }

    /// The bit of the `Collide` operation `name` in the hidden `contacts`
    /// attribute: its place among the colliders `SubEmitter`s name, in
    /// their order. `None` when no contact event names it.
    pub fn contact_bit(&self, name: &str) -> Option<u32> {
        let mut seen: Vec<&str> = Vec::new();
        for s in &self.sub_emitters {
            if let Trigger::Contact { collider } = &s.on
                && !seen.contains(&collider.as_str())
            {
                seen.push(collider);
            }
        }
        seen.iter().position(|c| *c == name).map(|i| i as u32)
    }

    /// The velocity operations (forces, `Set`, collisions), in `update`
    /// order.
    pub fn velocity_ops(&self) -> impl Iterator<Item = &Op> {
        self.ops.iter().filter(|o| !o.kind.is_kill())
    }

    /// The mesh colliders in op order: their maps are numbered in this
    /// order (`depth_map_0` ..), each collider's maps in its list's order.
    pub fn mesh_colliders(&self) -> impl Iterator<Item = &MeshShape> {
        self.ops.iter().filter_map(|o| match &o.kind {
            OpKind::Collide(Collide {
                shape: Shape::Mesh(m),
                ..
            }) => Some(&**m),
            _ => None,
        })
    }

    /// Whether some mesh collider reads the normal-index texture (the
    /// update pass binds it, the runtime creates it).
    pub fn uses_normal_table(&self) -> bool {
        self.mesh_colliders().any(MeshShape::reads_normal_table)
    }

    /// Every depth map of the system, numbered as the update pass binds them.
    pub fn depth_maps(&self) -> Vec<crate::depthmap::MapSpec> {
        self.mesh_colliders()
            .flat_map(|m| m.maps.iter().copied())
            .collect()
    }

    /// The death rules, in `update` order.
    pub fn kill_ops(&self) -> impl Iterator<Item = &Op> {
        self.ops.iter().filter(|o| o.kind.is_kill())
    }

    /// Whether some operation is `Kill(Age)`.
    pub fn has_kill_age(&self) -> bool {
        self.ops
            .iter()
            .any(|o| matches!(o.kind, OpKind::Kill(KillRule::Age)))
    }

    /// Whether the system runs in closed form, without a simulation pass.
    pub fn is_stateless(&self) -> bool {
        matches!(self.statefulness, Statefulness::Stateless(_))
    }

    /// Whether any expression reachable from `root` draws random numbers.
    pub fn uses_random(&self, root: Handle<Expr>) -> bool {
        self.reads(&[root]).random
    }

    /// What `roots` read through value nodes: the value nodes in the order
    /// to compute them, attributes, random numbers (see [`walk::Reads`]).
    pub fn reads(&self, roots: &[Handle<Expr>]) -> walk::Reads {
        self.summaries.reads(&self.exprs, roots)
    }

    /// The value nodes `roots` read, each after the values it reads, each once.
    pub fn value_order(&self, roots: &[Handle<Expr>]) -> Vec<Handle<ValueNode>> {
        self.reads(roots).values
    }

    /// The attributes value node `v` reads, through the values it reads too.
    pub fn value_reads(&self, v: Handle<ValueNode>) -> &[Handle<Attribute>] {
        self.summaries.attrs(v)
    }

    /// Calls `f` once on every expression reachable from `root`, value
    /// nodes included (each entered once).
    pub fn visit(&self, root: Handle<Expr>, f: &mut impl FnMut(&Expr)) {
        walk::each(&self.exprs, &self.values, &[root], f);
    }

    /// Every expression an operation reads directly.
    pub fn op_exprs(&self, op: &Op) -> Vec<Handle<Expr>> {
        match &op.kind {
            OpKind::Accelerate(e) | OpKind::Drag(e) => vec![*e],
            OpKind::Wind { velocity, coupling } => vec![*velocity, *coupling],
            OpKind::Attractor {
                center, strength, ..
            } => vec![*center, *strength],
            OpKind::Vortex {
                center,
                strength,
                pull,
                ..
            } => {
                let mut v = vec![*center, *strength];
                v.extend(pull);
                v
            }
            OpKind::Turbulence { strength, .. } => vec![*strength],
            OpKind::Set { value, .. } => vec![*value],
            OpKind::Collide(_) => vec![],
            OpKind::Kill(KillRule::SpeedBelow(e)) | OpKind::Kill(KillRule::When(e)) => vec![*e],
            OpKind::Kill(_) => vec![],
        }
    }
}
