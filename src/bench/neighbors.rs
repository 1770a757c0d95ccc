//! `snowdrift bench --tables neighbors`: the neighbour grid at scale. A
//! weakly compressible SPH step (density, pressure and viscosity sums on
//! one grid, about 30 neighbours a particle) at each size: the grid's
//! build (count, scans, offsets, scatter, the cells' sort) and the
//! neighbour pass timed apart on the CPU's clock, each pass submitted
//! alone, and the same grid and sums on the CPU (rayon), from the same
//! particles, in the same run.

use std::time::Instant;

use super::*;
use crate::ir::{Neighbors, kernels};

/// Particles per cubic unit: with radius [`RADIUS`], about 30 neighbours.
const DENSITY: f64 = 7162.0;
/// The interaction radius.
pub const RADIUS: f32 = 0.1;
/// The pressure's stiffness and rest density, the viscosity.
const STIFFNESS: f32 = 0.02;
const REST: f32 = 20000.0;
const VISCOSITY: f32 = 1e-4;

/// One row: a size and its median milliseconds per step.
#[derive(Clone, Debug, serde::Serialize)]
pub struct NeighborRow {
    /// Particles.
    pub particles: u32,
    /// Neighbours a particle has, on average (from the CPU's sums).
    pub neighbours: f64,
    /// The grid's passes, summed.
    pub grid_ms: Spread,
    /// The neighbour pass.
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
    attributes: {{ "density": F32 }},
    nodes: {{
        "fill": Spawn(
            bursts: [Burst(at: 0.0, count: {n})],
            shape: Box(center: (0.0, 0.0, 0.0), half: ({h:?}, {h:?}, {h:?})),
            init: {{ "velocity": (0.0, 0.0, 0.0), "lifetime": 1000000.0, "density": {REST:?} }},
        ),
        "fluid": Neighbors(
            radius: {RADIUS:?},
            bounds: ((-{h:?}, -{h:?}, -{h:?}), ({h:?}, {h:?}, {h:?})),
            sums: {{
                "rho": "poly6(distance, {RADIUS:?})",
                "press": "spiky_grad(offset, {RADIUS:?}) * (-({STIFFNESS:?} * max(density - {REST:?}, 0.0) + {STIFFNESS:?} * max(other.density - {REST:?}, 0.0)) / (2.0 * max(other.density, 1.0)))",
                "visc": "(other.velocity - velocity) * (visc_lap(distance, {RADIUS:?}) / max(other.density, 1.0))",
            }},
        ),
        "push": Force("(fluid.press + fluid.visc * {VISCOSITY:?}) / max(density, 1.0)"),
        "dens": Set(attr: "density", value: "fluid.rho + poly6(0.0, {RADIUS:?})"),
    }},
    update: ["push", "dens"],
)"#
    )
}

/// One particle on the CPU.
#[derive(Clone, Copy)]
struct P {
    x: [f32; 3],
    v: [f32; 3],
    density: f32,
}

/// The CPU's step: the same counting sort into the same cells (counts,
/// exclusive scan, scatter) and the same sums and update, in parallel
/// over particles. Returns the particles after it and the mean count of
/// neighbours.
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
    let r2 = RADIUS * RADIUS;
    let pressure = |d: f32| STIFFNESS * (d - REST).max(0.0);
    let out: Vec<(P, u32)> = ps
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let (c0, _) = home[i];
            let (mut rho, mut press, mut visc, mut n) = (0.0f32, [0.0f32; 3], [0.0f32; 3], 0u32);
            for dz in -1..=1 {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let cell = [c0[0] + dx, c0[1] + dy, c0[2] + dz];
                        let b = grid.bucket(cell) as usize;
                        for &o in &order[starts[b] as usize..starts[b + 1] as usize] {
                            let o = o as usize;
                            let q = &ps[o];
                            let off = [0, 1, 2].map(|k| q.x[k] - p.x[k]);
                            let d2 = off[0] * off[0] + off[1] * off[1] + off[2] * off[2];
                            if o == i || d2 >= r2 || home[o].0 != cell {
                                continue;
                            }
                            let d = d2.sqrt();
                            n += 1;
                            rho += kernels::poly6(d, RADIUS);
                            let g = kernels::spiky_grad(off, RADIUS);
                            let k = -(pressure(p.density) + pressure(q.density))
                                / (2.0 * q.density.max(1.0));
                            let l = kernels::visc_lap(d, RADIUS) / q.density.max(1.0);
                            for a in 0..3 {
                                press[a] += g[a] * k;
                                visc[a] += (q.v[a] - p.v[a]) * l;
                            }
                        }
                    }
                }
            }
            let inv = 1.0 / p.density.max(1.0);
            let v = [0, 1, 2].map(|a| p.v[a] + (press[a] + visc[a] * VISCOSITY) * inv * dt);
            let next = P {
                x: [0, 1, 2].map(|a| p.x[a] + v[a] * dt),
                v,
                density: rho + kernels::poly6(0.0, RADIUS),
            };
            (next, n)
        })
        .collect();
    let total: u64 = out.iter().map(|(_, n)| *n as u64).sum();
    (
        out.into_iter().map(|(p, _)| p).collect(),
        total as f64 / ps.len() as f64,
    )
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
            sums_ms.push(of(&|p| p == "neighbors"));
        }
        // The CPU from the particles the GPU has now.
        let read = one_running(&mut sim, "neighbour table")?
            .particles()
            .map_err(e)?;
        let dcol = read.column("density").ok_or("no density column")?;
        let ps: Vec<P> = (0..read.len())
            .map(|i| P {
                x: read.position(i),
                v: read.velocity(i),
                density: read.row(i)[dcol],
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
