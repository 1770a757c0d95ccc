//! The simulation pass: fused, or one half of the split layout.

use super::super::*;
use super::*;
use crate::codegen::blocks::Block;
use crate::codegen::desc::{AgeStorage, ParticleLayout};
use crate::codegen::registry::Resource;
use crate::ir::{AttrRole, Contact, Integrator, OpKind, Trigger};

/// The simulation pass (or one half of it, for the split layout).
pub fn update_module(s: SystemRef<'_>, layout: &ParticleLayout, phase: Phase) -> Module {
    let fx = s.fx;
    let (pass, entry) = match phase {
        Phase::Fused => ("update", "update"),
        Phase::Velocity => ("velocity", "velocity"),
        Phase::Position => ("position", "position"),
    };
    let mut w = Writer::new(s, layout);
    let mut binds = vec![
        Resource::Globals,
        Resource::Params,
        Resource::StateCurrent,
        Resource::StateNext,
    ];
    let kills_here = phase != Phase::Velocity
        || fx
            .ops
            .iter()
            .any(|o| matches!(&o.kind, OpKind::Collide(c) if c.contact == Contact::Kill));
    if kills_here {
        binds.extend(death_binds(fx));
    }
    if !fx.sub_emitters.is_empty() {
        binds.push(Resource::Events);
    }
    w.header(pass);
    w.particle_struct();
    w.globals_struct();
    w.params_struct();
    w.alloc_structs(&binds);
    w.bindings(&binds);
    w.neighbor_sums_binding();
    if phase != Phase::Position {
        w.depth_map_bindings();
    }
    let trail = if phase != Phase::Velocity {
        w.trail_binding(false)
    } else {
        None
    };
    if kills_here
        && let Some(b) = death_block(fx)
        && binds.contains(&Resource::Counters)
    {
        w.use_block(b);
    }
    // One store per invocation: the step of a particle is a function whose
    // every exit returns the particle, live or dead, and the entry point
    // writes what it returns. On lavapipe every store site costs a loop
    // over the SIMD lanes whether a lane takes it or not.
    let lane = w.lifetime_lane();
    w.line("// The particle `p` marked dead.");
    w.open("fn killed(p: Particle) -> Particle {");
    w.line("var d = p;");
    w.line(format!("d.{lane} = 0.0;"));
    w.line("return d;");
    w.close();
    w.blank();
    w.line("// One step of the particle in `slot`: what the entry point stores.");
    w.open("fn step_particle(slot: u32, p: Particle) -> Particle {");
    w.line("// A dead slot stays dead in the buffer this step writes.");
    w.open(format!("if (!(p.{lane} > 0.0)) {{"));
    w.line("return p;");
    w.close();
    let verlet = fx.integrator == Integrator::Verlet;
    let (vel_in, vel_out) = match (phase, verlet) {
        (_, false) => (VelLanes::Velocity, VelLanes::Velocity),
        (Phase::Fused, true) => (VelLanes::PreviousPosition, VelLanes::PreviousPosition),
        (Phase::Velocity, true) => (VelLanes::PreviousPosition, VelLanes::Velocity),
        (Phase::Position, true) => (VelLanes::Velocity, VelLanes::PreviousPosition),
    };
    w.load_particle(vel_in, AgeStorage::Age);
    if fx.step_roots().into_iter().any(|h| fx.uses_random(h)) {
        w.use_block(Block::Random);
        let id = w.attr_role(AttrRole::RandomId);
        w.line(format!(
            "let rng = stream_key(globals.seed, globals.step, u32({id}));"
        ));
    }
    if phase != Phase::Position {
        w.velocity_phase();
    }
    if phase != Phase::Velocity {
        w.integrate();
        for op in fx.kill_ops() {
            w.kill_op(op);
        }
    }
    if phase != Phase::Velocity {
        let continuous = |t: &Trigger| matches!(t, Trigger::Continuous { .. });
        let roots = w.event_roots(continuous);
        w.ensure_values(&roots);
        w.record_events(continuous);
    }
    if trail.is_some() {
        w.line("// Every TRAIL_EVERY steps the new position enters the ring, over the");
        w.line("// oldest; the trail shader finds the newest from the step number.");
        w.open("if (globals.step % TRAIL_EVERY == 0u) {");
        w.line("trail[slot * TRAIL_LENGTH + (globals.step / TRAIL_EVERY) % TRAIL_LENGTH] = vec4<f32>(a_position, 1.0);");
        w.close();
    }
    let value = w.particle_value(vel_out, AgeStorage::Age);
    w.line(format!("return {value};"));
    w.close();
    w.blank();
    if !fx.sub_emitters.is_empty() {
        w.record_event_fns();
    }
    w.entry_point(entry, "slot", range_guard(fx));
    w.line("dst[slot] = step_particle(slot, src[slot]);");
    w.close();
    w.finish(pass, entry)
}
