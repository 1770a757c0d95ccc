//! Births on a mesh (`Spawn(shape: Mesh(file, .., on: Surface | Volume))`)
//! on the GPU, against the uniform distributions over known meshes: the
//! shipped cube's surface (mean and variance by area, within 2%, every
//! birth on a face, `direction` its outward normal), the inside of the cube
//! and of the torus (a shape that is not convex), placed by `scale` and
//! `translate` and moved with the emitter.

use crate::common::*;
use glam::{Mat4, Vec3};

/// 20,000 particles born in one step on `shape`, standing still, with
/// `direction` kept in their velocity.
fn births(shape: &str) -> snowdrift::runtime::Particles {
    let text = format!(
        r#"Effect(
    name: "on_mesh",
    capacity: 20000,
    seed: 4,
    nodes: {{
        "e": Spawn(
            bursts: [Burst(at: 0.0, count: 20000)],
            shape: {shape},
            init: {{ "velocity": "direction * 1e-6", "lifetime": 100.0 }},
        ),
        "expire": Kill(Age),
    }},
    update: ["expire"],
)"#
    );
    let mut s = sim(&compile(&text));
    step(&mut s, 1e-3);
    let p = particles(&mut s);
    assert_eq!(p.len(), 20000);
    p
}

fn moments(points: &[Vec3]) -> (Vec3, Vec3) {
    let n = points.len() as f32;
    let mean = points.iter().copied().sum::<Vec3>() / n;
    let var = points
        .iter()
        .map(|p| (*p - mean) * (*p - mean))
        .sum::<Vec3>()
        / n;
    (mean, var)
}

fn positions(p: &snowdrift::runtime::Particles) -> Vec<Vec3> {
    (0..p.len()).map(|i| Vec3::from(p.position(i))).collect()
}

#[test]
fn surface_births_are_uniform_over_the_cubes_area() {
    // meshes/box.obj is the cube [-0.5, 0.5]^3; scaled by 2: half side 1.
    let h = 1.0f32;
    let p = births(r#"Mesh(file: "meshes/box.obj", scale: 2.0, on: Surface)"#);
    let pts = positions(&p);
    for (i, x) in pts.iter().enumerate() {
        let m = x.abs().max_element();
        assert!((m - h).abs() < 1e-4, "birth {i} at {x} is off the surface");
        // `direction` is the face's outward normal.
        let d = Vec3::from(p.velocity(i)) * 1e6;
        let axis = x.abs().max_position();
        assert!(
            (d[axis] - x[axis].signum()).abs() < 1e-2 && d.length() > 0.99,
            "birth {i} at {x}: direction {d}"
        );
    }
    // Uniform by area: mean 0; per axis, a third of the area (the two
    // faces across it) has x^2 = h^2 and the rest x uniform: 5 h^2 / 9.
    let (mean, var) = moments(&pts);
    assert!(mean.abs().max_element() < 0.02 * h, "mean {mean}");
    let want = 5.0 * h * h / 9.0;
    for a in 0..3 {
        assert!(
            (var[a] - want).abs() < 0.02 * want,
            "variance {var} against {want} on axis {a}"
        );
    }
    // Each face gets a sixth of the births.
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let n = pts
                .iter()
                .filter(|x| x.abs().max_position() == axis && x[axis].signum() == sign)
                .count();
            let share = n as f64 / pts.len() as f64;
            // Four standard errors of a sixth of 20,000.
            assert!(
                (share - 1.0 / 6.0).abs() < 0.01,
                "face {sign}{axis}: {share}"
            );
        }
    }
}

#[test]
fn volume_births_fill_the_cube_and_move_with_it() {
    let text =
        |on: &str| format!(r#"Mesh(file: "meshes/box.obj", translate: (3.0, 0.0, 0.0), on: {on})"#);
    let p = births(&text("Volume"));
    let pts = positions(&p);
    let centre = Vec3::new(3.0, 0.0, 0.0);
    for x in &pts {
        assert!(
            (*x - centre).abs().max_element() <= 0.5 + 1e-5,
            "{x} outside the cube"
        );
    }
    // Uniform in [-0.5, 0.5]^3: mean the centre, variance 1/12 an axis.
    let (mean, var) = moments(&pts);
    assert!((mean - centre).abs().max_element() < 0.01, "mean {mean}");
    for a in 0..3 {
        assert!((var[a] - 1.0 / 12.0).abs() < 0.02 / 12.0, "variance {var}");
    }
}

#[test]
fn volume_births_lie_inside_a_torus() {
    // meshes/torus.obj: ring radius 0.7 about y, tube radius 0.3 (48 x 24
    // facets, whose flat sides lie within 0.3 (1 - cos(pi / 24)) of the
    // round tube).
    let p = births(r#"Mesh(file: "meshes/torus.obj", on: Volume)"#);
    let pts = positions(&p);
    let mut hole = 0;
    for x in &pts {
        let ring = Vec3::new(x.x, 0.0, x.z).length();
        let tube = Vec3::new(ring - 0.7, x.y, 0.0).length();
        assert!(tube <= 0.3 + 1e-4, "{x} outside the tube ({tube})");
        hole += usize::from(ring < 0.4);
    }
    assert_eq!(hole, 0, "births in the hole");
    // Uniform by volume: by Pappus, the mean distance from the axis is
    // R + r^2 / (4 R) for a torus of ring R and tube r.
    let mean_ring = pts
        .iter()
        .map(|x| Vec3::new(x.x, 0.0, x.z).length())
        .sum::<f32>()
        / pts.len() as f32;
    let want = 0.7 + 0.09 / 2.8;
    assert!(
        (mean_ring - want).abs() < 0.01 * want,
        "mean distance from the axis {mean_ring}, want {want}"
    );
}

#[test]
fn a_moved_mesh_emitter_spawns_on_the_moved_mesh() {
    let text = r#"Effect(
    name: "on_mesh",
    capacity: 4096,
    seed: 4,
    nodes: {
        "e": Spawn(
            bursts: [Burst(at: 0.0, count: 4000)],
            shape: Mesh(file: "meshes/sphere.obj", on: Surface),
            init: { "velocity": "direction * 1e-6", "lifetime": 100.0 },
        ),
        "expire": Kill(Age),
    },
    update: ["expire"],
)"#;
    let mut s = sim(&compile(text));
    let at = Vec3::new(0.0, 5.0, -2.0);
    s.place_emitter(
        "e",
        Mat4::from_scale_rotation_translation(Vec3::splat(0.5), glam::Quat::IDENTITY, at),
    )
    .unwrap();
    step(&mut s, 1e-3);
    let p = particles(&mut s);
    for i in 0..p.len() {
        let x = Vec3::from(p.position(i)) - at;
        // The faceted unit sphere, halved: radius 0.5 less its facets' sag.
        assert!(
            (0.49..=0.5001).contains(&x.length()),
            "{x}: off the moved sphere"
        );
        let d = (Vec3::from(p.velocity(i)) * 1e6).normalize();
        assert!(
            d.dot(x.normalize()) > 0.99,
            "direction {d} is not outward at {x}"
        );
    }
}
