//! The executor: runs a plan's [`Command`]s with one `match`, each command
//! carrying what it needs. It decides nothing; the only state it changes
//! is the [`super::schedule::FrameState`] a command says to change.

use super::RuntimeError;
use super::device::Gpu;
use super::readback::Readback;
use super::resources::{COUNTERS, FREE_LIST_HEADER};
use super::schedule::{Command, Size, State};
use super::system::RunningSystem;
use crate::codegen::desc::Resource;

impl RunningSystem {
    /// Runs a plan. Returns its step's readback (the counters' words).
    pub(super) fn execute(&mut self, plan: &[Command]) -> Result<Readback<Vec<u32>>, RuntimeError> {
        let gpu = self.gpu.clone();
        let mut enc = gpu
            .device()
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("snowdrift step"),
            });
        let mut submission = None;
        let mut readback = None;
        let mut i = 0;
        while i < plan.len() {
            match &plan[i] {
                Command::WriteGlobals { bytes, .. } => {
                    gpu.queue().write_buffer(&self.buf.globals, 0, bytes);
                }
                Command::WriteParams { bytes } => {
                    let p = self
                        .buf
                        .buffer(Resource::Params, self.frame.current, "params")?;
                    gpu.queue().write_buffer(p, 0, bytes);
                }
                Command::UploadSpawnSlots { slots } => {
                    let s = self
                        .buf
                        .buffer(Resource::SpawnSlots, self.frame.current, "birth")?;
                    gpu.queue().write_buffer(s, 0, bytemuck::cast_slice(slots));
                }
                Command::ClearCounters => enc.clear_buffer(&self.buf.counters, 0, None),
                #[cfg(feature = "bench")]
                Command::Dispatch {
                    pass: index,
                    size,
                    bind,
                    name,
                    ..
                } if self.timestamps.is_some() => {
                    self.timed_dispatch(&mut enc, name, *index, *size, *bind)?;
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
                        enc.copy_buffer_to_buffer(f, 0, rb, COUNTERS, FREE_LIST_HEADER);
                    }
                }
                Command::Submit => {
                    let done = std::mem::replace(
                        &mut enc,
                        gpu.device().create_command_encoder(&Default::default()),
                    );
                    submission = Some(gpu.queue().submit([done.finish()]));
                }
                Command::MapReadback { ring } => {
                    let Some(submitted) = submission.clone() else {
                        return Err(RuntimeError::Internal(
                            "a step's plan maps its readback before submitting".into(),
                        ));
                    };
                    readback = Some(Readback::map(
                        &self.buf.readback[*ring],
                        self.buf.readback_size,
                        submitted,
                        bytemuck::pod_collect_to_vec::<u8, u32>,
                    ));
                }
                Command::WriteSortView { bytes, .. } => {
                    if let Some(b) = &self.buf.sort_view {
                        gpu.queue().write_buffer(b, 0, bytes);
                    }
                }
                Command::SortReset { positions } => {
                    self.span(&mut enc, "sort reset", |sim, enc| {
                        if let Some(s) = &mut sim.buf.sort {
                            s.encode_reset(enc, positions.clone());
                        }
                    })?;
                }
                Command::SortCompact { from, size } => {
                    self.span(&mut enc, "sort compact", |sim, enc| {
                        if let Some(s) = &mut sim.buf.sort {
                            s.encode_compact(enc, *from, *size);
                        }
                    })?;
                }
                Command::SortPasses { frame, .. } => {
                    self.span(&mut enc, "sort network", |sim, enc| {
                        if let Some(s) = &mut sim.buf.sort {
                            s.encode_passes(enc, frame);
                        }
                    })?;
                }
                Command::SortCursor { cursor } => self.frame.sort_cursor = *cursor,
                Command::Swap { current } => self.frame.current = *current,
            }
            i += 1;
        }
        // `plan_step` ends with submit, map, swap: nothing is recorded
        // after the submit, so `enc` is empty here.
        drop(enc);
        readback.ok_or_else(|| RuntimeError::Internal("a step's plan maps no readback".into()))
    }

    /// One step pass of the description, bound for the given current state.
    pub(super) fn record_dispatch(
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
            Size::EventArgs(n) => {
                let args = self
                    .buf
                    .buffer(Resource::EventArgs, current, "event_prepare")?;
                let one = std::mem::size_of::<crate::structs::DispatchArgs>() as u64;
                pass.dispatch_workgroups_indirect(args, n as u64 * one);
            }
        }
        Ok(())
    }

    /// Without timing (the `bench` feature), `f` is all a span is.
    #[cfg(not(feature = "bench"))]
    fn span(
        &mut self,
        enc: &mut wgpu::CommandEncoder,
        _name: &str,
        f: impl FnOnce(&mut Self, &mut wgpu::CommandEncoder),
    ) -> Result<(), RuntimeError> {
        f(self, enc);
        Ok(())
    }
}

/// Workgroups for `invocations` in two dimensions, past the per-dimension
/// limit (the shaders fold `gid.y` back into a linear index).
pub(super) fn workgroups(gpu: &Gpu, invocations: u32, size: u32) -> (u32, u32) {
    let groups = invocations.div_ceil(size.max(1));
    let max = gpu
        .device()
        .limits()
        .max_compute_workgroups_per_dimension
        .max(1);
    let x = groups.min(max);
    let y = if x == 0 { 1 } else { groups.div_ceil(x) };
    (x, y.max(1))
}
