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
                    if let Some(s) = &mut self.buf.sort {
                        s.encode_reset(&mut enc, positions.clone());
                    }
                }
                Command::SortPasses { frame, .. } => {
                    if let Some(s) = &mut self.buf.sort {
                        s.encode_passes(&mut enc, frame);
                    }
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
