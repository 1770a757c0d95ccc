// Octahedral (L1) unit-vector codes: the WGSL twin of src/depthmap/octahedral.rs.
// `bits` is the number of bits per component (8, 10 or 12); a code holds x in
// the low `bits` bits and y above them. Same operations, same order as the
// Rust version; tests/depthmap_octahedral.rs compares the two bit for bit.

fn oct_sign_not_zero(v: f32) -> f32 {
    return select(-1.0, 1.0, v >= 0.0);
}

fn oct_round_half_away(v: f32) -> f32 {
    return oct_sign_not_zero(v) * floor(abs(v) + 0.5);
}

fn oct_max_q(bits: u32) -> f32 {
    return f32((1u << (bits - 1u)) - 1u);
}

fn oct_to_square(n: vec3<f32>) -> vec2<f32> {
    let l1 = abs(n.x) + abs(n.y) + abs(n.z);
    let p = vec2<f32>(n.x / l1, n.y / l1);
    if n.z < 0.0 {
        return vec2<f32>(
            (1.0 - abs(p.y)) * oct_sign_not_zero(p.x),
            (1.0 - abs(p.x)) * oct_sign_not_zero(p.y),
        );
    }
    return p;
}

fn oct_from_square(e: vec2<f32>) -> vec3<f32> {
    let z = 1.0 - abs(e.x) - abs(e.y);
    var x = e.x;
    var y = e.y;
    if z < 0.0 {
        x = (1.0 - abs(e.y)) * oct_sign_not_zero(e.x);
        y = (1.0 - abs(e.x)) * oct_sign_not_zero(e.y);
    }
    return normalize(vec3<f32>(x, y, z));
}

fn oct_pack(qx: f32, qy: f32, bits: u32) -> u32 {
    let m = oct_max_q(bits);
    return u32(qx + m) | (u32(qy + m) << bits);
}

fn oct_unpack(code: u32, bits: u32) -> vec2<f32> {
    let m = oct_max_q(bits);
    let mask = (1u << bits) - 1u;
    let qx = f32(code & mask) - m;
    let qy = f32((code >> bits) & mask) - m;
    return vec2<f32>(clamp(qx / m, -1.0, 1.0), clamp(qy / m, -1.0, 1.0));
}

fn oct_encode(n: vec3<f32>, bits: u32) -> u32 {
    let e = oct_to_square(n);
    let m = oct_max_q(bits);
    return oct_pack(
        oct_round_half_away(clamp(e.x, -1.0, 1.0) * m),
        oct_round_half_away(clamp(e.y, -1.0, 1.0) * m),
        bits,
    );
}

fn oct_decode(code: u32, bits: u32) -> vec3<f32> {
    return oct_from_square(oct_unpack(code, bits));
}

fn oct_encode_precise(n: vec3<f32>, bits: u32) -> u32 {
    let e = oct_to_square(n);
    let m = oct_max_q(bits);
    let fx = floor(clamp(e.x, -1.0, 1.0) * m);
    let fy = floor(clamp(e.y, -1.0, 1.0) * m);
    var best = oct_pack(fx, fy, bits);
    var best_d2 = 1e30;
    for (var k = 0u; k < 4u; k++) {
        let qx = min(fx + f32(k & 1u), m);
        let qy = min(fy + f32(k >> 1u), m);
        let code = oct_pack(qx, qy, bits);
        let r = oct_decode(code, bits) - n;
        let d2 = r.x * r.x + r.y * r.y + r.z * r.z;
        if d2 < best_d2 {
            best_d2 = d2;
            best = code;
        }
    }
    return best;
}
