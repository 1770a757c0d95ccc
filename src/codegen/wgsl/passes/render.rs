//! The sprite shader: camera-facing quads pulled from the particle buffer.

use super::super::*;
use crate::codegen::desc::ParticleLayout;
use crate::codegen::registry::{self, Resource};

/// Sprites: one camera-facing quad per live particle, read straight from
/// the particle buffer (the paper's "vertex texture" path). Stateless
/// effects evaluate their closed form here, as the paper's vertex program.
pub fn render_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Option<Module> {
    let render = s.fx.render.as_ref()?;
    if render.trail.is_some() {
        return super::trail::trail_module(s, layout);
    }
    if render.mesh.is_some() {
        return super::meshes::mesh_module(s, layout);
    }
    sprite_module(s, layout, false)
}

/// The quads beside the compute splat: the same sprite shader over the
/// slots the splat listed as too large to splat (instance `i` draws slot
/// `large_list_read[i]`, drawn indirect), so each sprite is drawn once.
pub fn render_large_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Option<Module> {
    if !super::splat::splats(s.fx) {
        return None;
    }
    sprite_module(s, layout, true)
}

fn sprite_module(s: SystemRef<'_>, layout: &ParticleLayout, large_only: bool) -> Option<Module> {
    let fx = s.fx;
    let render = fx.render.as_ref()?;
    let pass = if large_only { "render_large" } else { "render" };
    let mut w = Writer::new(s, layout);
    let textured = render.texture.is_some();
    let shape = &render.shape;
    let mut outputs = Vec::new();
    if shape.flipbook.is_some() {
        outputs.push("@location(2) @interpolate(flat) frame: f32,");
    }
    let soft = render.soft;
    if soft.is_some() {
        outputs.push("@location(3) view_depth: f32,");
    }
    vertex_start(&mut w, pass, large_only, &outputs, |w| {
        if textured {
            w.line(registry::declaration(Resource::SpriteTexture));
            w.line(registry::declaration(Resource::SpriteSampler));
        }
        if soft.is_some() {
            w.line(registry::declaration(Resource::SoftDepth));
        }
    });
    render_values(&mut w, render, "size");
    if let Some(book) = &shape.flipbook {
        let start = w.out.len();
        w.ensure_values(&[book.frame]);
        let frame = w.expr(book.frame);
        w.line(format!("out.frame = {frame};"));
        w.regions.push(Region {
            range: start..w.out.len(),
            node: "render".into(),
            span: w.fx.exprs[book.frame].span,
        });
    }
    w.line("// Two triangles: corners (-1,-1) (1,-1) (-1,1) / (-1,1) (1,-1) (1,1).");
    w.line("let corner_index = array<u32, 6>(0u, 1u, 2u, 2u, 1u, 3u)[vertex % 6u];");
    w.line("let corner = vec2<f32>(f32(corner_index & 1u), f32(corner_index >> 1u)) * 2.0 - 1.0;");
    if shape.is_plain() {
        w.line(
            "let world = a_position + (camera.right.xyz * corner.x + camera.up.xyz * corner.y) * size;",
        );
    } else {
        shaped_corner(&mut w, render);
    }
    w.line("out.clip = camera.view_proj * vec4<f32>(world, 1.0);");
    w.line("out.uv = corner;");
    w.line("out.color = color;");
    if soft.is_some() {
        w.line("out.view_depth = out.clip.w;");
    }
    w.line("return out;");
    w.close();
    w.blank();
    w.line("@fragment");
    w.open(format!(
        "fn {SPRITE_FS}(in: VertexOut) -> @location(0) vec4<f32> {{"
    ));
    let fade = match soft {
        Some(d) => {
            soft_fade(&mut w, d);
            " * fade"
        }
        None => "",
    };
    if textured {
        w.line("// The sprite's texture (straight alpha) over the quad, v down.");
        w.line("let st = vec2<f32>(in.uv.x, -in.uv.y) * 0.5 + 0.5;");
        match &shape.flipbook {
            None => w.line("let tex = textureSample(sprite_texture, sprite_sampler, st);"),
            Some(book) => flipbook_sample(&mut w, book),
        }
        if render.blend == crate::ir::Blend::Opaque {
            w.line("// An opaque cut-out: texels under half alpha are holes.");
            w.open("if (tex.a < 0.5) {");
            w.line("discard;");
            w.close();
            w.line("return vec4<f32>(in.color.rgb * tex.rgb, 1.0);");
        } else {
            w.line(format!("let a = in.color.a * tex.a{fade};"));
            w.line("return vec4<f32>(in.color.rgb * tex.rgb * a, a);");
        }
        w.close();
        return Some(w.finish(pass, SPRITE_VS));
    }
    w.line("let r2 = dot(in.uv, in.uv);");
    w.open("if (r2 > 1.0) {");
    w.line("discard;");
    w.close();
    if render.blend == crate::ir::Blend::Opaque {
        w.line("// An opaque disc: written as is, depth included.");
        w.line("return vec4<f32>(in.color.rgb, 1.0);");
    } else {
        w.line("// A soft round sprite: alpha falls to zero at the rim.");
        w.line(format!("let a = in.color.a * (1.0 - r2){fade};"));
        w.line("return vec4<f32>(in.color.rgb * a, a);");
    }
    w.close();
    Some(w.finish(pass, SPRITE_VS))
}

/// `let fade = ..`: a soft sprite's fragment fades linearly to 0 over the
/// last `d` world units before the scene's depth behind it (both
/// distances along the view axis: the fragment's own from its clip `w`,
/// the scene's from its NDC depth through the camera's `depth` row).
fn soft_fade(w: &mut Writer, d: f32) {
    w.line(format!(
        "// Soft: gone where it meets the scene, whole {} in front.",
        lit(d)
    ));
    w.line("let scene = textureLoad(soft_depth, vec2<i32>(in.clip.xy), 0);");
    w.line(format!("let behind = {};", view_depth("scene")));
    w.line(format!(
        "let fade = clamp((behind - in.view_depth) / {}, 0.0, 1.0);",
        lit(d)
    ));
}

/// The distance in front of the camera of the point at NDC depth `z` (a
/// WGSL expression), through the camera's `depth` row: what every soft
/// path compares the scene with the sprite by.
pub(super) fn view_depth(z: &str) -> String {
    format!("1.0 / (camera.depth.z * {z} + camera.depth.w)")
}

/// `world`, the corner's place, for a sprite that is turned, stretched
/// or oblong: its axes by `orient`, its half extents by `size` (and
/// `stretch`), the corner turned by `rotation` in its plane.
fn shaped_corner(w: &mut Writer, render: &crate::ir::Render) {
    use crate::ir::Orient;
    let shape = &render.shape;
    let start = w.out.len();
    let mut exprs = Vec::new();
    exprs.extend(shape.rotation);
    if let Orient::AlongVelocity { stretch } = shape.orient {
        exprs.push(stretch);
    }
    w.ensure_values(&exprs);
    w.line("var half = vec2<f32>(size);");
    match shape.orient {
        Orient::FaceCamera => {
            w.line("let axis_x = camera.right.xyz;");
            w.line("let axis_y = camera.up.xyz;");
        }
        Orient::AlongVelocity { stretch } => {
            let stretch = w.expr(stretch);
            w.line("// Along the velocity as the camera sees it: its part in the");
            w.line("// camera's plane (straight at the camera: no direction, no stretch).");
            w.line("let facing = cross(camera.right.xyz, camera.up.xyz);");
            w.line("let seen = a_velocity - facing * dot(a_velocity, facing);");
            w.line("let moving = dot(seen, seen) > 1e-12;");
            w.line("let axis_x = select(camera.right.xyz, normalize(seen), moving);");
            w.line("let axis_y = cross(facing, axis_x);");
            w.line(format!(
                "half.x *= select(1.0, max({stretch}, 0.0), moving);"
            ));
        }
        Orient::Fixed { normal } => {
            let (x, y) = plane_axes(normal);
            w.line(format!("// In the plane square to {}.", konst3(normal)));
            w.line(format!("let axis_x = {};", konst3(x)));
            w.line(format!("let axis_y = {};", konst3(y)));
        }
    }
    match shape.rotation {
        Some(r) => {
            let r = w.expr(r);
            w.line(format!("let spin = vec2<f32>(cos({r}), sin({r}));"));
            w.line("let local = corner * half;");
            w.line("let turned = vec2<f32>(spin.x * local.x - spin.y * local.y, spin.y * local.x + spin.x * local.y);");
        }
        None => w.line("let turned = corner * half;"),
    }
    w.line("let world = a_position + axis_x * turned.x + axis_y * turned.y;");
    w.regions.push(Region {
        range: start..w.out.len(),
        node: "render".into(),
        span: w.fx.exprs[render.size].span,
    });
}

/// Two unit axes spanning the plane square to the unit `n`, right-handed
/// (`x` cross `y` is `n`): `x` level (no y part) unless `n` is vertical.
fn plane_axes(n: [f32; 3]) -> ([f32; 3], [f32; 3]) {
    let n = glam::Vec3::from(n);
    let x = if n.y.abs() < 0.999 {
        glam::Vec3::Y.cross(n).normalize()
    } else {
        glam::Vec3::X
    };
    let y = n.cross(x).normalize();
    (x.into(), y.into())
}

/// `let tex = ..` from a flipbook: cell `floor(frame)` (wrapped) of the
/// atlas, cross-faded into the next by the frame's fraction when it
/// blends.
fn flipbook_sample(w: &mut Writer, book: &crate::ir::Flipbook) {
    let (c, r) = (book.columns as f32, book.rows as f32);
    let cells = lit(c * r);
    w.line(format!(
        "// Flipbook: {} x {} cells, cell 0 at the top left, along rows.",
        book.columns, book.rows
    ));
    w.line(format!(
        "let k = in.frame - {cells} * floor(in.frame / {cells});"
    ));
    w.line(format!("let cell = min(floor(k), {cells} - 1.0);"));
    let at = |cell: &str| {
        format!(
            "(vec2<f32>({cell} - {c} * floor({cell} / {c}), floor({cell} / {c})) + st) / vec2<f32>({c}, {r})",
            c = lit(c),
            r = lit(r)
        )
    };
    w.line(format!(
        "let tex0 = textureSample(sprite_texture, sprite_sampler, {});",
        at("cell")
    ));
    if book.blend {
        w.line(format!(
            "let next = select(cell + 1.0, 0.0, cell + 1.0 >= {cells});"
        ));
        w.line(format!(
            "let tex1 = textureSample(sprite_texture, sprite_sampler, {});",
            at("next")
        ));
        w.line("let tex = mix(tex0, tex1, k - cell);");
    } else {
        w.line("let tex = tex0;");
    }
}

/// `let {size_name} = ..; let color = ..;`: the render's size (a trail's
/// width) and colour, traced to the file's `render` for naga's errors.
pub(super) fn render_values(w: &mut Writer, render: &crate::ir::Render, size_name: &str) {
    let start = w.out.len();
    w.ensure_values(&[render.size, render.color]);
    let size = w.expr(render.size);
    let color = w.expr(render.color);
    w.line(format!("let {size_name} = {size};"));
    w.line(format!("let color = {color};"));
    w.regions.push(Region {
        range: start..w.out.len(),
        node: "render".into(),
        span: w.fx.exprs[render.size].span,
    });
}

/// What every sprite-like vertex shader begins with: the structs, the
/// bindings (`extra` declares the pass's own), and the vertex entry point
/// up to the live particle's `a_*` locals of the instance's slot (through
/// the sort's order when sorted, the splat's list of large sprites when
/// `large_only`); a dead slot leaves with a vertex outside the clip volume.
pub(super) fn vertex_start(
    w: &mut Writer,
    pass: &str,
    large_only: bool,
    outputs: &[&str],
    extra: impl FnOnce(&mut Writer),
) {
    let fx = w.fx;
    w.header(pass);
    w.particle_struct();
    w.globals_struct();
    w.params_struct();
    w.line("// Set by the app each frame; right/up span the sprite plane.");
    w.gpu_struct::<crate::structs::CameraUniform>();
    w.open("struct VertexOut {");
    w.line("@builtin(position) clip: vec4<f32>,");
    w.line("@location(0) uv: vec2<f32>,");
    w.line("@location(1) color: vec4<f32>,");
    for o in outputs {
        w.line(*o);
    }
    w.close();
    w.blank();
    w.bindings(&[Resource::Globals, Resource::Params, Resource::StateCurrent]);
    // The large quads of the splat path draw from its list; order does not
    // matter there (the splat path is for additive effects).
    let sorted = fx.sort != crate::ir::Sort::None && !large_only;
    if sorted {
        // Draw order from the sort (read-only here; the network writes it).
        w.line(registry::read_only_declaration(Resource::SortOrder).unwrap_or_default());
    }
    w.line(registry::declaration(Resource::Camera));
    if large_only {
        w.line(registry::declaration(Resource::LargeListRead));
    }
    extra(w);
    w.blank();
    w.line("@vertex");
    if large_only {
        w.open(format!("fn {SPRITE_VS}(@builtin(vertex_index) vertex: u32, @builtin(instance_index) instance: u32) -> VertexOut {{"));
        w.line("var out: VertexOut;");
        w.line("let p = &src[large_list_read[instance]];");
    } else if sorted {
        w.open(format!("fn {SPRITE_VS}(@builtin(vertex_index) vertex: u32, @builtin(instance_index) instance: u32) -> VertexOut {{"));
        w.line("var out: VertexOut;");
        w.line("// Instance i draws the slot at position i of the sorted order;");
        w.line("// positions past the occupied range are padding.");
        w.line("let slot = sort_order[instance];");
        w.open(format!("if (slot >= {}) {{", super::range_guard(fx)));
        w.line("out.clip = vec4<f32>(2.0, 2.0, 2.0, 1.0);");
        w.line("return out;");
        w.close();
        w.line("let p = &src[slot];");
    } else {
        w.open(format!("fn {SPRITE_VS}(@builtin(vertex_index) vertex: u32, @builtin(instance_index) slot: u32) -> VertexOut {{"));
        w.line("var out: VertexOut;");
        w.line("let p = &src[slot];");
    }
    w.load_live_particle(
        &["out.clip = vec4<f32>(2.0, 2.0, 2.0, 1.0);", "return out;"],
        Some("// Dead: a point outside the clip volume, so nothing is drawn."),
    );
}
