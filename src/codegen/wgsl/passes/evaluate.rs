//! Stateless effects: the state now from the birth records (the closed form).

use super::super::*;
use crate::codegen::desc::{AgeStorage, ParticleLayout};
use crate::codegen::registry::Resource;
use crate::ir::{ClosedForm, Statefulness};

/// Stateless effects: the particles' state now, from their birth records.
pub fn evaluate_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Module {
    let fx = s.fx;
    let Statefulness::Stateless(form) = &fx.statefulness else {
        unreachable!("only stateless effects are evaluated")
    };
    let mut w = Writer::new(s, layout);
    let binds = [
        Resource::Globals,
        Resource::StateCurrent,
        Resource::StateNext,
    ];
    w.header("evaluate");
    w.particle_struct();
    w.globals_struct();
    w.bindings(&binds);
    w.entry_point("evaluate", "slot", "globals.range");
    w.skip_dead();
    w.load_particle(VelLanes::Velocity, AgeStorage::BirthTime);
    w.closed_form(form);
    if fx.has_kill_age() {
        w.line("if (a_age > a_lifetime) {");
        let lane = w.lifetime_lane();
        w.line(format!("    dst[slot].{lane} = 0.0;"));
        w.line("    return;");
        w.line("}");
    }
    let value = w.particle_value(VelLanes::Velocity, AgeStorage::Age);
    w.line(format!("dst[slot] = {value};"));
    w.close();
    w.finish("evaluate", "evaluate")
}

impl Writer<'_> {
    /// Position and velocity at age `a_age` from birth values, for
    /// v' = accel + wind - damping v.
    pub(crate) fn closed_form(&mut self, form: &ClosedForm) {
        let a = konst3(form.accel);
        self.line("let t = a_age;");
        if form.damping == 0.0 {
            self.line("// x = x0 + v0 t + a t^2 / 2");
            self.line(format!(
                "a_position = a_position + a_velocity * t + 0.5 * {a} * t * t;"
            ));
            self.line(format!("a_velocity = a_velocity + {a} * t;"));
        } else {
            let k = lit(form.damping);
            let wind = konst3(form.wind_term);
            self.line("// v -> v_inf exponentially at rate k; x integrates it.");
            self.line(format!("let v_inf = ({a} + {wind}) / {k};"));
            self.line(format!("let decay = exp(-{k} * t);"));
            self.line(format!(
                "a_position = a_position + v_inf * t + (a_velocity - v_inf) * ((1.0 - decay) / {k});"
            ));
            self.line("a_velocity = v_inf + (a_velocity - v_inf) * decay;");
        }
    }
}
