//! The sort table: the network alone on random keys, full and amortised,
//! beside a step of the same effect without its sort.

use std::time::{Duration, Instant};

use super::*;

/// The effect's text with its `sort:` line replaced by `sort` (`None`:
/// removed, so the effect does not sort). Errs when there is no such line
/// to replace.
fn with_sort(text: &str, sort: Option<&str>) -> Result<String, String> {
    let mut found = false;
    let mut out = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        if line.trim_start().starts_with("sort:") {
            found = true;
            if let Some(s) = sort {
                let indent = &line[..line.len() - line.trim_start().len()];
                out.push_str(&format!("{indent}sort: {s},\n"));
            }
        } else {
            out.push_str(line);
        }
    }
    if found {
        Ok(out)
    } else {
        Err("the sort table needs an effect with a `sort:` line (pipelines/snow.ron)".into())
    }
}

/// A sort network of its own on random keys, timed a cycle of frames at a
/// time (one figure per batch).
pub(super) struct SortBench {
    sort: crate::runtime::sort::GpuSort,
    cursor: crate::sort::Cursor,
    mode: crate::sort::Mode,
    range: u32,
    cycle: u32,
    passes_per_frame: f64,
    dispatches: f64,
}

impl SortBench {
    pub(super) fn new(gpu: &Gpu, range: u32, mode: crate::sort::Mode) -> Result<SortBench, String> {
        Self::with_fusion(gpu, range, mode, !gpu.is_cpu())
    }

    /// [`Self::new`] with fusion in workgroup memory on or off.
    fn with_fusion(
        gpu: &Gpu,
        range: u32,
        mode: crate::sort::Mode,
        fuse: bool,
    ) -> Result<SortBench, String> {
        use crate::sort::{Cursor, Mode, padded, pass_count};
        let e = |e: RuntimeError| e.to_string();
        let range = range.max(2);
        let sort = crate::runtime::sort::GpuSort::with_fusion(gpu, range, fuse).map_err(e)?;
        let n = padded(range);
        let mut x = 0x1234_5678u32;
        let keys: Vec<u32> = (0..n)
            .map(|i| {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                if i < range { x >> 1 } else { crate::sort::DEAD }
            })
            .collect();
        let slots: Vec<u32> = (0..n).collect();
        sort.upload(&keys, &slots).map_err(e)?;
        let cycle = match mode {
            Mode::Full => 1,
            Mode::Amortised { passes_per_frame } => pass_count(n).div_ceil(passes_per_frame.max(1)),
        }
        .max(1);
        let mut plan = Cursor::new();
        let (mut passes, mut dispatches) = (0usize, 0usize);
        for _ in 0..cycle {
            let f = plan.frame(range, mode, sort.local());
            passes += f.passes.len();
            dispatches += f.dispatches.len();
        }
        let mut bench = SortBench {
            sort,
            cursor: Cursor::new(),
            mode,
            range,
            cycle,
            passes_per_frame: passes as f64 / cycle as f64,
            dispatches: dispatches as f64 / cycle as f64,
        };
        // Warm-up: one cycle (pipelines, first use, the cursor's reset).
        bench.batch()?;
        Ok(bench)
    }

    /// Milliseconds per frame over one cycle of frames (each frame its own
    /// submission, as in a running effect).
    pub(super) fn batch(&mut self) -> Result<f64, String> {
        self.frames(self.cycle)
    }

    /// Milliseconds per frame over `frames` frames.
    fn frames(&mut self, frames: u32) -> Result<f64, String> {
        let e = |e: RuntimeError| e.to_string();
        let gpu = self.sort.gpu().clone();
        gpu.wait().map_err(e)?;
        let start = Instant::now();
        for _ in 0..frames {
            let mut encoder = gpu.device().create_command_encoder(&Default::default());
            self.sort
                .encode(&mut encoder, self.range, self.mode, &mut self.cursor)
                .map_err(e)?;
            gpu.queue().submit([encoder.finish()]);
        }
        gpu.wait().map_err(e)?;
        Ok(start.elapsed().as_secs_f64() * 1e3 / frames.max(1) as f64)
    }
}

/// One figure of the sort alone (`cargo bench --bench sort`).
#[derive(Clone, Debug, PartialEq)]
pub struct SortTiming {
    /// Keys sorted.
    pub particles: u32,
    /// `"full"` or `"amortised(P)"`.
    pub mode: String,
    /// Whether passes were fused in workgroup memory.
    pub fused: bool,
    /// Passes per frame, averaged over a cycle.
    pub passes: f64,
    /// Dispatches per frame, averaged over a cycle.
    pub dispatches: f64,
    /// Milliseconds per frame, averaged over the measured frames.
    pub sort_ms: f64,
}

/// Times the sort alone on `particles` random keys: a whole cycle of frames
/// in amortised mode (so every part of the network is in the average), at
/// least `min_frames` frames, after one cycle of warm-up. Waits.
pub fn measure(
    gpu: &Gpu,
    particles: u32,
    mode: crate::sort::Mode,
    min_frames: u32,
    fuse: bool,
) -> Result<SortTiming, String> {
    let mut bench = SortBench::with_fusion(gpu, particles, mode, fuse)?;
    let frames = min_frames.max(1).div_ceil(bench.cycle) * bench.cycle;
    Ok(SortTiming {
        particles: bench.range,
        mode: mode_name(mode),
        fused: fuse,
        passes: bench.passes_per_frame,
        dispatches: bench.dispatches,
        sort_ms: bench.frames(frames)?,
    })
}

/// One row of the sort table (`"sort"` in the JSON).
#[derive(Clone, Debug, serde::Serialize)]
pub struct SortRow {
    /// Keys sorted (the effect's capacity, filled).
    pub particles: u32,
    /// `full` or `amortised(P)`.
    pub mode: String,
    /// Passes of the whole network at the padded size, k(k+1)/2.
    pub passes: u32,
    /// Passes run per frame, averaged over a cycle.
    pub passes_per_frame: f64,
    /// Frames a whole cycle of the network takes.
    pub frames_per_cycle: u32,
    /// Dispatches per frame, averaged over a cycle.
    pub dispatches: f64,
    /// Whether passes were fused in workgroup memory (not on CPU adapters).
    pub fused: bool,
    /// The sort alone, milliseconds per frame: per batch the mean over one
    /// cycle of frames; median and spread over the batches.
    pub sort_ms: Spread,
    /// One simulation step of the same effect with its sort removed, at the
    /// same capacity, filled; timed in the same batches.
    pub simulate_ms: Spread,
    /// Live particles of the simulation when timed.
    pub live: u32,
}

/// The mode's name in tables and JSON.
fn mode_name(mode: crate::sort::Mode) -> String {
    match mode {
        crate::sort::Mode::Full => "full".into(),
        crate::sort::Mode::Amortised { passes_per_frame } => {
            format!("amortised({passes_per_frame})")
        }
    }
}

/// Compiles `file` at capacity `n` with every constant emitter rate scaled
/// so births fill the capacity in `fill_seconds`; also returns the rate a
/// `rate` parameter must be set to (if the effect has one).
pub(super) fn filling(
    file: &SourceFile,
    n: u32,
    fill_seconds: f32,
) -> Result<(crate::Compiled, Option<f32>), String> {
    let overrides = Overrides {
        capacity: Some(n),
        ..Default::default()
    };
    let plain = fountain(file, &overrides)?;
    let has_rate_param = plain.params.iter().any(|p| p.name == "rate");
    let constant: f64 = plain
        .systems
        .iter()
        .flat_map(|s| &s.desc.emitters)
        .map(|e| match e.rate {
            crate::codegen::desc::RateDesc::Const(r) => r as f64,
            _ => 0.0,
        })
        .sum();
    let target_rate = n as f64 / fill_seconds as f64;
    if has_rate_param {
        Ok((plain, Some(target_rate as f32)))
    } else if constant > 0.0 {
        let text = scale_constant_rates(file.text(), target_rate / constant);
        let scaled = SourceFile::new(file.name().to_string(), text);
        Ok((fountain(&scaled, &overrides)?, None))
    } else {
        Ok((plain, None))
    }
}

/// Steps `sim` until 98% of `n` is live and births run again (the first
/// deaths freed slots, so the frames timed after it have births and deaths
/// as a running effect has), or `max_warmup` steps ran; the steps run and
/// the live count (every system's together).
pub(super) fn fill(
    sim: &mut Simulation,
    n: u32,
    dt: f32,
    max_warmup: u32,
) -> Result<(u32, u32), String> {
    let e = |e: RuntimeError| e.to_string();
    let (mut warmup, mut live) = (0, 0);
    while warmup < max_warmup {
        sim.step(dt).map_err(e)?;
        warmup += 1;
        if warmup % 30 == 0 || warmup == max_warmup || live as f64 >= 0.98 * n as f64 {
            sim.finish().map_err(e)?;
            let last = sim.totals().last().copied().unwrap_or_default();
            live = last.live;
            if steady(&last, n) {
                break;
            }
        }
    }
    Ok((warmup, live))
}

/// Whether a step's stats show a filled effect whose deaths have begun and
/// whose births refill the slots they free.
pub(super) fn steady(last: &crate::runtime::StepStats, n: u32) -> bool {
    last.live as f64 >= 0.98 * n as f64 && last.spawned > 0 && last.died > 0
}

/// One step to completion, after waiting for the last.
pub(super) fn time_step(sim: &mut Simulation, dt: f32) -> Result<Duration, String> {
    let e = |e: RuntimeError| e.to_string();
    sim.finish().map_err(e)?;
    let t = Instant::now();
    sim.step(dt).map_err(e)?;
    sim.finish().map_err(e)?;
    Ok(t.elapsed())
}

/// The sort table: at each size, the sort alone in each of `modes` on as
/// many random keys, beside one step of `file`'s effect with its sort
/// removed at that capacity (filled as the frame table fills it), in
/// `batches` interleaved batches.
pub fn sort_table(
    gpu: &Gpu,
    file: &SourceFile,
    sizes: &[u32],
    modes: &[crate::sort::Mode],
    batches: u32,
    (fill_seconds, max_warmup): (f32, u32),
) -> Result<Vec<SortRow>, String> {
    let e = |e: RuntimeError| e.to_string();
    if batches == 0 {
        return Err("the sort table needs at least one batch".into());
    }
    let unsorted = SourceFile::new(file.name().to_string(), with_sort(file.text(), None)?);
    let mut rows = Vec::new();
    for &n in sizes {
        let (compiled, rate) = filling(&unsorted, n, fill_seconds)?;
        let dt = compiled.time_step;
        let mut sim = Simulation::new(gpu, &compiled).map_err(e)?;
        if let Some(r) = rate {
            sim.set_param("rate", &[r]).map_err(e)?;
        }
        fill(&mut sim, n, dt, max_warmup)?;
        let mut sorts = modes
            .iter()
            .map(|&m| SortBench::new(gpu, n, m))
            .collect::<Result<Vec<_>, String>>()?;
        let mut sort_t = vec![Vec::new(); sorts.len()];
        let mut sim_t = Vec::new();
        for _ in 0..batches {
            for (s, t) in sorts.iter_mut().zip(&mut sort_t) {
                t.push(s.batch()?);
            }
            sim_t.push(time_step(&mut sim, dt)?);
        }
        sim.finish().map_err(e)?;
        let live = sim.live() as u32;
        let simulate_ms = Spread::ms(sim_t)?;
        for (s, t) in sorts.iter().zip(sort_t) {
            rows.push(SortRow {
                particles: n,
                mode: mode_name(s.mode),
                passes: crate::sort::pass_count(crate::sort::padded(n)),
                passes_per_frame: s.passes_per_frame,
                frames_per_cycle: s.cycle,
                dispatches: s.dispatches,
                fused: s.sort.local() != crate::sort::UNFUSED,
                sort_ms: Spread::of(t)?,
                simulate_ms,
                live,
            });
        }
    }
    Ok(rows)
}
