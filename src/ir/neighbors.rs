//! Particles that see each other: a system's neighbour grid and the sums
//! its update reads ([`Neighbors`]), and the grid's geometry, shared by
//! codegen (the cell of a position, written into every grid pass) and the
//! runtime (the buffers it sizes).

use super::{Expr, Handle, Ty};

/// Cells a grid may have per particle slot: its memory is linear in the
/// capacity (two u32 per cell), and a radius that would need more cells
/// over the bounds is an error at `radius`.
pub const CELLS_PER_SLOT: u32 = 4;
/// The fewest cells any grid may have, so a small system's grid is not
/// limited below a useful size by its capacity.
pub const MIN_CELL_LIMIT: u32 = 1 << 16;
/// Cells one workgroup of the grid's scan sums (256 invocations, 4 cells
/// each).
pub const SCAN_BLOCK: u32 = 1024;

/// The most cells a system of `capacity` slots may give its grid.
pub fn cell_limit(capacity: u32) -> u64 {
    (capacity as u64 * CELLS_PER_SLOT as u64).max(MIN_CELL_LIMIT as u64)
}

/// `Neighbors(..)`: per particle, sums over the other particles closer
/// than `radius`, found through a grid of cells `radius` wide over
/// `bounds` (cells outside it hashed into the same table).
#[derive(Clone, Debug, PartialEq)]
pub struct Neighbors {
    /// The node's name (what `NAME.sum` reads in expressions).
    pub name: String,
    /// The node's name in the file (what a failure in its loop names).
    pub span: crate::diag::Span,
    /// The interaction radius, > 0; the cells' size.
    pub radius: f32,
    /// The grid's extent: its minimum corner.
    pub min: [f32; 3],
    /// Cells across, up and deep over the bounds (each at least 1).
    pub dims: [u32; 3],
    /// The sums, in file order (`sums`, then `then`); a sum's index is
    /// its place in the per-slot block of `neighbor_sums`.
    pub sums: Vec<NeighborSum>,
    /// Where each pass's sums end in `sums`: one pass per entry, in order
    /// (`[k]` for `sums` alone, `[k, n]` with `then`); a pass reads only
    /// the sums of the passes before it.
    pub passes: Vec<usize>,
}

impl Neighbors {
    /// The sums of pass `i`, as a range of `sums`.
    pub fn pass(&self, i: usize) -> std::ops::Range<usize> {
        let start = if i == 0 { 0 } else { self.passes[i - 1] };
        start..self.passes[i]
    }

    /// Cells of the table: the bounds' cells (hashed cells share them).
    pub fn cells(&self) -> u32 {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Workgroups of the scan: `SCAN_BLOCK` cells each.
    pub fn blocks(&self) -> u32 {
        self.cells().div_ceil(SCAN_BLOCK)
    }

    /// Bytes of the grid and the sums for `capacity` slots: per cell a
    /// count and a start (and one start past the end), per block its sum,
    /// per slot its rank, its place in cell order, its position there (a
    /// vec4) and a vec4 per sum.
    pub fn bytes(&self, capacity: u32) -> u64 {
        let cells = self.cells() as u64;
        let slots = capacity as u64;
        4 * (2 * cells + 1)
            + 4 * self.blocks() as u64
            + 24 * slots
            + 16 * slots * self.sums.len() as u64
    }

    /// The cell of a position, as every grid pass computes it: `floor((p -
    /// min) / radius)`, then its index in the table (dense inside the
    /// bounds, hashed outside them). The CPU twin of the WGSL the passes
    /// are written with, for tests.
    pub fn cell_of(&self, p: [f32; 3]) -> ([i32; 3], u32) {
        let c = [0, 1, 2].map(|i| ((p[i] - self.min[i]) / self.radius).floor() as i32);
        (c, self.bucket(c))
    }

    /// The table index of cell `c`.
    pub fn bucket(&self, c: [i32; 3]) -> u32 {
        let [x, y, z] = self.dims;
        let inside = (0..3).all(|i| c[i] >= 0 && (c[i] as u32) < self.dims[i]);
        if inside {
            c[0] as u32 + x * (c[1] as u32 + y * c[2] as u32)
        } else {
            hash_cell(c) % (x * y * z)
        }
    }
}

/// The hash of a cell outside the bounds (Teschner et al. 2003's primes).
pub fn hash_cell(c: [i32; 3]) -> u32 {
    (c[0] as u32).wrapping_mul(73_856_093)
        ^ (c[1] as u32).wrapping_mul(19_349_663)
        ^ (c[2] as u32).wrapping_mul(83_492_791)
}

/// One sum of a [`Neighbors`] node.
#[derive(Clone, Debug, PartialEq)]
pub struct NeighborSum {
    /// Its name (`crowd.NAME`).
    pub name: String,
    /// Its type: f32 or a vector.
    pub ty: Ty,
    /// The term added for each neighbour (reads `other.*`, `offset`,
    /// `distance`).
    pub expr: Handle<Expr>,
}

/// The SPH kernels the sums may call, the CPU twins of the WGSL helpers
/// (Müller, Charypar and Gross 2003), with `h` the radius.
pub mod kernels {
    use std::f32::consts::PI;

    /// `h` to the `n`: multiplied out, because `powi`'s rounding is not
    /// specified (folded at compile time, it may differ from run time, and
    /// a `Fluid`'s constants must be the same wherever they are computed).
    fn pow(h: f32, n: u32) -> f32 {
        (0..n).fold(1.0, |p, _| p * h)
    }

    /// `poly6(d, h)`: 315 / (64 π h⁹) (h² - d²)³ within h, else 0.
    pub fn poly6(d: f32, h: f32) -> f32 {
        if d >= h {
            return 0.0;
        }
        let k = h * h - d * d;
        315.0 / (64.0 * PI * pow(h, 9)) * k * k * k
    }

    /// `spiky_grad(offset, h)`: the gradient with respect to this
    /// particle's position of the spiky kernel 15 / (π h⁶) (h - d)³ of
    /// the other at `offset`: 45 / (π h⁶) (h - d)² offset / d (zero at d =
    /// 0 and beyond h).
    pub fn spiky_grad(offset: [f32; 3], h: f32) -> [f32; 3] {
        let d = (offset[0] * offset[0] + offset[1] * offset[1] + offset[2] * offset[2]).sqrt();
        if d >= h || d <= 0.0 {
            return [0.0; 3];
        }
        let k = 45.0 / (PI * pow(h, 6)) * (h - d) * (h - d) / d;
        offset.map(|o| o * k)
    }

    /// `visc_lap(d, h)`: the viscosity kernel's Laplacian, 45 / (π h⁶)
    /// (h - d) within h, else 0.
    pub fn visc_lap(d: f32, h: f32) -> f32 {
        if d >= h {
            return 0.0;
        }
        45.0 / (PI * pow(h, 6)) * (h - d)
    }

    /// The mass that gives particles `h / 2` apart on a cubic lattice the
    /// density `rest` under `poly6` (each counting itself): `rest` over the
    /// lattice's kernel sum. A `Fluid`'s particles have this mass.
    pub fn lattice_mass(rest: f32, h: f32) -> f32 {
        let s = f64::from(h) / 2.0;
        let mut sum = 0.0f64;
        for i in -2i32..=2 {
            for j in -2i32..=2 {
                for k in -2i32..=2 {
                    let d = s * f64::from(i * i + j * j + k * k).sqrt();
                    sum += f64::from(poly6(d as f32, h));
                }
            }
        }
        (f64::from(rest) / sum) as f32
    }
}
