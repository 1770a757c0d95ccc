//! `snowdrift bench`: the throughput table, the allocator comparison and
//! the frame table (simulate / sort / draw per effect, size and draw path);
//! `--json PATH` writes every figure printed, and the tables are written to
//! `docs/BENCHMARKS.md` (`--markdown`).

use std::fmt::Write as _;
use std::path::PathBuf;

use glam::Vec3;
use snowdrift::bench::{
    CompileRow, CpuRow, FrameCost, FrameEffect, FrameRow, SortRow, Spread, Throughput,
};
use snowdrift::render::DrawPath;
use snowdrift::runtime::{Backend, Gpu};

#[derive(clap::Args)]
pub struct BenchArgs {
    /// The fountain effect the hand-written kernel mirrors.
    #[arg(long, default_value = "pipelines/fountain.ron")]
    file: PathBuf,
    /// Particle counts as powers of two (each 0 to 30).
    #[arg(long, value_delimiter = ',', default_values_t = [16, 18, 20],
          value_parser = clap::value_parser!(u32).range(0..=30))]
    sizes: Vec<u32>,
    /// Updates per timed batch (at least 1).
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..))]
    steps: u32,
    /// Batches per measurement, interleaved (the median is reported; at least 1).
    #[arg(long, default_value_t = 9, value_parser = clap::value_parser!(u32).range(1..))]
    batches: u32,
    /// Capacity for the allocator comparison (at least 1).
    #[arg(long, default_value_t = 1 << 20, value_parser = clap::value_parser!(u32).range(1..))]
    alloc_capacity: u32,
    /// Births per second for the allocator comparison.
    #[arg(long, default_value_t = 240000.0)]
    alloc_rate: f32,
    #[arg(long, value_enum, default_value_t = Backend::Vulkan)]
    backend: Backend,
    /// Effects of the frame table.
    #[arg(long, value_delimiter = ',',
          default_values = ["pipelines/fountain.ron", "pipelines/snow.ron"])]
    frame_effects: Vec<PathBuf>,
    /// Capacities of the frame table as powers of two (each 0 to 30).
    #[arg(long, value_delimiter = ',', default_values_t = [16, 18, 20],
          value_parser = clap::value_parser!(u32).range(0..=30))]
    frame_sizes: Vec<u32>,
    /// Frames timed per row (the median is reported; at least 1).
    #[arg(long, default_value_t = 7, value_parser = clap::value_parser!(u32).range(1..))]
    frames: u32,
    /// The frame table's picture size.
    #[arg(long, default_value = "640x360")]
    size: String,
    /// Draw paths of the frame table (each effect gets those it has).
    #[arg(long, value_enum, value_delimiter = ',', default_values = ["quads", "splat"])]
    paths: Vec<PathArg>,
    /// The sorted effect of the sort table (its capacity is overridden).
    #[arg(long, default_value = "pipelines/snow.ron")]
    sort_file: PathBuf,
    /// Sizes of the sort table as powers of two (each 1 to 30).
    #[arg(long, value_delimiter = ',', default_values_t = [16, 18, 20],
          value_parser = clap::value_parser!(u32).range(1..=30))]
    sort_sizes: Vec<u32>,
    /// Effects of the compile table.
    #[arg(long, value_delimiter = ',',
          default_values = ["pipelines/fireworks.ron", "pipelines/fountain.ron",
                            "pipelines/snow.ron", "pipelines/sparks_stateless.ron"])]
    compile_effects: Vec<PathBuf>,
    /// Tables to run.
    #[arg(long, value_enum, value_delimiter = ',',
          default_values = ["throughput", "cpu", "allocators", "frames", "sort", "compile"])]
    tables: Vec<Table>,
    /// Also write every figure printed as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Where the tables are written as Markdown (`-` for nowhere).
    #[arg(long, default_value = "docs/BENCHMARKS.md")]
    markdown: PathBuf,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum PathArg {
    Quads,
    Splat,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Table {
    Throughput,
    /// The fountain's update as a multi-threaded CPU loop beside the GPU.
    Cpu,
    Allocators,
    Frames,
    /// The sort alone per frame beside the step of the same effect.
    Sort,
    /// RON text to validated WGSL per effect, and naga's share.
    Compile,
}

/// Everything measured, for the JSON and Markdown reports.
#[derive(Default)]
struct Report {
    adapter: String,
    throughput: Vec<Throughput>,
    allocators: Vec<FrameCost>,
    frames: Vec<FrameRow>,
    sort: Vec<SortRow>,
    cpu: Vec<CpuRow>,
    compile: Vec<CompileRow>,
}

pub fn run(args: &BenchArgs) -> bool {
    match run_inner(args) {
        Ok(()) => true,
        Err(e) => {
            eprintln!("{}: error: {e}", args.file.display());
            false
        }
    }
}

fn run_inner(args: &BenchArgs) -> Result<(), String> {
    let file = snowdrift::SourceFile::read(&args.file)
        .map_err(|e| format!("cannot read the file: {e}"))?;
    let (width, height) = snowdrift::render::camera::parse_size(&args.size)?;
    let gpu = Gpu::headless(args.backend).map_err(|e| e.to_string())?;
    println!("adapter: {}", gpu.adapter_name());
    let mut report = Report {
        adapter: gpu.adapter_name(),
        ..Default::default()
    };
    let sizes = args
        .sizes
        .iter()
        .map(|&log2| {
            1u32.checked_shl(log2)
                .ok_or_else(|| format!("--sizes {log2}: 2^{log2} particles do not fit in 32 bits"))
        })
        .collect::<Result<Vec<u32>, String>>()?;
    let rows = if args.tables.contains(&Table::Throughput) {
        snowdrift::bench::throughput(&gpu, &file, &sizes, args.steps, args.batches)?
    } else {
        Vec::new()
    };
    if let Some(r) = rows.first() {
        println!();
        println!(
            "update throughput, {} ({} bytes read + written per particle per step), {} steps per batch, median of {}:",
            args.file.display(),
            r.bytes_per_update,
            args.steps,
            args.batches
        );
    }
    if !rows.is_empty() {
        println!(
            "{:>10} {:>14} {:>14} {:>14} {:>10} {:>10} {:>12}",
            "particles", "generated/s", "hand/s", "copy/s", "gen/hand", "gen/copy", "max diff"
        );
    }
    for r in &rows {
        println!(
            "{:>10} {:>12.1} M {:>12.1} M {:>12.1} M {:>10.2} {:>10.2} {:>12.1e}",
            r.particles,
            r.generated / 1e6,
            r.handwritten / 1e6,
            r.copy / 1e6,
            r.generated / r.handwritten,
            r.generated / r.copy,
            r.max_difference
        );
    }
    for r in &rows {
        let gbs = |x: f64| x * r.bytes_per_update as f64 / 1e9;
        println!(
            "{:>10} particles: generated {:.1} GB/s, copy {:.1} GB/s",
            r.particles,
            gbs(r.generated),
            gbs(r.copy)
        );
    }
    report.throughput = rows;
    if args.tables.contains(&Table::Cpu) {
        report.cpu = cpu_table(&gpu, &file, &sizes, args)?;
    }
    let warmup = 240;
    let frames = 120;
    let costs = if args.tables.contains(&Table::Allocators) {
        snowdrift::bench::allocators(
            &gpu,
            &file,
            args.alloc_capacity,
            args.alloc_rate,
            warmup,
            frames,
        )?
    } else {
        Vec::new()
    };
    if !costs.is_empty() {
        println!(
            "\nwhole frames (births, update, readback) at {:.0} births/s ({:.0} per frame), capacity {}, after {warmup} frames of warm-up, mean of {frames}:",
            args.alloc_rate,
            args.alloc_rate / 60.0,
            args.alloc_capacity
        );
    }
    for c in &costs {
        println!(
            "{:>12}: {:8.3} ms per frame, {} live",
            c.allocator, c.ms_per_frame, c.live
        );
    }
    report.allocators = costs;
    if args.tables.contains(&Table::Frames) {
        report.frames = frame_table(&gpu, args, (width, height))?;
    }
    if args.tables.contains(&Table::Sort) {
        report.sort = sort_table(&gpu, args)?;
    }
    if args.tables.contains(&Table::Compile) {
        report.compile = compile_table(args)?;
    }
    if let Some(path) = &args.json {
        snowdrift::io::write_atomic(path, json(&report).as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        println!("\nwrote {}", path.display());
    }
    if args.markdown.as_os_str() != "-" {
        if let Some(dir) = args.markdown.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        }
        snowdrift::io::write_atomic(&args.markdown, markdown(&report, args).as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", args.markdown.display()))?;
        println!("wrote {}", args.markdown.display());
    }
    Ok(())
}

/// The camera the frame table draws a shipped effect with (the golden
/// images'); other effects are framed.
fn view_of(name: &str) -> Option<(Vec3, Vec3)> {
    match name {
        "fountain" => Some((Vec3::new(0.0, 2.5, 7.0), Vec3::new(0.0, 1.4, 0.0))),
        "snow" => Some((Vec3::new(0.0, 4.5, 9.0), Vec3::new(0.0, 1.8, 0.0))),
        _ => None,
    }
}

/// Seconds in which births fill the capacity: shorter than the shipped
/// effects' shortest lifetimes (fountain 3 s, snow 6 s).
const FILL_SECONDS: f32 = 2.5;
/// Warm-up steps at most (10 s at 60 steps/s).
const MAX_WARMUP: u32 = 600;

fn frame_table(gpu: &Gpu, args: &BenchArgs, size: (u32, u32)) -> Result<Vec<FrameRow>, String> {
    let sizes = args
        .frame_sizes
        .iter()
        .map(|&log2| {
            1u32.checked_shl(log2).ok_or_else(|| {
                format!("--frame-sizes {log2}: 2^{log2} particles do not fit in 32 bits")
            })
        })
        .collect::<Result<Vec<u32>, String>>()?;
    println!(
        "\nwhole frames at {}x{}: one step, the draw (colliders + sprites, no readback), both to \
         completion, and step + draw back to back; median of {} frames after filling the \
         capacity (births at capacity / {FILL_SECONDS} s, until 98% live or {MAX_WARMUP} steps); \
         copy = a plain copy of the particle state buffer; sort = the sort alone as in the sort \
         table (0: unsorted; a sorted step includes its sort):",
        size.0, size.1, args.frames
    );
    println!(
        "{:>10} {:>9} {:>9} {:>8} {:>6} {:>11} {:>8} {:>9} {:>10} {:>9}",
        "effect",
        "particles",
        "live",
        "blend",
        "path",
        "simulate ms",
        "sort ms",
        "draw ms",
        "total ms",
        "copy ms"
    );
    let paths: Vec<DrawPath> = args
        .paths
        .iter()
        .map(|p| match p {
            PathArg::Quads => DrawPath::Quads,
            PathArg::Splat => DrawPath::Splat,
        })
        .collect();
    let mut rows = Vec::new();
    for path in &args.frame_effects {
        let file = snowdrift::SourceFile::read(path)
            .map_err(|e| format!("{}: cannot read the file: {e}", path.display()))?;
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
        let fx = FrameEffect {
            file: &file,
            view: view_of(stem),
        };
        let r = snowdrift::bench::frames(
            gpu,
            &fx,
            &sizes,
            size,
            FILL_SECONDS,
            MAX_WARMUP,
            args.frames,
            &paths,
        )?;
        for f in &r {
            println!(
                "{:>10} {:>9} {:>9} {:>8} {:>6} {:>11.2} {:>8.2} {:>9.2} {:>10.2} {:>9.2}",
                f.effect,
                f.particles,
                f.live,
                f.blend,
                f.path,
                f.simulate_ms,
                f.sort_ms,
                f.draw_ms,
                f.total_ms,
                f.copy_ms
            );
        }
        rows.extend(r);
    }
    Ok(rows)
}

fn cpu_table(
    gpu: &Gpu,
    file: &snowdrift::SourceFile,
    sizes: &[u32],
    args: &BenchArgs,
) -> Result<Vec<CpuRow>, String> {
    let rows = snowdrift::bench::cpu_baseline(gpu, file, sizes, args.steps, args.batches)?;
    println!(
        "\nthe fountain's update as a multi-threaded CPU loop (glam + rayon, in place) beside the \
         generated GPU update, {} steps per batch, median (min-max) of {} interleaved batches, \
         M updates/s:",
        args.steps, args.batches
    );
    println!(
        "{:>10} {:>26} {:>26} {:>8} {:>8} {:>10}",
        "particles", "CPU", "GPU", "GPU/CPU", "threads", "max diff"
    );
    for r in &rows {
        let m = |s: &Spread| Spread {
            median: s.median / 1e6,
            min: s.min / 1e6,
            max: s.max / 1e6,
        };
        println!(
            "{:>10} {:>26} {:>26} {:>8.2} {:>8} {:>10.1e}",
            r.particles,
            m(&r.cpu_updates_per_s).show(1),
            m(&r.gpu_updates_per_s).show(1),
            r.gpu_updates_per_s.median / r.cpu_updates_per_s.median,
            r.threads,
            r.max_difference
        );
    }
    Ok(rows)
}

fn sort_table(gpu: &Gpu, args: &BenchArgs) -> Result<Vec<SortRow>, String> {
    use snowdrift::sort::Mode;
    let file = snowdrift::SourceFile::read(&args.sort_file)
        .map_err(|e| format!("{}: cannot read the file: {e}", args.sort_file.display()))?;
    let sizes: Vec<u32> = args.sort_sizes.iter().map(|&k| 1u32 << k).collect();
    let rows = snowdrift::bench::sort_table(
        gpu,
        &file,
        &sizes,
        &[
            Mode::Full,
            Mode::Amortised {
                passes_per_frame: 4,
            },
        ],
        args.batches,
        (FILL_SECONDS, MAX_WARMUP),
    )?;
    println!(
        "\nthe sort per frame alone on random keys (a batch: one cycle of the network, the mean \
         per frame) beside one step of {} with its sort removed, filled at that capacity; median \
         (min-max) of {} interleaved batches:",
        args.sort_file.display(),
        args.batches
    );
    println!(
        "{:>9} {:>13} {:>7} {:>11} {:>7} {:>11} {:>22} {:>22} {:>9}",
        "particles",
        "mode",
        "passes",
        "per frame",
        "cycle",
        "dispatches",
        "sort ms",
        "simulate ms",
        "live"
    );
    for r in &rows {
        println!(
            "{:>9} {:>13} {:>7} {:>11.1} {:>7} {:>11.1} {:>22} {:>22} {:>9}",
            r.particles,
            r.mode,
            r.passes,
            r.passes_per_frame,
            r.frames_per_cycle,
            r.dispatches,
            r.sort_ms.show(2),
            r.simulate_ms.show(2),
            r.live
        );
    }
    Ok(rows)
}

fn compile_table(args: &BenchArgs) -> Result<Vec<CompileRow>, String> {
    let files = args
        .compile_effects
        .iter()
        .map(|p| {
            snowdrift::SourceFile::read(p)
                .map_err(|e| format!("{}: cannot read the file: {e}", p.display()))
        })
        .collect::<Result<Vec<_>, String>>()?;
    let rows = snowdrift::bench::compile_table(&files, args.batches)?;
    println!(
        "\ncompile time, RON text to validated WGSL (this binary's build), and naga's parse + \
         validation of the generated modules timed again; median (min-max) of {}:",
        args.batches
    );
    println!(
        "{:>18} {:>8} {:>24} {:>24} {:>11}",
        "effect", "modules", "total ms", "naga ms", "naga share"
    );
    for r in &rows {
        println!(
            "{:>18} {:>8} {:>24} {:>24} {:>10.0}%",
            r.effect,
            r.modules,
            r.total_ms.show(2),
            r.naga_ms.show(2),
            r.naga_share * 100.0
        );
    }
    Ok(rows)
}

fn json_str(s: &str) -> String {
    let mut o = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(o, "\\u{:04x}", c as u32);
            }
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

/// A finite number, or `null`.
fn json_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "null".into()
    }
}

fn json(r: &Report) -> String {
    let mut o = String::from("{\n");
    let _ = writeln!(o, "  \"adapter\": {},", json_str(&r.adapter));
    let rows = |items: Vec<String>| {
        if items.is_empty() {
            "[]".to_string()
        } else {
            format!("[\n    {}\n  ]", items.join(",\n    "))
        }
    };
    let t: Vec<String> = r
        .throughput
        .iter()
        .map(|t| {
            format!(
                "{{\"particles\": {}, \"bytes_per_update\": {}, \"generated_per_s\": {}, \
                 \"handwritten_per_s\": {}, \"copy_per_s\": {}, \"max_difference\": {}}}",
                t.particles,
                t.bytes_per_update,
                json_num(t.generated),
                json_num(t.handwritten),
                json_num(t.copy),
                json_num(t.max_difference as f64)
            )
        })
        .collect();
    let _ = writeln!(o, "  \"throughput\": {},", rows(t));
    let a: Vec<String> = r
        .allocators
        .iter()
        .map(|c| {
            format!(
                "{{\"allocator\": {}, \"births_per_second\": {}, \"capacity\": {}, \"live\": {}, \
                 \"ms_per_frame\": {}}}",
                json_str(c.allocator),
                json_num(c.births_per_second as f64),
                c.capacity,
                c.live,
                json_num(c.ms_per_frame)
            )
        })
        .collect();
    let _ = writeln!(o, "  \"allocators\": {},", rows(a));
    let f: Vec<String> = r
        .frames
        .iter()
        .map(|f| {
            format!(
                "{{\"effect\": {}, \"particles\": {}, \"live\": {}, \"width\": {}, \"height\": {}, \
                 \"blend\": {}, \"path\": {}, \"simulate_ms\": {}, \"sort_ms\": {}, \"draw_ms\": {}, \
                 \"total_ms\": {}, \"copy_ms\": {}, \"warmup_steps\": {}}}",
                json_str(&f.effect),
                f.particles,
                f.live,
                f.width,
                f.height,
                json_str(&f.blend),
                json_str(&f.path),
                json_num(f.simulate_ms),
                json_num(f.sort_ms),
                json_num(f.draw_ms),
                json_num(f.total_ms),
                json_num(f.copy_ms),
                f.warmup_steps
            )
        })
        .collect();
    let _ = writeln!(o, "  \"frames\": {},", rows(f));
    let s: Vec<String> = r
        .sort
        .iter()
        .map(|s| {
            format!(
                "{{\"particles\": {}, \"mode\": {}, \"passes\": {}, \"passes_per_frame\": {}, \
                 \"frames_per_cycle\": {}, \"dispatches\": {}, \"fused\": {}, \"live\": {}, \
                 \"sort_ms\": {}, \"simulate_ms\": {}, \"spread\": {{\"sort_ms\": [{}, {}], \
                 \"simulate_ms\": [{}, {}]}}}}",
                s.particles,
                json_str(&s.mode),
                s.passes,
                json_num(s.passes_per_frame),
                s.frames_per_cycle,
                json_num(s.dispatches),
                s.fused,
                s.live,
                json_num(s.sort_ms.median),
                json_num(s.simulate_ms.median),
                json_num(s.sort_ms.min),
                json_num(s.sort_ms.max),
                json_num(s.simulate_ms.min),
                json_num(s.simulate_ms.max)
            )
        })
        .collect();
    let _ = writeln!(o, "  \"sort\": {},", rows(s));
    let c: Vec<String> = r
        .cpu
        .iter()
        .map(|c| {
            format!(
                "{{\"particles\": {}, \"cpu_updates_per_s\": {}, \"gpu_updates_per_s\": {}, \
                 \"threads\": {}, \"max_difference\": {}, \"spread\": {{\"cpu_updates_per_s\": \
                 [{}, {}], \"gpu_updates_per_s\": [{}, {}]}}}}",
                c.particles,
                json_num(c.cpu_updates_per_s.median),
                json_num(c.gpu_updates_per_s.median),
                c.threads,
                json_num(c.max_difference as f64),
                json_num(c.cpu_updates_per_s.min),
                json_num(c.cpu_updates_per_s.max),
                json_num(c.gpu_updates_per_s.min),
                json_num(c.gpu_updates_per_s.max)
            )
        })
        .collect();
    let _ = writeln!(o, "  \"cpu_baseline\": {},", rows(c));
    let k: Vec<String> = r
        .compile
        .iter()
        .map(|k| {
            format!(
                "{{\"effect\": {}, \"modules\": {}, \"total_ms\": {}, \"naga_ms\": {}, \
                 \"naga_share\": {}, \"spread\": {{\"total_ms\": [{}, {}], \"naga_ms\": [{}, {}]}}}}",
                json_str(&k.effect),
                k.modules,
                json_num(k.total_ms.median),
                json_num(k.naga_ms.median),
                json_num(k.naga_share),
                json_num(k.total_ms.min),
                json_num(k.total_ms.max),
                json_num(k.naga_ms.min),
                json_num(k.naga_ms.max)
            )
        })
        .collect();
    let _ = writeln!(o, "  \"compile\": {}", rows(k));
    o.push_str("}\n");
    o
}

fn markdown(r: &Report, args: &BenchArgs) -> String {
    let mut o = String::from("# Benchmarks\n\n");
    let _ = writeln!(
        o,
        "Written by `snowdrift bench` (do not edit by hand; rerun it).\n\n\
         - adapter: {}\n- date: {}\n- command: `snowdrift {}`\n",
        r.adapter,
        today(),
        std::env::args().skip(1).collect::<Vec<_>>().join(" ")
    );
    if !r.frames.is_empty() {
        let _ = writeln!(
            o,
            "## Whole frames\n\n{} frames per row, median; simulate = one step to completion, \
             draw = colliders and sprites to completion (no readback), total = step and draw \
             back to back; copy = a plain copy of the particle state buffer on the same adapter. \
             Capacity filled first (births at capacity / {FILL_SECONDS} s until 98% live, at \
             most {MAX_WARMUP} steps). `sort` = the sort alone in the effect's mode, as in the sort table (0: not sorted; a sorted effect's simulate includes its sort). Draw paths: \
             `quads` (instanced quads through the rasteriser) and `splat` (compute splat of \
             sprites up to 1.5 px radius, quads for larger; additive only).\n",
            args.frames
        );
        o.push_str(
            "| effect | particles | live | size | blend | path | simulate ms | sort ms | draw ms | total ms | copy ms |\n\
             |---|---:|---:|---|---|---|---:|---:|---:|---:|---:|\n",
        );
        for f in &r.frames {
            let _ = writeln!(
                o,
                "| {} | {} | {} | {}x{} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
                f.effect,
                f.particles,
                f.live,
                f.width,
                f.height,
                f.blend,
                f.path,
                f.simulate_ms,
                f.sort_ms,
                f.draw_ms,
                f.total_ms,
                f.copy_ms
            );
        }
        o.push('\n');
    }
    if !r.throughput.is_empty() {
        o.push_str(
            "## Update throughput\n\n| particles | generated M/s | hand-written M/s | copy M/s |\n\
             |---:|---:|---:|---:|\n",
        );
        for t in &r.throughput {
            let _ = writeln!(
                o,
                "| {} | {:.1} | {:.1} | {:.1} |",
                t.particles,
                t.generated / 1e6,
                t.handwritten / 1e6,
                t.copy / 1e6
            );
        }
        o.push('\n');
    }
    if !r.cpu.is_empty() {
        o.push_str(
            "## CPU baseline (the fountain's update, glam + rayon)\n\nM updates/s, median (min-max) \
             of interleaved batches.\n\n| particles | CPU | GPU | GPU/CPU | threads |\n|---:|---:|---:|---:|---:|\n",
        );
        for c in &r.cpu {
            let m = |s: &Spread| Spread {
                median: s.median / 1e6,
                min: s.min / 1e6,
                max: s.max / 1e6,
            };
            let _ = writeln!(
                o,
                "| {} | {} | {} | {:.2} | {} |",
                c.particles,
                m(&c.cpu_updates_per_s).show(1),
                m(&c.gpu_updates_per_s).show(1),
                c.gpu_updates_per_s.median / c.cpu_updates_per_s.median,
                c.threads
            );
        }
        o.push('\n');
    }
    if !r.sort.is_empty() {
        o.push_str(
            "## Sort per frame beside the step\n\nThe sort alone on random keys (a batch: one cycle \
             of the network, mean per frame) and one step of the same effect with its sort removed, \
             filled at that capacity; median (min-max) of interleaved batches. See \
             [sorting.md](sorting.md).\n\n| particles | mode | passes | per frame | cycle (frames) | \
             dispatches | sort ms | simulate ms |\n|---:|---|---:|---:|---:|---:|---:|---:|\n",
        );
        for s in &r.sort {
            let _ = writeln!(
                o,
                "| {} | {} | {} | {:.1} | {} | {:.1} | {} | {} |",
                s.particles,
                s.mode,
                s.passes,
                s.passes_per_frame,
                s.frames_per_cycle,
                s.dispatches,
                s.sort_ms.show(2),
                s.simulate_ms.show(2)
            );
        }
        o.push('\n');
    }
    if !r.compile.is_empty() {
        o.push_str(
            "## Compile time (RON text to validated WGSL)\n\nnaga = parse + validation of the \
             generated modules timed again; median (min-max).\n\n| effect | modules | total ms | \
             naga ms | naga share |\n|---|---:|---:|---:|---:|\n",
        );
        for k in &r.compile {
            let _ = writeln!(
                o,
                "| {} | {} | {} | {} | {:.0}% |",
                k.effect,
                k.modules,
                k.total_ms.show(2),
                k.naga_ms.show(2),
                k.naga_share * 100.0
            );
        }
        o.push('\n');
    }
    if !r.allocators.is_empty() {
        o.push_str("## Allocators (whole simulation frames)\n\n| allocator | births/s | capacity | live | ms per frame |\n|---|---:|---:|---:|---:|\n");
        for c in &r.allocators {
            let _ = writeln!(
                o,
                "| {} | {:.0} | {} | {} | {:.3} |",
                c.allocator, c.births_per_second, c.capacity, c.live, c.ms_per_frame
            );
        }
        o.push('\n');
    }
    o
}

/// Today's date (UTC), from the system clock.
fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    // Civil from days (Howard Hinnant's algorithm).
    let z = secs.div_euclid(86400) + 719468;
    let era = z.div_euclid(146097);
    let doe = z - era * 146097;
    let yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + if m <= 2 { 1 } else { 0 };
    format!("{y:04}-{m:02}-{d:02}")
}
