//! The trail shader: each live particle drawn as a camera-facing strip
//! along its ring of past positions (`render: Trails(..)`).
//!
//! Point 0 of a strip is the particle's position now (`u` = 0); points 1 to
//! `length` are the ring's entries from the newest to the oldest (`u` = 1).
//! The update pass writes entry `(step / every) % length` on every
//! `every`-th step, so the newest is found from the step number alone,
//! with no per-particle head. A strip of `length` segments is `6 x length`
//! vertices of one instance, two triangles a segment; each vertex finds
//! its point and the point's neighbours, and goes half the width to one
//! side, across the strip's direction and the view.

use super::super::*;
use super::render::{render_values, vertex_start};
use crate::codegen::desc::ParticleLayout;

/// The trail module (entry points as the sprites': `sprite_vs`,
/// `sprite_fs`), or `None` when the effect draws no trails.
pub fn trail_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Option<Module> {
    let fx = s.fx;
    let render = fx.render.as_ref()?;
    render.trail?;
    let mut w = Writer::new(s, layout);
    vertex_start(&mut w, "render", false, &[], |w| {
        w.trail_binding(true);
        w.blank();
        w.line("// Point j of a slot's strip: 0 is the particle now, j >= 1 the ring's");
        w.line("// j-th newest entry.");
        w.open("fn trail_point(slot: u32, j: u32, head: vec3<f32>, newest: u32) -> vec3<f32> {");
        w.open("if (j == 0u) {");
        w.line("return head;");
        w.close();
        w.line("let k = (newest + TRAIL_LENGTH - (j - 1u)) % TRAIL_LENGTH;");
        w.line("return trail[slot * TRAIL_LENGTH + k].xyz;");
        w.close();
    });
    w.line("// The entry the update pass wrote last (at the last step that was a");
    w.line("// multiple of TRAIL_EVERY).");
    w.line("let newest = ((max(globals.step, 1u) - 1u) / TRAIL_EVERY) % TRAIL_LENGTH;");
    w.line("// Two triangles a segment: corners (start,-) (start,+) (end,-) / (end,-) (start,+) (end,+).");
    w.line("let corner = array<u32, 6>(0u, 1u, 2u, 2u, 1u, 3u)[vertex % 6u];");
    w.line("let j = vertex / 6u + (corner >> 1u);");
    w.line("let side_sign = f32(corner & 1u) * 2.0 - 1.0;");
    w.line("let here = trail_point(slot, j, a_position, newest);");
    w.line("let before = trail_point(slot, max(j, 1u) - 1u, a_position, newest);");
    w.line(
        "var along = before - trail_point(slot, min(j + 1u, TRAIL_LENGTH), a_position, newest);",
    );
    w.open("if (dot(along, along) < 1e-20) {");
    w.line("// A point written twice (the head on a step that wrote the ring):");
    w.line("// look one point further.");
    w.line("along = before - trail_point(slot, min(j + 2u, TRAIL_LENGTH), a_position, newest);");
    w.close();
    w.line("let facing = cross(camera.right.xyz, camera.up.xyz);");
    w.line("var side = cross(along, facing);");
    w.open("if (dot(side, side) < 1e-20) {");
    w.line("// Still, or moving along the view: any side faces the camera.");
    w.line("side = camera.right.xyz;");
    w.close();
    w.line("side = normalize(side);");
    w.line("let trail_u = f32(j) / f32(TRAIL_LENGTH);");
    render_values(&mut w, render, "width");
    w.line("let world = here + side * (0.5 * width * side_sign);");
    w.line("out.clip = camera.view_proj * vec4<f32>(world, 1.0);");
    w.line("out.uv = vec2<f32>(trail_u, side_sign);");
    w.line("out.color = color;");
    w.line("return out;");
    w.close();
    w.blank();
    w.line("@fragment");
    w.open(format!(
        "fn {SPRITE_FS}(in: VertexOut) -> @location(0) vec4<f32> {{"
    ));
    if render.blend == crate::ir::Blend::Opaque {
        w.line("// An opaque strip: written as is, depth included.");
        w.line("return vec4<f32>(in.color.rgb, 1.0);");
    } else {
        w.line("// Soft across the strip, as a sprite is towards its rim.");
        w.line("let a = in.color.a * (1.0 - in.uv.y * in.uv.y);");
        w.line("return vec4<f32>(in.color.rgb * a, a);");
    }
    w.close();
    Some(w.finish("render", SPRITE_VS))
}
