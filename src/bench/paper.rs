//! The paper's table (Kolb, Latta, Rezk-Salama 2004, on a GeForce FX 5900
//! XT) beside ours, and the scaling tables: cost per frame against the
//! particle count and against the number of depth maps.

use super::passes::{update_ms, without_op};
use super::sort::{fill, filling, time_step};
use super::*;

/// One row of the paper's table (`"paper"` in the JSON).
#[derive(Clone, Debug, serde::Serialize)]
pub struct PaperRow {
    /// The paper's configuration.
    pub config: String,
    /// The effect's capacity.
    pub particles: u32,
    /// Frames per second from the median whole frame.
    pub fps: f64,
    /// The paper's frames per second for the configuration.
    pub paper_fps: f64,
    /// The adapter measured ([`Gpu::adapter_name`]).
    pub adapter: String,
    /// `simulation only`, or the draw path and picture size.
    pub frame: String,
    /// Whole frames, milliseconds.
    pub ms: Spread,
    /// Live particles after the timed frames.
    pub live: u32,
}

/// One of the paper's configurations: its name, the effect, the paper's
/// figure, and whether it is drawn (and by which paths).
pub struct PaperConfig<'a> {
    /// The configuration's name in the table.
    pub config: &'a str,
    /// The effect that stands for it.
    pub file: &'a SourceFile,
    /// The paper's frames per second for it.
    pub paper_fps: f64,
    /// Empty: simulation only.
    pub paths: &'a [crate::render::DrawPath],
    /// The tile compositor's forms: a path that may be the tiles (`Tiles`,
    /// `Auto`) is drawn once in each.
    pub tile_forms: &'a [crate::render::TileForm],
}

/// The eye and target of the effect's `view`, if it has one.
pub fn view_of(compiled: &crate::Compiled) -> Option<(glam::Vec3, glam::Vec3)> {
    compiled
        .view
        .as_ref()
        .map(|v| (glam::Vec3::from(v.eye), glam::Vec3::from(v.target)))
}

/// The paper's table: each configuration at its effect's own capacity,
/// filled; whole steps (simulation only) or whole frames (step and draw to
/// completion, back to back) at `size`, `frames` of them. Blocks.
pub fn paper_table(
    gpu: &Gpu,
    configs: &[PaperConfig<'_>],
    size: (u32, u32),
    frames: u32,
    filling_rule: (f32, u32),
) -> Result<Vec<PaperRow>, String> {
    let e = |e: RuntimeError| e.to_string();
    if frames == 0 {
        return Err("the paper's table needs at least one frame".into());
    }
    let mut rows = Vec::new();
    for c in configs {
        let plain = fountain(c.file, &Default::default())?;
        let n = plain.capacity().min(u32::MAX as u64) as u32;
        let mut push = |frame: String, ms: Spread, live: u32| {
            rows.push(PaperRow {
                config: c.config.to_string(),
                particles: n,
                fps: 1e3 / ms.median,
                paper_fps: c.paper_fps,
                adapter: gpu.adapter_name(),
                frame,
                ms,
                live,
            })
        };
        if c.paths.is_empty() {
            let (compiled, rate) = filling(c.file, n, filling_rule.0)?;
            let dt = compiled.time_step;
            let mut sim = Simulation::new(gpu, &compiled).map_err(e)?;
            if let Some(r) = rate {
                sim.set_param("rate", &[r]).map_err(e)?;
            }
            fill(&mut sim, n, dt, filling_rule.1)?;
            let mut v = Vec::new();
            for _ in 0..frames {
                v.push(time_step(&mut sim, dt)?);
            }
            sim.finish().map_err(e)?;
            let live = sim.live() as u32;
            push("simulation only".into(), Spread::ms(v)?, live);
            continue;
        }
        let fx = FrameEffect {
            file: c.file,
            view: view_of(&plain),
        };
        use crate::render::{DrawPath, DrawPaths};
        let paths: Vec<DrawPaths> = c
            .paths
            .iter()
            .flat_map(|&p| match p {
                DrawPath::Tiles | DrawPath::Auto => c
                    .tile_forms
                    .iter()
                    .map(|&f| DrawPaths::from(p).with_tile_form(f))
                    .collect(),
                p => vec![DrawPaths::from(p)],
            })
            .collect();
        let r = frames_spread(gpu, &fx, n, size, filling_rule, frames, &paths)?;
        for (row, spread) in r {
            push(
                format!("{} at {}x{}", row.path, row.width, row.height),
                spread,
                row.live,
            );
        }
    }
    Ok(rows)
}

/// [`frames`] at one size, with the spread of the whole frames.
fn frames_spread(
    gpu: &Gpu,
    fx: &FrameEffect<'_>,
    n: u32,
    size: (u32, u32),
    (fill_seconds, max_warmup): (f32, u32),
    count: u32,
    paths: &[crate::render::DrawPaths],
) -> Result<Vec<(FrameRow, Spread)>, String> {
    let rows = frames(gpu, fx, &[n], size, fill_seconds, max_warmup, count, paths)?;
    Ok(rows
        .into_iter()
        .map(|r| {
            let s = r.total_spread;
            (r, s)
        })
        .collect())
}

/// One row of the scaling tables (`"scaling"` in the JSON).
#[derive(Clone, Debug, serde::Serialize)]
pub struct ScalingRow {
    /// `particles` (the fountain's whole frame) or `depth maps` (the
    /// update pass of a mesh collider with that many maps).
    pub against: String,
    /// The effect's name.
    pub effect: String,
    /// The capacity.
    pub particles: u32,
    /// Live particles when timed.
    pub live: u32,
    /// The mesh collider's maps (0 for the particle scaling).
    pub depth_maps: u32,
    /// One step to completion, ms (wall clock).
    pub simulate_ms: f64,
    /// The draw to completion, ms (0 for depth maps).
    pub draw_ms: f64,
    /// Step and draw back to back (the step alone for depth maps).
    pub total_ms: Spread,
}

/// The largest capacity of particles of `stride` bytes the adapter allows,
/// and the limit that says so.
pub fn largest_capacity(gpu: &Gpu, stride: u32) -> (u64, &'static str) {
    let l = gpu.device().limits();
    let (max, which) = if l.max_storage_buffer_binding_size <= l.max_buffer_size {
        (
            l.max_storage_buffer_binding_size,
            "max_storage_buffer_binding_size",
        )
    } else {
        (l.max_buffer_size, "max_buffer_size")
    };
    (max / stride as u64, which)
}

/// Whole frames of the fountain at each capacity (drawn by `path`).
pub fn scaling_particles(
    gpu: &Gpu,
    fx: &FrameEffect<'_>,
    sizes: &[u32],
    size: (u32, u32),
    path: crate::render::DrawPath,
    count: u32,
    filling_rule: (f32, u32),
) -> Result<Vec<ScalingRow>, String> {
    let mut rows = Vec::new();
    for &n in sizes {
        for (f, total) in frames_spread(gpu, fx, n, size, filling_rule, count, &[path.into()])? {
            rows.push(ScalingRow {
                against: "particles".into(),
                effect: f.effect,
                particles: n,
                live: f.live,
                depth_maps: 0,
                simulate_ms: f.simulate_ms,
                draw_ms: f.draw_ms,
                total_ms: total,
            });
        }
    }
    Ok(rows)
}

/// The update pass of `file`'s effect with its mesh collider keeping the
/// first `k` of its maps, for each `k` of `counts` (0: the collider taken
/// out of the update). The maps are the lines of the file's `maps: [...]`
/// list that start with `Ortho(` or `Cube(`, one map a line.
pub fn scaling_depth_maps(
    gpu: &Gpu,
    file: &SourceFile,
    collider: &str,
    n: u32,
    counts: &[u32],
    steps: u32,
    filling_rule: (f32, u32),
) -> Result<Vec<ScalingRow>, String> {
    let text = file.text();
    let is_map = |l: &str| {
        let t = l.trim_start();
        t.starts_with("Ortho(") || t.starts_with("Cube(")
    };
    let available = text.lines().filter(|l| is_map(l)).count() as u32;
    let mut rows = Vec::new();
    for &k in counts {
        if k > available {
            return Err(format!(
                "{}: {k} depth maps asked for, the file lists {available} (one a line)",
                file.name()
            ));
        }
        let variant = if k == 0 {
            without_op(text, collider)?
        } else {
            let mut seen = 0;
            text.split_inclusive('\n')
                .filter(|l| {
                    if is_map(l) {
                        seen += 1;
                        seen <= k
                    } else {
                        true
                    }
                })
                .collect()
        };
        let variant = SourceFile::new(file.name().to_string(), variant);
        let (ms, maps, live) = update_ms(gpu, &variant, n, steps, filling_rule)?;
        let effect = fountain(&variant, &Default::default())?.name;
        rows.push(ScalingRow {
            against: "depth maps".into(),
            effect,
            particles: n,
            live,
            depth_maps: maps,
            simulate_ms: ms.median,
            draw_ms: 0.0,
            total_ms: ms,
        });
    }
    Ok(rows)
}
