//! `snowdrift bench`: the throughput table and the allocator comparison.

use std::path::PathBuf;

use snowdrift::runtime::{Backend, Gpu};

pub struct BenchArgs {
    pub file: PathBuf,
    pub sizes: Vec<u32>,
    pub steps: u32,
    pub batches: u32,
    pub alloc_capacity: u32,
    pub alloc_rate: f32,
    pub backend: Backend,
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
    let sizes: Vec<u32> = args.sizes.iter().map(|log2| 1u32 << log2).collect();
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
