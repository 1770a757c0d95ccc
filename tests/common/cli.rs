//! Running the `snowdrift` binary from a test.

use std::ffi::OsStr;
use std::process::Command;

/// What a run of the binary left: its exit code and its output.
#[derive(Debug)]
pub struct Run {
    /// `None` when a signal ended it.
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
}

impl Run {
    /// Exit code 0.
    pub fn ok(&self) -> bool {
        self.code == Some(0)
    }
}

impl From<std::process::Output> for Run {
    fn from(out: std::process::Output) -> Run {
        Run {
            code: out.status.code(),
            stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        }
    }
}

/// The binary, in the crate's root (where `pipelines/` and `tests/` are),
/// for a caller that sets more (environment, pipes) before running it.
pub fn command() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_snowdrift"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// Runs the binary with `args` in the crate's root and waits for it.
pub fn snowdrift<I, S>(args: I) -> Run
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    command()
        .args(args)
        .output()
        .expect("the snowdrift binary runs")
        .into()
}
