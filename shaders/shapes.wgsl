// Signed distances of analytic colliders and volumes: xyz is the outward
// unit normal, w the distance (positive outside), as the paper's f(P).

fn sd_plane(p: vec3<f32>, n: vec3<f32>, offset: f32) -> vec4<f32> {
    return vec4<f32>(n, dot(p, n) - offset);
}

fn sd_sphere(p: vec3<f32>, center: vec3<f32>, radius: f32) -> vec4<f32> {
    let d = p - center;
    let len = length(d);
    // At the exact centre any direction is a normal; pick +y.
    let n = select(vec3<f32>(0.0, 1.0, 0.0), d / len, len > 1e-12);
    return vec4<f32>(n, len - radius);
}

// Exact box distance; the normal is the distance's gradient.
fn sd_box(p: vec3<f32>, center: vec3<f32>, half: vec3<f32>) -> vec4<f32> {
    let d = p - center;
    let q = abs(d) - half;
    let outside = max(q, vec3<f32>(0.0));
    let out_len = length(outside);
    if (out_len > 0.0) {
        return vec4<f32>(sign(d) * outside / out_len, out_len);
    }
    // Inside: the nearest face is the largest (least negative) q. On a
    // centre plane sign() is 0, so pick the positive side there.
    let s = select(vec3<f32>(1.0), sign(d), d != vec3<f32>(0.0));
    if (q.x >= q.y && q.x >= q.z) {
        return vec4<f32>(s.x, 0.0, 0.0, q.x);
    }
    if (q.y >= q.z) {
        return vec4<f32>(0.0, s.y, 0.0, q.y);
    }
    return vec4<f32>(0.0, 0.0, s.z, q.z);
}

// The same distance seen from inside a container: f > 0 inside.
fn inverted(hit: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(-hit.xyz, -hit.w);
}
