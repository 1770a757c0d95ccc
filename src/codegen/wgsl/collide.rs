//! Colliders: signed distances of planes, spheres and boxes (fixed or
//! movable), and the bounce, stick and kill responses.

use super::super::blocks::Block;
use super::super::registry::{self, Resource};
use super::*;
use crate::ir::{AttrRole, Collide, Contact, MeshShape, Shape, Trigger};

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
            Shape::Mesh(_) => unreachable!("mesh colliders are swept: Writer::mesh_lookup"),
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

    /// The swept depth-map lookup of a mesh collider (its own space) from
    /// `from` (the position) to `to` (the predicted position): the
    /// tunnelling guard ([`crate::depthmap`]'s module doc). The step is
    /// clipped to the hull of its maps' boxes padded by `radius` (local
    /// units), and sampled at n evenly spaced points, n = clamp(ceil(length
    /// / spacing), 1, MAX_SUBSTEPS), spacing = the finest map's texel + 2
    /// radius; the first sample closer than `radius` is the contact. The
    /// boxes and texels come from the maps' `DmMap`s, so a rebaked mesh
    /// needs no new shader. Declares `dm_hit` (normal, f; f = DM_FAR
    /// without contact) and `dm_at` (where). A step shorter than the
    /// spacing that ends inside the boxes is the plain lookup at `to`.
    pub(crate) fn mesh_lookup(&mut self, m: &MeshShape, from: &str, to: &str, radius: &str) {
        use crate::depthmap::lookup;
        self.use_block(Block::DepthMapLookup);
        let first = self.depth_maps_used as usize;
        self.depth_maps_used += m.maps.len() as u32;
        let map = |k: usize| format!("depth_maps[{}]", first + k);
        self.line(format!(
            "// mesh \"{}\": {} depth maps, combined, swept from the position to the prediction",
            m.file.escape_default(),
            m.maps.len()
        ));
        self.line("var dm_hit = vec4<f32>(0.0, 0.0, 0.0, DM_FAR);");
        self.line(format!("var dm_at = {to};"));
        self.open("{");
        self.line(format!("let a = {from};"));
        self.line(format!("let b = {to};"));
        self.line("var span = vec2<f32>(1.0, 0.0);");
        self.line("var spacing = DM_FAR;");
        for k in 0..m.maps.len() {
            self.line(format!(
                "span = dm_hull(span, dm_span({}, a, b, {radius}));",
                map(k)
            ));
            self.line(format!("spacing = min(spacing, {}.c.z);", map(k)));
        }
        self.open("if span.x <= span.y {");
        self.line(format!(
            "let steps = dm_substeps(length(b - a) * (span.y - span.x), spacing + 2.0 * {radius});"
        ));
        self.open("for (var i = 1u; i <= steps; i++) {");
        self.line("let p = mix(a, b, span.x + (span.y - span.x) * f32(i) / f32(steps));");
        self.line("var acc = dm_none();");
        // The normal-index texture (`normals: Table`), where a map has codes.
        let table = m.reads_normal_table().then(|| {
            self.use_block(Block::DepthMapNormalTable);
            registry::entry(Resource::NormalTable).name
        });
        let text = lookup::maps_wgsl(
            &m.maps,
            lookup::DEFAULT_DISTANCE,
            table.as_deref(),
            &map,
            &|k| format!("depth_map_{}", first + k),
        );
        for l in text.lines() {
            self.line(l.strip_prefix("    ").unwrap_or(l));
        }
        self.open(format!("if acc.f < {radius} {{"));
        self.line("dm_hit = vec4<f32>(acc.n, acc.f);");
        self.line("dm_at = p;");
        self.line("break;");
        self.close();
        self.close();
        self.close();
        self.close();
    }

    pub(crate) fn collide(&mut self, c: &Collide, name: &str) {
        let pos = self.attr_role(AttrRole::Position);
        let vel = self.attr_role(AttrRole::Velocity);
        self.line(format!("let pred = {pos} + {vel} * globals.dt;"));
        if let (None, Shape::Plane { normal, offset }) = (c.movable, &c.shape)
            && let Some((axis, sign)) = axis_of(*normal)
        {
            return self.collide_axis_plane(c, name, axis, sign, *offset);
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
        // Where the response starts from: the prediction, or for a mesh the
        // first contact along the step.
        let mut at = "pred";
        match (c.movable, &c.shape) {
            (Some(i), Shape::Mesh(m)) => {
                self.line(format!("let xf = globals.colliders[{i}u];"));
                self.line("let local = (xf.local_from_world * vec4<f32>(pred, 1.0)).xyz;");
                self.line(format!(
                    "let local_from = (xf.local_from_world * vec4<f32>({pos}, 1.0)).xyz;"
                ));
                self.mesh_lookup(m, "local_from", "local", &local_radius);
                self.line(
                    "let hit = vec4<f32>(normalize((xf.world_from_local * vec4<f32>(dm_hit.xyz, 0.0)).xyz), dm_hit.w * xf.scale);",
                );
                self.line("let at = (xf.world_from_local * vec4<f32>(dm_at, 1.0)).xyz;");
                at = "at";
            }
            (None, Shape::Mesh(m)) => {
                self.mesh_lookup(m, &pos, "pred", &local_radius);
                self.line("let hit = dm_hit;");
                at = "dm_at";
            }
            (Some(i), _) => {
                self.line(format!("let xf = globals.colliders[{i}u];"));
                self.line("let local = (xf.local_from_world * vec4<f32>(pred, 1.0)).xyz;");
                let hit = sdf(self, "local");
                self.line(format!("let hit_local = {hit};"));
                self.line(
                    "let hit = vec4<f32>(normalize((xf.world_from_local * vec4<f32>(hit_local.xyz, 0.0)).xyz), hit_local.w * xf.scale);",
                );
            }
            (None, _) => {
                let hit = sdf(self, "pred");
                self.line(format!("let hit = {hit};"));
            }
        }
        let radius = if shrink { lit(0.0) } else { lit(c.radius) };
        let touch = self.touch_begin(name);
        self.open(format!("if (hit.w < {radius}) {{"));
        self.touch_mark(touch);
        self.line("let n = hit.xyz;");
        self.line(format!("let depth = {radius} - hit.w;"));
        match c.contact {
            Contact::Bounce => {
                let e = lit(c.restitution);
                self.line(format!("let vn = dot({vel}, n);"));
                self.line(format!("var v = {vel};"));
                self.open("if (vn < 0.0) {");
                self.contact_events(name);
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
                    "{pos} = {at} + n * (depth * {push}) - v * globals.dt;"
                ));
            }
            Contact::Stick => {
                self.stick_events(name);
                self.line(format!("{vel} = vec3<f32>(0.0);"));
                self.line(format!("{pos} = {at} + n * depth;"));
                let stuck = self.attr_role(AttrRole::Stuck);
                self.line(format!("{stuck} = 1.0;"));
            }
            Contact::Kill => {
                self.contact_events(name);
                self.kill_now(false);
            }
        }
        self.close();
        self.touch_end(touch);
    }

    /// A fixed plane whose normal is an axis (the ground, a wall): the same
    /// response as [`Self::collide`], written per component. Shaders are
    /// compiled without fast-math, so `dot(v, vec3(0, 1, 0))` keeps its
    /// multiplications by zero; on a CPU adapter those are real work.
    pub(crate) fn collide_axis_plane(
        &mut self,
        c: &Collide,
        name: &str,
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
        let touch = self.touch_begin(name);
        self.open(format!("if (dist < {radius}) {{"));
        self.touch_mark(touch);
        self.line(format!("let depth = {radius} - dist;"));
        self.line("var q = pred;");
        match c.contact {
            Contact::Bounce => {
                self.line(format!("var v = {vel};"));
                self.open(format!("if ({neg}{vel}.{k} < 0.0) {{"));
                self.contact_events(name);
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
                self.stick_events(name);
                self.line(format!("q.{k} {add} depth;"));
                self.line(format!("{vel} = vec3<f32>(0.0);"));
                self.line(format!("{pos} = q;"));
                let stuck = self.attr_role(AttrRole::Stuck);
                self.line(format!("{stuck} = 1.0;"));
            }
            Contact::Kill => {
                self.contact_events(name);
                self.kill_now(false);
            }
        }
        self.close();
        self.touch_end(touch);
    }

    /// The contact events of collider `name`, recorded where a particle
    /// moves into it and did not touch it the step before (so a contact
    /// fires once however many steps it lasts; see [`Self::touch_begin`]).
    fn contact_events(&mut self, name: &str) {
        let fires = |t: &Trigger| matches!(t, Trigger::Contact { collider } if collider == name);
        if self.fx.sub_emitters.iter().any(|s| fires(&s.on)) {
            self.open("if (!was_touching) {");
            self.record_events(fires);
            self.close();
        }
    }

    /// A stuck particle skips its collisions, so it sticks once.
    fn stick_events(&mut self, name: &str) {
        self.contact_events(name);
    }

    /// Where collider `name` has contact events: its bit in the hidden
    /// `contacts` attribute, and `was_touching` / `touching` declared.
    fn touch_begin(&mut self, name: &str) -> Option<u32> {
        let bit = self.fx.contact_bit(name)?;
        let contacts = self.attr_role(AttrRole::Contacts);
        self.line(format!(
            "let was_touching = (u32({contacts}) & {}u) != 0u;",
            1u32 << bit
        ));
        self.line("var touching = false;");
        Some(bit)
    }

    fn touch_mark(&mut self, bit: Option<u32>) {
        if bit.is_some() {
            self.line("touching = true;");
        }
    }

    /// The collider's bit set or cleared for the next step.
    fn touch_end(&mut self, bit: Option<u32>) {
        let Some(bit) = bit else { return };
        let contacts = self.attr_role(AttrRole::Contacts);
        let mask = 1u32 << bit;
        self.line(format!(
            "{contacts} = f32(select(u32({contacts}) & {}u, u32({contacts}) | {mask}u, touching));",
            !mask
        ));
        self.wrote_role(AttrRole::Contacts);
    }
}

/// `Some((axis, positive))` when `n` is exactly a coordinate axis.
pub(crate) fn axis_of(n: [f32; 3]) -> Option<(usize, bool)> {
    let axis = n.iter().position(|c| c.abs() == 1.0)?;
    let others_zero = (0..3).filter(|i| *i != axis).all(|i| n[i] == 0.0);
    others_zero.then_some((axis, n[axis] > 0.0))
}
