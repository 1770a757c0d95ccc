//! Operations: forces, `Set`, drag and wind (the velocity phase), death
//! rules, and integration.

use super::super::blocks::Block;
use super::*;
use crate::ir::{AttrRole, Falloff, Integrator, KillRule, NoiseKind, Op, OpKind, Trigger};

impl Writer<'_> {
    pub(crate) fn region<T>(&mut self, op: &Op, body: impl FnOnce(&mut Self) -> T) -> T {
        let start = self.out.len();
        let r = body(self);
        self.regions.push(Region {
            range: start..self.out.len(),
            node: op.name.clone(),
            span: op.span,
        });
        r
    }

    /// The acceleration of a force op as an expression, after any lines it needs.
    pub(crate) fn acceleration(&mut self, op: &Op) -> String {
        let pos = self.attr_role(AttrRole::Position);
        match &op.kind {
            OpKind::Accelerate(a) => self.expr(*a),
            OpKind::Attractor {
                center,
                strength,
                falloff,
                radius,
            } => {
                let (c, s) = (self.expr(*center), self.expr(*strength));
                let d = self.fresh("d");
                let r = self.fresh("r");
                let acc = self.fresh("acc");
                self.line(format!("let {d} = {c} - {pos};"));
                self.line(format!("let {r} = length({d});"));
                let mut f = format!("{s}{}", self.falloff(*falloff, &r));
                if let Some(rad) = radius {
                    f = format!("select(0.0, {f}, {r} < {})", lit(*rad));
                }
                self.line(format!(
                    "let {acc} = select(vec3<f32>(0.0), {d} / {r}, {r} > 1e-6) * {f};"
                ));
                acc
            }
            OpKind::Vortex {
                center,
                axis,
                strength,
                falloff,
                radius,
                pull,
            } => {
                let (c, s) = (self.expr(*center), self.expr(*strength));
                let axis = konst3(*axis);
                let d = self.fresh("d");
                let radial = self.fresh("radial");
                let r = self.fresh("r");
                let acc = self.fresh("acc");
                self.line(format!("let {d} = {pos} - {c};"));
                self.line(format!("let {radial} = {d} - dot({d}, {axis}) * {axis};"));
                self.line(format!("let {r} = max(length({radial}), 1e-6);"));
                let mask = match radius {
                    Some(rad) => format!(" * select(0.0, 1.0, {r} < {})", lit(*rad)),
                    None => String::new(),
                };
                let mut a = format!(
                    "cross({axis}, {radial}) / {r} * ({s}{}){mask}",
                    self.falloff(*falloff, &r)
                );
                if let Some(p) = pull {
                    let p = self.expr(*p);
                    a = format!("{a} - {radial} / {r} * ({p}){mask}");
                }
                self.line(format!("let {acc} = {a};"));
                acc
            }
            OpKind::Turbulence {
                strength,
                scale,
                noise,
                speed,
            } => {
                self.use_block(Block::Noise);
                let s = self.expr(*strength);
                let drift = if *speed != 0.0 {
                    format!(
                        " + vec3<f32>(0.0, globals.time * {}, 0.0)",
                        lit(*speed / *scale)
                    )
                } else {
                    String::new()
                };
                let f = match noise {
                    NoiseKind::Curl => "curl_noise",
                    NoiseKind::Value => "value_noise3",
                };
                format!("{f}({pos} * {}{drift}) * {s}", lit(1.0 / *scale))
            }
            _ => unreachable!("only force ops have an acceleration"),
        }
    }

    pub(crate) fn falloff(&self, f: Falloff, r: &str) -> String {
        match f {
            Falloff::Constant => String::new(),
            Falloff::Linear => format!(" * falloff_linear({r})"),
            Falloff::InverseSquare => format!(" * falloff_inverse_square({r})"),
        }
    }

    /// The velocity phase: every force, `Set` and collision in order. A
    /// particle a `Stick` collider caught skips them all.
    pub(crate) fn velocity_phase(&mut self) {
        let stuck = self.fx.attr(AttrRole::Stuck).map(|h| self.attr_name(h));
        if let Some(s) = &stuck {
            self.open(format!("if ({s} == 0.0) {{"));
        }
        let ops: Vec<Op> = self.fx.velocity_ops().cloned().collect();
        for op in &ops {
            self.velocity_op(op);
        }
        if stuck.is_some() {
            self.close();
            // Lets written inside the guard are out of scope after it.
            self.values.clear();
        }
    }

    /// One velocity-phase op, with its value lets first.
    pub(crate) fn velocity_op(&mut self, op: &Op) {
        let mut roots = self.fx.op_exprs(op);
        if matches!(op.kind, OpKind::Collide(_)) {
            // The `when` of the events a contact may record.
            roots.extend(self.event_roots(|t| match t {
                Trigger::Death => true,
                Trigger::Contact { collider } => *collider == op.name,
                Trigger::Continuous { .. } => false,
            }));
        }
        self.region(op, |w| {
            w.line(format!(
                "// {} ({})",
                op.name.escape_default(),
                op.kind_name
            ));
            w.ensure_values(&roots);
            w.open("{");
            w.velocity_op_body(op);
            w.close();
        });
    }

    pub(crate) fn velocity_op_body(&mut self, op: &Op) {
        let vel = self.attr_role(AttrRole::Velocity);
        match &op.kind {
            OpKind::Drag(k) => {
                let k = self.expr(*k);
                self.line(format!("{vel} *= exp(-({k}) * globals.dt);"));
            }
            OpKind::Wind { velocity, coupling } => {
                let (w, c) = (self.expr(*velocity), self.expr(*coupling));
                self.line(format!(
                    "{vel} += ({w} - {vel}) * (1.0 - exp(-({c}) * globals.dt));"
                ));
            }
            OpKind::Set { attr, value } => {
                let v = self.expr(*value);
                let name = self.attr_name(*attr);
                self.line(format!("{name} = {v};"));
                self.wrote(*attr);
            }
            OpKind::Collide(c) => self.collide(c, &op.name),
            k if k.is_acceleration() => {
                if let OpKind::Attractor { falloff, .. } | OpKind::Vortex { falloff, .. } = k
                    && *falloff != Falloff::Constant
                {
                    self.use_block(Block::Math);
                }
                let a = self.acceleration(op);
                self.line(format!("{vel} += {a} * globals.dt;"));
            }
            _ => unreachable!("kills are not velocity operations"),
        }
        if !matches!(op.kind, OpKind::Set { .. }) {
            self.wrote_role(AttrRole::Velocity);
        }
        if matches!(op.kind, OpKind::Collide(_)) {
            self.wrote_role(AttrRole::Position);
            self.wrote_role(AttrRole::Stuck);
        }
    }

    /// Returns the particle dead from the update's `step_particle` (the
    /// entry point's one store writes it). `known` deaths (by age, with
    /// lifetimes the CPU computed) need no report.
    pub(crate) fn kill_now(&mut self, known: bool) {
        if known {
            self.record_events(|t| *t == Trigger::Death);
            self.line("return killed(p);");
        } else {
            self.open("if (report_death(slot)) {");
            self.record_events(|t| *t == Trigger::Death);
            self.line("return killed(p);");
            self.close();
        }
    }

    pub(crate) fn kill_op(&mut self, op: &Op) {
        let OpKind::Kill(rule) = &op.kind else {
            unreachable!("kill ops only")
        };
        let mut roots = self.fx.op_exprs(op);
        roots.extend(self.event_roots(|t| *t == Trigger::Death));
        self.region(op, |w| {
            w.line(format!(
                "// {} ({})",
                op.name.escape_default(),
                op.kind_name
            ));
            w.ensure_values(&roots);
            let pos = w.attr_role(AttrRole::Position);
            let cond = match rule {
                KillRule::Age => format!(
                    "{} > {}",
                    w.attr_role(AttrRole::Age),
                    w.attr_role(AttrRole::Lifetime)
                ),
                KillRule::Volume { shape, inside } => {
                    let hit = w.sdf(shape, &pos);
                    if *inside {
                        format!("{hit}.w < 0.0")
                    } else {
                        format!("{hit}.w > 0.0")
                    }
                }
                KillRule::SpeedBelow(e) => {
                    let e = w.expr(*e);
                    format!("length({}) < {e}", w.attr_role(AttrRole::Velocity))
                }
                KillRule::When(e) => w.expr(*e),
            };
            w.open(format!("if ({cond}) {{"));
            let known = matches!(rule, KillRule::Age) && w.fx.cpu_lifetimes;
            w.kill_now(known);
            w.close();
        });
    }

    pub(crate) fn integrate(&mut self) {
        let pos = self.attr_role(AttrRole::Position);
        let vel = self.attr_role(AttrRole::Velocity);
        let age = self.attr_role(AttrRole::Age);
        let name = match self.fx.integrator {
            Integrator::SemiImplicitEuler => "semi-implicit Euler",
            Integrator::Verlet => "Verlet: x' = 2x - x_prev + a dt^2",
        };
        self.line(format!("// integrate ({name})"));
        self.line(format!("{pos} += {vel} * globals.dt;"));
        self.line(format!("{age} += globals.dt;"));
        self.wrote_role(AttrRole::Position);
        self.wrote_role(AttrRole::Age);
    }
}
