//! Where each attribute lives in a particle's storage.
//!
//! A particle is an array of `vec4<f32>` "lanes", like the paper's RGBA float
//! textures: lane 0 is position.xyz + age, lane 1 is velocity.xyz (or the
//! previous position, for Verlet) + lifetime. Other attributes are packed
//! into further lanes, largest first, each into the first lane with room,
//! so a particle moves as few bytes as possible. The packing is a pure
//! function of the IR, so generated code is stable.

use super::desc::{AgeStorage, FieldDesc, ParticleLayout, VelocityStorage};
use crate::ir::{AttrRole, Attribute, Handle, Integrator, System};

/// Lays out the attributes of an effect.
pub fn particle_layout(effect: &System) -> ParticleLayout {
    let mut fields = Vec::new();
    let mut lane_fill: Vec<u32> = vec![4, 4];
    let fixed = |role| match role {
        AttrRole::Position => Some((0, 0)),
        AttrRole::Age => Some((0, 3)),
        AttrRole::Velocity => Some((1, 0)),
        AttrRole::Lifetime => Some((1, 3)),
        _ => None,
    };
    // Fixed built-ins first, in arena order.
    for (_, a) in effect.attributes.iter() {
        if let Some((lane, component)) = fixed(a.role) {
            fields.push(FieldDesc {
                name: a.name.clone(),
                ty: a.ty,
                role: a.role,
                lane,
                component,
            });
        }
    }
    // Then the rest, widest first; ties keep declaration order.
    let mut rest: Vec<(Handle<Attribute>, &Attribute)> = effect
        .attributes
        .iter()
        .filter(|(_, a)| fixed(a.role).is_none())
        .collect();
    rest.sort_by_key(|(h, a)| (std::cmp::Reverse(a.ty.width()), *h));
    for (_, a) in rest {
        let w = a.ty.width() as u32;
        let lane = match lane_fill.iter().position(|used| 4 - used >= w) {
            Some(l) => l,
            None => {
                lane_fill.push(0);
                lane_fill.len() - 1
            }
        };
        let component = lane_fill[lane];
        lane_fill[lane] += w;
        fields.push(FieldDesc {
            name: a.name.clone(),
            ty: a.ty,
            role: a.role,
            lane: lane as u32,
            component,
        });
    }
    let lanes = lane_fill.len() as u32;
    ParticleLayout {
        lanes,
        stride: lanes * 16,
        fields,
        velocity_storage: match effect.integrator {
            Integrator::Verlet if !effect.is_stateless() => VelocityStorage::PreviousPosition,
            _ => VelocityStorage::Velocity,
        },
        age_storage: if effect.is_stateless() {
            AgeStorage::BirthTime
        } else {
            AgeStorage::Age
        },
    }
}

/// `xyzw` letters for `width` components starting at `component`.
pub fn swizzle(component: u32, width: usize) -> &'static str {
    let all = "xyzw";
    &all[component as usize..component as usize + width]
}
