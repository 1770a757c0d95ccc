//! Readbacks without waiting: a `map_async` callback sets a flag, and the
//! core only ever asks whether it has been set. Waiting for a flag is the
//! business of [`super::blocking`].

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use super::step::StepStats;

/// What a `map_async` callback reported so far.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapState {
    Pending,
    Mapped,
    Failed,
}

/// The flag a `map_async` callback sets.
#[derive(Clone, Default)]
pub struct MapFlag(Arc<AtomicU8>);

impl MapFlag {
    const PENDING: u8 = 0;
    const MAPPED: u8 = 1;
    const FAILED: u8 = 2;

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

    pub fn state(&self) -> MapState {
        match self.0.load(Ordering::Acquire) {
            Self::PENDING => MapState::Pending,
            Self::MAPPED => MapState::Mapped,
            _ => MapState::Failed,
        }
    }
}

/// A step whose readback has been asked for and not yet taken in.
pub struct InFlight {
    pub step: u32,
    pub ring: usize,
    pub submission: wgpu::SubmissionIndex,
    pub mapped: MapFlag,
    /// What the CPU already knows of the step (births, CPU-decided deaths).
    pub stats: StepStats,
}

/// A particle readback asked for with `Simulation::request_particles`.
pub struct PendingParticles {
    pub mapped: MapFlag,
    pub submission: wgpu::SubmissionIndex,
    /// Slots copied, and bytes.
    pub range: u32,
    pub bytes: u64,
}
