//! An effect running on a device: the [`Simulation`], its systems, and
//! its non-blocking core.
//!
//! A simulation holds one [`RunningSystem`] per system of the effect, the
//! [`Events`] buffers they share, and what is the effect's: the clock, the
//! parameters and the camera's eye. [`Simulation::try_step`] steps every
//! system in file order (a parent's events of a step reach the systems
//! after it in that step, those before it in the next), once the readback
//! each one decides with has arrived; it never waits. A caller that must
//! not block (a browser's frame callback) calls `try_step` each frame and
//! steps again on a later frame when it returns `false`; the blocking
//! helpers in `super::blocking` (`step`, `finish`; native only) wait
//! instead.
//!
//! The rule of the API: what names a node (an emitter, a collider) goes to
//! the system that has it; what the effect shares (a step, a parameter,
//! the camera) goes to every system; a query is either one system's
//! ([`Simulation::system`]) or says it is over all of them
//! ([`Simulation::live`], [`Simulation::totals`]).

use std::sync::Arc;

use glam::Mat4;

use super::RuntimeError;
use super::device::Gpu;
use super::resources::Events;
use super::step::StepStats;
use super::system::{RunningSystem, StepContext};
use crate::codegen::Compiled;

/// The sort's buffers read back: `(keys, order)` by draw position.
pub type SortState = (Vec<u32>, Vec<u32>);

/// A compiled effect instantiated on a device: its running systems.
pub struct Simulation {
    pub(super) gpu: Gpu,
    compiled: Arc<Compiled>,
    pub(super) systems: Vec<RunningSystem>,
    step: u32,
    time: f64,
    /// The parameters' values, in declaration order (the effect's
    /// [`Compiled::params`]; every system has the same ones in that order).
    params: Vec<[f32; 4]>,
    params_dirty: bool,
}

// An engine keeps its simulations in its own resources (Bevy's render
// world, across threads): natively they stay `Send + Sync`.
#[cfg(not(target_arch = "wasm32"))]
const _: fn() = || {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Simulation>();
};

impl Simulation {
    /// Creates the buffers and pipelines of every system of an effect on
    /// `gpu`. Fails with a message saying what to change when a system
    /// exceeds the device ([`RuntimeError::Limit`]).
    ///
    /// Allocates on the GPU, per system: two particle buffers of its whole
    /// capacity, the uniforms, counters and readback ring, the allocator's
    /// and the sort's buffers, a compute pipeline and two bind groups per
    /// pass, and the mesh colliders' depth maps, which it bakes now (one
    /// submission per mesh collider); and one `Events` buffer (and its
    /// dispatch arguments) the systems share when the effect has
    /// sub-emitters. Does not wait for the GPU.
    pub fn new(gpu: &Gpu, compiled: &Compiled) -> Result<Simulation, RuntimeError> {
        let compiled = Arc::new(compiled.clone());
        let events = Events::new(gpu, &compiled);
        let systems = (0..compiled.systems.len())
            .map(|i| RunningSystem::new(gpu, &compiled, i, events.clone()))
            .collect::<Result<Vec<_>, _>>()?;
        let params = compiled.params.iter().map(|p| p.default).collect();
        Ok(Simulation {
            gpu: gpu.clone(),
            compiled,
            systems,
            step: 0,
            time: 0.0,
            params,
            params_dirty: true,
        })
    }

    /// The effect this simulation runs.
    pub fn compiled(&self) -> &Compiled {
        &self.compiled
    }

    /// The device it runs on.
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// Every system, in file order (one in the one-system form).
    pub fn systems(&self) -> &[RunningSystem] {
        &self.systems
    }

    /// The system called `name` (in the one-system form, the effect's
    /// name).
    pub fn system(&self, name: &str) -> Option<&RunningSystem> {
        self.systems.iter().find(|s| s.name() == name)
    }

    /// The system called `name`, mutably: to read its particles or its
    /// sort (stepping is the effect's: [`Self::try_step`]).
    pub fn system_mut(&mut self, name: &str) -> Option<&mut RunningSystem> {
        self.systems.iter_mut().find(|s| s.name() == name)
    }

    /// Every system, mutably (to read each one's particles).
    pub fn systems_mut(&mut self) -> &mut [RunningSystem] {
        &mut self.systems
    }

    /// Steps run so far.
    pub fn steps(&self) -> u32 {
        self.step
    }

    /// Simulated seconds so far.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Live particles of every system together, each as of its newest step
    /// whose readback has arrived.
    pub fn live(&self) -> u64 {
        self.systems.iter().map(|s| s.live() as u64).sum()
    }

    /// The stats of every system summed, per step, for the steps whose
    /// readbacks have arrived from every system, in step order.
    pub fn totals(&self) -> Vec<StepStats> {
        let steps = self
            .systems
            .iter()
            .map(|s| s.stats().len())
            .min()
            .unwrap_or(0);
        (0..steps)
            .map(|i| {
                let mut t = StepStats::default();
                for s in &self.systems {
                    let r = &s.stats()[i];
                    t.step = r.step;
                    t.spawned += r.spawned;
                    t.dropped = t.dropped.saturating_add(r.dropped);
                    t.died += r.died;
                    t.live += r.live;
                    t.events += r.events;
                    t.events_dropped += r.events_dropped;
                }
                t
            })
            .collect()
    }

    /// Sets the camera's eye every sorted system measures distances from
    /// (back to front); takes effect from the next step. The default is
    /// the effect's `view` eye, or a point framing its emitters and
    /// colliders from the front, a little above
    /// ([`crate::scene::default_eye`]). CPU only: the eye goes up with the
    /// next step's sort uniform.
    pub fn set_camera(&mut self, eye: glam::Vec3) {
        for s in &mut self.systems {
            s.frame.eye = eye.to_array();
        }
    }

    /// Changes a parameter of the effect (every system reads it); takes
    /// effect from the next step. Fails with [`RuntimeError::UnknownParam`]
    /// or [`RuntimeError::ParamValue`] (the wrong number of components, a
    /// number that is not finite, or one outside the range of a place in
    /// any system that reads it). CPU only: the params uniforms are
    /// uploaded with the next step.
    pub fn set_param(&mut self, name: &str, value: &[f32]) -> Result<(), RuntimeError> {
        let params = &self.compiled.params;
        let Some(i) = params.iter().position(|p| p.name == name) else {
            return Err(RuntimeError::UnknownParam {
                name: name.into(),
                known: params
                    .iter()
                    .map(|p| p.name.clone())
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        };
        let p = &params[i];
        let width = p.ty.width();
        if value.len() != width {
            return Err(RuntimeError::ParamValue {
                name: name.into(),
                message: format!(
                    "it is {}, so it takes {width} number(s); got {}",
                    p.ty.name(),
                    value.len()
                ),
            });
        }
        if let Some(bad) = value.iter().find(|v| !v.is_finite()) {
            return Err(RuntimeError::ParamValue {
                name: name.into(),
                message: format!("{bad} is not a finite number"),
            });
        }
        if let Some(why) = p.ranges.iter().find_map(|r| r.check(value[0])) {
            return Err(RuntimeError::ParamValue {
                name: name.into(),
                message: format!("{} is {why}", value[0]),
            });
        }
        self.params[i][..width].copy_from_slice(value);
        self.params_dirty = true;
        Ok(())
    }

    /// Moves an emitter (of whichever system has it: node names are unique
    /// in an effect): its shape is transformed by `m` from the next step.
    /// That step is the motion from where the last step left it to `m`:
    /// its births are spread along the way, `per_meter` counts the
    /// distance, and `emitter.velocity` is the motion over the step
    /// (before the first step, the first call only places it). CPU only:
    /// the transform goes up with the next step's globals.
    pub fn set_emitter_transform(&mut self, name: &str, m: Mat4) -> Result<(), RuntimeError> {
        self.with_emitter(name, |s, i| s.set_emitter_transform(i, m))
    }

    /// Puts an emitter at `m` without moving it there (a teleport, a
    /// respawn): the next step starts at `m`, with no births along the way
    /// and no emitter velocity from the jump.
    pub fn place_emitter(&mut self, name: &str, m: Mat4) -> Result<(), RuntimeError> {
        self.with_emitter(name, |s, i| s.place_emitter(i, m))
    }

    fn with_emitter(
        &mut self,
        name: &str,
        f: impl FnOnce(&mut RunningSystem, usize),
    ) -> Result<(), RuntimeError> {
        for s in &mut self.systems {
            if let Some(i) = s.emitter(name) {
                f(s, i);
                return Ok(());
            }
        }
        Err(self.unknown("emitter", name, |s| {
            s.desc().emitters.iter().map(|e| e.name.clone()).collect()
        }))
    }

    /// Moves a collider declared `movable: true` (rigid motion, uniform
    /// scale) from the next step. CPU only: the transform goes up with the
    /// next step's globals; no rebake.
    pub fn set_collider_transform(&mut self, name: &str, m: Mat4) -> Result<(), RuntimeError> {
        for s in &mut self.systems {
            if let Some(i) = s.movable_collider(name) {
                s.set_collider_transform(i, m);
                return Ok(());
            }
        }
        Err(self.unknown("movable collider", name, |s| {
            s.desc().movable_colliders.clone()
        }))
    }

    /// Places the whole effect, as an engine's entity transform does: every
    /// emitter of every system by `m`, and every collider declared
    /// `movable` (compile with [`crate::Overrides::movable_colliders`] to
    /// make them all so). The particles already born stay where they are
    /// (the simulation is in world space). CPU only, as
    /// [`Self::set_emitter_transform`].
    pub fn set_transform(&mut self, m: Mat4) {
        for s in &mut self.systems {
            for i in 0..s.desc().emitters.len() {
                s.set_emitter_transform(i, m);
            }
            for i in 0..s.desc().movable_colliders.len() {
                s.set_collider_transform(i, m);
            }
        }
    }

    /// Bakes mesh collider `collider` (of whichever system has it) again
    /// with its vertices at `positions`; see [`RunningSystem::rebake`].
    pub fn rebake(&mut self, collider: &str, positions: &[glam::Vec3]) -> Result<(), RuntimeError> {
        let owner = self
            .systems
            .iter()
            .position(|s| s.mesh_collider(collider).is_some());
        match owner {
            Some(i) => self.systems[i].rebake(collider, positions),
            None => Err(self.unknown("mesh collider", collider, |s| {
                s.mesh_colliders().map(|(n, _)| n.to_string()).collect()
            })),
        }
    }

    /// [`RuntimeError::Unknown`] listing what every system has of a kind.
    fn unknown(
        &self,
        what: &'static str,
        name: &str,
        known: impl Fn(&RunningSystem) -> Vec<String>,
    ) -> RuntimeError {
        RuntimeError::Unknown {
            what,
            name: name.into(),
            known: self
                .systems
                .iter()
                .flat_map(known)
                .collect::<Vec<_>>()
                .join(", "),
        }
    }

    /// Whether every system has taken in the readback the next step
    /// decides with (the one of step `steps() - READBACK_DELAY`). Does not
    /// poll.
    pub fn ready_to_step(&self) -> bool {
        self.systems.iter().all(RunningSystem::ready)
    }

    /// Takes in the readbacks that have arrived and are due, oldest first,
    /// without waiting; returns how many, over every system. A readback is
    /// due once the step that decides with it is next (step `s` for the
    /// readback of step `s - READBACK_DELAY`): taking one in earlier would
    /// free slots earlier, and the decisions would depend on GPU timing.
    /// Call it (or [`Self::try_step`], which calls it) every frame; the
    /// stats of the last steps arrive with `Simulation::finish` (native
    /// only). Polls the device once without blocking; submits and
    /// allocates nothing.
    pub fn poll_readbacks(&mut self) -> Result<usize, RuntimeError> {
        self.gpu
            .device()
            .poll(wgpu::PollType::Poll)
            .map_err(|e| RuntimeError::Gpu(e.to_string()))?;
        self.gpu.check()?;
        let mut taken = 0;
        for s in &mut self.systems {
            taken += s.take_due()?;
        }
        Ok(taken)
    }

    /// Advances every system by one step of `dt` seconds if the readbacks
    /// the step decides with have arrived; never waits. `Ok(false)`: they
    /// have not, nothing changed, try again later. Polls the device once
    /// ([`Self::poll_readbacks`]); each system's step writes its uniforms
    /// through the queue and submits one command buffer (its passes, its
    /// sort, the copy into a readback buffer of its ring), allocating
    /// nothing on the GPU.
    pub fn try_step(&mut self, dt: f32) -> Result<bool, RuntimeError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(RuntimeError::BadStep(dt));
        }
        self.poll_readbacks()?;
        if !self.ready_to_step() {
            return Ok(false);
        }
        let cx = StepContext {
            dt,
            params: &self.params,
            params_dirty: self.params_dirty,
        };
        for s in &mut self.systems {
            s.step(&cx)?;
        }
        self.params_dirty = false;
        self.time += dt as f64;
        self.step += 1;
        Ok(true)
    }

    /// Writes the globals a draw between steps reads, for every system
    /// (the current time and range, no births), so a stateless system is
    /// drawn at `time()`. Writes through the queue (applied at the next
    /// submission); submits and allocates nothing.
    pub fn prepare_draw(&self) -> Result<(), RuntimeError> {
        self.systems
            .iter()
            .try_for_each(RunningSystem::prepare_draw)
    }
}
