// Depth-map lookup for the update pass: the WGSL twin of the CPU lookup in
// src/depthmap/lookup.rs (same operations in the same order; the test
// tests/depthmap_lookup.rs runs both over the same baked maps). Needs
// shaders/octahedral.wgsl in front of it.
//
// Per map the update pass binds its texture (texture_2d_array<f32> for
// Float, texture_2d_array<u32> for Fixed8 and Fixed16) and one DmMap
// (src/depthmap/lookup.rs MapUniform). A map contributes one DmSample per
// layer; combine them with dm_combine, starting from dm_none(). A sample
// with f >= DM_FAR means "outside, far" (the CPU's +inf).
//
// How the generated code composes one orthographic Fixed16 front+back map
// `m` over texture `tex` at object-space point `p`:
//   let c = dm_ortho_coords(m, p);
//   var front = dm_outside(); var back = dm_outside();
//   if c.w > 0.5 {
//       front = dm_ortho_front(dm_filter(dm_gather_fixed16(tex, false, c.xy, m), c.xy, m), c.z, m);
//       back  = dm_ortho_back(dm_filter(dm_gather_fixed16(tex, true, c.xy, m), c.xy, m), c.z, m);
//   }
// and a cube over `tex`: let k = dm_cube_coords(m, p);
//   dm_cube_f(dm_filter(dm_gather_fixed8(tex, k.face, k.at, m), k.at, m), k, m)

const DM_FAR: f32 = 1e30;
// Must match src/depthmap/frame.rs CUBE_RANGE.
const DM_CUBE_RANGE: f32 = 2.0;

struct DmMap {
    // Orthographic: T (object to map coordinates). Cube: unused.
    t: mat4x4<f32>,
    // Orthographic: direction xyz, z_scale. Cube: centre xyz, 0.
    a: vec4<f32>,
    // Orthographic: 0, 0, 0, resolution. Cube: half extents xyz, resolution.
    b: vec4<f32>,
    // The silhouette threshold (abs, rel, 0, 0): see BakedMap::jump.
    c: vec4<f32>,
}

struct DmSample {
    f: f32,
    n: vec3<f32>,
}

struct DmCube {
    face: i32,
    at: vec2<f32>,
    q: vec3<f32>,
}

fn dm_outside() -> DmSample {
    return DmSample(DM_FAR, vec3<f32>(0.0));
}

// The identity of dm_combine (the CPU's "no sample yet"): start from it.
fn dm_none() -> DmSample {
    return DmSample(-DM_FAR, vec3<f32>(0.0));
}

// The paper's rule, incrementally: take s when (acc.f < 0 and s.f > acc.f)
// or (s.f >= 0 and s.f < acc.f).
fn dm_combine(acc: DmSample, s: DmSample) -> DmSample {
    if (acc.f < 0.0 && s.f > acc.f) || (s.f >= 0.0 && s.f < acc.f) {
        return s;
    }
    return acc;
}

// The tangent-plane distance: f |n . ray| (ray: the map's direction, or
// normalize(p - centre) for a cube).
fn dm_tangent_plane(s: DmSample, ray: vec3<f32>) -> DmSample {
    if s.f >= DM_FAR {
        return s;
    }
    return DmSample(s.f * abs(dot(s.n, ray)), s.n);
}

fn dm_depth(code: u32) -> f32 {
    if code == 0u {
        return -1.0;
    }
    return f32(code - 1u) / 65534.0;
}

// (texel x, texel y, P'.z, 1 inside the footprint else 0).
fn dm_ortho_coords(m: DmMap, p: vec3<f32>) -> vec4<f32> {
    let q = (m.t * vec4<f32>(p, 1.0)).xyz;
    let r = m.b.w;
    let inside = abs(q.x) <= 1.0 && abs(q.y) <= 1.0;
    let at = vec2<f32>((q.x + 1.0) * 0.5 * r - 0.5, (1.0 - q.y) * 0.5 * r - 0.5);
    return vec4<f32>(at, q.z, select(0.0, 1.0, inside));
}

fn dm_cube_coords(m: DmMap, p: vec3<f32>) -> DmCube {
    var q = (p - m.a.xyz) / m.b.xyz;
    if dot(q, q) == 0.0 {
        q = vec3<f32>(1e-6, 0.0, 0.0);
    }
    let a = abs(q);
    var axis = 2;
    if a.x >= a.y && a.x >= a.z {
        axis = 0;
    } else if a.y >= a.z {
        axis = 1;
    }
    let w = a[axis];
    let face = 2 * axis + select(0, 1, q[axis] < 0.0);
    let u = q[(axis + 1) % 3] / w;
    let v = q[(axis + 2) % 3] / w;
    let r = m.b.w;
    return DmCube(face, vec2<f32>((u + 1.0) * 0.5 * r - 0.5, (1.0 - v) * 0.5 * r - 0.5), q);
}

fn dm_clamp(at: vec2<f32>, di: i32, dj: i32, m: DmMap) -> vec2<i32> {
    let r = i32(m.b.w);
    let i = i32(floor(at.x)) + di;
    let j = i32(floor(at.y)) + dj;
    return vec2<i32>(clamp(i, 0, r - 1), clamp(j, 0, r - 1));
}

// Each texel decoded as (normal xyz, depth in [0, 1] or -1 for no surface),
// in the order (i0, j0), (i0 + 1, j0), (i0, j0 + 1), (i0 + 1, j0 + 1).
fn dm_gather_float(tex: texture_2d_array<f32>, layer: i32, at: vec2<f32>, m: DmMap) -> array<vec4<f32>, 4> {
    var out: array<vec4<f32>, 4>;
    for (var k = 0; k < 4; k++) {
        let v = textureLoad(tex, dm_clamp(at, k % 2, k / 2, m), layer, 0);
        out[k] = vec4<f32>(v.xyz, select(-1.0, v.w, v.w >= 0.0));
    }
    return out;
}

fn dm_gather_fixed8(tex: texture_2d_array<u32>, layer: i32, at: vec2<f32>, m: DmMap) -> array<vec4<f32>, 4> {
    var out: array<vec4<f32>, 4>;
    for (var k = 0; k < 4; k++) {
        let v = textureLoad(tex, dm_clamp(at, k % 2, k / 2, m), layer, 0);
        out[k] = vec4<f32>(oct_decode(v.x | (v.y << 8u), 8u), dm_depth(v.z | (v.w << 8u)));
    }
    return out;
}

fn dm_gather_fixed16(tex: texture_2d_array<u32>, back: bool, at: vec2<f32>, m: DmMap) -> array<vec4<f32>, 4> {
    var out: array<vec4<f32>, 4>;
    for (var k = 0; k < 4; k++) {
        let v = textureLoad(tex, dm_clamp(at, k % 2, k / 2, m), 0, 0);
        if back {
            out[k] = vec4<f32>(oct_decode(v.w, 8u), dm_depth(v.z));
        } else {
            out[k] = vec4<f32>(oct_decode(v.y, 8u), dm_depth(v.x));
        }
    }
    return out;
}

// Bilinear depth where all four saw the surface and their depths differ
// by no more than the silhouette threshold; else the nearest texel that
// saw it; depth -1 where none did. The normal is the nearest texel's.
fn dm_filter(q: array<vec4<f32>, 4>, at: vec2<f32>, m: DmMap) -> vec4<f32> {
    let t = at - floor(at);
    let nearest = select(0, 1, t.x >= 0.5) + select(0, 2, t.y >= 0.5);
    var lo = 1e30;
    var hi = -1e30;
    var all = true;
    for (var k = 0; k < 4; k++) {
        all = all && q[k].w >= 0.0;
        lo = min(lo, q[k].w);
        hi = max(hi, q[k].w);
    }
    if all && hi - lo <= m.c.x + m.c.y * max(hi, 0.5) {
        let top = q[0].w + (q[1].w - q[0].w) * t.x;
        let bottom = q[2].w + (q[3].w - q[2].w) * t.x;
        return vec4<f32>(q[nearest].xyz, top + (bottom - top) * t.y);
    }
    if q[nearest].w >= 0.0 {
        return q[nearest];
    }
    var best = -1;
    var best_d = 1e30;
    for (var k = 0; k < 4; k++) {
        let c = vec2<f32>(f32(k % 2), f32(k / 2));
        let d = distance(c, t);
        if q[k].w >= 0.0 && d < best_d {
            best = k;
            best_d = d;
        }
    }
    if best < 0 {
        return vec4<f32>(0.0, 0.0, 0.0, -1.0);
    }
    return q[best];
}

fn dm_ortho_front(s: vec4<f32>, z: f32, m: DmMap) -> DmSample {
    if s.w < 0.0 {
        return dm_outside();
    }
    return DmSample(m.a.w * (s.w - z), s.xyz);
}

fn dm_ortho_back(s: vec4<f32>, z: f32, m: DmMap) -> DmSample {
    if s.w < 0.0 {
        return dm_outside();
    }
    return DmSample(m.a.w * (z - s.w), s.xyz);
}

fn dm_cube_f(s: vec4<f32>, k: DmCube, m: DmMap) -> DmSample {
    if s.w < 0.0 {
        return dm_outside();
    }
    return DmSample((1.0 - s.w * DM_CUBE_RANGE / length(k.q)) * length(m.b.xyz * k.q), s.xyz);
}
