// Batcher's odd-even merge sort network over (key, slot) pairs, ascending
// by key; the pass list, the pairs and the fused dispatches are those of
// src/sort/ (network.rs, fuse.rs), which the tests compare with.
//
// sort_keys[i] and sort_order[i] are the key and the particle slot at position i of
// the network (0..n, n a power of two). A pass never swaps equal keys.

struct SortPass {
    // Global pass: its stage p and distance k. Local dispatch: the first
    // pass in the workgroup's own coordinates (p / stride, k / stride).
    p: u32,
    k: u32,
    // The network's size (a power of two); for `sort_init` and
    // `sort_sortedness`, the end of the positions they cover.
    n: u32,
    // Local dispatch: workgroup w holds base + i + stride * m, m < min(n, LOCAL).
    stride: u32,
    // Local dispatch: how many passes it runs.
    count: u32,
    // `sort_init`: the first position set to the identity.
    first: u32,
    // `sort_encode_keys`: 1 for descending order.
    descending: u32,
    pad: u32,
}

// The bindings (sort_keys, sort_order, sort_pass, sort_in_order) are the
// registry's (src/codegen/registry.rs), declared in front of this text.

// Elements per workgroup of the fused dispatch: 2 x 2048 u32 = 16 KiB.
const LOCAL: u32 = 2048u;
const THREADS: u32 = 256u;

// The key of a slot without a live particle; sorts after every live key.
const DEAD_KEY: u32 = 0xffffffffu;

// The sort key of a live particle whose key expression is f: flip all bits
// of a negative float, only the sign bit of a positive one, invert for
// descending order, and stay below DEAD_KEY.
fn sort_key(f: f32, descending: bool) -> u32 {
    let b = bitcast<u32>(f);
    var k = select(b | 0x80000000u, ~b, (b & 0x80000000u) != 0u);
    if descending {
        k = ~k;
    }
    return min(k, DEAD_KEY - 1u);
}

// Thread t's pair in pass (p, k): (lower, upper, 1), or (_, _, 0) when the
// pair would leave its block of 2p. p and k are powers of two, so the
// divisions are shifts (lavapipe has no vector integer division).
fn pair_of(p: u32, k: u32, t: u32) -> vec3<u32> {
    let lk = countTrailingZeros(k);
    if k == p {
        let x = ((t >> lk) << (lk + 1u)) | (t & (k - 1u));
        return vec3<u32>(x, x + p, 1u);
    }
    let x = (((t >> lk) << (lk + 1u)) | k) | (t & (k - 1u));
    let y = x + k;
    let block = countTrailingZeros(p) + 1u;
    return vec3<u32>(x, y, select(0u, 1u, (x >> block) == (y >> block)));
}

// One pass over the whole network, one thread per pair.
@compute @workgroup_size(256)
fn sort_global(@builtin(global_invocation_id) gid: vec3<u32>) {
    let t = gid.x;
    if t >= sort_pass.n / 2u {
        return;
    }
    let pr = pair_of(sort_pass.p, sort_pass.k, t);
    if pr.z == 0u {
        return;
    }
    let a = sort_keys[pr.x];
    let b = sort_keys[pr.y];
    if a > b {
        sort_keys[pr.x] = b;
        sort_keys[pr.y] = a;
        let s = sort_order[pr.x];
        sort_order[pr.x] = sort_order[pr.y];
        sort_order[pr.y] = s;
    }
}

var<workgroup> local_keys: array<u32, LOCAL>;
var<workgroup> local_order: array<u32, LOCAL>;

// `count` passes in workgroup memory on the elements base + i + stride * m.
@compute @workgroup_size(256)
fn sort_local(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    let l = min(sort_pass.n, LOCAL);
    let s = sort_pass.stride;
    let base = (wg.x / s) * l * s + (wg.x & (s - 1u));
    for (var m = li; m < l; m += THREADS) {
        local_keys[m] = sort_keys[base + s * m];
        local_order[m] = sort_order[base + s * m];
    }
    workgroupBarrier();
    var p = sort_pass.p;
    var k = sort_pass.k;
    for (var c = 0u; c < sort_pass.count; c++) {
        for (var t = li; t < l / 2u; t += THREADS) {
            let pr = pair_of(p, k, t);
            if pr.z == 1u {
                let a = local_keys[pr.x];
                let b = local_keys[pr.y];
                if a > b {
                    local_keys[pr.x] = b;
                    local_keys[pr.y] = a;
                    let o = local_order[pr.x];
                    local_order[pr.x] = local_order[pr.y];
                    local_order[pr.y] = o;
                }
            }
        }
        workgroupBarrier();
        if k == 1u {
            p = p * 2u;
            k = p;
        } else {
            k = k / 2u;
        }
    }
    for (var m = li; m < l; m += THREADS) {
        sort_keys[base + s * m] = local_keys[m];
        sort_order[base + s * m] = local_order[m];
    }
}

// Positions first..n get the identity order (after the network grew or
// shrank; the key pass then writes their keys).
@compute @workgroup_size(256)
fn sort_init(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = sort_pass.first + gid.x;
    if i < sort_pass.n {
        sort_order[i] = i;
    }
}

var<workgroup> compact_sum: array<u32, THREADS>;

// After the network shrank from `first` positions to `n`: positions 0..n
// take, in their old order, the slots below n that positions 0..first held
// (each slot below n is there exactly once), so the order shrinks without
// losing what the sort had done. A stable compaction in place by one
// workgroup, a chunk of THREADS positions at a time: a kept slot never moves
// to a later position, and a chunk is read before any of it is written.
@compute @workgroup_size(256)
fn sort_compact(@builtin(local_invocation_index) li: u32) {
    var base = 0u;
    for (var start = 0u; start < sort_pass.first; start += THREADS) {
        let i = start + li;
        var slot = 0u;
        var keep = 0u;
        if i < sort_pass.first {
            slot = sort_order[i];
            keep = select(0u, 1u, slot < sort_pass.n);
        }
        compact_sum[li] = keep;
        workgroupBarrier();
        // Inclusive prefix sum over the chunk (Hillis-Steele).
        for (var d = 1u; d < THREADS; d = d << 1u) {
            var add = 0u;
            if li >= d {
                add = compact_sum[li - d];
            }
            workgroupBarrier();
            compact_sum[li] += add;
            workgroupBarrier();
        }
        let before = compact_sum[li] - keep;
        let total = compact_sum[THREADS - 1u];
        workgroupBarrier();
        if keep == 1u {
            sort_order[base + before] = slot;
        }
        base += total;
    }
}

// sort_keys[i] for i < n holds the bits of an f32; replace them by its sort key
// (tests and benchmarks; a key pass calls sort_key itself).
@compute @workgroup_size(256)
fn sort_encode_keys(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i < sort_pass.n {
        sort_keys[i] = sort_key(bitcast<f32>(sort_keys[i]), sort_pass.descending != 0u);
    }
}

var<workgroup> group_in_order: atomic<u32>;

// in_order[0] += the adjacent pairs i, i + 1 < n with sort_keys[i] <= sort_keys[i + 1].
@compute @workgroup_size(256)
fn sort_sortedness(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    let i = gid.x;
    if i + 1u < sort_pass.n && sort_keys[i] <= sort_keys[i + 1u] {
        atomicAdd(&group_in_order, 1u);
    }
    workgroupBarrier();
    if li == 0u {
        atomicAdd(&sort_in_order[0], atomicLoad(&group_in_order));
    }
}
