//! The pass description: everything the runtime needs to run an effect's
//! shaders, and nothing about how they were made.
//!
//! Binding numbers, workgroup sizes and struct offsets here are read back
//! from the naga module after validation, never written down a second time
//! by hand. `snowdrift build` writes this as `<effect>.pipeline.ron`.

use serde::Serialize;

pub use super::registry::Resource;
use crate::ir::{AttrRole, Integrator, Ty};

/// A system's description: its settings, the layouts of its particle and
/// uniforms, its emitters, and the passes one step runs. Built by
/// [`super::generate`]; the runtime creates its buffers and pipelines
/// from it and plans each step by it.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PipelineDesc {
    /// The system's name (in the one-system form, the effect's): what the
    /// runtime's errors name.
    pub system: String,
    /// Particle slots. The runtime sizes each particle buffer at
    /// `capacity * particle.stride` bytes, gives the allocator this many
    /// slots and writes it into `globals.capacity`.
    pub capacity: u32,
    /// Which slot allocator the runtime runs.
    pub allocator: AllocatorDesc,
    /// The integrator the simulation passes were generated for (for
    /// reports; what it means for the buffers is
    /// [`ParticleLayout::velocity_storage`]).
    pub integrator: Integrator,
    /// `None` when the effect is stateless; else why it needs state.
    pub stateful_because: Option<String>,
    /// How a particle is stored in the state buffers: the runtime sizes
    /// them and decodes readbacks by it.
    pub particle: ParticleLayout,
    /// The `Globals` uniform as naga laid it out in the birth pass: the
    /// runtime allocates `size` bytes and writes each step's time, `dt`,
    /// range, counts and transforms at the members' offsets.
    pub globals: StructDesc,
    /// The element of `globals.emitters`.
    pub emitter: StructDesc,
    /// The element of `globals.colliders`, when some collider is movable.
    pub collider: Option<StructDesc>,
    /// The effect's parameters in declaration order: the runtime finds
    /// `set_param`'s names here and writes their values into the params
    /// uniform at their offsets.
    pub params: Vec<ParamDesc>,
    /// Size of the params uniform (0 when the effect has none).
    pub params_size: u32,
    /// The emitters in declaration order (the order of `globals.emitters`):
    /// the runtime's birth clock counts each step's births from their rates
    /// and bursts.
    pub emitters: Vec<EmitterDesc>,
    /// Names of the colliders declared `movable: true`, by their index in
    /// `globals.colliders` (what `set_collider_transform` looks up).
    pub movable_colliders: Vec<String>,
    /// Who decides deaths and frees slots: what the runtime's allocator
    /// must do besides the shaders.
    pub deaths: DeathsDesc,
    /// Passes in the order one step runs them.
    pub passes: Vec<PassDesc>,
    /// A pass run only when someone reads the particles (stateless effects).
    pub evaluate: Option<PassDesc>,
    /// Whether and how the runtime sorts the particles at the end of a
    /// step.
    pub sort: SortDesc,
    /// The sprite shader (role `Render`), when the effect renders.
    pub render: Option<PassDesc>,
    /// The trails' ring, when the effect draws trails: the runtime
    /// allocates `capacity x length` positions of 16 bytes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trail: Option<TrailDesc>,
    /// The neighbour grid, when the system has a `Neighbors` node: what
    /// the runtime sizes its buffers by.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grid: Option<GridDesc>,
    /// What a renderer sizes its compute draw paths' buffers and uniforms
    /// by, when the system has them.
    pub draw: DrawDesc,
}

/// The numbers of a system's compute draw paths, as the writer wrote the
/// passes: what the renderer allocates and writes into their uniforms.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct DrawDesc {
    /// The compute splat (additive, or `order: Weighted`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub splat: Option<SplatDesc>,
    /// The tile compositor (ordered alpha).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tiles: Option<TilesDesc>,
}

/// The compute splat's numbers.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct SplatDesc {
    /// `u32`s per pixel of the accumulation buffer (`SplatAccum`).
    pub channels: u32,
    /// Fixed-point units per 1.0 of colour (`SplatTarget::scale`): no sum
    /// of the capacity's samples can wrap.
    pub scale: f32,
    /// Sprites up to this projected radius in pixels are splatted
    /// (`SplatTarget::max_radius`); larger ones are drawn as quads.
    pub max_radius_px: f32,
    /// `order: Weighted`: the depth weight needs the camera each draw.
    pub weighted: bool,
}

/// The tile compositor's numbers.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct TilesDesc {
    /// Pixels a tile of the staged composite is wide and high.
    pub tile_px: u32,
    /// Pixels a tile of the direct composite is wide and high.
    pub direct_tile_px: u32,
    /// Sprites up to this projected radius in pixels are composited; a
    /// frame with a larger visible one falls back to the quads.
    pub max_radius_px: f32,
    /// The most tiles one composited sprite covers, staged and direct:
    /// the pair list holds this many per slot of the capacity.
    pub max_tiles_per_sprite: u32,
    /// The same for the direct composite's tiles.
    pub direct_max_tiles_per_sprite: u32,
    /// Bytes of one projected sprite (`TileRecords`), per draw position.
    pub record_bytes: u32,
}

/// A trail's ring (`render: Trails(length, every, ..)`).
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub struct TrailDesc {
    /// Past positions kept per particle.
    pub length: u32,
    /// Steps between two positions kept.
    pub every: u32,
}

impl TrailDesc {
    /// The ring's bytes for `capacity` particles.
    pub fn bytes(&self, capacity: u32) -> u64 {
        capacity as u64 * self.length as u64 * 16
    }
}

impl PipelineDesc {
    /// Whether the effect has no simulation pass (`stateful_because` is
    /// `None`): the state is evaluated in closed form from birth records.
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

/// Which slot allocator an effect uses (`allocator` in the file).
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum AllocatorDesc {
    /// The CPU keeps the free slots: it uploads each step's birth slots to
    /// `spawn_slots`, frees deaths it predicts or reads back from the dead
    /// list, and per-slot passes cover the live range (`globals.range`).
    CpuHeap,
    /// A stack of free slots on the GPU: births pop, deaths push, and
    /// per-slot passes are dispatched indirectly by `prepare`.
    GpuFreeList,
}

/// Particle storage: an array of structs of `lanes` `vec4<f32>` each.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ParticleLayout {
    /// `vec4<f32>` lanes per particle (at least 2: position + age and
    /// velocity + lifetime).
    pub lanes: u32,
    /// Bytes per particle.
    pub stride: u32,
    /// Where each stored attribute lives, built-ins first.
    pub fields: Vec<FieldDesc>,
    /// What the velocity lanes hold in the simulation buffers.
    pub velocity_storage: VelocityStorage,
    /// What the age lane holds in the simulation buffers.
    pub age_storage: AgeStorage,
}

impl ParticleLayout {
    /// The first field of a role (built-ins are always there; hidden roles
    /// only when the effect needs them). Does not allocate.
    pub fn field(&self, role: AttrRole) -> Option<&FieldDesc> {
        self.fields.iter().find(|f| f.role == role)
    }

    /// Offset in f32s of a field's first component.
    pub fn float_offset(&self, f: &FieldDesc) -> usize {
        (f.lane * 4 + f.component) as usize
    }
}

/// What a particle's velocity lanes hold.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum VelocityStorage {
    /// The velocity itself.
    Velocity,
    /// Verlet: the previous position; velocity is (x - prev) / dt_prev.
    PreviousPosition,
}

/// What a particle's age component holds.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum AgeStorage {
    /// The age in seconds.
    Age,
    /// Stateless: the time of birth; age is time - birth.
    BirthTime,
}

/// Where one attribute lives in a particle.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FieldDesc {
    /// The attribute's name (`a_<name>` in the WGSL).
    pub name: String,
    /// Its type: how many consecutive components it takes.
    pub ty: Ty,
    /// Built-in, authored or hidden.
    pub role: AttrRole,
    /// The `vec4<f32>` lane it is in.
    pub lane: u32,
    /// First component within the lane (0..4).
    pub component: u32,
}

/// A uniform struct as naga laid it out.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct StructDesc {
    /// The struct's size in bytes (naga's span, trailing padding included).
    pub size: u32,
    /// Each member's name and byte offset, in declaration order.
    pub members: Vec<(String, u32)>,
}

impl StructDesc {
    /// The byte offset of the member called `member`, `None` if there is
    /// no such member.
    pub fn offset(&self, member: &str) -> Option<u32> {
        self.members
            .iter()
            .find(|(n, _)| n == member)
            .map(|(_, o)| *o)
    }
}

/// One parameter of the effect (`params` in the file).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ParamDesc {
    /// The parameter's name (`p_<name>` in the `Params` struct).
    pub name: String,
    /// Its type: how many floats `set_param` takes and the runtime writes.
    pub ty: Ty,
    /// Byte offset in the params uniform.
    pub offset: u32,
    /// The default value, `ty.width()` floats.
    pub default: Vec<f32>,
    /// Declared as `Color(..)`: a UI would show a colour picker.
    pub color: bool,
    /// The ranges of the places that read it ([`crate::ir::ParamRange`]).
    pub ranges: Vec<crate::ir::ParamRange>,
}

/// One emitter: what the CPU needs to count its births.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct EmitterDesc {
    /// The emitter's name (what `set_emitter_transform` looks up).
    pub name: String,
    /// Its continuous rate.
    pub rate: RateDesc,
    /// Its births per metre moved, if it has `per_meter`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub per_meter: Option<PerMeterDesc>,
    /// Its bursts, in the file's order.
    pub bursts: Vec<BurstDesc>,
}

/// `per_meter`: births per metre that the emitter's anchor (its shape's
/// centre, point or apex) moves in world space, counted on the CPU from
/// the step's transforms (fractions carry with the rate's).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PerMeterDesc {
    /// Particles per metre.
    pub rate: RateDesc,
    /// The anchor, in emitter space.
    pub anchor: [f32; 3],
}

/// An emitter's continuous birth rate, in particles per second; the
/// runtime carries fractions of a particle to the next step.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub enum RateDesc {
    /// No continuous births (bursts only).
    None,
    /// A fixed rate.
    Const(f32),
    /// The value of this parameter, read each step.
    Param(String),
}

/// A burst: `count` particles at once, at `at` and optionally repeating.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct BurstDesc {
    /// Seconds after the effect starts.
    pub at: f32,
    /// Particles per burst.
    pub count: u32,
    /// Repeat period in seconds; `None` for a single burst.
    pub every: Option<f32>,
    /// How many bursts in all when repeating; `None` for no end.
    pub times: Option<u32>,
}

/// Who decides deaths, and so what the runtime does to free slots.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct DeathsDesc {
    /// The CPU computes each particle's lifetime at birth and frees the slot
    /// on time (CPU heap only).
    pub cpu_lifetimes: bool,
    /// Some deaths are decided on the GPU and reported back (dead list or
    /// free list).
    pub gpu_decided: bool,
}

/// The neighbour grid's sizes ([`crate::ir::Neighbors`]): the runtime
/// allocates `cells` counts, `cells + 1` starts, `blocks` block sums, two
/// u32 per slot (rank, order) and `sums` vec4 per slot.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct GridDesc {
    /// Cells of the table.
    pub cells: u32,
    /// Workgroups of the scan.
    pub blocks: u32,
    /// Sums per slot.
    pub sums: u32,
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
    /// The neighbour grid: each live particle counted into its cell, its
    /// place in the cell kept.
    GridCount,
    /// The grid's scan: each block of cells' exclusive sums and total (the
    /// counts zeroed for the next step).
    GridScan,
    /// The scan's block totals summed (one workgroup).
    GridBlockScan,
    /// Each cell's start made global (the block's sum added).
    GridOffsets,
    /// The slots written in cell order.
    GridScatter,
    /// Each slot's place in its cell in slot order (the sums' one order):
    /// the cell's slots before it counted.
    GridSort,
    /// Each slot and its position written at that place.
    GridPlace,
    /// The `Neighbors` sums: each particle's loop over the 27 cells around
    /// it.
    NeighborSums,
    /// After the update: the sub-emitters' event counts capped, counted
    /// and turned into their births' dispatches.
    EventPrepare,
    /// One sub-emitter's births from the step's events.
    EventBirth,
    /// Before a sub-emitter's births: whether they fit the free slots.
    EventSelect,
    /// A histogram of a sub-emitter's births' keys (when they overflow).
    EventHistogram,
    /// A pick over that histogram: which of the births fit.
    EventPick,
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
    /// The tile compositor (`blend: Alpha` with an order): project each
    /// slot's sprite once into its record, in slot order.
    TileProject,
    /// Count the tiles each sprite covers, per run of draw positions.
    TileBin,
    /// Per tile: each run's first index within the tile's list.
    TileScan,
    /// Each tile's list in the pair buffer (one invocation over the tiles).
    TileOffsets,
    /// The (tile, sprite) pairs, each tile's list in draw order.
    TileEmit,
    /// One workgroup per tile: its list front to back, one invocation per
    /// pixel.
    TileComposite,
    /// The same, each pixel walking the tile's list on its own (no
    /// workgroup memory, no barriers; the renderer picks one of the two).
    TileCompositeDirect,
    /// The direct form at its least tile size, the tile's pixels in
    /// registers (the renderer picks it when its tiles are that size).
    TileCompositeRegisters,
    /// A full-screen triangle compositing the tiles over the target.
    TileResolve,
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
                | PassRole::GridCount
                | PassRole::GridScan
                | PassRole::GridBlockScan
                | PassRole::GridOffsets
                | PassRole::GridScatter
                | PassRole::GridSort
                | PassRole::GridPlace
                | PassRole::NeighborSums
                | PassRole::EventPrepare
                | PassRole::EventBirth
                | PassRole::EventSelect
                | PassRole::EventHistogram
                | PassRole::EventPick
                | PassRole::SortStage
        )
    }
}

/// One pass: its role, what it runs and what it binds.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PassDesc {
    /// The pass's name (`birth`, `update`, ...): the key of
    /// [`super::CompiledSystem::pass`] and the label of its wgpu objects.
    pub name: String,
    /// What the pass is for.
    pub role: PassRole,
    /// The WGSL file `snowdrift build` writes for this pass.
    pub file: String,
    /// A compute dispatch or a render pipeline.
    pub kind: PassKind,
    /// The bindings the pass's entry points use, in (group, binding) order:
    /// the runtime makes one bind group layout per group from their kinds
    /// and binds each one's resource.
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

    /// How many invocations a compute pass asks for (`None`: a render
    /// pass).
    pub fn dispatch(&self) -> Option<Dispatch> {
        match &self.kind {
            PassKind::Compute { dispatch, .. } => Some(*dispatch),
            PassKind::Render(_) => None,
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
    /// A compute pipeline over a linear range of invocations.
    Compute {
        /// The compute entry point's name.
        entry_point: String,
        /// Threads per workgroup, as naga read `@workgroup_size`; the
        /// runtime divides invocations by `workgroup_size[0]`, rounding up,
        /// to get workgroups (folded into y past the per-dimension limit).
        workgroup_size: [u32; 3],
        /// How many invocations the runtime asks for.
        dispatch: Dispatch,
    },
    /// A render pipeline with this fixed state.
    Render(RenderState),
}

/// A render pipeline's fixed state, as the renderer creates it.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RenderState {
    /// The vertex shader's entry point.
    pub vertex_entry: String,
    /// The fragment shader's entry point.
    pub fragment_entry: String,
    /// How fragments blend into the colour target (the effect's `blend`).
    pub blend: crate::ir::Blend,
    /// Whether fragments are depth-tested against the target's depth (when
    /// the renderer gives one), and whether they write it.
    pub depth_test: bool,
    /// Whether fragments write the target's depth (opaque sprites only).
    pub depth_write: bool,
    /// How the vertices make primitives (no vertex buffers: the vertex
    /// shader builds them from the vertex and instance index).
    pub topology: Topology,
    /// Vertices drawn per instance (one instance per slot).
    pub vertices_per_instance: u32,
    /// The fragment shader's output is colour times alpha.
    pub premultiplied: bool,
    /// Triangles seen from behind (clockwise on screen) are not drawn:
    /// mesh particles of a closed mesh, whose back faces are hidden.
    pub cull_back: bool,
}

/// A render pass's primitive topology.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum Topology {
    /// Every three vertices are one triangle.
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
    /// This many invocations, known when the effect is compiled (the
    /// neighbour grid's cells, its scan's blocks).
    Fixed(u32),
    /// Workgroup counts the event passes wrote into entry `n` of
    /// `EventArgs` (a sub-emitter's births, histograms or picks).
    EventArgs(u32),
    /// The sort's key pass: one per position of the network (the occupied
    /// range padded to a power of two).
    SortPositions,
    /// A global pass of the sort network: one per compared pair (half the
    /// network's size).
    SortPairs,
    /// Fused passes of the sort network: one workgroup per block of
    /// `min(size, local)` positions held in workgroup memory.
    SortBlocks,
    /// One per slot a renderer covers (`RunningSystem::draw_range()`).
    DrawRange,
    /// One per draw position (`RunningSystem::draw_instances()`: the
    /// sort's positions when sorted, else the draw range).
    DrawPositions,
    /// The tile compositor: one per run of draw positions (the renderer
    /// sizes the runs, [`crate::structs::TileGrid::runs`]).
    TileRuns,
    /// The tile compositor: one per tile of the target.
    PerTile,
    /// The tile compositor: one workgroup per tile, across and down.
    TileGrid,
}

/// One binding a pass uses, as naga's module declares it.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct BindingDesc {
    /// The bind group: 0 per effect, 1 per view ([`super::registry`]).
    pub group: u32,
    /// The binding number within the group.
    pub binding: u32,
    /// The variable's name in the WGSL.
    pub name: String,
    /// What the runtime binds there; `src` and `dst` are already the
    /// particle buffer this pass reads or writes ([`super::StateIo`]).
    pub resource: Resource,
    /// What the bind group layout entry declares.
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

/// A shader stage: where a binding is visible.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum Stage {
    /// A compute entry point.
    Compute,
    /// A vertex entry point.
    Vertex,
    /// A fragment entry point.
    Fragment,
}

/// What a binding is, read back from naga's module (address space and type).
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum BindingKind {
    /// A `var<uniform>` or `var<storage>` buffer.
    Buffer {
        /// Uniform, or storage read-only or read-write.
        access: Access,
    },
    /// A sampled texture (`texture_2d<T>` and the like).
    Texture {
        /// The view dimension.
        dimension: TextureDimension,
        /// What the texels are read as.
        sample: SampleType,
    },
    /// A storage texture (`texture_storage_*`; no registry row has one yet).
    StorageTexture {
        /// The view dimension.
        dimension: TextureDimension,
        /// The texel format.
        format: StorageFormat,
        /// Whether the shader reads, writes or both.
        access: TextureAccess,
    },
    /// A sampler.
    Sampler {
        /// A comparison sampler (`sampler_comparison`).
        comparison: bool,
        /// Whether the sampler filters (false for unfilterable textures).
        filtering: bool,
    },
}

/// How a shader may access a buffer.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum Access {
    /// `var<uniform>`.
    Uniform,
    /// `var<storage, read>`.
    StorageRead,
    /// `var<storage, read_write>`.
    StorageReadWrite,
}

/// A texture binding's view dimension.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum TextureDimension {
    /// `texture_2d`.
    D2,
    /// `texture_2d_array` (the depth maps: one layer per texture of a map).
    D2Array,
    /// `texture_cube`.
    Cube,
}

/// What a sampled texture's texels are read as.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum SampleType {
    /// `f32` texels.
    Float {
        /// Whether the runtime's texture can be filtered (naga cannot tell;
        /// the registry's [`super::registry::Entry::filterable`]).
        filterable: bool,
    },
    /// A depth texture (`texture_depth_*`).
    Depth,
    /// `u32` texels (the `Fixed8` and `Fixed16` depth maps).
    Uint,
}

/// A storage texture's texel format (the formats the runtime maps to wgpu).
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum StorageFormat {
    /// `rgba8unorm`.
    Rgba8Unorm,
    /// `rgba16float`.
    Rgba16Float,
    /// `rgba32float`.
    Rgba32Float,
    /// `r32float`.
    R32Float,
    /// `r32uint`.
    R32Uint,
}

/// How a shader may access a storage texture.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum TextureAccess {
    /// `read`.
    ReadOnly,
    /// `write`.
    WriteOnly,
    /// `read_write`.
    ReadWrite,
}

/// Whether and how the runtime sorts the particles back to front, at the
/// end of every step (the key pass, then passes of the network).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub enum SortDesc {
    /// Not sorted.
    None,
    /// Amortised: the next `passes_per_frame` passes of the network each
    /// step, continuing where the last step stopped
    /// ([`crate::sort::Mode::Amortised`]).
    OddEvenMerge {
        /// Passes of the network run per step (at least one).
        passes_per_frame: u32,
    },
    /// The whole network every step ([`crate::sort::Mode::Full`]).
    Full,
}
