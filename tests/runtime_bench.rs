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
    // One batch: the per-batch ratio is that batch's, the rates' ratio.
    let r = &rows[0];
    assert!(
        r.ratio.min == r.ratio.median && r.ratio.median == r.ratio.max,
        "{r:?}"
    );
    let rates = r.generated / r.handwritten;
    assert!((r.ratio.median - rates).abs() < 1e-9 * rates, "{r:?}");
}

#[test]
fn the_throughput_rows_are_in_the_json_under_the_issues_names() {
    let dir = std::env::temp_dir().join(format!("snowdrift-bench-thr-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let json = dir.join("bench.json");
    let out = Command::new(env!("CARGO_BIN_EXE_snowdrift"))
        .args(["bench", "--tables", "throughput", "--sizes", "10,11"])
        .args([
            "--steps",
            "2",
            "--batches",
            "3",
            "--markdown",
            "-",
            "--json",
        ])
        .arg(&json)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&json).expect("the JSON was written");
    assert_eq!(field(&text, "throughput", "particles"), [1024.0, 2048.0]);
    for key in ["generated", "handwritten", "copy", "ratio"] {
        let v = field(&text, "throughput", key);
        assert!(v.len() == 2 && v.iter().all(|&x| x > 0.0), "{key}: {text}");
    }
    let _ = std::fs::remove_dir_all(&dir);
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

#[test]
fn the_cpu_loop_matches_the_generated_update() {
    // 2 s of simulated time: drops rise, fall and bounce on the ground.
    let diff = snowdrift::bench::cpu_matches_gpu(gpu(), &file("fountain"), 4096, 120)
        .expect("the fountain compiles and runs");
    assert!(diff < 1e-3, "CPU and GPU differ by {diff}");
}

/// The rows of a JSON section (`"section": [` up to its closing `]`).
fn section<'a>(text: &'a str, section: &str) -> &'a str {
    let start = text
        .find(&format!("\"{section}\": ["))
        .unwrap_or_else(|| panic!("no {section} in {text}"));
    let body = &text[start..];
    &body[..body.find("\n  ]").unwrap_or(body.len())]
}

/// The numbers after `"key": ` in each row of the JSON's section `name`.
fn field(text: &str, name: &str, key: &str) -> Vec<f64> {
    section(text, name)
        .lines()
        .filter_map(|l| {
            let at = l.find(&format!("\"{key}\": "))? + key.len() + 4;
            let rest = &l[at..];
            let end = rest.find([',', '}']).unwrap_or(rest.len());
            rest[..end].trim().parse().ok()
        })
        .collect()
}

#[test]
fn the_sort_cpu_and_compile_rows_are_in_the_json() {
    let dir = std::env::temp_dir().join(format!("snowdrift-bench-sort-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let json = dir.join("bench.json");
    let out = Command::new(env!("CARGO_BIN_EXE_snowdrift"))
        .args([
            "bench",
            "--tables",
            "sort,cpu,compile",
            "--sort-sizes",
            "10",
        ])
        .args([
            "--sizes",
            "10",
            "--steps",
            "2",
            "--batches",
            "2",
            "--markdown",
            "-",
        ])
        .arg("--json")
        .arg(&json)
        .output()
        .expect("the binary runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&json).expect("the JSON was written");
    // The sort: 2^10 keys, full and amortised(4); 10 * 11 / 2 passes.
    assert!(text.contains("\"mode\": \"full\""), "{text}");
    assert!(text.contains("\"mode\": \"amortised(4)\""), "{text}");
    assert_eq!(
        field(&text, "sort", "particles"),
        [1024.0, 1024.0],
        "{text}"
    );
    assert_eq!(field(&text, "sort", "passes"), [55.0, 55.0], "{text}");
    let per_frame = field(&text, "sort", "passes_per_frame");
    assert_eq!(per_frame[0], 55.0, "{text}");
    assert!(per_frame[1] > 0.0 && per_frame[1] <= 4.0, "{text}");
    assert_eq!(
        field(&text, "sort", "frames_per_cycle"),
        [1.0, 14.0],
        "{text}"
    );
    for key in ["dispatches", "sort_ms", "simulate_ms"] {
        let v = field(&text, "sort", key);
        assert_eq!(v.len(), 2, "{key}: {text}");
        assert!(v.iter().all(|&x| x > 0.0 && x.is_finite()), "{key}: {text}");
    }
    // The CPU baseline: both rates, and the two agree.
    for key in ["cpu_updates_per_s", "gpu_updates_per_s", "threads"] {
        let v = field(&text, "cpu_baseline", key);
        assert!(v.len() == 1 && v[0] > 0.0, "{key}: {text}");
    }
    assert!(
        field(&text, "cpu_baseline", "max_difference")[0] < 1e-3,
        "{text}"
    );
    // Compile time: every shipped effect, naga's time measured inside the
    // same compile, so a share of the whole and never more.
    assert_eq!(field(&text, "compile", "total_ms").len(), 4, "{text}");
    for share in field(&text, "compile", "naga_share") {
        assert!(share > 0.0 && share <= 1.0, "{share}: {text}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_pass_paper_and_scaling_rows_are_in_the_json() {
    let dir = std::env::temp_dir().join(format!("snowdrift-bench-pass-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let (json, md, png) = (
        dir.join("bench.json"),
        dir.join("BENCHMARKS.md"),
        dir.join("scaling.png"),
    );
    let out = Command::new(env!("CARGO_BIN_EXE_snowdrift"))
        .args(["bench", "--tables", "passes,paper,scaling"])
        .args(["--pass-effects", "benches/effects/paper_b.ron"])
        .args(["--pass-size", "10", "--paper-size", "10"])
        .args(["--scaling-sizes", "10,11", "--depth-map-size", "10"])
        .args([
            "--depth-map-counts",
            "0,1,2",
            "--frames",
            "2",
            "--size",
            "64x36",
        ])
        .arg("--json")
        .arg(&json)
        .arg("--markdown")
        .arg(&md)
        .arg("--plot")
        .arg(&png)
        .output()
        .expect("the binary runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&json).expect("the JSON was written");
    // Per pass: the sorted, mesh-colliding effect has every kind of pass.
    for pass in [
        "\"pass\": \"update\"",
        "\"pass\": \"sort_key_pass\"",
        "\"pass\": \"sort network\"",
        "\"pass\": \"draw\"",
        "\"pass\": \"lookup statue\"",
        "\"pass\": \"lookup ground\"",
        "\"pass\": \"frame (wall clock)\"",
    ] {
        assert!(text.contains(pass), "{pass} missing from {text}");
    }
    // GPU spans are non-negative and the passes of a frame fit in its wall
    // time (they run inside it, one after another).
    let names = passes_by_name(&text);
    let ms = |name: &str| {
        names
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, ms)| *ms)
            .unwrap_or_else(|| panic!("no pass {name} in {text}"))
    };
    let wall = ms("frame (wall clock)");
    let gpu_passes: Vec<f64> = names
        .iter()
        .filter(|(n, _)| !n.starts_with("lookup") && !n.starts_with("frame"))
        .map(|(_, ms)| *ms)
        .collect();
    assert!(gpu_passes.iter().all(|&x| x >= 0.0), "{text}");
    assert!(gpu_passes.iter().sum::<f64>() <= wall, "{text}");
    assert!(ms("lookup statue").is_finite(), "{text}");
    // The same passes on the CPU's clock, each submitted alone: every pass
    // that ran took time, and they ran one after another inside the frame.
    let walls: Vec<(String, f64)> = names
        .iter()
        .map(|(n, _)| n.clone())
        .zip(field(&text, "passes", "wall_ms"))
        .collect();
    assert_eq!(walls.len(), names.len(), "{text}");
    let wall_of = |name: &str| walls.iter().find(|(n, _)| n == name).map(|(_, ms)| *ms);
    assert_eq!(wall_of("frame (wall clock)"), Some(wall), "{text}");
    for pass in ["update", "sort_key_pass", "sort network", "draw"] {
        assert!(wall_of(pass).is_some_and(|ms| ms > 0.0), "{pass}: {text}");
    }
    // Each frame's passes fit in it, so the sum of each pass's fastest
    // frame fits in the fastest frame (medians of sums need not).
    let mins: Vec<(String, f64)> = names
        .iter()
        .map(|(n, _)| n.clone())
        .zip(spread_mins(&text, "passes", "wall_ms"))
        .collect();
    let frame_min = mins
        .iter()
        .find(|(n, _)| n == "frame (wall clock)")
        .map(|(_, ms)| *ms)
        .expect("a frame row");
    let pass_mins: f64 = mins
        .iter()
        .filter(|(n, _)| !n.starts_with("lookup") && !n.starts_with("frame"))
        .map(|(_, ms)| *ms)
        .sum();
    assert!(pass_mins <= frame_min, "{pass_mins} > {frame_min}: {text}");
    // The paper's rows: three configurations, four rows (the fountain by
    // both paths), each with the paper's figure and ours.
    let fps = field(&text, "paper", "fps");
    assert_eq!(fps.len(), 4, "{text}");
    assert!(fps.iter().all(|&f| f > 0.0 && f.is_finite()), "{text}");
    assert_eq!(
        field(&text, "paper", "paper_fps"),
        [10.0, 15.0, 10.0, 10.0],
        "{text}"
    );
    assert!(text.contains("\"adapter\": \"llvmpipe") || text.contains("\"adapter\": "));
    // Scaling: two sizes and three map counts, with the maps as asked.
    assert_eq!(
        field(&text, "scaling", "particles"),
        [1024.0, 2048.0, 1024.0, 1024.0, 1024.0],
        "{text}"
    );
    assert_eq!(
        field(&text, "scaling", "depth_maps"),
        [0.0, 0.0, 0.0, 1.0, 2.0],
        "{text}"
    );
    assert!(text.contains("\"largest_capacity\""), "{text}");
    let md = std::fs::read_to_string(&md).expect("the Markdown was written");
    for section in ["## The paper's table", "## GPU time per pass", "## Scaling"] {
        assert!(md.contains(section), "{section}: {md}");
    }
    let png = std::fs::read(&png).expect("the plot was written");
    assert_eq!(&png[1..4], b"PNG");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_op_not_in_the_update_list_cannot_be_taken_out() {
    let err = snowdrift::bench::without_op(file("fountain").text(), "wind")
        .expect_err("the fountain has no wind");
    assert!(err.contains("wind"), "{err}");
}

/// The smallest figure (`"spread": [min, max]` after `key`) of each row of
/// a JSON section.
fn spread_mins(text: &str, name: &str, key: &str) -> Vec<f64> {
    section(text, name)
        .lines()
        .filter_map(|l| {
            let rest = &l[l.find(&format!("\"{key}\": "))?..];
            let rest = &rest[rest.find("\"spread\": [")? + 11..];
            rest[..rest.find(',')?].trim().parse().ok()
        })
        .collect()
}

/// (pass, median ms) of each row of the JSON's `"passes"` section.
fn passes_by_name(text: &str) -> Vec<(String, f64)> {
    let names: Vec<String> = text
        .lines()
        .filter(|l| l.contains("\"pass\": \""))
        .filter_map(|l| {
            let at = l.find("\"pass\": \"")? + 9;
            let end = l[at..].find('"')?;
            Some(l[at..at + end].to_string())
        })
        .collect();
    let ms = field(text, "passes", "ms");
    assert_eq!(names.len(), ms.len(), "{text}");
    names.into_iter().zip(ms).collect()
}
