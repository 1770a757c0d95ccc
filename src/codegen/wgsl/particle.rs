//! Particle storage: the `Particle` struct of vec4 lanes, loading a slot into
//! `a_*` locals and writing them back (Verlet's previous position and the
//! stateless birth time converted on the way).

use super::super::desc::AgeStorage;
use super::super::layout::swizzle;
use super::*;
use crate::ir::AttrRole;

impl Writer<'_> {
    /// Locals `a_*` from the particle `p`.
    /// Loads `p` as drawn or sorted now: leaves with the `dead` lines for a
    /// dead slot (after the comment `why`, if any), loads the attributes,
    /// and for a stateless effect evaluates the closed form and leaves with
    /// `dead` again once the particle has outlived its lifetime.
    ///
    /// The passes that only read (draw, splat, sort keys) bind `p` as a
    /// pointer, `let p = &src[slot];`, so each component is loaded where it
    /// is used and the lanes a pass never reads are never loaded: on
    /// lavapipe every per-lane load is a loop over the SIMD group, and the
    /// splat reads 5 of the fountain's 8 floats.
    pub(crate) fn load_live_particle(&mut self, dead: &[&str], why: Option<&str>) {
        let fx = self.fx;
        let lane = self.lifetime_lane();
        self.open(format!("if (!(p.{lane} > 0.0)) {{"));
        if let Some(why) = why {
            self.line(why);
        }
        for l in dead {
            self.line(l);
        }
        self.close();
        let stateless = fx.is_stateless();
        let age = if stateless {
            AgeStorage::BirthTime
        } else {
            AgeStorage::Age
        };
        let vel = if fx.integrator == crate::ir::Integrator::Verlet && !stateless {
            VelLanes::PreviousPosition
        } else {
            VelLanes::Velocity
        };
        self.load_particle(vel, age);
        if let crate::ir::Statefulness::Stateless(form) = &fx.statefulness {
            self.closed_form(form);
            if fx.has_kill_age() {
                self.open("if (a_age > a_lifetime) {");
                for l in dead {
                    self.line(l);
                }
                self.close();
            }
        }
    }

    pub(crate) fn load_particle(&mut self, vel: VelLanes, age: AgeStorage) {
        let fields = self.layout.fields.clone();
        for f in &fields {
            let lane = format!("p.l{}", f.lane);
            let read = if f.ty.width() == 4 {
                lane
            } else {
                format!("{lane}.{}", swizzle(f.component, f.ty.width()))
            };
            let name = particle_wgsl_name(f);
            match f.role {
                AttrRole::Velocity if vel == VelLanes::PreviousPosition => self.line(format!(
                    "var {name} = (a_position - {read}) / globals.dt_prev;"
                )),
                AttrRole::Age if age == AgeStorage::BirthTime => {
                    self.line(format!("var {name} = globals.time - {read};"))
                }
                _ => self.line(format!("var {name} = {read};")),
            }
        }
    }

    /// `Particle(...)` from the locals.
    pub(crate) fn particle_value(&self, vel: VelLanes, age: AgeStorage) -> String {
        let mut lanes = Vec::new();
        for lane in 0..self.layout.lanes {
            let mut parts: Vec<(u32, String, usize)> = self
                .layout
                .fields
                .iter()
                .filter(|f| f.lane == lane)
                .map(|f| {
                    let name = particle_wgsl_name(f);
                    let v = match f.role {
                        AttrRole::Velocity if vel == VelLanes::PreviousPosition => {
                            "a_position - a_velocity * globals.dt".to_string()
                        }
                        AttrRole::Age if age == AgeStorage::BirthTime => "globals.time".to_string(),
                        _ => name,
                    };
                    (f.component, v, f.ty.width())
                })
                .collect();
            parts.sort_by_key(|p| p.0);
            if let [(0, v, 4)] = parts.as_slice() {
                lanes.push(v.clone());
                continue;
            }
            let mut args = Vec::new();
            let mut at = 0;
            for (c, v, w) in parts {
                while at < c {
                    args.push("0.0".to_string());
                    at += 1;
                }
                args.push(v);
                at += w as u32;
            }
            while at < 4 {
                args.push("0.0".to_string());
                at += 1;
            }
            lanes.push(format!("vec4<f32>({})", args.join(", ")));
        }
        format!("Particle({})", lanes.join(", "))
    }

    /// The lanes of the stored position (`l0.xyz`).
    pub(crate) fn position_lane(&self) -> String {
        let f = self
            .layout
            .field(AttrRole::Position)
            .expect("position is always stored");
        format!("l{}.{}", f.lane, swizzle(f.component, 3))
    }

    /// The trail's ring, when the effect draws trails: declared (read-only
    /// for the vertex shader, which may not write storage), and its length
    /// and spacing as constants.
    pub(crate) fn trail_binding(&mut self, read_only: bool) -> Option<crate::ir::Trail> {
        use crate::codegen::registry::{self, Resource};
        let t = self.fx.render.as_ref().and_then(|r| r.trail)?;
        self.line(if read_only {
            registry::read_only_declaration(Resource::Trail).unwrap_or_default()
        } else {
            registry::declaration(Resource::Trail)
        });
        self.line(format!("const TRAIL_LENGTH: u32 = {}u;", t.length));
        self.line(format!("const TRAIL_EVERY: u32 = {}u;", t.every));
        Some(t)
    }

    pub(crate) fn lifetime_lane(&self) -> String {
        let f = self
            .layout
            .field(AttrRole::Lifetime)
            .expect("lifetime is always stored");
        format!("l{}.{}", f.lane, swizzle(f.component, 1))
    }

    pub(crate) fn particle_struct(&mut self) {
        self.line("// One particle: vec4 lanes, as the paper's RGBA float textures.");
        self.open("struct Particle {");
        for lane in 0..self.layout.lanes {
            let names: Vec<String> = self
                .layout
                .fields
                .iter()
                .filter(|f| f.lane == lane)
                .map(|f| {
                    let w = f.ty.width();
                    format!("{}.{}", f.name, swizzle(f.component, w))
                })
                .collect();
            self.line(format!("l{lane}: vec4<f32>, // {}", names.join(", ")));
        }
        self.close();
        self.blank();
    }
}
