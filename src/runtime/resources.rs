//! The GPU resources of one running system, by registry role: created
//! from the pass description and found by [`Resource`] when a bind group
//! or a command needs them; and the [`Events`] an effect's systems share.

use super::RuntimeError;
use super::device::Gpu;
use super::schedule::{READBACK_RING, State};
use crate::codegen::desc::{AllocatorDesc, PipelineDesc, Resource};

/// Bytes of the per-step counters struct ([`crate::structs::Counters`]).
pub const COUNTERS: u64 = std::mem::size_of::<crate::structs::Counters>() as u64;
/// Bytes of the free list's header ([`crate::structs::FreeListHeader`]),
/// which a step's readback copies after the counters.
pub const FREE_LIST_HEADER: u64 = std::mem::size_of::<crate::structs::FreeListHeader>() as u64;

/// Every buffer of one system, by the role it plays in the registry.
/// Its fields are the runtime's own; an app reaches the buffers it may
/// bind through `RunningSystem` (`state_buffer`, `render_bind_group`).
pub struct Buffers {
    /// The two particle buffers (`State::A`, `State::B`): one is read, the
    /// other written, swapped by the steps.
    pub(crate) state: [wgpu::Buffer; 2],
    /// The `Globals` uniform (time, step, range, emitters, colliders).
    pub(crate) globals: wgpu::Buffer,
    /// The `Params` uniform; `None` when the effect has no parameters.
    pub(crate) params: Option<wgpu::Buffer>,
    /// The CPU heap's slots for a step's births (CPU heap only).
    pub(crate) spawn_slots: Option<wgpu::Buffer>,
    /// The per-step counters ([`COUNTERS`] bytes), cleared each step.
    pub(crate) counters: wgpu::Buffer,
    /// Slots the GPU killed this step (CPU heap with GPU-decided deaths).
    pub(crate) dead_list: Option<wgpu::Buffer>,
    /// The GPU free list: its header, then a stack of free slots (GPU free
    /// list only).
    pub(crate) free_list: Option<wgpu::Buffer>,
    /// The workgroup counts the `prepare` pass writes for indirect
    /// dispatches (GPU free list only).
    pub(crate) indirect: Option<wgpu::Buffer>,
    /// The readback ring: `READBACK_RING` mappable copies of a step's
    /// counters and dead list or free-list header.
    pub(crate) readback: Vec<wgpu::Buffer>,
    /// Bytes of each readback buffer.
    pub(crate) readback_size: u64,
    /// Dead-list entries one step can report (CPU heap with GPU deaths).
    pub(crate) dead_capacity: u32,
    /// Created on the first particle readback.
    pub(crate) particles: Option<wgpu::Buffer>,
    /// The sort's keys, order and pipelines (sorted systems; set when the
    /// system is made, which can fail on device limits).
    pub(crate) sort: Option<super::sort::GpuSort>,
    /// The key pass's uniform (`SortView`: eye, network size).
    pub(crate) sort_view: Option<wgpu::Buffer>,
    /// The mesh colliders' baked depth maps (set when the system is made,
    /// which can fail on device limits).
    pub(crate) depth: Option<DepthMaps>,
    /// The trails' ring (capacity x length positions), when the effect
    /// draws trails.
    pub(crate) trail: Option<wgpu::Buffer>,
    /// The effect's [`Events`] (effects with a `SubEmitter`), which
    /// every system binds.
    pub(crate) events: Option<Events>,
    /// The mesh emitters' triangles ([`crate::ir::System::spawn_meshes`]),
    /// uploaded once when the system is made.
    pub(crate) spawn_meshes: Option<wgpu::Buffer>,
    /// The mesh every particle draws ([`crate::ir::MeshParticles`]'s
    /// corners), uploaded once.
    pub(crate) particle_mesh: Option<wgpu::Buffer>,
    /// The neighbour grid and its sums, when the system has `Neighbors`.
    pub(crate) grid: Option<GridBuffers>,
}

/// The neighbour grid's buffers ([`crate::codegen::desc::GridDesc`]), by
/// registry role.
pub struct GridBuffers {
    pub(crate) counts: wgpu::Buffer,
    pub(crate) starts: wgpu::Buffer,
    pub(crate) blocks: wgpu::Buffer,
    pub(crate) ranks: wgpu::Buffer,
    pub(crate) order: wgpu::Buffer,
    pub(crate) positions: wgpu::Buffer,
    pub(crate) sums: wgpu::Buffer,
}

/// The sub-emitters' buffers an effect's systems share: the `Events`
/// buffer (the heads, then the records parents append and children's
/// births read) and the event births' indirect dispatches. Cheap to clone
/// (wgpu buffers are handles).
#[derive(Clone)]
pub struct Events {
    /// Heads, then records ([`crate::Compiled::events_bytes`] bytes).
    pub(crate) buffer: wgpu::Buffer,
    /// One `DispatchArgs` per sub-emitter the effect may have.
    pub(crate) args: wgpu::Buffer,
}

impl Events {
    /// The buffers of `compiled`'s events; `None` when it has no
    /// sub-emitter. Allocates both; submits nothing.
    pub fn new(gpu: &Gpu, compiled: &crate::Compiled) -> Option<Events> {
        let bytes = compiled.events_bytes();
        (bytes > 0).then(|| {
            let storage = |label: &str, size: u64, usage: wgpu::BufferUsages| {
                gpu.device().create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size,
                    usage: wgpu::BufferUsages::STORAGE | usage,
                    mapped_at_creation: false,
                })
            };
            let args = compiled.event_args_bytes();
            Events {
                buffer: storage("events", bytes, wgpu::BufferUsages::COPY_SRC),
                args: storage("event dispatches", args, wgpu::BufferUsages::INDIRECT),
            }
        })
    }
}

/// Every depth map of an effect's mesh colliders, numbered as the update
/// pass binds them (`depth_map_n`), and their `DmMap` uniforms.
pub struct DepthMaps {
    /// The maps, every mesh collider's in op order.
    pub(crate) maps: Vec<super::bake::MapTexture>,
    /// One 2D-array view per map, as the update pass binds it.
    pub(crate) views: Vec<wgpu::TextureView>,
    /// The `DmMap` uniforms (`MAX_DEPTH_MAPS` entries): each map's
    /// resolution and frame.
    pub(crate) info: wgpu::Buffer,
    /// The normal-index texture, where a collider has `normals: Table`
    /// (uploaded once; a rebake leaves it as it is).
    pub(crate) normal_table: Option<super::bake::NormalTable>,
    /// The bake's module and pipelines, kept for rebakes.
    pub(crate) baker: super::bake::Baker,
}

impl DepthMaps {
    /// Bakes every mesh collider of `fx` (`None` without mesh colliders).
    /// Allocates the maps' textures, the uniform buffer, the bake's shader
    /// and pipelines (and the normal table where used) and submits one bake
    /// per mesh collider; does not wait. Fails with
    /// [`RuntimeError::Limit`] past `MAX_DEPTH_MAPS` maps or the device's
    /// largest texture.
    pub fn bake(gpu: &Gpu, fx: &crate::ir::System) -> Result<Option<DepthMaps>, RuntimeError> {
        let total = fx.depth_maps().len() as u32;
        if total == 0 {
            return Ok(None);
        }
        if total > crate::codegen::registry::MAX_DEPTH_MAPS {
            return Err(RuntimeError::Limit(format!(
                "the effect's mesh colliders have {total} depth maps; at most {} fit in one pass",
                crate::codegen::registry::MAX_DEPTH_MAPS
            )));
        }
        let info = gpu.device().create_buffer(&wgpu::BufferDescriptor {
            label: Some("depth map info"),
            size: crate::codegen::registry::MAX_DEPTH_MAPS as u64
                * std::mem::size_of::<crate::depthmap::lookup::MapUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut d = DepthMaps {
            maps: Vec::new(),
            views: Vec::new(),
            info,
            normal_table: fx
                .uses_normal_table()
                .then(|| super::bake::NormalTable::new(gpu)),
            baker: super::bake::Baker::new(gpu)?,
        };
        for m in fx.mesh_colliders() {
            let maps = super::bake::bake_textures_with(gpu, &mut d.baker, &m.mesh, &m.maps)?;
            d.maps.extend(maps);
        }
        d.refresh(gpu)?;
        Ok(Some(d))
    }

    /// Views and uniforms of the maps as they are now.
    fn refresh(&mut self, gpu: &Gpu) -> Result<(), RuntimeError> {
        self.views = self
            .maps
            .iter()
            .map(super::bake::MapTexture::array_view)
            .collect();
        let uniforms: Vec<_> = self
            .maps
            .iter()
            .map(|m| crate::depthmap::lookup::MapUniform::of(m.spec.resolution(), &m.frame))
            .collect();
        gpu.queue()
            .write_buffer(&self.info, 0, bytemuck::cast_slice(&uniforms));
        gpu.check()
    }

    /// Bakes the maps of mesh collider `k` (op order) again from `mesh`,
    /// into the same textures (the passes' bind groups hold them), and
    /// refreshes their frames and `DmMap`s. Submits one bake; allocates
    /// only its transient vertex buffer, z-buffers and per-draw uniforms
    /// (and new views of the same textures). Does not wait.
    pub fn rebake(
        &mut self,
        gpu: &Gpu,
        fx: &crate::ir::System,
        k: usize,
        mesh: &crate::mesh::Mesh,
    ) -> Result<(), RuntimeError> {
        let colliders: Vec<_> = fx.mesh_colliders().collect();
        let Some(c) = colliders.get(k) else {
            return Err(RuntimeError::Internal(format!(
                "no mesh collider {k} (the effect has {})",
                colliders.len()
            )));
        };
        let first: usize = colliders[..k].iter().map(|c| c.maps.len()).sum();
        let maps = &mut self.maps[first..first + c.maps.len()];
        super::bake::render_maps(gpu, &mut self.baker, mesh, maps)?;
        self.refresh(gpu)
    }
}

impl Buffers {
    /// Every buffer the description's passes bind, sized for its capacity.
    /// Allocates them all on the GPU (the particle buffers are capacity x
    /// stride bytes each) and queues the free list's initial contents
    /// (written at the next submission); the sort and depth maps are
    /// [`super::Simulation::new`]'s.
    pub fn new(gpu: &Gpu, desc: &PipelineDesc) -> Buffers {
        let device = &gpu.device();
        let capacity = desc.capacity as u64;
        let state_size = capacity * desc.particle.stride as u64;
        let storage = |label: &str, size: u64, extra: wgpu::BufferUsages| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | extra,
                mapped_at_creation: false,
            })
        };
        let uniform = |label: &str, size: u64| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let heap_alloc = desc.allocator == AllocatorDesc::CpuHeap;
        let dead_capacity = if heap_alloc && desc.deaths.gpu_decided {
            // Room for every slot to die in one step: a shorter list would
            // keep some deaths for a later step, and which would follow the
            // GPU's thread order (one seed, different particles).
            desc.capacity
        } else {
            0
        };
        let extra = if heap_alloc {
            dead_capacity as u64 * 4
        } else {
            FREE_LIST_HEADER
        };
        let readback_size = COUNTERS + extra;
        let copy_src = wgpu::BufferUsages::COPY_SRC;
        let buf = Buffers {
            state: [
                storage("state A", state_size, copy_src),
                storage("state B", state_size, copy_src),
            ],
            globals: uniform("globals", desc.globals.size as u64),
            // A uniform for every pass but the compute splat, which reads
            // it as read-only storage (a lavapipe crash).
            params: (desc.params_size > 0).then(|| {
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("params"),
                    size: (desc.params_size as u64).max(16),
                    usage: wgpu::BufferUsages::UNIFORM
                        | wgpu::BufferUsages::STORAGE
                        | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                })
            }),
            spawn_slots: heap_alloc
                .then(|| storage("spawn slots", capacity * 4, wgpu::BufferUsages::empty())),
            counters: storage("counters", COUNTERS, copy_src),
            dead_list: (dead_capacity > 0)
                .then(|| storage("dead list", dead_capacity as u64 * 4, copy_src)),
            free_list: (!heap_alloc).then(|| storage("free list", 16 + capacity * 4, copy_src)),
            indirect: (!heap_alloc).then(|| storage("indirect", 16, wgpu::BufferUsages::INDIRECT)),
            readback: (0..READBACK_RING)
                .map(|i| {
                    device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some(&format!("readback {i}")),
                        size: readback_size,
                        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    })
                })
                .collect(),
            readback_size,
            dead_capacity,
            particles: None,
            sort: None,
            sort_view: (desc.sort != crate::codegen::desc::SortDesc::None)
                .then(|| uniform("sort view", 32)),
            depth: None,
            trail: desc.trail.map(|t| {
                storage(
                    "trail",
                    t.bytes(desc.capacity),
                    wgpu::BufferUsages::COPY_SRC,
                )
            }),
            events: None,
            spawn_meshes: None,
            particle_mesh: None,
            // The counts start at zero (buffers are created zeroed); the
            // scan zeroes them again as it reads them.
            grid: desc.grid.map(|g| GridBuffers {
                counts: storage("grid counts", g.cells as u64 * 4, copy_src),
                starts: storage("grid starts", (g.cells as u64 + 1) * 4, copy_src),
                blocks: storage("grid blocks", g.blocks as u64 * 4, copy_src),
                ranks: storage("grid ranks", capacity * 4, copy_src),
                order: storage("grid order", capacity * 4, copy_src),
                positions: storage("grid positions", capacity * 16, copy_src),
                sums: storage("neighbour sums", capacity * g.sums as u64 * 16, copy_src),
            }),
        };
        if let Some(fl) = &buf.free_list {
            // Every slot free, lowest on top of the stack.
            let mut init: Vec<u32> = vec![desc.capacity, 0, 0, 0];
            init.extend((0..desc.capacity).rev());
            gpu.queue().write_buffer(fl, 0, bytemuck::cast_slice(&init));
        }
        buf
    }

    /// The buffer that plays `r` when `current` is the state being read.
    /// Resources the registry declares but this runtime does not create
    /// (the renderer's camera, textures, the sort network's own table and
    /// count) are an error naming the pass
    /// ([`RuntimeError::MissingResource`]). A lookup.
    pub fn buffer(
        &self,
        r: Resource,
        current: State,
        pass: &str,
    ) -> Result<&wgpu::Buffer, RuntimeError> {
        self.find(r, current)
            .ok_or_else(|| RuntimeError::MissingResource {
                pass: pass.to_string(),
                resource: format!("{r:?}"),
            })
    }

    /// The buffer that plays `r` when `current` is the state being read,
    /// if this runtime creates it. A lookup.
    pub fn find(&self, r: Resource, current: State) -> Option<&wgpu::Buffer> {
        match r {
            Resource::Globals => Some(&self.globals),
            Resource::Params => self.params.as_ref(),
            Resource::StateCurrent => Some(&self.state[current.index()]),
            Resource::StateNext => Some(&self.state[current.other().index()]),
            Resource::Counters => Some(&self.counters),
            Resource::DeadList => self.dead_list.as_ref(),
            Resource::SpawnSlots => self.spawn_slots.as_ref(),
            Resource::FreeList => self.free_list.as_ref(),
            Resource::Indirect => self.indirect.as_ref(),
            Resource::SortKeys => self.sort.as_ref().map(|s| s.keys()),
            Resource::SortOrder => self.sort.as_ref().map(|s| s.order()),
            Resource::SortView => self.sort_view.as_ref(),
            Resource::DepthMapInfo => self.depth.as_ref().map(|d| &d.info),
            Resource::Trail => self.trail.as_ref(),
            Resource::Events => self.events.as_ref().map(|e| &e.buffer),
            Resource::SpawnMeshes => self.spawn_meshes.as_ref(),
            Resource::ParticleMesh => self.particle_mesh.as_ref(),
            Resource::GridCounts => self.grid.as_ref().map(|g| &g.counts),
            Resource::GridStarts => self.grid.as_ref().map(|g| &g.starts),
            Resource::GridBlocks => self.grid.as_ref().map(|g| &g.blocks),
            Resource::GridRanks => self.grid.as_ref().map(|g| &g.ranks),
            Resource::GridOrder => self.grid.as_ref().map(|g| &g.order),
            Resource::GridPositions => self.grid.as_ref().map(|g| &g.positions),
            Resource::NeighborSums => self.grid.as_ref().map(|g| &g.sums),
            Resource::EventArgs => self.events.as_ref().map(|e| &e.args),
            // The network's own uniform table and count, bound by the sort.
            Resource::SortPass | Resource::SortInOrder => None,
            Resource::Camera
            | Resource::DepthMap(_)
            | Resource::NormalTable
            | Resource::DepthSampler
            | Resource::SpriteTexture
            | Resource::SpriteSampler
            | Resource::SoftDepth
            | Resource::SplatAccum
            | Resource::SplatTarget
            | Resource::SceneDepth
            | Resource::LargeList
            | Resource::LargeListRead
            | Resource::LargeDraw
            | Resource::TileGrid
            | Resource::TileRecords
            | Resource::TileHist
            | Resource::TileLists
            | Resource::TilePairs
            | Resource::TileState
            | Resource::TileDraw
            | Resource::TileOut
            | Resource::Bake
            | Resource::LookupPoints
            | Resource::LookupOut
            | Resource::SolidUniform
            | Resource::SolidPlacements
            | Resource::PostSource
            | Resource::PostSampler
            | Resource::PostUniform
            | Resource::PostGlow
            | Resource::BlitPicture => None,
        }
    }

    /// What plays `r` in a bind group: a texture view for depth maps and
    /// the normal-index texture, else [`Self::find`]'s buffer; `None` for
    /// a role this runtime does not create. A lookup.
    pub fn binding(&self, r: Resource, current: State) -> Option<wgpu::BindingResource<'_>> {
        match r {
            Resource::DepthMap(n) => self
                .depth
                .as_ref()
                .and_then(|d| d.views.get(n as usize))
                .map(wgpu::BindingResource::TextureView),
            Resource::NormalTable => self
                .depth
                .as_ref()
                .and_then(|d| d.normal_table.as_ref())
                .map(|t| wgpu::BindingResource::TextureView(&t.view)),
            _ => self.find(r, current).map(|b| b.as_entire_binding()),
        }
    }
}
