//! An effect running on a device: buffers, pipelines, the allocators and
//! the executor of [`super::schedule`] plans.
//!
//! Each [`Simulation::step`] decides on the CPU what the step needs (births
//! per emitter, slots from the CPU heap, the live range), plans the step as
//! commands and runs them. Readbacks (counters, the dead list) are mapped
//! asynchronously and collected exactly `READBACK_DELAY` steps later, so a
//! run never waits on the GPU in the middle of a step and two runs with the
//! same inputs make the same decisions.

use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use glam::Mat4;

use super::RuntimeError;
use super::alloc::CpuHeap;
use super::births::{BirthClock, cpu_lifetime};
use super::device::Gpu;
use super::particles::{Particles, decode};
use super::schedule::{Command, READBACK_DELAY, READBACK_RING, Size, State, StepInput, plan_step};
use crate::codegen::desc::{Access, AllocatorDesc, BindingDesc, PassDesc, PipelineDesc, Resource};
use crate::codegen::{Compiled, CompiledPass};
use crate::ir::AttrRole;

/// What happened in one step, known once its readback has arrived.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepStats {
    pub step: u32,
    /// Particles born.
    pub spawned: u32,
    /// Births refused because every slot was taken.
    pub dropped: u32,
    /// Particles that died during the step.
    pub died: u32,
    /// Live after the step.
    pub live: u32,
}

struct InFlight {
    step: u32,
    ring: usize,
    submission: wgpu::SubmissionIndex,
    mapped: MapFlag,
    stats: StepStats,
}

struct Buffers {
    state: [wgpu::Buffer; 2],
    globals: wgpu::Buffer,
    params: Option<wgpu::Buffer>,
    spawn_slots: Option<wgpu::Buffer>,
    counters: wgpu::Buffer,
    dead_list: Option<wgpu::Buffer>,
    free_list: Option<wgpu::Buffer>,
    indirect: Option<wgpu::Buffer>,
    readback: Vec<wgpu::Buffer>,
    readback_size: u64,
    /// Created on the first `particles()` call.
    particles: Option<wgpu::Buffer>,
}

struct Pass {
    pipeline: wgpu::ComputePipeline,
    /// Bind group by which state buffer is current.
    groups: [wgpu::BindGroup; 2],
    workgroup: u32,
}

/// Bytes of the per-step counters struct.
const COUNTERS: u64 = 16;

/// A compiled effect instantiated on a device.
pub struct Simulation {
    gpu: Gpu,
    compiled: Compiled,
    passes: Vec<Pass>,
    evaluate: Option<Pass>,
    buf: Buffers,
    current: State,
    step: u32,
    time: f64,
    dt_prev: f32,
    clock: BirthClock,
    heap: Option<CpuHeap>,
    params: Vec<[f32; 4]>,
    params_dirty: bool,
    emitter_xf: Vec<Mat4>,
    collider_xf: Vec<Mat4>,
    dead_capacity: u32,
    in_flight: VecDeque<InFlight>,
    stats: Vec<StepStats>,
    live: u32,
    spawn_slots: Vec<u32>,
    last_plan: Vec<Command>,
    authored: Vec<String>,
}

impl Simulation {
    /// Creates the buffers and pipelines of an effect on `gpu`. Fails with
    /// a message saying what to change when the effect exceeds the device.
    pub fn new(gpu: &Gpu, compiled: &Compiled) -> Result<Simulation, RuntimeError> {
        let desc = &compiled.desc;
        check_limits(gpu, desc)?;
        let device = &gpu.device;
        let capacity = desc.capacity as u64;
        let state_size = capacity * desc.particle.stride as u64;
        let storage = |label: &str, size: u64, extra: wgpu::BufferUsages| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | extra,
                mapped_at_creation: false,
            })
        };
        let uniform = |label: &str, size: u64| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let heap_alloc = desc.allocator == AllocatorDesc::CpuHeap;
        let dead_capacity = if heap_alloc && desc.deaths.gpu_decided {
            // Deaths past this in one step wait a step (see heap_death.wgsl).
            desc.capacity.min((desc.capacity / 8).max(4096))
        } else {
            0
        };
        let extra = if heap_alloc {
            dead_capacity as u64 * 4
        } else {
            16 // free-list head: count, high water
        };
        let readback_size = COUNTERS + extra;
        let copy_src = wgpu::BufferUsages::COPY_SRC;
        let buf = Buffers {
            state: [
                storage("state A", state_size, copy_src),
                storage("state B", state_size, copy_src),
            ],
            globals: uniform("globals", desc.globals.size as u64),
            params: (desc.params_size > 0).then(|| uniform("params", desc.params_size as u64)),
            spawn_slots: heap_alloc
                .then(|| storage("spawn slots", capacity * 4, wgpu::BufferUsages::empty())),
            counters: storage("counters", COUNTERS, copy_src),
            dead_list: (dead_capacity > 0)
                .then(|| storage("dead list", dead_capacity as u64 * 4, copy_src)),
            free_list: (!heap_alloc).then(|| storage("free list", 16 + capacity * 4, copy_src)),
            indirect: (!heap_alloc).then(|| storage("indirect", 16, wgpu::BufferUsages::INDIRECT)),
            readback: (0..READBACK_RING)
                .map(|i| {
                    device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some(&format!("readback {i}")),
                        size: readback_size,
                        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    })
                })
                .collect(),
            readback_size,
            particles: None,
        };
        if let Some(fl) = &buf.free_list {
            // Every slot free, lowest on top of the stack.
            let mut init: Vec<u32> = vec![desc.capacity, 0, 0, 0];
            init.extend((0..desc.capacity).rev());
            gpu.queue.write_buffer(fl, 0, bytemuck::cast_slice(&init));
        }

        let make = |p: &CompiledPass| make_pass(gpu, &buf, p);
        let passes: Vec<Pass> = desc
            .passes
            .iter()
            .map(|pd| {
                make(
                    compiled
                        .pass(&pd.name)
                        .expect("every described pass is compiled"),
                )
            })
            .collect();
        let evaluate = desc.evaluate.as_ref().map(|pd| {
            make(
                compiled
                    .pass(&pd.name)
                    .expect("the evaluate pass is compiled"),
            )
        });

        let params = compiled.ir.params.iter().map(|(_, p)| p.default).collect();
        let authored = compiled
            .ir
            .attributes
            .iter()
            .filter(|(_, a)| a.role == AttrRole::Author)
            .map(|(_, a)| a.name.clone())
            .collect();
        let sim = Simulation {
            gpu: gpu.clone(),
            compiled: compiled.clone(),
            passes,
            evaluate,
            current: State::A,
            step: 0,
            time: 0.0,
            dt_prev: desc.time_step,
            clock: BirthClock::new(&desc.emitters),
            heap: heap_alloc.then(|| CpuHeap::new(desc.capacity)),
            params,
            params_dirty: true,
            emitter_xf: vec![Mat4::IDENTITY; desc.emitters.len()],
            collider_xf: vec![Mat4::IDENTITY; desc.movable_colliders.len()],
            dead_capacity,
            in_flight: VecDeque::new(),
            stats: Vec::new(),
            live: 0,
            spawn_slots: Vec::new(),
            last_plan: Vec::new(),
            buf,
            authored,
        };
        gpu.check()?;
        Ok(sim)
    }

    pub fn desc(&self) -> &PipelineDesc {
        &self.compiled.desc
    }

    /// Steps run so far.
    pub fn steps(&self) -> u32 {
        self.step
    }

    /// Simulated seconds so far.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Stats of the steps whose readbacks have arrived, in step order.
    pub fn stats(&self) -> &[StepStats] {
        &self.stats
    }

    /// The commands the last step ran.
    pub fn last_plan(&self) -> &[Command] {
        &self.last_plan
    }

    /// The particle buffer the last step wrote (what a renderer should draw).
    /// Stateless effects hold birth records here; see [`Self::render_buffer`].
    pub fn state_buffer(&self) -> &wgpu::Buffer {
        &self.buf.state[self.current.index()]
    }

    /// Slots a renderer needs to cover: the live range with the CPU heap,
    /// the whole capacity with the GPU free list.
    pub fn draw_range(&self) -> u32 {
        match &self.heap {
            Some(h) => h.range(),
            None => self.compiled.desc.capacity,
        }
    }

    /// Writes the globals a draw between steps reads (the current time and
    /// range, no births), so a stateless effect is drawn at `time()`.
    pub fn prepare_draw(&self) {
        self.write_idle_globals();
    }

    /// The uniforms a renderer binds with the state buffer (group 0).
    pub fn uniform_buffers(&self) -> (&wgpu::Buffer, Option<&wgpu::Buffer>) {
        (&self.buf.globals, self.buf.params.as_ref())
    }

    /// Changes a parameter; takes effect from the next step.
    pub fn set_param(&mut self, name: &str, value: &[f32]) -> Result<(), RuntimeError> {
        let desc = &self.compiled.desc;
        let Some(i) = desc.params.iter().position(|p| p.name == name) else {
            return Err(RuntimeError::UnknownParam {
                name: name.into(),
                known: desc
                    .params
                    .iter()
                    .map(|p| p.name.clone())
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        };
        let p = &desc.params[i];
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
        self.params[i][..width].copy_from_slice(value);
        self.params_dirty = true;
        Ok(())
    }

    /// Moves an emitter: its shape is transformed by `m` from the next step.
    pub fn set_emitter_transform(&mut self, name: &str, m: Mat4) -> Result<(), RuntimeError> {
        let i = self
            .compiled
            .desc
            .emitters
            .iter()
            .position(|e| e.name == name)
            .ok_or_else(|| RuntimeError::Unknown {
                what: "emitter",
                name: name.into(),
                known: self
                    .compiled
                    .desc
                    .emitters
                    .iter()
                    .map(|e| e.name.clone())
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
        self.emitter_xf[i] = m;
        Ok(())
    }

    /// Moves a collider declared `movable: true` (rigid motion, uniform scale).
    pub fn set_collider_transform(&mut self, name: &str, m: Mat4) -> Result<(), RuntimeError> {
        let desc = &self.compiled.desc;
        let i = desc
            .movable_colliders
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| RuntimeError::Unknown {
                what: "movable collider",
                name: name.into(),
                known: desc.movable_colliders.join(", "),
            })?;
        self.collider_xf[i] = m;
        Ok(())
    }

    /// Advances the simulation by one step of `dt` seconds.
    pub fn step(&mut self, dt: f32) -> Result<(), RuntimeError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(RuntimeError::BadStep(dt));
        }
        let k = self.step;
        // Collect the readback of step k - DELAY (waiting if it is late).
        while self
            .in_flight
            .front()
            .is_some_and(|f| f.step + READBACK_DELAY <= k)
        {
            self.collect_front()?;
        }
        // Births: counts per emitter, then slots (CPU heap) and lifetimes.
        let desc = &self.compiled.desc;
        let params = &self.params;
        let param = |name: &str| {
            desc.params
                .iter()
                .position(|p| p.name == name)
                .map_or(0.0, |i| params[i][0])
        };
        let counts = self
            .clock
            .counts(&desc.emitters, &param, self.time, dt as f64);
        let mut stats = StepStats {
            step: k,
            ..Default::default()
        };
        let mut starts = Vec::with_capacity(counts.len());
        let mut spawn_total = 0u32;
        match &mut self.heap {
            Some(heap) => {
                self.spawn_slots.clear();
                for (e, &n) in counts.iter().enumerate() {
                    starts.push((spawn_total, 0));
                    for _ in 0..n {
                        let Some(slot) = heap.allocate(k) else {
                            stats.dropped += 1;
                            continue;
                        };
                        if desc.deaths.cpu_lifetimes {
                            let life = cpu_lifetime(
                                &self.compiled.ir,
                                e,
                                &self.params,
                                desc.seed,
                                k,
                                spawn_total,
                                self.time as f32,
                                dt,
                            )
                            .unwrap_or(f32::MAX);
                            heap.schedule_death_at(slot, life, self.time as f32);
                        }
                        self.spawn_slots.push(slot);
                        spawn_total += 1;
                    }
                    starts.last_mut().expect("pushed above").1 = spawn_total - starts[e].0;
                }
                stats.spawned = spawn_total;
            }
            None => {
                for &n in &counts {
                    starts.push((spawn_total, n));
                    spawn_total = spawn_total.saturating_add(n);
                }
            }
        }
        let range = self.draw_range();
        let input = StepInput {
            step: k,
            time: self.time as f32,
            dt,
            range,
            spawn_total,
            current: self.current,
            params_dirty: self.params_dirty,
        };
        let plan = plan_step(desc, &input);
        let dt_prev = if k == 0 { dt } else { self.dt_prev };
        self.write_globals(&input, dt_prev, &starts);
        let (submission, mapped) = self.execute(&plan)?;
        self.params_dirty = false;
        if let Some(heap) = &mut self.heap {
            // This step's update kills these by age; their slots are free
            // for the next step's births, which run after it on the queue.
            // Stateless effects die when evaluated at a time past their
            // lifetime, so free them by that age (`time - birth`, f32).
            stats.died += if self.compiled.desc.is_stateless() {
                heap.free_expired_at((self.time + dt as f64) as f32)
            } else {
                heap.age_and_free(dt)
            };
        }
        self.in_flight.push_back(InFlight {
            step: k,
            ring: k as usize % READBACK_RING,
            submission,
            mapped,
            stats,
        });
        self.last_plan = plan;
        self.time += dt as f64;
        self.dt_prev = dt;
        self.step += 1;
        self.gpu.check()
    }

    /// Waits for every step in flight and collects its stats.
    pub fn finish(&mut self) -> Result<&[StepStats], RuntimeError> {
        while !self.in_flight.is_empty() {
            self.collect_front()?;
        }
        Ok(&self.stats)
    }

    /// Reads the live particles back (waits for the GPU).
    pub fn particles(&mut self) -> Result<Particles, RuntimeError> {
        self.finish()?;
        let desc = &self.compiled.desc;
        let range = self.draw_range();
        let mut source = self.current;
        if let Some(eval) = &self.evaluate {
            // Stateless: compute the state now from the birth records.
            self.write_idle_globals();
            let mut enc = self.gpu.device.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(&eval.pipeline);
                pass.set_bind_group(0, &eval.groups[self.current.index()], &[]);
                let (x, y) = workgroups(&self.gpu, range, eval.workgroup);
                pass.dispatch_workgroups(x, y, 1);
            }
            self.gpu.queue.submit([enc.finish()]);
            source = self.current.other();
        }
        let stride = desc.particle.stride as u64;
        let bytes = (range as u64 * stride).max(4);
        let size = (desc.capacity as u64 * stride).max(16);
        let staging = self.buf.particles.get_or_insert_with(|| {
            self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("particles readback"),
                size,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        if range > 0 {
            enc.copy_buffer_to_buffer(&self.buf.state[source.index()], 0, staging, 0, bytes);
        }
        self.gpu.queue.submit([enc.finish()]);
        let raw: Vec<f32> = if range > 0 {
            read_mapped(&self.gpu, staging, bytes, |b| {
                bytemuck::cast_slice(b).to_vec()
            })?
        } else {
            Vec::new()
        };
        Ok(decode(
            &desc.particle,
            &self.authored,
            &raw,
            range as usize,
            self.dt_prev,
        ))
    }

    /// Globals for passes run between steps (evaluation, benchmarks): the
    /// current time and range, no births.
    fn write_idle_globals(&self) -> StepInput {
        let input = StepInput {
            step: self.step,
            time: self.time as f32,
            dt: self.dt_prev,
            range: self.draw_range(),
            spawn_total: 0,
            current: self.current,
            params_dirty: false,
        };
        let starts = vec![(0, 0); self.compiled.desc.emitters.len()];
        self.write_globals(&input, self.dt_prev, &starts);
        input
    }

    fn write_globals(&self, input: &StepInput, dt_prev: f32, starts: &[(u32, u32)]) {
        let desc = &self.compiled.desc;
        let mut g = vec![0u8; desc.globals.size as usize];
        let put = |g: &mut Vec<u8>, at: Option<u32>, bytes: &[u8]| {
            if let Some(at) = at {
                g[at as usize..at as usize + bytes.len()].copy_from_slice(bytes);
            }
        };
        let off = |m: &str| desc.globals.offset(m);
        put(&mut g, off("time"), &input.time.to_le_bytes());
        put(&mut g, off("dt"), &input.dt.to_le_bytes());
        put(&mut g, off("dt_prev"), &dt_prev.to_le_bytes());
        put(&mut g, off("step"), &input.step.to_le_bytes());
        put(&mut g, off("seed"), &desc.seed.to_le_bytes());
        put(&mut g, off("range"), &input.range.to_le_bytes());
        put(&mut g, off("spawn_total"), &input.spawn_total.to_le_bytes());
        put(&mut g, off("capacity"), &desc.capacity.to_le_bytes());
        if let Some(base) = off("emitters") {
            for (i, (start, count)) in starts.iter().enumerate() {
                let at = base + i as u32 * desc.emitter.size;
                let xf = self.emitter_xf[i].to_cols_array();
                put(
                    &mut g,
                    desc.emitter.offset("transform").map(|o| at + o),
                    bytemuck::cast_slice(&xf),
                );
                put(
                    &mut g,
                    desc.emitter.offset("start").map(|o| at + o),
                    &start.to_le_bytes(),
                );
                put(
                    &mut g,
                    desc.emitter.offset("count").map(|o| at + o),
                    &count.to_le_bytes(),
                );
            }
        }
        if let (Some(base), Some(c)) = (off("colliders"), &desc.collider) {
            for (i, m) in self.collider_xf.iter().enumerate() {
                let at = base + i as u32 * c.size;
                let inv = m.inverse().to_cols_array();
                let scale = m.x_axis.truncate().length();
                put(
                    &mut g,
                    c.offset("world_from_local").map(|o| at + o),
                    bytemuck::cast_slice(&m.to_cols_array()),
                );
                put(
                    &mut g,
                    c.offset("local_from_world").map(|o| at + o),
                    bytemuck::cast_slice(&inv),
                );
                put(
                    &mut g,
                    c.offset("scale").map(|o| at + o),
                    &scale.to_le_bytes(),
                );
            }
        }
        self.gpu.queue.write_buffer(&self.buf.globals, 0, &g);
    }

    fn params_bytes(&self) -> Vec<u8> {
        let desc = &self.compiled.desc;
        let mut bytes = vec![0u8; desc.params_size as usize];
        for (p, v) in desc.params.iter().zip(&self.params) {
            let at = p.offset as usize;
            let n = p.ty.width();
            bytes[at..at + 4 * n].copy_from_slice(bytemuck::cast_slice(&v[..n]));
        }
        bytes
    }

    /// Runs a plan: the executor of [`Command`]s.
    fn execute(
        &mut self,
        plan: &[Command],
    ) -> Result<(wgpu::SubmissionIndex, MapFlag), RuntimeError> {
        let gpu = &self.gpu;
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("snowdrift step"),
            });
        let mut submission = None;
        let mapped = MapFlag::default();
        let mut i = 0;
        while i < plan.len() {
            match &plan[i] {
                Command::WriteGlobals { .. } => {} // written by `write_globals`
                Command::WriteParams => {
                    if let Some(p) = &self.buf.params {
                        gpu.queue.write_buffer(p, 0, &self.params_bytes());
                    }
                }
                Command::UploadSpawnSlots { count } => {
                    if let Some(s) = &self.buf.spawn_slots {
                        let n = (*count as usize).min(self.spawn_slots.len());
                        gpu.queue
                            .write_buffer(s, 0, bytemuck::cast_slice(&self.spawn_slots[..n]));
                    }
                }
                Command::ClearCounters => enc.clear_buffer(&self.buf.counters, 0, None),
                Command::Dispatch { .. } => {
                    // Consecutive dispatches share one compute pass.
                    let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("snowdrift passes"),
                        timestamp_writes: None,
                    });
                    while let Some(Command::Dispatch {
                        pass: index, size, ..
                    }) = plan.get(i)
                    {
                        self.record_dispatch(&mut pass, *index, *size, self.current);
                        i += 1;
                    }
                    continue;
                }
                Command::CopyToReadback { ring } => {
                    let rb = &self.buf.readback[*ring];
                    enc.copy_buffer_to_buffer(&self.buf.counters, 0, rb, 0, COUNTERS);
                    if let Some(d) = &self.buf.dead_list {
                        enc.copy_buffer_to_buffer(
                            d,
                            0,
                            rb,
                            COUNTERS,
                            self.dead_capacity as u64 * 4,
                        );
                    }
                    if let Some(f) = &self.buf.free_list {
                        enc.copy_buffer_to_buffer(f, 0, rb, COUNTERS, 16);
                    }
                }
                Command::Submit => {
                    let done = std::mem::replace(
                        &mut enc,
                        gpu.device.create_command_encoder(&Default::default()),
                    );
                    submission = Some(gpu.queue.submit([done.finish()]));
                }
                Command::MapReadback { ring } => {
                    self.buf.readback[*ring].map_async(wgpu::MapMode::Read, .., mapped.callback());
                }
                Command::Swap { current } => self.current = *current,
            }
            i += 1;
        }
        let submission = submission.unwrap_or_else(|| gpu.queue.submit([enc.finish()]));
        Ok((submission, mapped))
    }

    /// One pass of the description, bound for the given current state.
    fn record_dispatch(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        index: usize,
        size: Size,
        current: State,
    ) {
        let p = &self.passes[index];
        pass.set_pipeline(&p.pipeline);
        pass.set_bind_group(0, &p.groups[current.index()], &[]);
        match size {
            Size::Invocations(n) => {
                let (x, y) = workgroups(&self.gpu, n, p.workgroup);
                pass.dispatch_workgroups(x, y, 1);
            }
            Size::Indirect => {
                let args = self
                    .buf
                    .indirect
                    .as_ref()
                    .expect("the GPU free list has an indirect buffer");
                pass.dispatch_workgroups_indirect(args, 0);
            }
        }
    }

    /// Waits for the oldest step in flight and takes in what it reported.
    fn collect_front(&mut self) -> Result<(), RuntimeError> {
        let Some(f) = self.in_flight.pop_front() else {
            return Ok(());
        };
        self.gpu
            .device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(f.submission),
                timeout: None,
            })
            .map_err(|e| RuntimeError::Gpu(e.to_string()))?;
        self.gpu.check()?;
        if !f.mapped.wait(&self.gpu)? {
            return Err(RuntimeError::Gpu(format!(
                "the readback of step {} did not map",
                f.step
            )));
        }
        let rb = &self.buf.readback[f.ring];
        let words: Vec<u32> = {
            let view = rb
                .get_mapped_range(..self.buf.readback_size)
                .map_err(|e| RuntimeError::Gpu(e.to_string()))?;
            bytemuck::cast_slice(&view).to_vec()
        };
        rb.unmap();
        let mut stats = f.stats;
        match &mut self.heap {
            Some(heap) => {
                // counters: dead_count, spawned, dropped, died; then the list.
                let reported = words[0].min(self.dead_capacity) as usize;
                for &slot in &words[4..4 + reported] {
                    if heap.report_death(slot, f.step) {
                        stats.died += 1;
                    }
                }
                self.live = self.live + stats.spawned - stats.died;
                stats.live = self.live;
            }
            None => {
                stats.spawned = words[1];
                stats.dropped = words[2];
                stats.died = words[3];
                let free = words[4] as i32;
                stats.live = self.compiled.desc.capacity - free.max(0) as u32;
                self.live = stats.live;
            }
        }
        self.stats.push(stats);
        Ok(())
    }

    /// Benchmarks only: runs the per-particle passes `steps` times over
    /// the live range in one submission, without births or readbacks, and
    /// returns the wall time from submit to completion.
    pub fn time_updates(&mut self, steps: u32) -> Result<std::time::Duration, RuntimeError> {
        self.finish()?;
        let input = self.write_idle_globals();
        let plan = plan_step(&self.compiled.desc, &input);
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            let mut current = self.current;
            for _ in 0..steps {
                for cmd in &plan {
                    match cmd {
                        Command::Dispatch { pass: i, size, .. } => {
                            self.record_dispatch(&mut pass, *i, *size, current);
                        }
                        Command::Swap { current: c } => current = *c,
                        _ => {}
                    }
                }
            }
            self.current = current;
        }
        self.gpu.wait()?;
        let start = std::time::Instant::now();
        self.gpu.queue.submit([enc.finish()]);
        self.gpu.wait()?;
        Ok(start.elapsed())
    }

    /// The CPU heap, for tests of slot packing.
    pub fn heap(&self) -> Option<&CpuHeap> {
        self.heap.as_ref()
    }
}

fn workgroups(gpu: &Gpu, invocations: u32, size: u32) -> (u32, u32) {
    let groups = invocations.div_ceil(size.max(1));
    let max = gpu
        .device
        .limits()
        .max_compute_workgroups_per_dimension
        .max(1);
    let x = groups.min(max);
    let y = if x == 0 { 1 } else { groups.div_ceil(x) };
    (x, y.max(1))
}

fn check_limits(gpu: &Gpu, desc: &PipelineDesc) -> Result<(), RuntimeError> {
    let limits = gpu.device.limits();
    let bytes = desc.capacity as u64 * desc.particle.stride as u64;
    let max = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    if bytes > max {
        let fits = max / desc.particle.stride as u64;
        return Err(RuntimeError::Limit(format!(
            "effect `{}`: capacity {} at {} bytes per particle needs {:.1} MiB per particle buffer, \
             but {} allows {:.1} MiB; lower `capacity` to at most {fits}, or use a device with larger limits",
            desc.effect,
            desc.capacity,
            desc.particle.stride,
            bytes as f64 / 1048576.0,
            gpu.adapter_name(),
            max as f64 / 1048576.0,
        )));
    }
    let needed = desc
        .passes
        .iter()
        .map(|p| {
            p.bindings
                .iter()
                .filter(|b| b.access != Access::Uniform)
                .count() as u32
        })
        .max()
        .unwrap_or(0);
    if needed > limits.max_storage_buffers_per_shader_stage {
        return Err(RuntimeError::Limit(format!(
            "effect `{}` needs {needed} storage buffers in one pass; {} allows {}",
            desc.effect,
            gpu.adapter_name(),
            limits.max_storage_buffers_per_shader_stage
        )));
    }
    Ok(())
}

fn buffer_for(buf: &Buffers, r: Resource, current: State) -> &wgpu::Buffer {
    let missing = "the description only binds buffers this allocator has";
    match r {
        Resource::Globals => &buf.globals,
        Resource::Params => buf.params.as_ref().expect(missing),
        Resource::StateCurrent => &buf.state[current.index()],
        Resource::StateNext => &buf.state[current.other().index()],
        Resource::Counters => &buf.counters,
        Resource::DeadList => buf.dead_list.as_ref().expect(missing),
        Resource::SpawnSlots => buf.spawn_slots.as_ref().expect(missing),
        Resource::FreeList => buf.free_list.as_ref().expect(missing),
        Resource::Indirect => buf.indirect.as_ref().expect(missing),
    }
}

fn layout_entry(b: &BindingDesc, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding: b.binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: match b.access {
                Access::Uniform => wgpu::BufferBindingType::Uniform,
                Access::StorageRead => wgpu::BufferBindingType::Storage { read_only: true },
                Access::StorageReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
            },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// Pipeline and bind groups of one pass. The module handed to wgpu is the
/// one naga validated, not text parsed again.
fn make_pass(gpu: &Gpu, buf: &Buffers, pass: &CompiledPass) -> Pass {
    let device = &gpu.device;
    let d: &PassDesc = &pass.desc;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(&d.name),
        source: wgpu::ShaderSource::Naga(std::borrow::Cow::Owned(pass.validated.module.clone())),
    });
    let entries: Vec<_> = d
        .bindings
        .iter()
        .map(|b| layout_entry(b, wgpu::ShaderStages::COMPUTE))
        .collect();
    let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(&d.name),
        entries: &entries,
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(&d.name),
        bind_group_layouts: &[Some(&bgl)],
        immediate_size: 0,
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(&d.name),
        layout: Some(&layout),
        module: &module,
        entry_point: Some(&d.entry_point),
        compilation_options: Default::default(),
        cache: None,
    });
    let group = |current: State| {
        let entries: Vec<_> = d
            .bindings
            .iter()
            .map(|b| wgpu::BindGroupEntry {
                binding: b.binding,
                resource: buffer_for(buf, b.resource, current).as_entire_binding(),
            })
            .collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(&d.name),
            layout: &bgl,
            entries: &entries,
        })
    };
    Pass {
        pipeline,
        groups: [group(State::A), group(State::B)],
        workgroup: d.workgroup_size[0],
    }
}

/// What a `map_async` callback reported: not yet, mapped, or failed.
#[derive(Clone, Default)]
struct MapFlag(Arc<AtomicU8>);

impl MapFlag {
    const PENDING: u8 = 0;
    const MAPPED: u8 = 1;
    const FAILED: u8 = 2;

    fn callback(&self) -> impl FnOnce(Result<(), wgpu::BufferAsyncError>) + Send + 'static {
        let state = self.0.clone();
        move |r| {
            let v = if r.is_ok() {
                Self::MAPPED
            } else {
                Self::FAILED
            };
            state.store(v, Ordering::Release);
        }
    }

    /// Whether the buffer mapped, once its callback has run. A poll that
    /// returned has not always run it: when threads share the device,
    /// another thread's poll may have collected the callback and not called
    /// it yet, so this polls until it has.
    fn wait(&self, gpu: &Gpu) -> Result<bool, RuntimeError> {
        let start = std::time::Instant::now();
        while self.0.load(Ordering::Acquire) == Self::PENDING {
            if start.elapsed() > std::time::Duration::from_secs(30) {
                return Ok(false);
            }
            gpu.device
                .poll(wgpu::PollType::Poll)
                .map_err(|e| RuntimeError::Gpu(e.to_string()))?;
            std::thread::yield_now();
        }
        Ok(self.0.load(Ordering::Acquire) == Self::MAPPED)
    }
}

/// Maps `bytes` of a buffer, waits, and hands the bytes to `read`.
fn read_mapped<T>(
    gpu: &Gpu,
    buffer: &wgpu::Buffer,
    bytes: u64,
    read: impl FnOnce(&[u8]) -> T,
) -> Result<T, RuntimeError> {
    let flag = MapFlag::default();
    buffer.map_async(wgpu::MapMode::Read, ..bytes, flag.callback());
    gpu.wait()?;
    if !flag.wait(gpu)? {
        return Err(RuntimeError::Gpu("a readback did not map".into()));
    }
    let out = {
        let view = buffer
            .get_mapped_range(..bytes)
            .map_err(|e| RuntimeError::Gpu(e.to_string()))?;
        read(&view)
    };
    buffer.unmap();
    Ok(out)
}
