// The SPH kernels of the expression language (Müller, Charypar and Gross
// 2003), h the radius, and `clamp_length`; the CPU twins are `ir::kernels`
// and `ir::eval`.

const SD_PI: f32 = 3.14159265358979;

// Density: 315 / (64 pi h^9) (h^2 - d^2)^3 within h.
fn sd_poly6(d: f32, h: f32) -> f32 {
    if (d >= h) {
        return 0.0;
    }
    let k = h * h - d * d;
    return 315.0 / (64.0 * SD_PI * pow(h, 9.0)) * k * k * k;
}

// The spiky kernel's gradient with respect to this particle's position,
// the other at `offset`: 45 / (pi h^6) (h - d)^2 offset / d.
fn sd_spiky_grad(offset: vec3<f32>, h: f32) -> vec3<f32> {
    let d = length(offset);
    if (d >= h || d <= 0.0) {
        return vec3<f32>(0.0);
    }
    return offset * (45.0 / (SD_PI * pow(h, 6.0)) * (h - d) * (h - d) / d);
}

// The viscosity kernel's Laplacian: 45 / (pi h^6) (h - d) within h.
fn sd_visc_lap(d: f32, h: f32) -> f32 {
    if (d >= h) {
        return 0.0;
    }
    return 45.0 / (SD_PI * pow(h, 6.0)) * (h - d);
}

// `v` shortened to `max` when it is longer (a flock's speed limit).
fn sd_clamp_length(v: vec3<f32>, max_len: f32) -> vec3<f32> {
    let len = length(v);
    return select(v, v * (max_len / len), len > max_len);
}
