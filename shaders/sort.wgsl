// Batcher's odd-even merge sort network over (key, slot) pairs, ascending
// by key; the pass list, the pairs and the fused dispatches are those of
// src/sort/ (network.rs, fuse.rs), which the tests compare with.
//
// keys[i] and order[i] are the key and the particle slot at position i of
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
    _pad: u32,
}

@group(0) @binding(0) var<storage, read_write> keys: array<u32>;
@group(0) @binding(1) var<storage, read_write> order: array<u32>;
@group(0) @binding(2) var<uniform> sp: SortPass;
@group(0) @binding(3) var<storage, read_write> in_order: array<atomic<u32>>;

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
    if t >= sp.n / 2u {
        return;
    }
    let pr = pair_of(sp.p, sp.k, t);
    if pr.z == 0u {
        return;
    }
    let a = keys[pr.x];
    let b = keys[pr.y];
    if a > b {
        keys[pr.x] = b;
        keys[pr.y] = a;
        let s = order[pr.x];
        order[pr.x] = order[pr.y];
        order[pr.y] = s;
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
    let l = min(sp.n, LOCAL);
    let s = sp.stride;
    let base = (wg.x / s) * l * s + (wg.x & (s - 1u));
    for (var m = li; m < l; m += THREADS) {
        local_keys[m] = keys[base + s * m];
        local_order[m] = order[base + s * m];
    }
    workgroupBarrier();
    var p = sp.p;
    var k = sp.k;
    for (var c = 0u; c < sp.count; c++) {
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
        keys[base + s * m] = local_keys[m];
        order[base + s * m] = local_order[m];
    }
}

// Positions first..n get the identity order (after the network grew or
// shrank; the key pass then writes their keys).
@compute @workgroup_size(256)
fn sort_init(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = sp.first + gid.x;
    if i < sp.n {
        order[i] = i;
    }
}

// keys[i] for i < n holds the bits of an f32; replace them by its sort key
// (tests and benchmarks; a key pass calls sort_key itself).
@compute @workgroup_size(256)
fn sort_encode_keys(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i < sp.n {
        keys[i] = sort_key(bitcast<f32>(keys[i]), sp.descending != 0u);
    }
}

var<workgroup> group_in_order: atomic<u32>;

// in_order[0] += the adjacent pairs i, i + 1 < n with keys[i] <= keys[i + 1].
@compute @workgroup_size(256)
fn sort_sortedness(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    let i = gid.x;
    if i + 1u < sp.n && keys[i] <= keys[i + 1u] {
        atomicAdd(&group_in_order, 1u);
    }
    workgroupBarrier();
    if li == 0u {
        atomicAdd(&in_order[0], atomicLoad(&group_in_order));
    }
}
