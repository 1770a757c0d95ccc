// Emitter shapes: where a particle is born and the shape's direction there.
// Each takes its random numbers as arguments, so the caller owns the stream.

struct SpawnPoint {
    position: vec3<f32>,
    direction: vec3<f32>,
}

// A uniformly distributed unit vector.
fn unit_vector(u: f32, v: f32) -> vec3<f32> {
    let z = 2.0 * u - 1.0;
    let phi = 6.2831855 * v;
    let rho = sqrt(max(1.0 - z * z, 0.0));
    return vec3<f32>(rho * cos(phi), rho * sin(phi), z);
}

// Two unit vectors perpendicular to n (Duff et al. 2017, branchless).
fn basis_t(n: vec3<f32>) -> vec3<f32> {
    let s = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    return vec3<f32>(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
}

fn basis_b(n: vec3<f32>) -> vec3<f32> {
    let s = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    return vec3<f32>(b, s + n.y * n.y * a, -n.y);
}

fn spawn_point(at: vec3<f32>, u: f32, v: f32) -> SpawnPoint {
    return SpawnPoint(at, unit_vector(u, v));
}

fn spawn_sphere(center: vec3<f32>, radius: f32, surface: bool, u: f32, v: f32, w: f32) -> SpawnPoint {
    let dir = unit_vector(u, v);
    let r = select(radius * pow(w, 1.0 / 3.0), radius, surface);
    return SpawnPoint(center + dir * r, dir);
}

fn spawn_box(center: vec3<f32>, half: vec3<f32>, u: f32, v: f32, w: f32) -> SpawnPoint {
    let d = half * (2.0 * vec3<f32>(u, v, w) - 1.0);
    let len = length(d);
    let dir = select(vec3<f32>(0.0, 1.0, 0.0), d / len, len > 1e-12);
    return SpawnPoint(center + d, dir);
}

fn spawn_disc(center: vec3<f32>, normal: vec3<f32>, radius: f32, u: f32, v: f32) -> SpawnPoint {
    let r = radius * sqrt(u);
    let theta = 6.2831855 * v;
    let offset = r * (cos(theta) * basis_t(normal) + sin(theta) * basis_b(normal));
    return SpawnPoint(center + offset, normal);
}

// Directions uniform over the cap of half-angle `angle` around `axis`,
// leaving from a disc of `radius` around the apex.
fn spawn_cone(apex: vec3<f32>, axis: vec3<f32>, angle: f32, radius: f32, u: f32, v: f32, w: f32, x: f32) -> SpawnPoint {
    let cos_t = 1.0 - u * (1.0 - cos(angle));
    let sin_t = sqrt(max(1.0 - cos_t * cos_t, 0.0));
    let phi = 6.2831855 * v;
    let t = basis_t(axis);
    let b = basis_b(axis);
    let dir = sin_t * cos(phi) * t + sin_t * sin(phi) * b + cos_t * axis;
    let r = radius * sqrt(w);
    let theta = 6.2831855 * x;
    let offset = r * (cos(theta) * t + sin(theta) * b);
    return SpawnPoint(apex + offset, dir);
}
