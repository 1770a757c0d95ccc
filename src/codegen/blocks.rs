//! The hand-written WGSL building blocks under `shaders/`, compiled into
//! the binary. A generated module includes only the blocks it uses.

/// One `shaders/*.wgsl` file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Block {
    /// `random.wgsl`: the PCG hash and per-particle streams (bit for bit
    /// the CPU's in `ir::eval`).
    Random,
    /// `noise.wgsl`: value and curl noise (needs `Random`).
    Noise,
    /// `shapes.wgsl`: signed distances and normals of analytic colliders.
    Shapes,
    /// `spawn.wgsl`: emitter shapes (where a newborn starts, and its
    /// direction).
    Spawn,
    /// `spawn_mesh.wgsl`: births on and in triangle meshes (needs `Spawn`
    /// and `Random`, and the `spawn_meshes` binding).
    SpawnMesh,
    /// `math.wgsl`: helpers of the expression language WGSL lacks.
    Math,
    /// `heap_birth.wgsl`: births take the slots the CPU heap uploaded.
    HeapBirth,
    /// `heap_death.wgsl`: deaths appended to the dead list for the CPU.
    HeapDeath,
    /// `free_list_birth.wgsl`: births pop slots off the GPU free list.
    FreeListBirth,
    /// `free_list_death.wgsl`: deaths push their slots back on it.
    FreeListDeath,
    /// `octahedral.wgsl`: octahedral normal codes (the twin of
    /// `depthmap::octahedral`).
    Octahedral,
    /// `depthmap_lookup.wgsl`: depth-map lookup for mesh colliders (needs
    /// `Octahedral`).
    DepthMapLookup,
    /// `depthmap_normal_table.wgsl`: normals read from the normal-index
    /// texture (`normals: Table`; needs `DepthMapLookup`).
    DepthMapNormalTable,
    /// `kernels.wgsl`: the SPH kernels (`poly6`, `spiky_grad`,
    /// `visc_lap`; the twins of `ir::kernels`).
    Kernels,
    /// `grid.wgsl`: the neighbour grid's cell of a position and its table
    /// index (the twin of `ir::Neighbors::cell_of`).
    Grid,
}

impl Block {
    /// Every block, in declaration order.
    pub const ALL: [Block; 15] = [
        Block::Random,
        Block::Noise,
        Block::Shapes,
        Block::Spawn,
        Block::SpawnMesh,
        Block::Math,
        Block::HeapBirth,
        Block::HeapDeath,
        Block::FreeListBirth,
        Block::FreeListDeath,
        Block::Octahedral,
        Block::DepthMapLookup,
        Block::DepthMapNormalTable,
        Block::Kernels,
        Block::Grid,
    ];

    /// The file's name under `shaders/` (what the generated module's
    /// `// ---- shaders/<file> ----` marker names).
    pub fn file(self) -> &'static str {
        match self {
            Block::Random => "random.wgsl",
            Block::Noise => "noise.wgsl",
            Block::Shapes => "shapes.wgsl",
            Block::Spawn => "spawn.wgsl",
            Block::SpawnMesh => "spawn_mesh.wgsl",
            Block::Math => "math.wgsl",
            Block::HeapBirth => "heap_birth.wgsl",
            Block::HeapDeath => "heap_death.wgsl",
            Block::FreeListBirth => "free_list_birth.wgsl",
            Block::FreeListDeath => "free_list_death.wgsl",
            Block::Octahedral => "octahedral.wgsl",
            Block::DepthMapLookup => "depthmap_lookup.wgsl",
            Block::DepthMapNormalTable => "depthmap_normal_table.wgsl",
            Block::Kernels => "kernels.wgsl",
            Block::Grid => "grid.wgsl",
        }
    }

    /// The file's text, compiled into the binary (no file is read at run
    /// time).
    pub fn source(self) -> &'static str {
        match self {
            Block::Random => include_str!("../../shaders/random.wgsl"),
            Block::Noise => include_str!("../../shaders/noise.wgsl"),
            Block::Shapes => include_str!("../../shaders/shapes.wgsl"),
            Block::Spawn => include_str!("../../shaders/spawn.wgsl"),
            Block::SpawnMesh => include_str!("../../shaders/spawn_mesh.wgsl"),
            Block::Math => include_str!("../../shaders/math.wgsl"),
            Block::HeapBirth => include_str!("../../shaders/heap_birth.wgsl"),
            Block::HeapDeath => include_str!("../../shaders/heap_death.wgsl"),
            Block::FreeListBirth => include_str!("../../shaders/free_list_birth.wgsl"),
            Block::FreeListDeath => include_str!("../../shaders/free_list_death.wgsl"),
            Block::Octahedral => include_str!("../../shaders/octahedral.wgsl"),
            Block::DepthMapLookup => include_str!("../../shaders/depthmap_lookup.wgsl"),
            Block::DepthMapNormalTable => crate::depthmap::normals::TABLE_WGSL,
            Block::Kernels => include_str!("../../shaders/kernels.wgsl"),
            Block::Grid => include_str!("../../shaders/grid.wgsl"),
        }
    }

    /// Blocks this one calls into.
    pub fn requires(self) -> &'static [Block] {
        match self {
            Block::Noise => &[Block::Random],
            Block::SpawnMesh => &[Block::Spawn, Block::Random],
            Block::DepthMapLookup => &[Block::Octahedral],
            Block::DepthMapNormalTable => &[Block::DepthMapLookup],
            _ => &[],
        }
    }
}
