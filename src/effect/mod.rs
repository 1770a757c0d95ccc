//! The effect file format: serde types of `pipelines/*.ron`, nothing more.
//!
//! These types mirror the text an author writes, with [`Spanned`] wherever a
//! later stage may need to point back at it (names, references, numbers that
//! have a valid range). They hold no meaning beyond the syntax: references
//! are unresolved strings, expressions are unparsed text, and no value has
//! been range-checked yet. [`crate::ir`] does all of that.
//!
//! The README documents every node; keep it in step with this file. The
//! types are split by concern: this file the effect and its nodes,
//! `collide.rs` the colliders and their depth maps, `input.rs` the forms
//! a node's input may take, `neighbors.rs` the nodes of the neighbour
//! grid.

mod collide;
pub mod de;
mod form;
mod input;
mod neighbors;
pub mod spanned;
pub mod tree;

pub use collide::*;
pub use input::*;
pub use neighbors::*;

use std::fmt;
use std::marker::PhantomData;

use serde::Deserialize;
use serde::de::{
    self as sd, Deserializer, EnumAccess, MapAccess, SeqAccess, VariantAccess, Visitor,
};

use crate::diag::{Diagnostic, SourceFile};
pub use spanned::Spanned;

/// Reads an effect from its text: RON syntax, then the format's types.
///
/// Fails with the first problem found, at its place in `file`: a syntax
/// error, a NaN, an infinity or a number too large for an f32 anywhere in
/// the file, a value of the wrong shape (an unknown node kind or field,
/// a missing required field), a system's field at the top level of a
/// file with `systems`, an empty `systems`, or a system or node name used
/// twice. Nothing is resolved or range-checked here.
pub fn parse(file: &SourceFile) -> Result<Effect, Diagnostic> {
    let tree = tree::parse(file.text())?;
    reject_non_finite(&tree)?;
    form::effect(&tree)
}

/// NaN and infinities are never meaningful in an effect; catching them on
/// the tree reports them for every field at once, at the number itself.
fn reject_non_finite(v: &tree::Value) -> Result<(), Diagnostic> {
    use tree::{Body, Kind};
    match &v.kind {
        Kind::Float(f) if !f.is_finite() => Err(Diagnostic::error(
            v.span,
            format!("`{f}` is not a finite number"),
        )
        .with_label("NaN and infinity are not allowed in an effect")),
        // Everything is f32 on the GPU; a larger number would become infinity.
        Kind::Float(f) if (*f as f32).is_infinite() => Err(Diagnostic::error(
            v.span,
            format!("`{f:e}` is too large for a 32-bit float"),
        )
        .with_label(format!("the largest is about {:.1e}", f32::MAX))),
        Kind::List(items) | Kind::Tuple(items) => items.iter().try_for_each(reject_non_finite),
        Kind::Struct(fields)
        | Kind::Named {
            body: Body::Struct(fields),
            ..
        } => fields.iter().try_for_each(|f| reject_non_finite(&f.value)),
        Kind::Named {
            body: Body::Tuple(items),
            ..
        } => items.iter().try_for_each(reject_non_finite),
        Kind::Map(entries) => entries.iter().try_for_each(|(k, v)| {
            reject_non_finite(k)?;
            reject_non_finite(v)
        }),
        _ => Ok(()),
    }
}

/// A name as written in the file (a node, attribute or parameter name, a
/// reference, an expression string), with its span.
pub type Name = Spanned<String>;
/// A number as written in the file, with its span (range-checked later).
pub type Num = Spanned<f64>;
/// A constant vector `(x, y, z)` as written in the file, with its span.
pub type V3 = Spanned<[f64; 3]>;

/// A whole effect: what its systems share and the systems, in file
/// order. The file writes it in one of two forms ([`Form`]); both parse to
/// this, so [`System`] is the only per-system type.
#[derive(Debug, Clone)]
pub struct Effect {
    /// The settings every system shares (name, seed, time step,
    /// parameters, view, bloom).
    pub shared: Shared,
    /// The systems in file order: one in the one-system form.
    pub systems: Vec<NamedSystem>,
    /// Which form the file is written in.
    pub form: Form,
}

/// The two ways a file writes an effect.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// The system's fields at the top level, beside the shared ones:
    /// sugar for `systems` with one entry named after the effect.
    OneSystem,
    /// `systems: { "name": System(..), .. }`.
    Systems,
}

/// `Effect(name: .., seed: .., params: {..}, ..)`: the fields of an effect
/// file that belong to the effect as a whole, whichever its form.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename = "Effect", deny_unknown_fields)]
pub struct Shared {
    /// `name`: the effect's name (`build` names its files after it); must
    /// not be empty.
    pub name: Name,
    /// `seed`: the random seed, 0 to 2^32-1 (default 0).
    pub seed: Option<Spanned<i64>>,
    /// Fixed simulation step in seconds, more than 0 and at most 1
    /// (default 1/60).
    pub time_step: Option<Num>,
    /// `params`: uniforms an app or `--set` changes without recompiling,
    /// each with its type and default value.
    #[serde(default)]
    pub params: Entries<Name, Spanned<ParamValue>>,
    /// The default camera for pictures and the window.
    pub view: Option<Spanned<View>>,
    /// `bloom`: bright light blurred and added back before the tone map
    /// (default: none).
    pub bloom: Option<Spanned<Bloom>>,
    /// `light`: the one directional light (plus ambient) that shades mesh
    /// particles and the colliders (default: from above, a little in
    /// front and to the right, ambient 0.35).
    pub light: Option<Spanned<Light>>,
}

/// `Light(direction: (x, y, z), ambient: a)`: a directional light.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Light {
    /// Towards the light (normalised; must not be zero).
    pub direction: V3,
    /// 0 to 1 (default 0.35): the share of light a surface facing away
    /// still gets.
    pub ambient: Option<Num>,
}

/// `System(capacity: .., nodes: {..}, update: [..], render: ..)`: one
/// particle system, an entry of `systems` or, in the one-system form, the
/// effect's own top-level fields.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct System {
    /// Most particles of this system alive at once, 1 to 2^26 (the device
    /// may allow fewer).
    pub capacity: Spanned<i64>,
    /// `allocator`: how dead slots are found for births (default
    /// `CpuHeap`).
    pub allocator: Option<Spanned<Allocator>>,
    /// `passes`: one update pass or the paper's two (default `Fused`).
    pub passes: Option<Spanned<PassLayout>>,
    /// `integrate`: the integration scheme (default `SemiImplicitEuler`).
    pub integrate: Option<Spanned<Integrator>>,
    /// `attributes`: the author's per-particle attributes and their types,
    /// besides the built-in `position`, `velocity`, `age` and `lifetime`.
    #[serde(default)]
    pub attributes: Entries<Name, Spanned<AttrType>>,
    /// `nodes`: the graph, by node name (names are unique in the whole
    /// effect).
    #[serde(default)]
    pub nodes: Entries<Name, Spanned<Node>>,
    /// `update`: the operation nodes each step runs, by name, in order
    /// (emitters and values are not listed).
    #[serde(default)]
    pub update: Vec<Name>,
    /// `sort`: back-to-front ordering for drawing (default none).
    pub sort: Option<Spanned<Sort>>,
    /// `render`: how particles are drawn (default: not drawn).
    pub render: Option<Spanned<Render>>,
}

/// One system of an effect and its name: its key in `systems`, or in the
/// one-system form the effect's `name`.
#[derive(Debug, Clone)]
pub struct NamedSystem {
    /// The name, where it is written.
    pub name: Name,
    /// The system's fields.
    pub system: System,
}

impl Effect {
    /// The system called `name`, if there is one.
    pub fn system(&self, name: &str) -> Option<&NamedSystem> {
        self.systems.iter().find(|s| s.name.value == name)
    }
}

/// `Bloom(threshold: .., strength: .., radius: ..)`: the light of the HDR
/// picture above `threshold` (brightest channel, linear) is blurred with a
/// Gaussian of standard deviation `radius` (a fraction of the picture's
/// height) and added back `strength` times. Every field is optional.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bloom {
    /// At least 0 (default 0.8): light below it does not bloom.
    pub threshold: Option<Num>,
    /// At least 0 (default 0.6): how much of the blurred light is added.
    pub strength: Option<Num>,
    /// More than 0, at most 0.25 (default 0.02): the blur's standard
    /// deviation as a fraction of the picture's height.
    pub radius: Option<Num>,
}

/// `View(eye: (x, y, z), target: (x, y, z), fov: degrees)`: a camera at
/// `eye` looking at `target`, with a vertical field of view in degrees.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct View {
    /// Where the camera is, in world units.
    pub eye: V3,
    /// The point it looks at; must differ from `eye`.
    pub target: V3,
    /// Vertical field of view in degrees, strictly between 0 and 180.
    pub fov: Num,
}

/// `allocator`: where births find free particle slots.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum Allocator {
    /// The paper's: a CPU heap of free slots, lowest first.
    CpuHeap,
    /// An atomic counter and dead-index stack on the GPU: no CPU round
    /// trip, but slots follow GPU thread order, so two runs may place the
    /// same particles in different slots.
    GpuFreeList,
}

/// `passes`: how a step's operations are split into compute passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum PassLayout {
    /// Velocity and position operations in one compute pass.
    Fused,
    /// The paper's separate velocity and position passes.
    Split,
}

/// `integrate`: how velocity and position advance each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum Integrator {
    /// v += a dt, then x += v dt.
    SemiImplicitEuler,
    /// x' = 2x - x_prev + a dt²; stores the previous position, and starts
    /// so that it follows x0 + v0 t + a t²/2 exactly under constant
    /// acceleration.
    Verlet,
}

/// The type of an author attribute in `attributes: {"name": F32, ..}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum AttrType {
    /// One f32.
    F32,
    /// Two f32 components.
    Vec2,
    /// Three f32 components.
    Vec3,
    /// Four f32 components.
    Vec4,
}

/// A parameter's type and default value in `params: {"name": .., ..}`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub enum ParamValue {
    /// `F32(x)`: a scalar.
    F32(f64),
    /// `Vec2(x, y)`.
    Vec2(f64, f64),
    /// `Vec3(x, y, z)`.
    Vec3(f64, f64, f64),
    /// `Vec4(x, y, z, w)`.
    Vec4(f64, f64, f64, f64),
    /// `Color(r, g, b, a)`: a vec4 an app may show as a colour.
    Color(f64, f64, f64, f64),
}

/// One entry of `nodes`: what the node is and its fields.
#[derive(Debug, Clone, Deserialize)]
pub enum Node {
    /// An emitter: how many particles are born, where, and with what values.
    Spawn(Spawn),
    /// A named expression other nodes can use by name.
    Value(Input),
    /// Constant acceleration: a vec3 in units/s².
    Gravity(Input),
    /// Linear drag: velocity decays as exp(-k t); k ≥ 0, in 1/s.
    Drag(Input),
    /// Velocity relaxes toward a wind velocity.
    Wind(Wind),
    /// Point attractor (positive strength) or repulsor (negative).
    Attractor(Attractor),
    /// Swirl around an axis.
    Vortex(Vortex),
    /// Noise-driven acceleration.
    Turbulence(Turbulence),
    /// A custom acceleration: a vec3 in units/s², any input form.
    Force(Input),
    /// Writes an attribute (velocity included) from an expression.
    Set(Set),
    /// Collision with a plane, sphere, box or mesh.
    Collide(Collide),
    /// A death rule.
    Kill(Spanned<KillRule>),
    /// An emitter driven by the particles' own events (death, contact, or
    /// continuously along their paths), on the GPU.
    SubEmitter(SubEmitter),
    /// Sums over the other particles within `radius`, found through a
    /// grid rebuilt on the GPU every step; the update reads them by name
    /// (`"crowd.NAME"`).
    Neighbors(Neighbors),
    /// Boids (Reynolds 1987) on the neighbour grid: separation, alignment
    /// and cohesion within `radius`, the speed kept under `max_speed`. An
    /// operation (listed in `update`) and the grid's `Neighbors` at once.
    Flock(Flock),
    /// A weakly compressible SPH fluid on the neighbour grid: density,
    /// then pressure and viscosity. An operation (listed in `update`) and
    /// the grid's `Neighbors` at once.
    Fluid(Fluid),
}

impl Node {
    /// The node kind as written in the file (`"Spawn"`, `"Gravity"`, ..),
    /// for messages.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Node::Spawn(_) => "Spawn",
            Node::Value(_) => "Value",
            Node::Gravity(_) => "Gravity",
            Node::Drag(_) => "Drag",
            Node::Wind(_) => "Wind",
            Node::Attractor(_) => "Attractor",
            Node::Vortex(_) => "Vortex",
            Node::Turbulence(_) => "Turbulence",
            Node::Force(_) => "Force",
            Node::Set(_) => "Set",
            Node::Collide(_) => "Collide",
            Node::Kill(_) => "Kill",
            Node::SubEmitter(_) => "SubEmitter",
            Node::Neighbors(_) => "Neighbors",
            Node::Flock(_) => "Flock",
            Node::Fluid(_) => "Fluid",
        }
    }
}

/// `Spawn(rate: .., bursts: [..], shape: .., init: {..})`: an emitter.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spawn {
    /// Particles per second, 0 or more: a number or an f32 `Param(..)`
    /// (not an expression: the CPU counts births each step).
    pub rate: Option<Input>,
    /// Particles per metre the emitter moves (`per_meter: 50.0`, a number
    /// or an f32 `Param(..)`), besides `rate`: a trail behind a moving
    /// emitter, spread along the segment it covered in the step.
    #[serde(default)]
    pub per_meter: Option<Input>,
    /// Particles born all at once at given times, besides `rate`.
    #[serde(default)]
    pub bursts: Vec<Spanned<Burst>>,
    /// Where newborns are placed, in emitter space.
    pub shape: Spanned<Shape>,
    /// Initial values, by attribute name.
    #[serde(default)]
    pub init: Entries<Name, Input>,
}

/// `SubEmitter(on: .., count: .., init: {..})`: births caused by the
/// particles themselves, decided on the GPU. Each event of a particle (the
/// parent) gives `count` newborns; their `init` may read the parent as it
/// was at the event (`parent.position`, `parent.velocity`, `parent.age`,
/// `parent.lifetime`, `parent.NAME`), and a newborn starts at the parent's
/// position unless `init` says otherwise.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubEmitter {
    /// `parent`: the system whose particles cause the births (default:
    /// this node's own system).
    pub parent: Option<Name>,
    /// When a parent causes births.
    pub on: Spanned<Event>,
    /// Newborns per event: a whole number (1 to 1024) or `Uniform(a, b)`
    /// (default 1); a `Continuous` event's count is per event, its rate
    /// says how many events.
    pub count: Option<Input>,
    /// `when`: a bool expression of the parent; only parents for which it
    /// holds cause events (default: every parent).
    pub when: Option<Input>,
    /// Initial values, by attribute name (as a `Spawn`'s).
    #[serde(default)]
    pub init: Entries<Name, Input>,
}

/// What makes a parent cause births (`on:`).
#[derive(Debug, Clone, Deserialize)]
pub enum Event {
    /// When it dies, by any death rule (a `Kill` contact included).
    Death,
    /// `Contact("collider")`: each time it hits the named `Collide` node
    /// (moving into it).
    Contact(Name),
    /// `Continuous(rate)`: events per second per live particle, 0 or more
    /// (for smoke and spark trails).
    Continuous(Num),
}

/// `Burst(at: s, count: n, every: s, times: n)`: particles born at once.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Burst {
    /// Seconds after the effect starts, 0 or more.
    pub at: Num,
    /// Particles born in each burst, 1 to 2^26.
    pub count: Spanned<i64>,
    /// Repeat period in seconds, more than 0 (default: once).
    pub every: Option<Num>,
    /// How many bursts in all when repeating (default: without end); needs
    /// `every`.
    pub times: Option<Spanned<i64>>,
}

/// A spawn shape: where an emitter places newborns (emitter space), and
/// the `direction` it gives `init`.
#[derive(Debug, Clone, Deserialize)]
pub enum Shape {
    /// `Point((x, y, z))`: every particle at one point; `direction` is
    /// random.
    Point(V3),
    /// `Sphere(center, radius, surface)`: in the ball, or on its surface;
    /// `direction` points outward.
    Sphere {
        /// The sphere's centre.
        center: V3,
        /// Its radius, more than 0.
        radius: Num,
        /// Born on the surface only (default false: anywhere inside).
        #[serde(default)]
        surface: bool,
    },
    /// `Box(center, half)`: anywhere in the box; `direction` points outward.
    Box {
        /// The box's centre.
        center: V3,
        /// Half its size along x, y and z, each 0 or more.
        half: V3,
    },
    /// `Disc(center, normal, radius)`: anywhere on the disc; `direction` is
    /// the normal.
    Disc {
        /// The disc's centre.
        center: V3,
        /// The disc's normal (any non-zero length).
        normal: V3,
        /// Its radius, more than 0.
        radius: Num,
    },
    /// `Cone(apex, axis, angle, radius)`: born at the apex (on a disc of
    /// `radius` across the axis); `direction` is sampled within the cone.
    Cone {
        /// The cone's tip.
        apex: V3,
        /// The direction it opens along (any non-zero length).
        axis: V3,
        /// Half-angle in degrees, 0 to 180.
        angle: Num,
        /// Radius of the opening at the apex (default 0: a point).
        #[serde(default)]
        radius: Option<Num>,
    },
    /// `Mesh(file, scale, rotate, translate, on)`: on a triangle mesh's
    /// surface, uniform by area (`direction` its normal there), or inside
    /// a closed one (`direction` random). The OBJ loads as a mesh
    /// collider's does.
    Mesh {
        /// The OBJ file's path, relative to the effect file.
        file: Spanned<String>,
        /// Uniform scale, more than 0 (default 1).
        scale: Option<Num>,
        /// Degrees about x, then y, then z (default 0).
        rotate: Option<V3>,
        /// Offset applied after scale and rotation (default 0).
        translate: Option<V3>,
        /// `Surface` (default) or `Volume`.
        #[serde(default)]
        on: Option<Spanned<MeshSpawn>>,
    },
}

/// Where on a mesh an emitter places its births.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum MeshSpawn {
    /// Uniform over the surface's area.
    Surface,
    /// Uniform inside a closed mesh.
    Volume,
}

/// `Wind(velocity: vec3, coupling: c)`: velocity relaxes toward the wind's.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wind {
    /// The wind's velocity, a vec3 in units/s (any input form).
    pub velocity: Input,
    /// 1/s, 0 or more: how fast velocity relaxes toward the wind.
    pub coupling: Input,
}

/// How an attractor's or vortex's strength changes with distance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum Falloff {
    /// Same strength at every distance.
    Constant,
    /// Strength / distance.
    Linear,
    /// Strength / distance².
    InverseSquare,
}

/// `Attractor(center, strength, falloff, radius)`: pulls toward a point.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Attractor {
    /// The point it pulls toward: a vec3 (any input form).
    pub center: Input,
    /// Acceleration at unit distance, an f32; negative repels.
    pub strength: Input,
    /// How strength falls with distance (default `InverseSquare`).
    pub falloff: Option<Spanned<Falloff>>,
    /// No effect beyond this distance, more than 0 (default: everywhere).
    pub radius: Option<Num>,
}

/// `Vortex(center, axis, strength, falloff, radius, pull)`: swirls around
/// an axis.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vortex {
    /// A point on the axis: a vec3 (any input form).
    pub center: Input,
    /// The axis direction (any non-zero length); the swirl turns about it.
    pub axis: V3,
    /// Tangential acceleration at unit distance, an f32; positive turns by
    /// the right-hand rule (counter-clockwise seen from where `axis` points).
    pub strength: Input,
    /// How strength falls with distance from the axis (default `Constant`).
    pub falloff: Option<Spanned<Falloff>>,
    /// No effect farther than this from the axis, more than 0 (default:
    /// everywhere).
    pub radius: Option<Num>,
    /// Acceleration toward the axis (negative pushes away).
    pub pull: Option<Input>,
}

/// The noise field of a `Turbulence` node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum NoiseKind {
    /// Divergence-free curl noise: swirls without clumping.
    Curl,
    /// Value noise per axis: cheaper, clumps.
    Value,
}

/// `Turbulence(strength, scale, noise, speed)`: noise-driven acceleration.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Turbulence {
    /// Scales the noise (about -1 to 1) into an acceleration, an f32 in
    /// units/s².
    pub strength: Input,
    /// Size of the swirls in world units, more than 0.
    pub scale: Num,
    /// Which noise field (default `Curl`).
    pub noise: Option<Spanned<NoiseKind>>,
    /// How fast the field drifts (along y, units per second; default 0).
    pub speed: Option<Num>,
}

/// `Set(attr: "name", value: input)`: writes an attribute every step.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Set {
    /// The attribute written: an author attribute or a built-in
    /// (`velocity` and `position` included).
    pub attr: Name,
    /// The new value, of the attribute's type.
    pub value: Input,
}

/// The rule of a `Kill(..)` node.
#[derive(Debug, Clone, Deserialize)]
pub enum KillRule {
    /// Dies when age passes lifetime (every emitter must then set `lifetime`).
    Age,
    /// `Outside(volume)`: dies outside the volume.
    Outside(Spanned<Volume>),
    /// `Inside(volume)`: dies inside the volume.
    Inside(Spanned<Volume>),
    /// `SpeedBelow(f32)`: dies when its speed (units/s) is below this.
    SpeedBelow(Input),
    /// `When(bool expression)`: dies when the expression is true.
    When(Input),
}

/// A volume of `Kill(Outside(..))` or `Kill(Inside(..))`.
#[derive(Debug, Clone, Deserialize)]
pub enum Volume {
    /// `Box(center, half)`: an axis-aligned box; `half` more than 0 on
    /// every axis.
    Box {
        /// The box's centre.
        center: V3,
        /// Half its size along x, y and z.
        half: V3,
    },
    /// `Sphere(center, radius)`; `radius` more than 0.
    Sphere {
        /// The sphere's centre.
        center: V3,
        /// Its radius.
        radius: Num,
    },
}

/// `sort`: how particles are ordered back to front for drawing.
#[derive(Debug, Clone, Deserialize)]
pub enum Sort {
    /// Batcher's network spread across frames, a few passes per frame.
    /// `key`: an f32 expression to sort by instead of the distance to the
    /// camera (largest first).
    OddEvenMerge {
        /// Network passes run each frame, 1 to 1024.
        passes_per_frame: Spanned<i64>,
        /// The sort key (default: distance to the camera).
        #[serde(default)]
        key: Option<Input>,
    },
    /// The whole network every frame.
    Full,
}

/// `render`: how the particles are drawn.
#[derive(Debug, Clone, Deserialize)]
// One per system, read once: the size of `Sprites`' many fields does not
// matter.
#[allow(clippy::large_enum_variant)]
pub enum Render {
    /// `Sprites(size, color, blend, texture, ..)`: one sprite per live
    /// particle, facing the camera unless `orient` says otherwise. Random
    /// numbers are not allowed in its inputs.
    Sprites {
        /// Half the sprite's width (its radius) in world units, an f32 0 or
        /// more (default 0.05), or a vec2 of half width and half height.
        size: Option<Input>,
        /// Colour, a vec4 of straight (not premultiplied) RGBA; default
        /// opaque white.
        color: Option<Input>,
        /// How sprites combine with what is behind them (default `Alpha`).
        blend: Option<Spanned<Blend>>,
        /// `texture: "flake.png"`: a PNG, relative to the effect file,
        /// sampled in place of the soft round mask.
        #[serde(default)]
        texture: Option<Spanned<String>>,
        /// `order: Weighted`: with `blend: Alpha`, composite without an
        /// order (weighted blended order-independent transparency, on the
        /// compute splat) instead of back to front (`Sorted`, the default).
        #[serde(default)]
        order: Option<Spanned<AlphaOrder>>,
        /// `rotation: "age * 2.0"`: an f32 angle in radians about the
        /// sprite's normal (spinning flakes and leaves).
        #[serde(default)]
        rotation: Option<Input>,
        /// Which way the sprite faces (default `FaceCamera`).
        #[serde(default)]
        orient: Option<Spanned<Orient>>,
        /// `frames: (columns, rows)`: the texture is a flipbook atlas of
        /// that many cells, read left to right, top to bottom.
        #[serde(default)]
        frames: Option<Spanned<(Spanned<i64>, Spanned<i64>)>>,
        /// The flipbook's frame, an f32 expression (default `life *
        /// columns * rows`: the whole book over a lifetime); it wraps.
        #[serde(default)]
        frame: Option<Input>,
        /// Cross-fade each frame into the next by the frame's fraction.
        #[serde(default)]
        blend_frames: Option<Spanned<bool>>,
        /// `soft: d`: fade a sprite out as it comes within `d` world units
        /// of the solid depth behind it (more than 0), so it does not cut a
        /// hard line into the ground.
        #[serde(default)]
        soft: Option<Num>,
    },
    /// `Trails(length, every, width, color, blend)`: each live particle
    /// keeps its last `length` positions (a ring written every `every`
    /// steps), drawn as a camera-facing strip from its position (`u` = 0)
    /// to the oldest (`u` = 1). `width` and `color` may read `u`.
    Trails {
        /// Positions kept per particle, 2 to 256: the ring costs capacity x
        /// length x 16 bytes.
        length: Spanned<i64>,
        /// Steps between two positions kept, 1 to 1024 (default 1).
        every: Option<Spanned<i64>>,
        /// The strip's whole width in world units, an f32 (default 0.05).
        width: Option<Input>,
        /// Straight RGBA colour, a vec4 (default opaque white).
        color: Option<Input>,
        /// How strips combine with what is behind them (default `Alpha`).
        blend: Option<Spanned<Blend>>,
    },
    /// `Meshes(file, scale, orient, color)`: an instance of the OBJ mesh
    /// per live particle, opaque, lit by the effect's `light:`,
    /// depth-tested and writing depth. Random numbers are not allowed in
    /// its inputs.
    Meshes {
        /// The OBJ file's path, relative to the effect file (loaded as a
        /// mesh collider's is, its own coordinates about the particle).
        file: Spanned<String>,
        /// Uniform scale of the mesh, an f32 expression (default 1).
        #[serde(default)]
        scale: Option<Input>,
        /// How each instance is turned (default: as modelled).
        #[serde(default)]
        orient: Option<Spanned<MeshOrient>>,
        /// Colour, a vec4 (its alpha is ignored: meshes are opaque);
        /// default white.
        #[serde(default)]
        color: Option<Input>,
    },
}

/// How a mesh particle is turned (`Meshes(orient: ..)`).
#[derive(Debug, Clone, Deserialize)]
pub enum MeshOrient {
    /// A random orientation of its own, uniform over all rotations, kept
    /// for its life.
    Random,
    /// The mesh's +z along the velocity, its +y as near world up as that
    /// allows (as modelled while it stands still).
    AlongVelocity,
    /// `Rotation("vec3(..)")`: angles in radians about x, then y, then z,
    /// a vec3 expression of the particle (a leaf that tumbles).
    Rotation(Input),
}

/// Which way a sprite faces (`orient:`).
#[derive(Debug, Clone, Deserialize)]
pub enum Orient {
    /// Square to the camera (the default).
    FaceCamera,
    /// Its length along its velocity as seen by the camera (a spark that
    /// streaks): `stretch`, an f32 expression, multiplies its size along
    /// the motion (`stretch: "1.0 + 0.05 * length(velocity)"`).
    AlongVelocity {
        /// How many times longer along the motion than `size` says.
        stretch: Input,
    },
    /// In the plane through the particle square to this world-space
    /// normal (a ripple on water, a leaf lying flat).
    Fixed(V3),
}

/// How `blend: Alpha` sprites are ordered (`order:`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum AlphaOrder {
    /// Back to front, through the sort when the effect has one.
    Sorted,
    /// No order: McGuire and Bavoil's weighted blended OIT.
    Weighted,
}

/// How sprites are composited.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum Blend {
    /// Premultiplied "over", back to front (through the sort when there is one).
    Alpha,
    /// Order-free sum.
    Additive,
    /// Hard-edged discs that write depth: no blending, no order needed.
    Opaque,
}
