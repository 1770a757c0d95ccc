//! Trails (`render: Trails(..)`): the ring holds exactly the last `length`
//! positions of each particle, one every `every` steps, against a CPU
//! replay of the positions read back after every step; a newborn's ring is
//! all its birth point, even in a slot an older particle used; the same
//! for every pass layout, allocator and integrator that writes the ring.

mod common;

use common::{compile, gpu};
use snowdrift::runtime::Simulation;
use snowdrift::runtime::blocking;
use snowdrift::runtime::readback::Readback;

const LENGTH: usize = 5;
const EVERY: u32 = 3;
const BIRTH: [f32; 3] = [0.5, 1.0, -0.25];

fn effect(extra: &str, lifetime: f32, bursts: &str) -> String {
    format!(
        r#"Effect(
    name: "ring",
    capacity: 8,
    {extra}
    nodes: {{
        "one": Spawn(
            bursts: [{bursts}],
            shape: Point(({}, {}, {})),
            init: {{ "velocity": (1.0, 4.0, 0.5), "lifetime": {lifetime} }},
        ),
        "gravity": Gravity((0.0, -9.8, 0.0)),
        "expire": Kill(Age),
    }},
    update: ["gravity", "expire"],
    render: Trails(length: {LENGTH}, every: {EVERY}, width: "0.1 * (1.0 - u)", blend: Additive),
)"#,
        BIRTH[0], BIRTH[1], BIRTH[2]
    )
}

/// Slot `slot`'s ring as the GPU holds it.
fn ring(sim: &Simulation, slot: u32) -> Vec<[f32; 3]> {
    let g = gpu();
    let trail = common::one_running(sim)
        .trail_buffer()
        .expect("a trail effect has a ring");
    let bytes = (LENGTH * 16) as u64;
    let staging = g.device().create_buffer(&wgpu::BufferDescriptor {
        label: Some("ring readback"),
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = g.device().create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(trail, slot as u64 * bytes, &staging, 0, bytes);
    let mut r = Readback::submit(g, enc, &staging, bytes, |b: &[u8]| {
        let f: &[f32] = bytemuck::cast_slice(b);
        f.chunks_exact(4)
            .map(|v| [v[0], v[1], v[2]])
            .collect::<Vec<_>>()
    });
    blocking::wait(g, &mut r).expect("the ring reads back")
}

/// What the ring must hold after `positions.len()` steps of a particle
/// born at step `born` at [`BIRTH`]: entry `(s / EVERY) % LENGTH` is the
/// position after the last step `s` that wrote it, else the birth point.
fn replay(positions: &[[f32; 3]], born: usize) -> Vec<[f32; 3]> {
    let mut ring = vec![BIRTH; LENGTH];
    for (s, p) in positions.iter().enumerate().skip(born) {
        if (s as u32).is_multiple_of(EVERY) {
            ring[(s as u32 / EVERY) as usize % LENGTH] = *p;
        }
    }
    ring
}

fn close(a: &[[f32; 3]], b: &[[f32; 3]]) -> bool {
    a.iter()
        .zip(b)
        .all(|(x, y)| (0..3).all(|c| (x[c] - y[c]).abs() <= 1e-5 * (1.0 + y[c].abs())))
}

/// Steps `steps` times, reading slot 0's position after each step.
fn run(text: &str, steps: usize, check_at: &[usize]) {
    let c = compile(text);
    let mut sim = common::sim(&c);
    let mut positions = Vec::new();
    for s in 0..steps {
        common::step(&mut sim, c.time_step);
        let p = common::particles(&mut sim);
        assert_eq!(p.slots, vec![0], "one particle, in slot 0, after step {s}");
        positions.push(p.position(0));
        if check_at.contains(&(s + 1)) {
            let got = ring(&sim, 0);
            let want = replay(&positions, 0);
            assert!(
                close(&got, &want),
                "after {} steps:\n got {got:?}\nwant {want:?}\n{text}",
                s + 1
            );
        }
    }
}

#[test]
fn the_ring_holds_the_last_positions_one_every_few_steps() {
    // After 7 steps three entries are written (steps 0, 3, 6), two still
    // hold the birth point; after 40 every entry has been overwritten.
    run(
        &effect("", 100.0, "Burst(at: 0.0, count: 1)"),
        40,
        &[1, 7, 16, 40],
    );
}

#[test]
fn every_layout_allocator_and_integrator_writes_the_same_ring() {
    for extra in [
        "passes: Split,",
        "allocator: GpuFreeList,",
        "integrate: Verlet,",
        "passes: Split, integrate: Verlet,",
    ] {
        run(
            &effect(extra, 100.0, "Burst(at: 0.0, count: 1)"),
            20,
            &[7, 20],
        );
    }
}

#[test]
fn a_newborn_in_a_used_slot_starts_with_a_ring_of_its_birth_point() {
    // The first particle lives 8 steps in slot 0; the second is born there
    // about step 12 and must not inherit the first one's path.
    let text = effect(
        "",
        0.13,
        "Burst(at: 0.0, count: 1), Burst(at: 0.2, count: 1)",
    );
    let c = compile(&text);
    let mut sim = common::sim(&c);
    let mut positions = Vec::new();
    let mut old = None;
    for s in 0..20 {
        common::step(&mut sim, c.time_step);
        let p = common::particles(&mut sim);
        if p.is_empty() {
            positions.push(BIRTH);
            old = Some(ring(&sim, 0));
            continue;
        }
        assert_eq!(p.slots, vec![0], "slot 0 after step {s}");
        positions.push(p.position(0));
        if let Some(old) = &old {
            assert!(
                old.iter().filter(|p| **p != BIRTH).count() >= 2,
                "the first particle wrote its path: {old:?}"
            );
            let got = ring(&sim, 0);
            let want = replay(&positions, s);
            assert!(
                close(&got, &want),
                "reborn at step {s}: got {got:?}\nwant {want:?}"
            );
            return;
        }
    }
    panic!("the second particle was never born: {positions:?}");
}

#[test]
fn check_reports_the_ring_and_a_trail_effect_is_stateful() {
    let c = compile(&effect("", 100.0, "Burst(at: 0.0, count: 1)"));
    let desc = &common::one(&c).desc;
    let t = desc.trail.expect("trail");
    assert_eq!((t.length, t.every), (LENGTH as u32, EVERY));
    // The size `check` reports is the ring the runtime allocates, and the
    // ring holds every slot's positions: slot-major, `length` each.
    let sim = common::sim(&c);
    let ring = common::one_running(&sim).trail_buffer().expect("a ring");
    assert_eq!(ring.size(), t.bytes(desc.capacity));
    let read = snowdrift::runtime::blocking::read_bytes(gpu(), ring, ring.size()).expect("read");
    assert_eq!(
        read.len() as u64,
        desc.capacity as u64 * t.length as u64 * 16
    );
    let why = common::one(&c)
        .desc
        .stateful_because
        .as_deref()
        .unwrap_or("");
    assert!(why.contains("trails"), "{why}");
    let line = snowdrift::summary(&c);
    assert!(
        line.contains("trails of 5 positions every 3 steps"),
        "{line}"
    );
    // The strip: two triangles a segment.
    let r = common::one(&c).desc.render.as_ref().expect("render pass");
    let state = match &r.kind {
        snowdrift::codegen::desc::PassKind::Render(s) => s,
        other => panic!("{other:?}"),
    };
    assert_eq!(state.vertices_per_instance, 6 * LENGTH as u32);
}
