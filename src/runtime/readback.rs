//! Readbacks without waiting: a `map_async` callback sets a flag, and the
//! core only ever asks whether it has been set ([`Readback::try_take`]).
//! Waiting for a flag is the business of `super::blocking` (native only).

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use super::step::StepStats;
use super::{Gpu, RuntimeError};

/// What a `map_async` callback reported so far.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapState {
    /// The copy has not arrived (or the device has not been polled since).
    Pending,
    /// Mapped: the bytes can be read.
    Mapped,
    /// The map failed (the buffer was destroyed or the device lost).
    Failed,
}

/// The flag a `map_async` callback sets.
#[derive(Clone, Default)]
pub struct MapFlag(Arc<AtomicU8>);

impl MapFlag {
    const PENDING: u8 = 0;
    const MAPPED: u8 = 1;
    const FAILED: u8 = 2;

    /// The callback to hand `map_async`: it sets this flag.
    pub fn callback(&self) -> impl FnOnce(Result<(), wgpu::BufferAsyncError>) + Send + 'static {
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

    fn set(&self, v: u8) {
        self.0.store(v, Ordering::Release);
    }

    /// What the callback has reported so far.
    pub fn state(&self) -> MapState {
        match self.0.load(Ordering::Acquire) {
            Self::PENDING => MapState::Pending,
            Self::MAPPED => MapState::Mapped,
            _ => MapState::Failed,
        }
    }
}

/// A step whose readback has been asked for and not yet taken in.
pub(crate) struct InFlight {
    /// The step's number.
    pub step: u32,
    /// The counters (and dead list or free-list header) as words.
    pub readback: Readback<Vec<u32>>,
    /// What the CPU already knows of the step (births, CPU-decided deaths).
    pub stats: StepStats,
}

/// A particle readback asked for with `Simulation::request_particles`.
pub(crate) struct PendingParticles {
    /// The state's words, slots `0..range`.
    pub readback: Readback<Vec<f32>>,
    /// Slots copied.
    pub range: u32,
}

/// Turns a readback's bytes into its value. `Send + Sync`, so that what
/// holds a readback (a `Simulation`) can live in an engine's resources.
type Decode<T> = Box<dyn FnOnce(&[u8]) -> T + Send + Sync>;

/// A copy to the CPU in flight: a staging buffer mapped after a
/// submission, and how to turn its bytes into a `T`. The one readback
/// helper of the runtime: the core only asks it [`Readback::try_take`]
/// (never waits); `blocking::wait` (native only) is the one place that
/// waits for one, for tools, tests and native apps.
///
/// The staging buffer is the caller's (kept across frames, or fresh per
/// request with [`staging_buffer`]); it is mapped from creation until the
/// value is taken or the readback dropped, so a caller must not map it
/// again before then.
pub struct Readback<T> {
    staging: wgpu::Buffer,
    bytes: u64,
    flag: MapFlag,
    submission: wgpu::SubmissionIndex,
    decode: Option<Decode<T>>,
}

impl<T> Readback<T> {
    /// Submits `enc`, which must copy at least `bytes` into `staging`, and
    /// maps those bytes; `decode` turns them into the value. Does not wait.
    /// `bytes == 0` maps nothing and is ready at once (`enc` is still
    /// submitted). Submits one command buffer; allocates nothing (the
    /// staging buffer is the caller's).
    pub fn submit(
        gpu: &Gpu,
        enc: wgpu::CommandEncoder,
        staging: &wgpu::Buffer,
        bytes: u64,
        decode: impl FnOnce(&[u8]) -> T + Send + Sync + 'static,
    ) -> Readback<T> {
        let submission = gpu.queue().submit([enc.finish()]);
        Readback::map(staging, bytes, submission, decode)
    }

    /// Maps the first `bytes` of `staging`, which `submission` fills.
    /// Does not wait; submits and allocates nothing.
    pub fn map(
        staging: &wgpu::Buffer,
        bytes: u64,
        submission: wgpu::SubmissionIndex,
        decode: impl FnOnce(&[u8]) -> T + Send + Sync + 'static,
    ) -> Readback<T> {
        let flag = MapFlag::default();
        if bytes > 0 {
            staging.map_async(wgpu::MapMode::Read, ..bytes, flag.callback());
        } else {
            flag.set(MapFlag::MAPPED);
        }
        Readback {
            staging: staging.clone(),
            bytes,
            flag,
            submission,
            decode: Some(Box::new(decode)),
        }
    }

    /// What the map callback has reported so far (does not poll).
    pub fn state(&self) -> MapState {
        self.flag.state()
    }

    /// The submission that fills the staging buffer.
    pub fn submission(&self) -> &wgpu::SubmissionIndex {
        &self.submission
    }

    /// Polls the device once without waiting; the value once the copy has
    /// arrived (the staging buffer is unmapped then), `None` before. After
    /// the value has been taken, or when the map failed, an error.
    pub fn try_take(&mut self, gpu: &Gpu) -> Result<Option<T>, RuntimeError> {
        if self.state() == MapState::Pending {
            gpu.device()
                .poll(wgpu::PollType::Poll)
                .map_err(|e| RuntimeError::Gpu(e.to_string()))?;
        }
        self.take_if_mapped()
    }

    /// The value if the callback has reported a mapping, without polling.
    pub(super) fn take_if_mapped(&mut self) -> Result<Option<T>, RuntimeError> {
        match self.state() {
            MapState::Pending => Ok(None),
            MapState::Failed => Err(RuntimeError::Gpu("a readback did not map".into())),
            MapState::Mapped => {
                let Some(decode) = self.decode.take() else {
                    return Err(RuntimeError::Internal(
                        "a readback's value was taken twice".into(),
                    ));
                };
                if self.bytes == 0 {
                    return Ok(Some(decode(&[])));
                }
                let value = {
                    let view = self
                        .staging
                        .get_mapped_range(..self.bytes)
                        .map_err(|e| RuntimeError::Gpu(e.to_string()))?;
                    decode(&view)
                };
                self.staging.unmap();
                Ok(Some(value))
            }
        }
    }
}

/// A `MAP_READ | COPY_DST` buffer of `size` bytes (at least 4) for
/// readbacks. Allocates on the GPU.
pub fn staging_buffer(gpu: &Gpu, label: &str, size: u64) -> wgpu::Buffer {
    gpu.device().create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(4).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// Copies `bytes` at `offset` of `source` (a `COPY_SRC` buffer) to the
/// CPU through a fresh staging buffer: one GPU allocation per call, so
/// several may be in flight at once. Submits the copy; does not wait.
pub fn read_buffer<T>(
    gpu: &Gpu,
    label: &str,
    source: &wgpu::Buffer,
    offset: u64,
    bytes: u64,
    decode: impl FnOnce(&[u8]) -> T + Send + Sync + 'static,
) -> Readback<T> {
    let staging = staging_buffer(gpu, label, bytes);
    let mut enc = gpu.device().create_command_encoder(&Default::default());
    if bytes > 0 {
        enc.copy_buffer_to_buffer(source, offset, &staging, 0, bytes);
    }
    Readback::submit(gpu, enc, &staging, bytes, decode)
}
