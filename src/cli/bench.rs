//! `snowdrift bench`: the throughput table and the allocator comparison.

use std::path::PathBuf;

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
    let gpu = Gpu::headless(args.backend).map_err(|e| e.to_string())?;
    println!("adapter: {}", gpu.adapter_name());
    let sizes = args
        .sizes
        .iter()
        .map(|&log2| {
            1u32.checked_shl(log2)
                .ok_or_else(|| format!("--sizes {log2}: 2^{log2} particles do not fit in 32 bits"))
        })
        .collect::<Result<Vec<u32>, String>>()?;
    let rows = snowdrift::bench::throughput(&gpu, &file, &sizes, args.steps, args.batches)?;
    if let Some(r) = rows.first() {
        println!(
            "\nupdate throughput, {} ({} bytes read + written per particle per step), {} steps per batch, median of {}:",
            args.file.display(),
            r.bytes_per_update,
            args.steps,
            args.batches
        );
    }
    println!(
        "{:>10} {:>14} {:>14} {:>14} {:>10} {:>10} {:>12}",
        "particles", "generated/s", "hand/s", "copy/s", "gen/hand", "gen/copy", "max diff"
    );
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
    let warmup = 240;
    let frames = 120;
    let costs = snowdrift::bench::allocators(
        &gpu,
        &file,
        args.alloc_capacity,
        args.alloc_rate,
        warmup,
        frames,
    )?;
    println!(
        "\nwhole frames (births, update, readback) at {:.0} births/s ({:.0} per frame), capacity {}, after {warmup} frames of warm-up, mean of {frames}:",
        args.alloc_rate,
        args.alloc_rate / 60.0,
        args.alloc_capacity
    );
    for c in &costs {
        println!(
            "{:>12}: {:8.3} ms per frame, {} live",
            c.allocator, c.ms_per_frame, c.live
        );
    }
    Ok(())
}
