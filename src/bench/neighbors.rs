//! `snowdrift bench --tables neighbors`: the neighbour grid at scale. The
//! `Fluid` step (a density pass, then a pressure and viscosity pass, on
//! one grid, about 30 neighbours a particle) at each size: the grid's
//! build (count, scans, offsets, scatter, the cells' sort) and the two
//! neighbour passes timed apart on the CPU's clock, each pass submitted
//! alone, and the same grid, passes and update on the CPU (rayon), from
//! the same particles, in the same run.

use std::time::Instant;

use super::*;
use crate::ir::{Neighbors, kernels};

/// Particles per cubic unit: with radius [`RADIUS`], about 30 neighbours
/// (and about `RADIUS / 2` apart, as a `Fluid` is born).
const DENSITY: f64 = 7162.0;
/// The interaction radius.
pub const RADIUS: f32 = 0.1;
/// The fluid's rest density, stiffness and viscosity.
const REST: f32 = 1000.0;
const STIFFNESS: f32 = 30.0;
const VISCOSITY: f32 = 0.005;
/// A step short enough that the particles hardly move over the timed
/// steps (their neighbours stay about 30).
const TIME_STEP: f32 = 0.0005;

/// One row: a size and its median milliseconds per step.
#[derive(Clone, Debug, serde::Serialize)]
pub struct NeighborRow {
    /// Particles.
    pub particles: u32,
    /// Neighbours a particle has, on average (from the CPU's sums).
    pub neighbours: f64,
    /// The grid's passes, summed.
    pub grid_ms: Spread,
    /// The two neighbour passes (density, then forces), summed.
    pub sums_ms: Spread,
    /// The whole step (births, grid, sums, update), waited for.
    pub step_ms: Spread,
    /// The same grid, sums and update on the CPU (rayon's threads).
    pub cpu_ms: Spread,
}

/// The fluid step at `n` particles in a cube of side `side`.
fn effect(n: u32, side: f32) -> String {
    let h = side / 2.0;
    format!(
        r#"Effect(
    name: "neighbors_bench",
    capacity: {n},
    seed: 3,
    time_step: {TIME_STEP:?},
    nodes: {{
        "fill": Spawn(
            bursts: [Burst(at: 0.0, count: {n})],
            shape: Box(center: (0.0, 0.0, 0.0), half: ({h:?}, {h:?}, {h:?})),
            init: {{ "velocity": (0.0, 0.0, 0.0), "lifetime": 1000000.0 }},
        ),
        "fluid": Fluid(
            radius: {RADIUS:?},
            bounds: ((-{h:?}, -{h:?}, -{h:?}), ({h:?}, {h:?}, {h:?})),
            rest_density: {REST:?},
            stiffness: {STIFFNESS:?},
            viscosity: {VISCOSITY:?},
        ),
    }},
    update: ["fluid"],
)"#
    )
}

/// One particle on the CPU.
#[derive(Clone, Copy)]
struct P {
    x: [f32; 3],
    v: [f32; 3],
}

/// The CPU's step: the same counting sort into the same cells (counts,
/// exclusive scan, scatter), then the `Fluid`'s two passes (each
/// particle's density, then its pressure and viscosity from both
/// densities) and the update, each in parallel over particles. Returns
/// the particles after it and the mean count of neighbours.
fn cpu_step(grid: &Neighbors, ps: &[P], dt: f32) -> (Vec<P>, f64) {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicU32, Ordering};
    let cells = grid.cells() as usize;
    let counts: Vec<AtomicU32> = (0..cells).map(|_| AtomicU32::new(0)).collect();
    let home: Vec<([i32; 3], u32)> = ps.par_iter().map(|p| grid.cell_of(p.x)).collect();
    let rank: Vec<u32> = home
        .par_iter()
        .map(|(_, b)| counts[*b as usize].fetch_add(1, Ordering::Relaxed))
        .collect();
    let mut starts = vec![0u32; cells + 1];
    for c in 0..cells {
        starts[c + 1] = starts[c] + counts[c].load(Ordering::Relaxed);
    }
    let order: Vec<AtomicU32> = (0..ps.len()).map(|_| AtomicU32::new(0)).collect();
    home.par_iter()
        .zip(&rank)
        .enumerate()
        .for_each(|(i, ((_, b), r))| {
            order[(starts[*b as usize] + r) as usize].store(i as u32, Ordering::Relaxed);
        });
    let order: Vec<u32> = order.into_iter().map(|a| a.into_inner()).collect();
    // As on the GPU: the positions (and here the cells) in cell order, so
    // the candidates are read in a row, and the particles taken in cell
    // order; the state of a particle is read only for a neighbour.
    let sorted: Vec<([f32; 3], [i32; 3])> = order
        .par_iter()
        .map(|&o| (ps[o as usize].x, home[o as usize].0))
        .collect();
    let r2 = RADIUS * RADIUS;
    // Every other particle within the radius of the one at place `t` of
    // the order: its place, offset and distance, through the 27 cells
    // around its own.
    let each = |t: usize, f: &mut dyn FnMut(usize, [f32; 3], f32)| {
        let (x, c0) = sorted[t];
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let cell = [c0[0] + dx, c0[1] + dy, c0[2] + dz];
                    let b = grid.bucket(cell) as usize;
                    let run = starts[b] as usize..starts[b + 1] as usize;
                    for (u, (y, c)) in sorted[run.clone()].iter().enumerate() {
                        let u = run.start + u;
                        let off = [0, 1, 2].map(|k| y[k] - x[k]);
                        let d2 = off[0] * off[0] + off[1] * off[1] + off[2] * off[2];
                        if u == t || d2 >= r2 || *c != cell {
                            continue;
                        }
                        f(u, off, d2.sqrt());
                    }
                }
            }
        }
    };
    let m = kernels::lattice_mass(REST, RADIUS);
    let own = m * kernels::poly6(0.0, RADIUS);
    // Each place's density and neighbours.
    let density: Vec<(f32, u32)> = (0..ps.len())
        .into_par_iter()
        .map(|t| {
            let (mut rho, mut n) = (own, 0u32);
            each(t, &mut |_, _, d| {
                rho += m * kernels::poly6(d, RADIUS);
                n += 1;
            });
            (rho, n)
        })
        .collect();
    let share = |rho: f32| (rho - REST).max(0.0) / (rho * rho);
    let moved: Vec<P> = (0..ps.len())
        .into_par_iter()
        .map(|t| {
            let p = &ps[order[t] as usize];
            let ri = density[t].0;
            let mut acc = [0.0f32; 3];
            each(t, &mut |u, off, d| {
                let rj = density[u].0;
                let q = &ps[order[u] as usize];
                let g = kernels::spiky_grad(off, RADIUS);
                let k = -STIFFNESS * m * (share(ri) + share(rj));
                let l = VISCOSITY * m * kernels::visc_lap(d, RADIUS) / rj;
                for a in 0..3 {
                    acc[a] += g[a] * k + (q.v[a] - p.v[a]) * l;
                }
            });
            let v = [0, 1, 2].map(|a| p.v[a] + acc[a] * dt);
            P {
                x: [0, 1, 2].map(|a| p.x[a] + v[a] * dt),
                v,
            }
        })
        .collect();
    // Back in slot order.
    let mut out = ps.to_vec();
    for (t, p) in moved.into_iter().enumerate() {
        out[order[t] as usize] = p;
    }
    let total: u64 = density.iter().map(|(_, n)| *n as u64).sum();
    (out, total as f64 / ps.len() as f64)
}

/// The table at `2^sizes` particles, `steps` timed steps each.
pub fn table(gpu: &Gpu, sizes: &[u32], steps: u32) -> Result<Vec<NeighborRow>, String> {
    use crate::runtime::timing::PassTimestamps;
    let e = |e: RuntimeError| e.to_string();
    let mut rows = Vec::new();
    for &k in sizes {
        let n = 1u32 << k;
        let side = (n as f64 / DENSITY).cbrt() as f32;
        let text = effect(n, side);
        let file = SourceFile::new("neighbors_bench.ron", text);
        let compiled = crate::compile(&file)
            .map_err(|d| crate::diag::render_all(&d, &file))?
            .compiled;
        let sys = one_system(&compiled, "neighbour table")?;
        let grid = sys
            .ir
            .neighbors
            .clone()
            .ok_or("the neighbour table's effect has no grid")?;
        let dt = compiled.time_step;
        let mut sim = Simulation::new(gpu, &compiled).map_err(e)?;
        for _ in 0..3 {
            sim.step(dt).map_err(e)?;
        }
        let mut t = PassTimestamps::new(gpu, sys.desc.passes.len() as u32 + 4);
        t.wall_clock = true;
        one_running(&mut sim, "neighbour table")?.set_timestamps(Some(t));
        let (mut grid_ms, mut sums_ms, mut step_ms) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..steps {
            let wall = Instant::now();
            let s = super::passes::timed_step(gpu, &mut sim, dt)?;
            step_ms.push(wall.elapsed().as_secs_f64() * 1e3);
            let of = |pred: &dyn Fn(&str) -> bool| -> f64 {
                s.wall
                    .iter()
                    .filter(|(p, _)| pred(p))
                    .map(|(_, ms)| ms)
                    .sum()
            };
            grid_ms.push(of(&|p| p.starts_with("grid_")));
            sums_ms.push(of(&|p| p.starts_with("neighbors")));
        }
        // The CPU from the particles the GPU has now.
        let read = one_running(&mut sim, "neighbour table")?
            .particles()
            .map_err(e)?;
        let ps: Vec<P> = (0..read.len())
            .map(|i| P {
                x: read.position(i),
                v: read.velocity(i),
            })
            .collect();
        let mut cpu_ms = Vec::new();
        let mut neighbours = 0.0;
        let mut state = ps;
        for _ in 0..steps {
            let t = Instant::now();
            let (next, mean) = cpu_step(&grid, &state, dt);
            cpu_ms.push(t.elapsed().as_secs_f64() * 1e3);
            neighbours = mean;
            state = next;
        }
        rows.push(NeighborRow {
            particles: n,
            neighbours,
            grid_ms: Spread::of(grid_ms)?,
            sums_ms: Spread::of(sums_ms)?,
            step_ms: Spread::of(step_ms)?,
            cpu_ms: Spread::of(cpu_ms)?,
        });
    }
    Ok(rows)
}
