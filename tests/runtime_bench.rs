//! `snowdrift bench` refuses what it cannot measure or compare, with a
//! clear error instead of a panic.

mod common;

use std::process::Command;

use common::gpu;
use snowdrift::SourceFile;

fn file(name: &str) -> SourceFile {
    SourceFile::read(format!("pipelines/{name}.ron").as_ref()).expect("readable")
}

#[test]
fn the_hand_written_kernel_is_compared_only_with_the_fountain() {
    let err = snowdrift::bench::throughput(gpu(), &file("snow"), &[1024], 1, 1)
        .expect_err("snow's update is not the fountain's");
    assert!(err.contains("mirrors pipelines/fountain.ron"), "{err}");
    let rows = snowdrift::bench::throughput(gpu(), &file("fountain"), &[1024], 1, 1)
        .expect("the fountain is what the kernel mirrors");
    assert_eq!(rows.len(), 1);
    assert!(rows[0].max_difference < 1e-5, "{:?}", rows[0]);
}

#[test]
fn zero_batches_is_an_error_not_a_panic() {
    let err = snowdrift::bench::throughput(gpu(), &file("fountain"), &[1024], 1, 0)
        .expect_err("nothing to take the median of");
    assert!(err.contains("at least one batch"), "{err}");
}

fn bench(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_snowdrift"))
        .arg("bench")
        .args(args)
        .output()
        .expect("the binary runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_bench_flags_are_clear_errors() {
    for (args, says) in [
        (&["--sizes", "32"][..], "32"),
        (&["--batches", "0"][..], "0"),
        (&["--steps", "0"][..], "0"),
    ] {
        let (ok, stderr) = bench(args);
        assert!(!ok, "{args:?} must fail");
        assert!(stderr.contains("error"), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}
