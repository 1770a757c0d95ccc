//! The `snowdrift` command line: check, build, run and bench effects.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    // Before any thread exists: setting the environment is only sound then.
    quiet_window_system();
    cli::main()
}

/// Mesa's window-system code prints `error: XDG_RUNTIME_DIR is invalid or
/// not set in the environment.` twice whenever an instance is created
/// without a valid runtime directory (containers, CI, ssh), even headless.
/// When it is unset or not a directory, point it at a private (0700)
/// directory of ours under the temp directory, so a successful run prints
/// no line that starts with `error:`.
fn quiet_window_system() {
    #[cfg(unix)]
    {
        use std::os::unix::fs::{DirBuilderExt as _, MetadataExt as _, PermissionsExt as _};
        let valid = std::env::var_os("XDG_RUNTIME_DIR")
            .filter(|d| !d.is_empty())
            .is_some_and(|d| std::path::Path::new(&d).is_dir());
        if valid {
            return;
        }
        // Our uid, without libc: the owner of our own /proc entry.
        let Ok(uid) = std::fs::metadata("/proc/self").map(|m| m.uid()) else {
            return;
        };
        let dir = std::env::temp_dir().join(format!("snowdrift-runtime-{uid}"));
        let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
        // Only a directory that is ours and private (another user could
        // have made it first).
        let private = std::fs::symlink_metadata(&dir)
            .is_ok_and(|m| m.is_dir() && m.uid() == uid && m.permissions().mode() & 0o777 == 0o700);
        if private {
            // SAFETY: called first thing in `main`, before any thread.
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
        }
    }
}
