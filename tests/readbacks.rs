//! The core's readbacks never wait: every one has a `request_*` form whose
//! `Readback` is polled with `try_take`, none of them adds to the device's
//! count of waits (`Gpu::waits`), and a per-frame caller of
//! `request_particles` (a UI showing counts) gets no validation error from
//! re-mapping a buffer whose mapping is still pending. The values equal the
//! blocking forms'.

mod common;

use snowdrift::runtime::{Backend, Gpu, Simulation};

const SORTED: &str = r#"Effect(
    name: "sorted",
    capacity: 256,
    seed: 3,
    nodes: {
        "emit": Spawn(
            rate: 2000.0,
            shape: Box(center: (0.0, 0.0, 0.0), half: (1.0, 1.0, 1.0)),
            init: { "velocity": (0.0, 0.5, 0.0), "lifetime": 4.0 },
        ),
    },
    update: [],
    sort: Full,
    render: Sprites(size: 0.02, color: (1.0, 1.0, 1.0, 0.5), blend: Alpha),
)"#;

/// Polls `f` until it gives a value, stepping nothing; fails after a while.
fn poll<T>(sim: &Simulation, mut f: impl FnMut() -> Option<T>) -> T {
    for _ in 0..1_000_000 {
        if let Some(v) = f() {
            return v;
        }
        std::thread::yield_now();
    }
    panic!("a readback of step {} never arrived", sim.steps());
}

#[test]
fn requesting_particles_every_frame_is_safe() {
    let compiled = common::compile(SORTED);
    let mut sim = common::sim(&compiled);
    let gpu = common::gpu();
    let (mut frames, mut asked, mut arrived) = (0, 0, 0);
    while frames < 30 {
        // A frame: step if the readback it decides with is in, then ask
        // for the particles as a per-frame UI would, and take what came.
        if sim.try_step(1.0 / 60.0).expect("try_step") {
            frames += 1;
        }
        if common::only(&mut sim)
            .request_particles()
            .expect("request_particles")
        {
            asked += 1;
        }
        if let Some(p) = common::only(&mut sim)
            .try_particles()
            .expect("try_particles")
        {
            arrived += 1;
            assert!(p.len() <= 256);
        }
        gpu.check()
            .expect("no GPU error from the per-frame requests");
    }
    assert!(
        asked >= 1 && arrived >= 1,
        "asked {asked}, arrived {arrived}"
    );
    // A request while one is pending does nothing: asked counts only the
    // requests that started a readback, never more than frames polled.
    assert!(asked <= arrived + 1, "asked {asked}, arrived {arrived}");
}

/// The fountain at `n` births a second, on the GPU free list.
fn heavy_fountain(gpu: &Gpu, n: u32) -> Simulation {
    let text = std::fs::read_to_string("pipelines/fountain.ron").expect("fountain");
    let overrides = snowdrift::Overrides {
        capacity: Some(n),
        allocator: Some(snowdrift::effect::Allocator::GpuFreeList),
        ..Default::default()
    };
    let mut sim =
        Simulation::new(gpu, &common::compile_with(&text, &overrides)).expect("Simulation::new");
    sim.set_param("rate", &[n as f32]).expect("rate");
    sim
}

#[test]
fn the_non_blocking_forms_never_wait() {
    // Every wait of the runtime is counted (`Gpu::waits`). Stepping two
    // effects, asking for particles and sortedness and taking them as they
    // come, all with the non-blocking forms while the GPU has work in
    // flight, must add none. A device of its own: the other tests of this
    // file wait on the shared one.
    let gpu = Gpu::headless(Backend::Vulkan).expect("a Vulkan adapter (lavapipe)");
    let dt = 1.0 / 60.0;
    let mut big = heavy_fountain(&gpu, 1 << 18);
    let mut small = Simulation::new(&gpu, &common::compile(SORTED)).expect("Simulation::new");
    let before = gpu.waits();
    let (mut asked, mut taken) = (0, 0);
    let mut sorted = None;
    while small.steps() < 12 || taken < 3 {
        big.try_step(dt).expect("big: try_step");
        small.try_step(dt).expect("small: try_step");
        let s = common::only(&mut small);
        if s.request_particles().expect("request_particles") {
            asked += 1;
        }
        if let Some(p) = s.try_particles().expect("try_particles") {
            assert!(!p.is_empty() || small.steps() < 2);
            taken += 1;
        }
        let s = common::only(&mut small);
        let pending = sorted.get_or_insert_with(|| s.request_sortedness().expect("sorted"));
        if let Some(v) = pending.try_take(&gpu).expect("try_take") {
            assert!((0.0..=1.0).contains(&v), "sortedness {v}");
            sorted = None;
        }
        assert!(
            small.steps() < 100_000,
            "the small effect never took 12 steps"
        );
    }
    assert!(
        big.steps() > 0 && asked >= taken,
        "asked {asked}, taken {taken}"
    );
    assert_eq!(
        gpu.waits(),
        before,
        "a non-blocking form waited for the GPU"
    );
    // The counter sees a blocking form wait: it could have failed above.
    small.finish().expect("finish");
    assert!(gpu.waits() > before, "finish waited and was not counted");
}

#[test]
fn request_forms_give_what_the_blocking_forms_give() {
    let compiled = common::compile(SORTED);
    let mut sim = common::sim(&compiled);
    let gpu = common::gpu();
    common::steps(&mut sim, 20, 1.0 / 60.0);
    common::stats(&mut sim);

    let mut s = common::only(&mut sim)
        .request_sortedness()
        .expect("a sorted effect");
    let sortedness = poll(&sim, || s.try_take(gpu).expect("sortedness"));
    assert_eq!(
        Some(sortedness),
        common::only(&mut sim).sortedness().expect("sortedness")
    );
    assert_eq!(sortedness, 1.0, "a full sort is sorted");

    let mut st = common::one_running(&sim)
        .request_sort_state()
        .expect("a sorted effect");
    let (keys, order) = poll(&sim, || st.try_take(gpu).expect("sort state"));
    assert_eq!(
        Some((keys.clone(), order.clone())),
        common::one_running(&sim).sort_state().expect("state")
    );
    assert!(keys.windows(2).all(|w| w[0] <= w[1]) || keys.windows(2).all(|w| w[0] >= w[1]));

    let range = common::one_running(&sim).draw_range();
    let mut r = common::one_running(&sim)
        .request_ranks(range)
        .expect("a sorted effect");
    let ranks = poll(&sim, || r.try_take(gpu).expect("ranks"));
    assert_eq!(
        Some(ranks.clone()),
        common::one_running(&sim).ranks(range).expect("ranks")
    );
    // Each slot's rank is its position in the order.
    for (pos, &slot) in order.iter().enumerate() {
        if (slot as usize) < ranks.len() {
            assert_eq!(ranks[slot as usize], pos as u32);
        }
    }
    // A value taken twice is an error, not a stale copy.
    assert!(r.try_take(gpu).is_err());
}
