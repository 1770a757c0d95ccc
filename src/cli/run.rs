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
    /// Move an emitter while it runs: NAME=VX,VY,VZ (a straight line at
    /// that velocity) or NAME=circle:RADIUS,PERIOD (a horizontal circle
    /// starting where the file puts it). Repeatable.
    #[arg(long = "move", value_name = "NAME=PATH")]
    moves: Vec<String>,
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
    /// Test hook: destroy the device after this many steps, to exercise
    /// the device-lost path (what a driver reset or a removed GPU does).
    #[arg(long, hide = true, value_name = "N")]
    lose_device_after: Option<u32>,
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
    let dt = args.dt.unwrap_or(compiled.time_step);
    // The same range as the file's `time_step`: a longer step is not a
    // simulation any more (and 1e30 s would turn positions into infinity).
    if !(dt.is_finite() && dt > 0.0 && dt <= 1.0) {
        return Err(format!(
            "--dt must be a positive number of seconds, at most 1; got {dt}"
        ));
    }
    let sets = args
        .set
        .iter()
        .map(|s| parse_set(s))
        .collect::<Result<Vec<_>, String>>()?;
    super::interrupt::install();
    let gpu = Gpu::headless(args.backend).map_err(|e| e.to_string())?;
    // Every failure from here on may be the device going away: say so, and
    // that what was written is whole (each file is written atomically).
    let mut done = 0u32;
    simulate(args, &compiled, dt, &sets, &gpu, &mut done).map_err(|e| match gpu.lost() {
        Some(why) => format!(
            "the GPU device was lost after {done} steps ({why}); the run stopped, and every \
             file it wrote before is complete"
        ),
        None => e,
    })
}

fn simulate(
    args: &RunArgs,
    compiled: &snowdrift::Compiled,
    dt: f32,
    sets: &[(String, Vec<f32>)],
    gpu: &Gpu,
    done: &mut u32,
) -> Result<(), String> {
    if args.verbose {
        eprintln!("adapter: {}", gpu.adapter_name());
    }
    let mut sim = Simulation::new(gpu, compiled).map_err(|e| e.to_string())?;
    for (name, values) in sets {
        sim.set_param(name, values).map_err(|e| e.to_string())?;
    }
    let moves = args
        .moves
        .iter()
        .map(|s| super::motion::parse(s))
        .collect::<Result<Vec<_>, String>>()?;
    for (name, path) in &moves {
        // Unknown names fail before the first step.
        sim.set_emitter_transform(name, path.at(0.0))
            .map_err(|e| e.to_string())?;
    }
    let mut recorder =
        super::render::Recorder::new(&args.render, gpu, compiled, sets, args.frames, dt)?;
    // The sort's eye: --camera, else the pictures' camera, else the
    // effect's default (its `view`, or a point framing it).
    if let Some(c) = args.render.camera.as_deref() {
        let (eye, _) = snowdrift::render::camera::parse_camera(c)?;
        sim.set_camera(eye);
    } else if let Some(r) = &recorder {
        sim.set_camera(r.eye());
    }
    // Per system: the sortedness after each frame (sorted systems only).
    let mut sortedness: Vec<Vec<f64>> = vec![Vec::new(); sim.systems().len()];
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
        // Where each moved emitter is at the end of this step (a step
        // spreads its births from where the last one ended).
        for (name, path) in &moves {
            let t = (frame + 1) as f32 * dt;
            sim.set_emitter_transform(name, path.at(t))
                .map_err(|e| e.to_string())?;
        }
        sim.step(dt).map_err(|e| e.to_string())?;
        if let Some(r) = &mut recorder {
            r.after_step(frame, &mut sim)?;
        }
        if args.stats {
            for (sys, out) in sim.systems_mut().iter_mut().zip(&mut sortedness) {
                if let Some(v) = sys.sortedness().map_err(|e| e.to_string())? {
                    out.push(v);
                }
            }
        }
        if args.print_schedule && frame < 2 {
            println!("frame {frame}:");
            for sys in sim.systems() {
                if sim.systems().len() > 1 {
                    println!("system {}:", sys.name());
                }
                print!("{}", schedule::render(sys.last_plan()));
            }
            if frame == 1 {
                println!("(later frames repeat this shape)");
            }
        }
        if let Some(b) = &bar {
            b.inc(1);
        }
        *done = frame + 1;
        if args.lose_device_after == Some(*done) {
            gpu.device().destroy();
        }
        if super::interrupt::interrupted() {
            if let Some(b) = bar {
                b.abandon();
            }
            return Err(format!(
                "interrupted after {done} of {} steps; every file written so far is complete \
                 (the GIF and --dump are only written at the end)",
                args.frames
            ));
        }
    }
    sim.finish().map_err(|e| e.to_string())?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let elapsed = start.elapsed();
    if let Some(r) = recorder {
        r.finish()?;
    }
    if args.stats {
        print_stats(&sim, &sortedness);
    }
    if let Some(path) = &args.dump {
        // One file per system: at `path` in the one-system form, else
        // beside it with the system's name before the extension.
        let one = compiled.form == snowdrift::ir::Form::OneSystem;
        for sys in sim.systems_mut() {
            let particles = sys.particles().map_err(|e| e.to_string())?;
            let mut csv = particles.to_csv();
            if let Some(ranks) = sys.ranks(sys.draw_range()).map_err(|e| e.to_string())? {
                csv = with_rank_column(&csv, &ranks);
            }
            let file = if one {
                path.clone()
            } else {
                system_path(path, sys.name())
            };
            write_atomic(&file, csv.as_bytes())
                .map_err(|e| format!("cannot write {}: {e}", file.display()))?;
            eprintln!("wrote {} particles to {}", particles.len(), file.display());
        }
    }
    eprintln!(
        "{}: {} frames of {:.4} s in {:.2} s on {}; {} live",
        compiled.name,
        args.frames,
        dt,
        elapsed.as_secs_f64(),
        gpu.adapter_name(),
        sim.live()
    );
    Ok(())
}

/// `--stats`: a row per frame; in an effect with `systems`, a row per
/// system and frame with the system's name first, then a row per frame of
/// every system summed (`all`). `sortedness[i]` is system `i`'s after each
/// frame (empty when it is not sorted).
fn print_stats(sim: &Simulation, sortedness: &[Vec<f64>]) {
    let multi = sim.compiled().form == snowdrift::ir::Form::Systems;
    let sorted = sim.systems().iter().any(|s| s.is_sorted());
    // Effects with sub-emitters: their events and those dropped.
    let events = !sim.compiled().events.edges.is_empty();
    // The last column: the fraction of adjacent draw positions in
    // back-to-front order after the frame's sort (the row's system's).
    println!(
        "{}frame,live,spawned,died,dropped{}{}",
        if multi { "system," } else { "" },
        if events { ",events,events_dropped" } else { "" },
        if sorted { ",sortedness" } else { "" }
    );
    let row = |name: Option<&str>, s: &snowdrift::runtime::StepStats, sorted_v: Option<f64>| {
        if let Some(n) = name {
            print!("{n},");
        }
        print!(
            "{},{},{},{},{}",
            s.step, s.live, s.spawned, s.died, s.dropped
        );
        if events {
            print!(",{},{}", s.events, s.events_dropped);
        }
        match sorted_v {
            Some(v) => println!(",{v:.6}"),
            None if sorted => println!(","),
            None => println!(),
        }
    };
    for (sys, sort) in sim.systems().iter().zip(sortedness) {
        let stats = sys.stats();
        if let Some(s) = stats
            .iter()
            .find(|s| s.dropped == snowdrift::runtime::step::COUNT_PAST_RANGE)
        {
            eprintln!(
                "warning: system `{}`, from frame {}: more births were dropped a frame than a \
                 64-bit counter holds: `dropped` reads {} there, meaning at least that many \
                 (lower the rate)",
                sys.name(),
                s.step,
                s.dropped
            );
        }
        for s in stats {
            let name = multi.then(|| sys.name());
            row(name, s, sort.get(s.step as usize).copied());
        }
    }
    if multi {
        for s in &sim.totals() {
            row(Some("all"), s, None);
        }
    }
}

/// `dir/name.ext` as `dir/name.system.ext`.
fn system_path(path: &std::path::Path, system: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let name = match path.extension() {
        Some(ext) => format!("{stem}.{system}.{}", ext.to_string_lossy()),
        None => format!("{stem}.{system}"),
    };
    path.with_file_name(name)
}

/// The dump with a last column `rank`: the particle's place in draw order
/// (0 drawn first), from its slot (the first column).
fn with_rank_column(csv: &str, ranks: &[u32]) -> String {
    let mut out = String::with_capacity(csv.len() + csv.len() / 8);
    for (i, line) in csv.lines().enumerate() {
        out.push_str(line);
        if i == 0 {
            out.push_str(",rank\n");
            continue;
        }
        let slot = line.split(',').next().and_then(|s| s.parse::<usize>().ok());
        match slot.and_then(|s| ranks.get(s)) {
            Some(r) => out.push_str(&format!(",{r}\n")),
            None => out.push_str(",\n"),
        }
    }
    out
}
