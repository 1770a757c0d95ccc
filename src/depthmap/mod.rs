//! Depth maps of mesh colliders (the paper's section 4), CPU side: no wgpu
//! here. The GPU baking is [`crate::runtime::bake`].
//!
//! - [`octahedral`]: unit normals as 16/20/24-bit octahedral codes, with the
//!   WGSL twin `shaders/octahedral.wgsl`.
//! - [`normals`]: how `Fixed8` and `Fixed16` normals are decoded in the
//!   update pass: with ALU (`normals: Alu`, the default) or from the
//!   paper's 256^2 normal-index texture (`normals: Table`), written from
//!   the CPU decoder.
//! - [`spec`]: what maps a collider has ([`MapSpec`]), which combinations
//!   are allowed, what they cost, and the [`spec::auto`] set.
//! - [`frame`]: the transform T (object to map coordinates) and z_scale of
//!   each map, fitted to the mesh.
//! - [`lookup`]: maps read back ([`BakedMap`]), f(P) per map, the
//!   combination rule and the guards (footprint, silhouettes).
//! - [`image`]: RGBA8 pictures of baked maps (depth as grey, normals as
//!   colour) for `snowdrift bake`.
//!
//! # Formats and their cost
//!
//! A texel holds the distance to the surface along the map's projection
//! (normalised to [0, 1] over the map's depth range) and the surface
//! normal. r is the resolution (a face of a cube is r x r).
//!
//! | map | layers | `Float` (RGBA32F: normal xyz, depth) | `Fixed8` (RGBA8: 8+8 octahedral normal, 16-bit depth) | `Fixed16` (RGBA16: front depth, front normal, back depth, back normal) |
//! |---|---|---|---|---|
//! | `Ortho` | `Front` or `Back` | 16 r^2 B | 4 r^2 B | not allowed (it is the two-layer format) |
//! | `Ortho` | `FrontBack` | 32 r^2 B (two textures) | 8 r^2 B (two textures) | 8 r^2 B (one texture) |
//! | `Cube` | (nearest from the centre) | 96 r^2 B (six faces) | 24 r^2 B | not allowed |
//!
//! For example `Auto` at r = 128 (three `FrontBack` `Fixed16` maps) costs
//! 3 x 8 x 128^2 B = 384 KiB. A resolution is from [`spec::MIN_RESOLUTION`]
//! to the device's `max_texture_dimension_2d` (8192 on lavapipe and most
//! GPUs); [`MapSpec::check`] says what is wrong with a combination.
//!
//! # Normals: ALU or the table
//!
//! `Fixed8` and `Fixed16` texels hold the normal as an 8+8-bit octahedral
//! code. `normals: Alu` (the default) decodes it in the shader
//! (`oct_decode`); `normals: Table` reads it from the paper's 256^2
//! normal-index texture ([`normals`]): `Rgba32Float`, 1 MiB per effect,
//! written once at load from the CPU decoder, so it holds exactly the
//! CPU's normals (the ALU decode is within 1 ulp of them on lavapipe).
//! `Rgba16Float` would halve the memory at about 5e-4 relative error per
//! component, small beside the 8-bit quantisation (0.34 degrees mean) but
//! not exact; the f32 table keeps the two options bit-comparable. Cost on
//! lavapipe (llvmpipe LLVM 15.0.6, Mesa 22.3.6, `cargo bench --bench
//! depthmap`, lookup per point per map): `Cube(128, Fixed8)` 131 ns with
//! ALU, 120 ns with the table; `Auto` 222 to 225 ns with ALU, 213 to 243
//! ns with the table (run to run noise is larger than the difference).
//! The README's mesh collider section has the table.
//!
//! # The lookup
//!
//! Orthographic: P' = T P, f = z_scale (dist(P'.x, P'.y) - P'.z) for a front
//! layer and z_scale (P'.z - dist) for a back layer (f > 0 outside). Depth
//! cube: P' = (P - c) / s with c the mesh's centre and s its half extents,
//! f = (1 - dist(P') / |P'|) |s * P'|. The maps of a collider combine with
//! the paper's rule ([`lookup::combine`]): f = max f_i if every f_i < 0,
//! else the smallest f_i >= 0. The update pass measures each f_i as the
//! distance to the tangent plane at the surface point the texel saw, f_i
//! |n . ray| ([`lookup::Distance`], [`lookup::DEFAULT_DISTANCE`]): measured
//! more accurate than the paper's distance along the ray (tests/
//! depthmap_bake.rs, tests/depthmap_collide.rs).
//!
//! # The tunnelling guard
//!
//! Sub-stepping along the step, generated per mesh collider in the update
//! pass (`codegen::wgsl::collide`, helpers `dm_span`, `dm_clip`,
//! `dm_substeps` in `shaders/depthmap_lookup.wgsl`): the segment from the
//! position to the predicted position is clipped to the hull of the
//! collider's map boxes (padded by the particle radius), and f is looked
//! up at n evenly spaced points of it, n = clamp(ceil(length / spacing), 1,
//! [`lookup::MAX_SUBSTEPS`] = 32), spacing = the finest map's texel (its
//! larger side, [`Frame::texel`]) + 2 radius. The first point closer than
//! the radius is the contact, and the response (the analytic colliders')
//! starts there instead of at the predicted position. A step that stays
//! within one spacing is the plain lookup at the predicted position.
//!
//! It holds, i.e. no particle passes a part at least one texel thick
//! (plus 2 radius, as the maps see it), while a particle moves less than
//! 32 spacings per step: for `Auto` on a 2-unit mesh (texel 0.016) 0.5
//! units per step, 30 m/s at 60 steps per second; faster particles are
//! still sampled 32 times, which guards walls thicker than a 32nd of the
//! step. tests/depthmap_collide.rs fires particles at 24 m/s (0.4 units
//! per step, ten thicknesses) at a 0.04 wall. Particles outside every
//! map's box cost a few ALU operations per map and no texture fetch. The
//! guard follows the particle, not the collider: a movable collider that
//! moves fast can still sweep past particles between two steps.
//!
//! Guards: a point outside a map's footprint, or whose texel saw no
//! surface, gets f_i = +inf from that map (the footprint covers the whole
//! mesh, so such a point is outside it): outside every map there is no
//! collision. Depths are interpolated bilinearly only between four texels
//! that all saw the surface and whose depths differ by less than
//! [`lookup::SILHOUETTE_SLOPE`] texel widths; across a jump (a silhouette)
//! the nearest texel is used, so no false surface is made between the
//! object and the background.

pub mod frame;
pub mod image;
pub mod lookup;
pub mod normals;
pub mod octahedral;
pub mod spec;

pub use frame::Frame;
pub use lookup::{BakedMap, Collider, Distance, Layer, Sample, Texel, combine};
pub use normals::Normals;
pub use spec::{Format, Layers, MapSpec, SpecError};

/// Depth maps one effect may have, all mesh colliders together: the update
/// pass binds each as `depth_map_n` and their numbers as one
/// `array<DmMap, MAX_MAPS>` uniform. More is an error at the map past it.
pub const MAX_MAPS: u32 = 8;
