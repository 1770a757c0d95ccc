//! Blocking helpers on top of the non-blocking core, for the command line,
//! tests and native apps: everything in the runtime that waits for the GPU
//! is here (`pollster::block_on`, `PollType::Wait`, polling until a map
//! callback has run). A browser build uses the core instead:
//! [`Simulation::try_step`], [`Simulation::poll_readbacks`],
//! [`RunningSystem::request_particles`] / [`RunningSystem::try_particles`],
//! and [`Gpu::request`] awaited by the app.

use std::time::{Duration, Instant};

use super::RuntimeError;
use super::device::{Backend, Gpu};
use super::particles::Particles;
use super::readback::{MapState, Readback};
use super::simulation::{Simulation, SortState};
use super::sort::GpuSort;
use super::system::RunningSystem;

/// How long a readback may take before the run fails instead of hanging.
const MAP_TIMEOUT: Duration = Duration::from_secs(30);

impl Gpu {
    /// Opens the best adapter of `backend` with its full limits: blocks
    /// until wgpu has opened the device ([`Gpu::request`] awaited with
    /// `pollster`). Allocates nothing on the device.
    pub fn headless(backend: Backend) -> Result<Gpu, RuntimeError> {
        pollster::block_on(Gpu::request(backend))
    }

    /// Blocks until the GPU has finished all submitted work, then fails
    /// with the first GPU error seen ([`Gpu::check`]). Submits nothing.
    pub fn wait(&self) -> Result<(), RuntimeError> {
        self.count_wait();
        block(self, None)
    }
}

/// The one poll that waits: until `submission` (or all work, for `None`)
/// is done, then [`Gpu::check`]. Its callers count themselves in
/// [`Gpu::waits`].
fn block(gpu: &Gpu, submission: Option<wgpu::SubmissionIndex>) -> Result<(), RuntimeError> {
    gpu.device()
        .poll(wgpu::PollType::Wait {
            submission_index: submission,
            timeout: None,
        })
        .map_err(|e| RuntimeError::Gpu(e.to_string()))?;
    gpu.check()
}

/// Waits for a readback and takes its value: the one place the runtime
/// waits for a copy to the CPU. Waits for the readback's submission, then
/// for its map callback to have run: a poll that returned has not always
/// run it (when threads share the device, another thread's poll may have
/// collected the callback and not called it yet), so this polls until it
/// has, for at most `MAP_TIMEOUT` (30 s; then [`RuntimeError::Gpu`]).
/// Submits and allocates nothing: the copy was submitted with the
/// readback.
pub fn wait<T>(gpu: &Gpu, readback: &mut Readback<T>) -> Result<T, RuntimeError> {
    gpu.count_wait();
    if readback.state() == MapState::Pending {
        block(gpu, Some(readback.submission().clone()))?;
    }
    let start = Instant::now();
    loop {
        if let Some(value) = readback.try_take(gpu)? {
            return Ok(value);
        }
        if start.elapsed() > MAP_TIMEOUT {
            return Err(RuntimeError::Gpu(format!(
                "a readback did not map within {} s",
                MAP_TIMEOUT.as_secs()
            )));
        }
        std::thread::yield_now();
    }
}

impl Simulation {
    /// Advances every system by one step of `dt` seconds, first waiting
    /// for the readbacks the step decides with (those of step
    /// `steps() - READBACK_DELAY`) if they have not arrived. Same decisions
    /// as [`Self::try_step`]: writes each system's uniforms through the
    /// queue and submits one command buffer per system; allocates nothing
    /// on the GPU.
    pub fn step(&mut self, dt: f32) -> Result<(), RuntimeError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(RuntimeError::BadStep(dt));
        }
        for sys in &mut self.systems {
            while !sys.ready() {
                sys.wait_front()?;
            }
        }
        if self.try_step(dt)? {
            Ok(())
        } else {
            Err(RuntimeError::Internal(
                "a step was refused after its readback arrived".into(),
            ))
        }
    }

    /// Waits for every step in flight of every system and collects its
    /// stats: afterwards each system's [`RunningSystem::stats`] has a row
    /// per step run, and [`Self::live`] and [`Self::totals`] are final.
    /// Blocks; submits nothing.
    pub fn finish(&mut self) -> Result<(), RuntimeError> {
        for sys in &mut self.systems {
            while !sys.in_flight.is_empty() {
                sys.wait_front()?;
            }
        }
        Ok(())
    }
}

impl RunningSystem {
    /// Reads the live particles back: waits for every step in flight, then
    /// for the copy (a request already pending is the one waited for).
    /// Submits the copy (and a stateless system's evaluation pass); the
    /// first readback allocates a staging buffer of the whole capacity,
    /// kept for the next ones ([`Self::request_particles`]).
    pub fn particles(&mut self) -> Result<Particles, RuntimeError> {
        while !self.in_flight.is_empty() {
            self.wait_front()?;
        }
        self.request_particles()?;
        let gpu = self.gpu.clone();
        let Some(p) = self.pending_particles.as_mut() else {
            return Err(RuntimeError::Internal(
                "no particle readback pending".into(),
            ));
        };
        let (raw, range) = (wait(&gpu, &mut p.readback), p.range);
        self.pending_particles = None;
        Ok(self.decode_particles_of(raw?, range))
    }

    /// Waits for the oldest step in flight and takes in what it reported.
    fn wait_front(&mut self) -> Result<(), RuntimeError> {
        let gpu = self.gpu.clone();
        let Some(f) = self.in_flight.front_mut() else {
            return Ok(());
        };
        let step = f.step;
        let words = wait(&gpu, &mut f.readback)
            .map_err(|e| RuntimeError::Gpu(format!("the readback of step {step}: {e}")))?;
        self.take_front(words)
    }

    /// The fraction of adjacent positions of the sort whose keys are in
    /// order after the last step, counted on the GPU (waits for it);
    /// `None` for an unsorted system. Submits one dispatch and a copy into
    /// a fresh 4-byte staging buffer ([`Self::request_sortedness`]).
    pub fn sortedness(&mut self) -> Result<Option<f64>, RuntimeError> {
        let gpu = self.gpu.clone();
        self.request_sortedness()
            .map(|mut r| wait(&gpu, &mut r))
            .transpose()
    }

    /// The sort's keys and order (slots by draw position, 0 drawn first)
    /// after the last step, read back (waits); `None` when unsorted.
    /// Submits a copy into a fresh staging buffer of 8 bytes per position
    /// ([`Self::request_sort_state`]).
    pub fn sort_state(&self) -> Result<Option<SortState>, RuntimeError> {
        self.request_sort_state()
            .map(|mut r| wait(&self.gpu, &mut r))
            .transpose()
    }

    /// Each slot's place in draw order for slots `0..range` (waits); see
    /// [`Self::request_ranks`]. Submits a copy into a fresh staging buffer
    /// of 4 bytes per position of the sort.
    pub fn ranks(&self, range: u32) -> Result<Option<Vec<u32>>, RuntimeError> {
        self.request_ranks(range)
            .map(|mut r| wait(&self.gpu, &mut r))
            .transpose()
    }
}

impl GpuSort {
    /// Keys and slots at positions `0..n`, waiting for the GPU. Submits a
    /// copy into a fresh staging buffer of `8 n` bytes
    /// ([`Self::request_read`]).
    pub fn read(&self, n: u32) -> Result<(Vec<u32>, Vec<u32>), RuntimeError> {
        wait(self.gpu(), &mut self.request_read(n))
    }

    /// The fraction of adjacent positions `i, i + 1 < n` in order, counted
    /// on the GPU; blocks until it is read back. Submits one dispatch and a
    /// copy into a fresh 4-byte staging buffer
    /// ([`Self::request_sortedness`]).
    pub fn sortedness(&mut self, n: u32) -> Result<f64, RuntimeError> {
        let gpu = self.gpu().clone();
        wait(&gpu, &mut self.request_sortedness(n))
    }
}

/// The first `bytes` of `source` (a `COPY_SRC` buffer), waiting for them
/// (tests and tools; the core's form is [`super::readback::read_buffer`]).
/// Submits a copy into a fresh staging buffer of `bytes`.
pub fn read_bytes(gpu: &Gpu, source: &wgpu::Buffer, bytes: u64) -> Result<Vec<u8>, RuntimeError> {
    let mut r = super::readback::read_buffer(gpu, "readback", source, 0, bytes, |b| b.to_vec());
    wait(gpu, &mut r)
}
