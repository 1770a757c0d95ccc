//! Mesh particles (`render: Meshes(..)`): one instance of the mesh per
//! particle, its corners pulled from the `particle_mesh` buffer by the
//! vertex index (no vertex buffers, as every draw here), scaled, turned by
//! `orient`, shaded by the effect's light (constants of the file, folded
//! into the text) and written opaque with depth.

use super::super::*;
use super::render::{render_values, vertex_start};
use crate::codegen::desc::ParticleLayout;
use crate::codegen::registry::{self, Resource};
use crate::ir::{MeshOrient, MeshParticles};

/// The mesh particles' module, when the system draws meshes.
pub fn mesh_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Option<Module> {
    let render = s.fx.render.as_ref()?;
    let mesh = render.mesh.as_ref()?;
    let pass = "render";
    let mut w = Writer::new(s, layout);
    if mesh.orient == MeshOrient::Random {
        w.use_block(crate::codegen::blocks::Block::Random);
    }
    vertex_start(
        &mut w,
        pass,
        false,
        &["@location(2) normal: vec3<f32>,"],
        |w| w.line(registry::declaration(Resource::ParticleMesh)),
    );
    render_values(&mut w, render, "scale");
    let start = w.out.len();
    w.line("// Corner `vertex` of the unindexed mesh: its place, its face's normal.");
    w.line("let corner = particle_mesh[2u * vertex].xyz;");
    w.line("let face = particle_mesh[2u * vertex + 1u].xyz;");
    let span = match mesh.orient {
        MeshOrient::Rotation(h) => {
            w.ensure_values(&[h]);
            let angles = w.expr(h);
            w.line(format!("let turn = euler_xyz({angles});"));
            w.fx.exprs[h].span
        }
        MeshOrient::Random => {
            w.line("// A rotation of its own for its life: keyed by its slot and");
            w.line("// lifetime, uniform over rotations (Shoemake's quaternion).");
            w.line("let key = pcg(slot ^ pcg(bitcast<u32>(a_lifetime)));");
            w.line("let u = vec3<f32>(rand01(key, 0u), rand01(key, 1u), rand01(key, 2u));");
            w.line("let a = sqrt(1.0 - u.x);");
            w.line("let b = sqrt(u.x);");
            w.line("let q = vec4<f32>(a * sin(6.2831853 * u.y), a * cos(6.2831853 * u.y), b * sin(6.2831853 * u.z), b * cos(6.2831853 * u.z));");
            w.line("let turn = quat_matrix(q);");
            w.fx.exprs[render.size].span
        }
        MeshOrient::AlongVelocity => {
            w.line("// +z along the motion, +y as near world up as that allows;");
            w.line("// standing still: as modelled.");
            w.line("let moving = dot(a_velocity, a_velocity) > 1e-12;");
            w.line("let ahead = select(vec3<f32>(0.0, 0.0, 1.0), normalize(a_velocity), moving);");
            w.line("let level = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), abs(ahead.y) < 0.999);");
            w.line("let side = normalize(cross(level, ahead));");
            w.line("let turn = mat3x3<f32>(side, cross(ahead, side), ahead);");
            w.fx.exprs[render.size].span
        }
        MeshOrient::Modelled => {
            w.line("let turn = mat3x3<f32>(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);");
            w.fx.exprs[render.size].span
        }
    };
    w.line("let world = a_position + turn * (corner * scale);");
    w.line("out.clip = camera.view_proj * vec4<f32>(world, 1.0);");
    w.line("out.normal = turn * face;");
    w.line("out.uv = vec2<f32>(0.0);");
    w.line("out.color = color;");
    w.regions.push(Region {
        range: start..w.out.len(),
        node: "render".into(),
        span,
    });
    w.line("return out;");
    w.close();
    w.blank();
    helpers(&mut w, mesh);
    w.line("@fragment");
    w.open(format!(
        "fn {SPRITE_FS}(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {{"
    ));
    let l = mesh.light;
    w.line("// Two-sided: a face seen from behind is lit as its back.");
    w.line("let n = normalize(select(-in.normal, in.normal, front));");
    w.line(format!(
        "let diffuse = max(dot(n, {}), 0.0);",
        konst3(l.direction)
    ));
    w.line(format!(
        "let shade = {} + {} * diffuse;",
        lit(l.ambient),
        lit(1.0 - l.ambient)
    ));
    w.line("return vec4<f32>(in.color.rgb * shade, 1.0);");
    w.close();
    Some(w.finish(pass, SPRITE_VS))
}

/// The orientation helpers the vertex shader calls.
fn helpers(w: &mut Writer, mesh: &MeshParticles) {
    match mesh.orient {
        MeshOrient::Rotation(_) => {
            w.line("// Turned about x, then y, then z (radians).");
            w.open("fn euler_xyz(a: vec3<f32>) -> mat3x3<f32> {");
            w.line("let c = cos(a);");
            w.line("let s = sin(a);");
            w.line("let rx = mat3x3<f32>(1.0, 0.0, 0.0, 0.0, c.x, s.x, 0.0, -s.x, c.x);");
            w.line("let ry = mat3x3<f32>(c.y, 0.0, -s.y, 0.0, 1.0, 0.0, s.y, 0.0, c.y);");
            w.line("let rz = mat3x3<f32>(c.z, s.z, 0.0, -s.z, c.z, 0.0, 0.0, 0.0, 1.0);");
            w.line("return rz * ry * rx;");
            w.close();
            w.blank();
        }
        MeshOrient::Random => {
            w.line("// The rotation of a unit quaternion (x, y, z, w).");
            w.open("fn quat_matrix(q: vec4<f32>) -> mat3x3<f32> {");
            w.line("let x = q.x;");
            w.line("let y = q.y;");
            w.line("let z = q.z;");
            w.line("let r = q.w;");
            w.line("return mat3x3<f32>(");
            w.line(
                "    1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + z * r), 2.0 * (x * z - y * r),",
            );
            w.line(
                "    2.0 * (x * y - z * r), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + x * r),",
            );
            w.line(
                "    2.0 * (x * z + y * r), 2.0 * (y * z - x * r), 1.0 - 2.0 * (x * x + y * y),",
            );
            w.line(");");
            w.close();
            w.blank();
        }
        MeshOrient::AlongVelocity | MeshOrient::Modelled => {}
    }
}
