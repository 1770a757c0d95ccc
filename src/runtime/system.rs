//! One system of a running effect ([`RunningSystem`]) and its
//! non-blocking core.
//!
//! A system is stepped by its effect ([`super::Simulation`], which owns
//! the clock, the parameters and the camera's eye, and steps every system
//! in file order): it decides on the CPU what the step needs
//! ([`super::step`]: births per emitter, slots from the CPU heap, the live
//! range), plans it as commands ([`super::schedule`]) and hands them to
//! the executor ([`super::executor`]). It never waits: readbacks
//! (counters, the dead list) are mapped asynchronously and taken in once
//! their callbacks have run. The decisions of step `s` use the readback of
//! step `s - READBACK_DELAY`, and only that one, so they never depend on
//! GPU timing. What a renderer or an app reads of one system (its
//! buffers, particles, stats, sort) is here.

use std::collections::VecDeque;

use std::sync::Arc;

use glam::Mat4;

use super::RuntimeError;
use super::alloc::CpuHeap;
use super::births::BirthClock;
use super::device::Gpu;
use super::particles::{Particles, decode};
use super::pipelines::{self, ComputePass, RenderPipeline};
use super::readback::{InFlight, PendingParticles, Readback, staging_buffer};
use super::resources::{Buffers, Events};
use super::schedule::{Command, FrameState, READBACK_DELAY, StepInput, plan_step};
use super::step::{self, StepStats, StepTime};
use super::uniforms::{self, GlobalsInput};
use crate::codegen::desc::{AllocatorDesc, Dispatch, PassKind, PassRole, PipelineDesc};
use crate::codegen::{Compiled, CompiledPass, CompiledSystem};
use crate::ir::AttrRole;

use super::sort::SortReadback;

/// The effect's clock as a system last stepped: what its uniforms between
/// steps (a draw, a particle readback) are written with.
#[derive(Clone, Copy, Debug)]
pub(super) struct Clock {
    /// Steps run so far.
    pub(super) step: u32,
    /// Simulated seconds so far.
    pub(super) time: f64,
    /// The last step's length (the first step's before any).
    pub(super) dt_prev: f32,
    /// The effect's random seed.
    pub(super) seed: u32,
}

/// What one step of the effect hands each of its systems.
pub(super) struct StepContext<'a> {
    /// The step's length in seconds.
    pub(super) dt: f32,
    /// The effect's parameters, in declaration order.
    pub(super) params: &'a [[f32; 4]],
    /// Whether they changed since the last step (upload them).
    pub(super) params_dirty: bool,
}

/// One system of an effect running on a device: its buffers, passes and
/// allocator, the steps in flight and the stats of those read back. Made
/// and stepped by its [`super::Simulation`].
pub struct RunningSystem {
    pub(super) gpu: Gpu,
    /// The effect; this system is `effect.systems[index]`.
    effect: Arc<Compiled>,
    index: usize,
    /// One per step pass of the description, in its order (`None` for the
    /// sort network's passes, which [`super::sort::GpuSort`] runs).
    pub(super) passes: Vec<Option<ComputePass>>,
    pub(super) evaluate: Option<ComputePass>,
    pub(super) buf: Buffers,
    pub(super) frame: FrameState,
    pub(super) clock: Clock,
    births: BirthClock,
    pub(super) heap: Option<CpuHeap>,
    emitter_xf: Vec<Mat4>,
    /// Each emitter's transform when the last step ended (where this step
    /// starts from). Before the first step: where the app first placed it
    /// (a placement, not a motion), or `None`, and the first step starts
    /// where the emitter is then.
    emitter_prev: Vec<Option<Mat4>>,
    collider_xf: Vec<Mat4>,
    /// Each mesh collider's vertices as last rebaked (placed), if it was,
    /// and how many rebakes there have been (the renderer redraws solids
    /// from them).
    pub(super) rebaked: Vec<Option<crate::mesh::Mesh>>,
    pub(super) rebakes: u64,
    pub(super) in_flight: VecDeque<InFlight>,
    stats: Vec<StepStats>,
    live: u32,
    last_plan: Vec<Command>,
    authored: Vec<String>,
    pub(super) pending_particles: Option<PendingParticles>,
    /// Timestamp queries around each pass (`snowdrift bench`); `None` runs
    /// the passes as usual.
    #[cfg(feature = "bench")]
    pub(super) timestamps: Option<super::timing::PassTimestamps>,
}

impl RunningSystem {
    /// System `index` of `effect`: its buffers (binding the effect's
    /// shared `events`, when it has sub-emitters) and passes, and the
    /// depth maps of its mesh colliders, baked now (one submission per
    /// mesh collider). Fails with a message saying what to change when the
    /// system exceeds the device ([`RuntimeError::Limit`]). Does not wait
    /// for the GPU.
    pub(super) fn new(
        gpu: &Gpu,
        effect: &Arc<Compiled>,
        index: usize,
        events: Option<Events>,
    ) -> Result<RunningSystem, RuntimeError> {
        let compiled = &effect.systems[index];
        let desc = &compiled.desc;
        check_limits(gpu, desc)?;
        let mut buf = Buffers::new(gpu, desc);
        buf.events = events;
        buf.depth = super::resources::DepthMaps::bake(gpu, &compiled.ir)?;
        buf.spawn_meshes = constant_storage(gpu, "spawn meshes", &compiled.ir.spawn_meshes);
        let drawn_mesh = compiled.ir.render.as_ref().and_then(|r| r.mesh.as_ref());
        buf.particle_mesh =
            drawn_mesh.and_then(|m| constant_storage(gpu, "particle mesh", &m.vertices));
        let sorted = super::schedule::sort_mode(desc).is_some();
        if sorted {
            buf.sort = Some(super::sort::GpuSort::new(gpu, desc.capacity)?);
        }
        let compiled_pass = |name: &str| -> Result<&CompiledPass, RuntimeError> {
            compiled
                .pass(name)
                .ok_or_else(|| RuntimeError::Internal(format!("pass `{name}` is not compiled")))
        };
        let passes = desc
            .passes
            .iter()
            .map(|pd| match pd.kind {
                PassKind::Compute {
                    dispatch: Dispatch::SortPairs | Dispatch::SortBlocks,
                    ..
                } => Ok(None),
                _ => pipelines::compute_pass(gpu, &buf, compiled_pass(&pd.name)?).map(Some),
            })
            .collect::<Result<Vec<_>, _>>()?;
        let evaluate = match &desc.evaluate {
            Some(pd) => Some(pipelines::compute_pass(
                gpu,
                &buf,
                compiled_pass(&pd.name)?,
            )?),
            None => None,
        };
        let authored = compiled
            .ir
            .attributes
            .iter()
            .filter(|(_, a)| a.role == AttrRole::Author)
            .map(|(_, a)| a.name.clone())
            .collect();
        let sys = RunningSystem {
            gpu: gpu.clone(),
            effect: effect.clone(),
            index,
            passes,
            evaluate,
            frame: FrameState {
                eye: crate::scene::default_eye(effect.view.as_ref(), effect.irs()).to_array(),
                sort_local: buf
                    .sort
                    .as_ref()
                    .map_or(crate::sort::UNFUSED, |s| s.local()),
                ..FrameState::default()
            },
            clock: Clock {
                step: 0,
                time: 0.0,
                dt_prev: effect.time_step,
                seed: effect.seed,
            },
            births: BirthClock::new(&desc.emitters),
            heap: (desc.allocator == AllocatorDesc::CpuHeap).then(|| CpuHeap::new(desc.capacity)),
            emitter_xf: vec![Mat4::IDENTITY; desc.emitters.len()],
            emitter_prev: vec![None; desc.emitters.len()],
            collider_xf: vec![Mat4::IDENTITY; desc.movable_colliders.len()],
            rebaked: Vec::new(),
            rebakes: 0,
            in_flight: VecDeque::new(),
            stats: Vec::new(),
            live: 0,
            last_plan: Vec::new(),
            buf,
            authored,
            pending_particles: None,
            #[cfg(feature = "bench")]
            timestamps: None,
        };
        gpu.check()?;
        Ok(sys)
    }

    /// The system's name (in the one-system form, the effect's).
    pub fn name(&self) -> &str {
        self.compiled().name()
    }

    /// The compiled system this runs.
    pub fn compiled(&self) -> &CompiledSystem {
        &self.effect.systems[self.index]
    }

    /// Its index in the effect's systems (file order).
    pub fn index(&self) -> usize {
        self.index
    }

    /// The effect it is a system of.
    pub(super) fn effect(&self) -> Arc<Compiled> {
        self.effect.clone()
    }

    /// The system's pass description: capacity, particle layout, passes
    /// and their bindings, emitters, parameters.
    pub fn desc(&self) -> &PipelineDesc {
        &self.compiled().desc
    }

    /// Stats of the steps whose readbacks have arrived, in step order.
    pub fn stats(&self) -> &[StepStats] {
        &self.stats
    }

    /// Live particles after the newest step whose readback has arrived (0
    /// before any).
    pub fn live(&self) -> u32 {
        self.stats.last().map_or(0, |s| s.live)
    }

    /// The commands the last step ran.
    pub fn last_plan(&self) -> &[Command] {
        &self.last_plan
    }

    /// The state that lasts across frames (current buffer, sort cursor).
    pub fn frame_state(&self) -> &FrameState {
        &self.frame
    }

    /// The eye the sort measures distances from (the effect's:
    /// [`super::Simulation::set_camera`]).
    pub fn camera_eye(&self) -> glam::Vec3 {
        glam::Vec3::from_array(self.frame.eye)
    }

    /// Whether the system sorts its particles.
    pub fn is_sorted(&self) -> bool {
        self.buf.sort.is_some()
    }

    /// Instances a renderer draws: the sort network's size for a sorted
    /// effect (the sprite shader reads the slot from the order and culls
    /// the padding), else [`Self::draw_range`].
    pub fn draw_instances(&self) -> u32 {
        if self.buf.sort.is_some() {
            self.frame.sort_cursor.size()
        } else {
            self.draw_range()
        }
    }

    /// Asks for the fraction of adjacent positions of the sort whose keys
    /// are in order after the last step, counted on the GPU; never waits
    /// (take it with [`Readback::try_take`]; the blocking form is
    /// `Simulation::sortedness`, native only). `None` for an unsorted
    /// effect. Submits one dispatch and a copy into a fresh 4-byte staging
    /// buffer per request.
    pub fn request_sortedness(&mut self) -> Option<Readback<f64>> {
        let n = self.frame.sort_cursor.size();
        self.buf.sort.as_mut().map(|s| s.request_sortedness(n))
    }

    /// Asks for the sort's keys and order (slots by draw position, 0 drawn
    /// first) after the last step; never waits (blocking form:
    /// `Simulation::sort_state`, native only). `None` when unsorted.
    /// Allocates a staging buffer of 8 bytes per position of the sort per
    /// request, and submits the copy.
    pub fn request_sort_state(&self) -> Option<SortReadback> {
        let n = self.frame.sort_cursor.size();
        self.buf.sort.as_ref().map(|s| s.request_read(n))
    }

    /// Asks for each slot's place in draw order (`rank[slot]`, 0 drawn
    /// first) for slots `0..range`; never waits (blocking form:
    /// `Simulation::ranks`, native only). `None` when unsorted. A slot
    /// outside the order (cannot happen while the range fits the network)
    /// gets `u32::MAX`. Allocates a staging buffer of 4 bytes per position
    /// of the sort per request, and submits the copy.
    pub fn request_ranks(&self, range: u32) -> Option<Readback<Vec<u32>>> {
        let n = self.frame.sort_cursor.size() as u64;
        let sort = self.buf.sort.as_ref()?;
        Some(super::readback::read_buffer(
            &self.gpu,
            "ranks readback",
            sort.order(),
            0,
            n * 4,
            move |b| ranks_of(&bytemuck::pod_collect_to_vec::<u8, u32>(b), range),
        ))
    }

    /// The particle buffer the last step wrote (what a renderer should draw).
    /// Stateless effects hold birth records here, which the render pass
    /// evaluates in its vertex shader. Which of the two buffers this is
    /// changes with the steps that swap them.
    pub fn state_buffer(&self) -> &wgpu::Buffer {
        &self.buf.state[self.frame.current.index()]
    }

    /// The sort's order buffer (slots by draw position, back to front: 0
    /// is drawn first), what a renderer drawing in sorted order reads;
    /// `None` for an unsorted effect. `draw_instances()` positions are
    /// meaningful (later ones are padding past the occupied range).
    pub fn sort_order_buffer(&self) -> Option<&wgpu::Buffer> {
        self.buf.sort.as_ref().map(|s| s.order())
    }

    /// The trails' ring (`render: Trails(..)`; `None` without trails):
    /// `length` positions per slot, slot-major, each `vec4<f32>` (xyz, 1),
    /// entry `(step / every) % length` written by step `step`. Usage
    /// `STORAGE | COPY_SRC | COPY_DST`, so an app can copy it out.
    pub fn trail_buffer(&self) -> Option<&wgpu::Buffer> {
        self.buf.trail.as_ref()
    }

    /// Slots a renderer needs to cover: the live range with the CPU heap,
    /// the whole capacity with the GPU free list.
    pub fn draw_range(&self) -> u32 {
        match &self.heap {
            Some(h) => h.range(),
            None => self.desc().capacity,
        }
    }

    /// Writes the globals a draw between steps reads (the current time and
    /// range, no births), so a stateless effect is drawn at `time()`.
    /// Writes through the queue (applied at the next submission); submits
    /// and allocates nothing.
    pub fn prepare_draw(&self) -> Result<(), RuntimeError> {
        self.write_idle_globals()
    }

    /// The uniforms a renderer binds with the state buffer (group 0).
    pub fn uniform_buffers(&self) -> (&wgpu::Buffer, Option<&wgpu::Buffer>) {
        (&self.buf.globals, self.buf.params.as_ref())
    }

    /// The render pipeline of the effect's `Render` pass for a target of
    /// `color` format (and `depth` format, when it has a depth attachment).
    /// `None` when the effect does not render. Builds a new shader module,
    /// bind group layouts and render pipeline on every call, so make it
    /// once per target format and keep it; submits nothing.
    pub fn render_pipeline(
        &self,
        color: wgpu::TextureFormat,
        depth: Option<wgpu::TextureFormat>,
    ) -> Result<Option<RenderPipeline>, RuntimeError> {
        let Some(pd) = self.desc().pass_with_role(PassRole::Render) else {
            return Ok(None);
        };
        let Some(pass) = self.compiled().pass(&pd.name) else {
            return Ok(None);
        };
        pipelines::render_pipeline(&self.gpu, pass, color, depth.map(Into::into)).map(Some)
    }

    /// Group 0 of the render pass over this system's buffers, bound to
    /// the state the last step wrote: make it again after a step that
    /// swapped the buffers ([`FrameState::current`] changed). Group 1 (the
    /// camera) is the renderer's own. Creates a bind group on every call;
    /// submits nothing.
    pub fn render_bind_group(
        &self,
        pipeline: &RenderPipeline,
    ) -> Result<Option<wgpu::BindGroup>, RuntimeError> {
        let (Some(pd), Some(layout)) = (
            self.desc().pass_with_role(PassRole::Render),
            pipeline.layouts.first(),
        ) else {
            return Ok(None);
        };
        pipelines::bind_group(&self.gpu, pd, 0, layout, |r| self.binding(r)).map(Some)
    }

    /// What plays registry role `r` of this system in a bind group, bound
    /// to the state the last step wrote (the globals, the params, the
    /// particle buffer, the sort's order, the trails' ring, ..); `None` for
    /// a role a system does not hold (a renderer's own, such as the
    /// camera). A lookup: make bind groups with it again after a step that
    /// swapped the buffers.
    pub fn binding(&self, r: crate::codegen::desc::Resource) -> Option<wgpu::BindingResource<'_>> {
        self.buf.binding(r, self.frame.current)
    }

    /// Emitter `name`'s index, if this system has it.
    pub(super) fn emitter(&self, name: &str) -> Option<usize> {
        self.desc().emitters.iter().position(|e| e.name == name)
    }

    /// Movable collider `name`'s index, if this system has it.
    pub(super) fn movable_collider(&self, name: &str) -> Option<usize> {
        self.desc().movable_colliders.iter().position(|c| c == name)
    }

    /// Moves emitter `i` from the next step: that step's births are spread
    /// from where the last step left it to `m`. Before the first step the
    /// first call places it (no motion).
    pub(super) fn set_emitter_transform(&mut self, i: usize, m: Mat4) {
        if self.clock.step == 0 && self.emitter_prev[i].is_none() {
            self.emitter_prev[i] = Some(m);
        }
        self.emitter_xf[i] = m;
    }

    /// Puts emitter `i` at `m` with no motion from where it was.
    pub(super) fn place_emitter(&mut self, i: usize, m: Mat4) {
        self.emitter_prev[i] = Some(m);
        self.emitter_xf[i] = m;
    }

    /// Moves movable collider `i` from the next step.
    pub(super) fn set_collider_transform(&mut self, i: usize, m: Mat4) {
        self.collider_xf[i] = m;
    }

    /// Where each movable collider is (world from local), by its index in
    /// the description's `movable_colliders`: the identity until the app
    /// moves it.
    pub fn collider_transforms(&self) -> &[Mat4] {
        &self.collider_xf
    }

    /// How many times a mesh collider has been rebaked
    /// ([`Self::rebake`]); a renderer redraws the colliders when it changes.
    pub fn rebakes(&self) -> u64 {
        self.rebakes
    }

    /// Mesh collider `k`'s vertices (placed, in the order of the effect's
    /// mesh colliders) as last rebaked, or `None` if it never was.
    pub fn rebaked_mesh(&self, k: usize) -> Option<&crate::mesh::Mesh> {
        self.rebaked.get(k).and_then(Option::as_ref)
    }

    /// Whether the readback the next step decides with has been taken in
    /// (the one of step `steps - READBACK_DELAY`). Does not poll.
    pub(super) fn ready(&self) -> bool {
        self.in_flight
            .front()
            .is_none_or(|f| f.step + READBACK_DELAY > self.clock.step)
    }

    /// Takes in the readbacks that have arrived and are due, oldest first,
    /// without waiting; returns how many (see
    /// [`super::Simulation::poll_readbacks`]). The device was polled.
    pub(super) fn take_due(&mut self) -> Result<usize, RuntimeError> {
        let mut taken = 0;
        let step = self.clock.step;
        while let Some(f) = self
            .in_flight
            .front_mut()
            .filter(|f| f.step + READBACK_DELAY <= step)
        {
            let at = f.step;
            match f.readback.take_if_mapped() {
                Ok(None) => break,
                Err(e) => {
                    return Err(RuntimeError::Gpu(format!("the readback of step {at}: {e}")));
                }
                Ok(Some(words)) => {
                    self.take_front(words)?;
                    taken += 1;
                }
            }
        }
        Ok(taken)
    }

    /// One step of the effect, once this system's readback is in: decide,
    /// plan, execute.
    pub(super) fn step(&mut self, cx: &StepContext<'_>) -> Result<(), RuntimeError> {
        let dt = cx.dt;
        let Clock {
            step: k,
            time: now,
            seed,
            ..
        } = self.clock;
        let effect = self.effect.clone();
        let compiled = &effect.systems[self.index];
        let desc = &compiled.desc;
        let params = cx.params;
        let param = |name: &str| {
            desc.params
                .iter()
                .position(|p| p.name == name)
                .map_or(0.0, |i| params[i][0])
        };
        let prev: Vec<Mat4> = self
            .emitter_prev
            .iter()
            .zip(&self.emitter_xf)
            .map(|(p, now)| p.unwrap_or(*now))
            .collect();
        let moved = emitters_moved(&desc.emitters, &prev, &self.emitter_xf);
        let counts = self
            .births
            .counts(&desc.emitters, &param, &moved, now, dt as f64);
        let time = now as f32;
        let births = step::decide_births(
            desc,
            &compiled.ir,
            self.heap.as_mut(),
            &counts,
            params,
            StepTime {
                seed,
                step: k,
                time,
                dt,
            },
        );
        // Births decided away on the CPU count as dropped with either
        // allocator; the GPU free list adds its own when the step is read.
        let mut stats = StepStats {
            step: k,
            dropped: births.dropped,
            ..Default::default()
        };
        if self.heap.is_some() {
            stats.spawned = births.spawn_total;
        }
        let range = self.draw_range();
        let dt_prev = if k == 0 { dt } else { self.clock.dt_prev };
        let globals = uniforms::globals_bytes(
            desc,
            &GlobalsInput {
                seed,
                step: k,
                time,
                dt,
                dt_prev,
                range,
                spawn_total: births.spawn_total,
                starts: &births.starts,
                emitter_xf: &self.emitter_xf,
                emitter_prev: &prev,
                collider_xf: &self.collider_xf,
            },
        )?;
        self.emitter_prev = self.emitter_xf.iter().copied().map(Some).collect();
        let input = StepInput {
            step: k,
            time,
            dt,
            range,
            spawn_total: births.spawn_total,
            globals,
            params: cx
                .params_dirty
                .then(|| uniforms::params_bytes(desc, params)),
            spawn_slots: births.spawn_slots,
        };
        let plan = plan_step(desc, &input, &self.frame);
        let readback = self.execute(&plan)?;
        if let Some(heap) = &mut self.heap {
            stats.died += step::free_after_step(desc, heap, now + dt as f64, dt);
        }
        self.in_flight.push_back(InFlight {
            step: k,
            readback,
            stats,
        });
        self.last_plan = plan;
        self.clock.time += dt as f64;
        self.clock.dt_prev = dt;
        self.clock.step += 1;
        self.gpu.check()
    }

    /// Takes in the oldest readback, whose words have arrived.
    pub(super) fn take_front(&mut self, words: Vec<u32>) -> Result<(), RuntimeError> {
        let Some(f) = self.in_flight.pop_front() else {
            return Ok(());
        };
        let mut stats = f.stats;
        step::apply_readback(
            &self.effect.systems[self.index].desc,
            self.heap.as_mut(),
            self.buf.dead_capacity,
            f.step,
            &words,
            &mut stats,
            &mut self.live,
        );
        let cut = stats.neighbors_cut;
        self.stats.push(stats);
        if cut > 0 {
            return Err(RuntimeError::Limit(format!(
                "system `{}`, step {}: the adapter ended {cut} of the neighbour grid's loops early (one a particle in its sort and in each pass of sums), so sums would be short: llvmpipe ends a shader invocation's loops after 65535 iterations in all, and these particles have more particles than that in their cells; make the crowding smaller (fewer particles within `radius` of each other, or a smaller `radius`), or run on a GPU",
                self.effect.systems[self.index].ir.name, f.step
            )));
        }
        Ok(())
    }

    /// Globals for passes run between steps (evaluation, benchmarks): the
    /// current time and range, no births.
    pub(super) fn write_idle_globals(&self) -> Result<(), RuntimeError> {
        let desc = self.desc();
        let starts = vec![(0, 0); desc.emitters.len()];
        let bytes = uniforms::globals_bytes(
            desc,
            &GlobalsInput {
                seed: self.clock.seed,
                step: self.clock.step,
                time: self.clock.time as f32,
                dt: self.clock.dt_prev,
                dt_prev: self.clock.dt_prev,
                range: self.draw_range(),
                spawn_total: 0,
                starts: &starts,
                emitter_xf: &self.emitter_xf,
                emitter_prev: &self.emitter_xf,
                collider_xf: &self.collider_xf,
            },
        )?;
        self.gpu.queue().write_buffer(&self.buf.globals, 0, &bytes);
        Ok(())
    }

    /// Asks for the live particles: runs the evaluation pass (stateless
    /// effects), copies the state and maps it; never waits. Take them with
    /// [`Self::try_particles`] once they have arrived. Readbacks of steps
    /// still in flight are unaffected. While an earlier request is still
    /// pending this does nothing and returns `false` (its particles are
    /// the ones [`Self::try_particles`] gives), so a caller may ask every
    /// frame. The first request allocates a staging buffer of the whole
    /// capacity on the GPU, kept for the next ones. Each request submits
    /// one command buffer.
    pub fn request_particles(&mut self) -> Result<bool, RuntimeError> {
        if self.pending_particles.is_some() {
            return Ok(false);
        }
        let effect = self.effect.clone();
        let desc = &effect.systems[self.index].desc;
        let range = self.draw_range();
        let mut source = self.frame.current;
        let mut enc = self
            .gpu
            .device()
            .create_command_encoder(&Default::default());
        if let Some(eval) = &self.evaluate {
            // Stateless: compute the state now from the birth records.
            self.write_idle_globals()?;
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(&eval.pipeline);
                pass.set_bind_group(0, &eval.groups[self.frame.current.index()], &[]);
                let (x, y) = super::executor::workgroups(&self.gpu, range, eval.workgroup);
                pass.dispatch_workgroups(x, y, 1);
            }
            source = self.frame.current.other();
        }
        let stride = desc.particle.stride as u64;
        let bytes = range as u64 * stride;
        let size = desc.capacity as u64 * stride;
        let gpu = &self.gpu;
        let staging = self
            .buf
            .particles
            .get_or_insert_with(|| staging_buffer(gpu, "particles readback", size));
        if range > 0 {
            enc.copy_buffer_to_buffer(&self.buf.state[source.index()], 0, staging, 0, bytes);
        }
        let readback = Readback::submit(gpu, enc, staging, bytes, |b| {
            bytemuck::pod_collect_to_vec::<u8, f32>(b)
        });
        self.pending_particles = Some(PendingParticles { readback, range });
        Ok(true)
    }

    /// The particles asked for with [`Self::request_particles`], once they
    /// have arrived; `None` before (or when none were asked for). Polls
    /// the device once; never waits.
    pub fn try_particles(&mut self) -> Result<Option<Particles>, RuntimeError> {
        let Some(p) = &mut self.pending_particles else {
            return Ok(None);
        };
        let raw = match p.readback.try_take(&self.gpu) {
            Ok(None) => return Ok(None),
            Ok(Some(raw)) => Ok(raw),
            Err(e) => Err(e),
        };
        let range = p.range;
        self.pending_particles = None;
        let raw = raw?;
        Ok(Some(self.decode_particles_of(raw, range)))
    }

    /// Particles from the words of a readback of `range` slots.
    pub(super) fn decode_particles_of(&self, raw: Vec<f32>, range: u32) -> Particles {
        decode(
            &self.desc().particle,
            &self.authored,
            &raw,
            range as usize,
            self.clock.dt_prev,
        )
    }

    /// The CPU heap, for tests of slot packing.
    pub fn heap(&self) -> Option<&CpuHeap> {
        self.heap.as_ref()
    }
}

fn check_limits(gpu: &Gpu, desc: &PipelineDesc) -> Result<(), RuntimeError> {
    let limits = gpu.device().limits();
    let bytes = desc.capacity as u64 * desc.particle.stride as u64;
    let max = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    if bytes > max {
        let fits = max / desc.particle.stride as u64;
        return Err(RuntimeError::Limit(format!(
            "system `{}`: capacity {} at {} bytes per particle needs {:.1} MiB per particle buffer, \
             but {} allows {:.1} MiB; lower `capacity` to at most {fits}, or use a device with larger limits",
            desc.system,
            desc.capacity,
            desc.particle.stride,
            bytes as f64 / 1048576.0,
            gpu.adapter_name(),
            max as f64 / 1048576.0,
        )));
    }
    if let Some(t) = desc.trail {
        let bytes = t.bytes(desc.capacity);
        if bytes > max {
            let fits = max / (desc.capacity as u64 * 16);
            return Err(RuntimeError::Limit(format!(
                "system `{}`: a trail of {} positions for capacity {} needs {:.1} MiB, \
                 but {} allows {:.1} MiB in one buffer; lower the trail's `length` to at most {fits}, \
                 or lower `capacity`",
                desc.system,
                t.length,
                desc.capacity,
                bytes as f64 / 1048576.0,
                gpu.adapter_name(),
                max as f64 / 1048576.0,
            )));
        }
    }
    let needed = desc
        .passes
        .iter()
        .map(|p| p.bindings.iter().filter(|b| b.is_storage_buffer()).count() as u32)
        .max()
        .unwrap_or(0);
    if needed > limits.max_storage_buffers_per_shader_stage {
        return Err(RuntimeError::Limit(format!(
            "system `{}` needs {needed} storage buffers in one pass; {} allows {}",
            desc.system,
            gpu.adapter_name(),
            limits.max_storage_buffers_per_shader_stage
        )));
    }
    Ok(())
}

/// `rank[slot]` for slots `0..range` from an order (slots by position).
fn ranks_of(order: &[u32], range: u32) -> Vec<u32> {
    let mut rank = vec![u32::MAX; range as usize];
    for (pos, &slot) in order.iter().enumerate() {
        if let Some(r) = rank.get_mut(slot as usize) {
            *r = pos as u32;
        }
    }
    rank
}

/// How far each `per_meter` emitter's anchor moved between the two
/// transforms, in world units (0 for the others: their rate is per second).
fn emitters_moved(
    emitters: &[crate::codegen::desc::EmitterDesc],
    before: &[Mat4],
    now: &[Mat4],
) -> Vec<f64> {
    emitters
        .iter()
        .zip(before.iter().zip(now))
        .map(|(e, (b, n))| {
            e.per_meter.as_ref().map_or(0.0, |p| {
                let a = glam::Vec3::from(p.anchor);
                f64::from(n.transform_point3(a).distance(b.transform_point3(a)))
            })
        })
        .collect()
}

/// A read-only storage buffer holding `data`, uploaded once; `None` when
/// there is nothing to hold.
fn constant_storage(gpu: &Gpu, label: &str, data: &[[f32; 4]]) -> Option<wgpu::Buffer> {
    use wgpu::util::DeviceExt as _;
    (!data.is_empty()).then(|| {
        gpu.device()
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(data),
                usage: wgpu::BufferUsages::STORAGE,
            })
    })
}
