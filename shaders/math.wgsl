// Helpers of the expression language that WGSL lacks.

fn mod_f32(x: f32, y: f32) -> f32 {
    return x - y * floor(x / y);
}

fn mod_vec2(x: vec2<f32>, y: vec2<f32>) -> vec2<f32> {
    return x - y * floor(x / y);
}

fn mod_vec3(x: vec3<f32>, y: vec3<f32>) -> vec3<f32> {
    return x - y * floor(x / y);
}

fn mod_vec4(x: vec4<f32>, y: vec4<f32>) -> vec4<f32> {
    return x - y * floor(x / y);
}

// Falloff of attractors and vortices: 1, 1/r or 1/r², softened near r = 0.
fn falloff_linear(r: f32) -> f32 {
    return 1.0 / max(r, 1e-3);
}

fn falloff_inverse_square(r: f32) -> f32 {
    return 1.0 / max(r * r, 1e-6);
}
