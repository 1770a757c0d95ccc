//! Mesh colliders in the running simulation (lavapipe without a GPU):
//! particles against the depth maps of `meshes/*.obj` and
//! `tests/meshes/thin_wall.obj`, checked against the exact analytic shape
//! each mesh approximates.
//!
//! - Rain on the sphere, box and torus (`maps: Auto`, bounce with
//!   friction): at every check no particle is inside the exact shape by
//!   more than one texel of the coarsest map (stated per mesh in the
//!   output), and particles do come to rest on the surface.
//! - `on_contact: Kill`: vertical rain from a grid of emitters; the
//!   survivors are exactly the columns that miss the exact shape.
//! - A fast particle (24 m/s, 0.4 units per 1/60 s step, ten times the
//!   wall's thickness) does not pass through a 0.04-thick wall.
//! - A movable collider moved between frames with
//!   `set_collider_transform` and no re-bake: particles collide where it
//!   is, not where it was.
//! - `Simulation::rebake` with a changed mesh changes where particles
//!   collide.

mod common;

use common::*;
use glam::{Mat4, Quat, Vec3};
use snowdrift::depthmap::{Collider, Frame, MapSpec, spec};
use snowdrift::runtime::{Particles, RuntimeError, bake};

const DT: f32 = 1.0 / 60.0;

fn path(rel: &str) -> String {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(rel)
        .display()
        .to_string()
}

fn load(rel: &str) -> snowdrift::mesh::Mesh {
    snowdrift::mesh::load(std::path::Path::new(&path(rel)), &Default::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .mesh
}

/// The larger side of a texel of the coarsest of `maps` around `mesh`
/// (object units): the resolution every bound below is stated in.
fn texel(mesh: &snowdrift::mesh::Mesh, maps: &[MapSpec]) -> f32 {
    maps.iter()
        .map(|s| Frame::fit(s, &mesh.positions).texel(s.resolution()))
        .fold(0.0, f32::max)
}

/// The exact shapes the shipped meshes approximate.
#[derive(Clone, Copy, Debug)]
enum Exact {
    /// `meshes/sphere.obj`: radius 1 at the origin.
    Sphere,
    /// `meshes/box.obj`: half extents 0.5.
    Box,
    /// `meshes/torus.obj`: about +y, tube centre radius 0.7, tube radius 0.3.
    Torus,
}

impl Exact {
    fn file(self) -> &'static str {
        match self {
            Exact::Sphere => "meshes/sphere.obj",
            Exact::Box => "meshes/box.obj",
            Exact::Torus => "meshes/torus.obj",
        }
    }

    fn sd(self, p: [f32; 3]) -> f64 {
        let p = p.map(f64::from);
        match self {
            Exact::Sphere => (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 1.0,
            Exact::Box => sd_box(p, 0.5),
            Exact::Torus => {
                let rho = (p[0] * p[0] + p[2] * p[2]).sqrt() - 0.7;
                (rho * rho + p[1] * p[1]).sqrt() - 0.3
            }
        }
    }

    /// Whether the vertical line through (x, z) meets the shape, and how
    /// far (horizontally) the line is from the shape's silhouette.
    fn column(self, x: f64, z: f64) -> (bool, f64) {
        let rho = (x * x + z * z).sqrt();
        match self {
            Exact::Sphere => (rho < 1.0, (rho - 1.0).abs()),
            Exact::Box => {
                let d = (x.abs() - 0.5).max(z.abs() - 0.5);
                let outside =
                    ((x.abs() - 0.5).max(0.0).powi(2) + (z.abs() - 0.5).max(0.0).powi(2)).sqrt();
                (d < 0.0, if d < 0.0 { -d } else { outside })
            }
            Exact::Torus => (
                rho > 0.4 && rho < 1.0,
                (rho - 0.4).abs().min((rho - 1.0).abs()),
            ),
        }
    }
}

/// The signed distance to a cube of half extent `h` at the origin.
fn sd_box(p: [f64; 3], h: f64) -> f64 {
    let q = p.map(|c| c.abs() - h);
    let out = q.map(|c| c.max(0.0));
    (out[0] * out[0] + out[1] * out[1] + out[2] * out[2]).sqrt() + q[0].max(q[1].max(q[2])).min(0.0)
}

fn auto_texel(e: Exact) -> f32 {
    texel(&load(e.file()), &spec::auto())
}

// ----- rain -------------------------------------------------------------------

fn rain_effect(file: &str, count: u32, radius: f32) -> String {
    format!(
        r#"Effect(
    name: "rain",
    capacity: {count},
    seed: 11,
    nodes: {{
        "rain": Spawn(
            bursts: [Burst(at: 0.0, count: {count})],
            shape: Box(center: (0.0, 2.0, 0.0), half: (1.2, 0.4, 1.2)),
            init: {{ "lifetime": 1000.0 }},
        ),
        "gravity": Gravity((0.0, -9.81, 0.0)),
        "mesh": Collide(
            shape: Mesh(file: "{file}"),
            restitution: 0.2,
            friction: 0.8,
            radius: {radius:?},
        ),
        "floor": Collide(shape: Plane(normal: (0.0, 1.0, 0.0), offset: -1.5), restitution: 0.0, friction: 1.0),
        "never": Kill(When("age > 900.0")),
    }},
    update: ["gravity", "mesh", "floor", "never"],
)"#,
        file = path(file),
    )
}

/// Particles rained on the sphere, box and torus: none inside the exact
/// shape by more than one texel (less the particle radius kept off it), at
/// every check during the fall and after settling; many at rest on it.
#[test]
fn rain_settles_outside_the_exact_shape() {
    const COUNT: u32 = 3000;
    let radius = 0.01f32;
    println!(
        "rain of {COUNT} particles on {} (maps: Auto, radius {radius}):",
        gpu().adapter_name()
    );
    for shape in [Exact::Sphere, Exact::Box, Exact::Torus] {
        let h = auto_texel(shape) as f64;
        let mut s = sim(&compile(&rain_effect(shape.file(), COUNT, radius)));
        let (mut worst, mut checked) = (f64::INFINITY, 0usize);
        let mut p = Particles {
            columns: Vec::new(),
            slots: Vec::new(),
            values: Vec::new(),
        };
        // 3 s: the highest particle lands after 0.6 s; checked every 0.25 s.
        for _ in 0..12 {
            steps(&mut s, 15, DT);
            p = particles(&mut s);
            assert_eq!(p.len(), COUNT as usize, "{shape:?}: particles lost");
            for i in 0..p.len() {
                let sd = shape.sd(p.position(i));
                worst = worst.min(sd);
                checked += 1;
                assert!(
                    sd >= radius as f64 - h,
                    "{shape:?} step {}: particle at {:?} is {:.4} inside the exact shape \
                     (radius {radius}, one texel {h:.4})",
                    s.steps(),
                    p.position(i),
                    radius as f64 - sd
                );
            }
        }
        // Settled: at rest on the surface, the radius off it within a texel.
        let resting = (0..p.len())
            .filter(|&i| {
                let sd = shape.sd(p.position(i));
                (sd - radius as f64).abs() <= h && length(p.velocity(i)) < 0.2
            })
            .count();
        println!(
            "  {shape:?}: texel {h:.4}; closest approach sd = {worst:+.4} (>= radius - texel = \
             {:+.4}) over {checked} checks; {resting} at rest on the surface",
            radius as f64 - h
        );
        // The torus's narrow top holds the fewest (56 of 3000 measured).
        assert!(resting > 40, "{shape:?}: only {resting} at rest on it");
    }
}

// ----- kill -------------------------------------------------------------------

/// Vertical rain at 3 m/s from a 12 x 12 grid of emitters, one particle
/// each, on a killing collider: after 1.2 s (every column has passed the
/// shape) the survivors are exactly the columns that miss it. Columns
/// within two texels of the silhouette, where one texel decides, are left
/// out.
#[test]
fn killing_mesh_colliders_kill_every_particle_that_reaches_them() {
    for shape in [Exact::Sphere, Exact::Box, Exact::Torus] {
        let h = auto_texel(shape) as f64;
        let mut columns = Vec::new();
        let n = 12;
        for i in 0..n {
            for j in 0..n {
                let c = |k: u32| -1.3 + 2.6 * (k as f64 + 0.5) / n as f64;
                let (x, z) = (c(i), c(j));
                let (hits, margin) = shape.column(x, z);
                if margin > 2.0 * h {
                    columns.push((x, z, hits));
                }
            }
        }
        let mut nodes = String::new();
        for (k, (x, z, _)) in columns.iter().enumerate() {
            nodes.push_str(&format!(
                "        \"e{k}\": Spawn(bursts: [Burst(at: 0.0, count: 1)], shape: Point(({x:?}, 1.5, {z:?})), \
                 init: {{ \"velocity\": (0.0, -3.0, 0.0), \"lifetime\": 1000.0 }}),\n"
            ));
        }
        let text = format!(
            r#"Effect(
    name: "kill",
    capacity: 256,
    seed: 3,
    nodes: {{
{nodes}        "mesh": Collide(shape: Mesh(file: "{}"), on_contact: Kill),
        "never": Kill(When("age > 900.0")),
    }},
    update: ["mesh", "never"],
)"#,
            path(shape.file())
        );
        let mut s = sim(&compile(&text));
        steps(&mut s, 72, DT);
        let p = particles(&mut s);
        let mut survivors: Vec<(f64, f64)> = (0..p.len())
            .map(|i| {
                let x = p.position(i);
                assert!(
                    x[1] < -1.2,
                    "{shape:?}: a survivor at {x:?} has not passed the shape"
                );
                (x[0] as f64, x[2] as f64)
            })
            .collect();
        let expected: Vec<(f64, f64)> = columns
            .iter()
            .filter(|c| !c.2)
            .map(|c| (c.0, c.1))
            .collect();
        let hits = columns.len() - expected.len();
        for (x, z) in &expected {
            let found = survivors
                .iter()
                .position(|(a, b)| (a - x).abs() < 1e-4 && (b - z).abs() < 1e-4);
            match found {
                Some(k) => {
                    survivors.swap_remove(k);
                }
                None => panic!("{shape:?}: the column at ({x}, {z}) misses the shape but died"),
            }
        }
        assert!(
            survivors.is_empty(),
            "{shape:?}: columns that meet the shape survived: {survivors:?}"
        );
        let st = stats(&mut s);
        let died: u32 = st.iter().map(|x| x.died).sum();
        assert_eq!(died as usize, hits, "{shape:?}");
        println!(
            "{shape:?}: {hits} of {} columns meet the shape, all died; the other {} passed",
            columns.len(),
            expected.len()
        );
        assert!(hits > 10 && !expected.is_empty(), "{shape:?}: {hits} hits");
    }
}

// ----- tunnelling ---------------------------------------------------------------

/// 24 m/s against a wall 0.04 thick: 0.4 units per step, ten thicknesses
/// and about 25 texels of its maps. Without the guard a lookup at each
/// step's end alone would miss the wall for most starting points (checked
/// on the CPU with the same maps); with it no particle gets past.
#[test]
fn a_fast_particle_does_not_pass_through_a_thin_wall() {
    const COUNT: u32 = 500;
    let speed = 24.0f32;
    let wall = load("tests/meshes/thin_wall.obj");
    let maps = spec::auto();
    let h = texel(&wall, &maps);
    let step = speed * DT;
    assert!(step > 10.0 * 0.04 - 1e-6, "{step}");
    // Sensitivity: the end points alone, on the same maps.
    let baked = bake::bake(gpu(), &wall, &maps).unwrap_or_else(|e| panic!("{e}"));
    let collider = Collider {
        maps: baked,
        distance: snowdrift::depthmap::lookup::DEFAULT_DISTANCE,
    };
    let starts = 200;
    let missed = (0..starts)
        .filter(|k| {
            let z0 = -1.0 + 0.4 * (*k as f32 + 0.5) / starts as f32;
            (1..6).all(|n| {
                !collider
                    .sample(Vec3::new(0.1, 0.2, z0 + n as f32 * step))
                    .inside()
            })
        })
        .count();
    assert!(
        missed > starts * 8 / 10,
        "end points alone catch the wall for {} of {starts} starts: the test would not tell",
        starts - missed
    );
    let text = format!(
        r#"Effect(
    name: "fast",
    capacity: {COUNT},
    seed: 9,
    nodes: {{
        "shot": Spawn(
            bursts: [Burst(at: 0.0, count: {COUNT})],
            shape: Box(center: (0.0, 0.0, -0.8), half: (0.8, 0.8, 0.2)),
            init: {{ "velocity": (0.0, 0.0, {speed:?}), "lifetime": 1000.0 }},
        ),
        "wall": Collide(shape: Mesh(file: "{}"), restitution: 0.5, friction: 0.0),
        "never": Kill(When("age > 900.0")),
    }},
    update: ["wall", "never"],
)"#,
        path("tests/meshes/thin_wall.obj")
    );
    let mut s = sim(&compile(&text));
    let mut front = f32::NEG_INFINITY;
    for _ in 0..10 {
        step_once(&mut s);
        let p = particles(&mut s);
        assert_eq!(p.len(), COUNT as usize);
        for i in 0..p.len() {
            let z = p.position(i)[2];
            front = front.max(z);
            assert!(
                z <= -0.02 + h,
                "step {}: a particle at {:?} is past the wall's face (-0.02, texel {h})",
                s.steps(),
                p.position(i)
            );
        }
    }
    let p = particles(&mut s);
    let back = (0..p.len()).filter(|&i| p.velocity(i)[2] < 0.0).count();
    println!(
        "{speed} m/s ({step} per step, wall 0.04, texel {h:.4}) on {}: the end points alone \
         miss the wall for {missed} of {starts} starts; on the GPU none passed (front-most z \
         {front:.4}), {back} of {COUNT} bounced back",
        gpu().adapter_name()
    );
    assert_eq!(back, COUNT as usize, "every particle bounced");
}

fn step_once(s: &mut snowdrift::runtime::Simulation) {
    step(s, DT);
}

// ----- a moved collider --------------------------------------------------------

/// The box mesh, `movable: true`, sticky, under continuous rain: at first
/// at the origin, then moved between two frames to x = 2, turned 45
/// degrees about y and scaled by 1.2, with no re-bake. Particles stick on
/// top of it where it is now; where it was they fall through.
#[test]
fn a_moved_mesh_collider_collides_where_it_is_now() {
    let text = format!(
        r#"Effect(
    name: "moved",
    capacity: 8192,
    seed: 4,
    nodes: {{
        "rain": Spawn(
            rate: 3000.0,
            shape: Box(center: (1.0, 2.0, 0.0), half: (1.6, 0.1, 0.8)),
            init: {{ "lifetime": 1.0 }},
        ),
        "gravity": Gravity((0.0, -9.81, 0.0)),
        "block": Collide(shape: Mesh(file: "{}"), on_contact: Stick, movable: true),
        "expire": Kill(Age),
    }},
    update: ["gravity", "block", "expire"],
)"#,
        path(Exact::Box.file())
    );
    let h = auto_texel(Exact::Box) as f64;
    let mut s = sim(&compile(&text));
    let stuck_on = |p: &Particles, to_local: &dyn Fn([f32; 3]) -> [f64; 3], scale: f64| {
        (0..p.len())
            .filter(|&i| {
                let l = to_local(p.position(i));
                l[0].abs() <= 0.5
                    && l[2].abs() <= 0.5
                    && ((l[1] - 0.5) * scale).abs() <= h * scale
                    && length(p.velocity(i)) == 0.0
            })
            .count()
    };
    let at_a = |x: [f32; 3]| x.map(f64::from);
    steps(&mut s, 60, DT);
    let p = particles(&mut s);
    let on_a = stuck_on(&p, &at_a, 1.0);
    assert!(on_a > 100, "only {on_a} stuck on the box at the origin");

    let (scale, angle, at) = (
        1.2f32,
        std::f32::consts::FRAC_PI_4,
        Vec3::new(2.0, 0.0, 0.0),
    );
    let m =
        Mat4::from_scale_rotation_translation(Vec3::splat(scale), Quat::from_rotation_y(angle), at);
    s.set_collider_transform("block", m).unwrap();
    let inv = m.inverse().as_dmat4();
    let at_b = move |x: [f32; 3]| {
        inv.transform_point3(glam::DVec3::new(x[0] as f64, x[1] as f64, x[2] as f64))
            .to_array()
    };
    // Longer than a lifetime: every particle stuck on the old place expires.
    let (mut fell_through_a, mut worst) = (0usize, f64::INFINITY);
    for _ in 0..6 {
        steps(&mut s, 15, DT);
        let p = particles(&mut s);
        for i in 0..p.len() {
            let x = p.position(i);
            let sd = sd_box(at_b(x), 0.5) * scale as f64;
            worst = worst.min(sd);
            assert!(
                sd >= -h * scale as f64,
                "step {}: {x:?} is {:.4} inside the moved box",
                s.steps(),
                -sd
            );
            if x[0].abs() < 0.45 && x[2].abs() < 0.45 && x[1] < -0.6 {
                fell_through_a += 1;
            }
        }
    }
    let p = particles(&mut s);
    let on_b = stuck_on(&p, &at_b, scale as f64);
    let left_on_a = stuck_on(&p, &at_a, 1.0);
    println!(
        "moved box: {on_a} stuck at the origin before the move; after it {on_b} stuck on the \
         moved box, {left_on_a} at the old place, {fell_through_a} particle-checks below the old \
         place; closest approach to the moved box {worst:+.4} (texel {:.4})",
        h * scale as f64
    );
    assert!(on_b > 100, "only {on_b} stuck on the moved box");
    assert_eq!(left_on_a, 0, "particles still stick where the box was");
    assert!(
        fell_through_a > 50,
        "{fell_through_a}: nothing fell through the old place"
    );
}

// ----- rebake -------------------------------------------------------------------

/// A killing sphere under vertical rain; `Simulation::rebake` with every
/// vertex halved: columns between radius 0.55 and 0.95, which died on the
/// old sphere, now pass it, and the small sphere still kills the middle.
#[test]
fn a_rebaked_mesh_changes_where_particles_collide() {
    let text = format!(
        r#"Effect(
    name: "rebake",
    capacity: 8192,
    seed: 8,
    nodes: {{
        "rain": Spawn(
            rate: 4000.0,
            shape: Box(center: (0.0, 2.0, 0.0), half: (1.0, 0.05, 1.0)),
            init: {{ "velocity": (0.0, -4.0, 0.0), "lifetime": 1.2 }},
        ),
        "ball": Collide(shape: Mesh(file: "{}"), on_contact: Kill),
        "expire": Kill(Age),
    }},
    update: ["ball", "expire"],
)"#,
        path(Exact::Sphere.file())
    );
    let h = auto_texel(Exact::Sphere) as f64;
    let mut s = sim(&compile(&text));
    let count = |p: &Particles, lo: f64, hi: f64, below: f32| {
        (0..p.len())
            .filter(|&i| {
                let x = p.position(i);
                let rho = ((x[0] * x[0] + x[2] * x[2]) as f64).sqrt();
                rho > lo && rho < hi && x[1] < below
            })
            .count()
    };
    steps(&mut s, 60, DT);
    let p = particles(&mut s);
    // Columns inside the sphere's silhouette die on its upper half.
    assert_eq!(count(&p, 0.0, 1.0 - 2.0 * h, 0.1), 0);
    let below_before = count(&p, 0.55, 0.95, -0.2);
    assert_eq!(below_before, 0);

    let sphere = load(Exact::Sphere.file());
    let halved: Vec<Vec3> = sphere.positions.iter().map(|v| *v * 0.5).collect();
    let e = s.rebake("ball", &halved[1..]).unwrap_err();
    assert!(matches!(e, RuntimeError::Mesh { .. }), "{e}");
    assert!(matches!(
        s.rebake("nope", &halved),
        Err(RuntimeError::Unknown { .. })
    ));
    s.rebake("ball", &halved).unwrap_or_else(|e| panic!("{e}"));
    steps(&mut s, 45, DT);
    let p = particles(&mut s);
    let passed = count(&p, 0.55, 0.95, -0.2);
    let middle = count(&p, 0.0, 0.5 - 2.0 * h, -0.1);
    println!(
        "rebake: before, 0 particles below the sphere between radius 0.55 and 0.95; after \
         halving it {passed}; {middle} below the small sphere's middle"
    );
    assert!(passed > 50, "only {passed} passed the shrunk sphere");
    assert_eq!(middle, 0, "the rebaked sphere does not kill");
}
