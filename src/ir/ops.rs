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
    /// On a triangle mesh's surface (uniform by area) or inside it (a
    /// closed mesh, uniform by volume). The triangles are in the system's
    /// [`System::spawn_meshes`](crate::ir::System::spawn_meshes).
    Mesh {
        /// The first of its triangles' `vec4`s there (three a triangle).
        base: u32,
        /// How many triangles, 1 or more.
        triangles: u32,
        /// Inside, not on the surface.
        volume: bool,
        /// The mesh's bounds, in emitter space.
        lo: [f32; 3],
        /// The mesh's bounds, in emitter space.
        hi: [f32; 3],
    },
}

impl SpawnShape {
    /// The point whose motion is the emitter's, in emitter space (the
    /// centre, the point, the cone's apex): what `per_meter` measures.
    pub fn anchor(&self) -> [f32; 3] {
        match self {
            SpawnShape::Point { at } => *at,
            SpawnShape::Sphere { center, .. }
            | SpawnShape::Box { center, .. }
            | SpawnShape::Disc { center, .. } => *center,
            SpawnShape::Cone { apex, .. } => *apex,
            SpawnShape::Mesh { lo, hi, .. } => std::array::from_fn(|i| 0.5 * (lo[i] + hi[i])),
        }
    }
}

/// An emitter's continuous rate, in particles per second (0 or more), or
/// its births per metre moved.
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
    /// Births per metre the emitter's shape moves (`per_meter`).
    pub per_meter: Option<Rate>,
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
        /// Events one step of the effect's `time_step` may fire at most
        /// ([`continuous_max`]).
        most: u32,
    },
}

/// Most newborns one event may cause (a `SubEmitter`'s `count`).
pub const MAX_EVENT_COUNT: u32 = 1024;

/// A `SubEmitter` as its parent system sees it: the events its particles
/// record, in the parent's update pass.
#[derive(Clone, Debug, PartialEq)]
pub struct SubEmitter {
    /// The node's name in `nodes` (of the system that is born).
    pub name: String,
    /// The node's name in `nodes`.
    pub span: Span,
    /// Its index in [`EventLayout::edges`].
    pub edge: u32,
    /// What causes an event.
    pub on: Trigger,
    /// Newborns per event: from `count.0` to `count.1` (inclusive), each
    /// equally likely; at least 1, at most [`MAX_EVENT_COUNT`].
    pub count: (u32, u32),
    /// Only parents for which this bool holds cause events (update context).
    pub when: Option<Handle<Expr>>,
}

/// A `SubEmitter` as the system it gives birth to sees it: the births its
/// events cause, made on the GPU (the GPU free list).
#[derive(Clone, Debug, PartialEq)]
pub struct EventBirth {
    /// The node's name in `nodes`.
    pub name: String,
    /// The node's name in `nodes`.
    pub span: Span,
    /// Its index in [`EventLayout::edges`].
    pub edge: u32,
    /// Initial values in the order they must be computed; they may read
    /// [`Builtin::Parent`]. The position is the parent's unless written.
    pub init: Vec<(Handle<Attribute>, Handle<Expr>)>,
}

/// One `SubEmitter` of the whole effect: which system records its events
/// and which is born, and where its records are ([`link`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EventEdge {
    /// The recording system's index in the effect.
    pub parent: u32,
    /// The index of the system that is born.
    pub child: u32,
    /// Records a step holds: the parent's capacity, since a parent records
    /// at most one event of a sub-emitter a step (it dies once, a contact
    /// fires once, a continuous trigger records one count), so none is
    /// ever dropped for want of room.
    pub capacity: u32,
    /// Where its records start in the `Events` buffer, in `vec4`s after
    /// the heads.
    pub base: u32,
    /// `vec4`s per record (the parent's [`RecordLayout::vec4s`]).
    pub vec4s: u32,
    /// Newborns one record may ask for at most.
    pub per: u32,
}

/// The effect's `SubEmitter`s, by edge (the index [`SubEmitter::edge`] and
/// [`EventBirth::edge`] give), and where each one's records are.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct EventLayout {
    /// One per `SubEmitter` node of the effect, in file order.
    pub edges: Vec<EventEdge>,
}

impl EventLayout {
    /// `vec4`s of records after the heads, every edge's together.
    pub fn record_vec4s(&self) -> u64 {
        self.edges
            .iter()
            .map(|e| e.capacity as u64 * e.vec4s as u64)
            .sum()
    }
}

/// Most `SubEmitter` nodes in one effect (the `Events` buffer's heads).
pub const MAX_SUB_EMITTERS: usize = 8;

/// What one event record of a system holds, and where: `vec4`
/// [`RecordLayout::HEADER`] the parent's slot, its newborns and its key
/// (as bits), then the fields ([`RecordField`]): the position and age,
/// the velocity and lifetime, then each author attribute in a `vec4` of
/// its own, in declaration order. Computed once per system from its
/// declared attributes; lowering finds `parent.NAME` in it, codegen packs
/// and reads records by it.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordLayout {
    /// Every field: the built-ins (position, velocity, age, lifetime),
    /// then the author's in declaration order.
    pub fields: Vec<RecordField>,
}

/// One attribute of the parent in an event record.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordField {
    /// The attribute's name (`position`, `age`, .., or the author's).
    pub name: String,
    /// Its type (its width: components from `at.first`).
    pub ty: Ty,
    /// Where it is.
    pub at: ParentRead,
}

impl RecordLayout {
    /// The `vec4` of the slot, the count and the key.
    pub const HEADER: u32 = 0;

    /// The record of a system whose author attributes are `author`, in
    /// declaration order.
    pub fn of<'a>(author: impl IntoIterator<Item = (&'a str, Ty)>) -> RecordLayout {
        let field = |name: &str, ty, vec4, first| RecordField {
            name: name.into(),
            ty,
            at: ParentRead { vec4, first },
        };
        let mut fields = vec![
            field("position", Ty::Vec3, 1, 0),
            field("velocity", Ty::Vec3, 2, 0),
            field("age", Ty::F32, 1, 3),
            field("lifetime", Ty::F32, 2, 3),
        ];
        for (i, (name, ty)) in author.into_iter().enumerate() {
            fields.push(field(name, ty, 3 + i as u32, 0));
        }
        RecordLayout { fields }
    }

    /// `vec4`s per record, the header included.
    pub fn vec4s(&self) -> u32 {
        self.fields.iter().map(|f| f.at.vec4 + 1).max().unwrap_or(1)
    }

    /// The field called `name`.
    pub fn find(&self, name: &str) -> Option<&RecordField> {
        self.fields.iter().find(|f| f.name == name)
    }

    /// The fields packed in `vec4` `k`, by first component.
    pub fn in_vec4(&self, k: u32) -> Vec<&RecordField> {
        let mut v: Vec<&RecordField> = self.fields.iter().filter(|f| f.at.vec4 == k).collect();
        v.sort_by_key(|f| f.at.first);
        v
    }
}

/// Where `parent.NAME` is in a record: `vec4` `vec4`, from component
/// `first` (the expression's type gives the width).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ParentRead {
    /// The `vec4` of the record ([`RecordLayout`]).
    pub vec4: u32,
    /// Its first component.
    pub first: u8,
}

/// The event layout of an effect's systems, once all are lowered: each
/// sub-emitter's parent and child, capacity, record size, place and
/// newborns per record.
pub fn link(systems: &[System]) -> EventLayout {
    let mut edges: Vec<(u32, EventEdge)> = Vec::new();
    for (p, fx) in systems.iter().enumerate() {
        for s in &fx.sub_emitters {
            let per = match s.on {
                Trigger::Continuous { most, .. } => most * s.count.1,
                _ => s.count.1,
            };
            edges.push((
                s.edge,
                EventEdge {
                    parent: p as u32,
                    child: 0,
                    capacity: fx.capacity,
                    base: 0,
                    vec4s: fx.record.vec4s(),
                    per,
                },
            ));
        }
    }
    for (c, fx) in systems.iter().enumerate() {
        for b in &fx.event_births {
            if let Some((_, e)) = edges.iter_mut().find(|(i, _)| *i == b.edge) {
                e.child = c as u32;
            }
        }
    }
    edges.sort_by_key(|(i, _)| *i);
    let mut base = 0;
    let edges = edges
        .into_iter()
        .map(|(_, mut e)| {
            e.base = base;
            base += e.capacity * e.vec4s;
            e
        })
        .collect();
    EventLayout { edges }
}

/// Events a `Continuous` trigger may fire in one step of `time_step`
/// (`rate * dt` rounded up, at least 1).
pub fn continuous_max(time_step: f32, rate: f32) -> u32 {
    ((rate * time_step).ceil() as u32).clamp(1, MAX_EVENT_COUNT)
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
