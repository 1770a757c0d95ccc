//! The pass description: everything the runtime needs to run an effect's
//! shaders, and nothing about how they were made.
//!
//! Binding numbers, workgroup sizes and struct offsets here are read back
//! from the naga module after validation, never written down a second time
//! by hand. `snowdrift build` writes this as `<effect>.pipeline.ron`.

use serde::Serialize;

pub use super::registry::Resource;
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
    /// The sprite shader (role `Render`), when the effect renders.
    pub render: Option<PassDesc>,
}

impl PipelineDesc {
    pub fn is_stateless(&self) -> bool {
        self.stateful_because.is_none()
    }

    /// Every pass: the step's, then evaluation and rendering.
    pub fn all_passes(&self) -> impl Iterator<Item = &PassDesc> {
        self.passes
            .iter()
            .chain(self.evaluate.as_ref())
            .chain(self.render.as_ref())
    }

    /// The first pass of a role.
    pub fn pass_with_role(&self, role: PassRole) -> Option<&PassDesc> {
        self.all_passes().find(|p| p.role == role)
    }
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum AllocatorDesc {
    CpuHeap,
    GpuFreeList,
}

/// Particle storage: an array of structs of `lanes` `vec4<f32>` each.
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
    /// The ranges of the places that read it ([`crate::ir::ParamRange`]).
    pub ranges: Vec<crate::ir::ParamRange>,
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

/// What a pass is for. The plan and the runtime find passes by role; a new
/// kind of pass is a new role.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq, Hash)]
pub enum PassRole {
    /// Newborns: one invocation per birth, writing the buffer the update reads.
    Birth,
    /// The fused simulation step.
    Update,
    /// The split layout's first half (forces, collisions).
    Velocity,
    /// The split layout's second half (integration, death rules).
    Position,
    /// The GPU free list's indirect-dispatch arguments.
    Prepare,
    /// Stateless effects: the state now, from birth records (on readback).
    Evaluate,
    /// One stage of the sort network.
    SortStage,
    /// Baking a collider's depth maps.
    Bake,
    /// Drawing the particles.
    Render,
    /// The compute splat: small sprites accumulated in fixed point into the
    /// registry's `SplatAccum` (additive effects).
    Splat,
    /// The splat's resolve: a full-screen triangle adding the accumulated
    /// colour to the target (and clearing the accumulation).
    SplatResolve,
    /// The sprite quads for sprites too large to splat (drawn beside
    /// `Splat`; `Render` draws every sprite).
    RenderLarge,
}

impl PassRole {
    /// Whether the role runs in every simulation step.
    pub fn is_step(self) -> bool {
        matches!(
            self,
            PassRole::Birth
                | PassRole::Update
                | PassRole::Velocity
                | PassRole::Position
                | PassRole::Prepare
                | PassRole::SortStage
        )
    }
}

/// One pass: its role, what it runs and what it binds.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PassDesc {
    pub name: String,
    pub role: PassRole,
    /// The WGSL file `snowdrift build` writes for this pass.
    pub file: String,
    pub kind: PassKind,
    pub bindings: Vec<BindingDesc>,
}

impl PassDesc {
    /// The compute entry point, or the vertex entry point of a render pass.
    pub fn entry_point(&self) -> &str {
        match &self.kind {
            PassKind::Compute { entry_point, .. } => entry_point,
            PassKind::Render(r) => &r.vertex_entry,
        }
    }

    /// The bindings of one group, in binding order.
    pub fn group(&self, group: u32) -> impl Iterator<Item = &BindingDesc> {
        self.bindings.iter().filter(move |b| b.group == group)
    }

    /// Groups `0..=max` this pass binds (empty groups included).
    pub fn group_count(&self) -> u32 {
        self.bindings.iter().map(|b| b.group + 1).max().unwrap_or(0)
    }
}

/// What the runtime builds for a pass.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub enum PassKind {
    Compute {
        entry_point: String,
        workgroup_size: [u32; 3],
        dispatch: Dispatch,
    },
    Render(RenderState),
}

/// A render pipeline's fixed state, as the renderer creates it.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RenderState {
    pub vertex_entry: String,
    pub fragment_entry: String,
    pub blend: crate::ir::Blend,
    /// Whether fragments are depth-tested against the target's depth (when
    /// the renderer gives one), and whether they write it.
    pub depth_test: bool,
    pub depth_write: bool,
    pub topology: Topology,
    /// Vertices drawn per instance (one instance per slot).
    pub vertices_per_instance: u32,
    /// The fragment shader's output is colour times alpha.
    pub premultiplied: bool,
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum Topology {
    TriangleList,
}

/// How many invocations a compute pass needs.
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
    /// The sort's key pass: one per position of the network (the occupied
    /// range padded to a power of two).
    SortPositions,
    /// A global pass of the sort network: one per compared pair (half the
    /// network's size).
    SortPairs,
    /// Fused passes of the sort network: one workgroup per block of
    /// `min(size, local)` positions held in workgroup memory.
    SortBlocks,
    /// One per slot a renderer covers (`Simulation::draw_range()`).
    DrawRange,
}

/// One binding a pass uses, as naga's module declares it.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct BindingDesc {
    pub group: u32,
    pub binding: u32,
    /// The variable's name in the WGSL.
    pub name: String,
    pub resource: Resource,
    pub kind: BindingKind,
    /// The shader stages that use it.
    pub stages: Vec<Stage>,
}

impl BindingDesc {
    /// A storage buffer (counted against the device's per-stage limit).
    pub fn is_storage_buffer(&self) -> bool {
        matches!(
            self.kind,
            BindingKind::Buffer {
                access: Access::StorageRead | Access::StorageReadWrite
            }
        )
    }
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum Stage {
    Compute,
    Vertex,
    Fragment,
}

/// What a binding is, read back from naga's module (address space and type).
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum BindingKind {
    Buffer {
        access: Access,
    },
    Texture {
        dimension: TextureDimension,
        sample: SampleType,
    },
    StorageTexture {
        dimension: TextureDimension,
        format: StorageFormat,
        access: TextureAccess,
    },
    Sampler {
        comparison: bool,
        /// Whether the sampler filters (false for unfilterable textures).
        filtering: bool,
    },
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum Access {
    Uniform,
    StorageRead,
    StorageReadWrite,
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum TextureDimension {
    D2,
    D2Array,
    Cube,
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum SampleType {
    Float { filterable: bool },
    Depth,
    Uint,
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum StorageFormat {
    Rgba8Unorm,
    Rgba16Float,
    Rgba32Float,
    R32Float,
    R32Uint,
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum TextureAccess {
    ReadOnly,
    WriteOnly,
    ReadWrite,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub enum SortDesc {
    None,
    OddEvenMerge { passes_per_frame: u32 },
    Full,
}
