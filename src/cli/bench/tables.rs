//! The per-pass, paper and scaling tables of `snowdrift bench`: running
//! them, printing them, and their JSON and Markdown sections.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;
use snowdrift::SourceFile;
use snowdrift::bench::{FrameEffect, PaperConfig, PaperRow, PassRow, ScalingRow};
use snowdrift::render::{DrawPath, DrawPaths, TileForm};
use snowdrift::runtime::Gpu;

use super::report::range;
use super::{BenchArgs, FILL_SECONDS, MAX_WARMUP};

mod plot;
pub(super) use plot::plot;

fn read(path: &Path) -> Result<SourceFile, String> {
    SourceFile::read(path).map_err(|e| format!("{}: cannot read the file: {e}", path.display()))
}

fn pow2(log2: u32, flag: &str) -> Result<u32, String> {
    1u32.checked_shl(log2)
        .filter(|&n| log2 < 32 && n > 0)
        .ok_or_else(|| format!("{flag} {log2}: 2^{log2} particles do not fit in 32 bits"))
}

pub(super) fn pass_table(
    gpu: &Gpu,
    args: &BenchArgs,
    size: (u32, u32),
) -> Result<Vec<PassRow>, String> {
    let n = pow2(args.pass_size, "--pass-size")?;
    println!(
        "\nGPU time per pass of a whole frame at {n} particles, filled, drawn at {}x{} (splat \
         where the effect has it, else quads): from timestamp queries (the draw between two \
         timestamps submitted around it), and on the CPU's clock with each pass submitted alone \
         and waited for; lookup <collider> = the update with the collider minus the update \
         without it, frame by frame; median (min-max) of {} frames, ms. On a CPU adapter \
         (lavapipe) compute timestamps do not bracket the work (they are taken when the \
         rasteriser flushes), so compute spans read far too low there: trust the wall clock \
         there, the timestamps on a real GPU:",
        size.0, size.1, args.frames
    );
    println!(
        "{:>16} {:>9} {:>9} {:>26} {:>24} {:>24}",
        "effect", "particles", "live", "pass", "timestamps ms", "wall clock ms"
    );
    let mut rows = Vec::new();
    for path in &args.pass_effects {
        let file = read(path)?;
        let compiled = snowdrift::compile(&file)
            .map_err(|d| snowdrift::diag::render_all(&d, &file))?
            .compiled;
        let draw = DrawPath::Auto
            .resolve(snowdrift::bench::one_system(&compiled, "per-pass table")?)
            .map_err(|e| e.to_string())?;
        let fx = FrameEffect {
            file: &file,
            view: snowdrift::bench::view_of(&compiled),
        };
        let r = snowdrift::bench::pass_table(
            gpu,
            &fx,
            n,
            size,
            DrawPaths::from(draw).with_tile_form(args.tile_form.into()),
            args.frames,
            (FILL_SECONDS, MAX_WARMUP),
        )?;
        for p in &r {
            println!(
                "{:>16} {:>9} {:>9} {:>26} {:>24} {:>24}",
                p.effect,
                p.particles,
                p.live,
                p.pass,
                p.ms.show(3),
                p.wall_ms.show(3)
            );
        }
        rows.extend(r);
    }
    Ok(rows)
}

/// The paper's configurations: file, name, the paper's figure, draw paths
/// (`Auto`: the one `run` chooses).
const PAPER: [(&str, &str, f64, &[DrawPath]); 3] = [
    ("paper_a.ron", "A: 1024^2, simulation only", 10.0, &[]),
    (
        "paper_b.ron",
        "B: 512^2, depth sort, one depth cube, 640x360",
        15.0,
        // The path `snowdrift run` draws it by (`DrawPath::Auto`: tiles).
        &[DrawPath::Auto],
    ),
    (
        "paper_fountain.ron",
        "fountain: three 16-bit front/back maps, one 8-bit",
        10.0,
        &[DrawPath::Splat, DrawPath::Quads],
    ),
];

pub(super) fn paper_table(
    gpu: &Gpu,
    args: &BenchArgs,
    size: (u32, u32),
) -> Result<Vec<PaperRow>, String> {
    let mut files = Vec::new();
    for (name, ..) in PAPER {
        let file = read(&args.paper_dir.join(name))?;
        let file = match args.paper_size {
            // The capacity line replaced, for quick runs.
            Some(k) => {
                let n = pow2(k, "--paper-size")?;
                let text: String = file
                    .text()
                    .split_inclusive('\n')
                    .map(|l| {
                        if l.trim_start().starts_with("capacity:") {
                            format!("    capacity: {n},\n")
                        } else {
                            l.to_string()
                        }
                    })
                    .collect();
                SourceFile::new(file.name().to_string(), text)
            }
            None => file,
        };
        files.push(file);
    }
    // Both of the tiles' forms, unless one is asked for.
    let forms: &[TileForm] = match args.tile_form.into() {
        TileForm::Auto => &[TileForm::Staged, TileForm::Direct],
        TileForm::Staged => &[TileForm::Staged],
        TileForm::Direct => &[TileForm::Direct],
    };
    let configs: Vec<PaperConfig<'_>> = PAPER
        .iter()
        .zip(&files)
        .map(|((_, config, fps, paths), file)| PaperConfig {
            config,
            file,
            paper_fps: *fps,
            paths,
            tile_forms: forms,
        })
        .collect();
    let rows = snowdrift::bench::paper_table(
        gpu,
        &configs,
        size,
        args.frames,
        (FILL_SECONDS, MAX_WARMUP),
    )?;
    println!(
        "\nthe paper's table (Kolb, Latta, Rezk-Salama 2004, GeForce FX 5900 XT) beside ours: \
         whole frames (births, simulation, collisions, sort, drawing), filled, median (min-max) \
         of {} frames:",
        args.frames
    );
    println!(
        "{:>50} {:>9} {:>16} {:>24} {:>8} {:>10}",
        "config", "particles", "frame", "ms", "fps", "paper fps"
    );
    for p in &rows {
        println!(
            "{:>50} {:>9} {:>16} {:>24} {:>8.1} {:>10.0}",
            p.config,
            p.particles,
            p.frame,
            p.ms.show(2),
            p.fps,
            p.paper_fps
        );
    }
    Ok(rows)
}

pub(super) fn scaling_table(
    gpu: &Gpu,
    args: &BenchArgs,
    size: (u32, u32),
) -> Result<(Vec<ScalingRow>, (u64, &'static str)), String> {
    let file = read(Path::new("pipelines/fountain.ron"))?;
    let compiled = snowdrift::compile(&file)
        .map_err(|d| snowdrift::diag::render_all(&d, &file))?
        .compiled;
    let stride = snowdrift::bench::one_system(&compiled, "scaling table")?
        .desc
        .particle
        .stride;
    let largest = snowdrift::bench::largest_capacity(gpu, stride);
    let mut sizes = Vec::new();
    for &k in &args.scaling_sizes {
        let n = pow2(k, "--scaling-sizes")?;
        if n as u64 > largest.0 {
            return Err(format!(
                "--scaling-sizes {k}: the adapter's {} allows the fountain at most {} particles",
                largest.1, largest.0
            ));
        }
        sizes.push(n);
    }
    println!(
        "\nscaling against particles: pipelines/fountain.ron, whole frames at {}x{} by the \
         splat (step, draw, step + draw back to back), median (min-max) of {} frames; the \
         adapter's {} allows at most {} particles of {} bytes:",
        size.0, size.1, args.frames, largest.1, largest.0, stride
    );
    let fx = FrameEffect {
        file: &file,
        view: Some((
            glam::Vec3::new(0.0, 2.5, 7.0),
            glam::Vec3::new(0.0, 1.4, 0.0),
        )),
    };
    let mut rows = snowdrift::bench::scaling_particles(
        gpu,
        &fx,
        &sizes,
        size,
        DrawPath::Splat,
        args.frames,
        (FILL_SECONDS, MAX_WARMUP),
    )?;
    println!(
        "{:>10} {:>9} {:>12} {:>10} {:>24} {:>14}",
        "particles", "live", "simulate ms", "draw ms", "total ms", "ns / particle"
    );
    for r in &rows {
        println!(
            "{:>10} {:>9} {:>12.2} {:>10.2} {:>24} {:>14.1}",
            r.particles,
            r.live,
            r.simulate_ms,
            r.draw_ms,
            r.total_ms.show(2),
            r.total_ms.median * 1e6 / r.particles as f64
        );
    }
    let n = pow2(args.depth_map_size, "--depth-map-size")?;
    let file = read(&args.depth_map_file)?;
    let maps = snowdrift::bench::scaling_depth_maps(
        gpu,
        &file,
        "statue",
        n,
        &args.depth_map_counts,
        args.frames,
        (FILL_SECONDS, MAX_WARMUP),
    )?;
    println!(
        "\nscaling against depth maps: {}, one step (wall clock, to completion) at {n} \
         particles with the statue's collider keeping its first k maps (0: no collider), \
         median (min-max) of {} steps:",
        args.depth_map_file.display(),
        args.frames
    );
    println!(
        "{:>10} {:>9} {:>24} {:>18}",
        "maps", "live", "step ms", "ns / particle"
    );
    for r in &maps {
        println!(
            "{:>10} {:>9} {:>24} {:>18.2}",
            r.depth_maps,
            r.live,
            r.total_ms.show(3),
            r.total_ms.median * 1e6 / r.particles as f64
        );
    }
    rows.extend(maps);
    Ok((rows, largest))
}

#[derive(Serialize)]
struct PassJson<'a> {
    effect: &'a str,
    particles: u32,
    live: u32,
    pass: &'a str,
    ms: f64,
    wall_ms: f64,
    spread: PassSpread,
}

#[derive(Serialize)]
struct PassSpread {
    ms: [f64; 2],
    wall_ms: [f64; 2],
}

#[derive(Serialize)]
struct PaperJson<'a> {
    config: &'a str,
    particles: u32,
    fps: f64,
    paper_fps: f64,
    adapter: &'a str,
    frame: &'a str,
    live: u32,
    ms: f64,
    spread: [f64; 2],
}

#[derive(Serialize)]
struct ScalingJson<'a> {
    against: &'a str,
    effect: &'a str,
    particles: u32,
    live: u32,
    depth_maps: u32,
    simulate_ms: f64,
    draw_ms: f64,
    total_ms: f64,
    spread: [f64; 2],
}

#[derive(Serialize)]
struct LargestJson {
    particles: u64,
    limit: &'static str,
}

/// The `"passes"`, `"paper"`, `"scaling"` and (when measured)
/// `"largest_capacity"` sections, flattened into the report.
#[derive(Serialize)]
pub(super) struct JsonSections<'a> {
    passes: Vec<PassJson<'a>>,
    paper: Vec<PaperJson<'a>>,
    scaling: Vec<ScalingJson<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    largest_capacity: Option<LargestJson>,
}

pub(super) fn json_sections<'a>(
    passes: &'a [PassRow],
    paper: &'a [PaperRow],
    scaling: &'a [ScalingRow],
    largest: Option<(u64, &'static str)>,
) -> JsonSections<'a> {
    JsonSections {
        passes: passes
            .iter()
            .map(|p| PassJson {
                effect: &p.effect,
                particles: p.particles,
                live: p.live,
                pass: &p.pass,
                ms: p.ms.median,
                wall_ms: p.wall_ms.median,
                spread: PassSpread {
                    ms: range(&p.ms),
                    wall_ms: range(&p.wall_ms),
                },
            })
            .collect(),
        paper: paper
            .iter()
            .map(|p| PaperJson {
                config: &p.config,
                particles: p.particles,
                fps: p.fps,
                paper_fps: p.paper_fps,
                adapter: &p.adapter,
                frame: &p.frame,
                live: p.live,
                ms: p.ms.median,
                spread: range(&p.ms),
            })
            .collect(),
        scaling: scaling
            .iter()
            .map(|s| ScalingJson {
                against: &s.against,
                effect: &s.effect,
                particles: s.particles,
                live: s.live,
                depth_maps: s.depth_maps,
                simulate_ms: s.simulate_ms,
                draw_ms: s.draw_ms,
                total_ms: s.total_ms.median,
                spread: range(&s.total_ms),
            })
            .collect(),
        largest_capacity: largest.map(|(particles, limit)| LargestJson { particles, limit }),
    }
}

/// The Markdown sections of the three tables.
pub(super) fn markdown_sections(
    o: &mut String,
    passes: &[PassRow],
    paper: &[PaperRow],
    scaling: &[ScalingRow],
    largest: Option<(u64, &'static str)>,
    plot: &Path,
) {
    if !paper.is_empty() {
        o.push_str(
            "## The paper's table\n\nKolb, Latta, Rezk-Salama 2004 on a GeForce FX 5900 XT, \
             beside ours (effects in `benches/effects/`): whole frames (births, simulation, \
             collisions, sort, drawing, to completion), filled to capacity first; median \
             (min-max).\n\n| config | particles | frame | ms | fps | paper fps | adapter |\n\
             |---|---:|---|---:|---:|---:|---|\n",
        );
        for p in paper {
            let _ = writeln!(
                o,
                "| {} | {} | {} | {} | {:.1} | {:.0} | {} |",
                p.config,
                p.particles,
                p.frame,
                p.ms.show(2),
                p.fps,
                p.paper_fps,
                p.adapter
            );
        }
        o.push('\n');
    }
    if !passes.is_empty() {
        o.push_str(
            "## GPU time per pass\n\nTimestamp queries around each pass of a whole frame (each \
             dispatch in a compute pass of its own; the sort's reset and network between two \
             empty passes that write a timestamp each; the draw between timestamps submitted \
             before and after it), and the same passes on the CPU's clock (`wall clock ms`: \
             each pass submitted alone and waited for, so a submission's overhead is in it). \
             `lookup <collider>`: the collider's lookup and response are \
             inlined in the update pass, so this is the update with the collider minus the \
             update of the same effect without it, frame by frame (those particles move \
             differently). `frame (wall clock)`: the whole frame on the CPU's clock. Median \
             (min-max), ms. On a CPU adapter (lavapipe) compute timestamps do not bracket the \
             work (they are taken when the rasteriser flushes), so the compute spans read far \
             too low there (an update of 2^16 particles at 0.02 ms would be 3 G updates/s; the \
             throughput table measures about 50 M/s): trust the wall clock on lavapipe, the \
             timestamps on a real GPU.\n\n| effect | particles | live | pass | timestamps ms \
             | wall clock ms |\n|---|---:|---:|---|---:|---:|\n",
        );
        for p in passes {
            let _ = writeln!(
                o,
                "| {} | {} | {} | {} | {} | {} |",
                p.effect,
                p.particles,
                p.live,
                p.pass,
                p.ms.show(3),
                p.wall_ms.show(3)
            );
        }
        o.push('\n');
    }
    if !scaling.is_empty() {
        o.push_str("## Scaling\n\n");
        if let Some((n, limit)) = largest {
            let _ = writeln!(
                o,
                "The adapter's `{limit}` allows the fountain (32 bytes a particle) at most {n} \
                 particles per state buffer; the largest size measured is the last row.\n"
            );
        }
        if plot.as_os_str() != "-" {
            let name = plot.file_name().and_then(|n| n.to_str()).unwrap_or("");
            let _ = writeln!(o, "![scaling]({name})\n");
        }
        o.push_str(
            "Against particles: `pipelines/fountain.ron`, whole frames at 640x360 by the splat.\n\n\
             | particles | live | simulate ms | draw ms | total ms | ns / particle |\n\
             |---:|---:|---:|---:|---:|---:|\n",
        );
        for r in scaling.iter().filter(|r| r.against == "particles") {
            let _ = writeln!(
                o,
                "| {} | {} | {:.2} | {:.2} | {} | {:.1} |",
                r.particles,
                r.live,
                r.simulate_ms,
                r.draw_ms,
                r.total_ms.show(2),
                r.total_ms.median * 1e6 / r.particles as f64
            );
        }
        o.push_str(
            "\nAgainst depth maps: `benches/effects/depth_maps.ron`, one step (wall clock, to \
             completion) with the statue's collider keeping its first k maps (16-bit front/back, 128^2; 0: \
             no collider).\n\n| maps | particles | live | step ms | ns / particle |\n\
             |---:|---:|---:|---:|---:|\n",
        );
        for r in scaling.iter().filter(|r| r.against == "depth maps") {
            let _ = writeln!(
                o,
                "| {} | {} | {} | {} | {:.2} |",
                r.depth_maps,
                r.particles,
                r.live,
                r.total_ms.show(3),
                r.total_ms.median * 1e6 / r.particles as f64
            );
        }
        o.push('\n');
    }
}
