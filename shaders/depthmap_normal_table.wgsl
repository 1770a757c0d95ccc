// The paper's normal-index texture, for mesh colliders with
// `normals: Table` (src/depthmap/normals.rs): a 256 x 256 texture whose
// texel (code & 255, code >> 8) holds the unit normal of the 8+8-bit
// octahedral code, written at load from the CPU decoder. The Fixed8 and
// Fixed16 normal fetches below replace dm_normal_fixed8 and
// dm_normal_fixed16 (same texel, same code) with one load instead of
// oct_decode. Needs shaders/depthmap_lookup.wgsl in front of it.

fn dm_table_normal(table: texture_2d<f32>, code: u32) -> vec3<f32> {
    return textureLoad(table, vec2<u32>(code & 255u, (code >> 8u) & 255u), 0).xyz;
}

fn dm_normal_fixed8_table(tex: texture_2d_array<u32>, table: texture_2d<f32>, layer: i32, at: vec2<f32>, k: i32, m: DmMap) -> vec3<f32> {
    let v = textureLoad(tex, dm_clamp(at, k % 2, k / 2, m), layer, 0);
    return dm_table_normal(table, v.x | (v.y << 8u));
}

fn dm_normal_fixed16_table(tex: texture_2d_array<u32>, table: texture_2d<f32>, back: bool, at: vec2<f32>, k: i32, m: DmMap) -> vec3<f32> {
    let v = textureLoad(tex, dm_clamp(at, k % 2, k / 2, m), 0, 0);
    return dm_table_normal(table, select(v.y, v.w, back));
}
