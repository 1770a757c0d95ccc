//! The two allocators under churn: the CPU heap keeps live slots packed and
//! agrees with the GPU about which slots are live; the GPU free list
//! conserves slots over thousands of frames; births past capacity are
//! dropped and counted; and both allocators simulate the same particles.

mod common;

use common::*;
use snowdrift::Overrides;
use snowdrift::effect::Allocator;
use snowdrift::runtime::Particles;

fn with(text: &str, allocator: Allocator, capacity: Option<u32>) -> snowdrift::Compiled {
    compile_with(
        text,
        &Overrides {
            allocator: Some(allocator),
            capacity,
            ..Default::default()
        },
    )
}

/// The births `churn_effect` asks for in `n` steps of `dt`: the rate as the
/// birth clock counts it (whole particles, the fraction carried), plus 400
/// every 3 s from 0.5 s.
fn requested(rate: f64, n: u32, dt: f32) -> u64 {
    let mut carry = 0.0f64;
    let mut total = 0;
    for _ in 0..n {
        carry += rate * dt as f64;
        let whole = carry.floor();
        carry -= whole;
        total += whole as u64;
    }
    let end = n as f64 * dt as f64;
    let bursts = (0..).take_while(|i| 0.5 + 3.0 * *i as f64 <= end).count() as u64;
    total + 400 * bursts
}

/// Constant lifetime: particles die in birth order, so the heap reuses the
/// slots of the oldest and the range stays within one step of births of
/// the most particles ever alive at once.
#[test]
fn cpu_heap_keeps_live_slots_packed() {
    let text = r#"Effect(
    name: "packed",
    capacity: 4096,
    seed: 4,
    nodes: {
        "e": Spawn(
            rate: 3000.0,
            shape: Sphere(center: (0.0, 0.0, 0.0), radius: 1.0),
            init: { "velocity": "direction", "lifetime": 0.5 },
        ),
        "g": Gravity((0.0, -1.0, 0.0)),
        "expire": Kill(Age),
    },
    update: ["g", "expire"],
)"#;
    // Stateless as written (gravity and Kill(Age) only); a kill the GPU
    // decides makes it stateful, with a dead list to read back.
    for gpu_deaths in [false, true] {
        let text = if gpu_deaths {
            let text = replace_once(
                text,
                "\"expire\": Kill(Age),",
                "\"expire\": Kill(Age), \"far\": Kill(Outside(Sphere(center: (0.0, 0.0, 0.0), radius: 50.0))),",
            );
            replace_once(&text, "[\"g\", \"expire\"]", "[\"g\", \"expire\", \"far\"]")
        } else {
            text.to_string()
        };
        let compiled = with(&text, Allocator::CpuHeap, None);
        assert_eq!(common::one(&compiled).desc.is_stateless(), !gpu_deaths);
        let mut s = sim(&compiled);
        let dt = 1.0f32 / 60.0;
        let per_step = (3000.0 * dt as f64).ceil() as u32;
        let mut peak = 0;
        for k in 0..300 {
            step(&mut s, dt);
            let h = common::one_running(&s).heap().expect("CPU heap");
            peak = peak.max(h.live());
            assert!(
                h.range() <= peak + per_step,
                "step {k}: range {} > peak live {peak} + {per_step}",
                h.range()
            );
            if k % 50 == 49 {
                let p = particles(&mut s);
                let h = common::one_running(&s).heap().unwrap();
                assert_eq!(p.len() as u32, h.live());
                // Every particle is inside the range the passes cover.
                assert!(p.slots.iter().all(|&slot| slot < h.range()));
            }
        }
        // rate * lifetime alive, give or take a step.
        assert!(
            peak.abs_diff(1500) <= per_step,
            "peak live {peak}, rate * lifetime = 1500"
        );
    }
}

/// Random deaths (a random kill every step, the CPU hearing of them two
/// steps late) plus random lifetimes, and more births than fit: thousands
/// of frames, after which the heap and the GPU still agree slot by slot.
#[test]
fn cpu_heap_agrees_with_the_gpu_under_churn() {
    let text = churn_effect(4000.0);
    let mut s = sim(&with(&text, Allocator::CpuHeap, Some(512)));
    let dt = 1.0f32 / 60.0;
    let n = 2400;
    for k in 0..n {
        step(&mut s, dt);
        if k % 200 == 199 {
            let p = particles(&mut s);
            let h = common::one_running(&s).heap().unwrap();
            let gpu: Vec<u32> = p.slots.clone();
            let cpu: Vec<u32> = (0..512).filter(|&slot| h.is_live(slot)).collect();
            assert_eq!(gpu, cpu, "step {k}: live slots differ between GPU and heap");
            let st = stats(&mut s);
            assert_eq!(st.last().unwrap().live as usize, p.len());
            check_sane(&p, k);
        }
    }
    let st = stats(&mut s);
    check_accounting(&st, requested(4000.0, n, dt), particles(&mut s).len());
}

/// A small capacity, births faster than deaths (so births are dropped),
/// random lifetimes and a random kill.
fn churn_effect(rate: f64) -> String {
    format!(
        r#"Effect(
    name: "churn",
    capacity: 512,
    seed: 17,
    nodes: {{
        "e": Spawn(
            rate: {rate:?},
            bursts: [Burst(at: 0.5, count: 400, every: 3.0)],
            shape: Box(center: (0.0, 1.0, 0.0), half: (1.0, 1.0, 1.0)),
            init: {{ "velocity": "direction * uniform(0.0, 2.0)", "lifetime": Uniform(0.05, 0.4) }},
        ),
        "g": Gravity((0.0, -2.0, 0.0)),
        "random": Kill(When("rand() < 0.03")),
        "expire": Kill(Age),
    }},
    update: ["g", "random", "expire"],
)"#
    )
}

/// Nothing was corrupted: every particle has a lifetime from its
/// distribution, is no older than it, and is where it can have got to
/// (born in the box, at most 2 m/s for 0.4 s, then falling at most
/// g t^2 / 2 = 0.16 m).
fn check_sane(p: &Particles, step: u32) {
    for i in 0..p.len() {
        let (age, life) = (p.age(i), p.lifetime(i));
        assert!(
            (0.05 - 1e-6..=0.4 + 1e-6).contains(&life) && age > 0.0 && age <= life,
            "step {step}: slot {} has age {age}, lifetime {life}",
            p.slots[i]
        );
        let x = p.position(i);
        assert!(
            x.iter().all(|c| c.is_finite())
                && (x[0].abs() <= 1.81 && x[2].abs() <= 1.81)
                && (-0.97..=2.81).contains(&x[1]),
            "step {step}: slot {} at {x:?}",
            p.slots[i]
        );
    }
}

/// Over the whole run: births requested = spawned + dropped, and
/// spawned - died = live now.
fn check_accounting(st: &[snowdrift::runtime::StepStats], requested: u64, live: usize) {
    let sum =
        |f: fn(&snowdrift::runtime::StepStats) -> u32| st.iter().map(|x| f(x) as u64).sum::<u64>();
    let (spawned, dropped, died) = (
        sum(|x| x.spawned),
        sum(|x| x.dropped as u32),
        sum(|x| x.died),
    );
    assert!(dropped > 0, "the test should overflow the capacity");
    assert_eq!(spawned + dropped, requested, "requested births");
    assert_eq!(
        spawned - died,
        live as u64,
        "spawned {spawned} - died {died} vs live {live}"
    );
}

/// The GPU free list over thousands of frames of churn: at checkpoints the
/// live count (capacity minus the free-list count) equals the particles
/// read back, so live + free = capacity and no slot leaked or was handed
/// out twice.
#[test]
fn gpu_free_list_conserves_slots_under_churn() {
    let text = churn_effect(4000.0);
    for passes in [
        snowdrift::effect::PassLayout::Fused,
        snowdrift::effect::PassLayout::Split,
    ] {
        let compiled = compile_with(
            &text,
            &Overrides {
                allocator: Some(Allocator::GpuFreeList),
                passes: Some(passes),
                ..Default::default()
            },
        );
        let mut s = sim(&compiled);
        let dt = 1.0f32 / 60.0;
        let n = if passes == snowdrift::effect::PassLayout::Fused {
            3000
        } else {
            1200
        };
        let mut full_steps = 0;
        for k in 0..n {
            step(&mut s, dt);
            if k % 150 == 149 {
                let p = particles(&mut s);
                let st = stats(&mut s);
                let last = st.last().unwrap();
                assert_eq!(
                    last.live as usize,
                    p.len(),
                    "{passes:?} step {k}: free list says {} live, {} read back",
                    last.live,
                    p.len()
                );
                assert!(last.live <= 512);
                check_sane(&p, k);
                full_steps += st.iter().filter(|x| x.dropped > 0).count();
            }
        }
        assert!(full_steps > 0);
        let live = particles(&mut s).len();
        check_accounting(&stats(&mut s), requested(4000.0, n, dt), live);
    }
}

/// A burst larger than the capacity: the excess is dropped and counted,
/// the particles that fit are intact, and births go on once slots free.
#[test]
fn births_past_capacity_are_dropped_and_counted() {
    let text = r#"Effect(
    name: "overflow",
    capacity: 200,
    seed: 2,
    nodes: {
        "e": Spawn(
            bursts: [Burst(at: 0.0, count: 300), Burst(at: 0.5, count: 150)],
            shape: Point((1.0, 2.0, 3.0)),
            init: { "velocity": (0.0, 0.0, 0.0), "lifetime": Uniform(0.2, 0.3) },
        ),
        "expire": Kill(Age),
    },
    update: ["expire"],
)"#;
    // A stateful variant too, so the GPU free list is not the only one
    // with update passes.
    let stateful = replace_once(
        text,
        "\"expire\": Kill(Age),",
        "\"expire\": Kill(Age), \"far\": Kill(Outside(Sphere(center: (0.0, 0.0, 0.0), radius: 50.0))),",
    );
    let stateful = replace_once(&stateful, "[\"expire\"]", "[\"expire\", \"far\"]");
    for text in [text.to_string(), stateful] {
        for allocator in [Allocator::CpuHeap, Allocator::GpuFreeList] {
            let mut s = sim(&with(&text, allocator, None));
            let dt = 0.01f32;
            step(&mut s, dt);
            let p = particles(&mut s);
            let st = stats(&mut s)[0];
            assert_eq!(
                (st.spawned, st.dropped, st.live),
                (200, 100, 200),
                "{allocator:?}"
            );
            assert_eq!(p.len(), 200);
            let mut slots = p.slots.clone();
            slots.dedup();
            assert_eq!(slots, (0..200).collect::<Vec<u32>>());
            for i in 0..p.len() {
                assert_eq!(p.position(i), [1.0, 2.0, 3.0], "{allocator:?}");
                assert!((0.2..=0.3).contains(&p.lifetime(i)));
            }
            // All dead by 0.31 s; the second burst fits at 0.5 s.
            steps(&mut s, 59, dt);
            let p = particles(&mut s);
            assert_eq!(p.len(), 150, "{allocator:?}");
            let st = stats(&mut s);
            let total =
                |f: fn(&snowdrift::runtime::StepStats) -> u32| st.iter().map(f).sum::<u32>();
            assert_eq!(
                (
                    total(|x| x.spawned),
                    total(|x| x.dropped as u32),
                    total(|x| x.died)
                ),
                (350, 100, 200),
                "{allocator:?}"
            );
            assert_eq!(st.last().unwrap().live, 150);
        }
    }
}

// ----- the two allocators agree ---------------------------------------------------

/// With nothing dropped, the CPU heap and the GPU free list simulate the
/// same particles: the same multiset of rows (slots aside), since every
/// random number is keyed by birth step and index, not by slot.
#[test]
fn cpu_heap_and_gpu_free_list_simulate_the_same_particles() {
    let text = r#"Effect(
    name: "same",
    capacity: 4096,
    seed: 8,
    attributes: { "spark": F32 },
    nodes: {
        "jet": Spawn(
            rate: 900.0,
            shape: Cone(apex: (0.0, 0.0, 0.0), axis: (0.0, 1.0, 0.0), angle: 30.0),
            init: { "velocity": "direction * uniform(2.0, 4.0)", "lifetime": Uniform(0.3, 1.0), "spark": "rand()" },
        ),
        "pop": Spawn(
            bursts: [Burst(at: 0.3, count: 200, every: 0.5)],
            shape: Sphere(center: (0.0, 1.0, 0.0), radius: 0.2),
            init: { "velocity": "direction", "lifetime": Uniform(0.2, 0.5), "spark": 1.0 },
        ),
        "gravity": Gravity((0.0, -9.81, 0.0)),
        "air": Drag(0.3),
        "ground": Collide(shape: Plane(normal: (0.0, 1.0, 0.0), offset: 0.0), restitution: 0.4),
        "fizzle": Kill(When("spark < 0.3 && rand() < 0.1")),
        "expire": Kill(Age),
    },
    update: ["gravity", "air", "ground", "fizzle", "expire"],
)"#;
    let rows = |allocator| {
        let mut s = sim(&with(text, allocator, None));
        steps(&mut s, 100, 1.0 / 60.0);
        let st = stats(&mut s);
        assert!(st.iter().all(|x| x.dropped == 0));
        let csv = particles(&mut s).to_csv();
        let mut rows: Vec<String> = csv
            .lines()
            .skip(1)
            .map(|l| l.split_once(',').expect("slot column").1.to_string())
            .collect();
        rows.sort();
        (rows, st)
    };
    let (heap, heap_stats) = rows(Allocator::CpuHeap);
    let (free, free_stats) = rows(Allocator::GpuFreeList);
    assert!(heap.len() > 300, "too few particles: {}", heap.len());
    let per_step = |st: &[snowdrift::runtime::StepStats]| {
        st.iter()
            .map(|x| (x.spawned, x.died, x.live))
            .collect::<Vec<_>>()
    };
    assert_eq!(
        per_step(&heap_stats),
        per_step(&free_stats),
        "per-step stats"
    );
    if heap != free {
        let only_heap: Vec<_> = heap.iter().filter(|r| !free.contains(r)).take(5).collect();
        let only_free: Vec<_> = free.iter().filter(|r| !heap.contains(r)).take(5).collect();
        panic!(
            "{} rows with the CPU heap, {} with the GPU free list; e.g. only heap: {only_heap:#?}, only free list: {only_free:#?}",
            heap.len(),
            free.len()
        );
    }
}

/// Every particle dies in one step by a rule the GPU decides, with the
/// CPU heap: the dead list has room for all of them, so each frees its
/// slot in that step (none waits for a later one, which thread order would
/// choose), the heap and the GPU agree, and two runs give the same counts.
#[test]
fn cpu_heap_mass_death_frees_every_slot_in_its_step() {
    let text = r#"Effect(
    name: "mass death",
    capacity: 65536,
    seed: 6,
    nodes: {
        "e": Spawn(
            bursts: [Burst(at: 0.0, count: 60000)],
            shape: Box(center: (0.0, 0.0, 0.0), half: (1.0, 1.0, 1.0)),
            init: { "velocity": "direction", "lifetime": 100.0 },
        ),
        "doom": Kill(When("age > 0.04")),
    },
    update: ["doom"],
)"#;
    let compiled = with(text, Allocator::CpuHeap, None);
    assert!(common::one(&compiled).desc.deaths.gpu_decided);
    let run = || {
        let mut s = sim(&compiled);
        let dt = 1.0f32 / 60.0;
        steps(&mut s, 2, dt);
        assert_eq!(particles(&mut s).len(), 60000);
        // The third step takes everyone past 0.04 s.
        step(&mut s, dt);
        assert!(particles(&mut s).is_empty(), "deaths waited a step");
        steps(&mut s, 3, dt);
        let st = stats(&mut s);
        let h = common::one_running(&s).heap().unwrap();
        assert_eq!((h.live(), h.range(), h.free_slots()), (0, 0, 65536));
        st.iter()
            .map(|x| (x.spawned, x.died, x.live))
            .collect::<Vec<_>>()
    };
    let first = run();
    let died: Vec<u32> = first.iter().map(|x| x.1).collect();
    assert_eq!(died.iter().sum::<u32>(), 60000);
    assert_eq!(
        died.iter().filter(|&&d| d > 0).count(),
        1,
        "every death in one step: {died:?}"
    );
    assert_eq!(run(), first, "another run, other counts");
}
