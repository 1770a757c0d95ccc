// Births on a triangle mesh (`Spawn(shape: Mesh(..))`). `spawn_meshes`
// holds every mesh emitter's triangles, three vec4s each (the corners in
// emitter space); the first's w is the triangle's cumulative share of the
// mesh's area, 1 at the last. Needs spawn.wgsl and random.wgsl.

fn spawn_mesh_corner(base: u32, triangle: u32, k: u32) -> vec3<f32> {
    return spawn_meshes[base + triangle * 3u + k].xyz;
}

// On the surface, uniform by area: the triangle whose share first reaches
// `u` (a binary search), then a point uniform in it (the unit square
// folded onto the triangle); `direction` is the triangle's normal.
fn spawn_mesh_surface(base: u32, count: u32, u: f32, v: f32, w: f32) -> SpawnPoint {
    var lo = 0u;
    var hi = count - 1u;
    while (lo < hi) {
        let mid = (lo + hi) / 2u;
        if (spawn_meshes[base + mid * 3u].w < u) {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    let a = spawn_mesh_corner(base, lo, 0u);
    let b = spawn_mesh_corner(base, lo, 1u);
    let c = spawn_mesh_corner(base, lo, 2u);
    var s = v;
    var t = w;
    if (s + t > 1.0) {
        s = 1.0 - s;
        t = 1.0 - t;
    }
    let n = cross(b - a, c - a);
    return SpawnPoint(a + (b - a) * s + (c - a) * t, n / max(length(n), 1e-30));
}

// Whether `p` is inside the closed mesh: the crossings of a ray from `p`
// (Moller-Trumbore against every triangle), odd inside. The ray's
// direction is skew to the axes, so it rarely grazes an edge of an
// axis-aligned mesh.
fn spawn_mesh_inside(base: u32, count: u32, p: vec3<f32>) -> bool {
    let d = vec3<f32>(0.8727, 0.3119, 0.3755);
    var crossings = 0u;
    for (var i = 0u; i < count; i++) {
        let a = spawn_mesh_corner(base, i, 0u);
        let e1 = spawn_mesh_corner(base, i, 1u) - a;
        let e2 = spawn_mesh_corner(base, i, 2u) - a;
        let h = cross(d, e2);
        let det = dot(e1, h);
        if (abs(det) < 1e-20) {
            continue;
        }
        let f = 1.0 / det;
        let s = p - a;
        let u = f * dot(s, h);
        let q = cross(s, e1);
        let v = f * dot(d, q);
        if (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && f * dot(e2, q) > 0.0) {
            crossings += 1u;
        }
    }
    return (crossings & 1u) == 1u;
}

// Inside the closed mesh, uniform by volume: points drawn in its bounds
// until one is inside (a bounded number of tries; should all miss, a
// point on the surface instead). `direction` is random.
fn spawn_mesh_volume(rng: u32, base: u32, count: u32, lo: vec3<f32>, hi: vec3<f32>) -> SpawnPoint {
    let direction = unit_vector(rand01(rng, 0x10003u), rand01(rng, 0x10004u));
    for (var k = 0u; k < 32u; k++) {
        let r = vec3<f32>(rand01(rng, 0x10010u + 3u * k), rand01(rng, 0x10011u + 3u * k), rand01(rng, 0x10012u + 3u * k));
        let p = lo + (hi - lo) * r;
        if (spawn_mesh_inside(base, count, p)) {
            return SpawnPoint(p, direction);
        }
    }
    let s = spawn_mesh_surface(base, count, rand01(rng, 0x10000u), rand01(rng, 0x10001u), rand01(rng, 0x10002u));
    return SpawnPoint(s.position, direction);
}
