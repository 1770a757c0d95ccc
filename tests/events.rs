//! Sub-emitters on the GPU: counts per event, what a newborn inherits,
//! contacts that fire once, chains and cycles, and reproducible sets.
//!
//! Every parent here dies at a known step: born in step 0 with a lifetime
//! of 0.09 s, its age passes the lifetime in step 5 (age 6/60), so the
//! events of a level all land in one step and the counts can be exact.

mod common;

use common::*;
use snowdrift::runtime::StepStats;

const DT: f32 = 1.0 / 60.0;
/// The step in which a particle born with lifetime 0.09 s dies (age 6/60).
const DEATH_STEP: usize = 5;

/// An effect of `n` parents (kind 0) born at once in a small sphere, and
/// `nodes` besides (sub-emitters, forces).
fn effect(capacity: u32, n: u32, nodes: &str, update: &str) -> String {
    format!(
        r#"Effect(
    name: "events",
    capacity: {capacity},
    seed: 7,
    allocator: GpuFreeList,
    attributes: {{ "kind": F32, "tag": F32 }},
    nodes: {{
        "parents": Spawn(
            bursts: [Burst(at: 0.0, count: {n})],
            shape: Sphere(center: (0.0, 1.0, 0.0), radius: 0.5),
            init: {{
                "velocity": "direction * uniform(0.5, 2.0)",
                "lifetime": 0.09,
                "kind": 0.0,
                "tag": "rand()",
            }},
        ),
        "expire": Kill(Age),
        {nodes}
    }},
    update: [{update}"expire"],
)"#
    )
}

fn run(text: &str, steps: u32) -> Vec<StepStats> {
    let mut s = sim(&compile(text));
    common::steps(&mut s, steps, DT);
    stats(&mut s)
}

#[test]
fn each_death_gives_count_children_and_the_rest_are_dropped() {
    let child = r#""burst": SubEmitter(on: Death, when: "kind < 0.5", count: 8,
        init: { "lifetime": 100.0, "kind": 1.0 }),"#;
    // Room for every child: 64 deaths give 512 births in the death step.
    let roomy = run(&effect(1024, 64, child, ""), 8);
    let s = &roomy[DEATH_STEP];
    assert_eq!(
        (s.events, s.died, s.spawned, s.dropped),
        (64, 64, 512, 0),
        "{s:?}"
    );
    assert_eq!(roomy[DEATH_STEP + 1].live, 512);
    assert!(
        roomy
            .iter()
            .enumerate()
            .all(|(i, s)| i == DEATH_STEP || s.events == 0),
        "events only where the parents die: {roomy:?}"
    );
    // 300 slots: the dead parents' 64 and the 236 never used are all the
    // children get; the other 212 are counted dropped.
    let tight = run(&effect(300, 64, child, ""), 8);
    let s = &tight[DEATH_STEP];
    assert_eq!((s.events, s.spawned, s.dropped), (64, 300, 212), "{s:?}");
    assert_eq!(tight[DEATH_STEP + 1].live, 300);
}

#[test]
fn every_event_of_a_step_is_recorded_however_many() {
    // A sub-emitter holds a record per slot of its parent: 70000 deaths in
    // one step (past the 2^16 a step it once held) are all recorded, and
    // their births all fit the capacity.
    let child = r#""burst": SubEmitter(on: Death, when: "kind < 0.5",
        init: { "lifetime": 100.0, "kind": 1.0 }),"#;
    let st = run(&effect(1 << 17, 70_000, child, ""), DEATH_STEP as u32 + 1);
    let s = &st[DEATH_STEP];
    assert_eq!((s.events, s.events_dropped), (70_000, 0), "{s:?}");
    assert_eq!((s.spawned, s.dropped), (70_000, 0), "{s:?}");
}

#[test]
fn a_newborn_starts_as_its_parent_was_at_the_event() {
    let child = r#""burst": SubEmitter(on: Death, when: "kind < 0.5", count: 3,
        init: { "velocity": "parent.velocity", "tag": "parent.tag", "lifetime": 100.0, "kind": 1.0 }),"#;
    let mut s = sim(&compile(&effect(1024, 50, child, "")));
    common::steps(&mut s, DEATH_STEP as u32, DT);
    let before = particles(&mut s);
    assert_eq!(before.len(), 50);
    common::step(&mut s, DT);
    let after = particles(&mut s);
    assert_eq!(after.len(), 150, "3 children of each of the 50 parents");
    let tag = before.column("tag").unwrap();
    let kind = after.column("kind").unwrap();
    for i in 0..after.len() {
        assert_eq!(after.row(i)[kind], 1.0, "only children are left");
        let t = after.row(i)[tag];
        let parents: Vec<usize> = (0..before.len())
            .filter(|&j| before.row(j)[tag] == t)
            .collect();
        assert_eq!(parents.len(), 1, "child {i}'s tag {t} names one parent");
        let p = parents[0];
        let (pp, pv) = (before.position(p), before.velocity(p));
        // The parent moved once more in the step it died: x += v dt.
        let at_death = [0, 1, 2].map(|k| pp[k] + pv[k] * DT);
        let (cp, cv) = (after.position(i), after.velocity(i));
        for k in 0..3 {
            assert!(
                (cp[k] - at_death[k]).abs() <= 1e-5,
                "child {i} at {cp:?}, parent at death {at_death:?}"
            );
        }
        assert_eq!(cv, pv, "the velocity is inherited exactly");
        assert_eq!(after.age(i), 0.0, "born after the step's update");
    }
    let mut per_tag: Vec<u32> = (0..before.len())
        .map(|j| {
            let t = before.row(j)[tag];
            (0..after.len()).filter(|&i| after.row(i)[tag] == t).count() as u32
        })
        .collect();
    per_tag.dedup();
    assert_eq!(per_tag, vec![3], "every parent has exactly 3 children");
}

#[test]
fn a_contact_fires_once_however_long_it_lasts() {
    // Parents fall onto the ground and rest there (no bounce): one
    // contact each over two seconds, though they touch it every step.
    let text = r#"Effect(
    name: "landing",
    capacity: 256,
    allocator: GpuFreeList,
    attributes: { "kind": F32 },
    nodes: {
        "drops": Spawn(
            bursts: [Burst(at: 0.0, count: 32)],
            shape: Box(center: (0.0, 1.0, 0.0), half: (1.0, 0.5, 1.0)),
            init: { "kind": 0.0 },
        ),
        "gravity": Gravity((0.0, -9.8, 0.0)),
        "ground": Collide(shape: Plane(normal: (0.0, 1.0, 0.0), offset: 0.0), restitution: 0.0),
        "splash": SubEmitter(on: Contact("ground"), when: "kind < 0.5", count: 2, init: { "kind": 1.0 }),
    },
    update: ["gravity", "ground"],
)"#;
    let st = run(text, 120);
    let events: u32 = st.iter().map(|s| s.events).sum();
    assert_eq!(events, 32, "one contact per particle");
    assert_eq!(st.last().unwrap().live, 32 + 64);
    // With a bounce each landing is a contact of its own.
    let bouncy = common::replace_once(text, "restitution: 0.0", "restitution: 0.7");
    let st = run(&bouncy, 120);
    let events: u32 = st.iter().map(|s| s.events).sum();
    assert!(
        events > 2 * 32,
        "bounces land several times: {events} contacts"
    );
}

#[test]
fn a_three_level_chain_adds_up() {
    let nodes = r#"
        "l1": SubEmitter(on: Death, when: "kind < 0.5", count: 4,
            init: { "lifetime": 0.09, "kind": 1.0 }),
        "l2": SubEmitter(on: Death, when: "kind > 0.5 && kind < 1.5", count: 3,
            init: { "lifetime": 0.09, "kind": 2.0 }),
        "l3": SubEmitter(on: Death, when: "kind > 1.5 && kind < 2.5", count: 2,
            init: { "lifetime": 100.0, "kind": 3.0 }),"#;
    let n = 20;
    let st = run(&effect(4096, n, nodes, ""), 20);
    // Children are born after the update of their parents' death step:
    // they first age in the next one, so each level dies 6 steps later.
    for (step, events, born) in [
        (DEATH_STEP, n, 4 * n),
        (DEATH_STEP + 6, 4 * n, 12 * n),
        (DEATH_STEP + 12, 12 * n, 24 * n),
    ] {
        let s = &st[step];
        assert_eq!((s.events, s.spawned), (events, born), "step {step}: {s:?}");
    }
    let total: u32 = st.iter().map(|s| s.events).sum();
    assert_eq!(total, n + 4 * n + 12 * n);
    assert_eq!(st.last().unwrap().live, 24 * n);
}

#[test]
fn a_cycle_is_bounded_by_the_capacity() {
    // Every death gives two of the same kind: the population doubles
    // until the capacity stops it; the excess is counted, nothing hangs.
    let nodes = r#""again": SubEmitter(on: Death, count: 2, init: { "lifetime": 0.05 }),"#;
    let st = run(&effect(1000, 10, nodes, ""), 120);
    assert_eq!(
        (st[0].spawned, st[0].events),
        (10, 0),
        "the burst: {:?}",
        st[0]
    );
    for s in &st[1..] {
        // Every death is an event, and each event asks for two births:
        // each is born or counted dropped, none lost or made up.
        assert_eq!(s.events, s.died, "step {}: {s:?}", s.step);
        assert_eq!(
            s.spawned as u64 + s.dropped,
            2 * s.events as u64,
            "step {}: {s:?}",
            s.step
        );
    }
    // The births that fit fill the pool to the last slot.
    assert!(st.iter().any(|s| s.live == 1000), "filled: {st:?}");
    assert!(st.iter().any(|s| s.dropped > 0), "the excess is counted");
    assert!(
        st[100..].iter().all(|s| s.live > 400),
        "it keeps going: {:?}",
        &st[100..]
    );
}

/// The live particles as a sorted list of their values' bits (slots left
/// out: the GPU free list may place them differently).
fn particle_set(text: &str, steps: u32) -> Vec<Vec<u32>> {
    let mut s = sim(&compile(text));
    common::steps(&mut s, steps, DT);
    let p = particles(&mut s);
    let mut rows: Vec<Vec<u32>> = (0..p.len())
        .map(|i| p.row(i).iter().map(|v| v.to_bits()).collect())
        .collect();
    rows.sort();
    rows
}

#[test]
fn one_seed_gives_one_set_of_particles() {
    let nodes = r#"
        "stars": SubEmitter(on: Death, when: "kind < 0.5", count: Uniform(5, 12),
            init: { "velocity": "parent.velocity + direction * uniform(1.0, 3.0)", "lifetime": Uniform(0.05, 0.2), "kind": 1.0 }),
        "crackle": SubEmitter(on: Death, when: "kind > 0.5 && kind < 1.5 && rand() < 0.5", count: 3,
            init: { "velocity": "direction", "lifetime": 1.0, "kind": 2.0 }),
        "trail": SubEmitter(on: Continuous(20.0), when: "kind > 0.5 && kind < 1.5",
            init: { "lifetime": 1.0, "kind": 3.0 }),
        "gravity": Gravity((0.0, -9.8, 0.0)),"#;
    let text = effect(8192, 200, nodes, r#""gravity", "#);
    let runs: Vec<_> = (0..3).map(|_| particle_set(&text, 24)).collect();
    assert!(runs[0].len() > 1000, "{} particles", runs[0].len());
    assert_eq!(runs[0], runs[1]);
    assert_eq!(runs[0], runs[2]);
    let other = common::replace_once(&text, "seed: 7", "seed: 8");
    assert_ne!(
        particle_set(&other, 24),
        runs[0],
        "another seed, other particles"
    );
}

/// Rockets (CPU heap, one attribute) that die at a known step; stars of
/// another system, with attributes of their own, burst from them; sparks
/// of a third crackle from the stars.
const SHELLS: &str = r#"Effect(
    name: "shells",
    seed: 3,
    params: { "spread": F32(2.0) },
    systems: {
        "rockets": System(
            capacity: 64,
            attributes: { "hue": F32 },
            nodes: {
                "launch": Spawn(
                    bursts: [Burst(at: 0.0, count: 10)],
                    shape: Box(center: (0.0, 0.0, 0.0), half: (3.0, 0.0, 3.0)),
                    init: { "velocity": "vec3(0.0, uniform(5.0, 6.0), 0.0)", "lifetime": 0.09, "hue": "rand()" },
                ),
                "expire": Kill(Age),
            },
            update: ["expire"],
        ),
        "stars": System(
            capacity: 4096,
            allocator: GpuFreeList,
            attributes: { "tint": Vec2, "from": F32 },
            nodes: {
                "burst": SubEmitter(parent: "rockets", on: Death, count: 12, init: {
                    "velocity": "parent.velocity + direction * params.spread",
                    "tint": "vec2(parent.hue, 1.0 - parent.hue)",
                    "from": "parent.age",
                    "lifetime": 0.09,
                }),
                "fade": Kill(Age),
            },
            update: ["fade"],
        ),
        "sparks": System(
            capacity: 4096,
            allocator: GpuFreeList,
            nodes: {
                "pop": SubEmitter(parent: "stars", on: Death, when: "tint.x < 0.5", count: 2, init: { "lifetime": 100.0 }),
                "mover": Spawn(rate: 0.0, shape: Point((0.0, 0.0, 0.0))),
            },
        ),
    },
)"#;

#[test]
fn systems_give_birth_to_each_other_with_their_own_attributes() {
    let compiled = compile(SHELLS);
    assert_eq!(compiled.systems.len(), 3);
    let mut s = sim(&compiled);
    common::steps(&mut s, DEATH_STEP as u32, DT);
    let rockets = particles_of(&mut s, "rockets");
    assert_eq!(rockets.len(), 10);
    common::step(&mut s, DT);
    let stars = particles_of(&mut s, "stars");
    assert_eq!(stars.len(), 120, "12 stars from each of 10 rockets");
    let hue = rockets.column("hue").unwrap();
    let (tx, ty, from) = (
        stars.column("tint.x").unwrap(),
        stars.column("tint.y").unwrap(),
        stars.column("from").unwrap(),
    );
    for i in 0..stars.len() {
        let row = stars.row(i);
        let parent = (0..rockets.len())
            .find(|&j| rockets.row(j)[hue] == row[tx])
            .unwrap_or_else(|| panic!("star {i}'s tint {} is no rocket's hue", row[tx]));
        assert_eq!(row[ty], 1.0 - rockets.row(parent)[hue]);
        // The rocket aged once more in the step it died.
        assert!((row[from] - (rockets.age(parent) + DT)).abs() < 1e-6);
        let (pv, cv) = (rockets.velocity(parent), stars.velocity(i));
        let d: f32 = (0..3).map(|k| (cv[k] - pv[k]).powi(2)).sum::<f32>().sqrt();
        assert!((d - 2.0).abs() < 1e-4, "spread by params.spread: {d}");
    }
    // The stars die 6 steps later; those of hues under 0.5 pop twice.
    common::steps(&mut s, 6, DT);
    let low = (0..rockets.len())
        .filter(|&j| rockets.row(j)[hue] < 0.5)
        .count() as u32;
    assert!(
        low > 0 && low < 10,
        "both kinds of star at seed 3: {low} low hues"
    );
    s.finish().expect("finish");
    let rockets_stats = s.system("rockets").expect("rockets").stats();
    assert_eq!(rockets_stats.len(), 12, "each system's stats, one per step");
    let sparks = s.system("sparks").expect("sparks").stats();
    let born: u32 = sparks.iter().map(|x| x.spawned).sum();
    assert_eq!(born, low * 12 * 2, "{sparks:?}");
}

#[test]
fn parameters_and_transforms_reach_the_system_that_has_them() {
    // The rockets as born where the file puts them, and with their
    // emitter moved 10 along x: the same rockets, 10 further along.
    let born = |moved: bool| {
        let mut s = sim(&compile(SHELLS));
        if moved {
            s.set_emitter_transform(
                "launch",
                glam::Mat4::from_translation(glam::Vec3::new(10.0, 0.0, 0.0)),
            )
            .expect("the rockets' emitter, by name");
        }
        common::step(&mut s, DT);
        let r = particles_of(&mut s, "rockets");
        let mut xs: Vec<f32> = (0..r.len()).map(|i| r.position(i)[0]).collect();
        xs.sort_by(f32::total_cmp);
        xs
    };
    let (here, there) = (born(false), born(true));
    assert_eq!(here.len(), 10);
    for (a, b) in here.iter().zip(&there) {
        assert!((b - a - 10.0).abs() < 1e-4, "moved by 10: {a} -> {b}");
    }
    let mut s = sim(&compile(SHELLS));
    s.set_param("spread", &[4.0])
        .expect("every system has the effect's parameters");
    let e = s
        .set_param("spread", &[f32::NAN])
        .expect_err("checked once for the effect");
    assert!(e.to_string().contains("spread"), "{e}");
    // An emitter of the third system is found by name too; one no system
    // has is an error naming what each has.
    s.set_emitter_transform("mover", glam::Mat4::IDENTITY)
        .expect("an emitter of the third system, by name");
    let e = s
        .set_emitter_transform("nowhere", glam::Mat4::IDENTITY)
        .expect_err("no system has it");
    let text = e.to_string();
    for name in ["nowhere", "launch", "mover"] {
        assert!(text.contains(name), "{name} in: {text}");
    }
    common::steps(&mut s, DEATH_STEP as u32 + 1, DT);
    let rockets = particles_of(&mut s, "rockets");
    assert_eq!(rockets.len(), 0, "the rockets have died");
    let stars = particles_of(&mut s, "stars");
    let speeds: Vec<f32> = (0..stars.len())
        .map(|i| {
            let v = stars.velocity(i);
            (v[0] * v[0] + v[2] * v[2]).sqrt()
        })
        .collect();
    assert!(
        speeds.iter().any(|&v| v > 2.5),
        "spread 4 reached the stars: {speeds:?}"
    );
}

/// Parents born faster than their free list has slots (emitter births
/// overflow), whose deaths ask for more children than the child system
/// has free (event births overflow).
const OVERFLOW: &str = r#"Effect(
    name: "overflow",
    seed: 11,
    systems: {
        "parents": System(
            capacity: 512,
            allocator: GpuFreeList,
            nodes: {
                "emit": Spawn(
                    bursts: [Burst(at: 0.0, count: 3000, every: 0.05)],
                    shape: Sphere(center: (0.0, 1.0, 0.0), radius: 1.0),
                    init: { "velocity": "direction * uniform(0.5, 2.0)", "lifetime": Uniform(0.03, 0.12) },
                ),
                "expire": Kill(Age),
            },
            update: ["expire"],
        ),
        "children": System(
            capacity: 300,
            allocator: GpuFreeList,
            nodes: {
                "pop": SubEmitter(parent: "parents", on: Death, count: Uniform(1, 6),
                    init: { "velocity": "parent.velocity + direction * uniform(0.1, 1.0)", "lifetime": Uniform(0.05, 0.3) }),
                "fade": Kill(Age),
            },
            update: ["fade"],
        ),
    },
)"#;

/// Each system's live particles after `steps`, as sorted rows of bits, and
/// whether its births overflowed.
fn system_sets(text: &str, steps: u32) -> Vec<(String, Vec<Vec<u32>>, u64)> {
    let mut s = sim(&compile(text));
    common::steps(&mut s, steps, DT);
    s.finish().expect("finish");
    let names: Vec<String> = s.systems().iter().map(|x| x.name().to_string()).collect();
    names
        .into_iter()
        .map(|name| {
            let dropped = s
                .system(&name)
                .expect("system")
                .stats()
                .iter()
                .map(|x| x.dropped)
                .sum();
            let p = particles_of(&mut s, &name);
            let mut rows: Vec<Vec<u32>> = (0..p.len())
                .map(|i| p.row(i).iter().map(|v| v.to_bits()).collect())
                .collect();
            rows.sort();
            (name, rows, dropped)
        })
        .collect()
}

#[test]
fn births_past_the_free_slots_are_the_same_in_every_run() {
    let runs: Vec<_> = (0..5).map(|_| system_sets(OVERFLOW, 30)).collect();
    for (name, rows, dropped) in &runs[0] {
        // The case the test is for: both overflow, and both have particles.
        assert!(*dropped > 1000, "{name}: {dropped} births dropped");
        assert!(rows.len() > 100, "{name}: {} live", rows.len());
    }
    for (k, run) in runs.iter().enumerate().skip(1) {
        for ((name, a, _), (_, b, _)) in runs[0].iter().zip(run) {
            assert!(
                a == b,
                "run {k}: another set of {name} ({} vs {} live)",
                a.len(),
                b.len()
            );
        }
    }
    let other = system_sets(&common::replace_once(OVERFLOW, "seed: 11", "seed: 12"), 30);
    for ((name, a, _), (_, b, _)) in runs[0].iter().zip(&other) {
        assert_ne!(a, b, "another seed, other {name}");
    }
}

#[test]
fn the_effect_wide_counts_are_the_sums_of_the_systems() {
    // `live()` and `totals()` (the window's title, the page and `--stats`'
    // `all` rows) over the three systems of tests/effects/three_systems.ron.
    let text = std::fs::read_to_string("tests/effects/three_systems.ron").expect("three systems");
    let mut s = sim(&compile(&text));
    let dt = s.compiled().time_step;
    for _ in 0..60 {
        s.step(dt).expect("step");
    }
    s.finish().expect("finish");
    let names: Vec<String> = s.systems().iter().map(|x| x.name().to_string()).collect();
    assert_eq!(names, ["rain", "splash", "mist"]);
    let lens: Vec<u64> = names
        .iter()
        .map(|n| particles_of(&mut s, n).len() as u64)
        .collect();
    assert!(lens.iter().all(|&n| n > 0), "{lens:?}");
    assert_eq!(s.live(), lens.iter().sum::<u64>(), "live() of {lens:?}");
    let totals = s.totals();
    assert_eq!(totals.len(), 60);
    for (i, t) in totals.iter().enumerate() {
        let per: Vec<StepStats> = s.systems().iter().map(|x| x.stats()[i]).collect();
        assert_eq!(t.live, per.iter().map(|p| p.live).sum::<u32>(), "step {i}");
        assert_eq!(
            t.spawned,
            per.iter().map(|p| p.spawned).sum::<u32>(),
            "step {i}"
        );
        assert_eq!(t.died, per.iter().map(|p| p.died).sum::<u32>(), "step {i}");
        assert_eq!(
            t.events,
            per.iter().map(|p| p.events).sum::<u32>(),
            "step {i}"
        );
    }
    assert_eq!(totals[59].live as u64, s.live());
}
