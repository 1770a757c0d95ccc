//! Bytes in, through `snowdrift::mesh::parse_obj` (what a `Collide(shape:
//! Mesh(file: ..))` loads), out comes a mesh or an error. Asserts: no
//! panic; an accepted mesh has triangles, every index in range and every
//! position finite (no NaN or infinity accepted, before or after the
//! placement); the error message renders. The derived data the bake uses
//! (bounds, flat vertices with normals) must be finite too.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use snowdrift::mesh::{Placement, parse_obj};

fuzz_target!(|data: &[u8]| {
    // A placement that scales, turns and moves, so overflow in it shows.
    let placements = [
        Placement::default(),
        Placement {
            scale: 2.5,
            rotate_deg: glam_vec(30.0, 45.0, 60.0),
            translate: glam_vec(1.0, -2.0, 3.0),
        },
    ];
    for placement in &placements {
        match parse_obj(Path::new("fuzz.obj"), data, placement) {
            Err(e) => {
                let msg = e.to_string();
                assert!(msg.contains("fuzz.obj"), "error without the file: {msg}");
            }
            Ok(loaded) => {
                let m = &loaded.mesh;
                assert!(!m.triangles.is_empty(), "accepted a mesh without faces");
                let n = m.positions.len();
                for t in &m.triangles {
                    assert!(
                        t.iter().all(|&i| (i as usize) < n),
                        "triangle {t:?} indexes past {n} positions"
                    );
                }
                for (i, p) in m.positions.iter().enumerate() {
                    assert!(p.is_finite(), "accepted position {i} = {p}");
                }
                let (lo, hi) = m.bounds();
                assert!(lo.is_finite() && hi.is_finite() && lo.cmple(hi).all());
                for v in m.flat_vertices() {
                    assert!(v.iter().all(|x| x.is_finite()), "flat vertex {v:?}");
                }
                let _ = m.boundary_edges();
                for w in &loaded.warnings {
                    let _ = w.to_string();
                }
            }
        }
    }
});

fn glam_vec(x: f32, y: f32, z: f32) -> glam::Vec3 {
    glam::Vec3::new(x, y, z)
}
