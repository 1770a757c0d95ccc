//! Batcher's odd-even merge sort network for n = 2^k keys as a list of
//! passes, each a set of independent compare-exchanges.
//!
//! Stage p = 1, 2, 4, ..., n/2 merges sorted runs of length p into runs of
//! length 2p; its passes have compare distances k = p, p/2, ..., 1. So a
//! network of 2^k keys has k(k+1)/2 passes (210 for 2^20). Within a pass:
//!
//! - k = p: index x with x mod 2p < p compares with x + p;
//! - k < p: index x with x mod 2k in [k, 2k) compares with x + k, when both
//!   lie in the same aligned block of 2p.
//!
//! The lower index of a pair always receives the smaller key (the network
//! sorts ascending; descending order is in the key, see
//! [`super::keys`]). Equal keys are never swapped, so the GPU and the CPU
//! give the same slots, not only the same keys.

/// One pass: stage `p` (the length of the runs it merges) and compare
/// distance `k` (a power of two, `1 <= k <= p`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Pass {
    /// The stage: the length of the sorted runs it merges.
    pub p: u32,
    /// The compare distance.
    pub k: u32,
}

/// log2 of a power of two `n >= 1`.
fn log2(n: u32) -> u32 {
    debug_assert!(n.is_power_of_two());
    n.trailing_zeros()
}

/// Passes of the network for `n` keys (`n` a power of two): k(k+1)/2.
pub fn pass_count(n: u32) -> u32 {
    let k = log2(n.max(1));
    k * (k + 1) / 2
}

/// Every pass for `n` keys, in order.
pub fn passes(n: u32) -> Vec<Pass> {
    let mut out = Vec::with_capacity(pass_count(n) as usize);
    let mut p = 1;
    while p < n {
        let mut k = p;
        while k >= 1 {
            out.push(Pass { p, k });
            k /= 2;
        }
        p *= 2;
    }
    out
}

/// Pass number `index` (`< pass_count(n)`) without building the list.
pub fn pass_at(index: u32) -> Pass {
    // Stage s (p = 2^s) starts at pass s(s+1)/2 and has s + 1 passes.
    let mut s = 0;
    while (s + 1) * (s + 2) / 2 <= index {
        s += 1;
    }
    let within = index - s * (s + 1) / 2;
    Pass {
        p: 1 << s,
        k: 1 << (s - within),
    }
}

impl Pass {
    /// Pairs a pass dispatches one thread for: `n / 2` (some are idle when
    /// `k < p`, see [`Pass::pair`]).
    pub fn threads(n: u32) -> u32 {
        n / 2
    }

    /// The compare-exchange of thread `t` (`t < n / 2`): `(lower, upper)`,
    /// the lower index receiving the smaller key; `None` for the threads
    /// whose pair would leave its block of 2p (only when `k < p`).
    pub fn pair(self, t: u32) -> Option<(u32, u32)> {
        let Pass { p, k } = self;
        if k == p {
            let x = (t / p) * 2 * p + t % p;
            Some((x, x + p))
        } else {
            // The t-th index whose bit k is set, paired with x + k.
            let x = (t / k) * 2 * k + k + t % k;
            let y = x + k;
            (x / (2 * p) == y / (2 * p)).then_some((x, y))
        }
    }

    /// Whom `x` compares with in this pass, and whether `x` receives the
    /// smaller key of the two; `None` when it sits this pass out.
    pub fn partner(self, x: u32) -> Option<(u32, bool)> {
        let Pass { p, k } = self;
        let r = x % (2 * p);
        if k == p {
            return Some(if r < p { (x + p, true) } else { (x - p, false) });
        }
        if (x / k) % 2 == 1 {
            (r + k < 2 * p).then_some((x + k, true))
        } else {
            (r >= k).then(|| (x - k, false))
        }
    }
}

/// One compare-exchange on (key, slot) pairs: the lower index gets the
/// smaller key; equal keys stay.
fn exchange(pairs: &mut [(u32, u32)], lo: usize, hi: usize) {
    if pairs[lo].0 > pairs[hi].0 {
        pairs.swap(lo, hi);
    }
}

/// Runs one pass over `pairs` (its length a power of two).
pub fn run_pass(pairs: &mut [(u32, u32)], pass: Pass) {
    let n = pairs.len() as u32;
    for t in 0..Pass::threads(n) {
        if let Some((lo, hi)) = pass.pair(t) {
            exchange(pairs, lo as usize, hi as usize);
        }
    }
}

/// Runs passes `range` of the network over `pairs`.
pub fn run_passes(pairs: &mut [(u32, u32)], range: std::ops::Range<u32>) {
    for i in range {
        run_pass(pairs, pass_at(i));
    }
}

/// The whole network over (key, slot) pairs, `pairs.len()` a power of two
/// (pad with [`super::DEAD`] keys first; [`super::padded`] gives the size).
pub fn sort_pairs(pairs: &mut [(u32, u32)]) {
    for pass in passes(pairs.len() as u32) {
        run_pass(pairs, pass);
    }
}

/// The fraction of adjacent pairs in order (`keys[i] <= keys[i + 1]`);
/// 1 for fewer than two keys.
pub fn sortedness(keys: &[u32]) -> f64 {
    if keys.len() < 2 {
        return 1.0;
    }
    let ordered = keys.windows(2).filter(|w| w[0] <= w[1]).count();
    ordered as f64 / (keys.len() - 1) as f64
}

/// Pairs `i < j` with `keys[i] > keys[j]` (merge sort, O(n log n)). Every
/// compare-exchange that swaps removes at least one, so unlike
/// [`sortedness`] this never grows from pass to pass.
pub fn inversions(keys: &[u32]) -> u64 {
    fn count(v: &mut [u32], tmp: &mut Vec<u32>) -> u64 {
        let n = v.len();
        if n < 2 {
            return 0;
        }
        let (a, b) = v.split_at_mut(n / 2);
        let mut c = count(a, tmp) + count(b, tmp);
        tmp.clear();
        let (mut i, mut j) = (0, 0);
        while i < a.len() && j < b.len() {
            if a[i] <= b[j] {
                tmp.push(a[i]);
                i += 1;
            } else {
                tmp.push(b[j]);
                c += (a.len() - i) as u64;
                j += 1;
            }
        }
        tmp.extend_from_slice(&a[i..]);
        tmp.extend_from_slice(&b[j..]);
        v.copy_from_slice(tmp);
        c
    }
    let mut v = keys.to_vec();
    count(&mut v, &mut Vec::with_capacity(keys.len()))
}
