//! The one table of resources a generated module may bind.
//!
//! Every binding any pass declares is an [`Entry`] here: its role
//! ([`Resource`]), the WGSL variable name, the declaration text the writer
//! emits, and its group and binding numbers. The writer declares bindings
//! from this table ([`declaration`]), validation maps naga's globals back to
//! roles through it ([`by_name`]) and reads each binding's kind from naga's
//! module; the runtime creates its layouts from those kinds. A WGSL global
//! that is not in the table is an internal error, never dropped.
//!
//! Group 0 holds what a pass reads and writes per effect; group 1 holds
//! per-view resources (the renderer's camera).
//!
//! To add a resource: a [`Resource`] variant, its row in [`entry`], and
//! (when the runtime must create it) its creation in `runtime::resources`.

use serde::Serialize;

/// Depth maps a module may bind (`depth_map_0` ..).
pub const MAX_DEPTH_MAPS: u32 = crate::depthmap::MAX_MAPS;

/// The runtime's resources, by role.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Resource {
    /// Per-step uniforms (time, dt, range, emitters, colliders).
    Globals,
    /// The effect's parameters.
    Params,
    /// The particle buffer a step reads (ping-pong "A"). Declared as `src`;
    /// a pass that runs the other way round (the split layout's position
    /// pass) binds `src` to [`Resource::StateNext`] instead.
    StateCurrent,
    /// The particle buffer a step writes (ping-pong "B"), declared as `dst`.
    StateNext,
    /// Per-step atomic counts read back by the CPU.
    Counters,
    /// Slots the GPU killed this step (CPU heap).
    DeadList,
    /// Slots the CPU heap gave this step's births.
    SpawnSlots,
    /// The GPU free list: a stack of free slots.
    FreeList,
    /// Indirect dispatch arguments written by `prepare`.
    Indirect,
    /// The renderer's camera (per view, group 1).
    Camera,
    /// Sort keys (order-preserving u32 of the sort key), one per slot.
    SortKeys,
    /// Slots in draw order, what the sort network permutes.
    SortOrder,
    /// A collider's baked depth map, numbered within the effect.
    DepthMap(u32),
    /// The sampler depth maps are read with.
    DepthSampler,
    /// Each depth map's transform and numbers (`DmMap`), indexed like
    /// [`Resource::DepthMap`].
    DepthMapInfo,
    /// The paper's normal-index texture: 256 x 256, texel (code & 255,
    /// code >> 8) the unit normal of an 8+8-bit octahedral code, read with
    /// `textureLoad` by mesh colliders with `normals: Table`
    /// (`crate::depthmap::normals`).
    NormalTable,
    /// The mesh emitters' triangles ([`crate::ir::System::spawn_meshes`]),
    /// read by the birth pass.
    SpawnMeshes,
    /// The corners of the mesh each particle draws
    /// ([`crate::ir::MeshParticles::vertices`]), read by `render: Meshes`.
    ParticleMesh,
    /// The scene's depth behind soft sprites drawn as quads (a copy of the
    /// depth attachment, per view).
    SoftDepth,
    /// The sprite's texture.
    SpriteTexture,
    /// The sampler of the sprite's texture.
    SpriteSampler,
    /// The compute splat renderer's accumulation buffer: per pixel of the
    /// target, premultiplied red, green, blue in fixed point.
    SplatAccum,
    /// One pass of the sort network (`SortPass`), bound at a dynamic offset.
    SortPass,
    /// The sort's count of adjacent positions in order (sortedness).
    SortInOrder,
    /// The key pass's camera eye and network size (`SortView`).
    SortView,
    /// The splat's target: size in pixels, fixed-point scale, the largest
    /// projected radius splatted (per view, group 1).
    SplatTarget,
    /// The scene's depth (the colliders drawn as solids), copied from the
    /// depth attachment into a buffer of `f32` rows, read by the splat to
    /// depth-test sprites (per view, group 1).
    SceneDepth,
    /// Slots of the sprites too large to splat, appended by the splat
    /// (per view, group 1).
    LargeList,
    /// The same list, read by the large quads' vertex shader.
    LargeListRead,
    /// The large quads' indirect draw arguments; the splat counts the
    /// instances (per view, group 1).
    LargeDraw,
    /// The tile compositor's grid (`TileGrid`, per view, group 1).
    TileGrid,
    /// The tile compositor's projected sprites, two `vec4<u32>` per draw
    /// position: in the first half the shape, centre and radius in pixels
    /// (f32 bits; a negative radius: nothing to composite), in the second,
    /// `tile_grid.positions` on, the paint, colour packed and depth key
    /// (`wgsl::TILE_PAINT_PACK_WGSL`; per view).
    TileRecords,
    /// Per tile, per run of draw positions: how many of the run's sprites
    /// the tile lists, then the run's first index within the tile's list
    /// (per view).
    TileHist,
    /// Per tile: the first index of its list in `TilePairs` and its length
    /// (per view).
    TileLists,
    /// The tiles' lists of draw positions, each tile's in draw order (per
    /// view).
    TilePairs,
    /// The draw's counts (`TileState`, per view).
    TileState,
    /// The quads' indirect draw arguments when the frame falls back to
    /// them (per view).
    TileDraw,
    /// The composited tiles: premultiplied colour and coverage per pixel,
    /// read by the resolve (per view).
    TileOut,
    /// The bake's uniform (`Bake`): one layer's transforms (the depth-map
    /// bake, `codegen::bake`).
    Bake,
    /// The lookup kernel's points (`codegen::bake`, tests and benchmarks).
    LookupPoints,
    /// The lookup kernel's output: (f, normal) per point.
    LookupOut,
    /// The trails' ring: `length` past positions per slot (slot-major,
    /// xyz and 1), filled at birth and written every `every` steps by the
    /// update pass, read by the trail shader.
    Trail,
    /// The sub-emitters' events (`struct Events`): per sub-emitter its
    /// head (the births' indirect dispatch, the append counter), then the
    /// records the update pass appends and the event births read.
    Events,
    /// The event births' indirect dispatches (`array<DispatchArgs>`, one
    /// per sub-emitter), written by `event_prepare`; apart from `Events`
    /// because a dispatch cannot read its arguments from a buffer it binds
    /// for writing.
    EventArgs,
    /// The colliders' shading (`Solid`: colour and light; `shaders/solids.wgsl`).
    SolidUniform,
    /// Where each collider is drawn: the identity, then each movable
    /// collider's placement (`array<mat4x4<f32>>`).
    SolidPlacements,
    /// The picture a post-processing pass reads (`shaders/post.wgsl`).
    PostSource,
    /// The post-processing passes' linear, clamped sampler.
    PostSampler,
    /// One post-processing pass's `Post` uniform.
    PostUniform,
    /// The blurred light the tone map with bloom adds back.
    PostGlow,
    /// The picture the window's blit copies onto its surface
    /// (`shaders/blit.wgsl`).
    BlitPicture,
    /// The neighbour grid's particles per cell, counted by `grid_count`
    /// and zeroed again by `grid_scan` once read.
    GridCounts,
    /// Each cell's first place in `GridOrder` (one past the last cell:
    /// the particles in the grid), written by the scan.
    GridStarts,
    /// The scan's per-block totals, then their exclusive sums.
    GridBlocks,
    /// Each slot's place within its cell, from `grid_count`'s atomic add.
    GridRanks,
    /// The slots in cell order, written by `grid_scatter`.
    GridOrder,
    /// The positions in cell order (`GridOrder`'s particles'), written by
    /// `grid_sort`: the neighbour loop reads its candidates' positions in
    /// a row, not scattered over the state.
    GridPositions,
    /// Each slot's neighbour sums, one vec4 per sum, written by the
    /// `neighbors` pass and read by the update.
    NeighborSums,
}

/// One row of the table.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Entry {
    /// The role this row binds.
    pub resource: Resource,
    /// The variable's name in WGSL.
    pub name: String,
    /// The declaration after `@group(g) @binding(b)`.
    pub decl: String,
    /// The bind group (0 per effect, 1 per view).
    pub group: u32,
    /// The binding number, unique within its group.
    pub binding: u32,
    /// For float textures and samplers: whether the runtime's texture is
    /// filterable and the sampler filters (naga cannot tell; a 32-bit float
    /// texture is not filterable).
    pub filterable: bool,
}

/// The row of a resource.
pub fn entry(r: Resource) -> Entry {
    let row = |name: &str, decl: &str, group: u32, binding: u32| Entry {
        resource: r,
        name: name.to_string(),
        decl: decl.to_string(),
        group,
        binding,
        filterable: true,
    };
    match r {
        Resource::Globals => row("globals", "var<uniform> globals: Globals;", 0, 0),
        Resource::Params => row("params", "var<uniform> params: Params;", 0, 1),
        Resource::StateCurrent => row("src", "var<storage, read> src: array<Particle>;", 0, 2),
        Resource::StateNext => row(
            "dst",
            "var<storage, read_write> dst: array<Particle>;",
            0,
            3,
        ),
        Resource::Counters => row(
            "counters",
            "var<storage, read_write> counters: Counters;",
            0,
            4,
        ),
        Resource::DeadList => row(
            "dead_list",
            "var<storage, read_write> dead_list: array<u32>;",
            0,
            5,
        ),
        Resource::SpawnSlots => row(
            "spawn_slots",
            "var<storage, read> spawn_slots: array<u32>;",
            0,
            6,
        ),
        Resource::FreeList => row(
            "free_list",
            "var<storage, read_write> free_list: FreeList;",
            0,
            7,
        ),
        Resource::Indirect => row(
            "indirect",
            "var<storage, read_write> indirect: DispatchArgs;",
            0,
            8,
        ),
        Resource::SortKeys => row(
            "sort_keys",
            "var<storage, read_write> sort_keys: array<u32>;",
            0,
            9,
        ),
        Resource::SortOrder => row(
            "sort_order",
            "var<storage, read_write> sort_order: array<u32>;",
            0,
            10,
        ),
        Resource::Trail => row(
            "trail",
            "var<storage, read_write> trail: array<vec4<f32>>;",
            0,
            13,
        ),
        Resource::SplatAccum => row(
            "splat_accum",
            "var<storage, read_write> splat_accum: array<atomic<u32>>;",
            0,
            11,
        ),
        Resource::SpriteTexture => row(
            "sprite_texture",
            "var sprite_texture: texture_2d<f32>;",
            1,
            6,
        ),
        // The renderer's own group, beside the camera (`texture:` sprites).
        Resource::SpriteSampler => row("sprite_sampler", "var sprite_sampler: sampler;", 1, 7),
        Resource::DepthSampler => Entry {
            filterable: false,
            ..row("depth_sampler", "var depth_sampler: sampler;", 0, 14)
        },
        Resource::DepthMapInfo => row(
            "depth_maps",
            &format!("var<uniform> depth_maps: array<DmMap, {MAX_DEPTH_MAPS}>;"),
            0,
            15,
        ),
        // Rgba32Float, read with textureLoad: not filterable.
        Resource::NormalTable => Entry {
            filterable: false,
            ..row(
                "dm_normal_table",
                "var dm_normal_table: texture_2d<f32>;",
                0,
                12,
            )
        },
        Resource::DepthMap(n) => {
            let name = format!("depth_map_{n}");
            Entry {
                // `Float` maps; `Fixed8` and `Fixed16` are declared with
                // `u32` texels (see [`depth_map_declaration`]).
                decl: format!("var {name}: texture_2d_array<f32>;"),
                name,
                resource: r,
                group: 0,
                binding: 16 + n,
                // Read with textureLoad; 32-bit float maps are not filterable.
                filterable: false,
            }
        }
        Resource::Camera => row("camera", "var<uniform> camera: Camera;", 1, 0),
        // After the depth maps (16 + MAX_DEPTH_MAPS).
        Resource::SortPass => row("sort_pass", "var<uniform> sort_pass: SortPass;", 0, 28),
        Resource::SortInOrder => row(
            "sort_in_order",
            "var<storage, read_write> sort_in_order: array<atomic<u32>>;",
            0,
            29,
        ),
        Resource::SortView => row("sort_view", "var<uniform> sort_view: SortView;", 0, 30),
        Resource::SplatTarget => row(
            "splat_target",
            "var<uniform> splat_target: SplatTarget;",
            1,
            1,
        ),
        Resource::SceneDepth => row(
            "scene_depth",
            "var<storage, read> scene_depth: array<f32>;",
            1,
            2,
        ),
        Resource::LargeList => row(
            "large_list",
            "var<storage, read_write> large_list: array<u32>;",
            1,
            3,
        ),
        Resource::LargeDraw => row(
            "large_draw",
            "var<storage, read_write> large_draw: DrawArgs;",
            1,
            4,
        ),
        Resource::LargeListRead => row(
            "large_list_read",
            "var<storage, read> large_list_read: array<u32>;",
            1,
            5,
        ),
        Resource::TileGrid => row("tile_grid", "var<uniform> tile_grid: TileGrid;", 1, 8),
        Resource::TileRecords => row(
            "tile_records",
            "var<storage, read_write> tile_records: array<vec4<u32>>;",
            1,
            9,
        ),
        Resource::TileHist => row(
            "tile_hist",
            "var<storage, read_write> tile_hist: array<u32>;",
            1,
            10,
        ),
        Resource::TileLists => row(
            "tile_lists",
            "var<storage, read_write> tile_lists: array<vec2<u32>>;",
            1,
            11,
        ),
        Resource::TilePairs => row(
            "tile_pairs",
            "var<storage, read_write> tile_pairs: array<u32>;",
            1,
            12,
        ),
        Resource::TileState => row(
            "tile_state",
            "var<storage, read_write> tile_state: TileState;",
            1,
            13,
        ),
        Resource::TileDraw => row(
            "tile_draw",
            "var<storage, read_write> tile_draw: DrawArgs;",
            1,
            14,
        ),
        Resource::TileOut => row(
            "tile_out",
            "var<storage, read_write> tile_out: array<vec4<f32>>;",
            1,
            15,
        ),
        // The bake and lookup modules bind these beside no step resource;
        // numbered after the sort's so every row has a binding of its own.
        Resource::Bake => row("bake", "var<uniform> bake: Bake;", 0, 31),
        Resource::Events => row("events", "var<storage, read_write> events: Events;", 0, 34),
        Resource::EventArgs => row(
            "event_args",
            "var<storage, read_write> event_args: array<DispatchArgs>;",
            0,
            35,
        ),
        Resource::LookupPoints => row(
            "lookup_points",
            "var<storage, read> lookup_points: array<vec4<f32>>;",
            0,
            32,
        ),
        Resource::LookupOut => row(
            "lookup_out",
            "var<storage, read_write> lookup_out: array<vec4<f32>>;",
            0,
            33,
        ),
        // The hand-written modules' rows (`codegen::hand`), after the
        // passes' own; the camera is the solids' group 1, as every pass's.
        Resource::SolidUniform => row("solid", "var<uniform> solid: Solid;", 0, 36),
        Resource::SolidPlacements => row(
            "placements",
            "var<storage, read> placements: array<mat4x4<f32>>;",
            0,
            37,
        ),
        Resource::PostSource => row("source", "var source: texture_2d<f32>;", 0, 38),
        Resource::PostSampler => row("linear_clamp", "var linear_clamp: sampler;", 0, 39),
        Resource::PostUniform => row("post", "var<uniform> post: Post;", 0, 40),
        Resource::PostGlow => row("glow", "var glow: texture_2d<f32>;", 0, 41),
        Resource::BlitPicture => row("picture", "var picture: texture_2d<f32>;", 0, 42),
        Resource::SpawnMeshes => row(
            "spawn_meshes",
            "var<storage, read> spawn_meshes: array<vec4<f32>>;",
            0,
            43,
        ),
        Resource::SoftDepth => row("soft_depth", "var soft_depth: texture_depth_2d;", 1, 17),
        Resource::ParticleMesh => row(
            "particle_mesh",
            "var<storage, read> particle_mesh: array<vec4<f32>>;",
            0,
            44,
        ),
        Resource::GridCounts => row(
            "grid_counts",
            "var<storage, read_write> grid_counts: array<atomic<u32>>;",
            0,
            45,
        ),
        Resource::GridStarts => row(
            "grid_starts",
            "var<storage, read_write> grid_starts: array<u32>;",
            0,
            46,
        ),
        Resource::GridBlocks => row(
            "grid_blocks",
            "var<storage, read_write> grid_blocks: array<u32>;",
            0,
            47,
        ),
        Resource::GridRanks => row(
            "grid_ranks",
            "var<storage, read_write> grid_ranks: array<u32>;",
            0,
            48,
        ),
        Resource::GridOrder => row(
            "grid_order",
            "var<storage, read_write> grid_order: array<u32>;",
            0,
            49,
        ),
        Resource::GridPositions => row(
            "grid_positions",
            "var<storage, read_write> grid_positions: array<vec4<f32>>;",
            0,
            51,
        ),
        Resource::NeighborSums => row(
            "neighbor_sums",
            "var<storage, read_write> neighbor_sums: array<vec4<f32>>;",
            0,
            50,
        ),
    }
}

/// Every row, in (group, binding) order.
pub fn all() -> Vec<Entry> {
    let mut v: Vec<Entry> = [
        Resource::Globals,
        Resource::Params,
        Resource::StateCurrent,
        Resource::StateNext,
        Resource::Counters,
        Resource::DeadList,
        Resource::SpawnSlots,
        Resource::FreeList,
        Resource::Indirect,
        Resource::Camera,
        Resource::SortKeys,
        Resource::SortOrder,
        Resource::DepthSampler,
        Resource::DepthMapInfo,
        Resource::NormalTable,
        Resource::SpawnMeshes,
        Resource::ParticleMesh,
        Resource::SoftDepth,
        Resource::SpriteTexture,
        Resource::SpriteSampler,
        Resource::SplatAccum,
        Resource::SortPass,
        Resource::SortInOrder,
        Resource::SortView,
        Resource::SplatTarget,
        Resource::SceneDepth,
        Resource::LargeList,
        Resource::LargeListRead,
        Resource::LargeDraw,
        Resource::TileGrid,
        Resource::TileRecords,
        Resource::TileHist,
        Resource::TileLists,
        Resource::TilePairs,
        Resource::TileState,
        Resource::TileDraw,
        Resource::TileOut,
        Resource::Bake,
        Resource::LookupPoints,
        Resource::LookupOut,
        Resource::Trail,
        Resource::Events,
        Resource::EventArgs,
        Resource::SolidUniform,
        Resource::SolidPlacements,
        Resource::PostSource,
        Resource::PostSampler,
        Resource::PostUniform,
        Resource::PostGlow,
        Resource::BlitPicture,
        Resource::GridCounts,
        Resource::GridStarts,
        Resource::GridBlocks,
        Resource::GridRanks,
        Resource::GridOrder,
        Resource::GridPositions,
        Resource::NeighborSums,
    ]
    .into_iter()
    .chain((0..MAX_DEPTH_MAPS).map(Resource::DepthMap))
    .map(entry)
    .collect();
    v.sort_by_key(|e| (e.group, e.binding));
    v
}

/// The row whose WGSL variable is `name`.
pub fn by_name(name: &str) -> Option<Entry> {
    all().into_iter().find(|e| e.name == name)
}

/// `@group(g) @binding(b) var ...;`, the line the writer emits.
pub fn declaration(r: Resource) -> String {
    let e = entry(r);
    format!("@group({}) @binding({}) {}", e.group, e.binding, e.decl)
}

/// The declaration of a `read_write` storage row with `read` access, for
/// a pass that only reads what other passes write (the sprite shader reading
/// the sort's order). `None` for a row that is not `read_write` storage.
pub fn read_only_declaration(r: Resource) -> Option<String> {
    let d = declaration(r);
    d.contains("var<storage, read_write>")
        .then(|| d.replace("var<storage, read_write>", "var<storage, read>"))
}

/// The parameters declared as read-only storage (the compute splat's; see
/// `codegen::wgsl::passes::splat`): the `Params` row's group, binding and
/// name, so validation maps it to [`Resource::Params`] as usual.
pub fn params_storage_declaration() -> String {
    declaration(Resource::Params).replace("var<uniform>", "var<storage, read>")
}

/// The declaration of depth map `n`, with `u32` texels for the fixed-point
/// formats.
pub fn depth_map_declaration(n: u32, uint_texels: bool) -> String {
    let d = declaration(Resource::DepthMap(n));
    if uint_texels {
        d.replace("texture_2d_array<f32>", "texture_2d_array<u32>")
    } else {
        d
    }
}
