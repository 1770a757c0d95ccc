//! The tile compositor's last pass in its two forms: each composites a
//! tile's list (back to front in `tile_pairs`, see [`super::tiles`]) front
//! to back into `tile_out`, one invocation per pixel, with the quads'
//! kernel and depth test, stopping at [`MIN_TRANSMITTANCE`].
//!
//! - **Staged** ([`tiles_composite_module`], 16x16 tiles): the workgroup
//!   stages batches of [`BATCH`] sprites in workgroup memory, each marking
//!   the pixels it covers in per-pixel bit masks, so each pixel visits only
//!   its own sprites. Two barriers a batch: on a GPU they are cheap and the
//!   list is read once per tile.
//! - **Direct** ([`tiles_composite_direct_module`], 4x4 tiles): no
//!   workgroup memory and no barriers. One invocation per tile walks the
//!   tile's list and composites each sprite into the pixels of the tile it
//!   covers until every pixel is done. At 4x4 the tile's 16 pixels are
//!   kept in registers and every sprite is tested against each of them,
//!   unrolled: no load or store per pixel, which on lavapipe costs a
//!   scalar access per lane (snow's compositing at 2^20: 149 ms with the
//!   pixels in `tile_out`, 62 to 70 ms in registers). A larger tile (on a
//!   large target) keeps its pixels in `tile_out`. On a CPU adapter
//!   a barrier switches between every SIMD group of the workgroup, and the
//!   direct form has none; its lanes are tiles, and small tiles keep their
//!   lists short and alike (measured on lavapipe, snow at 2^20: 4x4 tiles
//!   129 ms, 8x8 196 ms, 16x16 229 ms; the staged form 437 ms). A first
//!   direct form with one invocation per pixel walking the whole list took
//!   1426 ms there (8x8): every pixel pays for every sprite of its tile.
//!
//! Both give the same picture: the same sprites in the same order with
//! the same arithmetic (`d = (centre - s.xy) * (1 / r)`, `r^2 < 1`).

use super::super::*;
use super::tiles::{MIN_TRANSMITTANCE, WORKGROUP, composites, paint_at};
use crate::codegen::desc::ParticleLayout;
use crate::codegen::registry::{self, Resource};

/// Pixels a tile of the staged form is wide and high (a tile is one
/// workgroup, one invocation per pixel).
pub const TILE_PX: u32 = 16;
/// Pixels a tile of the direct form is wide and high at the least (the
/// renderer doubles it for large targets, so the binning passes keep
/// enough runs; the direct composite reads the size from `TileGrid`).
pub const DIRECT_TILE_PX: u32 = 4;
/// The staged form's entry point, one workgroup per tile.
pub const COMPOSITE_ENTRY: &str = "tiles_composite";
/// The direct form's entry point, one invocation per tile.
pub const DIRECT_ENTRY: &str = "tiles_composite_direct";
/// The direct form's entry point at its least tile size, the pixels in
/// registers.
pub const REGISTERS_ENTRY: &str = "tiles_composite_registers";

/// Sprites staged in workgroup memory per batch of the composite: as many
/// whole 32-sprite mask words as WebGPU's 16 KB of workgroup memory holds,
/// so a tile's list takes the fewest batches (each batch costs barriers,
/// and on a CPU adapter a barrier switches between every SIMD group of the
/// workgroup). A sprite takes 36 bytes (shape, colour, depth) and one bit
/// of each of the tile's pixels' masks: 224 sprites, 15.2 KB.
pub const BATCH: u32 = {
    let per_sprite = 16 + 16 + 4 + TILE_PX * TILE_PX / 8;
    let scalars = 16; // the list, the done count and flag
    (WORKGROUP_MEMORY - scalars) / per_sprite / 32 * 32
};
/// WebGPU's least `maxComputeWorkgroupStorageSize`.
const WORKGROUP_MEMORY: u32 = 16384;
const _: () = assert!(BATCH >= 32 && BATCH <= TILE_PX * TILE_PX);
/// The last pass, staged: one workgroup per tile composites its list
/// front to back in batches staged in workgroup memory.
pub fn tiles_composite_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Option<Module> {
    let fx = s.fx;
    if !composites(fx) {
        return None;
    }
    let mut w = Writer::new(s, layout);
    w.composite_head("tiles_composite", TILE_PX);
    w.line("// Sprites staged per batch, and the 32-bit words of a pixel's coverage");
    w.line("// mask of the batch.");
    w.line(format!("const BATCH: u32 = {BATCH}u;"));
    w.line("const WORDS: u32 = BATCH / 32u;");
    w.blank();
    w.line("// A batch of the tile's sprites: centre and 1 / radius in pixels,");
    w.line("// straight colour and alpha, depth.");
    w.line("var<workgroup> batch_shape: array<vec4<f32>, BATCH>;");
    w.line("var<workgroup> batch_color: array<vec4<f32>, BATCH>;");
    w.line("var<workgroup> batch_depth: array<f32, BATCH>;");
    w.line("// Per pixel of the tile, which of the batch's sprites cover it (bit j:");
    w.line("// sprite j), set by the sprites, taken (and cleared) by the pixel.");
    w.line("var<workgroup> cover: array<atomic<u32>, TILE * TILE * WORDS>;");
    w.line("// The tile's list (first index, length), read by one invocation.");
    w.line("var<workgroup> list: vec2<u32>;");
    w.line("// Pixels done (transmittance below MIN_TRANSMITTANCE, or off the target).");
    w.line("var<workgroup> done_count: atomic<u32>;");
    w.line("var<workgroup> all_done: u32;");
    w.blank();
    w.line("@compute @workgroup_size(TILE, TILE)");
    w.open(format!("fn {COMPOSITE_ENTRY}(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>, @builtin(local_invocation_index) li: u32) {{"));
    w.line("let tile = wg.y * tile_grid.tiles_x + wg.x;");
    w.line("let px = wg.xy * TILE + lid.xy;");
    w.line("let inside = px.x < splat_target.width && px.y < splat_target.height;");
    w.open("if (li == 0u) {");
    w.line("// A visible sprite too large for the tiles, or more pairs than the");
    w.line("// buffer holds: the quads draw the frame.");
    w.line("let fallback = atomicLoad(&tile_state.large) != 0u || tile_state.overflow != 0u;");
    w.line("list = select(tile_lists[tile], vec2<u32>(0u), fallback);");
    w.line("atomicStore(&done_count, 0u);");
    w.close();
    w.line("let l = workgroupUniformLoad(&list);");
    w.pixel_start("inside");
    w.line("var done = !inside;");
    w.line("var counted = false;");
    w.line("let origin = vec2<i32>(wg.xy * TILE);");
    w.open("for (var base = 0u; base < l.y; base = base + BATCH) {");
    w.line("// Stage the next batch, front to back (the list is back to front), and");
    w.line("// mark the pixels of the tile each sprite covers.");
    w.open("if (li < BATCH && base + li < l.y) {");
    w.line("let k = l.x + l.y - 1u - (base + li);");
    w.line("let pos = tile_pairs[k];");
    w.line("let s = sprite_shape(pos);");
    w.line("let inv = 1.0 / s.zw;");
    w.line("batch_shape[li] = vec4<f32>(s.xy, inv);");
    w.line(format!("let paint = {};", paint_at("pos")));
    w.line("batch_color[li] = paint_color(paint);");
    w.line("batch_depth[li] = bitcast<f32>(paint.w);");
    w.line("let lo = max(vec2<i32>(ceil(s.xy - s.zw - 0.5)) - origin, vec2<i32>(0));");
    w.line("let hi = min(vec2<i32>(floor(s.xy + s.zw - 0.5)) - origin, vec2<i32>(i32(TILE) - 1));");
    w.line("let bit = 1u << (li & 31u);");
    w.line("let word = li >> 5u;");
    w.open("for (var y = lo.y; y <= hi.y; y = y + 1) {");
    w.open("for (var x = lo.x; x <= hi.x; x = x + 1) {");
    w.line("let d = (vec2<f32>(origin + vec2<i32>(x, y)) + 0.5 - s.xy) * inv;");
    w.open("if (dot(d, d) < 1.0) {");
    w.line("atomicOr(&cover[(u32(y) * TILE + u32(x)) * WORDS + word], bit);");
    w.close();
    w.close();
    w.close();
    w.close();
    w.line("workgroupBarrier();");
    w.line("// This pixel's sprites of the batch in order, each word read and");
    w.line("// cleared for the next batch (a load and a store: unlike an exchange,");
    w.line("// neither is a locked instruction on a CPU adapter).");
    w.open("for (var k = 0u; k < WORDS; k = k + 1u) {");
    w.line("var bits = atomicLoad(&cover[li * WORDS + k]);");
    w.open("if (bits != 0u) {");
    w.line("atomicStore(&cover[li * WORDS + k], 0u);");
    w.close();
    w.open("if (done) {");
    w.line("continue;");
    w.close();
    w.open("loop {");
    w.open("if (bits == 0u) {");
    w.line("break;");
    w.close();
    w.line("let j = k * 32u + firstTrailingBit(bits);");
    w.line("bits = bits & (bits - 1u);");
    w.line("let s = batch_shape[j];");
    w.line("let d = (centre - s.xy) * s.zw;");
    w.line("let r2 = dot(d, d);");
    w.open("if (batch_depth[j] <= scene_z) {");
    w.line("// The quads' kernel, premultiplied, composited under what is in front.");
    w.line("let q = batch_color[j];");
    w.line(format!(
        "let a = clamp(q.a * (1.0 - r2), 0.0, 1.0){};",
        soft_factor(fx, "batch_depth[j]")
    ));
    w.line("c = c + (t * a) * q.rgb;");
    w.line("t = t * (1.0 - a);");
    w.open("if (t < MIN_TRANSMITTANCE) {");
    w.line("done = true;");
    w.line("break;");
    w.close();
    w.close();
    w.close();
    w.close();
    w.open("if (done && !counted) {");
    w.line("counted = true;");
    w.line("atomicAdd(&done_count, 1u);");
    w.close();
    w.line("workgroupBarrier();");
    w.open("if (li == 0u) {");
    w.line("all_done = atomicLoad(&done_count);");
    w.close();
    w.open("if (workgroupUniformLoad(&all_done) == TILE * TILE) {");
    w.line("break;");
    w.close();
    w.close();
    w.open("if (inside) {");
    w.pixel_out();
    w.close();
    w.close();
    Some(w.finish("tiles_composite", COMPOSITE_ENTRY))
}

/// The last pass, direct: one invocation per tile walks the tile's list
/// front to back, compositing each sprite into the pixels of the tile it
/// covers, kept in `tile_out` (no workgroup memory, no barriers; at the
/// least tile size the renderer picks the registers module instead).
pub fn tiles_composite_direct_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Option<Module> {
    if !composites(s.fx) {
        return None;
    }
    let mut w = Writer::new(s, layout);
    w.composite_head("tiles_composite_direct", DIRECT_TILE_PX);
    w.direct_entry(
        DIRECT_ENTRY,
        "// The tile's size is the renderer's (`tile_grid.tile_px`, at least TILE).",
        "i32(tile_grid.tile_px)",
    );
    w.line("// Each pixel starts with no colour and full transmittance (in w).");
    w.open("for (var y = 0; y <= last.y; y = y + 1) {");
    w.open("for (var x = 0; x <= last.x; x = x + 1) {");
    w.line("tile_out[u32(origin.y + y) * splat_target.width + u32(origin.x + x)] = vec4<f32>(0.0, 0.0, 0.0, 1.0);");
    w.close();
    w.close();
    w.line("// Pixels not done yet.");
    w.line("var open = (last.x + 1) * (last.y + 1);");
    w.line("// The list is back to front: walk it from its end.");
    w.open("for (var i = l.x + l.y; i > l.x && open > 0; i = i - 1u) {");
    w.line("let pos = tile_pairs[i - 1u];");
    w.line("let s = sprite_shape(pos);");
    w.line("let inv = 1.0 / s.zw;");
    w.line("let lo = max(vec2<i32>(ceil(s.xy - s.zw - 0.5)) - origin, vec2<i32>(0));");
    w.line("let hi = min(vec2<i32>(floor(s.xy + s.zw - 0.5)) - origin, last);");
    w.line("// The sprite's depth and colour, read once for all its pixels.");
    w.line(format!("let paint = {};", paint_at("pos")));
    w.line("let z = bitcast<f32>(paint.w);");
    w.line("let q = paint_color(paint);");
    w.open("for (var y = lo.y; y <= hi.y; y = y + 1) {");
    w.open("for (var x = lo.x; x <= hi.x; x = x + 1) {");
    w.line("let p = origin + vec2<i32>(x, y);");
    w.line("let d = (vec2<f32>(p) + 0.5 - s.xy) * inv;");
    w.line("let r2 = dot(d, d);");
    w.open("if (r2 < 1.0) {");
    w.line("let at = u32(p.y) * splat_target.width + u32(p.x);");
    w.line("var acc = tile_out[at];");
    w.line("// The scene's depth as a key (the quads' nearer-or-equal test).");
    w.line("var scene_z = 1.0;");
    w.open("if (splat_target.depth_test != 0u) {");
    w.line("scene_z = depth_key(scene_depth[u32(p.y) * splat_target.depth_stride + u32(p.x)]);");
    w.close();
    w.open("if (acc.w >= MIN_TRANSMITTANCE && z <= scene_z) {");
    w.line("// The quads' kernel, premultiplied, composited under what is in front.");
    if s.fx.soft().is_some() {
        w.line("let scene_w = view_depth(scene_z);");
    }
    w.line(format!(
        "let a = clamp(q.a * (1.0 - r2), 0.0, 1.0){};",
        soft_factor(s.fx, "z")
    ));
    w.line("acc = vec4<f32>(acc.rgb + (acc.w * a) * q.rgb, acc.w * (1.0 - a));");
    w.line("tile_out[at] = acc;");
    w.open("if (acc.w < MIN_TRANSMITTANCE) {");
    w.line("open = open - 1;");
    w.close();
    w.close();
    w.close();
    w.close();
    w.close();
    w.close();
    w.line("// Transmittance to coverage, for the resolve.");
    w.open("for (var y = 0; y <= last.y; y = y + 1) {");
    w.open("for (var x = 0; x <= last.x; x = x + 1) {");
    w.line("let at = u32(origin.y + y) * splat_target.width + u32(origin.x + x);");
    w.line("let v = tile_out[at];");
    w.line("tile_out[at] = vec4<f32>(v.rgb, 1.0 - v.w);");
    w.close();
    w.close();
    w.close();
    Some(w.finish("tiles_composite_direct", DIRECT_ENTRY))
}

/// The last pass, direct, at the least tile size: the loop form's walk,
/// the tile's pixels in registers (see `direct_in_registers`). The
/// renderer picks it when its direct tiles are `DIRECT_TILE_PX` wide; a
/// module of its own, so that an adapter drawing larger tiles never
/// compiles its unrolled body (SwiftShader took minutes over it).
pub fn tiles_composite_registers_module(
    s: SystemRef<'_>,
    layout: &ParticleLayout,
) -> Option<Module> {
    if !composites(s.fx) {
        return None;
    }
    let mut w = Writer::new(s, layout);
    w.composite_head("tiles_composite_registers", DIRECT_TILE_PX);
    w.direct_entry(
        REGISTERS_ENTRY,
        "// The renderer's tile size is TILE (it picks this pass only then).",
        "i32(TILE)",
    );
    w.direct_in_registers();
    w.close();
    Some(w.finish("tiles_composite_registers", REGISTERS_ENTRY))
}

/// ` * fade`: a soft sprite's fade at this pixel, the sprite's depth key
/// `key` against the scene's distance `scene_w` (empty when not soft).
fn soft_factor(fx: &crate::ir::System, key: &str) -> String {
    match fx.soft() {
        Some(d) => format!(
            " * clamp((scene_w - view_depth({key})) / {}, 0.0, 1.0)",
            crate::codegen::wgsl::lit(d)
        ),
        None => String::new(),
    }
}

impl Writer<'_> {
    /// A direct composite's entry point `entry`, one invocation per tile,
    /// up to the tile's `origin` (its size `px`, `why` said above it), the
    /// target's `size`, the tile's `last` pixel and its list `l` (empty
    /// when the frame falls back to the quads).
    fn direct_entry(&mut self, entry: &str, why: &str, px: &str) {
        self.line(format!("@compute @workgroup_size({WORKGROUP})"));
        self.open(format!("fn {entry}(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {{"));
        self.line(format!(
            "let tile = gid.x + gid.y * groups.x * {WORKGROUP}u;"
        ));
        self.open("if (tile >= tile_grid.tiles_x * tile_grid.tiles_y) {");
        self.line("return;");
        self.close();
        self.line(why);
        self.line(format!("let px = {px};"));
        self.line("let origin = vec2<i32>(i32(tile % tile_grid.tiles_x), i32(tile / tile_grid.tiles_x)) * px;");
        self.line("let size = vec2<i32>(i32(splat_target.width), i32(splat_target.height));");
        self.line("// The tile's pixels on the target, less one (the box's last).");
        self.line("let last = min(origin + px, size) - origin - 1;");
        self.line("// A visible sprite too large for the tiles, or more pairs than the");
        self.line("// buffer holds: the quads draw the frame.");
        self.line(
            "let fallback = atomicLoad(&tile_state.large) != 0u || tile_state.overflow != 0u;",
        );
        self.line("let l = select(tile_lists[tile], vec2<u32>(0u), fallback);");
    }

    /// The direct form at its least tile size: the tile's pixels' colour
    /// and transmittance (`c<j>`, pixel `j` row by row) and scene depth
    /// keys (`z<j>`) in registers, each sprite tested against every pixel
    /// with the staged form's arithmetic (no loads or stores per pixel).
    /// Needs `origin`, `last` and `l`; pixels off the target start done.
    fn direct_in_registers(&mut self) {
        let soft = self.fx.soft().is_some();
        let n = DIRECT_TILE_PX * DIRECT_TILE_PX;
        self.line("// Per pixel: its centre, colour and transmittance (in w; 0 off the");
        self.line("// target, so it takes nothing), the scene's depth key (the quads'");
        self.line("// nearer-or-equal test; 1.0, the farthest, when nothing was drawn first).");
        self.line("let corner = vec2<f32>(origin) + 0.5;");
        for j in 0..n {
            let (x, y) = (j % DIRECT_TILE_PX, j / DIRECT_TILE_PX);
            self.line(format!("let m{j} = vec2<f32>({x}.0, {y}.0) + corner;"));
            self.line(format!(
                "var c{j} = vec4<f32>(0.0, 0.0, 0.0, select(0.0, 1.0, {x} <= last.x && {y} <= last.y));"
            ));
            self.line(format!("var z{j} = 1.0;"));
            self.open(format!(
                "if (splat_target.depth_test != 0u && {x} <= last.x && {y} <= last.y) {{"
            ));
            self.line(format!(
                "z{j} = depth_key(scene_depth[u32(origin.y + {y}) * splat_target.depth_stride + u32(origin.x + {x})]);"
            ));
            self.close();
            if soft {
                self.line(format!("let w{j} = view_depth(z{j});"));
            }
        }
        self.line("// Pixels not done yet.");
        self.line("var open = (last.x + 1) * (last.y + 1);");
        self.line("// The list is back to front: walk it from its end.");
        self.open("for (var i = l.x + l.y; i > l.x && open > 0; i = i - 1u) {");
        self.line("let pos = tile_pairs[i - 1u];");
        self.line("let s = sprite_shape(pos);");
        self.line("let inv = 1.0 / s.zw;");
        self.line("// The pixels of its box, as the staged form marks them.");
        self.line("let lo = vec2<i32>(ceil(s.xy - s.zw - 0.5)) - origin;");
        self.line("let hi = vec2<i32>(floor(s.xy + s.zw - 0.5)) - origin;");
        self.line(format!("let paint = {};", paint_at("pos")));
        self.line("let z = bitcast<f32>(paint.w);");
        self.line("let q = paint_color(paint);");
        for j in 0..n {
            let (x, y) = (j % DIRECT_TILE_PX, j / DIRECT_TILE_PX);
            self.open("{");
            self.line(format!("let d = (m{j} - s.xy) * inv;"));
            self.line("let r2 = dot(d, d);");
            self.open(format!(
                "if (r2 < 1.0 && lo.x <= {x} && {x} <= hi.x && lo.y <= {y} && {y} <= hi.y && c{j}.w >= MIN_TRANSMITTANCE && z <= z{j}) {{"
            ));
            if soft {
                self.line(format!("let scene_w = w{j};"));
            }
            self.line(format!(
                "let a = clamp(q.a * (1.0 - r2), 0.0, 1.0){};",
                soft_factor(self.fx, "z")
            ));
            self.line(format!(
                "c{j} = vec4<f32>(c{j}.rgb + (c{j}.w * a) * q.rgb, c{j}.w * (1.0 - a));"
            ));
            self.open(format!("if (c{j}.w < MIN_TRANSMITTANCE) {{"));
            self.line("open = open - 1;");
            self.close();
            self.close();
            self.close();
        }
        self.close();
        self.line("// Transmittance to coverage, for the resolve.");
        for j in 0..n {
            let (x, y) = (j % DIRECT_TILE_PX, j / DIRECT_TILE_PX);
            self.open(format!("if ({x} <= last.x && {y} <= last.y) {{"));
            self.line(format!(
                "tile_out[u32(origin.y + {y}) * splat_target.width + u32(origin.x + {x})] = vec4<f32>(c{j}.rgb, 1.0 - c{j}.w);"
            ));
            self.close();
        }
    }

    /// Both forms' declarations: structs, bindings, the depth key and the
    /// constants, for tiles of `tile_px`.
    fn composite_head(&mut self, name: &str, tile_px: u32) {
        self.header(name);
        if self.fx.soft().is_some() {
            self.gpu_struct::<crate::structs::CameraUniform>();
        }
        self.splat_target_struct();
        self.tile_structs();
        for r in [
            Resource::SplatTarget,
            Resource::SceneDepth,
            Resource::TileGrid,
            Resource::TileRecords,
            Resource::TileLists,
            Resource::TilePairs,
            Resource::TileState,
            Resource::TileOut,
        ] {
            self.line(registry::declaration(r));
        }
        let soft = self.fx.soft().is_some();
        if soft {
            self.line(registry::declaration(Resource::Camera));
        }
        self.blank();
        self.depth_key_fn();
        if soft {
            self.line("// The distance in front of the camera of a depth key.");
            self.open("fn view_depth(key: f32) -> f32 {");
            self.line(format!(
                "return {};",
                super::render::view_depth("depth_key(key)")
            ));
            self.close();
            self.blank();
        }
        self.sprite_shape_fn();
        self.paint_fns(false);
        self.line(format!("const TILE: u32 = {tile_px}u;"));
        self.line(format!(
            "const MIN_TRANSMITTANCE: f32 = {};",
            crate::codegen::wgsl::lit(MIN_TRANSMITTANCE)
        ));
    }

    /// A pixel's start: the scene's depth key where `inside` (else the
    /// farthest), its centre, no colour and full transmittance.
    fn pixel_start(&mut self, inside: &str) {
        self.line("// The scene's depth as a key (the quads' nearer-or-equal test); 1.0,");
        self.line("// the farthest, when nothing was drawn first.");
        self.line("var scene_z = 1.0;");
        self.open(format!("if ({inside} && splat_target.depth_test != 0u) {{"));
        self.line("scene_z = depth_key(scene_depth[px.y * splat_target.depth_stride + px.x]);");
        self.close();
        if self.fx.soft().is_some() {
            self.line("let scene_w = view_depth(scene_z);");
        }
        self.line("let centre = vec2<f32>(px) + 0.5;");
        self.line("var c = vec3<f32>(0.0);");
        self.line("var t = 1.0;");
    }

    /// The pixel's premultiplied colour and coverage into `tile_out`.
    fn pixel_out(&mut self) {
        self.line("tile_out[px.y * splat_target.width + px.x] = vec4<f32>(c, 1.0 - t);");
    }
}
