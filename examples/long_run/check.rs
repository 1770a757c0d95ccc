//! The long-run checks, shared by `examples/long_run` (the full 100,000
//! steps, run by hand) and `tests/long_run.rs` (a shorter run in the
//! suite): one effect run with one allocator for many steps, then the
//! properties a long run must keep.
//!
//! - **finite**: every attribute of every live particle, at every
//!   checkpoint and at the end;
//! - **no leaked slot**: with the CPU heap, the heap's live slots are
//!   exactly the slots the GPU holds live (so live + free = capacity on
//!   both sides); with the GPU free list, the free-list count the GPU
//!   reports plus the particles read back is the capacity. Over the whole
//!   run, births spawned minus deaths equals the live count;
//! - **bounded live count**: never above the emitters' rate times the
//!   longest lifetime plus one step of births (`live_bound`);
//! - **the same particles** from both allocators: see [`compare`].

#![allow(dead_code)] // the test and the example use different parts

use snowdrift::runtime::alloc::CpuHeap;
use snowdrift::runtime::{Particles, RunningSystem, Simulation, StepStats};

/// What one run measured.
#[derive(Clone, Debug)]
pub struct Run {
    pub allocator: String,
    pub steps: u32,
    pub capacity: u32,
    pub seconds: f64,
    pub max_live: u32,
    pub final_live: usize,
    pub spawned: u64,
    pub died: u64,
    pub dropped: u64,
    /// Free slots at the end: the heap's, or the GPU free list's count.
    pub free: u32,
    pub checkpoints: u32,
    pub particles: Particles,
}

/// The one system of `sim`: the long run checks an allocator, which is a
/// system's.
fn system(sim: &mut Simulation) -> Result<&mut RunningSystem, String> {
    match sim.systems_mut() {
        [one] => Ok(one),
        many => Err(format!(
            "the long run checks one system's allocator; this effect has {}",
            many.len()
        )),
    }
}

/// Runs `steps` steps of `dt` of an effect of one system, checking every
/// `check_every` steps and at the end. `Err` says which property failed,
/// and when.
pub fn run(
    sim: &mut Simulation,
    steps: u32,
    dt: f32,
    check_every: u32,
    live_bound: u32,
    mut progress: impl FnMut(u32, &Run),
) -> Result<Run, String> {
    let desc = system(sim)?.desc().clone();
    let allocator = format!("{:?}", desc.allocator);
    let capacity = desc.capacity;
    let start = std::time::Instant::now();
    let mut checkpoints = 0;
    for k in 1..=steps {
        sim.step(dt).map_err(|e| format!("step {k}: {e}"))?;
        if k % check_every == 0 || k == steps {
            sim.finish().map_err(|e| format!("finish: {e}"))?;
            let sys = system(sim)?;
            let particles = sys
                .particles()
                .map_err(|e| format!("particles at step {k}: {e}"))?;
            checkpoints += 1;
            let run = summarise(sys, &allocator, k, capacity, start, checkpoints, particles)?;
            check(sys.heap(), &run, live_bound).map_err(|e| format!("step {k}: {e}"))?;
            progress(k, &run);
            if k == steps {
                return Ok(run);
            }
        }
    }
    Err("no steps".into())
}

fn summarise(
    sim: &RunningSystem,
    allocator: &str,
    steps: u32,
    capacity: u32,
    start: std::time::Instant,
    checkpoints: u32,
    particles: Particles,
) -> Result<Run, String> {
    let stats: Vec<StepStats> = sim.stats().to_vec();
    let sum = |f: fn(&StepStats) -> u32| stats.iter().map(|s| f(s) as u64).sum::<u64>();
    let last = stats.last().copied().unwrap_or_default();
    let free = match sim.heap() {
        Some(h) => h.free_slots(),
        // The GPU's free-list count, which `live` is computed from.
        None => capacity - last.live,
    };
    Ok(Run {
        allocator: allocator.to_string(),
        steps,
        capacity,
        seconds: start.elapsed().as_secs_f64(),
        max_live: stats.iter().map(|s| s.live).max().unwrap_or(0),
        final_live: particles.len(),
        spawned: sum(|s| s.spawned),
        died: sum(|s| s.died),
        dropped: stats.iter().map(|s| s.dropped).sum(),
        free,
        checkpoints,
        particles,
    })
}

/// The properties of one checkpoint; `heap` is the run's CPU heap, if it
/// has one.
pub fn check(heap: Option<&CpuHeap>, run: &Run, live_bound: u32) -> Result<(), String> {
    let p = &run.particles;
    for i in 0..p.len() {
        let row = p.row(i);
        if let Some(j) = row.iter().position(|x| !x.is_finite()) {
            return Err(format!(
                "slot {}: `{}` is {} (row {row:?})",
                p.slots[i], p.columns[j], row[j]
            ));
        }
    }
    // No leak: live (read back) + free = capacity.
    if p.len() as u64 + run.free as u64 != run.capacity as u64 {
        return Err(format!(
            "{} live read back + {} free != capacity {}",
            p.len(),
            run.free,
            run.capacity
        ));
    }
    if let Some(h) = heap {
        let gpu: Vec<u32> = p.slots.clone();
        let cpu: Vec<u32> = (0..run.capacity).filter(|&s| h.is_live(s)).collect();
        if gpu != cpu {
            let only_gpu = gpu.iter().filter(|s| !h.is_live(**s)).count();
            return Err(format!(
                "the heap holds {} live slots, the GPU {} ({only_gpu} only on the GPU)",
                cpu.len(),
                gpu.len()
            ));
        }
    }
    if run.spawned - run.died != p.len() as u64 {
        return Err(format!(
            "spawned {} - died {} != {} live",
            run.spawned,
            run.died,
            p.len()
        ));
    }
    if run.max_live > live_bound {
        return Err(format!(
            "live count reached {} > bound {live_bound}",
            run.max_live
        ));
    }
    Ok(())
}

/// How two runs' particles compare: rows (slot left out) sorted, then
/// matched one to one.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    pub rows: (usize, usize),
    /// Rows equal bit for bit.
    pub identical: usize,
    /// Largest difference of any value in matched rows, relative to
    /// max(1, |value|).
    pub max_rel_diff: f64,
}

/// "The same particles": the same number of live particles, and after
/// sorting each run's rows (every column but the slot, compared as
/// numbers, lexicographically) row i of one matches row i of the other in
/// every column within `tol` relative to max(1, |value|). Slots differ by
/// design (the free list's order follows GPU threads); random numbers are
/// keyed by birth step and index, so the particles themselves do not.
pub fn compare(a: &Particles, b: &Particles, tol: f64) -> Result<Comparison, String> {
    fn rows(p: &Particles) -> Vec<&[f32]> {
        let mut r: Vec<&[f32]> = (0..p.len()).map(|i| p.row(i)).collect();
        r.sort_by(|x, y| {
            x.iter()
                .zip(y.iter())
                .map(|(u, v)| u.total_cmp(v))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        r
    }
    let (ra, rb) = (rows(a), rows(b));
    let mut c = Comparison {
        rows: (ra.len(), rb.len()),
        identical: 0,
        max_rel_diff: 0.0,
    };
    if a.columns != b.columns {
        return Err(format!("columns {:?} vs {:?}", a.columns, b.columns));
    }
    if ra.len() != rb.len() {
        return Err(format!("{} particles vs {}", ra.len(), rb.len()));
    }
    for (i, (x, y)) in ra.iter().zip(&rb).enumerate() {
        if x == y {
            c.identical += 1;
            continue;
        }
        for (j, (u, v)) in x.iter().zip(y.iter()).enumerate() {
            let d = (*u as f64 - *v as f64).abs() / (u.abs() as f64).max(1.0);
            c.max_rel_diff = c.max_rel_diff.max(d);
            if d > tol {
                return Err(format!(
                    "sorted row {i}, `{}`: {u} vs {v} (rows {x:?} and {y:?})",
                    a.columns[j]
                ));
            }
        }
    }
    Ok(c)
}

/// The most particles alive at once when none is dropped: each emitter's
/// rate (its parameter's value from `set`, else its default) times the
/// longest lifetime, plus one step of births, plus its bursts (all of
/// them, as if alive together). Effects with bursts get a loose bound.
pub fn live_bound(
    c: &snowdrift::Compiled,
    set: &[(String, Vec<f32>)],
    max_lifetime: f32,
) -> Result<u32, String> {
    use snowdrift::codegen::desc::RateDesc;
    let [one] = c.systems.as_slice() else {
        return Err("the long run's live bound is of an effect of one system".into());
    };
    let d = &one.desc;
    let mut bound = 0f64;
    for e in &d.emitters {
        let rate = match &e.rate {
            RateDesc::None => 0.0,
            RateDesc::Const(r) => *r,
            RateDesc::Param(p) => match set.iter().find(|(n, _)| n == p) {
                Some((_, v)) => v[0],
                None => {
                    c.params
                        .iter()
                        .find(|q| &q.name == p)
                        .ok_or(format!("no parameter `{p}`"))?
                        .default[0]
                }
            },
        } as f64;
        bound += rate * max_lifetime as f64 + (rate * c.time_step as f64).ceil() + 1.0;
        for b in &e.bursts {
            let times = if b.every.is_some() {
                b.times.unwrap_or(u32::MAX)
            } else {
                1
            };
            bound += b.count as f64 * times as f64;
        }
    }
    Ok(bound.min(d.capacity as f64) as u32)
}

/// Writes particles as text: the columns, then one row per particle with
/// its slot first; f32 values print so that they read back exactly.
pub fn write_dump(path: &str, p: &Particles) -> Result<(), String> {
    use std::fmt::Write as _;
    let mut out = format!("slot,{}\n", p.columns.join(","));
    for i in 0..p.len() {
        let _ = write!(out, "{}", p.slots[i]);
        for v in p.row(i) {
            let _ = write!(out, ",{v:?}");
        }
        out.push('\n');
    }
    let tmp = format!("{path}.tmp");
    std::fs::write(&tmp, out).map_err(|e| format!("{tmp}: {e}"))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("{path}: {e}"))
}

/// Reads what [`write_dump`] wrote.
pub fn read_dump(path: &str) -> Result<Particles, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut lines = text.lines();
    let header = lines.next().ok_or(format!("{path}: empty"))?;
    let columns: Vec<String> = header.split(',').skip(1).map(String::from).collect();
    let mut p = Particles {
        columns,
        slots: Vec::new(),
        values: Vec::new(),
    };
    for (n, line) in lines.enumerate() {
        let bad = |e: String| format!("{path}:{}: {e}", n + 2);
        let mut cells = line.split(',');
        let slot = cells
            .next()
            .unwrap_or("")
            .parse()
            .map_err(|e| bad(format!("{e}")))?;
        p.slots.push(slot);
        for c in cells {
            p.values
                .push(c.parse::<f32>().map_err(|e| bad(format!("{c}: {e}")))?);
        }
        if p.values.len() != p.slots.len() * p.columns.len() {
            return Err(bad("wrong number of values".into()));
        }
    }
    Ok(p)
}
