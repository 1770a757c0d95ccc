//! The IR's sorting, sprite rendering and default view (re-exported from
//! [`crate::ir`]).

use super::*;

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

/// How the particles are drawn: one camera-facing sprite each, or (with
/// `trail`) one camera-facing strip along its last positions.
#[derive(Clone, Debug, PartialEq)]
pub struct Render {
    /// Sprites: half the sprite's width in world units; trails: the
    /// strip's whole width. An f32 (default 0.05).
    pub size: Handle<Expr>,
    /// Straight RGBA colour, a vec4 (default opaque white).
    pub color: Handle<Expr>,
    /// How sprites composite (default `Alpha`).
    pub blend: Blend,
    /// `texture:`, when given: the file the sprites sample.
    pub texture: Option<SpriteTexture>,
    /// `Trails(..)`: the ring of past positions the strips are drawn along.
    pub trail: Option<Trail>,
    /// `order: Weighted` (with `blend: Alpha`): weighted blended
    /// order-independent transparency instead of back to front.
    pub weighted: bool,
    /// A sprite's shape beyond a round, camera-facing disc.
    pub shape: SpriteShape,
    /// `soft: d`: the sprite fades out linearly over the last `d` world
    /// units before the scene's depth behind it (more than 0).
    pub soft: Option<f32>,
    /// `Meshes(..)`: an instanced mesh per particle instead of a sprite;
    /// `size` is then its scale and `blend` is `Opaque`.
    pub mesh: Option<MeshParticles>,
}

impl Render {
    /// Whether every sprite is the soft round camera-facing disc the
    /// compute draw paths (splat, tiles) composite: untextured, not a
    /// trail, not shaped. Others are drawn as quads.
    pub fn round_disc(&self) -> bool {
        self.texture.is_none()
            && self.trail.is_none()
            && self.mesh.is_none()
            && self.shape.is_plain()
    }
}

/// `render: Meshes(..)`: the mesh every particle draws, its orientation
/// and the effect's light it is shaded by.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshParticles {
    /// The asset name the file resolved to.
    pub name: String,
    /// Two `vec4` per corner, three corners per triangle, unindexed: the
    /// position (w = 1) and the face's unit normal (w = 0), in the mesh's
    /// own coordinates.
    pub vertices: Vec<[f32; 4]>,
    /// The mesh is closed (no boundary edges): its back faces are hidden
    /// and need not be drawn.
    pub closed: bool,
    /// How each instance is turned.
    pub orient: MeshOrient,
    /// The light that shades it (the effect's).
    pub light: Light,
}

impl MeshParticles {
    /// Triangles in the mesh.
    pub fn triangles(&self) -> u32 {
        (self.vertices.len() / 6) as u32
    }
}

/// How a mesh particle is turned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MeshOrient {
    /// As modelled.
    Modelled,
    /// A random rotation per particle, uniform, kept for its life.
    Random,
    /// Its +z along the velocity, its +y as near world up as that allows.
    AlongVelocity,
    /// A vec3 of angles in radians about x, then y, then z.
    Rotation(Handle<Expr>),
}

/// The effect's one directional light and ambient (`light: Light(..)`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Unit vector towards the light.
    pub direction: [f32; 3],
    /// 0 to 1: the share of light a surface facing away still gets.
    pub ambient: f32,
}

impl Default for Light {
    /// From above, a little in front and to the right; ambient 0.35.
    fn default() -> Self {
        let d = glam::Vec3::new(0.4, 1.0, 0.6).normalize();
        Light {
            direction: d.into(),
            ambient: 0.35,
        }
    }
}

/// How a sprite is turned, stretched and textured (`rotation`, `orient`,
/// a vec2 `size`, `frames`).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SpriteShape {
    /// An f32 angle in radians about the sprite's normal.
    pub rotation: Option<Handle<Expr>>,
    /// Which way it faces.
    pub orient: Orient,
    /// `size` is a vec2 (half width, half height), not one radius.
    pub oblong: bool,
    /// The texture is a flipbook atlas.
    pub flipbook: Option<Flipbook>,
}

impl SpriteShape {
    /// A round disc facing the camera.
    pub fn is_plain(&self) -> bool {
        self.rotation.is_none()
            && self.orient == Orient::FaceCamera
            && !self.oblong
            && self.flipbook.is_none()
    }
}

/// Which way a sprite faces.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Orient {
    /// Square to the camera.
    #[default]
    FaceCamera,
    /// Its x along its velocity projected on the camera's plane, `stretch`
    /// times as long as `size` says.
    AlongVelocity {
        /// An f32 expression of the particle.
        stretch: Handle<Expr>,
    },
    /// In the plane square to a unit world-space normal.
    Fixed {
        /// The unit normal.
        normal: [f32; 3],
    },
}

/// A flipbook atlas: `columns x rows` cells of the texture, cell 0 at the
/// top left, read along rows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flipbook {
    /// Cells across (1 or more, dividing the texture's width).
    pub columns: u32,
    /// Cells down (1 or more, dividing the texture's height).
    pub rows: u32,
    /// The frame, an f32 expression; cell `floor(frame)` modulo the cells.
    pub frame: Handle<Expr>,
    /// Cross-fade into the next cell by `fract(frame)`.
    pub blend: bool,
}

/// A trail's ring (checked: `length` 2 to [`Trail::MAX_LENGTH`], `every`
/// 1 to [`Trail::MAX_EVERY`], the ring within [`Trail::MAX_BYTES`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Trail {
    /// Past positions kept per particle.
    pub length: u32,
    /// Steps between two positions kept.
    pub every: u32,
}

impl Trail {
    /// The most positions a particle keeps.
    pub const MAX_LENGTH: u32 = 256;
    /// The most steps between two positions kept.
    pub const MAX_EVERY: u32 = 1024;
    /// The largest ring: wgpu's default limit of one storage buffer
    /// binding (128 MiB); the runtime checks the device's own limit again.
    pub const MAX_BYTES: u64 = 128 << 20;

    /// The ring's bytes for `capacity` particles (16 a position).
    pub fn bytes(&self, capacity: u32) -> u64 {
        capacity as u64 * self.length as u64 * 16
    }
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

/// The effect's bloom (`bloom: Bloom(..)`), checked: `threshold` and
/// `strength` at least 0, `radius` in (0, 0.25].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bloom {
    /// Light whose brightest channel is above this blooms (linear HDR).
    pub threshold: f32,
    /// How much of the blurred light is added back.
    pub strength: f32,
    /// The blur's standard deviation, as a fraction of the picture's height.
    pub radius: f32,
}

impl Bloom {
    /// `threshold` when the file leaves it out.
    pub const THRESHOLD: f32 = 0.8;
    /// `strength` when the file leaves it out.
    pub const STRENGTH: f32 = 0.6;
    /// `radius` when the file leaves it out.
    pub const RADIUS: f32 = 0.02;
    /// The largest `radius`.
    pub const MAX_RADIUS: f32 = 0.25;
}
