//! A successful run prints no line that begins with `error:`, even where
//! the environment has no XDG_RUNTIME_DIR (Mesa's window-system code
//! complains then unless the binary provides one).

use std::process::Command;

#[test]
fn a_run_without_xdg_runtime_dir_prints_no_error_lines() {
    let out = Command::new(env!("CARGO_BIN_EXE_snowdrift"))
        .args(["run", "pipelines/fountain.ron", "--frames", "3"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .expect("the binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "the run failed:\n{stderr}");
    let errors: Vec<&str> = stderr
        .lines()
        .filter(|l| l.trim_start().starts_with("error:"))
        .collect();
    assert!(errors.is_empty(), "error lines on stderr:\n{stderr}");
    // The run did happen: its summary line is there.
    assert!(stderr.contains("fountain: 3 frames"), "{stderr}");
}
