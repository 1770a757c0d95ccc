//! The uniforms' bytes, laid out at the offsets naga computed for the
//! variable-length `Globals` and `Params`, with the fixed entries from
//! [`crate::structs`] (pure; the executor uploads them from the commands
//! that carry them).

use glam::Mat4;

use super::RuntimeError;
use crate::codegen::desc::PipelineDesc;
use crate::structs::{Collider, Emitter};

/// What the globals uniform holds for one step (or between steps).
#[derive(Clone, Copy, Debug)]
pub struct GlobalsInput<'a> {
    /// The effect's random seed.
    pub seed: u32,
    /// The step's number.
    pub step: u32,
    /// Simulated seconds at the start of the step.
    pub time: f32,
    /// The step's length in seconds.
    pub dt: f32,
    /// The previous step's length (Verlet's velocity; `dt` on step 0).
    pub dt_prev: f32,
    /// Slots the per-particle passes cover.
    pub range: u32,
    /// Births this step, all emitters together.
    pub spawn_total: u32,
    /// Per emitter: the first of this step's births and how many.
    pub starts: &'a [(u32, u32)],
    /// Each emitter's transform (world from emitter), by emitter index;
    /// the identity where missing.
    pub emitter_xf: &'a [Mat4],
    /// Each emitter's transform at the start of the step; `emitter_xf`
    /// where missing (an emitter that did not move).
    pub emitter_prev: &'a [Mat4],
    /// Each movable collider's transform (world from local), in the
    /// description's `movable_colliders` order.
    pub collider_xf: &'a [Mat4],
}

/// The globals uniform's bytes, at the offsets naga gave `struct Globals`;
/// the emitter and collider entries are [`Emitter`] and [`Collider`]. A
/// member the shaders must have and do not (a description out of step
/// with this runtime) is an internal error, never a value silently left
/// out.
pub fn globals_bytes(desc: &PipelineDesc, g: &GlobalsInput<'_>) -> Result<Vec<u8>, RuntimeError> {
    let mut out = vec![0u8; desc.globals.size as usize];
    let mut put = |member: &str, bytes: &[u8]| -> Result<(), RuntimeError> {
        let at = desc.globals.offset(member).map(|a| a as usize);
        match at.and_then(|a| out.get_mut(a..a + bytes.len())) {
            Some(slot) => {
                slot.copy_from_slice(bytes);
                Ok(())
            }
            None => Err(RuntimeError::Internal(format!(
                "the globals of system `{}` have no room for `{member}`",
                desc.system
            ))),
        }
    };
    put("time", &g.time.to_le_bytes())?;
    put("dt", &g.dt.to_le_bytes())?;
    put("dt_prev", &g.dt_prev.to_le_bytes())?;
    put("step", &g.step.to_le_bytes())?;
    put("seed", &g.seed.to_le_bytes())?;
    put("range", &g.range.to_le_bytes())?;
    put("spawn_total", &g.spawn_total.to_le_bytes())?;
    put("capacity", &desc.capacity.to_le_bytes())?;
    let emitters: Vec<Emitter> = g
        .starts
        .iter()
        .enumerate()
        .map(|(i, &(start, count))| {
            let now = g.emitter_xf.get(i).copied().unwrap_or(Mat4::IDENTITY);
            let before = g.emitter_prev.get(i).copied().unwrap_or(now);
            (now, before, start, count)
        })
        .map(|(now, before, start, count)| Emitter {
            transform: now.to_cols_array_2d(),
            prev_transform: before.to_cols_array_2d(),
            start,
            count,
            pad0: 0,
            pad1: 0,
        })
        .collect();
    if !emitters.is_empty() {
        put("emitters", bytemuck::cast_slice(&emitters))?;
    }
    let colliders: Vec<Collider> = g
        .collider_xf
        .iter()
        .map(|m| Collider {
            world_from_local: m.to_cols_array_2d(),
            local_from_world: m.inverse().to_cols_array_2d(),
            scale: m.x_axis.truncate().length(),
            pad0: 0,
            pad1: 0,
            pad2: 0,
        })
        .collect();
    if !colliders.is_empty() {
        put("colliders", bytemuck::cast_slice(&colliders))?;
    }
    Ok(out)
}

/// The params uniform's bytes, each parameter's components at the offset
/// naga gave it.
pub fn params_bytes(desc: &PipelineDesc, values: &[[f32; 4]]) -> Vec<u8> {
    let mut bytes = vec![0u8; desc.params_size as usize];
    for (p, v) in desc.params.iter().zip(values) {
        let at = p.offset as usize;
        let n = p.ty.width();
        bytes[at..at + 4 * n].copy_from_slice(bytemuck::cast_slice(&v[..n]));
    }
    bytes
}
