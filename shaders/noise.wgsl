// Value noise and curl noise for Turbulence and the `noise`/`curl` functions.
// Needs random.wgsl (pcg).

fn lattice(c: vec3<i32>) -> f32 {
    let u = bitcast<vec3<u32>>(c);
    let h = pcg(u.x ^ pcg(u.y ^ pcg(u.z)));
    return f32(h >> 8u) * (2.0 / 16777216.0) - 1.0;
}

// Value noise in [-1, 1] and its gradient: xyz = gradient, w = value.
// Quintic interpolation keeps the gradient continuous, which curl needs.
fn value_noise_grad(p: vec3<f32>) -> vec4<f32> {
    let i = vec3<i32>(floor(p));
    let f = fract(p);
    let u = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    let du = 30.0 * f * f * (f * (f - 2.0) + 1.0);
    let a = lattice(i);
    let b = lattice(i + vec3<i32>(1, 0, 0));
    let c = lattice(i + vec3<i32>(0, 1, 0));
    let d = lattice(i + vec3<i32>(1, 1, 0));
    let e = lattice(i + vec3<i32>(0, 0, 1));
    let f1 = lattice(i + vec3<i32>(1, 0, 1));
    let g = lattice(i + vec3<i32>(0, 1, 1));
    let h = lattice(i + vec3<i32>(1, 1, 1));
    let k1 = b - a;
    let k2 = c - a;
    let k3 = e - a;
    let k4 = a - b - c + d;
    let k5 = a - c - e + g;
    let k6 = a - b - e + f1;
    let k7 = -a + b + c - d + e - f1 - g + h;
    let value = a + k1 * u.x + k2 * u.y + k3 * u.z + k4 * u.x * u.y + k5 * u.y * u.z
        + k6 * u.z * u.x + k7 * u.x * u.y * u.z;
    let grad = du * vec3<f32>(
        k1 + k4 * u.y + k6 * u.z + k7 * u.y * u.z,
        k2 + k5 * u.z + k4 * u.x + k7 * u.z * u.x,
        k3 + k6 * u.x + k5 * u.y + k7 * u.x * u.y,
    );
    return vec4<f32>(grad, value);
}

fn value_noise(p: vec3<f32>) -> f32 {
    return value_noise_grad(p).w;
}

// Three independent noise values (for Turbulence(noise: Value)).
fn value_noise3(p: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(
        value_noise(p),
        value_noise(p + vec3<f32>(31.416, -47.853, 12.793)),
        value_noise(p + vec3<f32>(-23.911, 17.329, 58.137)),
    );
}

// Curl of a vector potential made of three noise fields: divergence free,
// so particles swirl without bunching up.
fn curl_noise(p: vec3<f32>) -> vec3<f32> {
    let gx = value_noise_grad(p).xyz;
    let gy = value_noise_grad(p + vec3<f32>(31.416, -47.853, 12.793)).xyz;
    let gz = value_noise_grad(p + vec3<f32>(-23.911, 17.329, 58.137)).xyz;
    return vec3<f32>(gz.y - gy.z, gx.z - gz.x, gy.x - gx.y);
}
