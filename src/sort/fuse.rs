//! Fusing passes into workgroup-memory dispatches.
//!
//! A dispatch can run several passes in workgroup memory when each
//! workgroup holds a set of `L` elements that no pair of those passes
//! leaves. For the bitonic network such sets are aligned blocks; for the
//! odd-even merge network they are not: a pass with `k < p` pairs `x` with
//! `x + k` for `x mod 2k` in `[k, 2k)`, and the pair `(p - k, p)` of every
//! block of 2p straddles the middle of that block. The only cuts no pair of
//! pass `(p, k)` crosses are at `b = k (mod 2k)` and `b = 0 (mod 2p)`, and
//! no cut other than `0 (mod 2p)` is allowed for two different distances at
//! once: the tail of a stage with `2p > L` (distances `<= L/2`) cannot run
//! in blocks of `L` of any alignment or offset. (Its pairs even chain the
//! whole block of 2p together.)
//!
//! What does fuse: pass `(p, k)` only compares indices in the same residue
//! class modulo `k` inside one block of 2p, so for a stride `s` dividing
//! every distance of a run, the run acts separately on each class
//! `{base + i + s*m}` of a block. Hence two kinds of local dispatch, both
//! "workgroup `w` holds elements `base(w) + i(w) + s*m`, `m < L`", on
//! which the passes act as passes `(p/s, k/s)` of a network of `L`:
//!
//! - stride 1: all stages with `2p <= L`, in contiguous blocks of `L`;
//! - stride `s = 2p/L` for a stage with `2p > L`: its head, the passes
//!   with `k >= s` (p, p/2, ..., 2p/L: log2(L) passes), each workgroup one
//!   residue class mod `s` of one block of 2p (strided loads).
//!
//! The rest of such a stage (`k < 2p/L`) runs one global pass each. At
//! 2^20 keys and `L = 2^11`: 1 dispatch for the 66 passes of stages 1 to
//! 2^10, then per stage 2^s (s = 11..19) one fused head of 11 passes and
//! s - 10 global passes: 1 + 9 + 45 = 55 dispatches, the brief's count, but
//! with the heads of the large stages fused instead of their tails.

use std::ops::Range;

use super::network::{Pass, pass_at, pass_count, run_pass};

/// Elements one workgroup holds: 2^11 (key, slot) pairs are 16 KiB of
/// workgroup memory, WebGPU's default limit.
pub const LOCAL: u32 = 2048;

/// The `local` argument for no fused dispatches at all: every pass its own
/// global dispatch. On lavapipe (CPU) that is the faster choice: there a
/// pass in workgroup memory costs 2 to 4 times a global pass (measured at
/// 2^20, see [`crate::runtime::sort`]), as caches already keep a global pass
/// cheap and fusion only saves memory traffic.
pub const UNFUSED: u32 = 0;

/// One dispatch of a sort: passes of the network, by index in
/// [`super::passes`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Dispatch {
    /// One pass over the whole range, one thread per pair.
    Global {
        /// The pass's index.
        pass: u32,
    },
    /// Passes `first .. first + count` in workgroup memory, each workgroup
    /// holding the `min(L, n)` elements `base + i + stride * m`.
    Local {
        /// The index of the first pass.
        first: u32,
        /// How many consecutive passes.
        count: u32,
        /// The distance between a workgroup's elements (1: contiguous).
        stride: u32,
    },
}

impl Dispatch {
    /// The pass indices this dispatch runs.
    pub fn passes(self) -> Range<u32> {
        match self {
            Dispatch::Global { pass } => pass..pass + 1,
            Dispatch::Local { first, count, .. } => first..first + count,
        }
    }

    /// The first pass in the workgroup's own coordinates `m`: `(p/s, k/s)`.
    pub fn local_first(self) -> Pass {
        match self {
            Dispatch::Global { pass } => pass_at(pass),
            Dispatch::Local { first, stride, .. } => {
                let pass = pass_at(first);
                Pass {
                    p: pass.p / stride,
                    k: pass.k / stride,
                }
            }
        }
    }
}

/// The workgroup size in elements for `n` keys: `min(local, n)`.
pub fn local_size(n: u32, local: u32) -> u32 {
    local.min(n).max(1)
}

/// The stride of the local dispatch that can run `pass`, if any.
pub fn stride(n: u32, local: u32, pass: Pass) -> Option<u32> {
    let l = local_size(n, local);
    if 2 * pass.p <= l {
        return Some(1);
    }
    let s = 2 * pass.p / l;
    (pass.k >= s).then_some(s)
}

/// Passes `range` for `n` keys as dispatches: runs of passes with the same
/// stride become one local dispatch, the rest global ones ([`UNFUSED`]:
/// all global).
pub fn dispatches_for(n: u32, local: u32, range: Range<u32>) -> Vec<Dispatch> {
    if local == UNFUSED {
        return range.map(|pass| Dispatch::Global { pass }).collect();
    }
    assert!(local.is_power_of_two() && local >= 2, "local size {local}");
    let mut out: Vec<Dispatch> = Vec::new();
    for i in range {
        match (stride(n, local, pass_at(i)), out.last_mut()) {
            (
                Some(s),
                Some(Dispatch::Local {
                    first,
                    count,
                    stride,
                }),
            ) if *stride == s && *first + *count == i => *count += 1,
            (Some(s), _) => out.push(Dispatch::Local {
                first: i,
                count: 1,
                stride: s,
            }),
            (None, _) => out.push(Dispatch::Global { pass: i }),
        }
    }
    out
}

/// The whole network for `n` keys as dispatches.
pub fn dispatches(n: u32, local: u32) -> Vec<Dispatch> {
    dispatches_for(n, local, 0..pass_count(n))
}

/// Runs one dispatch on the CPU the way the GPU does: each workgroup
/// gathers its elements, runs the passes on them in local coordinates and
/// scatters them back.
pub fn run_dispatch(pairs: &mut [(u32, u32)], local: u32, d: Dispatch) {
    let n = pairs.len() as u32;
    match d {
        Dispatch::Global { pass } => run_pass(pairs, pass_at(pass)),
        Dispatch::Local { count, stride, .. } => {
            let l = local_size(n, local);
            let mut buf = vec![(0, 0); l as usize];
            for w in 0..n / l {
                let base = (w / stride) * l * stride + w % stride;
                for m in 0..l {
                    buf[m as usize] = pairs[(base + stride * m) as usize];
                }
                let mut pass = d.local_first();
                for _ in 0..count {
                    run_pass(&mut buf, pass);
                    pass = next_pass(pass);
                }
                for m in 0..l {
                    pairs[(base + stride * m) as usize] = buf[m as usize];
                }
            }
        }
    }
}

/// The pass after `pass` in the network's order.
pub fn next_pass(pass: Pass) -> Pass {
    if pass.k == 1 {
        Pass {
            p: pass.p * 2,
            k: pass.p * 2,
        }
    } else {
        Pass {
            p: pass.p,
            k: pass.k / 2,
        }
    }
}
