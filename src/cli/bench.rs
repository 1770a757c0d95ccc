//! `snowdrift bench`: the throughput table, the allocator comparison and
//! the frame table (simulate / sort / draw per effect, size and draw path);
//! `--json PATH` writes every figure printed, and the tables are written to
//! `docs/BENCHMARKS.md` (`--markdown`).

use std::path::PathBuf;

use glam::Vec3;
use snowdrift::bench::{
    CompileRow, CpuRow, FrameCost, FrameEffect, FrameRow, PaperRow, PassRow, ScalingRow, SortRow,
    Spread, Throughput,
};
use snowdrift::render::{DrawPath, DrawPaths, TileForm};
use snowdrift::runtime::{Backend, Gpu};

mod report;
mod tables;

use report::{json, markdown};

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
          default_values = ["pipelines/fountain.ron", "pipelines/snow.ron",
                            "benches/effects/snow_weighted.ron"])]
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
    #[arg(long, value_enum, value_delimiter = ',', default_values = ["quads", "splat", "tiles"])]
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
    /// Effects of the per-pass table.
    #[arg(long, value_delimiter = ',',
          default_values = ["pipelines/fountain.ron", "benches/effects/paper_b.ron",
                            "benches/effects/paper_fountain.ron"])]
    pass_effects: Vec<PathBuf>,
    /// The tile compositor's form in the per-pass table and the frame
    /// table's `tiles` (`auto`: the one `run` picks for the adapter); the
    /// paper's table draws configuration B in each form unless one is
    /// given.
    #[arg(long, value_enum, default_value_t = TileFormArg::Auto)]
    tile_form: TileFormArg,
    /// Capacity of the per-pass table as a power of two (0 to 30).
    #[arg(long, default_value_t = 18, value_parser = clap::value_parser!(u32).range(0..=30))]
    pass_size: u32,
    /// Where the paper's configurations are (`paper_a.ron`, `paper_b.ron`,
    /// `paper_fountain.ron`).
    #[arg(long, default_value = "benches/effects")]
    paper_dir: PathBuf,
    /// Run the paper's configurations at 2^N particles instead of theirs
    /// (quick runs and tests only: the table then is not the paper's).
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=30))]
    paper_size: Option<u32>,
    /// Capacities of the particle scaling table as powers of two (each 0
    /// to 30; at most what the adapter's buffer limits allow).
    #[arg(long, value_delimiter = ',', default_values_t = [14, 16, 18, 20, 22],
          value_parser = clap::value_parser!(u32).range(0..=30))]
    scaling_sizes: Vec<u32>,
    /// Numbers of depth maps of the depth-map scaling table.
    #[arg(long, value_delimiter = ',', default_values_t = [0, 1, 2, 4, 8])]
    depth_map_counts: Vec<u32>,
    /// Capacity of the depth-map scaling table as a power of two (0 to 30).
    #[arg(long, default_value_t = 18, value_parser = clap::value_parser!(u32).range(0..=30))]
    depth_map_size: u32,
    /// The effect of the depth-map scaling table (its `statue` collider's
    /// maps listed one a line).
    #[arg(long, default_value = "benches/effects/depth_maps.ron")]
    depth_map_file: PathBuf,
    /// Particle counts of the neighbour-grid table, as powers of two.
    #[arg(long, value_delimiter = ',', default_values_t = [16, 18, 20])]
    neighbor_sizes: Vec<u32>,
    /// Where the scaling plot is written (`-` for nowhere).
    #[arg(long, default_value = "docs/scaling.png")]
    plot: PathBuf,
    /// Tables to run.
    #[arg(long, value_enum, value_delimiter = ',',
          default_values = ["throughput", "cpu", "allocators", "frames", "sort", "compile",
                            "passes", "paper", "scaling", "events", "neighbors"])]
    tables: Vec<Table>,
    /// A line the Markdown report says about the machine (e.g. that its
    /// cores were shared with other work while it ran).
    #[arg(long)]
    note: Option<String>,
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
    /// The tiles in the form `run` picks for the adapter.
    Tiles,
    /// The tiles, composited in batches staged in workgroup memory.
    TilesStaged,
    /// The tiles, one invocation walking each tile's list.
    TilesDirect,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(super) enum TileFormArg {
    /// Direct on a CPU adapter, staged on a GPU.
    Auto,
    /// Batches staged in workgroup memory (16x16 tiles).
    Staged,
    /// One invocation walks each tile's list (4x4 tiles).
    Direct,
}

impl From<TileFormArg> for TileForm {
    fn from(f: TileFormArg) -> TileForm {
        match f {
            TileFormArg::Auto => TileForm::Auto,
            TileFormArg::Staged => TileForm::Staged,
            TileFormArg::Direct => TileForm::Direct,
        }
    }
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
    /// Time per pass of a whole frame, from timestamp queries and the CPU clock.
    Passes,
    /// The paper's configurations beside its figures.
    Paper,
    /// Cost per frame against particle count and depth maps, and a plot.
    Scaling,
    /// A step whose 2^16 deaths each give 8 children on the GPU, beside
    /// the same births from a CPU emitter.
    Events,
    /// The neighbour grid's build and sums at scale, beside the same on
    /// the CPU (rayon).
    Neighbors,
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
    passes: Vec<PassRow>,
    paper: Vec<PaperRow>,
    scaling: Vec<ScalingRow>,
    events: Vec<snowdrift::bench::EventRow>,
    neighbors: Vec<snowdrift::bench::NeighborRow>,
    /// The largest capacity the adapter allows the fountain, and the limit.
    largest: Option<(u64, &'static str)>,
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
            "{:>10} {:>14} {:>14} {:>14} {:>10} {:>22} {:>10} {:>12}",
            "particles",
            "generated/s",
            "hand/s",
            "copy/s",
            "gen/hand",
            "per batch",
            "gen/copy",
            "max diff"
        );
    }
    for r in &rows {
        println!(
            "{:>10} {:>12.1} M {:>12.1} M {:>12.1} M {:>10.2} {:>22} {:>10.2} {:>12.1e}",
            r.particles,
            r.generated / 1e6,
            r.handwritten / 1e6,
            r.copy / 1e6,
            r.generated / r.handwritten,
            r.ratio.show(3),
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
    if args.tables.contains(&Table::Passes) {
        report.passes = tables::pass_table(&gpu, args, (width, height))?;
    }
    if args.tables.contains(&Table::Paper) {
        report.paper = tables::paper_table(&gpu, args, (width, height))?;
    }
    if args.tables.contains(&Table::Events) {
        report.events = snowdrift::bench::events_table(&gpu)?;
        println!(
            "\nevents: {} deaths a step, {} children each; median ms per step of both systems:",
            snowdrift::bench::events::DEATHS,
            snowdrift::bench::events::CHILDREN
        );
        for r in &report.events {
            println!("{:>32}: {:8.3} ms per step", r.case, r.ms);
        }
    }
    if args.tables.contains(&Table::Neighbors) {
        if let Some(k) = args.neighbor_sizes.iter().find(|k| **k > 24) {
            return Err(format!("--neighbor-sizes: 2^{k} is past the table's 2^24"));
        }
        report.neighbors = snowdrift::bench::neighbors_table(&gpu, &args.neighbor_sizes, 5)?;
        println!(
            "\nneighbour grid: median ms per step (grid passes, neighbour pass, whole step; CPU rayon step):"
        );
        for r in &report.neighbors {
            println!(
                "{:>9} particles, {:5.1} neighbours: grid {:8.2}, sums {:8.2}, step {:8.2}; CPU {:8.2}",
                r.particles,
                r.neighbours,
                r.grid_ms.median,
                r.sums_ms.median,
                r.step_ms.median,
                r.cpu_ms.median
            );
        }
    }
    if args.tables.contains(&Table::Scaling) {
        let (rows, largest) = tables::scaling_table(&gpu, args, (width, height))?;
        report.scaling = rows;
        report.largest = Some(largest);
        if args.plot.as_os_str() != "-" {
            tables::plot(&report.scaling, &args.plot, &report.adapter)?;
            println!("wrote {}", args.plot.display());
        }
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
         capacity (births at capacity / {FILL_SECONDS} s, until 98% live and births run again after the first deaths, or {MAX_WARMUP} steps); \
         copy = a plain copy of the particle state buffer; sort = the sort alone as in the sort \
         table (0: unsorted; a sorted step includes its sort):",
        size.0, size.1, args.frames
    );
    println!(
        "{:>10} {:>9} {:>9} {:>8} {:>6} {:>11} {:>8} {:>9} {:>10} {:>9} {:>9}",
        "effect",
        "particles",
        "live",
        "blend",
        "path",
        "simulate ms",
        "sort ms",
        "draw ms",
        "total ms",
        "app ms",
        "copy ms"
    );
    let paths: Vec<DrawPaths> = args
        .paths
        .iter()
        .map(|p| match p {
            PathArg::Quads => DrawPath::Quads.into(),
            PathArg::Splat => DrawPath::Splat.into(),
            PathArg::Tiles => {
                DrawPaths::from(DrawPath::Tiles).with_tile_form(args.tile_form.into())
            }
            PathArg::TilesStaged => {
                DrawPaths::from(DrawPath::Tiles).with_tile_form(TileForm::Staged)
            }
            PathArg::TilesDirect => {
                DrawPaths::from(DrawPath::Tiles).with_tile_form(TileForm::Direct)
            }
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
                "{:>10} {:>9} {:>9} {:>8} {:>6} {:>11.2} {:>8.2} {:>9.2} {:>10.2} {:>9.2} {:>9.2}",
                f.effect,
                f.particles,
                f.live,
                f.blend,
                f.path,
                f.simulate_ms,
                f.sort_ms,
                f.draw_ms,
                f.total_ms,
                f.app_ms,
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
        "\ncompile time, RON text to validated WGSL (this binary's build), and the part of it \
         spent in naga's parse + validation; median (min-max) of {}:",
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
