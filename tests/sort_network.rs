//! The CPU sort network: pass list, sorting, key encoding, fusion and the
//! cross-frame schedule (pure Rust, no GPU).

mod common;

use common::rng::Rng;
use snowdrift::sort::fuse::{self, Dispatch, run_dispatch};
use snowdrift::sort::network::run_pass;
use snowdrift::sort::{
    Cursor, DEAD, Direction, LOCAL, Mode, Pass, Resize, dispatches, inversions, order_key, padded,
    pass_at, pass_count, passes, sort_key, sort_pairs, sortedness, summary,
};

fn with_slots(keys: &[u32]) -> Vec<(u32, u32)> {
    keys.iter()
        .enumerate()
        .map(|(i, &k)| (k, i as u32))
        .collect()
}

/// Sorts with the network and checks keys against `slice::sort` and that
/// every slot still carries its own key.
fn check_sorts(keys: &[u32], what: &str) {
    let mut pairs = with_slots(keys);
    sort_pairs(&mut pairs);
    let mut want = keys.to_vec();
    want.sort();
    let got: Vec<u32> = pairs.iter().map(|p| p.0).collect();
    assert_eq!(got, want, "{what}, n = {}", keys.len());
    let mut slots: Vec<u32> = pairs.iter().map(|p| p.1).collect();
    for &(k, s) in &pairs {
        assert_eq!(keys[s as usize], k, "{what}: slot {s} lost its key");
    }
    slots.sort();
    assert!(slots.iter().enumerate().all(|(i, &s)| s == i as u32));
}

#[test]
fn pass_count_is_k_k_plus_1_over_2() {
    for k in 1..=20u32 {
        let n = 1u32 << k;
        assert_eq!(pass_count(n), k * (k + 1) / 2);
        let list = passes(n);
        assert_eq!(list.len() as u32, k * (k + 1) / 2, "k = {k}");
        for (i, pass) in list.iter().enumerate() {
            assert_eq!(pass_at(i as u32), *pass);
        }
    }
    assert_eq!(pass_count(1 << 20), 210);
    assert_eq!(pass_count(1 << 18), 171);
    assert_eq!(pass_count(1), 0);
}

#[test]
fn pairs_and_partners_agree_and_are_disjoint() {
    for k in 1..=10u32 {
        let n = 1u32 << k;
        for pass in passes(n) {
            let mut seen = vec![false; n as usize];
            for t in 0..Pass::threads(n) {
                if let Some((lo, hi)) = pass.pair(t) {
                    assert!(lo < hi && hi < n);
                    assert!(!seen[lo as usize] && !seen[hi as usize], "{pass:?}");
                    seen[lo as usize] = true;
                    seen[hi as usize] = true;
                    assert_eq!(pass.partner(lo), Some((hi, true)));
                    assert_eq!(pass.partner(hi), Some((lo, false)));
                }
            }
            for x in 0..n {
                assert_eq!(pass.partner(x).is_some(), seen[x as usize], "{pass:?} {x}");
            }
        }
    }
}

#[test]
fn network_sorts_random_sorted_reversed_and_equal_inputs() {
    let mut rng = Rng::new(0x9e37_79b9);
    for k in 0..=16u32 {
        let n = 1usize << k;
        let random: Vec<u32> = (0..n).map(|_| rng.next_u32()).collect();
        check_sorts(&random, "random");
        let few: Vec<u32> = (0..n).map(|_| rng.next_u32() % 7).collect();
        check_sorts(&few, "few distinct");
        let mut sorted = random.clone();
        sorted.sort();
        check_sorts(&sorted, "sorted");
        sorted.reverse();
        check_sorts(&sorted, "reversed");
        check_sorts(&vec![42; n], "all equal");
    }
}

#[test]
fn network_sorts_negative_and_denormal_float_keys() {
    let mut rng = Rng::new(7);
    let special = [
        0.0f32,
        -0.0,
        f32::MIN_POSITIVE,
        -f32::MIN_POSITIVE,
        f32::from_bits(1),
        -f32::from_bits(1),
        f32::from_bits(0x007f_ffff),
        -f32::from_bits(0x007f_ffff),
        f32::MAX,
        f32::MIN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        1.0,
        -1.0,
    ];
    for k in [4u32, 10, 16] {
        let n = 1usize << k;
        let floats: Vec<f32> = (0..n)
            .map(|i| match i % 3 {
                0 => special[rng.next_u32() as usize % special.len()],
                // denormals of either sign
                1 => f32::from_bits(rng.next_u32() & 0x807f_ffff),
                _ => f32::from_bits(rng.next_u32() & 0xbfff_ffff),
            })
            .collect();
        for dir in [Direction::Ascending, Direction::Descending] {
            let keys: Vec<u32> = floats.iter().map(|&f| sort_key(f, dir)).collect();
            let mut pairs = with_slots(&keys);
            sort_pairs(&mut pairs);
            let got: Vec<f32> = pairs.iter().map(|p| floats[p.1 as usize]).collect();
            let mut want = floats.clone();
            match dir {
                Direction::Ascending => want.sort_by(f32::total_cmp),
                Direction::Descending => want.sort_by(|a, b| b.total_cmp(a)),
            }
            let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&want), "{dir:?}, n = {n}");
        }
    }
}

#[test]
fn key_encoding_preserves_order_and_dead_sorts_last() {
    let ordered = [
        f32::NEG_INFINITY,
        f32::MIN,
        -1.0,
        -f32::MIN_POSITIVE,
        -f32::from_bits(1),
        -0.0,
        0.0,
        f32::from_bits(1),
        f32::MIN_POSITIVE,
        1.0,
        f32::MAX,
        f32::INFINITY,
    ];
    for w in ordered.windows(2) {
        assert!(order_key(w[0]) < order_key(w[1]), "{} {}", w[0], w[1]);
        let (a, b) = (
            sort_key(w[0], Direction::Descending),
            sort_key(w[1], Direction::Descending),
        );
        assert!(a > b, "descending {} {}", w[0], w[1]);
    }
    for f in ordered.iter().chain(&[f32::NAN, -f32::NAN]) {
        for dir in [Direction::Ascending, Direction::Descending] {
            assert!(sort_key(*f, dir) < DEAD, "{f} {dir:?}");
        }
    }
    // A range of 1000 live keys padded to 1024 with dead ones.
    let mut rng = Rng::new(3);
    let mut keys: Vec<u32> = (0..1000).map(|_| rng.next_u32() >> 1).collect();
    keys[17] = DEAD; // a dead slot inside the range
    assert_eq!(padded(1000), 1024);
    keys.resize(padded(1000) as usize, DEAD);
    check_sorts(&keys, "padded range");
}

#[test]
fn each_pass_never_increases_inversions() {
    let mut rng = Rng::new(11);
    for k in 1..=10u32 {
        for _ in 0..20 {
            let n = 1usize << k;
            let mut pairs: Vec<(u32, u32)> =
                (0..n).map(|i| (rng.next_u32() % 64, i as u32)).collect();
            let keys = |p: &[(u32, u32)]| p.iter().map(|x| x.0).collect::<Vec<_>>();
            let mut before = inversions(&keys(&pairs));
            for pass in passes(n as u32) {
                run_pass(&mut pairs, pass);
                let after = inversions(&keys(&pairs));
                assert!(after <= before, "{pass:?}: {before} -> {after}");
                before = after;
            }
            assert_eq!(before, 0);
            assert_eq!(sortedness(&keys(&pairs)), 1.0);
        }
    }
}

/// The brief's claim that every pass keeps or increases sortedness (the
/// fraction of adjacent pairs in order) does not hold for arbitrary input:
/// a compare-exchange at distance > 1 can break two adjacent orders to fix
/// one. What does hold: inversions never grow (above), and an input that is
/// already sorted stays sorted through every pass.
#[test]
fn sortedness_is_monotone_only_from_sorted_input() {
    let mut rng = Rng::new(5);
    let mut decreases = 0;
    for _ in 0..200 {
        let mut pairs: Vec<(u32, u32)> = (0..64).map(|i| (rng.next_u32() % 100, i)).collect();
        let mut before = sortedness(&pairs.iter().map(|p| p.0).collect::<Vec<_>>());
        for pass in passes(64) {
            run_pass(&mut pairs, pass);
            let after = sortedness(&pairs.iter().map(|p| p.0).collect::<Vec<_>>());
            if after < before {
                decreases += 1;
            }
            before = after;
        }
    }
    assert!(
        decreases > 0,
        "expected counterexamples to adjacent monotonicity"
    );
    let mut sorted: Vec<(u32, u32)> = (0..1024).map(|i| (i / 3, i)).collect();
    let copy = sorted.clone();
    for pass in passes(1024) {
        run_pass(&mut sorted, pass);
        assert_eq!(sorted, copy, "{pass:?} changed a sorted input");
    }
}

#[test]
fn dispatch_count_at_2_20_is_55() {
    let d = dispatches(1 << 20, LOCAL);
    assert_eq!(d.len(), 55);
    let locals = d
        .iter()
        .filter(|d| matches!(d, Dispatch::Local { .. }))
        .count();
    assert_eq!(locals, 10);
    // The first runs stages 1..2^10 (66 passes), each other local one the
    // head of a stage: 11 passes.
    assert_eq!(
        d[0],
        Dispatch::Local {
            first: 0,
            count: 66,
            stride: 1
        }
    );
    for x in &d[1..] {
        if let Dispatch::Local { count, .. } = x {
            assert_eq!(*count, 11);
        }
    }
    // Unfused: every pass its own global dispatch.
    let unfused = snowdrift::sort::dispatches_for(1 << 20, snowdrift::sort::UNFUSED, 0..210);
    assert_eq!(unfused.len(), 210);
    assert!(unfused.iter().all(|d| matches!(d, Dispatch::Global { .. })));
    // Small networks are one dispatch.
    assert_eq!(dispatches(1024, LOCAL).len(), 1);
    assert_eq!(dispatches(2048, LOCAL).len(), 1);
    assert_eq!(dispatches(4096, LOCAL).len(), 3);
}

#[test]
fn dispatches_cover_the_pass_list_in_order() {
    for k in 1..=20u32 {
        for local in [4u32, 64, LOCAL] {
            let n = 1 << k;
            let all: Vec<u32> = dispatches(n, local)
                .iter()
                .flat_map(|d| d.passes())
                .collect();
            assert_eq!(
                all,
                (0..pass_count(n)).collect::<Vec<_>>(),
                "n {n} L {local}"
            );
        }
    }
}

#[test]
fn fused_dispatches_equal_the_plain_pass_list() {
    let mut rng = Rng::new(99);
    for k in 1..=16u32 {
        let n = 1usize << k;
        for local in [2u32, 8, 64, LOCAL] {
            let keys: Vec<u32> = (0..n).map(|_| rng.next_u32() % 1000).collect();
            let mut plain = with_slots(&keys);
            let mut fused = plain.clone();
            // Compare after every dispatch, not only at the end.
            for d in dispatches(n as u32, local) {
                for i in d.passes() {
                    run_pass(&mut plain, pass_at(i));
                }
                run_dispatch(&mut fused, local, d);
                assert_eq!(plain, fused, "n = {n}, L = {local}, {d:?}");
            }
        }
    }
}

/// Why the brief's "tail passes fuse in aligned blocks" does not carry over
/// to the odd-even merge network: two consecutive tail passes of a stage
/// with 2p > L have no block alignment (offset) that keeps all their pairs
/// inside one block.
#[test]
fn tail_passes_cross_every_block_alignment() {
    let (n, l) = (4096u32, 2048u32);
    let run = [Pass { p: 2048, k: 1024 }, Pass { p: 2048, k: 512 }];
    let crosses = |pass: Pass, offset: u32| {
        (0..Pass::threads(n)).any(|t| {
            pass.pair(t)
                .is_some_and(|(lo, hi)| (lo + l - offset) / l != (hi + l - offset) / l)
        })
    };
    for offset in 0..l {
        assert!(run.iter().any(|&p| crosses(p, offset)), "offset {offset}");
    }
    // A single pass does fit at offset k (mod 2k), so the claim is about runs.
    assert!(!crosses(run[0], 1024));
    // The fused heads use strided sets instead.
    assert_eq!(fuse::stride(n, l, Pass { p: 2048, k: 2 }), Some(2));
    assert_eq!(fuse::stride(n, l, Pass { p: 2048, k: 1 }), None);
}

#[test]
fn amortised_cycle_is_53_frames_at_2_20() {
    let mut c = Cursor::new();
    let mut frames = 0;
    let mut ran = Vec::new();
    loop {
        let f = c.frame(
            1 << 20,
            Mode::Amortised {
                passes_per_frame: 4,
            },
            LOCAL,
        );
        frames += 1;
        assert_eq!(
            f.resize,
            if frames == 1 {
                Resize::Grew { from: 0 }
            } else {
                Resize::Kept
            }
        );
        ran.extend(f.passes.clone());
        if f.ends_cycle {
            assert_eq!(f.passes.len(), 2);
            break;
        }
        assert_eq!(f.passes.len(), 4);
    }
    assert_eq!(frames, 53);
    assert_eq!(ran, (0..210).collect::<Vec<_>>());
    assert_eq!(c.next(), 0);
    assert_eq!(c.cycles(), 1);
    let f = c.frame(
        1 << 20,
        Mode::Amortised {
            passes_per_frame: 4,
        },
        LOCAL,
    );
    assert_eq!(f.passes, 0..4, "restarts after the last pass");
    assert_eq!(
        f.dispatches,
        vec![Dispatch::Local {
            first: 0,
            count: 4,
            stride: 1
        }]
    );
    let full = c.frame(1 << 20, Mode::Full, LOCAL);
    assert_eq!(full.passes, 0..210);
    assert_eq!(full.dispatches.len(), 55);
    assert_eq!(c.next(), 0);
}

#[test]
fn resizing_restarts_only_when_the_padded_size_changes() {
    let mut c = Cursor::new();
    assert_eq!(c.resize(1000), Resize::Grew { from: 0 });
    assert_eq!(c.size(), 1024);
    c.next_passes(7);
    assert_eq!(c.resize(600), Resize::Kept, "same padded size");
    assert_eq!(c.resize(1024), Resize::Kept);
    assert_eq!(c.next(), 7);
    assert_eq!(c.resize(1025), Resize::Grew { from: 1024 });
    assert_eq!(
        (c.size(), c.next()),
        (2048, 7),
        "growing carries on with the next pass"
    );
    assert_eq!(Resize::Grew { from: 1024 }.reset(2048), 1024..2048);
    assert_eq!(c.resize(1000), Resize::Kept, "shrinks only to a quarter");
    assert_eq!(c.resize(512), Resize::Shrank { from: 2048 });
    assert_eq!((c.size(), c.next()), (512, 0), "shrinking starts over");
    assert_eq!(Resize::Shrank { from: 2048 }.reset(512), 0..0);
    assert_eq!(Resize::Shrank { from: 2048 }.compacted_from(), Some(2048));
    assert_eq!(c.resize(0), Resize::Shrank { from: 512 });
    assert_eq!(c.next_passes(4), 0..0, "an empty range has no passes");
}

#[test]
fn amortised_cycle_sorts_unchanged_keys() {
    let mut rng = Rng::new(123);
    let range = 70_000u32;
    let mut keys: Vec<u32> = (0..range).map(|_| rng.next_u32() >> 1).collect();
    keys.resize(padded(range) as usize, DEAD);
    let mut pairs = with_slots(&keys);
    let mut c = Cursor::new();
    loop {
        let f = c.frame(
            range,
            Mode::Amortised {
                passes_per_frame: 4,
            },
            LOCAL,
        );
        for d in &f.dispatches {
            run_dispatch(&mut pairs, LOCAL, *d);
        }
        if f.ends_cycle {
            break;
        }
    }
    let got: Vec<u32> = pairs.iter().map(|p| p.0).collect();
    assert_eq!(sortedness(&got), 1.0);
    keys.sort();
    assert_eq!(got, keys);
}

/// The larger network's first passes are the smaller one's on each half:
/// a run that grows mid-cycle and carries on from the same pass leaves the
/// old half exactly as the smaller network would have, and the next cycle
/// of the larger network sorts everything.
#[test]
fn growing_mid_cycle_carries_the_old_half_on() {
    let mut rng = Rng::new(77);
    let mode = Mode::Amortised {
        passes_per_frame: 4,
    };
    let (small, grown) = (600u32, 1500u32);
    let mut keys: Vec<u32> = (0..grown).map(|_| rng.next_u32() >> 1).collect();
    let live = |range: u32, size: u32| -> Vec<u32> {
        (0..size)
            .map(|i| if i < range { keys[i as usize] } else { DEAD })
            .collect()
    };
    let mut c = Cursor::new();
    let mut pairs = with_slots(&live(small, padded(small)));
    for _ in 0..5 {
        let f = c.frame(small, mode, LOCAL);
        for d in &f.dispatches {
            run_dispatch(&mut pairs, LOCAL, *d);
        }
    }
    let next = c.next();
    assert!(
        next > 0 && next < pass_count(1024),
        "mid-cycle: pass {next}"
    );
    // Grow: the slots that entered the range get live keys, the new
    // positions hold the new slots.
    let grown_keys = live(grown, padded(grown));
    for p in pairs.iter_mut() {
        p.0 = grown_keys[p.1 as usize];
    }
    // What the small network would do with its next frame, alone.
    let mut alone = pairs.clone();
    let mut solo = c;
    let f = solo.frame(small, mode, LOCAL);
    for d in &f.dispatches {
        run_dispatch(&mut alone, LOCAL, *d);
    }
    pairs.extend((1024..2048).map(|i| (grown_keys[i as usize], i)));
    let f = c.frame(grown, mode, LOCAL);
    assert_eq!(f.resize, Resize::Grew { from: 1024 });
    assert_eq!(f.passes.start, next, "the cycle carries on");
    for d in &f.dispatches {
        run_dispatch(&mut pairs, LOCAL, *d);
    }
    assert!(
        pairs[..1024] == alone[..],
        "the old half is not as the small network left it"
    );
    // The rest of this cycle and one whole cycle sort all of it.
    let mut cycles = u32::from(f.ends_cycle);
    while cycles < 2 {
        let f = c.frame(grown, mode, LOCAL);
        for d in &f.dispatches {
            run_dispatch(&mut pairs, LOCAL, *d);
        }
        cycles += u32::from(f.ends_cycle);
    }
    let got: Vec<u32> = pairs.iter().map(|p| p.0).collect();
    keys = grown_keys;
    keys.sort();
    assert_eq!(got, keys);
}

#[test]
fn summary_lines() {
    assert_eq!(
        summary(
            1 << 20,
            Mode::Amortised {
                passes_per_frame: 4
            }
        ),
        "sort: odd-even merge, 210 passes, 4 per frame, a full cycle every 53 frames"
    );
    assert_eq!(
        summary(1 << 20, Mode::Full),
        "sort: odd-even merge, 210 passes, all in one frame as 55 dispatches"
    );
    assert_eq!(
        summary(
            1000,
            Mode::Amortised {
                passes_per_frame: 100
            }
        ),
        "sort: odd-even merge, 55 passes, 100 per frame, a full cycle every 1 frame"
    );
}

/// Amortised sorting of moving keys, as the runtime will run it: each frame
/// the key pass recomputes the distance of the slot at every position to an
/// orbiting camera, then the frame's passes run (`None`: a full sort on the
/// first frame only, a stale order after). Returns per frame the
/// sortedness and the fraction of all pairs in order (1 - inversions /
/// pairs), both over the whole network, dead padding included.
fn orbit(points: &[[f32; 3]], frames: u32, mode: Option<Mode>, turn: f32) -> Vec<(f64, f64)> {
    let range = points.len() as u32;
    let n = padded(range) as usize;
    let mut pairs: Vec<(u32, u32)> = (0..n as u32).map(|i| (DEAD, i)).collect();
    let mut c = Cursor::new();
    let mut out = Vec::new();
    for f in 0..frames {
        let a = f as f32 * turn;
        let eye = [30.0 * a.cos(), 5.0, 30.0 * a.sin()];
        for pair in pairs.iter_mut() {
            pair.0 = match points.get(pair.1 as usize) {
                Some(p) => {
                    let d: f32 = (0..3).map(|i| (p[i] - eye[i]).powi(2)).sum::<f32>().sqrt();
                    sort_key(d, Direction::Descending)
                }
                None => DEAD,
            };
        }
        if let Some(mode) = mode.or((f == 0).then_some(Mode::Full)) {
            let plan = c.frame(range, mode, LOCAL);
            for d in &plan.dispatches {
                run_dispatch(&mut pairs, LOCAL, *d);
            }
        }
        let keys: Vec<u32> = pairs.iter().map(|p| p.0).collect();
        let all = (n * (n - 1) / 2) as f64;
        out.push((sortedness(&keys), 1.0 - inversions(&keys) as f64 / all));
    }
    out
}

/// Steady state on a cloud of 10 000 points in a 20^3 box seen from 30
/// away (a 16 384 network, 105 passes; 6 384 dead keys, so a random live
/// order scores 0.70 sortedness), the camera orbiting at 0.05 degrees per
/// frame for 300 frames, minimum after the first cycle. Measured (printed
/// with --nocapture): full 1 / 1; P = 4 0.690 sortedness, 0.9984 of all
/// pairs in order; P = 1 0.678 / 0.9946; a stale order (sorted once)
/// 0.697 / 0.9695. Adjacent sortedness is a harsh measure for dense clouds:
/// neighbours 0.0035 apart in depth swap with any motion, and mid-cycle
/// passes disturb neighbours too, so by it the amortised order is no better
/// than a stale one, while by pairs in order it stays close to sorted.
#[test]
fn amortised_sortedness_stays_high_under_an_orbiting_camera() {
    let mut rng = Rng::new(2024);
    let unit = |r: &mut Rng| r.f32();
    let points: Vec<[f32; 3]> = (0..10_000)
        .map(|_| {
            [
                20.0 * unit(&mut rng) - 10.0,
                20.0 * unit(&mut rng) - 10.0,
                20.0 * unit(&mut rng) - 10.0,
            ]
        })
        .collect();
    let turn = 0.05f32.to_radians();
    let mut mins = Vec::new();
    for mode in [
        Some(Mode::Full),
        Some(Mode::Amortised {
            passes_per_frame: 4,
        }),
        Some(Mode::Amortised {
            passes_per_frame: 1,
        }),
        None,
    ] {
        let s = orbit(&points, 300, mode, turn);
        let cycle = match mode {
            Some(Mode::Amortised { passes_per_frame }) => 105u32.div_ceil(passes_per_frame),
            _ => 1,
        } as usize;
        let min_adj = s[cycle..].iter().map(|x| x.0).fold(1.0, f64::min);
        let min_pairs = s[cycle..].iter().map(|x| x.1).fold(1.0, f64::min);
        println!("{mode:?}: min sortedness {min_adj:.4}, min pairs in order {min_pairs:.6}");
        mins.push((min_adj, min_pairs));
    }
    assert_eq!(mins[0], (1.0, 1.0), "full");
    for (i, m) in mins[1..3].iter().enumerate() {
        assert!(m.0 > 0.65 && m.1 > 0.99, "amortised {i}: {m:?}");
        assert!(
            m.1 > mins[3].1,
            "amortised beats a stale order: {m:?} {:?}",
            mins[3]
        );
    }
}
