//! The transform T from object to map coordinates, fitted to a mesh.
//!
//! Orthographic: P' = T P with P'.x, P'.y in [-1, 1] over the footprint
//! (x right, y up, as clip space) and P'.z in [0, 1] over the depth range
//! along the direction; z_scale is the depth range in object units, so
//! z_scale (dist - P'.z) is a distance in object units. T is also the clip
//! transform the bake renders with (w = 1). Texel (i, j), row j from the
//! top, covers P'.x in [2i/r - 1, 2(i+1)/r - 1] and P'.y in
//! [1 - 2(j+1)/r, 1 - 2j/r].
//!
//! Depth cube: P' = (P - c) / s, c the centre of the mesh's bounds and s
//! their half extents (padded); face k looks along axis k/2, positive for
//! even k. Inside the bounds |P'| <= sqrt(3); the stored distance is |P'|
//! divided by [`CUBE_RANGE`].

use glam::{Mat4, Vec3, Vec4};

/// The largest |P'| a cube stores (the bake's far plane); inside the padded
/// bounds |P'| <= sqrt(3) < 2.
pub const CUBE_RANGE: f32 = 2.0;
/// The cube faces' near plane in P' units.
pub const CUBE_NEAR: f32 = 1e-3;

/// Where a map sits relative to its mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Frame {
    /// An orthographic map: P' = T P.
    Ortho {
        /// T: object to map coordinates (and clip space of the bake).
        map_from_object: Mat4,
        /// The depth range in object units: f = z_scale (dist - P'.z) is
        /// in object units.
        z_scale: f32,
        /// The unit projection direction in object coordinates.
        direction: Vec3,
    },
    /// A depth cube: P' = (P - centre) / half.
    Cube {
        /// c: the centre of the mesh's bounds (object coordinates).
        centre: Vec3,
        /// s: the half extents, so P' = (P - centre) / half.
        half: Vec3,
    },
}

/// An orthonormal basis (x, y) across `d` (unit) with x, y, d right-handed.
pub fn basis(d: Vec3) -> (Vec3, Vec3) {
    let up = if d.y.abs() < 0.9 { Vec3::Y } else { Vec3::Z };
    let x = up.cross(d).normalize();
    let y = d.cross(x);
    (x, y)
}

impl Frame {
    /// The orthographic frame of a map along `direction` that holds every
    /// vertex, with one texel of margin around the footprint (so the
    /// outline never touches the border) and 1% in depth.
    pub fn ortho(positions: &[Vec3], direction: Vec3, resolution: u32) -> Frame {
        let d = direction.normalize();
        let (x, y) = basis(d);
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for p in positions {
            let q = Vec3::new(x.dot(*p), y.dot(*p), d.dot(*p));
            lo = lo.min(q);
            hi = hi.max(q);
        }
        let centre = (lo + hi) * 0.5;
        let r = resolution.max(1) as f32;
        // Half widths with a texel of margin: h = e + 2h/r, so h = e r / (r - 2).
        let half = ((hi - lo) * 0.5).max(Vec3::splat(1e-6)) * (r / (r - 2.0).max(1.0));
        let depth = (hi.z - lo.z).max(1e-6);
        let (z0, z_scale) = (lo.z - 0.01 * depth, 1.02 * depth);
        // Rows of T: P'.x = (x.P - cx) / hx, P'.y = (y.P - cy) / hy, P'.z = (d.P - z0) / z_scale.
        let t = Mat4::from_cols(
            Vec4::new(x.x / half.x, y.x / half.y, d.x / z_scale, 0.0),
            Vec4::new(x.y / half.x, y.y / half.y, d.y / z_scale, 0.0),
            Vec4::new(x.z / half.x, y.z / half.y, d.z / z_scale, 0.0),
            Vec4::new(-centre.x / half.x, -centre.y / half.y, -z0 / z_scale, 1.0),
        );
        Frame::Ortho {
            map_from_object: t,
            z_scale,
            direction: d,
        }
    }

    /// The depth cube from the centre of the mesh's bounds, padded by 1%.
    pub fn cube(positions: &[Vec3]) -> Frame {
        let (lo, hi) = positions.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        Frame::Cube {
            centre: (lo + hi) * 0.5,
            half: ((hi - lo) * 0.5 * 1.01).max(Vec3::splat(1e-6)),
        }
    }

    /// The frame `spec` gets around a mesh with these vertices (what the
    /// bake renders with and the lookup reads by).
    pub fn fit(spec: &super::MapSpec, positions: &[Vec3]) -> Frame {
        match *spec {
            super::MapSpec::Ortho {
                direction,
                resolution,
                ..
            } => Frame::ortho(positions, direction, resolution),
            super::MapSpec::Cube { .. } => Frame::cube(positions),
        }
    }

    /// The larger side of a texel in object units: across the footprint
    /// for an orthographic map (its two axes may differ), at the bounds'
    /// widest half extent for a cube. What the tunnelling guard steps by.
    pub fn texel(&self, resolution: u32) -> f32 {
        let r = resolution.max(1) as f32;
        match *self {
            Frame::Ortho {
                map_from_object, ..
            } => {
                let row = |k: usize| map_from_object.row(k).truncate().length();
                2.0 / (r * row(0).min(row(1)))
            }
            Frame::Cube { half, .. } => 2.0 * half.max_element() / r,
        }
    }

    /// P' of an object-space point.
    pub fn to_map(&self, p: Vec3) -> Vec3 {
        match *self {
            Frame::Ortho {
                map_from_object, ..
            } => map_from_object.transform_point3(p),
            Frame::Cube { centre, half } => (p - centre) / half,
        }
    }

    /// The object-to-map matrix (for a cube: the scale and translation).
    pub fn map_from_object(&self) -> Mat4 {
        match *self {
            Frame::Ortho {
                map_from_object, ..
            } => map_from_object,
            Frame::Cube { centre, half } => {
                Mat4::from_scale(1.0 / half) * Mat4::from_translation(-centre)
            }
        }
    }
}

/// Cube face `k` (0..6: +x, -x, +y, -y, +z, -z): the axis, its sign, and
/// the two axes across it (u, v) in that order.
pub fn cube_face(k: u32) -> (usize, f32, usize, usize) {
    let a = (k / 2) as usize;
    let s = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
    (a, s, (a + 1) % 3, (a + 2) % 3)
}

/// The clip transform of cube face `k` from P': x = P'_u, y = P'_v,
/// w = s P'_a, depth increasing with w from [`CUBE_NEAR`] to [`CUBE_RANGE`].
pub fn cube_face_clip(k: u32) -> Mat4 {
    let (a, s, u, v) = cube_face(k);
    let (n, f) = (CUBE_NEAR, CUBE_RANGE);
    let mut rows = [Vec4::ZERO; 4];
    rows[0][u] = 1.0;
    rows[1][v] = 1.0;
    rows[2][a] = s * f / (f - n);
    rows[2][3] = -f * n / (f - n);
    rows[3][a] = s;
    Mat4::from_cols(rows[0], rows[1], rows[2], rows[3]).transpose()
}

/// The face of a direction in P' and its face coordinates (u/w, v/w) in
/// [-1, 1]; `None` at the centre.
pub fn cube_face_of(p: Vec3) -> Option<(u32, f32, f32)> {
    let m = p.abs();
    let a = if m.x >= m.y && m.x >= m.z {
        0
    } else if m.y >= m.z {
        1
    } else {
        2
    };
    let w = m[a];
    if w <= 0.0 {
        return None;
    }
    let k = 2 * a as u32 + u32::from(p[a] < 0.0);
    let (_, _, u, v) = cube_face(k);
    Some((k, p[u] / w, p[v] / w))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ortho_frame_holds_the_mesh() {
        let pts = [Vec3::new(-1.0, -2.0, -3.0), Vec3::new(1.0, 2.0, 3.0)];
        for d in [Vec3::X, -Vec3::Y, Vec3::new(1.0, 1.0, 0.0)] {
            let f = Frame::ortho(&pts, d, 64);
            for p in pts {
                let q = f.to_map(p);
                assert!(
                    q.x.abs() < 1.0 && q.y.abs() < 1.0 && q.z > 0.0 && q.z < 1.0,
                    "{d} {q}"
                );
            }
            let Frame::Ortho { z_scale, .. } = f else {
                unreachable!()
            };
            // Moving one unit along the direction moves P'.z by 1 / z_scale.
            let dz = f.to_map(pts[0] + d.normalize()).z - f.to_map(pts[0]).z;
            assert!((dz * z_scale - 1.0).abs() < 1e-4, "{d}: {dz} {z_scale}");
        }
    }

    #[test]
    fn texels_are_the_larger_side() {
        // A thin plate seen edge-on: one axis of the footprint is 0.04
        // wide, the other 2; the guard must step by the wide one.
        let pts = [Vec3::new(-1.0, -1.0, -0.02), Vec3::new(1.0, 1.0, 0.02)];
        let r = 128;
        let wide = 2.0 / (r as f32 - 2.0);
        for d in [Vec3::X, Vec3::Y, Vec3::Z] {
            let t = Frame::ortho(&pts, d, r).texel(r);
            assert!((t - wide).abs() < 1e-5, "{d}: {t} vs {wide}");
        }
        let cube = Frame::cube(&pts).texel(64);
        assert!((cube - 2.0 * 1.01 / 64.0).abs() < 1e-6, "{cube}");
    }

    #[test]
    fn cube_faces_project_their_own_directions() {
        for k in 0..6 {
            let (a, s, u, v) = cube_face(k);
            let mut p = Vec3::ZERO;
            p[a] = s * 0.5;
            p[u] = 0.25;
            p[v] = -0.1;
            let c = cube_face_clip(k) * p.extend(1.0);
            assert!(
                (c.x / c.w - 0.5).abs() < 1e-6 && (c.y / c.w + 0.2).abs() < 1e-6,
                "{k} {c}"
            );
            let z = c.z / c.w;
            assert!(z > 0.0 && z < 1.0, "{k}: {z}");
            assert_eq!(cube_face_of(p).map(|f| f.0), Some(k));
        }
    }
}
