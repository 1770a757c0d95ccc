//! The runtime: compiled effects simulated on wgpu.
//!
//! - [`device`]: a headless context (best adapter; lavapipe without a GPU)
//!   or an app's own `Device`/`Queue`.
//! - [`simulation`]: one [`Simulation`] per effect instance: its systems,
//!   the clock, parameters and camera they share, and the non-blocking
//!   core (`try_step`, `poll_readbacks`).
//! - [`system`]: one [`RunningSystem`] per system of the effect: its
//!   buffers, passes and allocator, and what is read of it (particles,
//!   stats, the sort, the buffers a renderer binds).
//! - [`step`]: the CPU's decisions of a step (births, slots, lifetimes,
//!   what a readback reports), pure Rust.
//! - [`schedule`]: a step as a list of commands that carry their data,
//!   and the [`schedule::FrameState`] that lasts across frames; printable
//!   without a GPU.
//! - [`executor`]: runs a plan's commands with one `match`.
//! - [`resources`], [`pipelines`], [`uniforms`], [`readback`]: buffers by
//!   registry role; compute and render pipelines from the description;
//!   uniform bytes; map flags.
//! - `blocking` (native only): the one wait (`blocking::wait`) and the
//!   blocking forms built on it (`step`, `finish`, `particles`,
//!   `Gpu::headless`), for the command line, tests and native apps.
//! - [`alloc`], [`births`]: the CPU side of birth and death, pure Rust.
//! - [`particles`]: particles read back, and their CSV form.
//!
//! Invariants: the runtime never parses RON and never writes WGSL; every
//! shader it hands to wgpu is a module naga validated in [`crate::codegen`];
//! buffer layouts, bindings (with their kinds) and workgroup sizes come
//! from the pass description, never from constants here; passes are found
//! by role. The core never waits for the GPU: every wait is
//! `blocking::wait` (native only), called by `blocking`'s forms and by the
//! bake's and the lookup kernel's blocking readers (`bake::read_back`,
//! `GpuLookup::samples`, native only), each beside its non-blocking
//! `request_*` form; and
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
pub mod system;
#[cfg(feature = "bench")]
pub mod timing;
pub mod uniforms;

pub use device::{Backend, Gpu};
pub use particles::Particles;
pub use simulation::Simulation;
pub use step::StepStats;
pub use system::RunningSystem;

/// Everything that can go wrong at run time, each with what to do about it.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    /// Opening a device found no adapter: none of the backend asked for
    /// ([`Gpu::request`], `Gpu::headless`), or none that can present to the
    /// window's surface ([`Gpu::request_for_surface`]).
    #[error(
        "no {backend} GPU adapter found. Install a Vulkan driver (on Debian or Ubuntu: \
         `apt-get install mesa-vulkan-drivers`, whose lavapipe runs on the CPU), \
         or try another backend with `--backend gl`"
    )]
    NoAdapter {
        /// The backend looked on (its `Debug` name), or what the surface
        /// needed.
        backend: String,
    },
    /// The adapter was found but refused to open a device with its own
    /// limits and the features asked for.
    #[error("cannot open a device on {adapter}: {message}")]
    Device {
        /// The adapter's name.
        adapter: String,
        /// wgpu's reason.
        message: String,
    },
    /// The effect or a request exceeds the device or a fixed bound: a
    /// particle buffer past the largest storage binding, more storage
    /// buffers in one pass than a stage allows, too many depth maps, a map
    /// larger than the largest texture, a sort larger than the device can
    /// dispatch, a sort range past the sort's capacity. The message says
    /// what to change.
    #[error("{0}")]
    Limit(String),
    /// [`Simulation::set_param`] named a parameter the effect does not
    /// declare.
    #[error("unknown parameter `{name}`; this effect's parameters: {known}")]
    UnknownParam {
        /// The name asked for.
        name: String,
        /// The effect's parameters, comma-separated.
        known: String,
    },
    /// [`Simulation::set_param`] got a value the parameter cannot take: the
    /// wrong number of components, a number that is not finite, or one
    /// outside the ranges of the places that read it.
    #[error("parameter `{name}`: {message}")]
    ParamValue {
        /// The parameter.
        name: String,
        /// What is wrong with the value.
        message: String,
    },
    /// A name the effect does not have: an emitter
    /// ([`Simulation::set_emitter_transform`]), a movable collider
    /// ([`Simulation::set_collider_transform`]) or a mesh collider
    /// ([`Simulation::rebake`]).
    #[error("unknown {what} `{name}`; this effect has: {known}")]
    Unknown {
        /// What kind of thing was looked for (`"emitter"`, ...).
        what: &'static str,
        /// The name asked for.
        name: String,
        /// The names of that kind the effect has, comma-separated.
        known: String,
    },
    /// [`Simulation::rebake`] got positions it cannot use: not one per
    /// vertex of the mesh file, or not finite.
    #[error("mesh collider `{name}`: {message}")]
    Mesh {
        /// The mesh collider.
        name: String,
        /// What is wrong with the positions.
        message: String,
    },
    /// A step of `dt` seconds that is not finite and positive
    /// ([`Simulation::try_step`], `Simulation::step`).
    #[error("a step must be a positive number of seconds, got {0}")]
    BadStep(f32),
    /// wgpu reported an error: the first validation or out-of-memory
    /// error on the device (kept by [`Gpu::check`], so every later check
    /// fails with it too), a failed device poll, a readback that did not
    /// map (or, waiting, not within 30 s), or the sort's shader failing
    /// naga's validation (a bug).
    #[error("GPU error: {0}")]
    Gpu(String),
    /// The device was lost (a driver reset, a removed GPU, or
    /// `device.destroy()`): make a new [`Gpu`] and new simulations.
    #[error("the GPU device was lost ({0}); nothing more can run on it")]
    DeviceLost(String),
    /// A bug in snowdrift: the description and the runtime disagree.
    #[error("internal error: {0} (this is a bug in snowdrift; please report it)")]
    Internal(String),
    /// A bug in snowdrift: a pass binds a resource the runtime does not
    /// create.
    #[error(
        "internal error: pass `{pass}` binds {resource}, which this runtime does not create yet"
    )]
    MissingResource {
        /// The pass.
        pass: String,
        /// The resource's registry role.
        resource: String,
    },
}
