//! Colliders: signed distances of planes, spheres and boxes (fixed or
//! movable), and the bounce, stick and kill responses.

use super::super::blocks::Block;
use super::*;
use crate::ir::{AttrRole, Collide, Contact, MeshShape, Shape};

impl Writer<'_> {
    /// Signed distance and normal of a shape at `p` (world space).
    pub(crate) fn sdf(&mut self, shape: &Shape, p: &str) -> String {
        self.use_block(Block::Shapes);
        let hit = match shape {
            Shape::Plane { normal, offset } => {
                format!("sd_plane({p}, {}, {})", konst3(*normal), lit(*offset))
            }
            Shape::Sphere { center, radius, .. } => {
                format!("sd_sphere({p}, {}, {})", konst3(*center), lit(*radius))
            }
            Shape::Box { center, half, .. } => {
                format!("sd_box({p}, {}, {})", konst3(*center), konst3(*half))
            }
            Shape::Mesh(m) => return self.mesh_lookup(m, p),
        };
        let inside = matches!(
            shape,
            Shape::Sphere { inside: true, .. } | Shape::Box { inside: true, .. }
        );
        if inside {
            format!("inverted({hit})")
        } else {
            hit
        }
    }

    /// The depth-map lookup of a mesh collider at `p` (its own space): the
    /// maps combined with the paper's rule into (normal, f), f = +1e30 off
    /// every map's footprint (no collision).
    pub(crate) fn mesh_lookup(&mut self, m: &MeshShape, p: &str) -> String {
        self.use_block(Block::DepthMapLookup);
        let first = self.depth_maps_used as usize;
        self.depth_maps_used += m.maps.len() as u32;
        self.line(format!(
            "// mesh \"{}\": {} depth maps, combined",
            m.file.escape_default(),
            m.maps.len()
        ));
        self.line("var dm_hit = vec4<f32>(0.0, 0.0, 0.0, DM_FAR);");
        self.open("{");
        self.line(format!("let p = {p};"));
        self.line("var acc = dm_none();");
        let text = crate::depthmap::lookup::maps_wgsl(
            &m.maps,
            &|k| format!("depth_maps[{}]", first + k),
            &|k| format!("depth_map_{}", first + k),
        );
        for l in text.lines() {
            self.line(l.strip_prefix("    ").unwrap_or(l));
        }
        self.line("dm_hit = vec4<f32>(acc.n, acc.f);");
        self.close();
        "dm_hit".to_string()
    }

    pub(crate) fn collide(&mut self, c: &Collide) {
        let pos = self.attr_role(AttrRole::Position);
        let vel = self.attr_role(AttrRole::Velocity);
        self.line(format!("let pred = {pos} + {vel} * globals.dt;"));
        if let (None, Shape::Plane { normal, offset }) = (c.movable, &c.shape)
            && let Some((axis, sign)) = axis_of(*normal)
        {
            return self.collide_axis_plane(c, axis, sign, *offset);
        }
        // A container box keeps particles `radius` off its walls by colliding
        // with the box shrunk by the radius. Testing the nearest wall against
        // the radius instead left a particle near an edge, pushed off one
        // wall, inside the other wall's band.
        let shrink = c.radius > 0.0 && matches!(c.shape, Shape::Box { inside: true, .. });
        let local_radius = match c.movable {
            Some(_) => format!("{} / xf.scale", lit(c.radius)),
            None => lit(c.radius),
        };
        let sdf = |w: &mut Self, p: &str| match &c.shape {
            Shape::Box { center, half, .. } if shrink => {
                w.use_block(Block::Shapes);
                format!(
                    "inverted(sd_box({p}, {}, max({} - vec3<f32>({local_radius}), vec3<f32>(0.0))))",
                    konst3(*center),
                    konst3(*half)
                )
            }
            shape => w.sdf(shape, p),
        };
        match c.movable {
            Some(i) => {
                self.line(format!("let xf = globals.colliders[{i}u];"));
                self.line("let local = (xf.local_from_world * vec4<f32>(pred, 1.0)).xyz;");
                let hit = sdf(self, "local");
                self.line(format!("let hit_local = {hit};"));
                self.line(
                    "let hit = vec4<f32>(normalize((xf.world_from_local * vec4<f32>(hit_local.xyz, 0.0)).xyz), hit_local.w * xf.scale);",
                );
            }
            None => {
                let hit = sdf(self, "pred");
                self.line(format!("let hit = {hit};"));
            }
        }
        let radius = if shrink { lit(0.0) } else { lit(c.radius) };
        self.open(format!("if (hit.w < {radius}) {{"));
        self.line("let n = hit.xyz;");
        self.line(format!("let depth = {radius} - hit.w;"));
        match c.contact {
            Contact::Bounce => {
                let e = lit(c.restitution);
                self.line(format!("let vn = dot({vel}, n);"));
                self.line(format!("var v = {vel};"));
                self.open("if (vn < 0.0) {");
                let keep = if c.friction == 0.0 {
                    String::new()
                } else {
                    format!("{} * ", lit(1.0 - c.friction))
                };
                self.line(format!("v = {keep}({vel} - vn * n) - {e} * vn * n;"));
                self.close();
                // Reflect the penetration (scaled by restitution), then place
                // the particle so that integration lands it there.
                let push = lit(1.0 + c.restitution);
                self.line(format!("{vel} = v;"));
                self.line(format!(
                    "{pos} = pred + n * (depth * {push}) - v * globals.dt;"
                ));
            }
            Contact::Stick => {
                self.line(format!("{vel} = vec3<f32>(0.0);"));
                self.line(format!("{pos} = pred + n * depth;"));
                let stuck = self.attr_role(AttrRole::Stuck);
                self.line(format!("{stuck} = 1.0;"));
            }
            Contact::Kill => self.kill_now(false),
        }
        self.close();
    }

    /// A fixed plane whose normal is an axis (the ground, a wall): the same
    /// response as [`Self::collide`], written per component. Shaders are
    /// compiled without fast-math, so `dot(v, vec3(0, 1, 0))` keeps its
    /// multiplications by zero; on a CPU adapter those are real work.
    pub(crate) fn collide_axis_plane(
        &mut self,
        c: &Collide,
        axis: usize,
        positive: bool,
        offset: f32,
    ) {
        let pos = self.attr_role(AttrRole::Position);
        let vel = self.attr_role(AttrRole::Velocity);
        let k = ["x", "y", "z"][axis];
        let (neg, add) = if positive { ("", "+=") } else { ("-", "-=") };
        let radius = lit(c.radius);
        self.line(format!(
            "// plane normal {neg}{k}: distance and normal speed are one component"
        ));
        self.line(format!("let dist = {neg}pred.{k} - {};", lit(offset)));
        self.open(format!("if (dist < {radius}) {{"));
        self.line(format!("let depth = {radius} - dist;"));
        self.line("var q = pred;");
        match c.contact {
            Contact::Bounce => {
                self.line(format!("var v = {vel};"));
                self.open(format!("if ({neg}{vel}.{k} < 0.0) {{"));
                if c.friction != 0.0 {
                    self.line(format!("v = {} * v;", lit(1.0 - c.friction)));
                }
                self.line(format!("v.{k} = {} * {vel}.{k};", lit(-c.restitution)));
                self.close();
                self.line(format!("q.{k} {add} depth * {};", lit(1.0 + c.restitution)));
                self.line(format!("{vel} = v;"));
                self.line(format!("{pos} = q - v * globals.dt;"));
            }
            Contact::Stick => {
                self.line(format!("q.{k} {add} depth;"));
                self.line(format!("{vel} = vec3<f32>(0.0);"));
                self.line(format!("{pos} = q;"));
                let stuck = self.attr_role(AttrRole::Stuck);
                self.line(format!("{stuck} = 1.0;"));
            }
            Contact::Kill => self.kill_now(false),
        }
        self.close();
    }
}

/// `Some((axis, positive))` when `n` is exactly a coordinate axis.
pub(crate) fn axis_of(n: [f32; 3]) -> Option<(usize, bool)> {
    let axis = n.iter().position(|c| c.abs() == 1.0)?;
    let others_zero = (0..3).filter(|i| *i != axis).all(|i| n[i] == 0.0);
    others_zero.then_some((axis, n[axis] > 0.0))
}
