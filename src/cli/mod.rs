//! Argument parsing and the subcommands. Each command returns an exit code:
//! 0 on success, 1 when an effect or a run failed (diagnostics on stderr).

mod bake;
mod bench;
mod build;
mod check;
mod interrupt;
mod motion;
mod render;
mod run;
#[cfg(feature = "window")]
mod view;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use snowdrift::codegen::targets::Target;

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
// Parsed once per run: the size of `bench`'s many flags does not matter.
#[allow(clippy::large_enum_variant)]
enum Command {
    /// Check effect files; print a summary line per valid effect.
    Check {
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Write each pass's validated shader and the pass description, or
    /// (`--check DIR`) compare them with DIR: a unified diff of each file
    /// that differs, exit 1 if any does; `--bless` then rewrites DIR.
    #[command(group(clap::ArgGroup::new("dest").required(true).args(["out", "check"])))]
    Build {
        file: PathBuf,
        /// Directory for the outputs (created if missing).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Compare what would be written with this directory instead.
        #[arg(long, value_name = "DIR")]
        check: Option<PathBuf>,
        /// With `--check`: write what differs, add what is missing and
        /// remove this effect's files that build no longer writes.
        #[arg(long, requires = "check")]
        bless: bool,
        /// Shading languages to write (default: wgsl). Repeatable.
        #[arg(long = "target", value_enum)]
        targets: Vec<Target>,
    },
    /// Simulate an effect headless.
    Run(run::RunArgs),
    /// Bake every depth map of the effect's mesh colliders and write each
    /// layer as PNG pictures (depth as grey, normals as colour).
    Bake {
        file: PathBuf,
        /// Directory for the pictures (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Graphics API to use.
        #[arg(long, value_enum, default_value_t = snowdrift::runtime::Backend::Vulkan)]
        backend: snowdrift::runtime::Backend,
    },
    /// Measure update throughput (generated vs hand-written kernel vs a
    /// plain copy) and the allocators' frame cost.
    Bench(bench::BenchArgs),
    /// Show an effect live in a window; reload it when the file changes.
    /// Drag to orbit, scroll to zoom, double-click to reset; space pauses,
    /// R restarts, S saves a screenshot, Esc quits.
    #[cfg(feature = "window")]
    View(view::ViewArgs),
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let ok = match cli.command {
        Command::Check { files } => check::run(&files),
        Command::Build {
            file,
            out,
            check,
            bless,
            targets,
        } => {
            // clap's `dest` group lets exactly one of them through.
            match (out, check) {
                (Some(dir), None) => build::run(&file, &build::Dest::Out(dir), &targets),
                (None, Some(dir)) => {
                    build::run(&file, &build::Dest::Check { dir, bless }, &targets)
                }
                _ => {
                    eprintln!("error: give one of --out DIR and --check DIR");
                    false
                }
            }
        }
        Command::Run(args) => run::run(&args),
        Command::Bake { file, out, backend } => bake::run(&file, &out, backend),
        Command::Bench(args) => bench::run(&args),
        #[cfg(feature = "window")]
        Command::View(args) => view::run(&args),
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
