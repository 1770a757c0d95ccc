//! The pass description: everything the runtime needs to run an effect's
//! shaders, and nothing about how they were made.
//!
//! Binding numbers, workgroup sizes and struct offsets here are read back
//! from the naga module after validation, never written down a second time
//! by hand. `snowdrift build` writes this as `<effect>.pipeline.ron`.

use serde::Serialize;

use crate::ir::{AttrRole, Integrator, Ty};

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PipelineDesc {
    pub effect: String,
    pub capacity: u32,
    pub seed: u32,
    /// Seconds per step unless the caller picks another.
    pub time_step: f32,
    pub allocator: AllocatorDesc,
    pub integrator: Integrator,
    /// `None` when the effect is stateless; else why it needs state.
    pub stateful_because: Option<String>,
    pub particle: ParticleLayout,
    pub globals: StructDesc,
    /// The element of `globals.emitters`.
    pub emitter: StructDesc,
    /// The element of `globals.colliders`, when some collider is movable.
    pub collider: Option<StructDesc>,
    pub params: Vec<ParamDesc>,
    /// Size of the params uniform (0 when the effect has none).
    pub params_size: u32,
    pub emitters: Vec<EmitterDesc>,
    pub movable_colliders: Vec<String>,
    pub deaths: DeathsDesc,
    /// Passes in the order one step runs them.
    pub passes: Vec<PassDesc>,
    /// A pass run only when someone reads the particles (stateless effects).
    pub evaluate: Option<PassDesc>,
    pub sort: SortDesc,
    pub render: Option<RenderDesc>,
}

impl PipelineDesc {
    pub fn is_stateless(&self) -> bool {
        self.stateful_because.is_none()
    }

    pub fn pass(&self, name: &str) -> Option<&PassDesc> {
        self.passes
            .iter()
            .chain(self.evaluate.as_ref())
            .find(|p| p.name == name)
    }
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum AllocatorDesc {
    CpuHeap,
    GpuFreeList,
}

/// Particle storage: an array of structs of `lanes` vec4<f32> each.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ParticleLayout {
    pub lanes: u32,
    /// Bytes per particle.
    pub stride: u32,
    pub fields: Vec<FieldDesc>,
    /// What the velocity lanes hold in the simulation buffers.
    pub velocity_storage: VelocityStorage,
    /// What the age lane holds in the simulation buffers.
    pub age_storage: AgeStorage,
}

impl ParticleLayout {
    pub fn field(&self, role: AttrRole) -> Option<&FieldDesc> {
        self.fields.iter().find(|f| f.role == role)
    }

    /// Offset in f32s of a field's first component.
    pub fn float_offset(&self, f: &FieldDesc) -> usize {
        (f.lane * 4 + f.component) as usize
    }
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum VelocityStorage {
    Velocity,
    /// Verlet: the previous position; velocity is (x - prev) / dt_prev.
    PreviousPosition,
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum AgeStorage {
    Age,
    /// Stateless: the time of birth; age is time - birth.
    BirthTime,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FieldDesc {
    pub name: String,
    pub ty: Ty,
    pub role: AttrRole,
    pub lane: u32,
    /// First component within the lane (0..4).
    pub component: u32,
}

/// A uniform struct as naga laid it out.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct StructDesc {
    pub size: u32,
    pub members: Vec<(String, u32)>,
}

impl StructDesc {
    pub fn offset(&self, member: &str) -> Option<u32> {
        self.members
            .iter()
            .find(|(n, _)| n == member)
            .map(|(_, o)| *o)
    }
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ParamDesc {
    pub name: String,
    pub ty: Ty,
    /// Byte offset in the params uniform.
    pub offset: u32,
    pub default: Vec<f32>,
    pub color: bool,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct EmitterDesc {
    pub name: String,
    pub rate: RateDesc,
    pub bursts: Vec<BurstDesc>,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub enum RateDesc {
    None,
    Const(f32),
    /// The value of this parameter, read each step.
    Param(String),
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct BurstDesc {
    pub at: f32,
    pub count: u32,
    pub every: Option<f32>,
    pub times: Option<u32>,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct DeathsDesc {
    /// The CPU computes each particle's lifetime at birth and frees the slot
    /// on time (CPU heap only).
    pub cpu_lifetimes: bool,
    /// Some deaths are decided on the GPU and reported back (dead list or
    /// free list).
    pub gpu_decided: bool,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PassDesc {
    pub name: String,
    pub entry_point: String,
    /// The WGSL file `snowdrift build` writes for this pass.
    pub file: String,
    pub workgroup_size: [u32; 3],
    pub dispatch: Dispatch,
    pub bindings: Vec<BindingDesc>,
}

/// How many invocations a pass needs.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum Dispatch {
    /// One per particle born this step (`globals.spawn_total`).
    Births,
    /// One per slot of the live range (`globals.range`, CPU heap).
    LiveRange,
    /// Workgroup counts written by the `prepare` pass into `indirect`.
    Indirect,
    /// One invocation.
    Single,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct BindingDesc {
    pub group: u32,
    pub binding: u32,
    /// The variable's name in the WGSL.
    pub name: String,
    pub resource: Resource,
    pub access: Access,
}

/// The runtime's buffers, by role.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Resource {
    Globals,
    Params,
    /// The particle buffer this step reads (ping-pong "A").
    StateCurrent,
    /// The particle buffer this step writes (ping-pong "B").
    StateNext,
    Counters,
    DeadList,
    SpawnSlots,
    FreeList,
    Indirect,
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum Access {
    Uniform,
    StorageRead,
    StorageReadWrite,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub enum SortDesc {
    None,
    OddEvenMerge { passes_per_frame: u32 },
    Full,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RenderDesc {
    pub blend: crate::ir::Blend,
    /// Shader for the sprites (vertex `sprite_vs`, fragment `sprite_fs`).
    pub file: String,
    /// Group 0 as the vertex stage uses it; group 1 binding 0 is the camera.
    pub bindings: Vec<BindingDesc>,
}
