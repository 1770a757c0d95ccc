//! The IR's emitters, collider shapes and update operations (re-exported
//! from [`crate::ir`]).

use super::*;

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

/// What makes a particle cause a `SubEmitter`'s births.
#[derive(Clone, Debug, PartialEq)]
pub enum Trigger {
    /// Its death, by any rule.
    Death,
    /// Each contact with the `Collide` operation of this name.
    Contact {
        /// The operation's name in `update`.
        collider: String,
    },
    /// Events per second per live particle (0 or more); each step's count
    /// is `rate * dt` rounded up or down at random, so the mean is exact.
    Continuous {
        /// Events per second.
        rate: f32,
    },
}

/// Most newborns one event may cause (a `SubEmitter`'s `count`).
pub const MAX_EVENT_COUNT: u32 = 1024;

/// A `SubEmitter` node: births caused by the particles' own events, made
/// on the GPU (the GPU free list).
#[derive(Clone, Debug, PartialEq)]
pub struct SubEmitter {
    /// The node's name in `nodes`.
    pub name: String,
    /// The node's name in `nodes`.
    pub span: Span,
    /// What causes an event.
    pub on: Trigger,
    /// Newborns per event: from `count.0` to `count.1` (inclusive), each
    /// equally likely; at least 1, at most [`MAX_EVENT_COUNT`].
    pub count: (u32, u32),
    /// Only parents for which this bool holds cause events (update context).
    pub when: Option<Handle<Expr>>,
    /// Initial values in the order they must be computed; they may read
    /// [`Builtin::Parent`]. The position is the parent's unless written.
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
