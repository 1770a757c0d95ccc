//! The runtime: compiled effects simulated on wgpu.
//!
//! - [`device`]: a headless context (best adapter; lavapipe without a GPU)
//!   or an app's own `Device`/`Queue`.
//! - [`simulation`]: buffers, pipelines and the executor; one
//!   [`Simulation`] per effect instance.
//! - [`schedule`]: a step as a list of commands, printable without a GPU.
//! - [`alloc`], [`births`]: the CPU side of birth and death, pure Rust.
//! - [`particles`]: particles read back, and their CSV form.
//!
//! Invariants: the runtime never parses RON and never writes WGSL; every
//! shader it hands to wgpu is a module naga validated in [`crate::codegen`];
//! buffer layouts, bindings and workgroup sizes come from the pass
//! description, never from constants here.

pub mod alloc;
pub mod bake;
pub mod births;
pub mod device;
pub mod particles;
pub mod schedule;
pub mod simulation;

pub use device::{Backend, Gpu};
pub use particles::Particles;
pub use simulation::{Simulation, StepStats};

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
    #[error("a step must be a positive number of seconds, got {0}")]
    BadStep(f32),
    #[error("GPU error: {0}")]
    Gpu(String),
}
