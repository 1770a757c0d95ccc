//! The effect file format: serde types of `pipelines/*.ron`, nothing more.
//!
//! These types mirror the text an author writes, with [`Spanned`] wherever a
//! later stage may need to point back at it (names, references, numbers that
//! have a valid range). They hold no meaning beyond the syntax: references
//! are unresolved strings, expressions are unparsed text, and no value has
//! been range-checked yet. [`crate::ir`] does all of that.
//!
//! The README documents every node; keep it in step with this file.

pub mod de;
pub mod spanned;
pub mod tree;

use std::fmt;
use std::marker::PhantomData;

use serde::Deserialize;
use serde::de::{
    self as sd, Deserializer, EnumAccess, MapAccess, SeqAccess, VariantAccess, Visitor,
};

use crate::diag::{Diagnostic, SourceFile};
pub use spanned::Spanned;

/// Reads an effect from its text: RON syntax, then the format's types.
pub fn parse(file: &SourceFile) -> Result<Effect, Diagnostic> {
    let tree = tree::parse(file.text())?;
    reject_non_finite(&tree)?;
    de::from_value::<Effect>(&tree).map_err(de::DeError::into_diagnostic)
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

pub type Name = Spanned<String>;
pub type Num = Spanned<f64>;
pub type V3 = Spanned<[f64; 3]>;

/// A whole effect: `Effect(name: .., capacity: .., ..)`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Effect {
    pub name: Name,
    /// Most particles alive at once.
    pub capacity: Spanned<i64>,
    pub seed: Option<Spanned<i64>>,
    /// Fixed simulation step in seconds (default 1/60).
    pub time_step: Option<Num>,
    pub allocator: Option<Spanned<Allocator>>,
    pub passes: Option<Spanned<PassLayout>>,
    pub integrate: Option<Spanned<Integrator>>,
    #[serde(default)]
    pub attributes: Entries<Name, Spanned<AttrType>>,
    #[serde(default)]
    pub params: Entries<Name, Spanned<ParamValue>>,
    pub nodes: Entries<Name, Spanned<Node>>,
    #[serde(default)]
    pub update: Vec<Name>,
    pub sort: Option<Spanned<Sort>>,
    pub render: Option<Spanned<Render>>,
    /// The default camera for pictures and the window.
    pub view: Option<Spanned<View>>,
}

/// `View(eye: (x, y, z), target: (x, y, z), fov: degrees)`: a camera at
/// `eye` looking at `target`, with a vertical field of view in degrees.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct View {
    pub eye: V3,
    pub target: V3,
    pub fov: Num,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum Allocator {
    /// The paper's: a CPU heap of free slots, lowest first.
    CpuHeap,
    /// An atomic counter and dead-index stack on the GPU.
    GpuFreeList,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum PassLayout {
    /// Velocity and position operations in one compute pass.
    Fused,
    /// The paper's separate velocity and position passes.
    Split,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum Integrator {
    SemiImplicitEuler,
    Verlet,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum AttrType {
    F32,
    Vec2,
    Vec3,
    Vec4,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
pub enum ParamValue {
    F32(f64),
    Vec2(f64, f64),
    Vec3(f64, f64, f64),
    Vec4(f64, f64, f64, f64),
    Color(f64, f64, f64, f64),
}

#[derive(Debug, Clone, Deserialize)]
pub enum Node {
    /// An emitter: how many particles are born, where, and with what values.
    Spawn(Spawn),
    /// A named expression other nodes can use by name.
    Value(Input),
    /// Constant acceleration.
    Gravity(Input),
    /// Linear drag: velocity decays as exp(-k t).
    Drag(Input),
    /// Velocity relaxes toward a wind velocity.
    Wind(Wind),
    /// Point attractor (positive strength) or repulsor (negative).
    Attractor(Attractor),
    /// Swirl around an axis.
    Vortex(Vortex),
    /// Noise-driven acceleration.
    Turbulence(Turbulence),
    /// A custom acceleration.
    Force(Input),
    /// Writes an attribute (velocity included) from an expression.
    Set(Set),
    /// Collision with an analytic collider.
    Collide(Collide),
    /// A death rule.
    Kill(Spanned<KillRule>),
}

impl Node {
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
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spawn {
    /// Particles per second: a number or `Param(..)`.
    pub rate: Option<Input>,
    #[serde(default)]
    pub bursts: Vec<Spanned<Burst>>,
    pub shape: Spanned<Shape>,
    /// Initial values, by attribute name.
    #[serde(default)]
    pub init: Entries<Name, Input>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Burst {
    /// Seconds after the effect starts.
    pub at: Num,
    pub count: Spanned<i64>,
    /// Repeat period in seconds.
    pub every: Option<Num>,
    /// How many bursts in all when repeating (default: without end).
    pub times: Option<Spanned<i64>>,
}

#[derive(Debug, Clone, Deserialize)]
pub enum Shape {
    Point(V3),
    Sphere {
        center: V3,
        radius: Num,
        #[serde(default)]
        surface: bool,
    },
    Box {
        center: V3,
        half: V3,
    },
    Disc {
        center: V3,
        normal: V3,
        radius: Num,
    },
    Cone {
        apex: V3,
        axis: V3,
        /// Half-angle in degrees.
        angle: Num,
        /// Radius of the opening at the apex (default 0: a point).
        #[serde(default)]
        radius: Option<Num>,
    },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wind {
    pub velocity: Input,
    /// 1/s: how fast velocity relaxes toward the wind.
    pub coupling: Input,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum Falloff {
    /// Same strength at every distance.
    Constant,
    /// Strength / distance.
    Linear,
    /// Strength / distance².
    InverseSquare,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Attractor {
    pub center: Input,
    pub strength: Input,
    pub falloff: Option<Spanned<Falloff>>,
    /// No effect beyond this distance.
    pub radius: Option<Num>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vortex {
    pub center: Input,
    pub axis: V3,
    pub strength: Input,
    pub falloff: Option<Spanned<Falloff>>,
    pub radius: Option<Num>,
    /// Acceleration toward the axis (negative pushes away).
    pub pull: Option<Input>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum NoiseKind {
    /// Divergence-free curl noise: swirls without clumping.
    Curl,
    /// Value noise per axis: cheaper, clumps.
    Value,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Turbulence {
    pub strength: Input,
    /// Size of the swirls in world units.
    pub scale: Num,
    pub noise: Option<Spanned<NoiseKind>>,
    /// How fast the field drifts over time (units per second).
    pub speed: Option<Num>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Set {
    pub attr: Name,
    pub value: Input,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Collide {
    pub shape: Spanned<Collider>,
    pub restitution: Option<Num>,
    pub friction: Option<Num>,
    pub on_contact: Option<Spanned<Contact>>,
    /// Particle radius kept off the surface.
    pub radius: Option<Num>,
    /// Whether the app moves this collider at run time (costs a transform).
    #[serde(default)]
    pub movable: bool,
}

#[derive(Debug, Clone, Deserialize)]
pub enum Collider {
    Plane {
        normal: V3,
        offset: Num,
    },
    Sphere {
        center: V3,
        radius: Num,
        #[serde(default)]
        inside: bool,
    },
    Box {
        center: V3,
        half: V3,
        #[serde(default)]
        inside: bool,
    },
    /// A triangle mesh (OBJ, relative to the effect file) captured in depth
    /// maps (`crate::depthmap`).
    Mesh {
        file: Spanned<String>,
        scale: Option<Num>,
        /// Degrees about x, then y, then z.
        rotate: Option<V3>,
        translate: Option<V3>,
        maps: Option<Spanned<Maps>>,
        /// How the 8+8-bit normals of `Fixed8` and `Fixed16` maps are
        /// decoded; default `Alu`.
        normals: Option<Spanned<NormalDecode>>,
    },
}

/// The depth maps of a mesh collider: `Auto` or a list.
#[derive(Debug, Clone)]
pub enum Maps {
    Auto,
    List(Vec<Spanned<MapDecl>>),
}

impl<'de> Deserialize<'de> for Maps {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Maps;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("`Auto` or a list of maps `[Ortho(..), Cube(..)]`")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Maps, A::Error> {
                let mut v = Vec::new();
                while let Some(m) = seq.next_element()? {
                    v.push(m);
                }
                Ok(Maps::List(v))
            }
            fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<Maps, A::Error> {
                let (name, variant): (String, _) = data.variant()?;
                if name != "Auto" {
                    return Err(sd::Error::unknown_variant(&name, &["Auto"]));
                }
                variant.unit_variant()?;
                Ok(Maps::Auto)
            }
        }
        d.deserialize_any(V)
    }
}

/// One depth map of a mesh collider.
#[derive(Debug, Clone, Deserialize)]
pub enum MapDecl {
    Ortho {
        direction: V3,
        resolution: Option<Num>,
        layers: Option<Spanned<MapLayers>>,
        format: Option<Spanned<MapFormat>>,
    },
    Cube {
        resolution: Option<Num>,
        format: Option<Spanned<MapFormat>>,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum MapLayers {
    Front,
    Back,
    FrontBack,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum MapFormat {
    Float,
    Fixed8,
    Fixed16,
}

/// How a mesh collider's octahedral normal codes are decoded: `Alu`
/// (arithmetic in the shader) or `Table` (the paper's 256^2 normal-index
/// texture, one load).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum NormalDecode {
    Alu,
    Table,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum Contact {
    Bounce,
    Stick,
    Kill,
}

#[derive(Debug, Clone, Deserialize)]
pub enum KillRule {
    /// Dies when age passes lifetime.
    Age,
    Outside(Spanned<Volume>),
    Inside(Spanned<Volume>),
    SpeedBelow(Input),
    When(Input),
}

#[derive(Debug, Clone, Deserialize)]
pub enum Volume {
    Box { center: V3, half: V3 },
    Sphere { center: V3, radius: Num },
}

#[derive(Debug, Clone, Deserialize)]
pub enum Sort {
    /// Batcher's network spread across frames, a few passes per frame.
    /// `key`: an f32 expression to sort by instead of the distance to the
    /// camera (largest first).
    OddEvenMerge {
        passes_per_frame: Spanned<i64>,
        #[serde(default)]
        key: Option<Input>,
    },
    /// The whole network every frame.
    Full,
}

#[derive(Debug, Clone, Deserialize)]
pub enum Render {
    Sprites {
        size: Option<Input>,
        color: Option<Input>,
        blend: Option<Spanned<Blend>>,
        /// `texture: "flake.png"`: a PNG, relative to the effect file,
        /// sampled in place of the soft round mask.
        #[serde(default)]
        texture: Option<Spanned<String>>,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum Blend {
    /// Premultiplied "over", back to front (through the sort when there is one).
    Alpha,
    /// Order-free sum.
    Additive,
    /// Hard-edged discs that write depth: no blending, no order needed.
    Opaque,
}

/// A value a node reads: a literal, a reference, an expression, a random
/// range or a gradient over the particle's life.
pub type Input = Spanned<InputKind>;

#[derive(Debug, Clone, PartialEq)]
pub enum InputKind {
    /// `0.8`
    Number(f64),
    /// `(0, -9.8, 0)`
    Vector(Vec<f64>),
    /// `Param("wind")`
    Param(Name),
    /// `Node("gust")`: a `Value` node.
    Node(Name),
    /// `Attr("size")`
    Attr(Name),
    /// `Expr("sin(time) * 2.0")`, or a bare string.
    Expr(Name),
    /// `Uniform(a, b)`: a fresh random value in [a, b) each time.
    Uniform(Box<Input>, Box<Input>),
    /// `Gradient([(0.0, a), (1.0, b)])`: piecewise linear over age / lifetime.
    Gradient(Vec<(Num, Input)>),
}

pub(super) const INPUT_VARIANTS: &[&str] = &[
    "Const", "Param", "Node", "Attr", "Expr", "Uniform", "Gradient",
];

/// Visits every input form except a bare string.
struct InputVisitor;

fn input_visitor() -> InputVisitor {
    InputVisitor
}

const INPUT_EXPECTING: &str = "a number, a vector `(x, y, z)`, an expression string, or one of \
     `Param(..)`, `Node(..)`, `Attr(..)`, `Expr(..)`, `Uniform(a, b)`, `Gradient([..])`";

impl<'de> Visitor<'de> for InputVisitor {
    type Value = InputKind;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(INPUT_EXPECTING)
    }

    fn visit_f64<E: sd::Error>(self, v: f64) -> Result<InputKind, E> {
        Ok(InputKind::Number(v))
    }

    fn visit_i64<E: sd::Error>(self, v: i64) -> Result<InputKind, E> {
        Ok(InputKind::Number(v as f64))
    }

    fn visit_u64<E: sd::Error>(self, v: u64) -> Result<InputKind, E> {
        Ok(InputKind::Number(v as f64))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<InputKind, A::Error> {
        let mut out = Vec::new();
        while let Some(x) = seq.next_element::<f64>()? {
            out.push(x);
        }
        Ok(InputKind::Vector(out))
    }

    fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<InputKind, A::Error> {
        let (name, variant): (String, _) = data.variant()?;
        Ok(match name.as_str() {
            "Const" => variant.newtype_variant::<Input>()?.value,
            "Param" => InputKind::Param(variant.newtype_variant()?),
            "Node" => InputKind::Node(variant.newtype_variant()?),
            "Attr" => InputKind::Attr(variant.newtype_variant()?),
            "Expr" => InputKind::Expr(variant.newtype_variant()?),
            "Uniform" => {
                let (a, b): (Input, Input) = variant.tuple_variant(2, PairVisitor(PhantomData))?;
                InputKind::Uniform(Box::new(a), Box::new(b))
            }
            "Gradient" => InputKind::Gradient(variant.newtype_variant()?),
            other => return Err(sd::Error::unknown_variant(other, INPUT_VARIANTS)),
        })
    }
}

impl<'de> Deserialize<'de> for InputKind {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // A bare string is an expression; it needs the span of the string,
        // so it goes through `Spanned` before becoming an `Expr`.
        let spanned = Spanned::<StringOrInput>::deserialize(d)?;
        Ok(match spanned.value {
            StringOrInput::Str(s) => InputKind::Expr(Spanned::new(s, spanned.span)),
            StringOrInput::Input(i) => i,
        })
    }
}

/// A bare string (an expression) or any other input form.
enum StringOrInput {
    Str(String),
    Input(InputKind),
}

impl<'de> Deserialize<'de> for StringOrInput {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = StringOrInput;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(INPUT_EXPECTING)
            }
            fn visit_str<E: sd::Error>(self, v: &str) -> Result<StringOrInput, E> {
                Ok(StringOrInput::Str(v.to_string()))
            }
            fn visit_f64<E: sd::Error>(self, v: f64) -> Result<StringOrInput, E> {
                Ok(StringOrInput::Input(InputKind::Number(v)))
            }
            fn visit_i64<E: sd::Error>(self, v: i64) -> Result<StringOrInput, E> {
                Ok(StringOrInput::Input(InputKind::Number(v as f64)))
            }
            fn visit_u64<E: sd::Error>(self, v: u64) -> Result<StringOrInput, E> {
                Ok(StringOrInput::Input(InputKind::Number(v as f64)))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<StringOrInput, A::Error> {
                input_visitor().visit_seq(seq).map(StringOrInput::Input)
            }
            fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<StringOrInput, A::Error> {
                input_visitor().visit_enum(data).map(StringOrInput::Input)
            }
        }
        d.deserialize_any(V)
    }
}

struct PairVisitor<T>(PhantomData<T>);

impl<'de, T: Deserialize<'de>> Visitor<'de> for PairVisitor<T> {
    type Value = (T, T);
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("two values `(low, high)`")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(T, T), A::Error> {
        let a = seq
            .next_element()?
            .ok_or_else(|| sd::Error::invalid_length(0, &self))?;
        let b = seq
            .next_element()?
            .ok_or_else(|| sd::Error::invalid_length(1, &self))?;
        if seq.next_element::<sd::IgnoredAny>()?.is_some() {
            return Err(sd::Error::invalid_length(3, &self));
        }
        Ok((a, b))
    }
}

/// An ordered list of `key: value` pairs: keeps the author's order (so
/// generated code is stable) and keeps duplicates for the IR to report.
#[derive(Debug, Clone)]
pub struct Entries<K, V>(pub Vec<(K, V)>);

impl<K, V> Default for Entries<K, V> {
    fn default() -> Self {
        Entries(Vec::new())
    }
}

impl<K, V> Entries<K, V> {
    pub fn iter(&self) -> impl Iterator<Item = &(K, V)> {
        self.0.iter()
    }
}

impl<'de, K: Deserialize<'de>, V: Deserialize<'de>> Deserialize<'de> for Entries<K, V> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct EntriesVisitor<K, V>(PhantomData<(K, V)>);
        impl<'de, K: Deserialize<'de>, V: Deserialize<'de>> Visitor<'de> for EntriesVisitor<K, V> {
            type Value = Entries<K, V>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a map `{\"name\": ..}`")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some(k) = map.next_key()? {
                    out.push((k, map.next_value()?));
                }
                Ok(Entries(out))
            }
        }
        d.deserialize_map(EntriesVisitor(PhantomData))
    }
}
