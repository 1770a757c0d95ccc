//! Baked maps on the CPU: texels decoded from the GPU's bytes, f(P) per
//! map, and the combination rule. The update pass's WGSL lookup does the
//! same arithmetic on the same texels.

use glam::{Vec2, Vec3};

use super::frame::{CUBE_RANGE, Frame, cube_face_of};
use super::octahedral::{self, OctBits};
use super::spec::{Format, Layers, MapSpec};

/// The WGSL twin of this module's lookup, for the update pass
/// (`shaders/depthmap_lookup.wgsl`; needs [`super::octahedral::WGSL`]
/// in front of it).
pub const LOOKUP_WGSL: &str = include_str!("../../shaders/depthmap_lookup.wgsl");

/// The tunnelling guard's most samples along one step (the WGSL's
/// `DM_MAX_SUBSTEPS`); see the module doc of [`super`].
pub const MAX_SUBSTEPS: u32 = 32;

/// What the update pass's lookup measures (see [`Distance`]).
pub const DEFAULT_DISTANCE: Distance = Distance::TangentPlane;

/// One map's numbers for the WGSL lookup (`DmMap`, laid out in
/// [`crate::structs`]), 112 bytes.
pub use crate::structs::DmMap as MapUniform;

impl MapUniform {
    /// The numbers of a baked map.
    pub fn new(map: &BakedMap) -> MapUniform {
        MapUniform::of(map.resolution, &map.frame)
    }

    /// The numbers of a map of `resolution` in `frame` (no texels needed).
    pub fn of(resolution: u32, frame: &Frame) -> MapUniform {
        let r = resolution as f32;
        let (ja, jr) = jump(resolution, frame);
        let texel = frame.texel(resolution);
        match *frame {
            Frame::Ortho {
                map_from_object,
                z_scale,
                direction: d,
            } => MapUniform {
                t: map_from_object.to_cols_array_2d(),
                a: [d.x, d.y, d.z, z_scale],
                b: [0.0, 0.0, 0.0, r],
                c: [ja, jr, texel, 0.0],
            },
            Frame::Cube { centre, half } => MapUniform {
                t: glam::Mat4::IDENTITY.to_cols_array_2d(),
                a: [centre.x, centre.y, centre.z, 0.0],
                b: [half.x, half.y, half.z, r],
                c: [ja, jr, texel, 1.0],
            },
        }
    }
}

/// The WGSL that looks point `p` up in each of `specs`' maps and combines
/// the samples into `acc` (a `var acc: DmSample`, from `dm_none()`), with
/// `shaders/depthmap_lookup.wgsl`: one block per map, `map(k)` its `DmMap`
/// and `tex(k)` its texture. Shared by the update pass and the lookup
/// kernel of `runtime::bake` (4-space indented, as inside a function).
/// With `table` (the name of the normal-index texture, `normals: Table`)
/// `Fixed8` and `Fixed16` normals are read from it
/// (`shaders/depthmap_normal_table.wgsl`), else decoded with `oct_decode`.
pub fn maps_wgsl(
    specs: &[MapSpec],
    distance: Distance,
    table: Option<&str>,
    map: &dyn Fn(usize) -> String,
    tex: &dyn Fn(usize) -> String,
) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    // The normal fetch of a fixed-point format (`fixed8`, `fixed16`):
    // `texture, rest` are its arguments after the map's texture.
    let fixed_normal = |f: &str, t: &str, rest: &str| match table {
        Some(table) => format!("dm_normal_{f}_table({t}, {table}, {rest})"),
        None => format!("dm_normal_{f}({t}, {rest})"),
    };
    for (k, spec) in specs.iter().enumerate() {
        let t = tex(k);
        let _ = writeln!(s, "    {{\n        let m = {};", map(k));
        // One layer: `filtered` computes s (depth, texel) and f where the
        // layer applies. Along the ray the normal is decoded only if the
        // sample is taken; the tangent-plane distance needs it first (f
        // times |n . ray|, `ray` the map's direction or the ray from a
        // cube's centre), as `BakedMap::samples_with` does.
        let take = |s: &mut String, filtered: &str, normal: &str, ray: &str| {
            let _ = write!(
                s,
                "        {{\n            var f = DM_FAR;\n            var s = vec2<f32>(-1.0, 0.0);\n{filtered}"
            );
            match distance {
                Distance::AlongRay => {
                    let _ = writeln!(
                        s,
                        "            if dm_takes(acc.f, f) {{\n                var n = vec3<f32>(0.0);\n                \
                         if f < DM_FAR {{ n = {normal}; }}\n                acc = DmSample(f, n);\n            }}\n        }}"
                    );
                }
                Distance::TangentPlane => {
                    let _ = writeln!(
                        s,
                        "            var n = vec3<f32>(0.0);\n            \
                         if f < DM_FAR {{ n = {normal}; f = f * abs(dot(n, {ray})); }}\n            \
                         if dm_takes(acc.f, f) {{ acc = DmSample(f, n); }}\n        }}"
                    );
                }
            }
        };
        match *spec {
            MapSpec::Ortho { layers, format, .. } => {
                s.push_str("        let c = dm_ortho_coords(m, p);\n");
                let sides = match layers {
                    Layers::Front => vec![false],
                    Layers::Back => vec![true],
                    Layers::FrontBack => vec![false, true],
                };
                // Fixed16 keeps both layers in one texel: load it once.
                let both = format == Format::Fixed16 && layers == Layers::FrontBack;
                if both {
                    let _ = writeln!(
                        s,
                        "        var g = DmPair(vec4<f32>(-1.0), vec4<f32>(-1.0));\n        \
                         if c.w > 0.5 {{ g = dm_gather_fixed16_both({t}, c.xy, m); }}"
                    );
                }
                for back in sides {
                    let (gather, normal) = match format {
                        Format::Fixed16 => (
                            if both {
                                format!("g.{}", if back { "back" } else { "front" })
                            } else {
                                format!("dm_gather_fixed16({t}, {back}, c.xy, m)")
                            },
                            fixed_normal("fixed16", &t, &format!("{back}, c.xy, i32(s.y), m")),
                        ),
                        Format::Fixed8 | Format::Float => {
                            let f = if format == Format::Float {
                                "float"
                            } else {
                                "fixed8"
                            };
                            let layer = i32::from(back && layers == Layers::FrontBack);
                            let rest = format!("{layer}, c.xy, i32(s.y), m");
                            (
                                format!("dm_gather_{f}({t}, {layer}, c.xy, m)"),
                                if format == Format::Float {
                                    format!("dm_normal_float({t}, {rest})")
                                } else {
                                    fixed_normal(f, &t, &rest)
                                },
                            )
                        }
                    };
                    let side = if back { "back" } else { "front" };
                    let filtered = format!(
                        "            if c.w > 0.5 {{\n                s = dm_filter({gather}, c.xy, m);\n                \
                         f = dm_ortho_{side}(s, c.z, m);\n            }}\n"
                    );
                    take(&mut s, &filtered, &normal, "m.a.xyz");
                }
            }
            MapSpec::Cube { format, .. } => {
                let f = if format == Format::Float {
                    "float"
                } else {
                    "fixed8"
                };
                s.push_str("        let q = dm_cube_coords(m, p);\n");
                let filtered = format!(
                    "            s = dm_filter(dm_gather_{f}({t}, q.face, q.at, m), q.at, m);\n            \
                     f = dm_cube_f(s, q, m);\n"
                );
                let rest = "q.face, q.at, i32(s.y), m";
                let normal = if format == Format::Float {
                    format!("dm_normal_float({t}, {rest})")
                } else {
                    fixed_normal(f, &t, rest)
                };
                take(&mut s, &filtered, &normal, "dm_cube_ray(p, m)");
            }
        }
        s.push_str("    }\n");
    }
    s
}

/// Depths of four neighbouring texels are interpolated only if they differ
/// by less than this many texel widths (a surface steeper than about 72
/// degrees to the map's plane); across a larger jump, a silhouette, the
/// nearest texel is used, so no false surface appears between the object
/// and what lies behind it.
pub const SILHOUETTE_SLOPE: f32 = 3.0;

/// One texel: the normalised distance to the surface (`None` where the map
/// saw no surface) and the surface normal in object coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Texel {
    /// Depth in [0, 1]: over the depth range of an orthographic map, |P'| /
    /// [`CUBE_RANGE`] in a cube.
    pub depth: Option<f32>,
    /// The unit normal (meaningless where `depth` is `None`).
    pub normal: Vec3,
}

/// Which surface a layer holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The nearest surface along an orthographic map's direction.
    Front,
    /// The farthest surface along it.
    Back,
    /// Face k of a depth cube (0..6: +x, -x, +y, -y, +z, -z).
    CubeFace(u32),
}

/// An r x r grid of texels, rows from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    /// Which surface it holds.
    pub side: Side,
    /// `r * r` texels, row by row.
    pub texels: Vec<Texel>,
}

/// A map read back from the GPU: its spec, its frame and its layers (one or
/// two for an orthographic map, six faces for a cube).
#[derive(Clone, Debug, PartialEq)]
pub struct BakedMap {
    /// What was baked.
    pub spec: MapSpec,
    /// Where the map sits around its mesh ([`Frame::fit`]).
    pub frame: Frame,
    /// r: texels per side of every layer (the spec's resolution).
    pub resolution: u32,
    /// Front, back or both (in that order), or the six cube faces.
    pub layers: Vec<Layer>,
}

/// f and the normal there (object coordinates; zero where f is infinite).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// The paper's f(P) in object units: negative inside, positive
    /// outside, +inf where the map knows nothing.
    pub f: f32,
    /// The normal of the nearest texel that saw the surface (zero where `f`
    /// is infinite).
    pub normal: Vec3,
}

impl Sample {
    /// "Outside, far": what a map says where it knows nothing.
    pub const OUTSIDE: Sample = Sample {
        f: f32::INFINITY,
        normal: Vec3::ZERO,
    };

    /// Whether the point is inside the collider (f < 0).
    pub fn inside(&self) -> bool {
        self.f < 0.0
    }
}

/// The paper's combination rule: f = max f_i if every f_i < 0, else the
/// smallest f_i >= 0 (0 counts as outside: on the surface), computed
/// incrementally: take f_i when (f < 0 and f_i > f) or (f_i >= 0 and
/// f_i < f). `None` for no samples.
pub fn combine(samples: impl IntoIterator<Item = Sample>) -> Option<Sample> {
    let mut best: Option<Sample> = None;
    for s in samples {
        best = Some(match best {
            None => s,
            Some(b) if (b.f < 0.0 && s.f > b.f) || (s.f >= 0.0 && s.f < b.f) => s,
            Some(b) => b,
        });
    }
    best
}

/// Texel values of the fixed formats: depth code 0 means no surface,
/// otherwise depth = (code - 1) / 65534.
pub fn depth_from_code(code: u16) -> Option<f32> {
    (code != 0).then(|| (code - 1) as f32 / 65534.0)
}

/// The code of a depth in [0, 1] (what `depthmap.wgsl` writes).
pub fn depth_code(depth: f32) -> u16 {
    1 + (depth.clamp(0.0, 1.0) * 65534.0 + 0.5).floor() as u16
}

fn u16_at(b: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([b[i], b[i + 1]])
}

/// Decodes one texture's tightly packed texels. `Fixed16` gives two
/// layers' texels (front, back) per texel, every other format one.
pub fn decode_texels(format: Format, bytes: &[u8]) -> Vec<[Texel; 2]> {
    let oct = |code: u16| octahedral::decode(code as u32, OctBits::B16);
    let none = Texel {
        depth: None,
        normal: Vec3::ZERO,
    };
    match format {
        Format::Float => bytes
            .chunks_exact(16)
            .map(|c| {
                let v: [f32; 4] = bytemuck::pod_read_unaligned(c);
                let t = Texel {
                    depth: (v[3] >= 0.0).then_some(v[3]),
                    normal: Vec3::new(v[0], v[1], v[2]),
                };
                [t, none]
            })
            .collect(),
        Format::Fixed8 => bytes
            .chunks_exact(4)
            .map(|c| {
                let depth = depth_from_code(u16_at(c, 2));
                [
                    Texel {
                        depth,
                        normal: oct(u16_at(c, 0)),
                    },
                    none,
                ]
            })
            .collect(),
        Format::Fixed16 => bytes
            .chunks_exact(8)
            .map(|c| {
                [
                    Texel {
                        depth: depth_from_code(u16_at(c, 0)),
                        normal: oct(u16_at(c, 2)),
                    },
                    Texel {
                        depth: depth_from_code(u16_at(c, 4)),
                        normal: oct(u16_at(c, 6)),
                    },
                ]
            })
            .collect(),
    }
}

impl BakedMap {
    /// Builds a map from the bytes of its textures, in the order the bake
    /// renders them: front then back (one texture for `Fixed16`), or the
    /// six cube faces.
    pub fn from_textures(spec: MapSpec, frame: Frame, textures: &[Vec<u8>]) -> BakedMap {
        let format = spec.format();
        let resolution = spec.resolution();
        let take = |i: usize, half: usize| -> Vec<Texel> {
            decode_texels(format, &textures[i])
                .into_iter()
                .map(|t| t[half])
                .collect()
        };
        let layers = match spec {
            MapSpec::Ortho { layers, format, .. } => {
                let one = |side, i| Layer {
                    side,
                    texels: take(i, 0),
                };
                match (layers, format) {
                    (Layers::Front, _) => vec![one(Side::Front, 0)],
                    (Layers::Back, _) => vec![one(Side::Back, 0)],
                    (Layers::FrontBack, Format::Fixed16) => vec![
                        one(Side::Front, 0),
                        Layer {
                            side: Side::Back,
                            texels: take(0, 1),
                        },
                    ],
                    (Layers::FrontBack, _) => vec![one(Side::Front, 0), one(Side::Back, 1)],
                }
            }
            MapSpec::Cube { .. } => (0..6)
                .map(|k| Layer {
                    side: Side::CubeFace(k),
                    texels: take(k as usize, 0),
                })
                .collect(),
        };
        BakedMap {
            spec,
            frame,
            resolution,
            layers,
        }
    }

    /// f_i of each layer at an object-space point (an orthographic map with
    /// front and back gives two).
    pub fn samples(&self, p: Vec3) -> Vec<Sample> {
        self.samples_with(p, Distance::AlongRay)
    }

    /// [`BakedMap::samples`] measuring `distance`.
    pub fn samples_with(&self, p: Vec3, distance: Distance) -> Vec<Sample> {
        let mut out = self.samples_along_ray(p);
        if distance == Distance::TangentPlane {
            let ray = match self.frame {
                Frame::Ortho { direction, .. } => direction,
                Frame::Cube { centre, .. } => (p - centre).normalize_or_zero(),
            };
            for s in &mut out {
                if s.f.is_finite() {
                    s.f *= s.normal.dot(ray).abs();
                }
            }
        }
        out
    }

    /// The silhouette threshold as `(abs, rel)`: four depths (normalised)
    /// are interpolated when max - min <= abs + rel * max(max, 0.5).
    /// Orthographic: [`SILHOUETTE_SLOPE`] texel widths over z_scale; cube:
    /// that slope times the texel's angular width at the depth (the 0.5 is
    /// 1 / [`CUBE_RANGE`]). The update pass gets the same two numbers.
    pub fn jump(&self) -> (f32, f32) {
        jump(self.resolution, &self.frame)
    }

    fn samples_along_ray(&self, p: Vec3) -> Vec<Sample> {
        let r = self.resolution as f32;
        match self.frame {
            Frame::Ortho {
                map_from_object,
                z_scale,
                ..
            } => {
                let q = map_from_object.transform_point3(p);
                if !(q.x.abs() <= 1.0 && q.y.abs() <= 1.0) {
                    return vec![Sample::OUTSIDE; self.layers.len()];
                }
                let (ja, jr) = self.jump();
                let jump = |hi: f32| ja + jr * hi.max(0.5);
                let at = Vec2::new((q.x + 1.0) * 0.5 * r - 0.5, (1.0 - q.y) * 0.5 * r - 0.5);
                self.layers
                    .iter()
                    .map(|layer| match self.fetch(layer, at, jump) {
                        None => Sample::OUTSIDE,
                        Some((d, n)) => Sample {
                            f: match layer.side {
                                Side::Back => z_scale * (q.z - d),
                                _ => z_scale * (d - q.z),
                            },
                            normal: n,
                        },
                    })
                    .collect()
            }
            Frame::Cube { half, .. } => {
                let q = self.frame.to_map(p);
                let q = if q.length_squared() == 0.0 {
                    Vec3::new(1e-6, 0.0, 0.0)
                } else {
                    q
                };
                let Some((k, u, v)) = cube_face_of(q) else {
                    return vec![Sample::OUTSIDE];
                };
                let layer = &self.layers[k as usize];
                let at = Vec2::new((u + 1.0) * 0.5 * r - 0.5, (1.0 - v) * 0.5 * r - 0.5);
                let len = q.length();
                let (ja, jr) = self.jump();
                let jump = |hi: f32| ja + jr * hi.max(0.5);
                vec![match self.fetch(layer, at, jump) {
                    None => Sample::OUTSIDE,
                    Some((d, n)) => Sample {
                        f: (1.0 - d * CUBE_RANGE / len) * (half * q).length(),
                        normal: n,
                    },
                }]
            }
        }
    }

    /// The combined f of this map's layers.
    pub fn sample(&self, p: Vec3) -> Sample {
        combine(self.samples(p)).unwrap_or(Sample::OUTSIDE)
    }

    fn texel(&self, layer: &Layer, i: i64, j: i64) -> Texel {
        let r = self.resolution as i64;
        let (i, j) = (i.clamp(0, r - 1), j.clamp(0, r - 1));
        layer.texels[(j * r + i) as usize]
    }

    /// Depth and normal at continuous texel coordinates `at` (texel centres
    /// at integers): bilinear where the four texels saw a smooth surface
    /// (depths within `jump(max depth)`), else the nearest texel that saw
    /// the surface; `None` where none of the four did.
    fn fetch(&self, layer: &Layer, at: Vec2, jump: impl Fn(f32) -> f32) -> Option<(f32, Vec3)> {
        let (i0, j0) = (at.x.floor() as i64, at.y.floor() as i64);
        let (tx, ty) = (at.x - at.x.floor(), at.y - at.y.floor());
        let quad = [
            self.texel(layer, i0, j0),
            self.texel(layer, i0 + 1, j0),
            self.texel(layer, i0, j0 + 1),
            self.texel(layer, i0 + 1, j0 + 1),
        ];
        let nearest = quad[usize::from(tx >= 0.5) + 2 * usize::from(ty >= 0.5)];
        let depths: Option<Vec<f32>> = quad.iter().map(|t| t.depth).collect();
        if let Some(d) = depths {
            let (lo, hi) = d
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            if hi - lo <= jump(hi) {
                let top = d[0] + (d[1] - d[0]) * tx;
                let bottom = d[2] + (d[3] - d[2]) * tx;
                return Some((top + (bottom - top) * ty, nearest.normal));
            }
        }
        if nearest.depth.is_some() {
            return nearest.depth.map(|d| (d, nearest.normal));
        }
        // The nearest texel's centre missed the surface but the point may
        // not have (a texel at a silhouette): the nearest of the quad that
        // saw it. All four empty: no surface here.
        let centre = |k: usize| Vec2::new((k % 2) as f32, (k / 2) as f32);
        let t = Vec2::new(tx, ty);
        (0..4)
            .filter(|&k| quad[k].depth.is_some())
            .min_by(|&a, &b| {
                let (da, db) = (centre(a).distance(t), centre(b).distance(t));
                da.total_cmp(&db)
            })
            .and_then(|k| quad[k].depth.map(|d| (d, quad[k].normal)))
    }
}

/// [`BakedMap::jump`] of a map of `resolution` in `frame`.
pub fn jump(resolution: u32, frame: &Frame) -> (f32, f32) {
    let r = resolution as f32;
    match *frame {
        Frame::Ortho {
            map_from_object,
            z_scale,
            ..
        } => {
            // A texel's width in object units over z_scale, in depth units.
            let row0 = map_from_object.row(0).truncate().length();
            (SILHOUETTE_SLOPE * (2.0 / (r * row0)) / z_scale, 0.0)
        }
        Frame::Cube { .. } => (0.0, SILHOUETTE_SLOPE * (2.0 / r)),
    }
}

/// What distance a map's f_i measures. The default (what the update pass
/// uses, [`DEFAULT_DISTANCE`]) is [`Distance::TangentPlane`], chosen by
/// measurement (tests/depthmap_bake.rs, tests/depthmap_collide.rs): near
/// the surface its error against the exact signed distance is never worse
/// in the mean and much smaller at the maximum where surfaces are oblique
/// to every map (sphere, three 256^2 maps: max 0.72 texels against the
/// paper's 2.62; box, one cube: 0.04 against 0.98; on the sphere at 64^2
/// and 128^2 its max is 0.01 and 0.1 texel higher, its mean 0.03 lower),
/// and particles rained on
/// the sphere and torus stay outside the exact shape (closest approach
/// +0.004 and +0.003 with radius 0.01) where along the ray some end up
/// 0.005 inside. It costs a normal decode per layer instead of per taken
/// sample.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Distance {
    /// The paper's: along the map's projection (orthographic) or along the
    /// ray from the centre (cube). An upper bound of the distance to the
    /// surface, larger by 1 / |n . d| where the surface is oblique.
    AlongRay,
    /// The paper's f_i times |n . d|: the distance to the tangent plane at
    /// the surface point the texel saw (exact for planes, close to the
    /// Euclidean distance near smooth surfaces).
    #[default]
    TangentPlane,
}

/// A collider's maps (object coordinates).
#[derive(Clone, Debug, Default)]
pub struct Collider {
    /// Every map, combined by [`combine`].
    pub maps: Vec<BakedMap>,
    /// What each map's f_i measures (the update pass: [`DEFAULT_DISTANCE`]).
    pub distance: Distance,
}

impl Collider {
    /// f(P) combined over every layer of every map; [`Sample::OUTSIDE`]
    /// without maps or outside all of them.
    pub fn sample(&self, p: Vec3) -> Sample {
        combine(
            self.maps
                .iter()
                .flat_map(|m| m.samples_with(p, self.distance)),
        )
        .unwrap_or(Sample::OUTSIDE)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(f: f32) -> Sample {
        Sample {
            f,
            normal: Vec3::new(f, 0.0, 0.0),
        }
    }

    fn f_of(fs: &[f32]) -> Option<f32> {
        combine(fs.iter().map(|&f| s(f))).map(|x| x.f)
    }

    #[test]
    fn combination_rule_every_branch() {
        // No maps: nothing to say.
        assert_eq!(f_of(&[]), None);
        // One map: its value.
        assert_eq!(f_of(&[-0.5]), Some(-0.5));
        assert_eq!(f_of(&[0.5]), Some(0.5));
        // All negative: the largest (the nearest way out), in any order.
        assert_eq!(f_of(&[-0.3, -0.1, -0.7]), Some(-0.1));
        assert_eq!(f_of(&[-0.1, -0.3, -0.7]), Some(-0.1));
        // Any positive: the smallest positive, wherever the negatives are.
        assert_eq!(f_of(&[-0.3, 0.4, 0.2, -0.1]), Some(0.2));
        assert_eq!(f_of(&[0.4, -0.3, 0.2]), Some(0.2));
        assert_eq!(f_of(&[0.2, 0.4, -0.05]), Some(0.2));
        // All positive: the smallest.
        assert_eq!(f_of(&[0.9, 0.3, 0.5]), Some(0.3));
        // Zero is on the surface: it counts as outside and beats positives.
        assert_eq!(f_of(&[-0.2, 0.0]), Some(0.0));
        assert_eq!(f_of(&[0.0, -0.2, 0.3]), Some(0.0));
        // A map that knows nothing (+inf) never makes a point inside...
        assert_eq!(f_of(&[-0.2, f32::INFINITY, -0.1]), Some(f32::INFINITY));
        // ...and never hides a finite positive value.
        assert_eq!(f_of(&[f32::INFINITY, 0.3]), Some(0.3));
        // Outside every map: no collision.
        assert!(
            !combine([Sample::OUTSIDE, Sample::OUTSIDE])
                .unwrap()
                .inside()
        );
        // The normal travels with the chosen value.
        assert_eq!(combine([s(-0.3), s(0.2), s(0.4)]).unwrap().normal.x, 0.2);
    }

    #[test]
    fn the_wgsl_guard_uses_the_same_limit() {
        let line = format!("const DM_MAX_SUBSTEPS: f32 = {MAX_SUBSTEPS}.0;");
        assert!(LOOKUP_WGSL.contains(&line), "{line}");
    }

    #[test]
    fn depth_codes_round_trip() {
        for d in [0.0, 0.25, 0.5, 1.0] {
            let back = depth_from_code(depth_code(d)).unwrap();
            assert!((back - d).abs() <= 0.5 / 65534.0, "{d} {back}");
        }
        assert_eq!(depth_from_code(0), None);
    }

    /// A 4x4 front map of a step: the left half at depth 0.2, the right
    /// half at 0.8 (e.g. an object in front of a far floor).
    fn step_map() -> BakedMap {
        let spec = MapSpec::Ortho {
            direction: Vec3::Z,
            resolution: 8,
            layers: Layers::Front,
            format: Format::Float,
        };
        let frame = Frame::ortho(&[Vec3::splat(-1.0), Vec3::splat(1.0)], Vec3::Z, 8);
        let texels = (0..64)
            .map(|i| Texel {
                depth: Some(if i % 8 < 4 { 0.2 } else { 0.8 }),
                normal: -Vec3::Z,
            })
            .collect();
        BakedMap {
            spec,
            frame,
            resolution: 8,
            layers: vec![Layer {
                side: Side::Front,
                texels,
            }],
        }
    }

    #[test]
    fn silhouettes_make_no_false_surface() {
        let m = step_map();
        let Frame::Ortho {
            map_from_object,
            z_scale,
            ..
        } = m.frame
        else {
            unreachable!()
        };
        let inv = map_from_object.inverse();
        // Just left of the step, between texel centres 3 and 4: the depth is
        // the left texel's 0.2, not a ramp towards 0.8.
        for x in [-0.05f32, -0.01] {
            let p = inv.transform_point3(Vec3::new(x, 0.0, 0.5));
            let f = m.sample(p).f;
            assert!((f - z_scale * (0.2 - 0.5)).abs() < 1e-4, "x {x}: f {f}");
        }
        let p = inv.transform_point3(Vec3::new(0.05, 0.0, 0.5));
        assert!((m.sample(p).f - z_scale * 0.3).abs() < 1e-4);
        // Within a flat region depths interpolate (and equal the plateau).
        let p = inv.transform_point3(Vec3::new(-0.6, 0.3, 0.1));
        assert!((m.sample(p).f - z_scale * 0.1).abs() < 1e-4);
    }

    #[test]
    fn outside_the_footprint_and_empty_texels_say_outside() {
        let mut m = step_map();
        let Frame::Ortho {
            map_from_object, ..
        } = m.frame
        else {
            unreachable!()
        };
        let inv = map_from_object.inverse();
        // Deep behind the front surface but beside the map: no collision.
        let beside = inv.transform_point3(Vec3::new(1.2, 0.0, 0.9));
        assert_eq!(m.sample(beside), Sample::OUTSIDE);
        // Texels that saw nothing: no surface in those columns...
        for t in &mut m.layers[0].texels[..32] {
            t.depth = None;
        }
        let p = inv.transform_point3(Vec3::new(0.0, 0.6, 0.9));
        assert_eq!(m.sample(p), Sample::OUTSIDE);
        // ...but next to a texel that did, that texel answers (a point
        // inside near a silhouette still collides).
        let p = inv.transform_point3(Vec3::new(-0.6, 0.05, 0.9));
        assert!(m.sample(p).inside(), "{:?}", m.sample(p));
    }
}
