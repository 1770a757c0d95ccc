//! The effect IR: a checked, resolved graph with the order of operations
//! made explicit.
//!
//! [`lower`] turns the file-format types of [`crate::effect`] into an
//! [`Effect`]: names are resolved to typed [`Handle`]s, expressions are
//! parsed and type-checked, value nodes are checked for cycles, nodes nothing
//! uses are dropped (with a warning), constants are folded, and every update
//! operation has its place in the step. The IR never sees serde types and
//! never produces text: [`crate::codegen`] reads it to write WGSL.
//!
//! The order within one step, which every pass layout keeps:
//! 1. birth (emitters run their shape and `init`),
//! 2. velocity operations (forces, `Set`, collisions) in `update` order,
//! 3. integration (`integrate`), age += dt,
//! 4. death rules (`Kill`) in `update` order.
//!
//! Value nodes only read value nodes before them in [`Effect::values`], and
//! none nests deeper than [`MAX_NESTING`] levels counting the values it
//! reads, which bounds every recursive walk over the IR. What expressions
//! read is answered by [`walk`], once per node.

pub mod arena;
pub mod eval;
pub mod expr;
mod lower;
pub mod walk;

pub use arena::{Arena, Handle};
pub use lower::lower;

use crate::diag::Span;
pub use crate::effect::{Allocator, Blend, Contact, Falloff, Integrator, NoiseKind, PassLayout};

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
}

/// What an expression node computes. Operands are handles into
/// [`Effect::exprs`].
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

/// Where an emitter puts newborn particles, in emitter space.
#[derive(Clone, Debug, PartialEq)]
pub enum SpawnShape {
    /// Every newborn at one point; `direction` is random.
    Point {
        /// The point.
        at: [f32; 3],
    },
    /// In a ball or on its surface; `direction` points outward.
    Sphere {
        /// The centre.
        center: [f32; 3],
        /// The radius, more than 0.
        radius: f32,
        /// On the surface only, rather than anywhere inside.
        surface: bool,
    },
    /// Anywhere in an axis-aligned box; `direction` points outward.
    Box {
        /// The centre.
        center: [f32; 3],
        /// Half the size along x, y and z, each 0 or more.
        half: [f32; 3],
    },
    /// Anywhere on a disc; `direction` is its normal.
    Disc {
        /// The centre.
        center: [f32; 3],
        /// The unit normal.
        normal: [f32; 3],
        /// The radius, more than 0.
        radius: f32,
    },
    /// On a disc of `radius` at the apex, across the axis; `direction` is
    /// sampled within the half-angle about the axis.
    Cone {
        /// The tip.
        apex: [f32; 3],
        /// The unit direction it opens along.
        axis: [f32; 3],
        /// Half-angle in radians.
        angle: f32,
        /// Radius of the opening at the apex (0: a point).
        radius: f32,
    },
}

/// An emitter's continuous rate, in particles per second (0 or more).
#[derive(Clone, Debug, PartialEq)]
pub enum Rate {
    /// A rate fixed in the file.
    Const(f32),
    /// An f32 parameter, read each step; its [`Param::ranges`] hold "0 or
    /// more".
    Param(Handle<Param>),
}

/// Particles born at once, once or repeatedly.
#[derive(Clone, Debug, PartialEq)]
pub struct Burst {
    /// Seconds after the effect starts, 0 or more.
    pub at: f32,
    /// Particles per burst, 1 to 2^26.
    pub count: u32,
    /// Repeat period in seconds (more than 0); `None`: once.
    pub every: Option<f32>,
    /// How many bursts in all when repeating; `None`: without end.
    pub times: Option<u32>,
}

/// A `Spawn` node: when particles are born, where, and their initial
/// values.
#[derive(Clone, Debug, PartialEq)]
pub struct Emitter {
    /// The node's name in `nodes` (also how an app moves it).
    pub name: String,
    /// The node's name in `nodes`.
    pub span: Span,
    /// The continuous rate; `None` when only `bursts` spawn.
    pub rate: Option<Rate>,
    /// Bursts, in the order written.
    pub bursts: Vec<Burst>,
    /// Where newborns are placed, in emitter space.
    pub shape: SpawnShape,
    /// Initial values in the order they must be computed.
    pub init: Vec<(Handle<Attribute>, Handle<Expr>)>,
}

/// A collider or volume shape, in its own space.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// The plane dot(p, normal) = offset, solid on the side opposite the
    /// normal.
    Plane {
        /// Unit normal, pointing to the free side.
        normal: [f32; 3],
        /// Distance of the plane from the origin along the normal.
        offset: f32,
    },
    /// A sphere.
    Sphere {
        /// The centre.
        center: [f32; 3],
        /// The radius, more than 0.
        radius: f32,
        /// A container: particles are kept inside (colliders only).
        inside: bool,
    },
    /// An axis-aligned box.
    Box {
        /// The centre.
        center: [f32; 3],
        /// Half the size along x, y and z, each more than 0.
        half: [f32; 3],
        /// A container: particles are kept inside (colliders only).
        inside: bool,
    },
    /// A triangle mesh captured in depth maps.
    Mesh(Box<MeshShape>),
}

/// A mesh collider: the mesh loaded at compile time (placement applied, so
/// in the collider's own space) and the maps it is baked into.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshShape {
    /// The file as written in the effect.
    pub file: String,
    /// The `scale`, `rotate` and `translate` the effect gives it (already
    /// applied to `mesh`).
    pub placement: crate::mesh::Placement,
    /// The triangles, placed.
    pub mesh: crate::mesh::Mesh,
    /// Its depth maps, in the order listed (or the three of `Auto`).
    pub maps: Vec<crate::depthmap::MapSpec>,
    /// How the normals of its `Fixed8` and `Fixed16` maps are decoded.
    pub normals: crate::depthmap::Normals,
}

impl MeshShape {
    /// Whether its lookup reads the normal-index texture: `normals: Table`
    /// and a map that stores normal codes (not `Float`).
    pub fn reads_normal_table(&self) -> bool {
        self.normals == crate::depthmap::Normals::Table
            && self
                .maps
                .iter()
                .any(|m| m.format() != crate::depthmap::Format::Float)
    }
}

/// A `Collide` node: tests the predicted position x + v dt against the
/// shape and responds on contact.
#[derive(Clone, Debug, PartialEq)]
pub struct Collide {
    /// The collider, in its own space (moved by the app when movable).
    pub shape: Shape,
    /// Share of the normal speed kept on a bounce, 0 to 1 (default 0.5).
    pub restitution: f32,
    /// Share of the tangential speed lost on contact, 0 to 1 (default 0).
    pub friction: f32,
    /// Bounce, stick or kill (`on_contact`).
    pub contact: Contact,
    /// Particle radius kept off the surface, 0 or more, world units.
    pub radius: f32,
    /// Index into the effect's movable colliders, when the app moves it.
    pub movable: Option<u32>,
}

/// A death rule (`Kill(..)`), checked after integration.
#[derive(Clone, Debug, PartialEq)]
pub enum KillRule {
    /// Dies when age passes lifetime.
    Age,
    /// Dies when outside (`inside == false`) or inside the volume.
    Volume {
        /// A `Box` or `Sphere`; its own `inside` flag is always false.
        shape: Shape,
        /// `Kill(Inside(..))` rather than `Kill(Outside(..))`.
        inside: bool,
    },
    /// Dies when length(velocity) is below this f32.
    SpeedBelow(Handle<Expr>),
    /// Dies when this bool expression is true.
    When(Handle<Expr>),
}

/// What an operation node does each step.
#[derive(Clone, Debug, PartialEq)]
pub enum OpKind {
    /// velocity += a * dt (gravity, custom forces).
    Accelerate(Handle<Expr>),
    /// velocity *= exp(-k dt).
    Drag(Handle<Expr>),
    /// velocity relaxes toward `velocity` at rate `coupling`.
    Wind {
        /// The wind's velocity, a vec3 in units/s.
        velocity: Handle<Expr>,
        /// How fast velocity relaxes toward it, an f32 in 1/s.
        coupling: Handle<Expr>,
    },
    /// Acceleration toward `center` of strength times the falloff of the
    /// distance (negative strength repels).
    Attractor {
        /// The point, a vec3.
        center: Handle<Expr>,
        /// Acceleration at unit distance, an f32.
        strength: Handle<Expr>,
        /// How strength falls with distance (default `InverseSquare`).
        falloff: Falloff,
        /// No effect at this distance or beyond; `None`: everywhere.
        radius: Option<f32>,
    },
    /// Acceleration around an axis through `center`, and optionally toward
    /// it.
    Vortex {
        /// A point on the axis, a vec3.
        center: Handle<Expr>,
        /// The unit axis.
        axis: [f32; 3],
        /// Tangential acceleration at unit distance from the axis, an f32.
        strength: Handle<Expr>,
        /// How strength falls with distance from the axis (default
        /// `Constant`).
        falloff: Falloff,
        /// No effect this far from the axis or farther; `None`: everywhere.
        radius: Option<f32>,
        /// Acceleration toward the axis, an f32 (negative pushes away).
        pull: Option<Handle<Expr>>,
    },
    /// Acceleration from a noise field sampled at position / scale.
    Turbulence {
        /// Scales the noise into an acceleration, an f32.
        strength: Handle<Expr>,
        /// Size of the swirls in world units, more than 0.
        scale: f32,
        /// Curl or value noise.
        noise: NoiseKind,
        /// Drift of the field along y, units per second.
        speed: f32,
    },
    /// Writes an attribute.
    Set {
        /// The attribute written (velocity and position included).
        attr: Handle<Attribute>,
        /// Its new value, of its type.
        value: Handle<Expr>,
    },
    /// A collision.
    Collide(Collide),
    /// A death rule (runs in the death phase, after integration).
    Kill(KillRule),
}

impl OpKind {
    /// Forces that add an acceleration (used for the Verlet start).
    pub fn is_acceleration(&self) -> bool {
        matches!(
            self,
            OpKind::Accelerate(_)
                | OpKind::Attractor { .. }
                | OpKind::Vortex { .. }
                | OpKind::Turbulence { .. }
        )
    }

    /// Whether this is a death rule (the death phase) rather than a
    /// velocity operation.
    pub fn is_kill(&self) -> bool {
        matches!(self, OpKind::Kill(_))
    }
}

/// One operation node listed in `update`.
#[derive(Clone, Debug, PartialEq)]
pub struct Op {
    /// The node's name in the file.
    pub name: String,
    /// The node kind as written (`"Gravity"`, `"Collide"`, ..), for
    /// messages.
    pub kind_name: &'static str,
    /// The node's name in `nodes`.
    pub span: Span,
    /// What it does.
    pub kind: OpKind,
}

/// How particles are ordered for drawing (`sort`).
#[derive(Clone, Debug, PartialEq)]
pub enum Sort {
    /// Not sorted: drawn in slot order.
    None,
    /// Batcher's odd-even merge network, a few passes a frame, continuing
    /// where the last frame stopped.
    OddEvenMerge {
        /// Network passes each frame, 1 to 1024.
        passes_per_frame: u32,
    },
    /// The whole network every frame.
    Full,
}

/// What the sort orders by: the largest key is drawn first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SortKey {
    /// The distance to the camera (back to front).
    #[default]
    Distance,
    /// The author's f32 expression (`key: "age"`), no randomness.
    Expr(Handle<Expr>),
}

/// How the particles are drawn: one camera-facing sprite each.
#[derive(Clone, Debug, PartialEq)]
pub struct Render {
    /// Half the sprite's width in world units, an f32 (default 0.05).
    pub size: Handle<Expr>,
    /// Straight RGBA colour, a vec4 (default opaque white).
    pub color: Handle<Expr>,
    /// How sprites composite (default `Alpha`).
    pub blend: Blend,
    /// `texture:`, when given: the file the sprites sample.
    pub texture: Option<SpriteTexture>,
}

/// A sprite texture: the path as written, the asset name it resolved to
/// (against the effect file's folder) and the bytes read. Lowering checks
/// they start with the PNG signature; the renderer decodes them (the
/// `images` feature).
#[derive(Clone, Debug, PartialEq)]
pub struct SpriteTexture {
    /// The path as the effect writes it.
    pub written: String,
    /// The asset name it resolved to ([`crate::assets::resolve`]).
    pub name: String,
    /// The file's bytes, as the asset source gave them.
    pub bytes: crate::assets::AssetBytes,
    /// Where the effect names it.
    pub span: crate::diag::Span,
}

/// The effect's default camera, as the file states it (checked: `eye` and
/// `target` differ, the field of view is inside (0, 180) degrees).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Where the camera is.
    pub eye: [f32; 3],
    /// The point it looks at.
    pub target: [f32; 3],
    /// Vertical field of view, in degrees.
    pub fov_degrees: f32,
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

/// A checked effect.
#[derive(Clone, Debug)]
pub struct Effect {
    /// The effect's `name`.
    pub name: String,
    /// Most particles alive at once, 1 to 2^26.
    pub capacity: u32,
    /// The random seed (default 0).
    pub seed: u32,
    /// Seconds per step, more than 0 and at most 1 (default 1/60).
    pub time_step: f32,
    /// How births find free slots (default `CpuHeap`).
    pub allocator: Allocator,
    /// One update pass or two (`passes`; default `Fused`).
    pub layout: PassLayout,
    /// The integration scheme (`integrate`; default `SemiImplicitEuler`).
    pub integrator: Integrator,
    /// The four built-ins (position, velocity, age, lifetime), then the
    /// author's in file order, then the hidden ones the effect needs.
    pub attributes: Arena<Attribute>,
    /// The parameters, in file order.
    pub params: Arena<Param>,
    /// The value nodes, each after the values it reads (unused ones too:
    /// lowered for their errors, then read by nothing).
    pub values: Arena<ValueNode>,
    /// Every expression node of the effect.
    pub exprs: Arena<Expr>,
    /// The `Spawn` nodes, in file order.
    pub emitters: Vec<Emitter>,
    /// Operations in `update` order (velocity operations and death rules as
    /// listed); [`Effect::velocity_ops`] and [`Effect::kill_ops`] give each
    /// phase of the step, in that order.
    pub ops: Vec<Op>,
    /// How particles are ordered for drawing.
    pub sort: Sort,
    /// What the sort orders by (when `sort` is not `None`).
    pub sort_key: SortKey,
    /// How particles are drawn; `None`: the effect only simulates.
    pub render: Option<Render>,
    /// The default camera, when the file gives one (`view: View(..)`).
    pub view: Option<View>,
    /// Whether the effect runs stateless, in closed form, and if not why.
    pub statefulness: Statefulness,
    /// Every emitter's lifetime can be computed on the CPU at birth and no
    /// operation changes age or lifetime: the CPU heap frees those slots on
    /// time, without a readback.
    pub cpu_lifetimes: bool,
    /// Some death is decided on the GPU (a kill other than by known age).
    pub gpu_deaths: bool,
    /// Names of movable colliders, by index.
    pub movable_colliders: Vec<String>,
    /// What each value node reads, summarised once when it was lowered.
    pub summaries: walk::Summaries,
}

impl Effect {
    /// The first attribute with this role, if the effect has one.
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

    /// Every depth map of the effect, numbered as the update pass binds them.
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

    /// Whether the effect runs in closed form, without a simulation pass.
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
