//! Blocking helpers on top of the non-blocking core, for the command line,
//! tests and native apps: everything in the runtime that waits for the GPU
//! is here (`pollster::block_on`, `PollType::Wait`, polling until a map
//! callback has run). A browser build uses the core instead:
//! [`Simulation::try_step`], [`Simulation::poll_readbacks`],
//! [`Simulation::request_particles`] / [`Simulation::try_particles`], and
//! [`Gpu::request`] awaited by the app.

use std::time::{Duration, Instant};

use super::RuntimeError;
use super::device::{Backend, Gpu};
use super::particles::Particles;
use super::readback::{MapFlag, MapState};
use super::simulation::Simulation;
use super::step::StepStats;

/// How long a readback may take before the run fails instead of hanging.
const MAP_TIMEOUT: Duration = Duration::from_secs(30);

impl Gpu {
    /// Opens the best adapter of `backend` with its full limits (blocks).
    pub fn headless(backend: Backend) -> Result<Gpu, RuntimeError> {
        pollster::block_on(Gpu::request(backend))
    }

    /// Blocks until the GPU has finished all submitted work.
    pub fn wait(&self) -> Result<(), RuntimeError> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map_err(|e| RuntimeError::Gpu(e.to_string()))?;
        self.check()
    }
}

/// Waits for `submission`, then for a map callback to have run. A poll
/// that returned has not always run it: when threads share the device,
/// another thread's poll may have collected the callback and not called it
/// yet, so this polls until it has. Whether it mapped.
fn wait_mapped(
    gpu: &Gpu,
    submission: wgpu::SubmissionIndex,
    flag: &MapFlag,
) -> Result<bool, RuntimeError> {
    gpu.device
        .poll(wgpu::PollType::Wait {
            submission_index: Some(submission),
            timeout: None,
        })
        .map_err(|e| RuntimeError::Gpu(e.to_string()))?;
    gpu.check()?;
    let start = Instant::now();
    while flag.state() == MapState::Pending {
        if start.elapsed() > MAP_TIMEOUT {
            return Ok(false);
        }
        gpu.device
            .poll(wgpu::PollType::Poll)
            .map_err(|e| RuntimeError::Gpu(e.to_string()))?;
        std::thread::yield_now();
    }
    Ok(flag.state() == MapState::Mapped)
}

impl Simulation {
    /// Advances by one step of `dt` seconds, first waiting for the readback
    /// the step decides with (that of step `steps() - READBACK_DELAY`) if
    /// it has not arrived. Same decisions as [`Self::try_step`].
    pub fn step(&mut self, dt: f32) -> Result<(), RuntimeError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(RuntimeError::BadStep(dt));
        }
        while !self.ready_to_step() {
            self.wait_front()?;
        }
        if self.try_step(dt)? {
            Ok(())
        } else {
            Err(RuntimeError::Internal(
                "a step was refused after its readback arrived".into(),
            ))
        }
    }

    /// Waits for every step in flight and collects its stats.
    pub fn finish(&mut self) -> Result<&[StepStats], RuntimeError> {
        while !self.in_flight.is_empty() {
            self.wait_front()?;
        }
        Ok(self.stats())
    }

    /// Reads the live particles back (waits for the GPU).
    pub fn particles(&mut self) -> Result<Particles, RuntimeError> {
        self.finish()?;
        self.request_particles()?;
        if let Some(p) = &self.pending_particles
            && p.range > 0
            && !wait_mapped(&self.gpu, p.submission.clone(), &p.mapped)?
        {
            self.pending_particles = None;
            return Err(RuntimeError::Gpu("a particle readback did not map".into()));
        }
        self.try_particles()?
            .ok_or_else(|| RuntimeError::Gpu("the particle readback did not arrive".into()))
    }

    /// Waits for the oldest step in flight and takes in what it reported.
    fn wait_front(&mut self) -> Result<(), RuntimeError> {
        let Some(f) = self.in_flight.front() else {
            return Ok(());
        };
        if !wait_mapped(&self.gpu, f.submission.clone(), &f.mapped)? {
            return Err(RuntimeError::Gpu(format!(
                "the readback of step {} did not map",
                f.step
            )));
        }
        self.take_front()
    }
}

impl super::executor::PassTimestamps {
    /// The executor's wall-clock mark: submits what `enc` holds and waits
    /// for it; with `name`, the time since the previous mark is that span's.
    /// So each span is its own submission, timed to completion.
    pub(super) fn wall_mark(
        &mut self,
        gpu: &Gpu,
        enc: &mut wgpu::CommandEncoder,
        name: Option<&str>,
    ) -> Result<(), RuntimeError> {
        let done = std::mem::replace(enc, gpu.device.create_command_encoder(&Default::default()));
        gpu.queue.submit([done.finish()]);
        gpu.wait()?;
        if let (Some(name), Some(start)) = (name, self.wall_start) {
            let ms = start.elapsed().as_secs_f64() * 1e3;
            self.walls.push((name.to_string(), ms));
        }
        self.wall_start = Some(Instant::now());
        Ok(())
    }
}
