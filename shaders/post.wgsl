// The picture's post-processing, after the shared `Post` struct: the sprites
// and colliders are drawn into a linear HDR target; the bloom (optional)
// takes the light above a threshold at half size, halves it further until
// its blur's standard deviation is at most 4 texels, blurs it with a
// separable Gaussian, and the tone map adds it back and rolls the
// highlights off into 0..1.
// Every pass is one full-screen triangle.

// Its bindings (`source`, `linear_clamp`, `post` and `glow`: the blurred
// light of the tone map with bloom, which the other passes bind to the HDR
// picture and do not read) are declared from the registry by
// src/codegen/post.rs, after the shared `Post` struct.

@vertex
fn post_vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

// The target texel's centre in UV (0..1 across the target, y down).
fn target_uv(frag: vec4<f32>) -> vec2<f32> {
    return frag.xy * post.target_texel;
}

// The bright pass, at half size: the 2x2 block's mean (one bilinear tap at
// its shared corner), scaled so that only the part of its brightest channel
// above the threshold remains (the hue is kept).
@fragment
fn bright_fs(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let c = textureSampleLevel(source, linear_clamp, target_uv(frag), 0.0).rgb;
    let peak = max(c.r, max(c.g, c.b));
    let keep = max(peak - post.threshold, 0.0) / max(peak, 1e-6);
    return vec4<f32>(c * keep, 1.0);
}

// A 2x downsample: the 2x2 block's mean.
@fragment
fn down_fs(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(textureSampleLevel(source, linear_clamp, target_uv(frag), 0.0).rgb, 1.0);
}

// One direction of the Gaussian blur, at the texel centres out to 3 sigma,
// the weights normalised so a flat field stays flat.
@fragment
fn blur_fs(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let uv = target_uv(frag);
    let sigma = max(post.sigma, 1e-3);
    let reach = i32(ceil(3.0 * sigma));
    let step = post.direction * post.source_texel;
    var sum = vec3<f32>(0.0);
    var total = 0.0;
    for (var k = -reach; k <= reach; k++) {
        let x = f32(k);
        let w = exp(-0.5 * x * x / (sigma * sigma));
        sum += w * textureSampleLevel(source, linear_clamp, uv + x * step, 0.0).rgb;
        total += w;
    }
    return vec4<f32>(sum / total, 1.0);
}

// The tone curve, per channel: the identity up to the knee, then an
// exponential roll-off that meets it with the same slope and tends to 1, so
// nothing below the knee changes and no highlight clips.
fn tone(x: vec3<f32>) -> vec3<f32> {
    let k = post.knee;
    let over = max(x - vec3<f32>(k), vec3<f32>(0.0));
    let rolled = k + (1.0 - k) * (1.0 - exp(-over / (1.0 - k)));
    return select(max(x, vec3<f32>(0.0)), rolled, x > vec3<f32>(k));
}

fn texel(frag: vec4<f32>) -> vec3<f32> {
    return textureLoad(source, vec2<i32>(frag.xy), 0).rgb;
}

// The tone map without bloom: the HDR texel, tone-mapped.
@fragment
fn tone_map_fs(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(tone(texel(frag)), 1.0);
}

// The tone map with bloom: the blurred light (upsampled bilinearly) added
// `strength` times, then tone-mapped.
@fragment
fn bloom_tone_map_fs(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let light = textureSampleLevel(glow, linear_clamp, target_uv(frag), 0.0).rgb;
    return vec4<f32>(tone(texel(frag) + post.strength * light), 1.0);
}
