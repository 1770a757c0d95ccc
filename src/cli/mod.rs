//! Argument parsing and the subcommands. Each command returns an exit code:
//! 0 on success, 1 when an effect or a run failed (diagnostics on stderr).

mod bench;
mod build;
mod check;
mod run;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use snowdrift::codegen::targets::Target;
use snowdrift::runtime::Backend;

#[derive(Parser)]
#[command(
    name = "snowdrift",
    version,
    about = "Compile and run GPU particle effects written as RON graphs"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Check effect files; print a summary line per valid effect.
    Check {
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Write each pass's validated shader and the pass description.
    Build {
        file: PathBuf,
        /// Directory for the outputs (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Shading languages to write (default: wgsl). Repeatable.
        #[arg(long = "target", value_enum)]
        targets: Vec<Target>,
    },
    /// Simulate an effect headless.
    Run {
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
    },
    /// Measure update throughput (generated vs hand-written kernel vs a
    /// plain copy) and the allocators' frame cost.
    Bench {
        /// The fountain effect the hand-written kernel mirrors.
        #[arg(long, default_value = "pipelines/fountain.ron")]
        file: PathBuf,
        /// Particle counts as powers of two.
        #[arg(long, value_delimiter = ',', default_values_t = [16, 18, 20])]
        sizes: Vec<u32>,
        /// Updates per timed batch.
        #[arg(long, default_value_t = 40)]
        steps: u32,
        /// Batches per measurement (the median is reported).
        #[arg(long, default_value_t = 3)]
        batches: u32,
        /// Capacity for the allocator comparison.
        #[arg(long, default_value_t = 1 << 20)]
        alloc_capacity: u32,
        /// Births per second for the allocator comparison.
        #[arg(long, default_value_t = 240000.0)]
        alloc_rate: f32,
        #[arg(long, value_enum, default_value_t = Backend::Vulkan)]
        backend: Backend,
    },
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let ok = match cli.command {
        Command::Check { files } => check::run(&files),
        Command::Build { file, out, targets } => build::run(&file, &out, &targets),
        Command::Run {
            file,
            frames,
            dt,
            seed,
            set,
            dump,
            stats,
            print_schedule,
            backend,
            verbose,
        } => run::run(&run::RunArgs {
            file,
            frames,
            dt,
            seed,
            set,
            dump,
            stats,
            print_schedule,
            backend,
            verbose,
        }),
        Command::Bench {
            file,
            sizes,
            steps,
            batches,
            alloc_capacity,
            alloc_rate,
            backend,
        } => bench::run(&bench::BenchArgs {
            file,
            sizes,
            steps,
            batches,
            alloc_capacity,
            alloc_rate,
            backend,
        }),
    };
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// Reads and compiles a file, printing diagnostics; `None` on failure.
fn compile_file(path: &std::path::Path) -> Option<(snowdrift::SourceFile, snowdrift::Compilation)> {
    let file = match snowdrift::SourceFile::read(path) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("{}: error: cannot read the file: {e}", path.display());
            return None;
        }
    };
    match snowdrift::compile(&file) {
        Ok(c) => {
            eprint!("{}", snowdrift::diag::render_all(&c.warnings, &file));
            Some((file, c))
        }
        Err(diags) => {
            eprint!("{}", snowdrift::diag::render_all(&diags, &file));
            None
        }
    }
}
