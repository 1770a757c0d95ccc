//! A successful run prints no line that begins with `error:`, even where
//! the environment has no XDG_RUNTIME_DIR (Mesa's window-system code
//! complains then unless the binary provides one).

mod common;

use common::cli::{Run, command};

#[test]
fn a_run_without_xdg_runtime_dir_prints_no_error_lines() {
    let out: Run = command()
        .args(["run", "pipelines/fountain.ron", "--frames", "3"])
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .expect("the binary runs")
        .into();
    let stderr = &out.stderr;
    assert!(out.ok(), "the run failed:\n{stderr}");
    let errors: Vec<&str> = stderr
        .lines()
        .filter(|l| l.trim_start().starts_with("error:"))
        .collect();
    assert!(errors.is_empty(), "error lines on stderr:\n{stderr}");
    // The run did happen: its summary line is there.
    assert!(stderr.contains("fountain: 3 frames"), "{stderr}");
}
