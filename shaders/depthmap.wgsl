// Baking a mesh into depth maps (src/runtime/bake.rs, assembled by
// src/codegen/bake.rs). Prepended with shaders/octahedral.wgsl. One draw per map layer: the runtime sets the
// depth test (nearest for front layers and cube faces, farthest for back
// layers) and the colour target of the map's format; the fragment writes
// the distance and the surface normal (object coordinates).
//
// Texel layouts (src/depthmap/lookup.rs decodes them; 16-bit depth codes:
// 0 = no surface, else 1 + round(depth * 65534)):
//   Float   rgba32float  normal xyz, depth (clear: depth -1 = no surface)
//   Fixed8  rgba8uint    8+8 octahedral normal (lo, hi), depth code (lo, hi)
//   Fixed16 rgba16uint   front depth code, front normal, back depth code,
//                        back normal (front and back passes write RG / BA)

// Must match src/depthmap/frame.rs CUBE_RANGE.
const CUBE_RANGE: f32 = 2.0;

// `struct Bake` (src/structs.rs) and its binding (the registry's `bake`)
// are prepended by src/codegen/bake.rs.

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) map_pos: vec3<f32>,
    @location(1) obj_pos: vec3<f32>,
    @location(2) normal: vec3<f32>,
}

@vertex
fn vs_main(@location(0) pos: vec3<f32>, @location(1) normal: vec3<f32>) -> VsOut {
    var out: VsOut;
    out.clip = bake.clip_from_object * vec4<f32>(pos, 1.0);
    out.map_pos = (bake.map_from_object * vec4<f32>(pos, 1.0)).xyz;
    out.obj_pos = pos;
    out.normal = normal;
    return out;
}

// The normal turned to face the viewer of a front layer, away from it for a
// back layer, away from the centre for a cube: the result does not depend
// on the mesh's winding.
fn oriented_normal(in: VsOut) -> vec3<f32> {
    let n = normalize(in.normal);
    let mode = u32(bake.info.w);
    var s = 1.0;
    if mode == 0u {
        s = select(1.0, -1.0, dot(n, bake.info.xyz) > 0.0);
    } else if mode == 1u {
        s = select(1.0, -1.0, dot(n, bake.info.xyz) < 0.0);
    } else {
        s = select(1.0, -1.0, dot(n, in.obj_pos - bake.info.xyz) < 0.0);
    }
    return s * n;
}

// The stored distance in [0, 1]: depth along an orthographic map, |P'| /
// CUBE_RANGE for a cube face.
fn stored_depth(in: VsOut) -> f32 {
    if u32(bake.info.w) == 2u {
        return length(in.map_pos) / CUBE_RANGE;
    }
    return in.clip.z;
}

fn depth_code(d: f32) -> u32 {
    return 1u + u32(floor(clamp(d, 0.0, 1.0) * 65534.0 + 0.5));
}

@fragment
fn fs_float(in: VsOut) -> @location(0) vec4<f32> {
    return vec4<f32>(oriented_normal(in), stored_depth(in));
}

@fragment
fn fs_fixed_bytes(in: VsOut) -> @location(0) vec4<u32> {
    let n = oct_encode_precise(oriented_normal(in), 8u);
    let d = depth_code(stored_depth(in));
    return vec4<u32>(n & 255u, n >> 8u, d & 255u, d >> 8u);
}

@fragment
fn fs_fixed_shorts(in: VsOut) -> @location(0) vec4<u32> {
    let n = oct_encode_precise(oriented_normal(in), 8u);
    let d = depth_code(stored_depth(in));
    return vec4<u32>(d, n, d, n);
}
