//! The runtime: compiled effects simulated on wgpu.
//!
//! - [`device`]: a headless context (best adapter; lavapipe without a GPU)
//!   or an app's own `Device`/`Queue`.
//! - [`simulation`]: one [`Simulation`] per effect instance, and its
//!   non-blocking core (`try_step`, `poll_readbacks`, `try_particles`).
//! - [`step`]: the CPU's decisions of a step (births, slots, lifetimes,
//!   what a readback reports), pure Rust.
//! - [`schedule`]: a step as a list of commands that carry their data,
//!   and the [`schedule::FrameState`] that lasts across frames; printable
//!   without a GPU.
//! - [`executor`]: runs a plan's commands with one `match`.
//! - [`resources`], [`pipelines`], [`uniforms`], [`readback`]: buffers by
//!   registry role; compute and render pipelines from the description;
//!   uniform bytes; map flags.
//! - [`blocking`]: everything that waits (`step`, `finish`, `particles`,
//!   `Gpu::headless`), for the command line and tests.
//! - [`alloc`], [`births`]: the CPU side of birth and death, pure Rust.
//! - [`particles`]: particles read back, and their CSV form.
//!
//! Invariants: the runtime never parses RON and never writes WGSL; every
//! shader it hands to wgpu is a module naga validated in [`crate::codegen`];
//! buffer layouts, bindings (with their kinds) and workgroup sizes come
//! from the pass description, never from constants here; passes are found
//! by role. The core never waits for the GPU (only [`blocking`] does), and
//! decisions never depend on GPU timing: a step decides with the readback
//! of the step `READBACK_DELAY` before it, taken in exactly then.

pub mod alloc;
pub mod bake;
pub mod births;
#[cfg(not(target_arch = "wasm32"))]
pub mod blocking;
pub mod device;
pub mod executor;
pub mod particles;
pub mod pipelines;
pub mod readback;
pub mod rebake;
pub mod resources;
pub mod schedule;
pub mod simulation;
pub mod sort;
pub mod step;
#[cfg(feature = "bench")]
pub mod timing;
pub mod uniforms;

pub use device::{Backend, Gpu};
pub use particles::Particles;
pub use simulation::Simulation;
pub use step::StepStats;

/// Everything that can go wrong at run time, each with what to do about it.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    #[error(
        "no {backend} GPU adapter found. Install a Vulkan driver (on Debian or Ubuntu: \
         `apt-get install mesa-vulkan-drivers`, whose lavapipe runs on the CPU), \
         or try another backend with `--backend gl`"
    )]
    NoAdapter { backend: String },
    #[error("cannot open a device on {adapter}: {message}")]
    Device { adapter: String, message: String },
    #[error("{0}")]
    Limit(String),
    #[error("unknown parameter `{name}`; this effect's parameters: {known}")]
    UnknownParam { name: String, known: String },
    #[error("parameter `{name}`: {message}")]
    ParamValue { name: String, message: String },
    #[error("unknown {what} `{name}`; this effect has: {known}")]
    Unknown {
        what: &'static str,
        name: String,
        known: String,
    },
    #[error("mesh collider `{name}`: {message}")]
    Mesh { name: String, message: String },
    #[error("a step must be a positive number of seconds, got {0}")]
    BadStep(f32),
    #[error("GPU error: {0}")]
    Gpu(String),
    #[error("the GPU device was lost ({0}); nothing more can run on it")]
    DeviceLost(String),
    /// A bug in snowdrift: the description and the runtime disagree.
    #[error("internal error: {0} (this is a bug in snowdrift; please report it)")]
    Internal(String),
    #[error(
        "internal error: pass `{pass}` binds {resource}, which this runtime does not create yet"
    )]
    MissingResource { pass: String, resource: String },
}
