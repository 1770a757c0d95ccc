//! The compute splat: small additive sprites accumulated with integer
//! atomics instead of drawn as quads, and its resolve.
//!
//! A sprite whose projected radius is at most `splat_target.max_radius`
//! pixels (the renderer uses [`MAX_RADIUS_PX`]) is splatted: the pass
//! evaluates the sprite's fragment kernel (`1 - r^2` inside the disc, the
//! quad's `sprite_fs`) at the centres of the pixels the quad would cover,
//! depth-tests each against the scene's depth (nearer or equal, as the quad
//! pipeline; the renderer copies the depth attachment into the `SceneDepth`
//! storage buffer, a plain load being much cheaper than a `textureLoad` on
//! lavapipe) and adds premultiplied colour to the registry's `SplatAccum` in
//! fixed point, at most [`SCALE`] units per 1.0 ([`scale_for`]): three
//! `u32` per pixel (red, green, blue), or one when the colour's hue is a
//! constant ([`tint`]: every sprite's premultiplied colour is `tint * w`, so
//! the pass adds `w` and the resolve multiplies by the tint; one atomic per
//! pixel instead of three). Larger sprites go through the quads: the splat
//! appends their slots to `large_list` and counts them in `large_draw`
//! (indirect draw arguments), and `render_large` draws exactly those, so
//! nothing is drawn twice and the rasteriser's vertex work is only for large
//! sprites. Integer addition is associative, so the sum does not depend on
//! the order the atomics land in: the picture is deterministic.
//!
//! No overflow, by construction: one sample adds at most [`sample_bound`]
//! per channel (the shader clamps to it: the sprite's largest alpha when the
//! hue is a tint and the analysis can bound it, else 16.0), a pixel gets at
//! most one sample per sprite, and the renderer picks the fixed-point scale
//! with [`scale_for`] so that `capacity` such samples still fit in a `u32`.
//! So no channel can wrap, and the pass needs no check after its add (on
//! lavapipe every memory operation, even one no lane takes, runs a loop over
//! the SIMD group's lanes). The target is opaque (alpha is not accumulated).
//!
//! The resolve is a full-screen triangle whose fragment shader reads each
//! pixel's sums with `atomicExchange(.., 0)` (so the buffer is left clear
//! for the next frame) and adds colour / scale to the target with the
//! additive blend.
//!
//! Where the time goes on lavapipe, and why the pass is shaped as it is
//! (pointer loads of only the lanes it reads, one loop over the disc's
//! pixels, no saturation check): `docs/rendering.md`.

use super::super::*;
use crate::codegen::desc::ParticleLayout;
use crate::codegen::registry::{self, Resource};
use crate::ir::{Blend, System};

/// The compute splat's entry point.
pub const SPLAT_ENTRY: &str = "splat";
/// The resolve's vertex entry point.
pub const RESOLVE_VS: &str = "splat_resolve_vs";
/// The resolve's fragment entry point.
pub const RESOLVE_FS: &str = "splat_resolve_fs";
/// Sprites of projected radius up to this many pixels are splatted, larger
/// ones drawn as quads. Chosen by measurement on lavapipe (fountain at 2^18
/// with its sprites enlarged, interleaved in one process): a quad costs
/// about a microsecond of single-threaded vertex work and triangle setup
/// whatever its size, a splatted sprite a loop iteration per pixel, and the
/// two meet near 10 px of radius (`docs/rendering.md`).
pub const MAX_RADIUS_PX: f32 = 8.0;
/// Fixed-point units per 1.0 of premultiplied colour at most (see
/// [`scale_for`]).
pub const SCALE: f32 = 65536.0;
/// The largest value one sample adds to a channel when nothing tighter is
/// known (brighter colours are clamped to it).
pub const SAMPLE_MAX: f32 = 16.0;

/// The fixed-point scale for `capacity` sprites whose samples are at most
/// `bound` per channel: the largest power of two up to [`SCALE`] at which
/// `capacity` samples, each rounded up by at most half a unit, still fit in
/// a `u32`. (Precision: the rounding is at most half a unit per sample, and
/// the scale is at least 128 up to 2^20 sprites at the 16.0 bound, 32 at
/// 2^22.)
pub fn scale_for(capacity: u32, bound: f32) -> f32 {
    let fits = |s: f64| capacity as f64 * (bound as f64 * s + 0.5) <= u32::MAX as f64;
    let mut s = SCALE as f64;
    while s > 1.0 && !fits(s) {
        s /= 2.0;
    }
    s as f32
}

/// The most one sample of `fx` adds to a channel: the sprite's largest
/// alpha for a tint (the pass adds `alpha * weight`, weight at most 1) when
/// the colour expression's structure bounds it (`upper`), else
/// [`SAMPLE_MAX`].
pub fn sample_bound(fx: &System) -> f32 {
    let Some(render) = fx.render.as_ref() else {
        return SAMPLE_MAX;
    };
    if weighted(fx) {
        // Colour and alpha times the weight; -ln(1 - a) <= -ln(0.001) < 7.
        return WEIGHTED_COLOR_MAX * WEIGHT_MAX;
    }
    if tint(fx).is_none() {
        return SAMPLE_MAX;
    }
    match upper(fx, render.color).get(3).copied().flatten() {
        Some(a) if a.is_finite() => a.clamp(0.0, SAMPLE_MAX),
        _ => SAMPLE_MAX,
    }
}

/// `u32`s per pixel in `SplatAccum` at most (see [`channels`]).
pub const CHANNELS: u32 = 5;

/// `u32`s per pixel in `SplatAccum` for this effect: one when the colour's
/// hue is constant ([`tint`]), three for an additive colour, five for
/// `order: Weighted` (weighted red, green, blue and alpha, and the sum of
/// `-ln(1 - alpha)`, the log of the transmittance).
pub fn channels(fx: &System) -> u32 {
    if weighted(fx) {
        CHANNELS
    } else if tint(fx).is_some() {
        1
    } else {
        3
    }
}

/// The sprites' red, green and blue when they are the same constants for
/// every particle (only alpha varies, e.g. a gradient whose keys share one
/// colour): found structurally from the colour expression, never guessed.
pub fn tint(fx: &System) -> Option<[f32; 3]> {
    let render = fx.render.as_ref()?;
    if weighted(fx) {
        return None;
    }
    if fx.exprs[render.color].ty.width() != 4 {
        return None;
    }
    match known(fx, render.color)[..3] {
        [Some(r), Some(g), Some(b)] if r >= 0.0 && g >= 0.0 && b >= 0.0 => Some([r, g, b]),
        _ => None,
    }
}

/// The index in `SplatAccum` of the first channel of `pixel`.
fn pixel_index(fx: &System, pixel: &str) -> String {
    match channels(fx) {
        1 => pixel.to_string(),
        n => format!("({pixel}) * {n}u"),
    }
}

/// Per component of `h`: its value when it is the same constant for every
/// particle. Conservative: anything not understood is unknown.
fn known(fx: &System, h: crate::ir::Handle<crate::ir::Expr>) -> Vec<Option<f32>> {
    components(fx, h, Fact::Known)
}

/// Per component of `h`: a value it never exceeds, where one follows from
/// the expression's structure. Conservative: anything not understood is
/// unbounded (`None`).
fn upper(fx: &System, h: crate::ir::Handle<crate::ir::Expr>) -> Vec<Option<f32>> {
    components(fx, h, Fact::Upper)
}

/// What [`components`] finds out about each component.
#[derive(Clone, Copy, PartialEq)]
enum Fact {
    /// Its value, the same for every particle.
    Known,
    /// A value it never exceeds.
    Upper,
}

/// Per component of `h`, the `fact` where the expression's structure gives
/// one: constants, constructors and swizzles carry it; `mix(a, b, t)` and
/// `select` are `a` wherever `a` and `b` agree (`Known`) and stay within
/// their two sides (`Upper`; `mix` only by a factor in [0, 1], as a
/// `Gradient`'s blends are); `saturate` is at most 1.
fn components(fx: &System, h: crate::ir::Handle<crate::ir::Expr>, fact: Fact) -> Vec<Option<f32>> {
    use crate::ir::{ExprKind, Func};
    let e = &fx.exprs[h];
    let n = e.ty.width();
    let unknown = vec![None; n];
    let sides = |a, b| {
        let (a, b) = (components(fx, a, fact), components(fx, b, fact));
        if a.len() != n || b.len() != n {
            return vec![None; n];
        }
        a.into_iter()
            .zip(b)
            .map(|(x, y)| match fact {
                Fact::Known => x.filter(|&x| Some(x) == y),
                Fact::Upper => Some(x?.max(y?)),
            })
            .collect()
    };
    match &e.kind {
        ExprKind::Const(c) => c[..n].iter().map(|&v| Some(v)).collect(),
        ExprKind::Construct(parts) => {
            let v: Vec<Option<f32>> = parts
                .iter()
                .flat_map(|&p| components(fx, p, fact))
                .collect();
            if v.len() == n { v } else { unknown }
        }
        ExprKind::Swizzle(inner, pick) => {
            let v = components(fx, *inner, fact);
            pick[..n]
                .iter()
                .map(|&i| v.get(i as usize).copied().flatten())
                .collect()
        }
        ExprKind::Call(Func::Mix, args)
            if args.len() == 3 && (fact == Fact::Known || unit(fx, args[2])) =>
        {
            sides(args[0], args[1])
        }
        ExprKind::Select { accept, reject, .. } => sides(*accept, *reject),
        ExprKind::Call(Func::Saturate, args) if fact == Fact::Upper && args.len() == 1 => {
            vec![Some(1.0); n]
        }
        _ => unknown,
    }
}

/// Whether every component of `h` is within [0, 1] by its structure.
fn unit(fx: &System, h: crate::ir::Handle<crate::ir::Expr>) -> bool {
    use crate::ir::{ExprKind, Func};
    let e = &fx.exprs[h];
    match &e.kind {
        ExprKind::Const(c) => c[..e.ty.width()].iter().all(|v| (0.0..=1.0).contains(v)),
        ExprKind::Construct(parts) => parts.iter().all(|&p| unit(fx, p)),
        ExprKind::Swizzle(inner, _) => unit(fx, *inner),
        ExprKind::Call(Func::Saturate, _) => true,
        _ => false,
    }
}

/// Whether an effect gets the splat passes: additive sprites only (the sum
/// does not depend on order; alpha blending does).
pub fn splats(fx: &System) -> bool {
    // Textured and shaped sprites are drawn as quads (the splat's kernel
    // is the soft round mask only); trails are strips, drawn by the rasteriser. Alpha
    // sprites are splatted only without an order (`order: Weighted`).
    fx.render
        .as_ref()
        .is_some_and(|r| (r.blend == Blend::Additive || weighted(fx)) && r.round_disc())
}

/// Whether the effect's sprites composite by weighted blended OIT
/// (`blend: Alpha, order: Weighted`).
pub fn weighted(fx: &System) -> bool {
    fx.render
        .as_ref()
        .is_some_and(|r| r.blend == Blend::Alpha && r.weighted && r.trail.is_none())
}

/// `order: Weighted`: a sample's depth weight runs from [`WEIGHT_MAX`] at
/// the eye down to 1 at the target's `weight_depth`, so nearer sprites
/// count for more in the average colour (McGuire and Bavoil 2013, with a
/// bounded weight so the fixed-point sums cannot wrap).
pub const WEIGHT_MAX: f32 = 8.0;
/// `order: Weighted`: premultiplied colour per sample is clamped to this
/// (HDR alpha sprites up to 4x white), and alpha to just under 1.
pub const WEIGHTED_COLOR_MAX: f32 = 4.0;

impl Writer<'_> {
    /// The camera uniform, as the sprite shader declares it.
    pub(crate) fn camera_struct(&mut self) {
        self.line("// Set by the app each frame; right/up span the sprite plane.");
        self.gpu_struct::<crate::structs::CameraUniform>();
    }

    pub(crate) fn draw_args_struct(&mut self) {
        self.line("// Indirect draw arguments (wgpu's DrawIndirectArgs).");
        self.gpu_struct::<crate::structs::DrawArgs>();
    }

    pub(crate) fn splat_target_struct(&mut self) {
        self.line("// The splat's target (set by the renderer per view).");
        self.line("// scale: fixed-point units per 1.0 of premultiplied colour;");
        self.line("// max_radius: sprites up to this projected radius (pixels) are");
        self.line("// splatted; depth_stride: floats per row of `scene_depth`;");
        self.line("// depth_test 0: nothing was drawn before the sprites, 1: nearer is");
        self.line("// smaller (cleared to 1), 2: nearer is larger (reverse-Z, cleared to 0).");
        self.gpu_struct::<crate::structs::SplatTarget>();
    }

    /// `depth_key(z)`: a depth as a key that is smaller for nearer in
    /// either of the target's conventions (needs `splat_target`).
    pub(crate) fn depth_key_fn(&mut self) {
        self.line("// A depth as a key, smaller for nearer whatever the target's convention.");
        self.open("fn depth_key(z: f32) -> f32 {");
        self.line("return select(z, 1.0 - z, splat_target.depth_test == 2u);");
        self.close();
        self.blank();
    }

    /// The sprite's projected half-extent in pixels (`radius_px`, exact for
    /// the camera-facing quad) and `small`: whether the splat draws it.
    /// Needs `a_position`, `size`, `camera` and `splat_target`.
    pub(super) fn sprite_extent(&mut self) {
        self.line("let centre_clip = camera.view_proj * vec4<f32>(a_position, 1.0);");
        self.line(
            "let right_clip = camera.view_proj * vec4<f32>(a_position + camera.right.xyz * size, 1.0);",
        );
        self.line(
            "let up_clip = camera.view_proj * vec4<f32>(a_position + camera.up.xyz * size, 1.0);",
        );
        self.line(
            "let half_px = vec2<f32>(f32(splat_target.width), f32(splat_target.height)) * 0.5;",
        );
        self.line("let radius_px = vec2<f32>(");
        self.line("    abs(right_clip.x / right_clip.w - centre_clip.x / centre_clip.w),");
        self.line("    abs(up_clip.y / up_clip.w - centre_clip.y / centre_clip.w),");
        self.line(") * half_px;");
        self.line("let small = centre_clip.w > 0.0 && right_clip.w > 0.0 && up_clip.w > 0.0");
        self.line("    && max(radius_px.x, radius_px.y) <= splat_target.max_radius;");
    }

    /// Loads the particle (leaving with `dead` for a dead one), evaluates a
    /// stateless effect's closed form and binds `size` and `color`.
    pub(super) fn sprite_values(&mut self, dead: &str) {
        let fx = self.fx;
        let Some(render) = fx.render.as_ref() else {
            return;
        };
        self.line("let p = &src[slot];");
        self.load_live_particle(&[dead], None);
        super::render::render_values(self, render, "size");
    }
}

/// The compute splat of an additive effect's small sprites.
pub fn splat_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Option<Module> {
    let fx = s.fx;
    if !splats(fx) {
        return None;
    }
    let mut w = Writer::new(s, layout);
    w.header("splat");
    w.particle_struct();
    w.globals_struct();
    w.params_struct();
    w.camera_struct();
    w.splat_target_struct();
    w.draw_args_struct();
    w.line(registry::declaration(Resource::Globals));
    if !fx.params.is_empty() {
        // Read-only storage, not a uniform: lavapipe (Mesa 22.3) crashes
        // running this pass with the parameters bound as a uniform buffer
        // (the same buffer; both layouts of `Params` are the same).
        w.line(registry::params_storage_declaration());
    }
    w.bindings(&[Resource::StateCurrent, Resource::SplatAccum]);
    w.line(registry::declaration(Resource::Camera));
    w.line(registry::declaration(Resource::SplatTarget));
    w.line(registry::declaration(Resource::SceneDepth));
    w.line(registry::declaration(Resource::LargeList));
    w.line(registry::declaration(Resource::LargeDraw));
    w.blank();
    w.depth_key_fn();
    w.line("// A sample adds at most this much to a channel; with the renderer's scale");
    w.line("// no sum can wrap (see the generator's `scale_for`).");
    w.line(format!(
        "const SAMPLE_MAX: f32 = {};",
        crate::codegen::wgsl::lit(sample_bound(fx))
    ));
    w.blank();
    w.line("// Adds one channel of one sample, in fixed point.");
    w.open("fn splat_add(i: u32, v: f32) {");
    w.line("let q = u32(clamp(v, 0.0, SAMPLE_MAX) * splat_target.scale + 0.5);");
    w.open("if (q != 0u) {");
    w.line("atomicAdd(&splat_accum[i], q);");
    w.close();
    w.close();
    w.blank();
    w.line("// The pixels of row y whose centres are inside the sprite's disc, clipped");
    w.line("// to the target: [x, x_end] (empty when x > x_end).");
    w.open("fn row_span(y: i32, centre_px: vec2<f32>, radius_px: vec2<f32>, inv_radius: vec2<f32>, x: ptr<function, i32>, x_end: ptr<function, i32>) {");
    w.line("let dy = (f32(y) + 0.5 - centre_px.y) * inv_radius.y;");
    w.line("let half_width = sqrt(max(1.0 - dy * dy, 0.0)) * radius_px.x;");
    w.line("*x = max(i32(ceil(centre_px.x - half_width - 0.5)), 0);");
    w.line(
        "*x_end = min(i32(floor(centre_px.x + half_width - 0.5)), i32(splat_target.width) - 1);",
    );
    w.close();
    w.blank();
    w.entry_point(SPLAT_ENTRY, "slot", super::range_guard(fx));
    w.sprite_values("return;");
    w.sprite_extent();
    w.open("if (!small) {");
    w.line("// Too large: the quads draw it.");
    w.line("large_list[atomicAdd(&large_draw.instance_count, 1u)] = slot;");
    w.line("return;");
    w.close();
    w.open("if (!(min(radius_px.x, radius_px.y) > 0.0)) {");
    w.line("// Degenerate: nothing to draw.");
    w.line("return;");
    w.close();
    w.line("let ndc = centre_clip.xyz / centre_clip.w;");
    w.open("if (ndc.z < 0.0 || ndc.z > 1.0) {");
    w.line("return;");
    w.close();
    w.line("// Pixel coordinates, y down, as the rasteriser's framebuffer.");
    w.line("let centre_px = vec2<f32>(ndc.x + 1.0, 1.0 - ndc.y) * half_px;");
    w.line("// The rows the disc covers (each row's columns come from `row_span`).");
    w.line("let first_row = max(i32(ceil(centre_px.y - radius_px.y - 0.5)), 0);");
    w.line("let last_row = min(i32(floor(centre_px.y + radius_px.y - 0.5)), i32(splat_target.height) - 1);");
    let tinted = tint(fx);
    let weighted = weighted(fx);
    if weighted {
        w.line("// Weighted blended OIT: the sample's weight falls with its view depth");
        w.line("// from WEIGHT_MAX at the eye to 1 at splat_target.weight_depth.");
        w.line(format!(
            "let depth_weight = 1.0 + {} * pow(1.0 - clamp(centre_clip.w / splat_target.weight_depth, 0.0, 1.0), 3.0);",
            crate::codegen::wgsl::lit(WEIGHT_MAX - 1.0)
        ));
        w.line(format!(
            "let straight = min(color.rgb, vec3<f32>({}));",
            crate::codegen::wgsl::lit(WEIGHTED_COLOR_MAX)
        ));
    } else if tinted.is_some() {
        w.line("// Premultiplied colour is tint * w (the tint is constant, see the resolve).");
        w.line("let w0 = color.a;");
    } else {
        w.line("// Premultiplied, as the quad's fragment shader outputs it.");
        w.line("let rgb = color.rgb * color.a;");
    }
    w.line("let inv_radius = 1.0 / radius_px;");
    // One loop over the disc's pixels, row by row. On a SIMD CPU adapter
    // (lavapipe) a group of lanes runs until its last lane is done and
    // every memory operation loops over the group's lanes, so the loop runs as many
    // iterations as the group's largest disc has pixels (plus any empty
    // row), not its largest bounding box, and a row's span costs one `sqrt`.
    w.open("if (first_row > last_row) {");
    w.line("return;");
    w.close();
    w.line("// The disc's pixels, a row at a time, in one loop: [x, x_end] is");
    w.line("// the span of row y whose pixel centres are inside the disc.");
    w.line("var y = first_row;");
    w.line("var x = 0;");
    w.line("var x_end = -1;");
    w.line("row_span(y, centre_px, radius_px, inv_radius, &x, &x_end);");
    w.open("loop {");
    w.open("if (x <= x_end) {");
    w.line("let d = (vec2<f32>(f32(x), f32(y)) + 0.5 - centre_px) * inv_radius;");
    let soft = fx.soft();
    w.line(format!(
        "{} weight = max(1.0 - dot(d, d), 0.0);",
        if soft.is_some() { "var" } else { "let" }
    ));
    w.line("let row = u32(y);");
    w.open("if (splat_target.depth_test == 0u || depth_key(ndc.z) <= depth_key(scene_depth[row * splat_target.depth_stride + u32(x)])) {");
    if let Some(d) = soft {
        w.line(format!(
            "// Soft: gone where it meets the scene, whole {} in front.",
            crate::codegen::wgsl::lit(d)
        ));
        w.open("if (splat_target.depth_test != 0u) {");
        w.line(format!(
            "let behind = {};",
            super::render::view_depth("scene_depth[row * splat_target.depth_stride + u32(x)]")
        ));
        w.line(format!(
            "weight *= clamp((behind - centre_clip.w) / {}, 0.0, 1.0);",
            crate::codegen::wgsl::lit(d)
        ));
        w.close();
    }
    w.line(format!(
        "let i = {};",
        pixel_index(fx, "row * splat_target.width + u32(x)")
    ));
    if weighted {
        w.line("let a = clamp(color.a * weight, 0.0, 0.999);");
        w.line("let c = straight * (a * depth_weight);");
        w.line("splat_add(i, c.r);");
        w.line("splat_add(i + 1u, c.g);");
        w.line("splat_add(i + 2u, c.b);");
        w.line("splat_add(i + 3u, a * depth_weight);");
        w.line("splat_add(i + 4u, -log(1.0 - a));");
    } else if tinted.is_some() {
        w.line("splat_add(i, w0 * weight);");
    } else {
        w.line("let c = rgb * weight;");
        w.line("splat_add(i, c.r);");
        w.line("splat_add(i + 1u, c.g);");
        w.line("splat_add(i + 2u, c.b);");
    }
    w.close();
    w.close();
    w.line("x = x + 1;");
    w.open("if (x > x_end) {");
    w.line("y = y + 1;");
    w.open("if (y > last_row) {");
    w.line("break;");
    w.close();
    w.line("row_span(y, centre_px, radius_px, inv_radius, &x, &x_end);");
    w.close();
    w.close();
    w.close();
    Some(w.finish("splat", SPLAT_ENTRY))
}

/// The resolve: adds the accumulated colour to the target and clears it.
pub fn splat_resolve_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Option<Module> {
    let fx = s.fx;
    if !splats(fx) {
        return None;
    }
    let mut w = Writer::new(s, layout);
    w.header("splat_resolve");
    w.splat_target_struct();
    w.bindings(&[Resource::SplatAccum]);
    w.line(registry::declaration(Resource::SplatTarget));
    w.blank();
    w.line("// One triangle covering the target.");
    w.line("@vertex");
    w.open(format!(
        "fn {RESOLVE_VS}(@builtin(vertex_index) v: u32) -> @builtin(position) vec4<f32> {{"
    ));
    w.line("let uv = vec2<f32>(f32((v << 1u) & 2u), f32(v & 2u));");
    w.line("return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);");
    w.close();
    w.blank();
    w.line("@fragment");
    w.open(format!(
        "fn {RESOLVE_FS}(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {{"
    ));
    w.line("let px = vec2<u32>(frag.xy);");
    w.line(format!(
        "let i = {};",
        pixel_index(fx, "px.y * splat_target.width + px.x")
    ));
    w.line("// Read and clear: the buffer is zero again for the next frame.");
    if weighted(fx) {
        w.line("let r = f32(atomicExchange(&splat_accum[i], 0u));");
        w.line("let g = f32(atomicExchange(&splat_accum[i + 1u], 0u));");
        w.line("let b = f32(atomicExchange(&splat_accum[i + 2u], 0u));");
        w.line("let aw = f32(atomicExchange(&splat_accum[i + 3u], 0u));");
        w.line("let log_t = f32(atomicExchange(&splat_accum[i + 4u], 0u)) / splat_target.scale;");
        w.open("if (aw == 0.0) {");
        w.line("return vec4<f32>(0.0);");
        w.close();
        w.line("// The weighted average colour, covering 1 - T of what is behind;");
        w.line("// composited premultiplied \"over\" (the pipeline's blend).");
        w.line("let coverage = 1.0 - exp(-log_t);");
        w.line("return vec4<f32>(vec3<f32>(r, g, b) / aw * coverage, coverage);");
    } else if let Some(t) = tint(fx) {
        w.line("let w = atomicExchange(&splat_accum[i], 0u);");
        w.line(format!(
            "return vec4<f32>({} * (f32(w) / splat_target.scale), 0.0);",
            crate::codegen::wgsl::konst3(t)
        ));
    } else {
        w.line("let r = atomicExchange(&splat_accum[i], 0u);");
        w.line("let g = atomicExchange(&splat_accum[i + 1u], 0u);");
        w.line("let b = atomicExchange(&splat_accum[i + 2u], 0u);");
        w.line("return vec4<f32>(vec3<f32>(f32(r), f32(g), f32(b)) / splat_target.scale, 0.0);");
    }
    w.close();
    Some(w.finish("splat_resolve", RESOLVE_VS))
}
