//! Physics on the GPU against analytic answers: trajectories of both
//! integrators, drag, collisions with every collider shape and contact
//! response, the stateless closed form, and live parameters.
//!
//! Every expected value comes from a formula (or a CPU computation of one)
//! in f64; tolerances are bounds on f32 rounding, stated where they are used.

mod common;

use common::*;
use snowdrift::Overrides;
use snowdrift::effect::{Allocator, Integrator, PassLayout};
use snowdrift::runtime::{Particles, RuntimeError};

const EPS: f64 = f32::EPSILON as f64;

/// One particle from a point with a constant velocity. `Kill(When(..))`
/// never fires but makes the effect stateful, so the simulation passes run
/// (gravity alone would be evaluated in closed form).
fn one_particle(x0: [f64; 3], v0: [f64; 3], ops: &[(&str, &str)]) -> String {
    let mut nodes = String::new();
    let mut update = Vec::new();
    for (name, node) in ops {
        nodes.push_str(&format!("        \"{name}\": {node},\n"));
        update.push(format!("\"{name}\""));
    }
    format!(
        r#"Effect(
    name: "one",
    capacity: 8,
    seed: 5,
    nodes: {{
        "e": Spawn(
            bursts: [Burst(at: 0.0, count: 1)],
            shape: Point({}),
            init: {{ "velocity": {}, "lifetime": 1000.0 }},
        ),
{nodes}        "never": Kill(When("age > 900.0")),
    }},
    update: [{}, "never"],
)"#,
        v3(x0),
        v3(v0),
        update.join(", ")
    )
}

fn f32v(v: [f64; 3]) -> [f64; 3] {
    v.map(|x| x as f32 as f64)
}

/// The largest difference of any component.
fn max_err(a: [f32; 3], b: [f64; 3]) -> f64 {
    (0..3)
        .map(|i| (a[i] as f64 - b[i]).abs())
        .fold(0.0, f64::max)
}

fn only_particle(p: &Particles) -> ([f32; 3], [f32; 3]) {
    assert_eq!(p.len(), 1, "expected exactly one particle:\n{}", p.to_csv());
    (p.position(0), p.velocity(0))
}

/// Every integrator, pass layout and allocator.
fn combinations() -> Vec<(Integrator, PassLayout, Allocator)> {
    let mut out = Vec::new();
    for i in [Integrator::SemiImplicitEuler, Integrator::Verlet] {
        for p in [PassLayout::Fused, PassLayout::Split] {
            for a in [Allocator::CpuHeap, Allocator::GpuFreeList] {
                out.push((i, p, a));
            }
        }
    }
    out
}

#[test]
fn gravity_trajectories_match_each_integrators_closed_form() {
    // Inputs as the GPU sees them (f32), so only the arithmetic rounds.
    let x0 = f32v([0.25, 0.5, -0.5]);
    let v0 = f32v([1.0, 4.0, -0.5]);
    let g = f32v([0.0, -9.81, 0.0]);
    let text = one_particle(x0, v0, &[("g", "Gravity((0.0, -9.81, 0.0))")]);
    let seconds = 0.5;
    for (integrate, passes, allocator) in combinations() {
        let compiled = compile_with(
            &text,
            &Overrides {
                integrate: Some(integrate),
                passes: Some(passes),
                allocator: Some(allocator),
                ..Default::default()
            },
        );
        assert!(!common::one(&compiled).desc.is_stateless());
        let names: Vec<&str> = common::one(&compiled)
            .desc
            .passes
            .iter()
            .map(|p| &*p.name)
            .collect();
        match passes {
            PassLayout::Fused => assert!(names.contains(&"update"), "{names:?}"),
            PassLayout::Split => assert!(
                names.contains(&"velocity") && names.contains(&"position"),
                "{names:?}"
            ),
        }
        for dt in [1.0f32 / 30.0, 1.0 / 60.0, 1.0 / 240.0] {
            let n = (seconds / dt as f64).round() as u32;
            let mut s = sim(&compiled);
            steps(&mut s, n, dt);
            let (x, v) = only_particle(&particles(&mut s));
            let (dt, nf) = (dt as f64, n as f64);
            let t = nf * dt;
            let exact: [f64; 3] = std::array::from_fn(|i| x0[i] + v0[i] * t + 0.5 * g[i] * t * t);
            let euler: [f64; 3] = std::array::from_fn(|i| {
                x0[i] + nf * v0[i] * dt + g[i] * dt * dt * nf * (nf + 1.0) / 2.0
            });
            // Rounding bounds per component, with X and V bounds on
            // |x_i| and |v_i| over the run (here 1.4 and 4):
            // - Euler: each step rounds v (eps V) and x (eps (X + V dt));
            //   velocity errors pile up linearly and are integrated, so
            //   |error| <= eps (N (X + V dt) + N^2 V dt / 2).
            // - Verlet keeps the previous position: each step's stored
            //   x - v dt rounds by eps (X + V dt) / 2, an error of that
            //   over dt in every later velocity, so
            //   |error| <= eps N^2 (X + V dt) / 2 + the Euler terms.
            // Both are doubled for slack.
            let (xm, vm) = (1.4, 4.0);
            let euler_tol = EPS * (nf * (xm + vm * dt) + nf * nf * vm * dt / 2.0);
            let (want, tol) = match integrate {
                Integrator::SemiImplicitEuler => (euler, 2.0 * euler_tol),
                Integrator::Verlet => (
                    exact,
                    2.0 * (euler_tol + EPS * nf * nf * (xm + vm * dt) / 2.0),
                ),
            };
            // The test tells the two integrators apart: they differ by
            // g dt t / 2 in y.
            let gap = (euler[1] - exact[1]).abs();
            assert!(tol < gap / 4.0, "tolerance {tol} vs gap {gap}");
            let err = max_err(x, want);
            assert!(
                err <= tol,
                "{integrate:?} {passes:?} {allocator:?} dt=1/{:.0}: position {x:?}, closed form {want:?}, \
                     error {err:.3e} > {tol:.3e}",
                1.0 / dt
            );
            eprintln!(
                "{integrate:?} {passes:?} {allocator:?} dt=1/{:.0}: error {err:.2e}, bound {tol:.2e}",
                1.0 / dt
            );
            if integrate == Integrator::SemiImplicitEuler {
                // v_N = v0 + N g dt, rounded once per step.
                let want_v: [f64; 3] = std::array::from_fn(|i| v0[i] + nf * g[i] * dt);
                let err = max_err(v, want_v);
                let tol = 2.0 * EPS * nf * vm;
                assert!(
                    err <= tol,
                    "{passes:?} dt={dt}: velocity {v:?} vs {want_v:?}"
                );
            } else {
                // Verlet's velocity is read back as (x - x_prev) / dt:
                // the last step's, v0 + g (t - dt / 2). Its error is the
                // stored positions' rounding over dt, piled up N times.
                let want_v: [f64; 3] = std::array::from_fn(|i| v0[i] + g[i] * (t - dt / 2.0));
                let err = max_err(v, want_v);
                let tol = 2.0 * EPS * (nf + 1.0) * (xm + vm * dt) / dt;
                assert!(
                    err <= tol,
                    "Verlet {passes:?} dt={dt}: velocity {v:?} vs {want_v:?}"
                );
            }
        }
    }
}

/// Steps of changing length: the GPU's state against the same recurrence
/// in f64 on the CPU. Semi-implicit Euler: v += g dt, x += v dt. Verlet
/// scales the last displacement by dt / dt_prev, which under constant
/// gravity is that same recurrence from the Taylor start v0 - g dt0 / 2.
#[test]
fn changing_step_lengths_follow_the_recurrence() {
    let x0 = f32v([0.0, 2.0, 0.0]);
    let v0 = f32v([1.5, 3.0, 0.5]);
    let g = f32v([0.0, -9.81, 0.0]);
    let text = one_particle(x0, v0, &[("g", "Gravity((0.0, -9.81, 0.0))")]);
    let dts: Vec<f32> = (0..60)
        .map(|k| [1.0 / 60.0, 1.0 / 30.0, 1.0 / 120.0, 1.0 / 45.0][k % 4])
        .collect();
    for (integrate, passes, allocator) in combinations() {
        let compiled = compile_with(
            &text,
            &Overrides {
                integrate: Some(integrate),
                passes: Some(passes),
                allocator: Some(allocator),
                ..Default::default()
            },
        );
        let mut s = sim(&compiled);
        let mut v = v0;
        if integrate == Integrator::Verlet {
            v = std::array::from_fn(|i| v0[i] - g[i] * dts[0] as f64 / 2.0);
        }
        let mut x = x0;
        for (k, &dt) in dts.iter().enumerate() {
            step(&mut s, dt);
            let dt = dt as f64;
            v = std::array::from_fn(|i| v[i] + g[i] * dt);
            x = std::array::from_fn(|i| x[i] + v[i] * dt);
            if k % 20 == 19 {
                let (gx, gv) = only_particle(&particles(&mut s));
                // As in the constant-step test, with |x_i| < 3, |v_i| < 9
                // (1.2 s of flight), dt <= 1/30, and Verlet's velocity
                // rounding divided by the shortest step, 1/120.
                let n = (k + 1) as f64;
                let (xm, vm, dtm) = (3.0, 9.0, 1.0 / 30.0);
                let mut tol = 2.0 * EPS * (n * (xm + vm * dtm) + n * n * vm * dtm / 2.0);
                let mut vtol = 2.0 * EPS * n * vm;
                if integrate == Integrator::Verlet {
                    tol += EPS * n * n * (xm + vm * dtm) * 4.0;
                    vtol += 2.0 * EPS * (n + 1.0) * (xm + vm * dtm) * 120.0 * 4.0;
                }
                let (ex, ev) = (max_err(gx, x), max_err(gv, v));
                assert!(
                    ex <= tol && ev <= vtol,
                    "{integrate:?} {passes:?} {allocator:?} after {} steps: \
                     x {gx:?} vs {x:?} ({ex:.2e} > {tol:.2e}?), v {gv:?} vs {v:?} ({ev:.2e} > {vtol:.2e}?)",
                    k + 1
                );
            }
        }
    }
}

#[test]
fn drag_decays_speed_exponentially() {
    let k = 0.8f32 as f64;
    let x0 = f32v([0.0, 0.0, 0.0]);
    let v0 = f32v([3.0, 0.0, -1.0]);
    let text = one_particle(x0, v0, &[("air", "Drag(0.8)")]);
    let speed0 = v0.iter().map(|x| x * x).sum::<f64>().sqrt();
    let dt = 1.0f32 / 60.0;
    for integrate in [Integrator::SemiImplicitEuler, Integrator::Verlet] {
        for passes in [PassLayout::Fused, PassLayout::Split] {
            let compiled = compile_with(
                &text,
                &Overrides {
                    integrate: Some(integrate),
                    passes: Some(passes),
                    ..Default::default()
                },
            );
            let mut s = sim(&compiled);
            let mut n = 0;
            for chunk in [15, 45, 60] {
                steps(&mut s, chunk, dt);
                n += chunk;
                let (x, v) = only_particle(&particles(&mut s));
                let (dtf, nf) = (dt as f64, n as f64);
                let t = nf * dtf;
                let speed = length(v);
                let want = speed0 * (-k * t).exp();
                // Each step multiplies by exp(-k dt) rounded (a few ulp for
                // the GPU's exp and one for the product), so the relative
                // error grows by at most 8 eps a step. Verlet's velocity is
                // read back as (x - x_prev) / dt, which adds eps X / dt per
                // step (|x| < 4 here).
                let mut tol = want * 8.0 * EPS * nf;
                if integrate == Integrator::Verlet {
                    tol += 2.0 * EPS * 3.0 / dtf * nf;
                }
                assert!(
                    (speed - want).abs() <= tol,
                    "{integrate:?} {passes:?} t={t}: speed {speed} vs {want} (tol {tol:.2e})"
                );
                // Position: the sum of the per-step velocities v0 r^i,
                // i = 1..N, times dt (r = exp(-k dt)).
                let r = (-k * dtf).exp();
                let sum = r * (1.0 - r.powf(nf)) / (1.0 - r);
                let want_x: [f64; 3] = std::array::from_fn(|i| x0[i] + dtf * v0[i] * sum);
                // Per component (|x_i| < 3, |v_i| < 3): the velocity's
                // relative error (8 eps a step, as above) integrated, plus
                // eps (X + V dt) per step for the position sums; Verlet adds
                // eps X / dt per step to the velocity, integrated.
                let err = max_err(x, want_x);
                let (xm, vm) = (3.0, 3.0);
                let mut tol = 2.0 * EPS * (nf * (xm + vm * dtf) + 4.0 * nf * nf * vm * dtf);
                if integrate == Integrator::Verlet {
                    tol += 2.0 * EPS * nf * nf * xm;
                }
                assert!(
                    err <= tol,
                    "{integrate:?} {passes:?} t={t}: x {x:?} vs {want_x:?} ({err:.2e} > {tol:.2e})"
                );
                eprintln!(
                    "drag {integrate:?} {passes:?} t={t}: speed error {:.2e}, x error {err:.2e} (bound {tol:.2e})",
                    (speed - want).abs()
                );
            }
        }
    }
}

// ----- collisions ------------------------------------------------------------

/// Signed distance to a collider (positive outside the solid, or inside a
/// container), on the CPU in f64.
#[derive(Clone, Copy, Debug)]
enum Shape {
    Plane {
        normal: [f64; 3],
        offset: f64,
    },
    Sphere {
        center: [f64; 3],
        radius: f64,
        inside: bool,
    },
    Box {
        center: [f64; 3],
        half: [f64; 3],
        inside: bool,
    },
}

impl Shape {
    fn ron(&self) -> String {
        match *self {
            Shape::Plane { normal, offset } => {
                format!("Plane(normal: {}, offset: {offset:?})", v3(normal))
            }
            Shape::Sphere {
                center,
                radius,
                inside,
            } => format!(
                "Sphere(center: {}, radius: {radius:?}, inside: {inside})",
                v3(center)
            ),
            Shape::Box {
                center,
                half,
                inside,
            } => format!(
                "Box(center: {}, half: {}, inside: {inside})",
                v3(center),
                v3(half)
            ),
        }
    }

    fn distance(&self, p: [f32; 3]) -> f64 {
        let p = p.map(|x| x as f64);
        match *self {
            Shape::Plane { normal, offset } => {
                (0..3).map(|i| p[i] * normal[i]).sum::<f64>() - offset
            }
            Shape::Sphere {
                center,
                radius,
                inside,
            } => {
                let d = (0..3)
                    .map(|i| (p[i] - center[i]).powi(2))
                    .sum::<f64>()
                    .sqrt()
                    - radius;
                if inside { -d } else { d }
            }
            Shape::Box {
                center,
                half,
                inside,
            } => {
                let q: [f64; 3] = std::array::from_fn(|i| (p[i] - center[i]).abs() - half[i]);
                let out = q.iter().map(|x| x.max(0.0).powi(2)).sum::<f64>().sqrt();
                let d = out + q[0].max(q[1]).max(q[2]).min(0.0);
                if inside { -d } else { d }
            }
        }
    }
}

/// `count` particles from `spawn` with `velocity`, and one collider.
fn collider_effect(
    count: u32,
    spawn: &str,
    velocity: &str,
    gravity: bool,
    collider: &str,
    extra_nodes: &str,
) -> String {
    let (g_node, g_update) = if gravity {
        ("\"g\": Gravity((0.0, -9.81, 0.0)),", "\"g\", ")
    } else {
        ("", "")
    };
    format!(
        r#"Effect(
    name: "collide",
    capacity: {count},
    seed: 11,
    nodes: {{
        "e": Spawn(
            bursts: [Burst(at: 0.0, count: {count})],
            shape: {spawn},
            init: {{ "velocity": "{velocity}", "lifetime": 1000.0 }},
        ),
        {g_node}
        "wall": Collide({collider}),
        {extra_nodes}
        "expire": Kill(Age),
    }},
    update: [{g_update}"wall", "expire"],
)"#
    )
}

/// Bounce cases: where particles start and how they move at the collider.
fn bounce_cases() -> Vec<(&'static str, Shape, &'static str, &'static str)> {
    // Aimed at a solid from a shell around it, with a random sideways
    // component so the incidence angles vary; random directions inside a
    // container.
    let aimed = "normalize(-direction + 0.5 * vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0))) * 3.0";
    let random = "normalize(vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0)) + vec3(1e-4)) * 3.0";
    vec![
        (
            "plane",
            Shape::Plane {
                normal: [0.0, 1.0, 0.0],
                offset: 0.0,
            },
            "Box(center: (0.0, 1.0, 0.0), half: (1.0, 0.5, 1.0))",
            random,
        ),
        (
            "tilted plane",
            Shape::Plane {
                normal: [0.6, 0.8, 0.0],
                offset: -0.5,
            },
            "Box(center: (0.0, 1.0, 0.0), half: (1.0, 0.5, 1.0))",
            random,
        ),
        (
            "sphere",
            Shape::Sphere {
                center: [0.0, 0.5, 0.0],
                radius: 1.0,
                inside: false,
            },
            "Sphere(center: (0.0, 0.5, 0.0), radius: 2.0, surface: true)",
            aimed,
        ),
        (
            "sphere inside",
            Shape::Sphere {
                center: [0.0, 0.5, 0.0],
                radius: 1.5,
                inside: true,
            },
            "Sphere(center: (0.0, 0.5, 0.0), radius: 1.0)",
            random,
        ),
        (
            "box",
            Shape::Box {
                center: [0.0, 0.5, 0.0],
                half: [0.5, 0.7, 0.6],
                inside: false,
            },
            "Sphere(center: (0.0, 0.5, 0.0), radius: 2.0, surface: true)",
            aimed,
        ),
        (
            "box inside",
            Shape::Box {
                center: [0.0, 0.5, 0.0],
                half: [1.5, 1.0, 1.2],
                inside: true,
            },
            "Box(center: (0.0, 0.5, 0.0), half: (1.0, 0.6, 0.8))",
            random,
        ),
    ]
}

/// With restitution 1 and friction 0 every bounce keeps the speed, and no
/// particle is ever found inside the collider.
#[test]
fn elastic_bounces_keep_speed_and_never_penetrate() {
    const COUNT: u32 = 512;
    let dt = 1.0f32 / 60.0;
    for (name, shape, spawn, velocity) in bounce_cases() {
        let collider = format!(
            "shape: {}, restitution: 1.0, friction: 0.0, on_contact: Bounce",
            shape.ron()
        );
        let text = collider_effect(COUNT, spawn, velocity, false, &collider, "");
        for integrate in [Integrator::SemiImplicitEuler, Integrator::Verlet] {
            let compiled = compile_with(
                &text,
                &Overrides {
                    integrate: Some(integrate),
                    ..Default::default()
                },
            );
            let mut s = sim(&compiled);
            let mut initial: Option<Vec<[f32; 3]>> = None;
            let mut bounced = 0;
            for k in 0..60 {
                steps(&mut s, 3, dt);
                let p = particles(&mut s);
                assert_eq!(p.len(), COUNT as usize, "{name}: particles lost");
                for i in 0..p.len() {
                    // Bounces put the particle back outside; only f32
                    // rounding of positions near |x| ~ 2 can leave it a
                    // hair inside.
                    let d = shape.distance(p.position(i));
                    assert!(
                        d >= -1e-5,
                        "{name} {integrate:?}, step {}: slot {} is {:.2e} inside at {:?}",
                        s.steps(),
                        p.slots[i],
                        -d,
                        p.position(i)
                    );
                    // Speed 3 by construction. Each bounce rounds v - 2 vn n
                    // (a few eps); Verlet reads velocity back as
                    // (x - x_prev) / dt, off by eps |x| / dt per step.
                    let speed = length(p.velocity(i));
                    let tol = match integrate {
                        Integrator::SemiImplicitEuler => 1e-4,
                        Integrator::Verlet => 2e-3,
                    };
                    assert!(
                        (speed - 3.0).abs() < tol,
                        "{name} {integrate:?}, step {}: slot {} has speed {speed}",
                        s.steps(),
                        p.slots[i]
                    );
                }
                match &initial {
                    None => initial = Some((0..p.len()).map(|i| p.velocity(i)).collect()),
                    Some(v0) if k == 59 => {
                        bounced = (0..p.len())
                            .filter(|&i| dist(p.velocity(i), v0[i].map(|x| x as f64)) > 0.5)
                            .count();
                    }
                    _ => {}
                }
            }
            // Many particles must actually have hit the collider (in 3 s,
            // about 40% reach the plane; more hit the others).
            assert!(
                bounced > COUNT as usize / 3,
                "{name} {integrate:?}: only {bounced} of {COUNT} particles bounced"
            );
        }
    }
}

/// Inelastic bounces (restitution < 1, friction) lose speed but still
/// never leave a particle inside the collider, also under gravity.
#[test]
fn inelastic_bounces_under_gravity_never_penetrate() {
    const COUNT: u32 = 256;
    let dt = 1.0f32 / 60.0;
    for (name, shape, spawn, velocity) in bounce_cases() {
        let collider = format!(
            "shape: {}, restitution: 0.4, friction: 0.3, on_contact: Bounce, radius: 0.02",
            shape.ron()
        );
        let text = collider_effect(COUNT, spawn, velocity, true, &collider, "");
        for passes in [PassLayout::Fused, PassLayout::Split] {
            let compiled = compile_with(
                &text,
                &Overrides {
                    passes: Some(passes),
                    ..Default::default()
                },
            );
            let mut s = sim(&compiled);
            for _ in 0..40 {
                steps(&mut s, 4, dt);
                let p = particles(&mut s);
                assert_eq!(p.len(), COUNT as usize);
                for i in 0..p.len() {
                    // The particle radius (0.02) keeps particles off the
                    // surface; allow rounding below it.
                    let d = shape.distance(p.position(i));
                    if matches!(
                        shape,
                        Shape::Sphere { inside: false, .. } | Shape::Box { inside: false, .. }
                    ) {
                        // Under gravity, particles slide off solids and fall
                        // away; only penetration matters.
                    }
                    assert!(
                        d >= 0.02 - 1e-4,
                        "{name} {passes:?}, step {}: slot {} at distance {d:.5} < radius 0.02 ({:?})",
                        s.steps(),
                        p.slots[i],
                        p.position(i)
                    );
                }
            }
        }
    }
}

/// `on_contact: Stick`: a particle that touches stays on the surface with
/// zero velocity for the rest of its life.
#[test]
fn sticking_particles_stay_on_the_surface() {
    const COUNT: u32 = 256;
    let dt = 1.0f32 / 60.0;
    let cases = [
        (
            Shape::Plane {
                normal: [0.0, 1.0, 0.0],
                offset: 0.0,
            },
            "Box(center: (0.0, 1.0, 0.0), half: (1.0, 0.5, 1.0))",
            "normalize(vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0)) + vec3(1e-4)) * 2.0",
            true,
            100,
        ),
        (
            Shape::Sphere {
                center: [0.0, 0.0, 0.0],
                radius: 1.0,
                inside: false,
            },
            "Sphere(center: (0.0, 0.0, 0.0), radius: 2.0, surface: true)",
            "normalize(-direction + 0.6 * vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0))) * 2.0",
            false,
            40, // aimed with a spread: some miss
        ),
        (
            Shape::Box {
                center: [0.0, 0.0, 0.0],
                half: [1.0, 0.8, 1.2],
                inside: true,
            },
            "Box(center: (0.0, 0.0, 0.0), half: (0.5, 0.5, 0.5))",
            "normalize(vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0)) + vec3(1e-4)) * 2.0",
            true,
            100,
        ),
    ];
    for (shape, spawn, velocity, gravity, percent) in cases {
        let collider = format!("shape: {}, on_contact: Stick", shape.ron());
        let text = collider_effect(COUNT, spawn, velocity, gravity, &collider, "");
        for (integrate, passes, allocator) in combinations() {
            let compiled = compile_with(
                &text,
                &Overrides {
                    integrate: Some(integrate),
                    passes: Some(passes),
                    allocator: Some(allocator),
                    ..Default::default()
                },
            );
            let mut s = sim(&compiled);
            // Where each slot stuck, once seen stuck.
            let mut stuck: Vec<Option<[f32; 3]>> = vec![None; COUNT as usize];
            for _ in 0..50 {
                steps(&mut s, 3, dt);
                let p = particles(&mut s);
                assert_eq!(p.len(), COUNT as usize);
                for i in 0..p.len() {
                    let slot = p.slots[i] as usize;
                    let (x, v) = (p.position(i), p.velocity(i));
                    let d = shape.distance(x);
                    assert!(d >= -1e-5, "{shape:?}: slot {slot} inside by {d:.2e}");
                    match stuck[slot] {
                        Some(at) => {
                            assert_eq!(
                                (x, v),
                                (at, [0.0; 3]),
                                "{shape:?} {integrate:?} {passes:?} {allocator:?}, step {}: slot {slot} stuck at {at:?} moved",
                                s.steps()
                            );
                        }
                        None if v == [0.0; 3] => {
                            // Stuck: on the surface, to rounding.
                            assert!(
                                d.abs() <= 1e-5,
                                "{shape:?}: slot {slot} stopped {d:.2e} off the surface"
                            );
                            stuck[slot] = Some(x);
                        }
                        None => {}
                    }
                }
            }
            let n = stuck.iter().filter(|s| s.is_some()).count();
            assert!(
                n >= COUNT as usize * percent / 100,
                "{shape:?} {integrate:?} {passes:?} {allocator:?}: only {n} of {COUNT} stuck, expected {percent}%"
            );
        }
    }
}

/// `on_contact: Kill`: every particle that reaches the collider dies, with
/// either allocator, and the survivors are all outside it.
#[test]
fn killing_colliders_kill_on_contact() {
    const COUNT: u32 = 300;
    let dt = 1.0f32 / 60.0;
    let shape = Shape::Plane {
        normal: [0.0, 1.0, 0.0],
        offset: 0.0,
    };
    let collider = format!("shape: {}, on_contact: Kill", shape.ron());
    let text = collider_effect(
        COUNT,
        "Box(center: (0.0, 1.0, 0.0), half: (1.0, 0.5, 1.0))",
        "normalize(vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0)) + vec3(1e-4)) * 2.0",
        true,
        &collider,
        "",
    );
    for allocator in [Allocator::CpuHeap, Allocator::GpuFreeList] {
        for passes in [PassLayout::Fused, PassLayout::Split] {
            let compiled = compile_with(
                &text,
                &Overrides {
                    allocator: Some(allocator),
                    passes: Some(passes),
                    ..Default::default()
                },
            );
            let mut s = sim(&compiled);
            let mut last = COUNT as usize;
            // Everything reaches the ground within 0.9 s: the highest start is
            // 1.5 m, the fastest climb 2 m/s (0.2 m, 0.2 s).
            for _ in 0..20 {
                steps(&mut s, 3, dt);
                let p = particles(&mut s);
                assert!(p.len() <= last, "{allocator:?}: particles came back");
                last = p.len();
                for i in 0..p.len() {
                    assert!(shape.distance(p.position(i)) >= 0.0);
                }
            }
            assert_eq!(
                last, 0,
                "{allocator:?} {passes:?}: some particles survived the ground"
            );
            let st = stats(&mut s);
            let spawned: u32 = st.iter().map(|x| x.spawned).sum();
            let died: u32 = st.iter().map(|x| x.died).sum();
            assert_eq!((spawned, died), (COUNT, COUNT), "{allocator:?} {passes:?}");
            assert_eq!(st.last().unwrap().live, 0);
            if let Some(h) = common::one_running(&s).heap() {
                assert_eq!((h.live(), h.range()), (0, 0));
            }
        }
    }
}

/// A movable container box, rotated, scaled by 1.5 and moved by the app:
/// particles stay inside the box where it was put, a radius off its walls.
#[test]
fn a_moved_container_box_holds_its_particles() {
    use glam::{Mat4, Quat, Vec3};
    const COUNT: u32 = 256;
    let (scale, angle, at) = (1.5f32, 0.3f32, Vec3::new(0.5, 2.0, 0.0));
    let text = collider_effect(
        COUNT,
        "Box(center: (0.5, 2.0, 0.0), half: (0.5, 0.5, 0.5))",
        "normalize(vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0)) + vec3(1e-4)) * 3.0",
        true,
        "shape: Box(center: (0.0, 0.0, 0.0), half: (1.0, 1.0, 1.0), inside: true), \
         restitution: 0.8, friction: 0.1, radius: 0.05, movable: true",
        "",
    );
    let m =
        Mat4::from_scale_rotation_translation(Vec3::splat(scale), Quat::from_rotation_y(angle), at);
    let mut s = sim(&compile(&text));
    s.set_collider_transform("wall", m).unwrap();
    assert!(s.set_collider_transform("floor", m).is_err());
    let dt = 1.0f32 / 60.0;
    let mut hits = 0;
    for _ in 0..40 {
        steps(&mut s, 3, dt);
        let p = particles(&mut s);
        assert_eq!(p.len(), COUNT as usize);
        for i in 0..p.len() {
            // Into the box's frame on the CPU, in f64: undo the move, the
            // rotation about y and the scale.
            let x = p.position(i).map(|c| c as f64);
            let d = [x[0] - at.x as f64, x[1] - at.y as f64, x[2] - at.z as f64];
            let (c, sn) = ((angle as f64).cos(), (angle as f64).sin());
            let local = [
                (c * d[0] - sn * d[2]) / scale as f64,
                d[1] / scale as f64,
                (sn * d[0] + c * d[2]) / scale as f64,
            ];
            // World distance to the nearest wall.
            let wall = local
                .iter()
                .map(|l| (1.0 - l.abs()) * scale as f64)
                .fold(f64::MAX, f64::min);
            assert!(
                wall >= 0.05 - 1e-4,
                "step {}: slot {} is {wall:.4} from a wall (radius 0.05), at {x:?}",
                s.steps(),
                p.slots[i]
            );
            if wall < 0.06 {
                hits += 1;
            }
        }
    }
    assert!(hits > 100, "only {hits} particles seen at the walls");
}

// ----- stateless ---------------------------------------------------------------

/// Gravity, drag and Kill(Age) only: evaluated in closed form from birth
/// values, x0 + v_inf t + (v0 - v_inf)(1 - e^{-kt})/k with v_inf = g / k.
#[test]
fn stateless_particles_follow_the_closed_form() {
    let x0 = f32v([0.0, 1.0, 0.0]);
    let v0 = f32v([6.0, 2.4, -1.0]);
    let g = f32v([0.0, -9.81, 0.0]);
    let k = 0.6f32 as f64;
    let text = format!(
        r#"Effect(
    name: "spark",
    capacity: 16,
    seed: 3,
    nodes: {{
        "e": Spawn(
            bursts: [Burst(at: 0.0, count: 1)],
            shape: Point({}),
            init: {{ "velocity": {}, "lifetime": 1.1 }},
        ),
        "gravity": Gravity((0.0, -9.81, 0.0)),
        "air": Drag(0.6),
        "expire": Kill(Age),
    }},
    update: ["gravity", "air", "expire"],
)"#,
        v3(x0),
        v3(v0)
    );
    let compiled = compile(&text);
    assert!(
        common::one(&compiled).desc.is_stateless(),
        "expected a stateless effect: {:?}",
        common::one(&compiled).desc.stateful_because
    );
    let dt = 1.0f32 / 60.0;
    let mut s = sim(&compiled);
    let mut n = 0u32;
    for chunk in [1, 9, 20, 30] {
        steps(&mut s, chunk, dt);
        n += chunk;
        let p = particles(&mut s);
        let (x, v) = only_particle(&p);
        // Age is time now minus time of birth, both f32.
        let t = s.time() as f32 as f64;
        let decay = (-k * t).exp();
        let want_x: [f64; 3] = std::array::from_fn(|i| {
            let vinf = g[i] / k;
            x0[i] + vinf * t + (v0[i] - vinf) * (1.0 - decay) / k
        });
        let want_v: [f64; 3] = std::array::from_fn(|i| {
            let vinf = g[i] / k;
            vinf + (v0[i] - vinf) * decay
        });
        // One evaluation in f32: a few ulp of |v_inf| t ~ 16.
        let (ex, ev) = (dist(x, want_x), dist(v, want_v));
        assert!(
            ex < 2e-5 && ev < 2e-5,
            "t={t}: x {x:?} vs {want_x:?}, v {v:?} vs {want_v:?}"
        );
        assert!(
            (p.age(0) as f64 - t).abs() < 1e-6,
            "age {} at t={t}",
            p.age(0)
        );
    }
    // Past its lifetime (1.1 s) the spark is gone.
    steps(&mut s, 60 * 11 / 10 - n + 1, dt);
    assert!(particles(&mut s).is_empty());
}

/// The shipped stateless effect, thousands of sparks with random birth
/// values: the closed form is a flow, so from each spark's state read at
/// t1, the closed form over t2 - t1 must give its state read at t2.
#[test]
fn shipped_stateless_effect_is_consistent_over_time() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/pipelines/sparks_stateless.ron"
    ))
    .expect("read pipelines/sparks_stateless.ron");
    let compiled = compile_with(
        &text,
        &Overrides {
            capacity: Some(4096),
            ..Default::default()
        },
    );
    assert!(common::one(&compiled).desc.is_stateless());
    let (g, k) = (-9.81f32 as f64, 0.6f32 as f64);
    let dt = 1.0f32 / 60.0;
    let mut s = sim(&compiled);
    steps(&mut s, 30, dt);
    let a = particles(&mut s);
    steps(&mut s, 12, dt);
    let b = particles(&mut s);
    let tau = 12.0 * dt as f64;
    let decay = (-k * tau).exp();
    let mut compared = 0;
    for i in 0..a.len() {
        let Some(j) = b.slots.iter().position(|s| *s == a.slots[i]) else {
            continue;
        };
        if b.age(j) < a.age(i) {
            continue; // the slot was reused
        }
        let (x, v) = (a.position(i), a.velocity(i));
        let want: [f64; 3] = std::array::from_fn(|c| {
            let vinf = if c == 1 { g / k } else { 0.0 };
            x[c] as f64 + vinf * tau + (v[c] as f64 - vinf) * (1.0 - decay) / k
        });
        let err = dist(b.position(j), want);
        assert!(
            err < 1e-4,
            "slot {}: {:?} vs {want:?}",
            a.slots[i],
            b.position(j)
        );
        compared += 1;
    }
    assert!(
        compared > 500,
        "only {compared} sparks lived through both readbacks"
    );
}

// ----- parameters ---------------------------------------------------------------

#[test]
fn set_param_changes_gravity_between_steps() {
    let text = r#"Effect(
    name: "param",
    capacity: 8,
    seed: 1,
    params: { "gravity": Vec3(0.0, -9.81, 0.0), "scale": F32(1.0) },
    nodes: {
        "e": Spawn(
            bursts: [Burst(at: 0.0, count: 1)],
            shape: Point((0.0, 0.0, 0.0)),
            init: { "velocity": (0.0, 0.0, 0.0), "lifetime": 1000.0 },
        ),
        "g": Gravity("params.gravity * params.scale"),
        "never": Kill(When("age > 900.0")),
    },
    update: ["g", "never"],
)"#;
    let compiled = compile(text);
    let dt = 1.0f32 / 60.0;
    let mut s = sim(&compiled);
    steps(&mut s, 30, dt);
    let (_, v1) = only_particle(&particles(&mut s));
    let want = 30.0 * -9.81f32 as f64 * dt as f64;
    assert!((v1[1] as f64 - want).abs() < 1e-4, "{v1:?} vs {want}");
    // Sideways and up from now on: the velocity's change follows.
    s.set_param("gravity", &[2.0, 5.0, 0.0]).unwrap();
    s.set_param("scale", &[0.5]).unwrap();
    steps(&mut s, 30, dt);
    let (_, v2) = only_particle(&particles(&mut s));
    let dv = [v2[0] - v1[0], v2[1] - v1[1], v2[2] - v1[2]];
    let want = [1.0, 2.5, 0.0].map(|a: f64| a * 30.0 * dt as f64);
    assert!(dist(dv, want) < 1e-4, "velocity change {dv:?} vs {want:?}");

    // Bad input is an error, not a panic, and changes nothing.
    let err = s.set_param("gravty", &[0.0, 0.0, 0.0]).unwrap_err();
    assert!(matches!(err, RuntimeError::UnknownParam { .. }), "{err}");
    assert!(
        err.to_string().contains("gravity"),
        "lists the known names: {err}"
    );
    let err = s.set_param("gravity", &[1.0, 2.0]).unwrap_err();
    assert!(matches!(err, RuntimeError::ParamValue { .. }), "{err}");
    let err = s.set_param("scale", &[1.0, 2.0]).unwrap_err();
    assert!(matches!(err, RuntimeError::ParamValue { .. }), "{err}");
    let err = s.set_param("scale", &[f32::NAN]).unwrap_err();
    assert!(matches!(err, RuntimeError::ParamValue { .. }), "{err}");
    let err = s
        .set_param("gravity", &[0.0, f32::INFINITY, 0.0])
        .unwrap_err();
    assert!(matches!(err, RuntimeError::ParamValue { .. }), "{err}");
    steps(&mut s, 30, dt);
    let (_, v3) = only_particle(&particles(&mut s));
    let dv = [v3[0] - v2[0], v3[1] - v2[1], v3[2] - v2[2]];
    assert!(
        dist(dv, want) < 1e-4,
        "a rejected value leaked: {dv:?} vs {want:?}"
    );
    // Bad steps too.
    for bad in [0.0, -0.1, f32::NAN, f32::INFINITY] {
        assert!(
            matches!(s.step(bad), Err(RuntimeError::BadStep(_))),
            "step({bad})"
        );
    }
}

#[test]
fn rate_parameter_changes_births() {
    let text = r#"Effect(
    name: "rate",
    capacity: 4096,
    seed: 1,
    params: { "rate": F32(600.0) },
    nodes: {
        "e": Spawn(
            rate: Param("rate"),
            shape: Point((0.0, 0.0, 0.0)),
            init: { "velocity": (0.0, 1.0, 0.0), "lifetime": 100.0 },
        ),
        "expire": Kill(Age),
    },
    update: ["expire"],
)"#;
    let mut s = sim(&compile(text));
    let dt = 0.01f32;
    steps(&mut s, 50, dt);
    s.set_param("rate", &[100.0]).unwrap();
    steps(&mut s, 50, dt);
    // A negative rate is refused (a rate takes 0 or more); zero spawns
    // nothing.
    let e = s.set_param("rate", &[-5.0]).expect_err("a negative rate");
    assert!(e.to_string().contains("0 or more"), "{e}");
    s.set_param("rate", &[0.0]).unwrap();
    steps(&mut s, 50, dt);
    let st = stats(&mut s);
    let per = |r: std::ops::Range<usize>| st[r].iter().map(|x| x.spawned).sum::<u32>() as f64;
    // rate * T, within one particle (the fraction carried).
    assert!((per(0..50) - 300.0).abs() <= 1.0, "{}", per(0..50));
    assert!((per(50..100) - 50.0).abs() <= 1.0, "{}", per(50..100));
    assert_eq!(per(100..150), 0.0);
    assert_eq!(particles(&mut s).len() as f64, per(0..150));
}
