//! The `snowdrift` command line: check, build, run and bench effects.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    cli::main()
}
