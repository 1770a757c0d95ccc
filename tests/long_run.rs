//! The long run, shortened for the suite: 5,000 steps of
//! `pipelines/fountain.ron` at 2^14 particles (its rate lowered from
//! 12,000 to 3,000 per second so that nothing is dropped) with the CPU
//! heap and with the GPU free list: no NaN or infinity, no leaked slot,
//! a bounded live count, and the same particles from the two allocators
//! (the properties are in `examples/long_run/check.rs`). The full run
//! (100,000 steps at 2^16) is `cargo run --example long_run`.

mod common;

#[path = "../examples/long_run/check.rs"]
mod check;

use snowdrift::Overrides;
use snowdrift::effect::Allocator;
use snowdrift::runtime::alloc::CpuHeap;

const STEPS: u32 = 5000;
const CAPACITY: u32 = 1 << 14;
const RATE: f32 = 3000.0;
/// fountain.ron's lifetime is `Uniform(3.0, 4.0)`.
const MAX_LIFETIME: f32 = 4.0;

#[test]
fn fountain_runs_long_with_both_allocators_and_they_agree() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/pipelines/fountain.ron"
    ))
    .expect("fountain.ron");
    let set = vec![("rate".to_string(), vec![RATE])];
    let mut runs = Vec::new();
    for allocator in [Allocator::CpuHeap, Allocator::GpuFreeList] {
        let compiled = common::compile_with(
            &text,
            &Overrides {
                allocator: Some(allocator),
                capacity: Some(CAPACITY),
                ..Default::default()
            },
        );
        let mut sim = common::sim(&compiled);
        sim.set_param("rate", &[RATE]).expect("rate parameter");
        let bound = check::live_bound(&compiled, &set, MAX_LIFETIME).expect("bound");
        // rate * 4 s + one step's births (50.000004, rounded up) + 1: far
        // below the capacity, so nothing drops.
        assert_eq!(bound, 12000 + 51 + 1);
        let r = check::run(&mut sim, STEPS, compiled.time_step, 1000, bound, |_, _| {})
            .unwrap_or_else(|e| panic!("{allocator:?}: {e}"));
        assert_eq!(r.checkpoints, 5);
        assert_eq!(r.dropped, 0, "{allocator:?}");
        // Every step spawns rate * dt = 50 (the clock carries fractions).
        assert!(
            r.spawned.abs_diff(STEPS as u64 * 50) <= 1,
            "{allocator:?}: {r:?}"
        );
        // In the steady state rate * mean lifetime (3.5 s) are alive.
        let steady = (RATE * 3.5) as i64;
        assert!(
            (r.final_live as i64 - steady).abs() < steady / 20,
            "{allocator:?}: {} live, expected about {steady}",
            r.final_live
        );
        println!(
            "{allocator:?}: max live {}, final {}, free {}, spawned {}, died {}, {:.1} s",
            r.max_live, r.final_live, r.free, r.spawned, r.died, r.seconds
        );
        runs.push(r);
    }
    let c = check::compare(&runs[0].particles, &runs[1].particles, 1e-5)
        .unwrap_or_else(|e| panic!("the allocators disagree: {e}"));
    println!("{c:?}");
    assert!(c.rows.0 > 10_000);
}

/// The checks can fail: a leaked slot, a NaN and a different particle are
/// caught.
#[test]
fn the_long_run_checks_catch_what_they_should() {
    use snowdrift::runtime::Particles;
    let p = |rows: &[[f32; 8]]| Particles {
        columns: ["px", "py", "pz", "vx", "vy", "vz", "age", "lifetime"]
            .map(String::from)
            .to_vec(),
        slots: (0..rows.len() as u32).collect(),
        values: rows.iter().flatten().copied().collect(),
    };
    let a = p(&[[1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 0.5, 1.0], [0.0; 8]]);
    let b = p(&[[0.0; 8], [1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 0.5, 1.0]]);
    let c = check::compare(&a, &b, 1e-5).expect("the same rows in another order");
    assert_eq!((c.rows, c.identical), ((2, 2), 2));
    let moved = p(&[[1.0, 2.0, 3.1, 0.0, 0.0, 0.0, 0.5, 1.0], [0.0; 8]]);
    assert!(check::compare(&a, &moved, 1e-5).is_err());
    let fewer = p(&[[0.0; 8]]);
    assert!(check::compare(&a, &fewer, 1e-5).is_err());

    // A checkpoint of 2 live particles in a capacity of 4.
    let run = |particles: Particles, free: u32, spawned: u64, max_live: u32| check::Run {
        allocator: "GpuFreeList".into(),
        steps: 1,
        capacity: 4,
        seconds: 0.0,
        max_live,
        final_live: particles.len(),
        spawned,
        died: spawned - 2,
        dropped: 0,
        free,
        checkpoints: 1,
        particles,
    };
    assert_eq!(check::check(None, &run(a.clone(), 2, 5, 2), 3), Ok(()));
    // A leaked slot: 2 live + 1 free in a capacity of 4.
    assert!(check::check(None, &run(a.clone(), 1, 5, 2), 3).is_err());
    // Over the live bound.
    assert!(check::check(None, &run(a.clone(), 2, 5, 4), 3).is_err());
    // A NaN.
    let nan = p(&[[1.0, f32::NAN, 3.0, 0.0, 0.0, 0.0, 0.5, 1.0], [0.0; 8]]);
    assert!(check::check(None, &run(nan, 2, 5, 2), 3).is_err());
    // The heap holds other slots than the GPU: slots 0 and 1 are live on
    // the GPU, only slot 0 in a heap that has handed out one slot.
    let mut heap = CpuHeap::new(4);
    heap.allocate(0).expect("a free slot");
    assert!(check::check(Some(&heap), &run(a.clone(), 2, 5, 2), 3).is_err());
    heap.allocate(0).expect("a free slot");
    assert_eq!(check::check(Some(&heap), &run(a, 2, 5, 2), 3), Ok(()));
}
