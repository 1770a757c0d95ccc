//! The format's colliders: `Collide(..)` nodes, their shapes and depth
//! maps (re-exported from [`crate::effect`]).

use super::*;

/// `Collide(shape, restitution, friction, on_contact, radius, movable)`.
///
/// Tests the predicted position x + v dt; on contact pushes the particle
/// out along the normal and sets v' = (1 - friction) v_t - restitution v_n.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Collide {
    /// The collider's shape.
    pub shape: Spanned<Collider>,
    /// Share of the normal speed kept on a bounce, 0 to 1 (default 0.5).
    pub restitution: Option<Num>,
    /// Share of the tangential speed lost on contact, 0 to 1 (default 0).
    pub friction: Option<Num>,
    /// What contact does (default `Bounce`).
    pub on_contact: Option<Spanned<Contact>>,
    /// Particle radius kept off the surface, 0 or more (default 0).
    pub radius: Option<Num>,
    /// Whether the app moves this collider at run time (costs a transform).
    #[serde(default)]
    pub movable: bool,
}

/// A collider shape, in the collider's own space.
#[derive(Debug, Clone, Deserialize)]
pub enum Collider {
    /// `Plane(normal, offset)`: the plane dot(p, n) = offset, solid on the
    /// side opposite the normal.
    Plane {
        /// The side particles stay on (any non-zero length; normalised).
        normal: V3,
        /// Signed distance of the plane from the origin along the normal.
        offset: Num,
    },
    /// `Sphere(center, radius, inside)`.
    Sphere {
        /// The sphere's centre.
        center: V3,
        /// Its radius, more than 0.
        radius: Num,
        /// `true`: a container that keeps particles inside (default false).
        #[serde(default)]
        inside: bool,
    },
    /// `Box(center, half, inside)`: an axis-aligned box.
    Box {
        /// The box's centre.
        center: V3,
        /// Half its size along x, y and z, each more than 0.
        half: V3,
        /// `true`: a container that keeps particles inside (default false).
        #[serde(default)]
        inside: bool,
    },
    /// A triangle mesh (OBJ, relative to the effect file) captured in depth
    /// maps (`crate::depthmap`).
    Mesh {
        /// The OBJ file's path, relative to the effect file.
        file: Spanned<String>,
        /// Uniform scale, more than 0 (default 1).
        scale: Option<Num>,
        /// Degrees about x, then y, then z (default 0).
        rotate: Option<V3>,
        /// Offset applied after scale and rotation (default 0).
        translate: Option<V3>,
        /// The depth maps the mesh is baked into (default `Auto`).
        maps: Option<Spanned<Maps>>,
        /// How the 8+8-bit normals of `Fixed8` and `Fixed16` maps are
        /// decoded; default `Alu`.
        normals: Option<Spanned<NormalDecode>>,
    },
}

/// The depth maps of a mesh collider: `Auto` or a list.
#[derive(Debug, Clone)]
pub enum Maps {
    /// Three `FrontBack` `Fixed16` maps along x, y and z at 128².
    Auto,
    /// The maps as listed (at least one; at most 8 per effect, all mesh
    /// colliders together).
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
    /// `Ortho(direction, resolution, layers, format)`: an orthographic map
    /// looking along a direction.
    Ortho {
        /// The direction the map looks along (non-zero).
        direction: V3,
        /// Texels per side, a whole number from 8 to 8192 (default 128).
        resolution: Option<Num>,
        /// Which surfaces it records (default `FrontBack`).
        layers: Option<Spanned<MapLayers>>,
        /// Texel format (default `Fixed16` for `FrontBack`, else `Fixed8`).
        format: Option<Spanned<MapFormat>>,
    },
    /// `Cube(resolution, format)`: six perspective faces from the mesh's
    /// centre.
    Cube {
        /// Texels per face side, a whole number from 8 to 8192 (default 128).
        resolution: Option<Num>,
        /// Texel format (default `Fixed8`; `Fixed16` is not allowed).
        format: Option<Spanned<MapFormat>>,
    },
}

/// Which surfaces an `Ortho` map records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum MapLayers {
    /// The nearest surface seen along the direction.
    Front,
    /// The farthest surface seen along the direction.
    Back,
    /// Both, so a point can be tested for lying between them.
    FrontBack,
}

/// How a depth map stores depth and normal per texel (GPU memory per
/// layer of r x r texels in brackets).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum MapFormat {
    /// Normal xyz and depth as 32-bit floats (16 r² B).
    Float,
    /// 8+8-bit octahedral normal code and 16-bit depth (4 r² B).
    Fixed8,
    /// Front and back in one texel, each 16-bit depth and 8+8-bit normal
    /// (8 r² B for both); `Ortho` with `layers: FrontBack` only.
    Fixed16,
}

/// How a mesh collider's octahedral normal codes are decoded: `Alu`
/// (arithmetic in the shader) or `Table` (the paper's 256^2 normal-index
/// texture, one load).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum NormalDecode {
    /// Decode with arithmetic in the update pass (the default).
    Alu,
    /// One load from the 256² normal-index texture; a warning when every
    /// map of the collider is `Float` (no codes to decode).
    Table,
}

/// `on_contact`: what a collision does to the particle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum Contact {
    /// Pushed out and reflected with restitution and friction (the default).
    Bounce,
    /// Stops at the surface and skips every velocity operation for the rest
    /// of its life.
    Stick,
    /// Dies.
    Kill,
}
