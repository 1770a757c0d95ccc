//! The sort network on the GPU (lavapipe without one) against the CPU
//! network of `snowdrift::sort`: the same keys and the same slots.

mod common;

use common::gpu;
use common::rng::Rng;
use snowdrift::runtime::sort::GpuSort;
use snowdrift::sort::fuse::run_dispatch;
use snowdrift::sort::{Cursor, DEAD, Mode, padded, sort_pairs, sortedness};

/// Fused dispatches unless `fuse` is false (the default on lavapipe).
fn new_sort_with(capacity: u32, fuse: bool) -> GpuSort {
    GpuSort::with_fusion(gpu(), capacity, fuse)
        .unwrap_or_else(|e| panic!("GpuSort::new({capacity}): {e}"))
}

fn new_sort(capacity: u32) -> GpuSort {
    new_sort_with(capacity, true)
}

/// Keys for `range` live positions (a few dead among them, many equal),
/// padded with dead keys to the network's size; slots are the identity.
fn keys(range: u32, seed: u32) -> Vec<u32> {
    let mut rng = Rng::new(seed.into());
    let mut k: Vec<u32> = (0..range)
        .map(|_| match rng.next_u32() % 16 {
            0 => DEAD,
            1 => 12345,
            _ => rng.next_u32() >> 1,
        })
        .collect();
    k.resize(padded(range) as usize, DEAD);
    k
}

fn run_frame(sort: &mut GpuSort, range: u32, mode: Mode, cursor: &mut Cursor) {
    let mut encoder = gpu().device().create_command_encoder(&Default::default());
    sort.encode(&mut encoder, range, mode, cursor)
        .unwrap_or_else(|e| panic!("encode: {e}"));
    gpu().queue().submit([encoder.finish()]);
}

fn read(sort: &GpuSort, n: u32) -> Vec<(u32, u32)> {
    let (k, o) = sort.read(n).unwrap_or_else(|e| panic!("read: {e}"));
    k.into_iter().zip(o).collect()
}

fn check_full(range: u32, seed: u32) {
    check_full_with(range, seed, true);
    check_full_with(range, seed, false);
}

fn check_full_with(range: u32, seed: u32, fuse: bool) {
    let input = keys(range, seed);
    let n = input.len() as u32;
    let mut sort = new_sort_with(range, fuse);
    let slots: Vec<u32> = (0..n).collect();
    sort.upload(&input, &slots).unwrap();
    let mut cursor = Cursor::new();
    let mut encoder = gpu().device().create_command_encoder(&Default::default());
    let frame = sort
        .encode(&mut encoder, range, Mode::Full, &mut cursor)
        .unwrap();
    gpu().queue().submit([encoder.finish()]);
    assert_eq!(frame.size, n);
    let locals = frame
        .dispatches
        .iter()
        .filter(|d| matches!(d, snowdrift::sort::Dispatch::Local { .. }))
        .count();
    assert_eq!(locals > 0, fuse && n > 1, "fused: {fuse}");
    let got = read(&sort, n);
    let mut want: Vec<(u32, u32)> = input.iter().copied().zip(slots).collect();
    sort_pairs(&mut want);
    let first_diff = got.iter().zip(&want).position(|(a, b)| a != b);
    assert_eq!(
        first_diff, None,
        "range {range}, fused {fuse}: GPU and CPU differ"
    );
    let s = sort.sortedness(n).unwrap();
    assert_eq!(s, 1.0, "range {range}");
}

#[test]
fn shader_validates_with_the_sizes_the_runtime_assumes() {
    let m = snowdrift::codegen::sort::module().unwrap_or_else(|d| panic!("{}", d.message));
    assert_eq!(m.workgroup, 256);
    assert_eq!(m.params_size, 32);
    assert_eq!(m.local, snowdrift::sort::LOCAL);
    let f = snowdrift::codegen::sort::key_function();
    assert!(
        f.contains("fn sort_key(f: f32, descending: bool) -> u32"),
        "{f}"
    );
    assert!(f.contains("const DEAD_KEY"), "{f}");
}

#[test]
fn gpu_full_sort_equals_cpu_for_powers_of_two() {
    for (k, seed) in [(10u32, 1u32), (14, 2), (16, 3), (20, 4)] {
        check_full(1 << k, seed);
    }
}

#[test]
fn gpu_full_sort_equals_cpu_for_ranges_not_powers_of_two() {
    for (range, seed) in [(1000u32, 5u32), (70_000, 6), (3, 7)] {
        check_full(range, seed);
    }
}

#[test]
fn amortised_frames_match_the_cpu_frame_by_frame() {
    amortised_frames_match(true);
    amortised_frames_match(false);
}

fn amortised_frames_match(fuse: bool) {
    let range = 1 << 14;
    let input = keys(range, 8);
    let mut sort = new_sort_with(range, fuse);
    let slots: Vec<u32> = (0..range).collect();
    sort.upload(&input, &slots).unwrap();
    let mut cpu: Vec<(u32, u32)> = input.iter().copied().zip(slots).collect();
    let mut cursor = Cursor::new();
    let mut shadow = Cursor::new();
    let mode = Mode::Amortised {
        passes_per_frame: 5,
    };
    for frame in 0..30 {
        run_frame(&mut sort, range, mode, &mut cursor);
        let plan = shadow.frame(range, mode, sort.local());
        for d in &plan.dispatches {
            run_dispatch(&mut cpu, sort.local(), *d);
        }
        assert_eq!(read(&sort, range), cpu, "after frame {frame} ({plan:?})");
        let want = sortedness(&cpu.iter().map(|p| p.0).collect::<Vec<_>>());
        let got = sort.sortedness(range).unwrap();
        assert!((got - want).abs() < 1e-12, "frame {frame}: {got} vs {want}");
    }
}

#[test]
fn amortised_and_full_reach_sortedness_1_on_unchanged_keys() {
    let range = 70_000;
    let input = keys(range, 9);
    let n = input.len() as u32;
    let mut sort = new_sort(range);
    let slots: Vec<u32> = (0..n).collect();
    sort.upload(&input, &slots).unwrap();
    let before = sort.sortedness(n).unwrap();
    assert!((before - sortedness(&input)).abs() < 1e-12, "{before}");
    assert!(before < 0.8, "{before}");
    let mut cursor = Cursor::new();
    let mode = Mode::Amortised {
        passes_per_frame: 4,
    };
    let mut frames = 0;
    loop {
        let mut encoder = gpu().device().create_command_encoder(&Default::default());
        let f = sort.encode(&mut encoder, range, mode, &mut cursor).unwrap();
        gpu().queue().submit([encoder.finish()]);
        frames += 1;
        if f.ends_cycle {
            break;
        }
    }
    assert_eq!(frames, 153_u32.div_ceil(4), "17 stages: 153 passes");
    assert_eq!(sort.sortedness(n).unwrap(), 1.0);
    let mut want: Vec<(u32, u32)> = input.iter().copied().zip(slots).collect();
    sort_pairs(&mut want);
    assert_eq!(read(&sort, n), want);
    // Full on sorted keys: still sorted, nothing moved.
    run_frame(&mut sort, range, Mode::Full, &mut cursor);
    assert_eq!(sort.sortedness(n).unwrap(), 1.0);
    assert_eq!(read(&sort, n), want);
}

/// The sort's step 1 for `range` (identity or compaction), submitted.
fn begin(sort: &mut GpuSort, range: u32, cursor: &mut Cursor) -> snowdrift::sort::Frame {
    let mut encoder = gpu().device().create_command_encoder(&Default::default());
    let f = sort.begin(&mut encoder, range, Mode::Full, cursor).unwrap();
    gpu().queue().submit([encoder.finish()]);
    f
}

#[test]
fn growing_the_range_extends_the_order_with_the_identity() {
    let mut sort = new_sort(4096);
    let mut cursor = Cursor::new();
    run_frame(&mut sort, 0, Mode::Full, &mut cursor);
    // First frame: positions 0..1024 get the identity.
    let f = begin(&mut sort, 1000, &mut cursor);
    assert_eq!(f.size, 1024);
    let (_, order) = sort.read(1024).unwrap();
    assert!(order.iter().enumerate().all(|(i, &s)| s == i as u32));
    // A permuted order over 0..1024, then growth to 4096 keeps it.
    let perm: Vec<u32> = (0..1024).rev().collect();
    sort.upload(&vec![DEAD; 1024], &perm).unwrap();
    let f = begin(&mut sort, 3000, &mut cursor);
    assert_eq!(f.size, 4096);
    let (_, order) = sort.read(4096).unwrap();
    assert_eq!(&order[..1024], &perm[..]);
    assert!(
        order[1024..]
            .iter()
            .enumerate()
            .all(|(i, &s)| s == 1024 + i as u32)
    );
    let mut encoder = gpu().device().create_command_encoder(&Default::default());
    assert!(
        sort.begin(&mut encoder, 5000, Mode::Full, &mut cursor)
            .is_err(),
        "beyond the capacity"
    );
}

#[test]
fn shrinking_the_range_keeps_the_order_of_the_slots_that_stay() {
    let mut sort = new_sort(4096);
    let mut cursor = Cursor::new();
    let f = begin(&mut sort, 4000, &mut cursor);
    assert_eq!(f.size, 4096);
    // A scrambled order over 0..4096, then a shrink to 1024 (a quarter).
    let mut rng = Rng::new(5);
    let mut perm: Vec<u32> = (0..4096).collect();
    for i in (1..perm.len()).rev() {
        perm.swap(i, rng.below(i + 1));
    }
    sort.upload(&vec![DEAD; 4096], &perm).unwrap();
    let f = begin(&mut sort, 1000, &mut cursor);
    assert_eq!(f.size, 1024);
    let (_, order) = sort.read(1024).unwrap();
    let want: Vec<u32> = perm.iter().copied().filter(|&s| s < 1024).collect();
    assert_eq!(order, want, "the slots below 1024, in their old order");
}

#[test]
fn gpu_sort_key_equals_cpu_sort_key() {
    use snowdrift::sort::{Direction, sort_key};
    let mut rng = Rng::new(77);
    let mut floats: Vec<f32> = vec![
        0.0,
        -0.0,
        1.0,
        -1.0,
        f32::MIN_POSITIVE,
        -f32::MIN_POSITIVE,
        f32::from_bits(1),
        -f32::from_bits(1),
        f32::MAX,
        f32::MIN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::from_bits(0x7fff_ffff),
        f32::from_bits(0xffff_ffff),
    ];
    floats.extend((0..4000).map(|_| f32::from_bits(rng.next_u32())));
    let n = floats.len() as u32;
    let bits: Vec<u32> = floats.iter().map(|f| f.to_bits()).collect();
    for dir in [Direction::Ascending, Direction::Descending] {
        let mut sort = new_sort(n);
        sort.upload(&bits, &vec![0; n as usize]).unwrap();
        let mut encoder = gpu().device().create_command_encoder(&Default::default());
        sort.encode_keys(&mut encoder, n, dir == Direction::Descending);
        gpu().queue().submit([encoder.finish()]);
        let (got, _) = sort.read(n).unwrap();
        for (i, f) in floats.iter().enumerate() {
            assert_eq!(
                got[i],
                sort_key(*f, dir),
                "{f:e} ({:#x}) {dir:?}",
                f.to_bits()
            );
        }
    }
}
