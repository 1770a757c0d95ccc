// Colliders as simply shaded solids, drawn before the sprites into the same
// colour and depth targets so sprites are depth-tested against them.
// Validated by naga in src/codegen/solids.rs before it reaches wgpu.

// `struct Camera` and `struct Solid` (src/structs.rs) are prepended by
// src/codegen/solids.rs.

// Its bindings are declared from the registry by src/codegen/solids.rs:
// `camera` (group 1, as in every pass), `solid`, and `placements`: where
// each collider is, 0 the identity (colliders that stay where the file
// puts them), 1 + i movable collider i as the app last placed it (world
// from local: rigid motion and uniform scale). A collider is drawn as one
// instance whose index picks its placement.

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
}

@vertex
fn solid_vs(
    @builtin(instance_index) placement: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
) -> VertexOut {
    let m = placements[placement];
    var out: VertexOut;
    out.clip = camera.view_proj * (m * vec4<f32>(position, 1.0));
    // Rigid motion and uniform scale: the normal turns with the rotation.
    out.normal = (m * vec4<f32>(normal, 0.0)).xyz;
    return out;
}

@fragment
fn solid_fs(in: VertexOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let diffuse = max(dot(n, solid.light.xyz), 0.0);
    let shade = solid.color.a + (1.0 - solid.color.a) * diffuse;
    return vec4<f32>(solid.color.rgb * shade, 1.0);
}
