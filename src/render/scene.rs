//! What the renderer draws besides sprites, derived from the IR: the
//! colliders as triangle meshes (a finite patch for a plane, spheres,
//! boxes, the mesh colliders' own triangles). Pure Rust; no wgpu here. The
//! box around the scene is [`crate::scene`]'s.

use glam::Vec3;

use crate::ir::{self, Shape};
use crate::scene::colliders;
pub use crate::scene::{drop_onto_planes, scene_bounds};

/// A triangle list with a normal per vertex (counter-clockwise seen from
/// the side the normal points to).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// position xyz, normal xyz.
    pub vertices: Vec<[f32; 6]>,
    /// Three vertex indices per triangle.
    pub indices: Vec<u32>,
    /// Each collider's indices and the movable collider it is, if the app
    /// moves it (`movable: true`), in the order of the effect's colliders.
    pub parts: Vec<Part>,
}

/// One collider's share of a [`Mesh`].
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// Its range of [`Mesh::indices`].
    pub indices: std::ops::Range<u32>,
    /// Index into the effect's movable colliders.
    pub movable: Option<u32>,
}

impl Mesh {
    fn vertex(&mut self, p: Vec3, n: Vec3) -> u32 {
        self.vertices.push([p.x, p.y, p.z, n.x, n.y, n.z]);
        self.vertices.len() as u32 - 1
    }

    fn quad(&mut self, corners: [Vec3; 4], n: Vec3) {
        let i: Vec<u32> = corners.iter().map(|c| self.vertex(*c, n)).collect();
        self.indices.extend([i[0], i[1], i[2], i[0], i[2], i[3]]);
    }

    /// Turns the mesh inside out (a container is seen from inside).
    fn flip(&mut self) {
        for v in &mut self.vertices {
            v[3] = -v[3];
            v[4] = -v[4];
            v[5] = -v[5];
        }
        for t in self.indices.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
    }

    fn append(&mut self, other: Mesh) {
        let base = self.vertices.len() as u32;
        self.vertices.extend(other.vertices);
        self.indices
            .extend(other.indices.into_iter().map(|i| i + base));
    }
}

/// Every collider of every system as one mesh, systems in order: system
/// `i`'s movable collider `m` is movable `m` plus the movable colliders of
/// the systems before it, and its mesh collider `k` is drawn from
/// `rebaked(i, k)` where that gives vertices (see [`collider_mesh_with`]).
pub fn effect_collider_mesh(
    systems: &[&ir::System],
    around: Vec3,
    extent: f32,
    rebaked: &dyn Fn(usize, usize) -> Option<crate::mesh::Mesh>,
) -> Mesh {
    let mut all = Mesh::default();
    let mut movable_before = 0;
    for (i, fx) in systems.iter().enumerate() {
        let mut m = collider_mesh_with(fx, around, extent, &|k| rebaked(i, k));
        let start = all.indices.len() as u32;
        for p in &mut m.parts {
            p.indices = p.indices.start + start..p.indices.end + start;
            p.movable = p.movable.map(|k| k + movable_before);
        }
        let parts = std::mem::take(&mut m.parts);
        all.append(m);
        all.parts.extend(parts);
        movable_before += fx.movable_colliders.len() as u32;
    }
    all
}

/// Every analytic collider as one mesh. A plane becomes a square patch
/// under `around`, `extent` to a side.
pub fn collider_mesh(fx: &ir::System, around: Vec3, extent: f32) -> Mesh {
    collider_mesh_with(fx, around, extent, &|_| None)
}

/// [`collider_mesh`] with mesh collider `k` (in the order of the effect's
/// mesh colliders) drawn from `rebaked(k)` where that gives vertices (a
/// rebake's, placed), else from its file.
pub fn collider_mesh_with(
    fx: &ir::System,
    around: Vec3,
    extent: f32,
    rebaked: &dyn Fn(usize) -> Option<crate::mesh::Mesh>,
) -> Mesh {
    let mut all = Mesh::default();
    let mut meshes = 0;
    for c in colliders(fx) {
        let start = all.indices.len() as u32;
        let part = match &c.shape {
            Shape::Mesh(_) => {
                meshes += 1;
                rebaked(meshes - 1).map(|m| {
                    let vertices = m.flat_vertices();
                    Mesh {
                        indices: (0..vertices.len() as u32).collect(),
                        vertices,
                        parts: Vec::new(),
                    }
                })
            }
            _ => None,
        };
        all.append(part.unwrap_or_else(|| shape_mesh(&c.shape, around, extent)));
        all.parts.push(Part {
            indices: start..all.indices.len() as u32,
            movable: c.movable,
        });
    }
    all
}

fn shape_mesh(shape: &Shape, around: Vec3, extent: f32) -> Mesh {
    let mut m = Mesh::default();
    match shape {
        Shape::Mesh(mesh) => {
            m.vertices = mesh.mesh.flat_vertices();
            m.indices = (0..m.vertices.len() as u32).collect();
        }
        Shape::Plane { normal, offset } => {
            let n = Vec3::from_array(*normal).normalize_or_zero();
            if n == Vec3::ZERO {
                return m;
            }
            let c = around - n * (around.dot(n) - offset);
            let (t, b) = n.any_orthonormal_pair();
            let h = extent * 0.5;
            let corners = [
                c - t * h - b * h,
                c + t * h - b * h,
                c + t * h + b * h,
                c - t * h + b * h,
            ];
            // Wound counter-clockwise around n.
            if (corners[1] - corners[0])
                .cross(corners[2] - corners[0])
                .dot(n)
                > 0.0
            {
                m.quad(corners, n);
            } else {
                m.quad([corners[0], corners[3], corners[2], corners[1]], n);
            }
        }
        Shape::Sphere {
            center,
            radius,
            inside,
        } => {
            let c = Vec3::from_array(*center);
            let (rings, segments) = (16u32, 32u32);
            for i in 0..=rings {
                let theta = std::f32::consts::PI * i as f32 / rings as f32;
                // Exactly zero at the poles (sin(pi) in f32 is not).
                let (st, ct) = match i {
                    0 => (0.0, 1.0),
                    _ if i == rings => (0.0, -1.0),
                    _ => theta.sin_cos(),
                };
                for j in 0..=segments {
                    let phi = std::f32::consts::TAU * j as f32 / segments as f32;
                    let n = Vec3::new(st * phi.cos(), ct, st * phi.sin());
                    m.vertex(c + n * *radius, n);
                }
            }
            let row = segments + 1;
            for i in 0..rings {
                for j in 0..segments {
                    let a = i * row + j;
                    let b = a + row;
                    m.indices.extend([a, a + 1, b, a + 1, b + 1, b]);
                }
            }
            if *inside {
                m.flip();
            }
        }
        Shape::Box {
            center,
            half,
            inside,
        } => {
            let c = Vec3::from_array(*center);
            let h = Vec3::from_array(*half).abs();
            for axis in 0..3 {
                for sign in [-1.0f32, 1.0] {
                    let mut n = Vec3::ZERO;
                    n[axis] = sign;
                    let u = Vec3::from_array([
                        (axis == 1) as u8 as f32,
                        (axis == 2) as u8 as f32,
                        (axis == 0) as u8 as f32,
                    ]);
                    let v = n.cross(u);
                    let face = c + n * h;
                    let (hu, hv) = (u * h, v * h);
                    m.quad(
                        [
                            face - hu - hv,
                            face + hu - hv,
                            face + hu + hv,
                            face - hu + hv,
                        ],
                        n,
                    );
                }
            }
            if *inside {
                m.flip();
            }
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle faces the way its vertices' normals point.
    fn outward(m: &Mesh) -> bool {
        m.indices.chunks_exact(3).all(|t| {
            let p = |i: u32| {
                Vec3::new(
                    m.vertices[i as usize][0],
                    m.vertices[i as usize][1],
                    m.vertices[i as usize][2],
                )
            };
            let n = |i: u32| {
                Vec3::new(
                    m.vertices[i as usize][3],
                    m.vertices[i as usize][4],
                    m.vertices[i as usize][5],
                )
            };
            let face = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]));
            // Degenerate triangles at a sphere's poles do not count.
            face.length() < 1e-9 || face.dot(n(t[0]) + n(t[1]) + n(t[2])) > 0.0
        })
    }

    #[test]
    fn meshes_face_outward_and_containers_inward() {
        let shapes = [
            Shape::Plane {
                normal: [0.0, 1.0, 0.0],
                offset: 0.5,
            },
            Shape::Plane {
                normal: [1.0, 1.0, 0.0],
                offset: 0.0,
            },
            Shape::Sphere {
                center: [0.0, 1.0, 0.0],
                radius: 0.8,
                inside: false,
            },
            Shape::Box {
                center: [1.0, 0.0, 0.0],
                half: [1.0, 2.0, 3.0],
                inside: false,
            },
        ];
        for s in &shapes {
            let m = shape_mesh(s, Vec3::new(0.0, 2.0, 0.0), 4.0);
            assert!(!m.indices.is_empty() && outward(&m), "{s:?}");
        }
        let inside = Shape::Box {
            center: [0.0; 3],
            half: [1.0; 3],
            inside: true,
        };
        let m = shape_mesh(&inside, Vec3::ZERO, 1.0);
        // Normals point to the centre.
        assert!(
            m.vertices
                .iter()
                .all(|v| Vec3::new(v[0], v[1], v[2]).dot(Vec3::new(v[3], v[4], v[5])) < 0.0)
        );
        assert!(outward(&m));
        // The plane patch lies in the plane, centred under the point.
        let p = shape_mesh(&shapes[0], Vec3::new(1.0, 5.0, 2.0), 4.0);
        assert!(p.vertices.iter().all(|v| (v[1] - 0.5).abs() < 1e-5));
        let cx: f32 = p.vertices.iter().map(|v| v[0]).sum::<f32>() / 4.0;
        assert!((cx - 1.0).abs() < 1e-5);
    }

    #[test]
    fn bounds_of_a_shipped_effect() {
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/pipelines/snow.ron"))
                .expect("snow.ron");
        let c = crate::compile_str("snow.ron", &text)
            .expect("snow compiles")
            .compiled;
        let mut b = scene_bounds(c.irs());
        // The spawn box (y = 4, 3 to a side) and the rock (r 0.8 at y 0.8).
        assert!(
            (b.min.x + 3.0).abs() < 1e-5 && (b.max.y - 4.1).abs() < 1e-5,
            "{b:?}"
        );
        assert!(b.min.y.abs() < 1e-5, "{b:?}");
        drop_onto_planes(c.irs(), &mut b);
        assert!(b.min.y.abs() < 1e-5);
        let mesh = collider_mesh(&c.system("snow").expect("its system").ir, b.center(), 8.0);
        assert!(mesh.indices.len() > 6, "a plane and a sphere");
    }
}
