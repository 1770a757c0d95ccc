// The neighbour grid's cells (needs the constants GRID_MIN, GRID_RADIUS,
// GRID_DIMS and GRID_CELLS the pass writes before it; the CPU twin is
// `ir::Neighbors::cell_of`).

// The cell a position lies in: floor((p - min) / radius).
fn grid_cell(p: vec3<f32>) -> vec3<i32> {
    return vec3<i32>(floor((p - GRID_MIN) / GRID_RADIUS));
}

// The table index of a cell: dense inside the bounds, hashed outside
// them into the same table (a bucket may then hold several cells'
// particles: whoever reads one checks each particle's own cell).
fn grid_bucket(c: vec3<i32>) -> u32 {
    let u = vec3<u32>(c);
    if (all(c >= vec3<i32>(0)) && all(u < GRID_DIMS)) {
        return u.x + GRID_DIMS.x * (u.y + GRID_DIMS.y * u.z);
    }
    let h = (u.x * 73856093u) ^ (u.y * 19349663u) ^ (u.z * 83492791u);
    return h % GRID_CELLS;
}
