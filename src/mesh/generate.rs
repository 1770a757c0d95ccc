//! Procedural meshes: closed ones outward-facing (counter-clockwise seen
//! from outside), and one open sheet (the leaf, counter-clockwise seen
//! from above). `examples/make_meshes.rs` writes the shipped `meshes/*.obj`
//! with these functions; `meshes/README.md` lists the parameters.

use std::f32::consts::{PI, TAU};

use glam::Vec3;

use super::Mesh;

/// A surface of revolution about +y of a profile `(radius, y)` running from
/// the bottom pole (radius 0) to the top pole (radius 0): closed, with
/// `segments` around. Profile points between the poles must have radius > 0.
pub fn revolve(profile: &[(f32, f32)], segments: u32) -> Mesh {
    let n = profile.len();
    assert!(
        n >= 3 && segments >= 3,
        "a profile needs two poles and a point between"
    );
    let mut positions = vec![Vec3::new(0.0, profile[0].1, 0.0)];
    for &(r, y) in &profile[1..n - 1] {
        for j in 0..segments {
            let a = TAU * j as f32 / segments as f32;
            positions.push(Vec3::new(r * a.cos(), y, -r * a.sin()));
        }
    }
    let top = positions.len() as u32;
    positions.push(Vec3::new(0.0, profile[n - 1].1, 0.0));
    let ring = |k: u32, j: u32| 1 + k * segments + j % segments;
    let rings = (n - 2) as u32;
    let mut triangles = Vec::new();
    for j in 0..segments {
        triangles.push([0, ring(0, j + 1), ring(0, j)]);
        for k in 0..rings - 1 {
            let (a, b, c, d) = (
                ring(k, j),
                ring(k, j + 1),
                ring(k + 1, j),
                ring(k + 1, j + 1),
            );
            triangles.push([a, b, d]);
            triangles.push([a, d, c]);
        }
        triangles.push([top, ring(rings - 1, j), ring(rings - 1, j + 1)]);
    }
    Mesh {
        positions,
        triangles,
    }
}

/// A UV sphere of `radius` at the origin: `rings` latitude bands.
pub fn sphere(radius: f32, segments: u32, rings: u32) -> Mesh {
    let profile: Vec<(f32, f32)> = (0..=rings)
        .map(|k| {
            let t = PI * k as f32 / rings as f32;
            let (r, y) = (radius * t.sin(), -radius * t.cos());
            (if k == 0 || k == rings { 0.0 } else { r }, y)
        })
        .collect();
    revolve(&profile, segments)
}

/// An axis-aligned box with the given half extents, centred at the origin.
pub fn cuboid(half: Vec3) -> Mesh {
    let positions = (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { -half.x } else { half.x },
                if i & 2 == 0 { -half.y } else { half.y },
                if i & 4 == 0 { -half.z } else { half.z },
            )
        })
        .collect();
    // Each face as a quad, counter-clockwise seen from outside.
    let quads = [
        [0, 4, 6, 2], // -x
        [1, 3, 7, 5], // +x
        [0, 1, 5, 4], // -y
        [2, 6, 7, 3], // +y
        [0, 2, 3, 1], // -z
        [4, 5, 7, 6], // +z
    ];
    let triangles = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    Mesh {
        positions,
        triangles,
    }
}

/// A torus about +y: `major` radius of the tube's centre line, `minor`
/// radius of the tube.
pub fn torus(major: f32, minor: f32, segments: u32, tube_segments: u32) -> Mesh {
    let mut positions = Vec::new();
    for i in 0..segments {
        let a = TAU * i as f32 / segments as f32;
        for j in 0..tube_segments {
            let b = TAU * j as f32 / tube_segments as f32;
            let r = major + minor * b.cos();
            positions.push(Vec3::new(r * a.cos(), minor * b.sin(), -r * a.sin()));
        }
    }
    let id = |i: u32, j: u32| (i % segments) * tube_segments + j % tube_segments;
    let mut triangles = Vec::new();
    for i in 0..segments {
        for j in 0..tube_segments {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i, j + 1), id(i + 1, j + 1));
            triangles.push([a, b, d]);
            triangles.push([a, d, c]);
        }
    }
    Mesh {
        positions,
        triangles,
    }
}

/// A statue-like closed surface of revolution, 2 units tall, standing on
/// y = 0: a round pedestal, a tapering body with shoulders, a neck and a
/// head. The profile, bottom to top, as `(radius, y)`.
pub const STATUE_PROFILE: &[(f32, f32)] = &[
    (0.0, 0.0),
    (0.60, 0.0),
    (0.60, 0.25),
    (0.50, 0.30),
    (0.32, 0.32),
    (0.30, 0.60),
    (0.26, 0.95),
    (0.30, 1.25),
    (0.38, 1.38),
    (0.30, 1.48),
    (0.12, 1.54),
    (0.11, 1.60),
];

/// The statue: [`STATUE_PROFILE`] topped by a spherical head of radius
/// 0.22, in `head_rings` steps of latitude from the neck to the top pole at
/// y = 2, revolved with `segments` around ([`revolve`]; it panics for
/// `segments < 3`).
pub fn statue(segments: u32, head_rings: u32) -> Mesh {
    let mut profile = STATUE_PROFILE.to_vec();
    // The head: a sphere of radius 0.22 centred at y = 1.78, from where the
    // neck meets it to the top pole.
    let (c, r) = (1.78f32, 0.22f32);
    let start = ((1.60 - c) / r).asin(); // angle below the equator
    for k in 0..=head_rings {
        let t = start + (PI / 2.0 - start) * k as f32 / head_rings as f32;
        let rad = if k == head_rings { 0.0 } else { r * t.cos() };
        let y = c + r * t.sin();
        if k == 0 && (rad - 0.11).abs() < 0.02 {
            continue; // the neck's last point already sits here
        }
        profile.push((rad, y));
    }
    revolve(&profile, segments)
}

/// A leaf for mesh particles: an open sheet, 1 long along x (from -0.5 to
/// 0.5) and 0.5 across at its widest, folded along its midrib so its edges
/// stand 0.04 above it, counter-clockwise seen from above (+y), in
/// `segments` steps along its length (`4 * (segments - 1)` triangles; it
/// panics for `segments < 2`).
pub fn leaf(segments: u32) -> Mesh {
    assert!(segments >= 2, "a leaf needs 2 segments or more");
    let n = segments;
    let x = |i: u32| i as f32 / n as f32 - 0.5;
    // Half the width at step i: 0 at the tip and the stalk.
    let half = |i: u32| 0.25 * (PI * i as f32 / n as f32).sin().powf(0.8);
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    // The midrib's points 0..=n, then each inner step's two edge points.
    for i in 0..=n {
        positions.push(Vec3::new(x(i), 0.0, 0.0));
    }
    let edge = |i: u32, side: u32| n + 1 + 2 * (i - 1) + side;
    for i in 1..n {
        let lift = 0.16 * half(i);
        positions.push(Vec3::new(x(i), lift, -half(i))); // side 0: -z
        positions.push(Vec3::new(x(i), lift, half(i))); // side 1: +z
    }
    for i in 0..n {
        let (a, b) = (i, i + 1);
        for side in 0..2 {
            let quad: Vec<u32> = [(i, side), (i + 1, side)]
                .iter()
                .filter(|(k, _)| *k >= 1 && *k < n)
                .map(|&(k, s)| edge(k, s))
                .collect();
            let mut corners = vec![a, b];
            corners.extend(quad.iter().rev());
            // A fan over the midrib segment and its edge points, each
            // wound to face up.
            for t in 1..corners.len() - 1 {
                let tri = [corners[0], corners[t], corners[t + 1]];
                let [p, q, r] = tri.map(|k| positions[k as usize]);
                let up = (q - p).cross(r - p).y > 0.0;
                triangles.push(if up { tri } else { [tri[0], tri[2], tri[1]] });
            }
        }
    }
    Mesh {
        positions,
        triangles,
    }
}

/// The volume enclosed (positive for outward-facing triangles).
pub fn signed_volume(m: &Mesh) -> f32 {
    m.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_meshes_are_closed_and_outward() {
        let meshes = [
            ("sphere", sphere(1.0, 32, 16), 4.0 / 3.0 * PI),
            ("box", cuboid(Vec3::new(1.0, 0.5, 0.25)), 1.0),
            ("torus", torus(1.0, 0.3, 32, 16), 2.0 * PI * PI * 1.0 * 0.09),
            ("statue", statue(32, 8), 0.0),
        ];
        for (name, m, volume) in meshes {
            assert_eq!(m.boundary_edges(), 0, "{name} is open");
            let v = signed_volume(&m);
            assert!(v > 0.0, "{name} faces inward: volume {v}");
            if volume > 0.0 {
                assert!(
                    (v - volume).abs() < 0.05 * volume,
                    "{name}: volume {v}, expected {volume}"
                );
            }
        }
    }

    #[test]
    fn the_leaf_is_one_sheet_facing_up() {
        let m = leaf(8);
        assert_eq!(m.triangles.len(), 4 * 7);
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            let n = (b - a).cross(c - a);
            assert!(n.length() > 1e-6, "degenerate triangle {t:?}");
            assert!(n.normalize().y > 0.9, "triangle {t:?} faces {n}");
        }
        // One sheet: every edge is shared by at most two triangles, and the
        // outline (the boundary) runs round both sides.
        assert_eq!(m.boundary_edges(), 2 * 8);
        let (lo, hi) = m.bounds();
        assert!((hi.x - lo.x - 1.0).abs() < 1e-6 && (hi.z - lo.z - 0.5).abs() < 0.01);
    }
}
