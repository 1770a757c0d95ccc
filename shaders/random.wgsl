// Random numbers: a PCG hash per call site, keyed by the particle's stream.
// Must stay bit-for-bit equal to src/ir/eval.rs (the CPU uses it to know
// lifetimes without a readback).

fn pcg(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// The stream of particle number `index` of step `step`.
fn stream_key(seed: u32, step: u32, index: u32) -> u32 {
    return pcg(pcg(pcg(index) ^ step) ^ seed);
}

// A number in [0, 1) with 24 random bits, one per call site.
fn rand01(key: u32, site: u32) -> f32 {
    let bits = pcg(key + site * 0x9E3779B9u);
    return f32(bits >> 8u) * (1.0 / 16777216.0);
}
