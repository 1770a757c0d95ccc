//! The executor: runs a plan's [`Command`]s with one `match`, each command
//! carrying what it needs. It decides nothing; the only state it changes
//! is the [`super::schedule::FrameState`] a command says to change.

use super::RuntimeError;
use super::device::Gpu;
use super::readback::MapFlag;
use super::resources::COUNTERS;
use super::schedule::{Command, FrameState, Size, State, plan_step};
use super::simulation::Simulation;
use crate::codegen::desc::Resource;

impl Simulation {
    /// Runs a plan. Returns the submission and the flag its readback's map
    /// callback sets.
    pub(super) fn execute(
        &mut self,
        plan: &[Command],
    ) -> Result<(wgpu::SubmissionIndex, MapFlag), RuntimeError> {
        let gpu = self.gpu.clone();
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
                Command::WriteGlobals { bytes, .. } => {
                    gpu.queue.write_buffer(&self.buf.globals, 0, bytes);
                }
                Command::WriteParams { bytes } => {
                    let p = self
                        .buf
                        .buffer(Resource::Params, self.frame.current, "params")?;
                    gpu.queue.write_buffer(p, 0, bytes);
                }
                Command::UploadSpawnSlots { slots } => {
                    let s = self
                        .buf
                        .buffer(Resource::SpawnSlots, self.frame.current, "birth")?;
                    gpu.queue.write_buffer(s, 0, bytemuck::cast_slice(slots));
                }
                Command::ClearCounters => enc.clear_buffer(&self.buf.counters, 0, None),
                Command::Dispatch {
                    pass: index,
                    size,
                    bind,
                    name,
                    ..
                } if self.timestamps.is_some() => {
                    // Timed: each dispatch in a pass of its own.
                    self.wall_mark(&mut enc, None)?;
                    let span = self.timestamps.as_mut().and_then(|t| t.open(name));
                    let t = self.timestamps.as_ref();
                    let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("snowdrift timed pass"),
                        timestamp_writes: t.zip(span).map(|(t, k)| t.writes(k)),
                    });
                    self.record_dispatch(&mut pass, *index, *size, *bind)?;
                    drop(pass);
                    self.wall_mark(&mut enc, Some(name))?;
                }
                Command::Dispatch { .. } => {
                    // Consecutive dispatches share one compute pass.
                    let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("snowdrift passes"),
                        timestamp_writes: None,
                    });
                    while let Some(Command::Dispatch {
                        pass: index,
                        size,
                        bind,
                        ..
                    }) = plan.get(i)
                    {
                        self.record_dispatch(&mut pass, *index, *size, *bind)?;
                        i += 1;
                    }
                    continue;
                }
                Command::CopyToReadback { ring } => {
                    let rb = &self.buf.readback[*ring];
                    enc.copy_buffer_to_buffer(&self.buf.counters, 0, rb, 0, COUNTERS);
                    if let Some(d) = &self.buf.dead_list {
                        let bytes = self.buf.dead_capacity as u64 * 4;
                        enc.copy_buffer_to_buffer(d, 0, rb, COUNTERS, bytes);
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
                Command::WriteSortView { bytes, .. } => {
                    if let Some(b) = &self.buf.sort_view {
                        gpu.queue.write_buffer(b, 0, bytes);
                    }
                }
                Command::SortReset { positions } => {
                    self.wall_mark(&mut enc, None)?;
                    let mark = self
                        .timestamps
                        .as_mut()
                        .map(|t| t.begin(&mut enc, "sort reset"));
                    if let Some(s) = &mut self.buf.sort {
                        s.encode_reset(&mut enc, positions.clone());
                    }
                    if let (Some(t), Some(k)) = (&self.timestamps, mark) {
                        t.end(&mut enc, k);
                    }
                    self.wall_mark(&mut enc, Some("sort reset"))?;
                }
                Command::SortPasses { frame, .. } => {
                    self.wall_mark(&mut enc, None)?;
                    let mark = self
                        .timestamps
                        .as_mut()
                        .map(|t| t.begin(&mut enc, "sort network"));
                    if let Some(s) = &mut self.buf.sort {
                        s.encode_passes(&mut enc, frame);
                    }
                    if let (Some(t), Some(k)) = (&self.timestamps, mark) {
                        t.end(&mut enc, k);
                    }
                    self.wall_mark(&mut enc, Some("sort network"))?;
                }
                Command::SortCursor { cursor } => self.frame.sort_cursor = *cursor,
                Command::Swap { current } => self.frame.current = *current,
            }
            i += 1;
        }
        let submission = submission.unwrap_or_else(|| gpu.queue.submit([enc.finish()]));
        Ok((submission, mapped))
    }

    /// One step pass of the description, bound for the given current state.
    fn record_dispatch(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        index: usize,
        size: Size,
        current: State,
    ) -> Result<(), RuntimeError> {
        let Some(Some(p)) = self.passes.get(index) else {
            return Err(RuntimeError::Internal(format!(
                "the plan names step pass {index}, which does not exist"
            )));
        };
        pass.set_pipeline(&p.pipeline);
        pass.set_bind_group(0, &p.groups[current.index()], &[]);
        match size {
            Size::Invocations(n) => {
                let (x, y) = workgroups(&self.gpu, n, p.workgroup);
                pass.dispatch_workgroups(x, y, 1);
            }
            Size::Indirect => {
                let args = self.buf.buffer(Resource::Indirect, current, "prepare")?;
                pass.dispatch_workgroups_indirect(args, 0);
            }
        }
        Ok(())
    }

    /// Times each pass of the following steps with `t`'s queries (`None`:
    /// stop timing). Spans are added in the order the passes run.
    pub fn set_timestamps(&mut self, t: Option<PassTimestamps>) {
        self.timestamps = t;
    }

    /// With wall-clock timing on ([`PassTimestamps::wall_clock`]): submits
    /// what `enc` holds and waits for it, then, with `name`, records the
    /// time since the last mark as that span's. Does nothing otherwise.
    fn wall_mark(
        &mut self,
        enc: &mut wgpu::CommandEncoder,
        name: Option<&str>,
    ) -> Result<(), RuntimeError> {
        #[cfg(not(target_arch = "wasm32"))]
        if let Some(t) = self.timestamps.as_mut()
            && t.wall_clock
        {
            t.wall_mark(&self.gpu, enc, name)?;
        }
        #[cfg(target_arch = "wasm32")]
        let _ = (enc, name);
        Ok(())
    }

    /// The timestamp queries set with [`Self::set_timestamps`].
    pub fn timestamps_mut(&mut self) -> Option<&mut PassTimestamps> {
        self.timestamps.as_mut()
    }

    /// Benchmarks: the per-particle passes of `steps` steps over the live
    /// range in one command buffer, without births or readbacks (the
    /// globals are written now, for no births). Call it when no step is in
    /// flight; submitting and timing it is the caller's (`bench.rs`).
    pub fn encode_updates(&mut self, steps: u32) -> Result<wgpu::CommandBuffer, RuntimeError> {
        self.write_idle_globals();
        let desc = &self.compiled.desc;
        let input = super::schedule::StepInput {
            step: self.step,
            time: self.time as f32,
            dt: self.dt_prev,
            range: self.draw_range(),
            spawn_total: 0,
            globals: Vec::new(),
            params: None,
            spawn_slots: Vec::new(),
        };
        let mut frame: FrameState = self.frame;
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            for _ in 0..steps {
                for cmd in plan_step(desc, &input, &frame) {
                    match cmd {
                        Command::Dispatch {
                            pass: i,
                            size,
                            bind,
                            ..
                        } => self.record_dispatch(&mut pass, i, size, bind)?,
                        Command::Swap { current } => frame.current = current,
                        _ => {}
                    }
                }
            }
        }
        self.frame = frame;
        Ok(enc.finish())
    }
}

/// Timestamp queries around passes, for `snowdrift bench`'s per-pass
/// table: a dispatch gets its pass's beginning and end written; the sort's
/// commands, which open passes of their own, are bracketed by empty passes
/// that write one timestamp each. Needs `Features::TIMESTAMP_QUERY` only.
/// Spans past the query set's capacity are not timed.
pub struct PassTimestamps {
    pub query_set: wgpu::QuerySet,
    /// Queries in the set (two per span).
    pub capacity: u32,
    /// Each timed span's name and first query, in the order they ran.
    pub spans: Vec<(String, u32)>,
    /// Also time each span on the CPU's clock, submitted alone and waited
    /// for (`blocking.rs`): slower frames, but on a CPU adapter, whose
    /// compute timestamps do not bracket the work, the figure to trust.
    pub wall_clock: bool,
    /// Each wall-clock span's name and milliseconds, in the order they ran.
    pub walls: Vec<(String, f64)>,
    /// When the last wall-clock mark's wait returned.
    pub(super) wall_start: Option<std::time::Instant>,
}

impl PassTimestamps {
    /// A set of `spans` spans on `gpu`'s device.
    pub fn new(gpu: &Gpu, spans: u32) -> PassTimestamps {
        let capacity = (spans * 2).clamp(2, wgpu::QUERY_SET_MAX_QUERIES);
        PassTimestamps {
            query_set: gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: capacity,
            }),
            capacity,
            spans: Vec::new(),
            wall_clock: false,
            walls: Vec::new(),
            wall_start: None,
        }
    }

    /// Opens span `name`: its first query, or `None` when the set is full.
    pub fn open(&mut self, name: &str) -> Option<u32> {
        let k = self.spans.len() as u32 * 2;
        (k + 2 <= self.capacity).then(|| {
            self.spans.push((name.to_string(), k));
            k
        })
    }

    /// The timestamp writes of a pass that is span `k` by itself.
    pub fn writes(&self, k: u32) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.query_set,
            beginning_of_pass_write_index: Some(k),
            end_of_pass_write_index: Some(k + 1),
        }
    }

    /// Writes query `k` from an empty pass.
    fn mark(&self, enc: &mut wgpu::CommandEncoder, k: u32) {
        enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("snowdrift timestamp"),
            timestamp_writes: Some(wgpu::ComputePassTimestampWrites {
                query_set: &self.query_set,
                beginning_of_pass_write_index: Some(k),
                end_of_pass_write_index: None,
            }),
        });
    }

    /// Opens span `name` before commands that open passes of their own.
    pub fn begin(&mut self, enc: &mut wgpu::CommandEncoder, name: &str) -> Option<u32> {
        let k = self.open(name)?;
        self.mark(enc, k);
        Some(k)
    }

    /// Closes a span opened by [`Self::begin`].
    pub fn end(&self, enc: &mut wgpu::CommandEncoder, k: Option<u32>) {
        if let Some(k) = k {
            self.mark(enc, k + 1);
        }
    }
}

/// Workgroups for `invocations` in two dimensions, past the per-dimension
/// limit (the shaders fold `gid.y` back into a linear index).
pub(super) fn workgroups(gpu: &Gpu, invocations: u32, size: u32) -> (u32, u32) {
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
