// Depth-map lookup for the update pass: the WGSL twin of the CPU lookup in
// src/depthmap/lookup.rs (same operations in the same order; the test
// tests/depthmap_lookup.rs runs both over the same baked maps). Needs
// shaders/octahedral.wgsl in front of it.
//
// Per map the update pass binds its texture (texture_2d_array<f32> for
// Float, texture_2d_array<u32> for Fixed8 and Fixed16) and one DmMap
// (src/structs.rs DmMap). A map contributes one DmSample per
// layer; combine them with dm_combine, starting from dm_none(). A sample
// with f >= DM_FAR means "outside, far" (the CPU's +inf).
//
// How generated code composes the front layer of an orthographic Fixed16
// map `m` over texture `tex` at object-space point `p` into `acc` (see
// src/runtime/bake.rs lookup_kernel_wgsl, which writes it for any maps):
//   let c = dm_ortho_coords(m, p);
//   var f = DM_FAR;
//   var s = vec2<f32>(-1.0, 0.0);
//   if c.w > 0.5 {
//       s = dm_filter(dm_gather_fixed16(tex, false, c.xy, m), c.xy, m);
//       f = dm_ortho_front(s, c.z, m);
//   }
//   if dm_takes(acc.f, f) {
//       acc = DmSample(f, select(vec3<f32>(0.0), dm_normal_fixed16(tex, false, c.xy, i32(s.y), m), f < DM_FAR));
//   }
// The normal is decoded only when a sample is taken.

const DM_FAR: f32 = 1e30;
// Must match src/depthmap/frame.rs CUBE_RANGE.
const DM_CUBE_RANGE: f32 = 2.0;
// The tunnelling guard's most samples along one step; must match
// src/depthmap/lookup.rs MAX_SUBSTEPS.
const DM_MAX_SUBSTEPS: f32 = 32.0;

struct DmMap {
    // Orthographic: T (object to map coordinates). Cube: unused.
    t: mat4x4<f32>,
    // Orthographic: direction xyz, z_scale. Cube: centre xyz, 0.
    a: vec4<f32>,
    // Orthographic: 0, 0, 0, resolution. Cube: half extents xyz, resolution.
    b: vec4<f32>,
    // The silhouette threshold (abs, rel: see BakedMap::jump), the larger
    // side of a texel in object units (Frame::texel), 0 orthographic or 1
    // cube.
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

// The unit ray from a cube's centre through p (zero at the centre), for
// the tangent-plane distance.
fn dm_cube_ray(p: vec3<f32>, m: DmMap) -> vec3<f32> {
    let d = p - m.a.xyz;
    return select(vec3<f32>(0.0), normalize(d), dot(d, d) > 0.0);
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

// The four depths around `at` (in [0, 1], or -1 for no surface), in the
// order (i0, j0), (i0 + 1, j0), (i0, j0 + 1), (i0 + 1, j0 + 1). Normals are
// decoded later, only for the texel whose sample is taken (dm_normal_*).
fn dm_gather_float(tex: texture_2d_array<f32>, layer: i32, at: vec2<f32>, m: DmMap) -> vec4<f32> {
    var out: vec4<f32>;
    for (var k = 0; k < 4; k++) {
        let w = textureLoad(tex, dm_clamp(at, k % 2, k / 2, m), layer, 0).w;
        out[k] = select(-1.0, w, w >= 0.0);
    }
    return out;
}

fn dm_gather_fixed8(tex: texture_2d_array<u32>, layer: i32, at: vec2<f32>, m: DmMap) -> vec4<f32> {
    var out: vec4<f32>;
    for (var k = 0; k < 4; k++) {
        let v = textureLoad(tex, dm_clamp(at, k % 2, k / 2, m), layer, 0);
        out[k] = dm_depth(v.z | (v.w << 8u));
    }
    return out;
}

fn dm_gather_fixed16(tex: texture_2d_array<u32>, back: bool, at: vec2<f32>, m: DmMap) -> vec4<f32> {
    var out: vec4<f32>;
    for (var k = 0; k < 4; k++) {
        let v = textureLoad(tex, dm_clamp(at, k % 2, k / 2, m), 0, 0);
        out[k] = dm_depth(select(v.x, v.z, back));
    }
    return out;
}

struct DmPair {
    front: vec4<f32>,
    back: vec4<f32>,
}

// Both layers of a Fixed16 map from one set of four loads.
fn dm_gather_fixed16_both(tex: texture_2d_array<u32>, at: vec2<f32>, m: DmMap) -> DmPair {
    var out: DmPair;
    for (var k = 0; k < 4; k++) {
        let v = textureLoad(tex, dm_clamp(at, k % 2, k / 2, m), 0, 0);
        out.front[k] = dm_depth(v.x);
        out.back[k] = dm_depth(v.z);
    }
    return out;
}

// The normal of texel k (0..4, as dm_gather_*) of the quad around `at`.
fn dm_normal_float(tex: texture_2d_array<f32>, layer: i32, at: vec2<f32>, k: i32, m: DmMap) -> vec3<f32> {
    return textureLoad(tex, dm_clamp(at, k % 2, k / 2, m), layer, 0).xyz;
}

fn dm_normal_fixed8(tex: texture_2d_array<u32>, layer: i32, at: vec2<f32>, k: i32, m: DmMap) -> vec3<f32> {
    let v = textureLoad(tex, dm_clamp(at, k % 2, k / 2, m), layer, 0);
    return oct_decode(v.x | (v.y << 8u), 8u);
}

fn dm_normal_fixed16(tex: texture_2d_array<u32>, back: bool, at: vec2<f32>, k: i32, m: DmMap) -> vec3<f32> {
    let v = textureLoad(tex, dm_clamp(at, k % 2, k / 2, m), 0, 0);
    return oct_decode(select(v.y, v.w, back), 8u);
}

// (depth, texel): the bilinear depth where all four saw the surface and
// their depths differ by no more than the silhouette threshold (texel: the
// nearest), else the nearest texel that saw it; depth -1 where none did.
fn dm_filter(d: vec4<f32>, at: vec2<f32>, m: DmMap) -> vec2<f32> {
    let t = at - floor(at);
    let nearest = select(0, 1, t.x >= 0.5) + select(0, 2, t.y >= 0.5);
    let lo = min(min(d.x, d.y), min(d.z, d.w));
    let hi = max(max(d.x, d.y), max(d.z, d.w));
    if lo >= 0.0 && hi - lo <= m.c.x + m.c.y * max(hi, 0.5) {
        let top = d.x + (d.y - d.x) * t.x;
        let bottom = d.z + (d.w - d.z) * t.x;
        return vec2<f32>(top + (bottom - top) * t.y, f32(nearest));
    }
    if d[nearest] >= 0.0 {
        return vec2<f32>(d[nearest], f32(nearest));
    }
    var best = -1;
    var best_d = 1e30;
    for (var k = 0; k < 4; k++) {
        let c = vec2<f32>(f32(k % 2), f32(k / 2));
        let e = distance(c, t);
        if d[k] >= 0.0 && e < best_d {
            best = k;
            best_d = e;
        }
    }
    if best < 0 {
        return vec2<f32>(-1.0, 0.0);
    }
    return vec2<f32>(d[best], f32(best));
}

// Whether dm_combine would take a sample of value f over acc.
fn dm_takes(acc: f32, f: f32) -> bool {
    return (acc < 0.0 && f > acc) || (f >= 0.0 && f < acc);
}

// f of a filtered depth (s.x >= 0; s.x < 0 is "outside, far": DM_FAR).
fn dm_ortho_front(s: vec2<f32>, z: f32, m: DmMap) -> f32 {
    return select(DM_FAR, m.a.w * (s.x - z), s.x >= 0.0);
}

fn dm_ortho_back(s: vec2<f32>, z: f32, m: DmMap) -> f32 {
    return select(DM_FAR, m.a.w * (z - s.x), s.x >= 0.0);
}

fn dm_cube_f(s: vec2<f32>, k: DmCube, m: DmMap) -> f32 {
    return select(DM_FAR, (1.0 - s.x * DM_CUBE_RANGE / length(k.q)) * length(m.b.xyz * k.q), s.x >= 0.0);
}

// The tunnelling guard (generated per mesh collider in the update pass):
// the part of the step a -> b inside the box [lo, hi] as (t0, t1) along
// it, t0 > t1 where the step misses the box.
fn dm_clip(a: vec3<f32>, b: vec3<f32>, lo: vec3<f32>, hi: vec3<f32>) -> vec2<f32> {
    let d = b - a;
    var t = vec2<f32>(0.0, 1.0);
    for (var k = 0; k < 3; k++) {
        if abs(d[k]) < 1e-20 {
            if a[k] < lo[k] || a[k] > hi[k] {
                return vec2<f32>(1.0, 0.0);
            }
        } else {
            let u = (lo[k] - a[k]) / d[k];
            let v = (hi[k] - a[k]) / d[k];
            t = vec2<f32>(max(t.x, min(u, v)), min(t.y, max(u, v)));
        }
    }
    return t;
}

// How many evenly spaced samples a stretch of `len` gets at `spacing`:
// at least one (the end), at most DM_MAX_SUBSTEPS.
fn dm_substeps(len: f32, spacing: f32) -> u32 {
    return u32(clamp(ceil(len / spacing), 1.0, DM_MAX_SUBSTEPS));
}

// The part of the step a -> b (object space) inside map m's box, padded by
// `pad` object units: the orthographic P' in [-1, 1]^2 x [0, 1], the cube's
// padded bounds P' in [-1, 1]^3. A point outside every map's box is
// outside the collider (its maps hold the whole mesh with a margin).
fn dm_span(m: DmMap, a: vec3<f32>, b: vec3<f32>, pad: f32) -> vec2<f32> {
    if m.c.w > 0.5 {
        let e = pad / m.b.xyz;
        return dm_clip((a - m.a.xyz) / m.b.xyz, (b - m.a.xyz) / m.b.xyz, -1.0 - e, 1.0 + e);
    }
    let qa = (m.t * vec4<f32>(a, 1.0)).xyz;
    let qb = (m.t * vec4<f32>(b, 1.0)).xyz;
    // Rows of T have lengths 1 / half widths and 1 / z_scale.
    let rows = vec3<f32>(
        length(vec3<f32>(m.t[0].x, m.t[1].x, m.t[2].x)),
        length(vec3<f32>(m.t[0].y, m.t[1].y, m.t[2].y)),
        1.0 / m.a.w,
    );
    let e = pad * rows;
    return dm_clip(qa, qb, vec3<f32>(-1.0, -1.0, 0.0) - e, vec3<f32>(1.0, 1.0, 1.0) + e);
}

// The smallest interval holding both spans (an empty span adds nothing).
fn dm_hull(u: vec2<f32>, v: vec2<f32>) -> vec2<f32> {
    if v.x > v.y {
        return u;
    }
    if u.x > u.y {
        return v;
    }
    return vec2<f32>(min(u.x, v.x), max(u.y, v.y));
}
