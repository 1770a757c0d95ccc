//! The sort inside a running effect: the key pass, the network's passes at
//! the end of each step, the order the renderer draws from.

mod common;

use common::{compile_with, sim, step};
use glam::Vec3;
use snowdrift::sort::{DEAD, Direction, sort_key};
use snowdrift::{Overrides, SourceFile};

const SNOW: &str = include_str!("../pipelines/snow.ron");

fn snow(mode: &str, capacity: u32) -> snowdrift::Compiled {
    let text = common::replace_once(SNOW, "OddEvenMerge(passes_per_frame: 4)", mode);
    compile_with(
        &text,
        &Overrides {
            capacity: Some(capacity),
            ..Default::default()
        },
    )
}

/// The eye of a camera orbiting the snow field at `angle` radians.
fn orbit(angle: f32) -> Vec3 {
    Vec3::new(9.0 * angle.sin(), 4.0, 9.0 * angle.cos())
}

/// The key bits as a float distance again (descending keys invert).
fn distance_of(key: u32) -> f32 {
    let k = !key;
    let b = if k & 0x8000_0000 != 0 {
        k & 0x7fff_ffff
    } else {
        !k
    };
    f32::from_bits(b)
}

#[test]
fn alpha_without_sort_warns_at_the_blend() {
    let path = "tests/warn/alpha_without_sort.ron";
    let file = SourceFile::read(path.as_ref()).expect("readable");
    let c = snowdrift::compile(&file).unwrap_or_else(|d| panic!("{d:?}"));
    let text = snowdrift::diag::render_all(&c.warnings, &file);
    let expected_path = "tests/warn/alpha_without_sort.expected";
    if std::env::var_os("SNOWDRIFT_BLESS").is_some() {
        std::fs::write(expected_path, &text).expect("writable");
    }
    let expected = std::fs::read_to_string(expected_path).expect("golden file");
    assert_eq!(text, expected);
    assert!(text.contains(":16:69: warning: `blend: Alpha` without `sort:`"));
}

/// After a Full-mode step the order read back is the CPU sort of the keys
/// the CPU computes from the particles read back: every live slot once,
/// back to front, dead and padding last.
#[test]
fn full_sort_in_a_running_effect_equals_the_cpu_sort() {
    let compiled = snow("Full", 8192);
    let mut s = sim(&compiled);
    let eye = Vec3::new(3.0, 5.0, 8.0);
    s.set_camera(eye);
    for _ in 0..12 {
        step(&mut s, 1.0 / 60.0);
    }
    let particles = common::only(&mut s).particles().expect("particles");
    let (keys, order) = common::one_running(&s)
        .sort_state()
        .expect("readback")
        .expect("sorted");
    let n = keys.len();
    assert!(
        n.is_power_of_two() && n >= common::one_running(&s).draw_range() as usize,
        "{n}"
    );
    // The CPU's keys of every position's slot.
    let mut cpu_key = vec![DEAD; n];
    for i in 0..particles.len() {
        let d = Vec3::from_array(particles.position(i)).distance(eye);
        cpu_key[particles.slots[i] as usize] = sort_key(d, Direction::Descending);
    }
    let mut seen = vec![false; n];
    for &slot in &order {
        assert!(!seen[slot as usize], "slot {slot} twice");
        seen[slot as usize] = true;
    }
    // The CPU sort of the same keys.
    let mut cpu: Vec<u32> = cpu_key.clone();
    cpu.sort_unstable();
    let live = particles.len();
    assert!(live > 1000, "{live} live");
    for i in 0..n {
        let (g, c, own) = (keys[i], cpu[i], cpu_key[order[i] as usize]);
        if i >= live {
            assert_eq!((g, c, own), (DEAD, DEAD, DEAD), "position {i}");
            continue;
        }
        // The GPU's and the CPU's distances may differ in the last bits.
        let close = |a: u32, b: u32| (distance_of(a) - distance_of(b)).abs() <= 1e-5;
        assert!(close(g, c), "position {i}: GPU {g:#x}, CPU {c:#x}");
        assert!(close(g, own), "position {i}: slot {} key", order[i]);
        assert!(i == 0 || keys[i - 1] <= g, "position {i} out of order");
    }
    assert_eq!(
        common::only(&mut s).sortedness().expect("sortedness"),
        Some(1.0)
    );
    // Ranks: the first drawn is the farthest.
    let ranks = common::one_running(&s)
        .ranks(common::one_running(&s).draw_range())
        .expect("ranks")
        .expect("sorted");
    assert_eq!(ranks[order[0] as usize], 0);
}

/// Particles that never move (one burst, no forces) and a fixed camera:
/// after one full cycle of the amortised network on those unchanged keys
/// the order is sorted, and stays so.
#[test]
fn amortised_cycle_over_unchanged_keys_sorts_completely() {
    let text = r#"Effect(
        name: "still",
        capacity: 4096,
        seed: 3,
        nodes: {
            "emit": Spawn(
                bursts: [Burst(at: 0.0, count: 3000)],
                shape: Box(center: (0.0, 1.0, 0.0), half: (2.0, 1.0, 2.0)),
                init: { "velocity": (0.0, 0.0, 0.0), "lifetime": 100.0 },
            ),
        },
        update: [],
        sort: OddEvenMerge(passes_per_frame: 4),
        render: Sprites(size: 0.02, color: (1.0, 1.0, 1.0, 0.5), blend: Alpha),
    )"#;
    let compiled = compile_with(text, &Overrides::default());
    let mut s = sim(&compiled);
    s.set_camera(Vec3::new(1.0, 3.0, 6.0));
    // 4096 keys: 78 passes, 20 frames a cycle.
    let mut before = Vec::new();
    for _ in 0..19 {
        step(&mut s, 1.0 / 60.0);
        before.push(
            common::only(&mut s)
                .sortedness()
                .expect("sortedness")
                .expect("sorted"),
        );
    }
    assert!(before[0] < 0.9, "{before:?}");
    step(&mut s, 1.0 / 60.0);
    assert_eq!(
        common::one_running(&s).frame_state().sort_cursor.cycles(),
        1
    );
    assert_eq!(
        common::only(&mut s).sortedness().expect("sortedness"),
        Some(1.0)
    );
    for _ in 0..25 {
        step(&mut s, 1.0 / 60.0);
        assert_eq!(
            common::only(&mut s).sortedness().expect("sortedness"),
            Some(1.0)
        );
    }
}

/// Sortedness after each of `frames` frames of snow at `capacity` with
/// the camera orbiting `speed` radians per frame.
fn orbiting(mode: &str, capacity: u32, frames: u32, speed: f32) -> Vec<f64> {
    let compiled = snow(mode, capacity);
    let mut s = sim(&compiled);
    (0..frames)
        .map(|k| {
            s.set_camera(orbit(k as f32 * speed));
            step(&mut s, 1.0 / 60.0);
            common::only(&mut s)
                .sortedness()
                .expect("sortedness")
                .expect("sorted")
        })
        .collect()
}

/// Steady state: snow filling its capacity (the range fixed at 16384),
/// the camera orbiting slowly; the amortised sort (P = 4, 105 passes, a
/// cycle of 27 frames) keeps the order mostly sorted.
#[test]
fn amortised_sort_stays_mostly_sorted_while_the_camera_orbits() {
    let s = orbiting("OddEvenMerge(passes_per_frame: 4)", 16384, 240, 0.01);
    let steady = &s[120..];
    let min = steady.iter().copied().fold(1.0, f64::min);
    eprintln!("steady-state sortedness, P = 4 at 16384: min {min:.4}");
    assert!(min > STEADY_BOUND, "min {min}: {steady:?}");
    // The frames that end a cycle come close to sorted again.
    let max = steady.iter().copied().fold(0.0, f64::max);
    assert!(max > 0.85, "max {max}: {steady:?}");
}

/// Measured on lavapipe (llvmpipe, Mesa 22.3.6): min 0.475 with the camera
/// orbiting at 0.01 rad per frame, 0.487 with it still. Adjacent-pair
/// sortedness is harsh: a flake falls past ~30 neighbours in draw order per
/// frame (16384 flakes spread over ~6 m of distance), so mid-cycle about
/// half the adjacent pairs are swapped locally, while the order is right
/// to within a few dozen positions; each cycle's end brings it back to ~0.9.
const STEADY_BOUND: f64 = 0.4;

/// The author's key: `key: "age"` with enough passes per frame for the
/// whole network draws the oldest particle first (largest key first).
#[test]
fn author_key_orders_by_age_oldest_first() {
    let compiled = snow("OddEvenMerge(passes_per_frame: 1024, key: \"age\")", 4096);
    let mut s = sim(&compiled);
    for _ in 0..6 {
        step(&mut s, 1.0 / 60.0);
    }
    let p = common::only(&mut s).particles().expect("particles");
    let ranks = common::one_running(&s)
        .ranks(common::one_running(&s).draw_range())
        .expect("ranks")
        .expect("sorted");
    let age = p
        .columns
        .iter()
        .position(|c| c == "age")
        .expect("an age column");
    let mut by_rank: Vec<(u32, f32)> = (0..p.len())
        .map(|i| (ranks[p.slots[i] as usize], p.row(i)[age]))
        .collect();
    by_rank.sort_by_key(|&(r, _)| r);
    assert!(by_rank.len() > 1000);
    assert!(
        by_rank.windows(2).all(|w| w[0].1 >= w[1].1),
        "ages by rank are not descending"
    );
    assert!(by_rank[0].1 > by_rank[by_rank.len() - 1].1);
}
