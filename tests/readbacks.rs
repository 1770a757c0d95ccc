//! The core's readbacks never wait: every one has a `request_*` form whose
//! `Readback` is polled with `try_take`, and a per-frame caller of
//! `request_particles` (a UI showing counts) gets no validation error from
//! re-mapping a buffer whose mapping is still pending. The values equal the
//! blocking forms'.

mod common;

use snowdrift::runtime::Simulation;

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
fn requesting_particles_every_frame_is_safe_and_never_waits() {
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
        if common::only(&mut sim).request_particles().expect("request_particles") {
            asked += 1;
        }
        if let Some(p) = common::only(&mut sim).try_particles().expect("try_particles") {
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

#[test]
fn request_forms_give_what_the_blocking_forms_give() {
    let compiled = common::compile(SORTED);
    let mut sim = common::sim(&compiled);
    let gpu = common::gpu();
    common::steps(&mut sim, 20, 1.0 / 60.0);
    common::stats(&mut sim);

    let mut s = common::only(&mut sim).request_sortedness().expect("a sorted effect");
    let sortedness = poll(&sim, || s.try_take(gpu).expect("sortedness"));
    assert_eq!(Some(sortedness), common::only(&mut sim).sortedness().expect("sortedness"));
    assert_eq!(sortedness, 1.0, "a full sort is sorted");

    let mut st = common::one_running(&sim).request_sort_state().expect("a sorted effect");
    let (keys, order) = poll(&sim, || st.try_take(gpu).expect("sort state"));
    assert_eq!(
        Some((keys.clone(), order.clone())),
        common::one_running(&sim).sort_state().expect("state")
    );
    assert!(keys.windows(2).all(|w| w[0] <= w[1]) || keys.windows(2).all(|w| w[0] >= w[1]));

    let range = common::one_running(&sim).draw_range();
    let mut r = common::one_running(&sim).request_ranks(range).expect("a sorted effect");
    let ranks = poll(&sim, || r.try_take(gpu).expect("ranks"));
    assert_eq!(Some(ranks.clone()), common::one_running(&sim).ranks(range).expect("ranks"));
    // Each slot's rank is its position in the order.
    for (pos, &slot) in order.iter().enumerate() {
        if (slot as usize) < ranks.len() {
            assert_eq!(ranks[slot as usize], pos as u32);
        }
    }
    // A value taken twice is an error, not a stale copy.
    assert!(r.try_take(gpu).is_err());
}
