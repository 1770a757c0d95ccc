//! A long run of one effect with both allocators, checked as it goes (see
//! `check.rs` for the properties): no NaN or infinity, no leaked slot, a
//! bounded live count, and the same particles from the CPU heap and the
//! GPU free list at the end.
//!
//! `cargo run --example long_run -- [--file pipelines/fountain.ron]
//!     [--steps 100000] [--capacity 65536] [--check-every 10000]
//!     [--max-lifetime 4.0] [--set NAME=VALUE]
//!     [--allocator CpuHeap|GpuFreeList|both] [--dump FILE]`
//! `cargo run --example long_run -- --compare A B`
//!
//! Both allocators run one after the other and their particles are
//! compared; or one allocator per process (`--allocator`, `--dump`), in
//! parallel, and `--compare` the two dumps after.
//!
//! `--max-lifetime` is the longest lifetime the effect's emitters give
//! (fountain: `Uniform(3.0, 4.0)`), for the bound on the live count.
//!
//! The suite runs a shorter version (`tests/long_run.rs`). Exit code 1 and
//! the failed property on stderr when a check fails.

#[path = "check.rs"]
mod check;

use std::process::ExitCode;

use snowdrift::Overrides;
use snowdrift::effect::Allocator;
use snowdrift::runtime::{Backend, Gpu, Simulation};

struct Args {
    file: String,
    steps: u32,
    capacity: Option<u32>,
    check_every: u32,
    max_lifetime: f32,
    set: Vec<(String, Vec<f32>)>,
    allocators: Vec<Allocator>,
    dump: Option<String>,
    compare: Option<(String, String)>,
}

fn args() -> Result<Args, String> {
    let mut a = Args {
        file: "pipelines/fountain.ron".into(),
        steps: 100_000,
        capacity: None,
        check_every: 10_000,
        max_lifetime: 4.0,
        set: Vec::new(),
        allocators: vec![Allocator::CpuHeap, Allocator::GpuFreeList],
        dump: None,
        compare: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        let number = |v: String| v.parse::<u32>().map_err(|e| format!("{flag} {v}: {e}"));
        match flag.as_str() {
            "--file" => a.file = value()?,
            "--steps" => a.steps = number(value()?)?.max(1),
            "--capacity" => a.capacity = Some(number(value()?)?),
            "--check-every" => a.check_every = number(value()?)?.max(1),
            "--max-lifetime" => {
                let v = value()?;
                a.max_lifetime = v.parse().map_err(|e| format!("--max-lifetime {v}: {e}"))?;
            }
            "--set" => {
                let v = value()?;
                let (name, vals) = v.split_once('=').ok_or("--set takes NAME=VALUE")?;
                let vals = vals
                    .split(',')
                    .map(|x| {
                        x.trim()
                            .parse::<f32>()
                            .map_err(|e| format!("--set {v}: {e}"))
                    })
                    .collect::<Result<Vec<f32>, String>>()?;
                if vals.iter().any(|x| !x.is_finite()) {
                    return Err(format!("--set {v}: not a finite number"));
                }
                a.set.push((name.to_string(), vals));
            }
            "--allocator" => {
                a.allocators = match value()?.as_str() {
                    "CpuHeap" => vec![Allocator::CpuHeap],
                    "GpuFreeList" => vec![Allocator::GpuFreeList],
                    "both" => vec![Allocator::CpuHeap, Allocator::GpuFreeList],
                    v => return Err(format!("--allocator {v}: CpuHeap, GpuFreeList or both")),
                }
            }
            "--dump" => a.dump = Some(value()?),
            "--compare" => {
                let x = value()?;
                let y = it.next().ok_or("--compare needs two files")?;
                a.compare = Some((x, y));
            }
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    Ok(a)
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("long_run: error: {e}");
            ExitCode::from(1)
        }
    }
}

fn run() -> Result<(), String> {
    let a = args()?;
    if let Some((x, y)) = &a.compare {
        let (px, py) = (check::read_dump(x)?, check::read_dump(y)?);
        return report_same(&px, &py);
    }
    let file =
        snowdrift::SourceFile::read(a.file.as_ref()).map_err(|e| format!("{}: {e}", a.file))?;
    let gpu = Gpu::headless(Backend::Vulkan).map_err(|e| e.to_string())?;
    println!("adapter: {}", gpu.adapter_name());
    let mut runs = Vec::new();
    for &allocator in &a.allocators {
        let overrides = Overrides {
            allocator: Some(allocator),
            capacity: a.capacity,
            ..Default::default()
        };
        let compiled = snowdrift::compile_with(&file, &overrides)
            .map_err(|d| snowdrift::diag::render_all(&d, &file))?
            .compiled;
        let mut sim = Simulation::new(&gpu, &compiled).map_err(|e| e.to_string())?;
        for (name, v) in &a.set {
            sim.set_param(name, v).map_err(|e| e.to_string())?;
        }
        let bound = check::live_bound(&compiled, &a.set, a.max_lifetime)?;
        println!(
            "{:?}: {} steps at capacity {}, live bound {bound}",
            allocator,
            a.steps,
            compiled.capacity()
        );
        let dt = compiled.time_step;
        let r = check::run(&mut sim, a.steps, dt, a.check_every, bound, |k, r| {
            println!(
                "  step {k:>7}: live {:>6} (max {:>6}), free {:>6}, spawned {}, died {}, dropped {}, {:.0} s",
                r.final_live, r.max_live, r.free, r.spawned, r.died, r.dropped, r.seconds
            );
        })?;
        runs.push(r);
    }
    if let Some(path) = &a.dump {
        // One run: its particles, for `--compare` with the other's.
        let r = runs.last().ok_or("no run")?;
        check::write_dump(path, &r.particles)?;
        println!("wrote {} particles to {path}", r.final_live);
    }
    if let [heap, free] = &runs[..] {
        report_same(&heap.particles, &free.particles)?;
    }
    for r in &runs {
        println!(
            "{}: {} steps in {:.0} s ({:.2} ms/step), max live {}, final live {}, free {}, live + free = {} (capacity {}), spawned {}, died {}, dropped {}, {} checkpoints, no NaN or infinity",
            r.allocator,
            r.steps,
            r.seconds,
            r.seconds * 1e3 / r.steps as f64,
            r.max_live,
            r.final_live,
            r.free,
            r.final_live as u64 + r.free as u64,
            r.capacity,
            r.spawned,
            r.died,
            r.dropped,
            r.checkpoints
        );
    }
    Ok(())
}

fn report_same(
    a: &snowdrift::runtime::Particles,
    b: &snowdrift::runtime::Particles,
) -> Result<(), String> {
    let c = check::compare(a, b, 1e-5)?;
    println!(
        "same particles: {} and {} rows, {} identical bit for bit, largest relative difference {:.2e}",
        c.rows.0, c.rows.1, c.identical, c.max_rel_diff
    );
    Ok(())
}
