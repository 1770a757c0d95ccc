//! Moving emitters on the GPU: `per_meter` births over a known path, the
//! births of a step spread along the segment the emitter covered, and
//! `emitter.velocity` inherited by newborns. Expected values come from the
//! path (its length, its speed), never from an earlier run.

use crate::common::*;
use glam::{Mat4, Vec3};
use snowdrift::Overrides;
use snowdrift::effect::Allocator;

const ALLOCATORS: [Allocator; 2] = [Allocator::CpuHeap, Allocator::GpuFreeList];

/// A point emitter with `spawn` fields, particles that stay where they are
/// born (no forces) and live long past the test.
fn torch(spawn: &str, velocity: &str) -> String {
    format!(
        r#"Effect(
    name: "torch",
    capacity: 16384,
    seed: 3,
    nodes: {{
        "torch": Spawn(
            {spawn}
            shape: Point((0.0, 1.0, 0.0)),
            init: {{ "velocity": "{velocity}", "lifetime": 100.0 }},
        ),
        "expire": Kill(Age),
    }},
    update: ["expire"],
)"#
    )
}

fn compiled(text: &str, allocator: Allocator) -> snowdrift::Compiled {
    compile_with(
        text,
        &Overrides {
            allocator: Some(allocator),
            ..Default::default()
        },
    )
}

/// Runs `n` steps of `dt`, the emitter at `path(t)` at the end of each.
fn run_along(s: &mut snowdrift::runtime::Simulation, n: u32, dt: f32, path: impl Fn(f32) -> Mat4) {
    s.set_emitter_transform("torch", path(0.0)).unwrap();
    for k in 0..n {
        s.set_emitter_transform("torch", path((k + 1) as f32 * dt))
            .unwrap();
        step(s, dt);
    }
}

fn circle(radius: f32, period: f32) -> impl Fn(f32) -> Mat4 {
    move |t| {
        let a = std::f32::consts::TAU * t / period;
        Mat4::from_translation(Vec3::new(radius * a.cos(), 0.0, radius * a.sin()))
    }
}

#[test]
fn per_meter_gives_births_per_metre_of_the_path() {
    let text = torch("per_meter: 500.0,", "vec3(0.0)");
    let dt = 1.0 / 60.0;
    for allocator in ALLOCATORS {
        // A straight line at 3 m/s for 1 s: 3 m, 1500 births.
        let mut s = sim(&compiled(&text, allocator));
        run_along(&mut s, 60, dt, |t| {
            Mat4::from_translation(Vec3::new(3.0 * t, 0.0, 0.0))
        });
        let n = particles(&mut s).len() as f64;
        assert!(
            (n - 1500.0).abs() <= 15.0,
            "{allocator:?}: {n} births over 3 m"
        );

        // A circle of radius 1 once round in 1 s (2 pi m, measured by the
        // chords of 60 steps: 0.05% short), 3141.6 births.
        let mut s = sim(&compiled(&text, allocator));
        run_along(&mut s, 60, dt, circle(1.0, 1.0));
        let n = particles(&mut s).len() as f64;
        let expected = 500.0 * std::f64::consts::TAU;
        assert!(
            (n - expected).abs() <= 0.01 * expected,
            "{allocator:?}: {n} births round a circle of 2 pi m, expected {expected:.0}"
        );

        // Standing still: none.
        let mut s = sim(&compiled(&text, allocator));
        run_along(&mut s, 30, dt, |_| Mat4::from_translation(Vec3::X));
        assert_eq!(
            particles(&mut s).len(),
            0,
            "{allocator:?}: births without motion"
        );
    }
}

#[test]
fn a_steps_births_are_spread_along_its_segment() {
    // One step of 0.5 s across 4 m of x: 400 births of `per_meter`, and 100
    // of `rate` (births a second), all evenly along x in [0, 4].
    let text = torch("rate: 200.0, per_meter: 100.0,", "vec3(0.0)");
    for allocator in ALLOCATORS {
        let mut s = sim(&compiled(&text, allocator));
        s.set_emitter_transform("torch", Mat4::IDENTITY).unwrap();
        s.set_emitter_transform("torch", Mat4::from_translation(Vec3::new(4.0, 0.0, 0.0)))
            .unwrap();
        step(&mut s, 0.5);
        let p = particles(&mut s);
        assert_eq!(p.len(), 500, "{allocator:?}");
        let mut xs: Vec<f64> = (0..p.len()).map(|i| p.position(i)[0] as f64).collect();
        xs.sort_by(f64::total_cmp);
        // Evenly: birth k of n at (k + 0.5) / n of the way.
        for (k, x) in xs.iter().enumerate() {
            let expected = 4.0 * (k as f64 + 0.5) / 500.0;
            assert!(
                (x - expected).abs() < 1e-3,
                "{allocator:?}: birth {k} at x = {x}"
            );
        }
        for i in 0..p.len() {
            let at = p.position(i);
            assert!((at[1] - 1.0).abs() < 1e-5 && at[2].abs() < 1e-5, "{at:?}");
        }
    }
}

#[test]
fn newborns_inherit_the_emitters_velocity() {
    let text = torch("rate: 600.0,", "emitter.velocity");
    let dt = 1.0 / 60.0;
    for allocator in ALLOCATORS {
        // A straight line: every newborn moves at the line's velocity.
        let mut s = sim(&compiled(&text, allocator));
        let v = Vec3::new(2.0, 0.5, -1.0);
        run_along(&mut s, 10, dt, |t| Mat4::from_translation(v * t));
        let p = particles(&mut s);
        assert!(p.len() >= 90, "{allocator:?}: {} births", p.len());
        for i in 0..p.len() {
            let got = Vec3::from(p.velocity(i));
            assert!(
                (got - v).length() < 1e-3,
                "{allocator:?}: {got} against {v}"
            );
        }

        // A circle of radius 2 once round in 4 s: speed pi m/s along the
        // tangent (the chord's over a step: 0.01% slower).
        let mut s = sim(&compiled(&text, allocator));
        run_along(&mut s, 20, dt, circle(2.0, 4.0));
        let p = particles(&mut s);
        let speed = std::f32::consts::PI;
        for i in 0..p.len() {
            let got = Vec3::from(p.velocity(i));
            assert!(
                (got.length() - speed).abs() < 2e-3 * speed,
                "{allocator:?}: speed {} against {speed}",
                got.length()
            );
            // Tangent: across the radius at the birth point (where it is,
            // less its travel since).
            let at = Vec3::from(p.position(i)) - got * p.age(i) - Vec3::Y;
            assert!(
                (at.length() - 2.0).abs() < 1e-3,
                "born off the circle at {at}"
            );
            // The velocity is the step's chord, which turns from the
            // tangent by at most half the step's angle at its ends.
            let radial = Vec3::new(at.x, 0.0, at.z).normalize();
            let half_step = 0.5 * std::f32::consts::TAU * dt / 4.0;
            assert!(
                got.dot(radial).abs() <= speed * half_step.sin() * 1.01,
                "{got} not tangent at {at}"
            );
        }
    }
}

#[test]
fn placing_an_emitter_is_not_moving_it() {
    let text = torch("per_meter: 100.0,", "emitter.velocity");
    for allocator in ALLOCATORS {
        let mut s = sim(&compiled(&text, allocator));
        step(&mut s, 0.1);
        s.place_emitter("torch", Mat4::from_translation(Vec3::new(50.0, 0.0, 0.0)))
            .unwrap();
        step(&mut s, 0.1);
        assert_eq!(
            particles(&mut s).len(),
            0,
            "{allocator:?}: births along a jump"
        );
        // Then moved by 1 m: 100 births, from the new place on.
        s.set_emitter_transform("torch", Mat4::from_translation(Vec3::new(51.0, 0.0, 0.0)))
            .unwrap();
        step(&mut s, 0.1);
        let p = particles(&mut s);
        assert!((99..=101).contains(&p.len()), "{allocator:?}: {}", p.len());
        for i in 0..p.len() {
            let v = p.velocity(i)[0];
            assert!((v - 10.0).abs() < 1e-3, "{allocator:?}: velocity {v}");
            let x = p.position(i)[0] - v * p.age(i);
            assert!(
                (49.999..=51.001).contains(&x),
                "{allocator:?}: born at x = {x}"
            );
        }
    }
}

#[test]
fn run_move_carries_an_emitter_along_a_path() {
    use crate::common::cli::snowdrift;
    // 3 m/s for 60 steps of 1/60 s (3 m) at 200 a metre: 600 births.
    let run = snowdrift([
        "run",
        "tests/in/torch.ron",
        "--frames",
        "60",
        "--stats",
        "--move",
        "torch=3,0,0",
    ]);
    assert!(run.ok(), "{}", run.stderr);
    let spawned: u64 = run
        .stdout
        .lines()
        .filter(|l| l.chars().next().is_some_and(|c| c.is_ascii_digit()))
        .map(|l| {
            l.split(',')
                .nth(2)
                .and_then(|x| x.parse::<u64>().ok())
                .expect(l)
        })
        .sum();
    assert!(
        (594..=606).contains(&spawned),
        "{spawned} births over 3 m:\n{}",
        run.stdout
    );

    let run = snowdrift([
        "run",
        "tests/in/torch.ron",
        "--frames",
        "2",
        "--move",
        "tourch=1,0,0",
    ]);
    assert_eq!(run.code, Some(1));
    assert!(run.stderr.contains("unknown emitter `tourch`") && run.stderr.contains("torch"));
}
