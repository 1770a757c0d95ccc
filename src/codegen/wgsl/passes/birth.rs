//! The birth pass: one invocation per newborn, each running its emitter.

use super::super::*;
use crate::codegen::blocks::Block;
use crate::codegen::desc::{AgeStorage, ParticleLayout};
use crate::codegen::registry::Resource;
use crate::ir::{
    AttrRole, Attribute, Emitter, Expr, Falloff, Handle, Integrator, Op, OpKind, SpawnShape,
};

/// The birth pass: one invocation per newborn, each running its emitter.
pub fn birth_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Module {
    let fx = s.fx;
    let mut w = Writer::new(s, layout);
    let mut binds = vec![Resource::Globals, Resource::Params, Resource::StateNext];
    match fx.allocator {
        crate::ir::Allocator::CpuHeap => {
            binds.push(Resource::SpawnSlots);
            w.use_block(Block::HeapBirth);
        }
        crate::ir::Allocator::GpuFreeList => {
            binds.extend([Resource::Counters, Resource::FreeList]);
            w.use_block(Block::FreeListBirth);
        }
    }
    w.use_block(Block::Random);
    w.use_block(Block::Spawn);
    if !fx.spawn_meshes.is_empty() {
        binds.push(Resource::SpawnMeshes);
        w.use_block(Block::SpawnMesh);
    }
    w.header("birth");
    w.particle_struct();
    w.globals_struct();
    w.params_struct();
    w.alloc_structs(&binds);
    w.bindings(&binds);
    let trail = w.trail_binding(false);
    w.entry_point("birth", "index", "globals.spawn_total");
    if fx.emitters.is_empty() {
        // Never dispatched (no births are ever counted on the CPU); kept
        // for the uniform layouts naga reports of it.
        w.line("// No Spawn node: this system is born only from events.");
        w.close();
        return w.finish("birth", "birth");
    }
    w.line("let target_slot = acquire_slot(index);");
    w.line("if (target_slot == NO_SLOT) {");
    w.line("    return;");
    w.line("}");
    w.line("let rng = stream_key(globals.seed, globals.step, index);");
    let n = fx.emitters.len();
    // Where along the emitter's motion in the step this birth is (0 its
    // start, 1 its end): an emitter's births are spread evenly between.
    let along = |w: &mut Writer<'_>, e: &str| {
        w.line(format!(
            "let along = (f32(index - {e}.start) + 0.5) / f32(max({e}.count, 1u));"
        ));
    };
    if n == 1 {
        along(&mut w, "globals.emitters[0u]");
        w.line("dst[target_slot] = spawn_0(rng, along);");
    } else {
        w.line("var particle: Particle;");
        // Emitters own consecutive ranges of this step's births.
        w.line("var emitter = 0u;");
        for i in 1..n {
            w.line(format!("if (index >= globals.emitters[{i}u].start) {{"));
            w.line(format!("    emitter = {i}u;"));
            w.line("}");
        }
        along(&mut w, "globals.emitters[emitter]");
        w.open("switch emitter {");
        for i in 0..n {
            if i + 1 == n {
                w.line(format!("default: {{ particle = spawn_{i}(rng, along); }}"));
            } else {
                w.line(format!(
                    "case {i}u: {{ particle = spawn_{i}(rng, along); }}"
                ));
            }
        }
        w.close();
        w.line("dst[target_slot] = particle;");
    }
    if trail.is_some() {
        w.line("// The whole ring starts at the birth point: no strip reaches back");
        w.line("// to the slot's last occupant.");
        w.line(format!(
            "let born_at = vec4<f32>(dst[target_slot].{}, 1.0);",
            w.position_lane()
        ));
        w.open("for (var k = 0u; k < TRAIL_LENGTH; k++) {");
        w.line("trail[target_slot * TRAIL_LENGTH + k] = born_at;");
        w.close();
    }
    w.close();
    w.blank();
    for (i, e) in fx.emitters.iter().enumerate() {
        w.emitter_fn(i, e);
    }
    w.finish("birth", "birth")
}

impl Writer<'_> {
    pub(crate) fn emitter_fn(&mut self, i: usize, e: &Emitter) {
        self.reset_values();
        let start = self.out.len();
        self.line(format!("// emitter `{}`", e.name.escape_default()));
        self.open(format!("fn spawn_{i}(rng: u32, along: f32) -> Particle {{"));
        self.line(format!("let xf = globals.emitters[{i}u].transform;"));
        self.line(format!("let xf0 = globals.emitters[{i}u].prev_transform;"));
        // Shape samples use their own sites, far from the expressions' ones.
        let r = |k: u32| format!("rand01(rng, {}u)", 0x10000 + k);
        let sample = match &e.shape {
            SpawnShape::Point { at } => format!("spawn_point({}, {}, {})", konst3(*at), r(0), r(1)),
            SpawnShape::Sphere {
                center,
                radius,
                surface,
            } => format!(
                "spawn_sphere({}, {}, {surface}, {}, {}, {})",
                konst3(*center),
                lit(*radius),
                r(0),
                r(1),
                r(2)
            ),
            SpawnShape::Box { center, half } => format!(
                "spawn_box({}, {}, {}, {}, {})",
                konst3(*center),
                konst3(*half),
                r(0),
                r(1),
                r(2)
            ),
            SpawnShape::Disc {
                center,
                normal,
                radius,
            } => format!(
                "spawn_disc({}, {}, {}, {}, {})",
                konst3(*center),
                konst3(*normal),
                lit(*radius),
                r(0),
                r(1)
            ),
            SpawnShape::Cone {
                apex,
                axis,
                angle,
                radius,
            } => format!(
                "spawn_cone({}, {}, {}, {}, {}, {}, {}, {})",
                konst3(*apex),
                konst3(*axis),
                lit(*angle),
                lit(*radius),
                r(0),
                r(1),
                r(2),
                r(3)
            ),
            SpawnShape::Mesh {
                base,
                triangles,
                volume: false,
                ..
            } => format!(
                "spawn_mesh_surface({base}u, {triangles}u, {}, {}, {})",
                r(0),
                r(1),
                r(2)
            ),
            SpawnShape::Mesh {
                base,
                triangles,
                volume: true,
                lo,
                hi,
            } => format!(
                "spawn_mesh_volume(rng, {base}u, {triangles}u, {}, {})",
                konst3(*lo),
                konst3(*hi)
            ),
        };
        self.line(format!("let s = {sample};"));
        self.line("let direction = normalize((xf * vec4<f32>(s.direction, 0.0)).xyz);");
        self.line("let at = (xf * vec4<f32>(s.position, 1.0)).xyz;");
        self.line("let at0 = (xf0 * vec4<f32>(s.position, 1.0)).xyz;");
        self.line("// The birth point's velocity as the emitter moved over the step.");
        self.line("let emitter_velocity = select(vec3<f32>(0.0), (at - at0) / globals.dt, globals.dt > 0.0);");
        // Exact where the emitter stood still (`mix` would round).
        let position = "at0 + (at - at0) * along";
        self.newborn(position, &e.name, e.span, start, &e.init);
    }

    /// The rest of a spawn function, after its shape (or its parent's
    /// record) gave `direction`: the newborn's locals at their defaults
    /// (`position` from `position`; the lines since `start` traced to the
    /// emitter `name`), its `init`, a positive lifetime, the Verlet start,
    /// and the particle returned.
    pub(crate) fn newborn(
        &mut self,
        position: &str,
        name: &str,
        span: crate::diag::Span,
        start: usize,
        init: &[(Handle<Attribute>, Handle<Expr>)],
    ) {
        let fields = self.layout.fields.clone();
        for f in &fields {
            let local = particle_wgsl_name(f);
            let value = match f.role {
                AttrRole::Position => position.to_string(),
                // "Never dies of age": 1e30 s, not f32::MAX, which naga's
                // WGSL writer prints as a decimal past f32::MAX that
                // browsers' WGSL compilers (Tint) refuse.
                AttrRole::Lifetime => "1e30".to_string(),
                AttrRole::RandomId => "f32(pcg(rng ^ 0x5bd1e995u) >> 8u)".to_string(),
                _ => konst([0.0; 4], f.ty),
            };
            self.line(format!("var {local} = {value};"));
        }
        self.regions.push(Region {
            range: start..self.out.len(),
            node: name.to_string(),
            span,
        });
        self.spawn_inits(name, span, init);
        let lifetime = self.attr_role(AttrRole::Lifetime);
        self.line("// A lifetime that is not positive would read as a dead slot.");
        self.line(format!("{lifetime} = max({lifetime}, 1e-6);"));
        let verlet = self.fx.integrator == Integrator::Verlet && !self.fx.is_stateless();
        if verlet {
            self.verlet_start();
        }
        let age = if self.fx.is_stateless() {
            AgeStorage::BirthTime
        } else {
            AgeStorage::Age
        };
        if verlet {
            // Taylor start: x_prev = x0 - v0 dt + a0 dt^2 / 2, so Verlet follows
            // x0 + v0 t + a t^2 / 2 exactly under constant acceleration. The
            // velocity lanes hold the previous position under Verlet.
            let v = self.attr_role(AttrRole::Velocity);
            self.line(format!(
                "{v} = a_position - ({v} - 0.5 * accel * globals.dt) * globals.dt_prev;"
            ));
        }
        let value = self.particle_value(VelLanes::Velocity, age);
        self.line(format!("return {value};"));
        self.close();
        self.blank();
    }

    /// An emitter's `init` written over the newborn's defaults, each line
    /// traced to the emitter `name`.
    pub(crate) fn spawn_inits(
        &mut self,
        name: &str,
        span: crate::diag::Span,
        init: &[(Handle<Attribute>, Handle<Expr>)],
    ) {
        for (attr, value) in init {
            let start = self.out.len();
            self.ensure_values(&[*value]);
            let v = self.expr(*value);
            let attr_name = self.attr_name(*attr);
            self.line(format!("{attr_name} = {v};"));
            self.wrote(*attr);
            self.regions.push(Region {
                range: start..self.out.len(),
                node: name.to_string(),
                span,
            });
        }
    }

    /// `accel`: the acceleration forces give a newborn, for the Verlet start.
    pub(crate) fn verlet_start(&mut self) {
        self.line("var accel = vec3<f32>(0.0);");
        let ops: Vec<Op> = self
            .fx
            .velocity_ops()
            .filter(|o| o.kind.is_acceleration())
            .cloned()
            .collect();
        for op in &ops {
            let roots = self.fx.op_exprs(op);
            self.region(op, |w| {
                if roots.iter().any(|r| w.fx.uses_random(*r)) {
                    // Forces that draw random numbers start from zero instead.
                    return;
                }
                w.ensure_values(&roots);
                w.open("{");
                if let OpKind::Attractor { falloff, .. } | OpKind::Vortex { falloff, .. } = &op.kind
                    && *falloff != Falloff::Constant
                {
                    w.use_block(Block::Math);
                }
                let a = w.acceleration(op);
                w.line(format!("accel += {a};"));
                w.close();
            });
        }
    }
}
