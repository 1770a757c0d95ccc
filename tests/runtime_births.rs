//! Births and deaths on the GPU: rates, bursts, lifetimes, moved emitters,
//! each death rule, and runs that repeat exactly. Expected counts come from the effect's numbers (rate
//! times time, burst schedules), never from an earlier run.

mod common;

use common::*;
use snowdrift::Overrides;
use snowdrift::effect::Allocator;

const ALLOCATORS: [Allocator; 2] = [Allocator::CpuHeap, Allocator::GpuFreeList];

fn with_allocator(text: &str, allocator: Allocator) -> snowdrift::Compiled {
    compile_with(
        text,
        &Overrides {
            allocator: Some(allocator),
            ..Default::default()
        },
    )
}

/// An emitter `spawn` (its fields), `Kill(Age)`, and `extra` nodes.
fn effect(capacity: u32, spawn: &str, extra: &[(&str, &str)]) -> String {
    let mut nodes = String::new();
    let mut update = vec!["\"expire\"".to_string()];
    for (name, node) in extra {
        nodes.push_str(&format!("        \"{name}\": {node},\n"));
        update.insert(update.len() - 1, format!("\"{name}\""));
    }
    format!(
        r#"Effect(
    name: "births",
    capacity: {capacity},
    seed: 9,
    nodes: {{
        "e": Spawn({spawn}),
{nodes}        "expire": Kill(Age),
    }},
    update: [{}],
)"#,
        update.join(", ")
    )
}

#[test]
fn a_rate_gives_rate_times_time() {
    let rate = 1234.5;
    let text = effect(
        8192,
        &format!(
            r#"rate: {rate:?},
            shape: Sphere(center: (0.0, 0.0, 0.0), radius: 1.0),
            init: {{ "velocity": "direction", "lifetime": 100.0 }}"#
        ),
        &[],
    );
    for allocator in ALLOCATORS {
        for dt in [1.0f32 / 60.0, 1.0 / 23.0] {
            let mut s = sim(&with_allocator(&text, allocator));
            let n = (2.0 / dt).round() as u32;
            steps(&mut s, n, dt);
            let p = particles(&mut s);
            let st = stats(&mut s);
            let spawned: u32 = st.iter().map(|x| x.spawned).sum();
            let want = rate * s.time();
            // Within one step's worth of births.
            let tol = rate * dt as f64;
            assert!(
                (spawned as f64 - want).abs() <= tol,
                "{allocator:?} dt={dt}: {spawned} spawned, rate * T = {want}"
            );
            assert_eq!(p.len() as u32, spawned, "{allocator:?}: live vs spawned");
            assert_eq!(st.last().unwrap().live, spawned);
            assert!(st.iter().all(|x| x.dropped == 0 && x.died == 0));
            // Every step spawns floor or ceil of rate * dt.
            let per = rate * dt as f64;
            assert!(
                st.iter()
                    .all(|x| (x.spawned as f64 - per).abs() < 1.0 + 1e-9),
                "{allocator:?}: uneven steps"
            );
        }
    }
}

/// The step that contains time `at`: births of `[t0, t0 + dt)` fire there.
fn step_containing(at: f32, dt: f32) -> u32 {
    (at as f64 / dt as f64).floor() as u32
}

#[test]
fn bursts_fire_their_counts_at_their_times() {
    let text = effect(
        1024,
        r#"bursts: [
                Burst(at: 0.11, count: 50),
                Burst(at: 0.27, count: 20, every: 0.5, times: 3),
                Burst(at: 0.05, count: 7, every: 0.8),
            ],
            shape: Point((0.0, 0.0, 0.0)),
            init: { "velocity": (0.0, 1.0, 0.0), "lifetime": 100.0 }"#,
        &[],
    );
    let dt = 0.02f32;
    let n = 150; // 3 s
    // What each step should spawn, from the schedule.
    let mut want = vec![0u32; n as usize];
    want[step_containing(0.11, dt) as usize] += 50;
    for i in 0..3 {
        want[step_containing(0.27 + 0.5 * i as f32, dt) as usize] += 20;
    }
    let mut i = 0;
    while 0.05 + 0.8 * i as f32 <= 2.99 {
        want[step_containing(0.05 + 0.8 * i as f32, dt) as usize] += 7;
        i += 1;
    }
    assert_eq!(want.iter().sum::<u32>(), 50 + 60 + 4 * 7);
    for allocator in ALLOCATORS {
        let mut s = sim(&with_allocator(&text, allocator));
        steps(&mut s, n, dt);
        let st = stats(&mut s);
        let got: Vec<u32> = st.iter().map(|x| x.spawned).collect();
        assert_eq!(got, want, "{allocator:?}: births per step");
        // The particles say the same: a particle born in step k has been
        // updated n - k times, so its age is (n - k) dt.
        let p = particles(&mut s);
        let mut by_step = vec![0u32; n as usize];
        for i in 0..p.len() {
            let updates = (p.age(i) / dt).round() as u32;
            assert!((p.age(i) - updates as f32 * dt).abs() < 1e-4);
            by_step[(n - updates) as usize] += 1;
        }
        assert_eq!(by_step, want, "{allocator:?}: birth steps from ages");
    }
}

/// Lifetimes are honoured: no particle outlives its lifetime, lifetimes
/// come from their distribution, and in steady state the live count is
/// rate times the mean lifetime. Covers lifetimes the CPU knows (the CPU
/// heap frees on time), lifetimes only the GPU knows (the heap hears of
/// deaths from the dead list), and the GPU free list.
#[test]
fn lifetimes_are_honoured() {
    let rate = 2000.0;
    let cases = [
        // (what, allocator, lifetime, its range, mean)
        (
            "CPU-known",
            Allocator::CpuHeap,
            "Uniform(0.5, 1.5)",
            (0.5, 1.5),
            1.0,
        ),
        (
            "GPU-known",
            Allocator::CpuHeap,
            "\"0.9 + 0.5 * direction.x\"",
            (0.4, 1.4),
            0.9,
        ),
        (
            "free list",
            Allocator::GpuFreeList,
            "Uniform(0.5, 1.5)",
            (0.5, 1.5),
            1.0,
        ),
    ];
    let dt = 1.0f32 / 60.0;
    for (what, allocator, lifetime, (lo, hi), mean) in cases {
        let text = effect(
            8192,
            &format!(
                r#"rate: {rate:?},
            shape: Sphere(center: (0.0, 0.0, 0.0), radius: 1.0, surface: true),
            init: {{ "velocity": "direction", "lifetime": {lifetime} }}"#
            ),
            &[],
        );
        let compiled = with_allocator(&text, allocator);
        if what == "GPU-known" {
            assert!(
                common::one(&compiled).desc.deaths.gpu_decided
                    && !common::one(&compiled).desc.deaths.cpu_lifetimes
            );
        }
        if what == "CPU-known" {
            assert!(
                common::one(&compiled).desc.deaths.cpu_lifetimes
                    && !common::one(&compiled).desc.deaths.gpu_decided
            );
        }
        let mut s = sim(&compiled);
        for _ in 0..12 {
            steps(&mut s, 15, dt);
            let p = particles(&mut s);
            for i in 0..p.len() {
                let (age, life) = (p.age(i), p.lifetime(i));
                assert!(
                    age <= life,
                    "{what}, step {}: slot {} has age {age} > lifetime {life}",
                    s.steps(),
                    p.slots[i]
                );
                assert!(
                    life >= lo - 1e-6 && life <= hi + 1e-6,
                    "{what}: lifetime {life} outside [{lo}, {hi}]"
                );
            }
            // Steady state after the longest lifetime: the births of the
            // last `a` seconds survive with probability P(L > a), which
            // integrates to the mean lifetime. A few % covers the
            // randomness (the count's standard deviation is about 20).
            if s.time() > hi as f64 + 0.1 {
                let want = rate * mean;
                let got = p.len() as f64;
                assert!(
                    (got - want).abs() < 0.05 * want,
                    "{what}, t={:.2}: {got} live, rate * mean lifetime = {want}",
                    s.time()
                );
            }
            // After `finish`, every death has been heard of: the counts agree.
            let live = stats(&mut s).last().unwrap().live;
            assert_eq!(
                live as usize,
                p.len(),
                "{what}, step {}: stats.live",
                s.steps()
            );
            if let Some(h) = common::one_running(&s).heap() {
                assert_eq!(h.live() as usize, p.len(), "{what}: heap live");
                assert!(p.slots.iter().all(|&slot| h.is_live(slot)));
            }
        }
    }
}

// ----- reproducibility ---------------------------------------------------------

/// Random everywhere: shape, init, lifetimes, random deaths in update,
/// turbulence that reads time.
const RANDOM_EFFECT: &str = r#"Effect(
    name: "random",
    capacity: 4096,
    seed: 21,
    attributes: { "tint": Vec3, "spark": F32 },
    nodes: {
        "jet": Spawn(
            rate: 1500.0,
            shape: Cone(apex: (0.0, 0.1, 0.0), axis: (0.0, 1.0, 0.0), angle: 20.0, radius: 0.1),
            init: {
                "velocity": "direction * uniform(3.0, 5.0)",
                "lifetime": Uniform(0.5, 1.2),
                "tint": "vec3(rand(), rand(), rand())",
                "spark": "rand()",
            },
        ),
        "pop": Spawn(
            bursts: [Burst(at: 0.2, count: 300, every: 0.4)],
            shape: Sphere(center: (0.0, 2.0, 0.0), radius: 0.3, surface: true),
            init: { "velocity": "direction * 2.0", "lifetime": Uniform(0.3, 0.6), "spark": 1.0 },
        ),
        "gravity": Gravity((0.0, -9.81, 0.0)),
        "flutter": Turbulence(strength: 2.0, scale: 0.7, noise: Curl, speed: 0.3),
        "jitter": Force("vec3(uniform(-1.0, 1.0), 0.0, uniform(-1.0, 1.0))"),
        "ground": Collide(shape: Plane(normal: (0.0, 1.0, 0.0), offset: 0.0), restitution: 0.5, friction: 0.1),
        "fizzle": Kill(When("spark < 0.5 && rand() < 0.05")),
        "expire": Kill(Age),
    },
    update: ["gravity", "flutter", "jitter", "ground", "fizzle", "expire"],
)"#;

fn run_csv(compiled: &snowdrift::Compiled, n: u32) -> String {
    let mut s = sim(compiled);
    steps(&mut s, n, 1.0 / 60.0);
    let st = stats(&mut s);
    assert!(
        st.iter().all(|x| x.dropped == 0),
        "capacity too small for the test"
    );
    particles(&mut s).to_csv()
}

/// The particles as a multiset: rows without the slot column, sorted.
fn rows(csv: &str) -> Vec<String> {
    let mut rows: Vec<String> = csv
        .lines()
        .skip(1)
        .map(|l| l.split_once(',').expect("slot column").1.to_string())
        .collect();
    rows.sort();
    rows
}

#[test]
fn same_seed_same_particles_other_seed_other_particles() {
    for allocator in ALLOCATORS {
        let compiled = with_allocator(RANDOM_EFFECT, allocator);
        let a = run_csv(&compiled, 90);
        let b = run_csv(&compiled, 90);
        assert!(a.lines().count() > 500, "{allocator:?}: too few particles");
        match allocator {
            // The CPU picks every slot: the dump repeats byte for byte.
            Allocator::CpuHeap => assert!(a == b, "CPU heap: two runs with seed 21 differ"),
            // Slots come off the free-list stack by atomics, in whatever
            // order the GPU's threads get there (and deaths go back on in
            // that order), so the same particles can sit in other slots.
            Allocator::GpuFreeList => assert!(
                rows(&a) == rows(&b),
                "GPU free list: two runs with seed 21 have different particles"
            ),
        }
        let c = run_csv(&compiled.clone().with_seed(22), 90);
        // Not just a few values: the particles differ throughout.
        let (ra, rc) = (rows(&a), rows(&c));
        let same = ra.iter().filter(|r| rc.binary_search(r).is_ok()).count();
        assert!(
            same < ra.len() / 100,
            "{allocator:?}: {same} of {} particles identical across seeds 21 and 22",
            ra.len()
        );
    }
}

// ----- death rules ---------------------------------------------------------------

/// One particle moving at a constant `velocity` from the origin, killed by
/// `rule`, with an allocator.
fn doomed(velocity: &str, extra: &str, rule: &str, allocator: Allocator) -> snowdrift::Compiled {
    let text = format!(
        r#"Effect(
    name: "doomed",
    capacity: 8,
    seed: 1,
    nodes: {{
        "e": Spawn(
            bursts: [Burst(at: 0.0, count: 1)],
            shape: Point((0.0, 0.0, 0.0)),
            init: {{ "velocity": {velocity}, "lifetime": 100.0 }},
        ),
        {extra}
        "rule": Kill({rule}),
    }},
    update: [{}"rule"],
)"#,
        if extra.is_empty() { "" } else { "\"air\", " }
    );
    with_allocator(&text, allocator)
}

/// Each rule kills in the step the motion says it should, not before.
#[test]
fn kill_rules_fire_in_the_step_the_motion_predicts() {
    let dt = 1.0f32 / 60.0;
    let (dtf, k) = (dt as f64, 1.5f32 as f64);
    // Steps after which the particle is gone: the first n where the rule
    // holds at x_n (after n updates).
    let x_after = |n: u32, speed: f64| speed * n as f64 * dtf;
    let first = |holds: &dyn Fn(u32) -> bool| (1..1000).find(|n| holds(*n)).unwrap();
    let cases: Vec<(&str, &str, &str, u32)> = vec![
        (
            "(2.1, 0.0, 0.0)",
            "",
            "Outside(Box(center: (0.0, 0.0, 0.0), half: (1.0, 1.0, 1.0)))",
            first(&|n| x_after(n, 2.1) > 1.0),
        ),
        (
            "(0.0, 0.0, -1.3)",
            "",
            "Outside(Sphere(center: (0.0, 0.0, 0.0), radius: 0.7))",
            first(&|n| x_after(n, 1.3) > 0.7),
        ),
        (
            "(0.0, 1.7, 0.0)",
            "",
            "Inside(Box(center: (0.0, 2.0, 0.0), half: (1.0, 0.5, 1.0)))",
            first(&|n| x_after(n, 1.7) > 1.5),
        ),
        (
            "(0.9, 0.9, 0.0)",
            "",
            "Inside(Sphere(center: (2.0, 2.0, 0.0), radius: 1.0))",
            first(&|n| {
                let x = x_after(n, 0.9);
                (2.0 * (2.0 - x).powi(2)).sqrt() < 1.0
            }),
        ),
        (
            // Speed 3 e^{-k t} drops below 1 in the step where 3 r^n < 1.
            "(3.0, 0.0, 0.0)",
            "\"air\": Drag(1.5),",
            "SpeedBelow(1.0)",
            first(&|n| 3.0 * (-k * dtf * n as f64).exp() < 1.0),
        ),
        (
            "(1.0, 0.0, 0.0)",
            "",
            "When(\"age > 0.26\")",
            first(&|n| n as f64 * dtf > 0.26),
        ),
    ];
    for (velocity, extra, rule, dies_after) in cases {
        for allocator in ALLOCATORS {
            let mut s = sim(&doomed(velocity, extra, rule, allocator));
            steps(&mut s, dies_after - 1, dt);
            assert_eq!(
                particles(&mut s).len(),
                1,
                "{rule} ({allocator:?}): dead before step {dies_after}"
            );
            step(&mut s, dt);
            assert!(
                particles(&mut s).is_empty(),
                "{rule} ({allocator:?}): alive after step {dies_after}"
            );
            let st = stats(&mut s);
            assert_eq!(st.iter().map(|x| x.died).sum::<u32>(), 1, "{rule}");
            assert_eq!(st.last().unwrap().live, 0);
            if let Some(h) = common::one_running(&s).heap() {
                assert_eq!((h.live(), h.range()), (0, 0), "{rule}: heap slot not freed");
            }
        }
    }
}

/// A moved emitter spawns in its transformed shape, with its transformed
/// direction, from the next step on.
#[test]
fn moved_emitters_spawn_where_they_were_moved() {
    use glam::{Mat4, Quat, Vec3};
    let text = effect(
        1024,
        r#"rate: 600.0,
            shape: Disc(center: (1.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0), radius: 0.5),
            init: { "velocity": "direction * 2.0", "lifetime": 10.0 }"#,
        &[],
    );
    // Scale 3, a quarter turn about z (so the disc's normal +y becomes -x),
    // then up 5: the disc is centred on (0, 8, 0) in the plane x = 0 with
    // radius 1.5, and particles leave along -x.
    let m = Mat4::from_scale_rotation_translation(
        Vec3::splat(3.0),
        Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
        Vec3::new(0.0, 5.0, 0.0),
    );
    let dt = 0.02f32;
    for allocator in ALLOCATORS {
        let mut s = sim(&with_allocator(&text, allocator));
        assert!(s.set_emitter_transform("nope", m).is_err());
        s.set_emitter_transform("e", m).unwrap();
        steps(&mut s, 5, dt);
        // Put back, not moved back: the step's births are all at home.
        assert!(s.place_emitter("nope", m).is_err());
        s.place_emitter("e", Mat4::IDENTITY).unwrap();
        step(&mut s, dt);
        let p = particles(&mut s);
        let (mut moved, mut home, mut widest) = (0, 0, 0.0f64);
        for i in 0..p.len() {
            let (x, v) = (p.position(i), p.velocity(i));
            // Born in the last step (one update) or before (two or more).
            if p.age(i) < 1.5 * dt {
                // From the untransformed disc, along +y: one step of travel.
                let r = dist([x[0], 0.0, x[2]], [1.0, 0.0, 0.0]);
                assert!(r <= 0.5 + 1e-5, "{allocator:?}: {x:?} off the home disc");
                assert!((x[1] as f64 - 2.0 * dt as f64).abs() < 1e-5);
                assert!(dist(v, [0.0, 2.0, 0.0]) < 1e-5, "{v:?}");
                home += 1;
            } else {
                // x = -2 * age along the moved direction, on the moved disc.
                let age = p.age(i) as f64;
                assert!(
                    (x[0] as f64 + 2.0 * age).abs() < 1e-4,
                    "{allocator:?}: {x:?} at age {age}"
                );
                let r = dist([0.0, x[1], x[2]], [0.0, 8.0, 0.0]);
                assert!(r <= 1.5 + 1e-4, "{allocator:?}: {x:?} off the moved disc");
                assert!(dist(v, [-2.0, 0.0, 0.0]) < 1e-4, "{v:?}");
                widest = widest.max(r);
                moved += 1;
            }
        }
        // 600/s for 5 steps, then one more: whole particles of rate * time
        // (just under 60 and 72, as 0.02 is just under 0.02 in f32).
        let births = |steps: f64| (600.0 * steps * dt as f64).floor() as u32;
        assert_eq!(
            (moved, home),
            (births(5.0), births(6.0) - births(5.0)),
            "{allocator:?}"
        );
        assert!(
            widest > 1.0,
            "the moved disc is not scaled: widest {widest}"
        );
    }
}
