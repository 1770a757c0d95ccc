//! `snowdrift run FILE ...`: simulate headless.

use std::io::IsTerminal as _;
use std::path::PathBuf;

use snowdrift::io::write_atomic;
use snowdrift::runtime::{Backend, Gpu, Simulation, schedule};

#[derive(clap::Args)]
pub struct RunArgs {
    /// The effect file (`pipelines/*.ron`).
    file: PathBuf,
    /// Steps to simulate.
    #[arg(long, default_value_t = 600)]
    frames: u32,
    /// Seconds per step (default: the effect's time_step).
    #[arg(long)]
    dt: Option<f32>,
    /// Random seed (default: the effect's seed).
    #[arg(long)]
    seed: Option<u32>,
    /// Set a parameter: NAME=VALUE or NAME=X,Y,Z. Repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
    /// Write the live particles at the end as CSV.
    #[arg(long)]
    dump: Option<PathBuf>,
    /// Print per-frame live, spawned, died and dropped counts.
    #[arg(long)]
    stats: bool,
    /// Print the commands of the first frames.
    #[arg(long)]
    print_schedule: bool,
    /// Graphics API to use.
    #[arg(long, value_enum, default_value_t = Backend::Vulkan)]
    backend: Backend,
    /// Say which adapter runs the effect.
    #[arg(short, long)]
    verbose: bool,
    #[command(flatten)]
    render: super::render::RenderArgs,
}

pub fn run(args: &RunArgs) -> bool {
    match run_inner(args) {
        Ok(()) => true,
        Err(e) => {
            eprintln!("{}: error: {e}", args.file.display());
            false
        }
    }
}

/// `name=1.5` or `name=0.5,0,0.2`.
fn parse_set(s: &str) -> Result<(String, Vec<f32>), String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("`--set {s}`: write NAME=VALUE, e.g. `--set wind=0.5,0,0.2`"))?;
    let values = value
        .split(',')
        .map(|v| {
            v.trim()
                .parse::<f32>()
                .map_err(|_| format!("`--set {s}`: `{v}` is not a number"))
        })
        .collect::<Result<Vec<f32>, String>>()?;
    Ok((name.trim().to_string(), values))
}

fn run_inner(args: &RunArgs) -> Result<(), String> {
    let Some((_, compilation)) = super::compile_file(&args.file) else {
        return Err("the effect has errors (see above)".into());
    };
    let mut compiled = compilation.compiled;
    if let Some(seed) = args.seed {
        compiled = compiled.with_seed(seed);
    }
    let dt = args.dt.unwrap_or(compiled.desc.time_step);
    if !(dt.is_finite() && dt > 0.0) {
        return Err(format!(
            "--dt must be a positive number of seconds, got {dt}"
        ));
    }
    let sets = args
        .set
        .iter()
        .map(|s| parse_set(s))
        .collect::<Result<Vec<_>, String>>()?;
    let gpu = Gpu::headless(args.backend).map_err(|e| e.to_string())?;
    if args.verbose {
        eprintln!("adapter: {}", gpu.adapter_name());
    }
    let mut sim = Simulation::new(&gpu, &compiled).map_err(|e| e.to_string())?;
    for (name, values) in &sets {
        sim.set_param(name, values).map_err(|e| e.to_string())?;
    }
    let mut recorder =
        super::render::Recorder::new(&args.render, &gpu, &compiled, &sets, args.frames, dt)?;
    let bar = (std::io::stderr().is_terminal() && args.frames > 1).then(|| {
        let b = indicatif::ProgressBar::new(args.frames as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} frames {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let start = std::time::Instant::now();
    for frame in 0..args.frames {
        sim.step(dt).map_err(|e| e.to_string())?;
        if let Some(r) = &mut recorder {
            r.after_step(frame, &mut sim)?;
        }
        if args.print_schedule && frame < 2 {
            println!("frame {frame}:");
            print!("{}", schedule::render(sim.last_plan()));
            if frame == 1 {
                println!("(later frames repeat this shape)");
            }
        }
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    let stats = sim.finish().map_err(|e| e.to_string())?.to_vec();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let elapsed = start.elapsed();
    if let Some(r) = recorder {
        r.finish()?;
    }
    if args.stats {
        println!("frame,live,spawned,died,dropped");
        for s in &stats {
            println!(
                "{},{},{},{},{}",
                s.step, s.live, s.spawned, s.died, s.dropped
            );
        }
    }
    if let Some(path) = &args.dump {
        let particles = sim.particles().map_err(|e| e.to_string())?;
        write_atomic(path, particles.to_csv().as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        eprintln!("wrote {} particles to {}", particles.len(), path.display());
    }
    let last = stats.last().copied().unwrap_or_default();
    eprintln!(
        "{}: {} frames of {:.4} s in {:.2} s on {}; {} live",
        compiled.desc.effect,
        args.frames,
        dt,
        elapsed.as_secs_f64(),
        gpu.adapter_name(),
        last.live
    );
    Ok(())
}
