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
//! reads, which bounds every recursive walk over the IR. What expressions read is answered by [`walk`], once per node.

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
    F32,
    Vec2,
    Vec3,
    Vec4,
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

    pub fn vector(width: usize) -> Ty {
        match width {
            1 => Ty::F32,
            2 => Ty::Vec2,
            3 => Ty::Vec3,
            _ => Ty::Vec4,
        }
    }

    pub fn is_numeric(self) -> bool {
        self != Ty::Bool
    }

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
    Position,
    Velocity,
    Age,
    Lifetime,
    /// Declared by the author.
    Author,
    /// Hidden: a per-particle random stream id (only when updates use random numbers).
    RandomId,
    /// Hidden: 1.0 once a `Stick` collider caught the particle.
    Stuck,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Attribute {
    pub name: String,
    pub ty: Ty,
    pub role: AttrRole,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    pub name: String,
    pub ty: Ty,
    pub default: [f32; 4],
    /// Declared as `Color(..)`: a UI would show a colour picker.
    pub color: bool,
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
    /// Why `v` is outside the range, or `None` inside it.
    pub fn check(&self, v: f32) -> Option<String> {
        (!(self.min..=self.max).contains(&v)).then(|| {
            let range = if self.max == f32::MAX {
                format!("{} or more", self.min)
            } else {
                format!("{} to {}", self.min, self.max)
            };
            format!("{v} is outside {range}, which {} takes", self.place)
        })
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct ValueNode {
    pub name: String,
    pub expr: Handle<Expr>,
    pub span: Span,
}

/// Values known without a particle: only meaningful in some contexts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Builtin {
    /// Seconds since the effect started.
    Time,
    /// This step's time step.
    Dt,
    /// The emitter shape's direction at the birth point (birth only).
    Direction,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UnOp {
    Neg,
    Not,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    /// Truncated remainder, as WGSL's `%`.
    Rem,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    And,
    Or,
}

impl BinOp {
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
    Abs,
    Sign,
    Floor,
    Ceil,
    Fract,
    Round,
    Sqrt,
    InverseSqrt,
    Exp,
    Exp2,
    Log,
    Log2,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Saturate,
    Normalize,
    Min,
    Max,
    Pow,
    Step,
    Atan2,
    /// Floored modulo: x - y * floor(x / y).
    Mod,
    Clamp,
    Mix,
    Smoothstep,
    Length,
    Distance,
    Dot,
    Cross,
    Reflect,
    /// Value noise in [-1, 1] at a point.
    Noise,
    /// Curl of a noise potential at a point.
    Curl,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A constant of the expression's type (unused components are zero).
    Const([f32; 4]),
    Attr(Handle<Attribute>),
    Param(Handle<Param>),
    Value(Handle<ValueNode>),
    Builtin(Builtin),
    /// A random number in [0, 1); each site draws its own stream.
    Rand {
        site: u32,
    },
    Unary(UnOp, Handle<Expr>),
    Binary(BinOp, Handle<Expr>, Handle<Expr>),
    Call(Func, Vec<Handle<Expr>>),
    /// Components picked by index (0..4), as many as the type's width.
    Swizzle(Handle<Expr>, [u8; 4]),
    /// A vector built from scalars and vectors whose widths add up.
    Construct(Vec<Handle<Expr>>),
    /// `cond ? accept : reject`
    Select {
        cond: Handle<Expr>,
        accept: Handle<Expr>,
        reject: Handle<Expr>,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub ty: Ty,
    pub span: Span,
}

/// Where an emitter puts newborn particles, in emitter space.
#[derive(Clone, Debug, PartialEq)]
pub enum SpawnShape {
    Point {
        at: [f32; 3],
    },
    Sphere {
        center: [f32; 3],
        radius: f32,
        surface: bool,
    },
    Box {
        center: [f32; 3],
        half: [f32; 3],
    },
    Disc {
        center: [f32; 3],
        normal: [f32; 3],
        radius: f32,
    },
    Cone {
        apex: [f32; 3],
        axis: [f32; 3],
        /// Half-angle in radians.
        angle: f32,
        radius: f32,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub enum Rate {
    Const(f32),
    Param(Handle<Param>),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Burst {
    pub at: f32,
    pub count: u32,
    pub every: Option<f32>,
    pub times: Option<u32>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Emitter {
    pub name: String,
    pub span: Span,
    pub rate: Option<Rate>,
    pub bursts: Vec<Burst>,
    pub shape: SpawnShape,
    /// Initial values in the order they must be computed.
    pub init: Vec<(Handle<Attribute>, Handle<Expr>)>,
}

/// A collider or volume shape, in its own space.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Plane {
        normal: [f32; 3],
        offset: f32,
    },
    Sphere {
        center: [f32; 3],
        radius: f32,
        inside: bool,
    },
    Box {
        center: [f32; 3],
        half: [f32; 3],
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
    pub placement: crate::mesh::Placement,
    pub mesh: crate::mesh::Mesh,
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

#[derive(Clone, Debug, PartialEq)]
pub struct Collide {
    pub shape: Shape,
    pub restitution: f32,
    pub friction: f32,
    pub contact: Contact,
    pub radius: f32,
    /// Index into the effect's movable colliders, when the app moves it.
    pub movable: Option<u32>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum KillRule {
    Age,
    /// Dies when outside (`inside == false`) or inside the volume.
    Volume {
        shape: Shape,
        inside: bool,
    },
    SpeedBelow(Handle<Expr>),
    When(Handle<Expr>),
}

#[derive(Clone, Debug, PartialEq)]
pub enum OpKind {
    /// velocity += a * dt (gravity, custom forces).
    Accelerate(Handle<Expr>),
    /// velocity *= exp(-k dt).
    Drag(Handle<Expr>),
    /// velocity relaxes toward `velocity` at rate `coupling`.
    Wind {
        velocity: Handle<Expr>,
        coupling: Handle<Expr>,
    },
    Attractor {
        center: Handle<Expr>,
        strength: Handle<Expr>,
        falloff: Falloff,
        radius: Option<f32>,
    },
    Vortex {
        center: Handle<Expr>,
        axis: [f32; 3],
        strength: Handle<Expr>,
        falloff: Falloff,
        radius: Option<f32>,
        pull: Option<Handle<Expr>>,
    },
    Turbulence {
        strength: Handle<Expr>,
        scale: f32,
        noise: NoiseKind,
        speed: f32,
    },
    Set {
        attr: Handle<Attribute>,
        value: Handle<Expr>,
    },
    Collide(Collide),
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

    pub fn is_kill(&self) -> bool {
        matches!(self, OpKind::Kill(_))
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Op {
    /// The node's name in the file.
    pub name: String,
    pub kind_name: &'static str,
    pub span: Span,
    pub kind: OpKind,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Sort {
    None,
    OddEvenMerge { passes_per_frame: u32 },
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

#[derive(Clone, Debug, PartialEq)]
pub struct Render {
    pub size: Handle<Expr>,
    pub color: Handle<Expr>,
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
    pub eye: [f32; 3],
    pub target: [f32; 3],
    /// Vertical field of view, in degrees.
    pub fov_degrees: f32,
}

/// Why an effect needs (or does not need) stored state.
#[derive(Clone, Debug, PartialEq)]
pub enum Statefulness {
    /// Closed form from birth values: p0 + v0 t + a t²/2 (with drag: exponential).
    Stateless(ClosedForm),
    Stateful {
        reason: String,
    },
}

/// The motion of a stateless particle: v' = accel - damping (v - target).
#[derive(Clone, Debug, PartialEq)]
pub struct ClosedForm {
    pub accel: [f32; 3],
    /// Sum of drag and wind coupling, 1/s.
    pub damping: f32,
    /// coupling-weighted wind velocity (coupling * wind), summed.
    pub wind_term: [f32; 3],
}

/// A checked effect.
#[derive(Clone, Debug)]
pub struct Effect {
    pub name: String,
    pub capacity: u32,
    pub seed: u32,
    pub time_step: f32,
    pub allocator: Allocator,
    pub layout: PassLayout,
    pub integrator: Integrator,
    pub attributes: Arena<Attribute>,
    pub params: Arena<Param>,
    pub values: Arena<ValueNode>,
    pub exprs: Arena<Expr>,
    pub emitters: Vec<Emitter>,
    /// Operations in `update` order (velocity operations and death rules as
    /// listed); [`Effect::velocity_ops`] and [`Effect::kill_ops`] give each
    /// phase of the step, in that order.
    pub ops: Vec<Op>,
    pub sort: Sort,
    /// What the sort orders by (when `sort` is not `None`).
    pub sort_key: SortKey,
    pub render: Option<Render>,
    /// The default camera, when the file gives one (`view: View(..)`).
    pub view: Option<View>,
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
    pub fn attr(&self, role: AttrRole) -> Option<Handle<Attribute>> {
        self.attributes.find(|a| a.role == role)
    }

    pub fn builtin_attr(&self, role: AttrRole) -> Handle<Attribute> {
        self.attr(role)
            .expect("position, velocity, age and lifetime always exist")
    }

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

    pub fn kill_ops(&self) -> impl Iterator<Item = &Op> {
        self.ops.iter().filter(|o| o.kind.is_kill())
    }

    pub fn has_kill_age(&self) -> bool {
        self.ops
            .iter()
            .any(|o| matches!(o.kind, OpKind::Kill(KillRule::Age)))
    }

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
