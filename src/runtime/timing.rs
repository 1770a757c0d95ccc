//! Per-pass timing for `snowdrift bench` (the `bench` feature): timestamp
//! queries around the executor's passes, optional wall-clock spans, and
//! the benchmarks' update-only command buffers. An app that embeds the
//! runtime without the feature compiles none of it, and its executor
//! records every step's dispatches in one compute pass.

use super::RuntimeError;
use super::device::Gpu;
use super::schedule::{Command, FrameState, Size, State, plan_step};
use super::system::RunningSystem;

impl RunningSystem {
    /// Times each pass of the following steps with `t`'s queries (`None`:
    /// stop timing). Spans are added in the order the passes run. Timed
    /// steps record each pass in a compute pass of its own; with
    /// [`PassTimestamps::wall_clock`] set, each span is also submitted
    /// alone and waited for, so `Simulation::try_step` then blocks.
    pub fn set_timestamps(&mut self, t: Option<PassTimestamps>) {
        self.timestamps = t;
    }

    /// The timestamp queries set with [`Self::set_timestamps`].
    pub fn timestamps_mut(&mut self) -> Option<&mut PassTimestamps> {
        self.timestamps.as_mut()
    }

    /// A dispatch in a compute pass of its own, which is one span.
    pub(super) fn timed_dispatch(
        &mut self,
        enc: &mut wgpu::CommandEncoder,
        name: &str,
        index: usize,
        size: Size,
        bind: State,
    ) -> Result<(), RuntimeError> {
        self.wall_mark(enc, None)?;
        let span = self.timestamps.as_mut().and_then(|t| t.open(name));
        let t = self.timestamps.as_ref();
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("snowdrift timed pass"),
            timestamp_writes: t.zip(span).map(|(t, k)| t.writes(k)),
        });
        self.record_dispatch(&mut pass, index, size, bind)?;
        drop(pass);
        self.wall_mark(enc, Some(name))
    }

    /// Commands that open passes of their own (the sort's), as span `name`:
    /// bracketed by timestamp marks when timing is on.
    pub(super) fn span(
        &mut self,
        enc: &mut wgpu::CommandEncoder,
        name: &str,
        f: impl FnOnce(&mut Self, &mut wgpu::CommandEncoder),
    ) -> Result<(), RuntimeError> {
        self.wall_mark(enc, None)?;
        let mark = self.timestamps.as_mut().map(|t| t.begin(enc, name));
        f(self, enc);
        if let (Some(t), Some(k)) = (&self.timestamps, mark) {
            t.end(enc, k);
        }
        self.wall_mark(enc, Some(name))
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

    /// Benchmarks: the per-particle passes of `steps` steps over the live
    /// range in one command buffer, without births or readbacks (the
    /// globals are written now, for no births). Call it when no step is in
    /// flight; submitting and timing it is the caller's. Allocates nothing
    /// on the GPU.
    pub fn encode_updates(&mut self, steps: u32) -> Result<wgpu::CommandBuffer, RuntimeError> {
        self.write_idle_globals()?;
        let effect = self.effect();
        let desc = &effect.systems[self.index()].desc;
        let input = super::schedule::StepInput {
            step: self.clock.step,
            time: self.clock.time as f32,
            dt: self.clock.dt_prev,
            range: self.draw_range(),
            spawn_total: 0,
            globals: Vec::new(),
            params: None,
            spawn_slots: Vec::new(),
        };
        let mut frame: FrameState = self.frame;
        let mut enc = self
            .gpu
            .device()
            .create_command_encoder(&Default::default());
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
    /// The queries (two per span).
    pub query_set: wgpu::QuerySet,
    /// Queries in the set (two per span).
    pub capacity: u32,
    /// Each timed span's name and first query, in the order they ran.
    pub spans: Vec<(String, u32)>,
    /// Also time each span on the CPU's clock, submitted alone and waited
    /// for: slower frames, but on a CPU adapter, whose compute timestamps
    /// do not bracket the work, the figure to trust.
    pub wall_clock: bool,
    /// Each wall-clock span's name and milliseconds, in the order they ran.
    pub walls: Vec<(String, f64)>,
    /// When the last wall-clock mark's wait returned.
    #[cfg(not(target_arch = "wasm32"))]
    wall_start: Option<std::time::Instant>,
}

impl PassTimestamps {
    /// A set of `spans` spans on `gpu`'s device: allocates a timestamp
    /// query set of two queries per span (at most
    /// `wgpu::QUERY_SET_MAX_QUERIES`). Needs the device to have
    /// `Features::TIMESTAMP_QUERY`.
    pub fn new(gpu: &Gpu, spans: u32) -> PassTimestamps {
        let capacity = (spans * 2).clamp(2, wgpu::QUERY_SET_MAX_QUERIES);
        PassTimestamps {
            query_set: gpu.device().create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: capacity,
            }),
            capacity,
            spans: Vec::new(),
            wall_clock: false,
            walls: Vec::new(),
            #[cfg(not(target_arch = "wasm32"))]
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

    /// Opens span `name` before commands that open passes of their own:
    /// records an empty compute pass that writes its first timestamp.
    pub fn begin(&mut self, enc: &mut wgpu::CommandEncoder, name: &str) -> Option<u32> {
        let k = self.open(name)?;
        self.mark(enc, k);
        Some(k)
    }

    /// Closes a span opened by [`Self::begin`], with an empty compute pass
    /// writing its second timestamp.
    pub fn end(&self, enc: &mut wgpu::CommandEncoder, k: Option<u32>) {
        if let Some(k) = k {
            self.mark(enc, k + 1);
        }
    }

    /// The executor's wall-clock mark: submits what `enc` holds and waits
    /// for it; with `name`, the time since the previous mark is that span's.
    /// So each span is its own submission, timed to completion.
    #[cfg(not(target_arch = "wasm32"))]
    fn wall_mark(
        &mut self,
        gpu: &Gpu,
        enc: &mut wgpu::CommandEncoder,
        name: Option<&str>,
    ) -> Result<(), RuntimeError> {
        let done = std::mem::replace(
            enc,
            gpu.device().create_command_encoder(&Default::default()),
        );
        gpu.queue().submit([done.finish()]);
        gpu.wait()?;
        if let (Some(name), Some(start)) = (name, self.wall_start) {
            let ms = start.elapsed().as_secs_f64() * 1e3;
            self.walls.push((name.to_string(), ms));
        }
        self.wall_start = Some(std::time::Instant::now());
        Ok(())
    }
}
