//! The default view of an effect: the author's `view: View(..)` when the
//! file has one; otherwise frame its emitters and colliders (from the IR)
//! and where its particles go (from a short probe run).

use glam::Vec3;

#[cfg(not(target_arch = "wasm32"))]
use super::RenderError;
#[cfg(not(target_arch = "wasm32"))]
use super::camera::Aabb;
use super::camera::Camera;
use crate::codegen::Compiled;
#[cfg(not(target_arch = "wasm32"))]
use crate::runtime::{Gpu, Simulation};
#[cfg(not(target_arch = "wasm32"))]
use crate::scene;

/// Steps the probe runs at most.
pub const PROBE_STEPS: u32 = 300;

/// The effect's own `view`, if it has one (pure).
pub fn authored_camera(compiled: &Compiled, aspect: f32) -> Option<Camera> {
    compiled.view.as_ref().map(|v| {
        let mut c = Camera::look_at(Vec3::from(v.eye), Vec3::from(v.target), aspect);
        c.fov_y = v.fov_degrees.to_radians();
        c
    })
}

/// A camera that shows the effect over its first `steps` steps of `dt`
/// with the given parameter values: the author's `view` when the file has
/// one (no probe run); otherwise the scene's box from the IR, grown by
/// where 98% of the particles (of every system) are at a few moments of a
/// probe simulation
/// (at most [`PROBE_STEPS`] steps), then dropped onto any ground plane.
/// Waits for the probe run (natively only; a browser app frames
/// [`crate::scene::framed_bounds`] or steps a probe itself): the probe is
/// a whole [`Simulation`] on `gpu` (its buffers and pipelines, dropped at
/// the end), stepped and read back about six times, waiting for the GPU.
#[cfg(not(target_arch = "wasm32"))]
pub fn default_camera(
    gpu: &Gpu,
    compiled: &Compiled,
    params: &[(String, Vec<f32>)],
    steps: u32,
    dt: f32,
    aspect: f32,
) -> Result<Camera, RenderError> {
    if let Some(c) = authored_camera(compiled, aspect) {
        return Ok(c);
    }
    let gpu_err = |e: crate::runtime::RuntimeError| RenderError::Gpu(e.to_string());
    let mut bounds = scene::scene_bounds(compiled.irs());
    let mut sim = Simulation::new(gpu, compiled).map_err(gpu_err)?;
    for (name, value) in params {
        sim.set_param(name, value).map_err(gpu_err)?;
    }
    let steps = steps.clamp(1, PROBE_STEPS);
    let every = (steps / 6).max(1);
    let mut points = Vec::new();
    for k in 1..=steps {
        sim.step(dt).map_err(gpu_err)?;
        if k.is_multiple_of(every) || k == steps {
            for sys in sim.systems_mut() {
                let p = sys.particles().map_err(gpu_err)?;
                points.extend((0..p.len()).map(|i| Vec3::from_array(p.position(i))));
            }
        }
    }
    bounds.union(&Aabb::robust(&points, 0.98));
    scene::drop_onto_planes(compiled.irs(), &mut bounds);
    if bounds.is_empty() {
        bounds = scene::framed_bounds(compiled.irs());
    }
    Ok(Camera::framing(&bounds, aspect))
}
