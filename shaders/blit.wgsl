// Copies a drawn picture (the renderer's offscreen target) onto a window's
// surface, pixel for pixel: one triangle that covers the screen.

// Its one binding, `picture`, is declared from the registry by
// src/codegen/blit.rs.

@vertex
fn blit_vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn blit_fs(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let size = textureDimensions(picture);
    let p = min(vec2<u32>(pos.xy), size - vec2<u32>(1u));
    return vec4<f32>(textureLoad(picture, p, 0).rgb, 1.0);
}
