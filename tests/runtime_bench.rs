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

#[test]
fn the_frame_table_is_written_as_json_and_markdown() {
    let dir = std::env::temp_dir().join(format!("snowdrift-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let (json, md) = (dir.join("bench.json"), dir.join("BENCHMARKS.md"));
    let out = Command::new(env!("CARGO_BIN_EXE_snowdrift"))
        .args([
            "bench",
            "--tables",
            "frames",
            "--frame-sizes",
            "10",
            "--frames",
            "1",
        ])
        .args(["--size", "64x36", "--json"])
        .arg(&json)
        .arg("--markdown")
        .arg(&md)
        .output()
        .expect("the binary runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&json).expect("the JSON was written");
    for key in [
        "\"adapter\"",
        "\"frames\"",
        "\"simulate_ms\"",
        "\"sort_ms\"",
        "\"draw_ms\"",
        "\"total_ms\"",
        "\"copy_ms\"",
        "\"path\": \"splat\"",
        "\"path\": \"quads\"",
        "\"effect\": \"snow\"",
        "\"blend\": \"Alpha\"",
    ] {
        assert!(text.contains(key), "{key} missing from {text}");
    }
    // One row per effect, size and path: fountain by both paths, snow
    // (alpha) by the quads only.
    assert_eq!(text.matches("\"particles\": 1024").count(), 3, "{text}");
    let md = std::fs::read_to_string(&md).expect("the Markdown was written");
    assert!(md.contains("| fountain | 1024 |"), "{md}");
    assert!(md.contains("adapter:"), "{md}");
    let _ = std::fs::remove_dir_all(&dir);
}
