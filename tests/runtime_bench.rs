//! `snowdrift bench` refuses what it cannot measure or compare, with a
//! clear error instead of a panic.

mod common;

use std::path::Path;

use common::cli::snowdrift;
use common::gpu;
use serde::Deserialize;
use serde_json::Value;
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
    let run = snowdrift([
        "bench",
        "--tables",
        "throughput",
        "--sizes",
        "10,11",
        "--steps",
        "2",
        "--batches",
        "3",
        "--markdown",
        "-",
        "--json",
        utf8(&json),
    ]);
    assert!(run.ok(), "{}", run.stderr);
    let text = read_json(&json);
    assert_eq!(field(&text, "throughput", "particles"), [1024.0, 2048.0]);
    for key in ["generated", "handwritten", "copy", "ratio"] {
        let v = field(&text, "throughput", key);
        assert!(v.len() == 2 && v.iter().all(|&x| x > 0.0), "{key}: {text}");
    }
    // The rates again under their per-second names, and each ratio's
    // spread around it.
    for (a, b) in [("generated", "generated_per_s"), ("copy", "copy_per_s")] {
        assert_eq!(field(&text, "throughput", a), field(&text, "throughput", b));
    }
    for row in rows(&text, "throughput") {
        let [lo, hi] = pair(&row["ratio_spread"]);
        let ratio = row["ratio"].as_f64().expect("a ratio");
        assert!(lo <= ratio && ratio <= hi, "{row}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn zero_batches_is_an_error_not_a_panic() {
    let err = snowdrift::bench::throughput(gpu(), &file("fountain"), &[1024], 1, 0)
        .expect_err("nothing to take the median of");
    assert!(err.contains("at least one batch"), "{err}");
}

#[test]
fn bad_bench_flags_are_clear_errors() {
    for (args, says) in [
        (&["--sizes", "32"][..], "32"),
        (&["--batches", "0"][..], "0"),
        (&["--steps", "0"][..], "0"),
    ] {
        let run = snowdrift(["bench"].iter().chain(args));
        let stderr = &run.stderr;
        assert!(!run.ok(), "{args:?} must fail");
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
    let run = snowdrift([
        "bench",
        "--tables",
        "frames",
        "--frame-sizes",
        "10",
        "--frames",
        "1",
        "--size",
        "64x36",
        "--json",
        utf8(&json),
        "--markdown",
        utf8(&md),
    ]);
    assert!(run.ok(), "{}{}", run.stdout, run.stderr);
    let text = read_json(&json);
    assert!(text["adapter"].is_string(), "{text}");
    // One row per effect, size and path: fountain by the quads and the
    // splat, snow (alpha, sorted) by the quads and the tiles, weighted snow
    // by the quads and the splat.
    let frames = rows(&text, "frames");
    let mut shown: Vec<(&str, &str, &str)> = frames
        .iter()
        .map(|r| (string(r, "effect"), string(r, "path"), string(r, "blend")))
        .collect();
    shown.sort_unstable();
    // The tiles are named with the form `run` picks for the adapter.
    let tiles = if string(&text, "adapter").contains("(Cpu,") {
        "tiles/direct"
    } else {
        "tiles/staged"
    };
    assert_eq!(
        shown,
        [
            ("fountain", "quads", "Additive"),
            ("fountain", "splat", "Additive"),
            ("snow", "quads", "Alpha"),
            ("snow", tiles, "Alpha"),
            ("snow_weighted", "quads", "Alpha"),
            ("snow_weighted", "splat", "Alpha")
        ],
        "{text}"
    );
    assert_eq!(field(&text, "frames", "particles"), [1024.0; 6], "{text}");
    for key in ["simulate_ms", "draw_ms", "total_ms", "copy_ms"] {
        let v = field(&text, "frames", key);
        assert!(
            v.iter().all(|&ms| ms > 0.0 && ms.is_finite()),
            "{key}: {text}"
        );
    }
    // The sort's own time: only for snow (the fountain and weighted snow
    // have no sort).
    for r in frames {
        let sort = r["sort_ms"].as_f64().expect("sort_ms");
        assert_eq!(sort > 0.0, string(r, "effect") == "snow", "{r}");
    }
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

fn utf8(path: &Path) -> &str {
    path.to_str().expect("a UTF-8 temporary path")
}

/// The `--json` file, parsed.
fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).expect("the JSON was written");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("not JSON: {e}\n{text}"))
}

/// The rows of the JSON's section `name`.
fn rows<'a>(json: &'a Value, name: &str) -> &'a [Value] {
    json[name]
        .as_array()
        .unwrap_or_else(|| panic!("no array {name} in {json}"))
}

/// Number `key` of each row of the JSON's section `name`.
fn field(json: &Value, name: &str, key: &str) -> Vec<f64> {
    rows(json, name)
        .iter()
        .map(|r| {
            r[key]
                .as_f64()
                .unwrap_or_else(|| panic!("{name}: no number {key} in {r}"))
        })
        .collect()
}

/// String `key` of a row.
fn string<'a>(row: &'a Value, key: &str) -> &'a str {
    row[key]
        .as_str()
        .unwrap_or_else(|| panic!("no string {key} in {row}"))
}

/// A `[min, max]` spread.
fn pair(v: &Value) -> [f64; 2] {
    match v.as_array().map(|a| a.as_slice()) {
        Some([lo, hi]) => [lo, hi].map(|x| x.as_f64().unwrap_or_else(|| panic!("{v}"))),
        _ => panic!("not [min, max]: {v}"),
    }
}

#[test]
fn the_sort_cpu_and_compile_rows_are_in_the_json() {
    let dir = std::env::temp_dir().join(format!("snowdrift-bench-sort-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let json = dir.join("bench.json");
    let run = snowdrift([
        "bench",
        "--tables",
        "sort,cpu,compile",
        "--sort-sizes",
        "10",
        "--sizes",
        "10",
        "--steps",
        "2",
        "--batches",
        "2",
        "--markdown",
        "-",
        "--json",
        utf8(&json),
    ]);
    assert!(run.ok(), "{}{}", run.stdout, run.stderr);
    let text = read_json(&json);
    // The sort: 2^10 keys, full and amortised(4); 10 * 11 / 2 passes.
    let modes: Vec<&str> = rows(&text, "sort")
        .iter()
        .map(|r| string(r, "mode"))
        .collect();
    assert_eq!(modes, ["full", "amortised(4)"], "{text}");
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
    for row in rows(&text, "sort") {
        for key in ["sort_ms", "simulate_ms"] {
            let [lo, hi] = pair(&row["spread"][key]);
            let median = row[key].as_f64().expect("a median");
            assert!(lo <= median && median <= hi, "{key}: {row}");
        }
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
    let run = snowdrift([
        "bench",
        "--tables",
        "passes,paper,scaling",
        "--pass-effects",
        "benches/effects/paper_b.ron",
        "--pass-size",
        "10",
        "--paper-size",
        "10",
        "--scaling-sizes",
        "10,11",
        "--depth-map-size",
        "10",
        "--depth-map-counts",
        "0,1,2",
        "--frames",
        "2",
        "--size",
        "64x36",
        "--json",
        utf8(&json),
        "--markdown",
        utf8(&md),
        "--plot",
        utf8(&png),
    ]);
    assert!(run.ok(), "{}{}", run.stdout, run.stderr);
    let text = read_json(&json);
    // Per pass: the sorted, mesh-colliding effect has every kind of pass.
    let names = read_passes(&json);
    for pass in [
        "update",
        "sort_key_pass",
        "sort network",
        "draw",
        "lookup statue",
        "lookup ground",
        "frame (wall clock)",
    ] {
        assert!(
            names.iter().any(|p| p.pass == pass),
            "{pass} missing from {text}"
        );
    }
    // GPU spans are non-negative and the passes of a frame fit in its wall
    // time (they run inside it, one after another).
    let pass = |name: &str| {
        names
            .iter()
            .find(|p| p.pass == name)
            .unwrap_or_else(|| panic!("no pass {name} in {text}"))
    };
    let frame = pass("frame (wall clock)");
    let wall = frame.ms;
    // The draw's parts are timed on a second draw after the frame, so they
    // are not among the frame's passes.
    let gpu_passes: Vec<&PassJson> = names
        .iter()
        .filter(|p| {
            !p.pass.starts_with("lookup")
                && !p.pass.starts_with("frame")
                && !p.pass.starts_with("draw: ")
        })
        .collect();
    assert!(gpu_passes.iter().all(|p| p.ms >= 0.0), "{text}");
    assert!(
        gpu_passes.iter().map(|p| p.ms).sum::<f64>() <= wall,
        "{text}"
    );
    assert!(pass("lookup statue").ms.is_finite(), "{text}");
    // The same passes on the CPU's clock, each submitted alone: every pass
    // that ran took time, and they ran one after another inside the frame.
    assert_eq!(frame.wall_ms, wall, "{text}");
    for name in ["update", "sort_key_pass", "sort network", "draw"] {
        assert!(pass(name).wall_ms > 0.0, "{name}: {text}");
    }
    // The draw cut into its parts, each submitted alone: the scene, the
    // tiles' four parts, the tone map, each of which took time, in all
    // about a draw (each part pays its own submission and wait).
    let parts = [
        "draw: scene",
        "draw: tiles binning",
        "draw: tiles ordering",
        "draw: tiles compositing",
        "draw: tiles resolve",
        "draw: tone map",
    ];
    for name in parts {
        assert!(pass(name).wall_ms > 0.0, "{name}: {text}");
    }
    let parts_min: f64 = parts.iter().map(|n| pass(n).spread.wall_ms[0]).sum();
    assert!(
        parts_min < 4.0 * pass("draw").spread.wall_ms[1] + 5.0,
        "the parts are one draw: {parts_min} ms, {text}"
    );
    // Each median within its spread.
    for p in &names {
        let ([lo, hi], [wlo, whi]) = (p.spread.ms, p.spread.wall_ms);
        assert!(lo <= p.ms && p.ms <= hi, "{}: {text}", p.pass);
        assert!(wlo <= p.wall_ms && p.wall_ms <= whi, "{}: {text}", p.pass);
    }
    // Each frame's passes fit in it, so the sum of each pass's fastest
    // frame fits in the fastest frame (medians of sums need not).
    let frame_min = frame.spread.wall_ms[0];
    let pass_mins: f64 = gpu_passes.iter().map(|p| p.spread.wall_ms[0]).sum();
    assert!(pass_mins <= frame_min, "{pass_mins} > {frame_min}: {text}");
    // The paper's rows: three configurations, five rows (B by both of the
    // tiles' forms, the fountain by both paths), each with the paper's
    // figure and ours.
    let fps = field(&text, "paper", "fps");
    assert_eq!(fps.len(), 5, "{text}");
    assert!(fps.iter().all(|&f| f > 0.0 && f.is_finite()), "{text}");
    assert_eq!(
        field(&text, "paper", "paper_fps"),
        [10.0, 15.0, 15.0, 10.0, 10.0],
        "{text}"
    );
    let frames: Vec<&str> = rows(&text, "paper")
        .iter()
        .map(|r| string(r, "frame"))
        .collect();
    assert_eq!(
        frames[1..3],
        ["tiles/staged at 64x36", "tiles/direct at 64x36"],
        "{text}"
    );
    let adapter = string(&text, "adapter");
    assert!(
        rows(&text, "paper")
            .iter()
            .all(|r| string(r, "adapter") == adapter),
        "{text}"
    );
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
    let largest = &text["largest_capacity"];
    assert!(
        largest["particles"].as_u64().is_some_and(|n| n >= 2048) && largest["limit"].is_string(),
        "{text}"
    );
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

/// A row of the JSON's `"passes"` section. Read as a struct, so a field
/// written twice (as `"spread"` once was, for `ms` and for `wall_ms`) or
/// missing is an error.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PassJson {
    effect: String,
    particles: u32,
    live: u32,
    pass: String,
    ms: f64,
    wall_ms: f64,
    spread: PassSpread,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PassSpread {
    ms: [f64; 2],
    wall_ms: [f64; 2],
}

/// The `--json` file's `"passes"` section (the others are skipped).
#[derive(Deserialize)]
struct PassesJson {
    passes: Vec<PassJson>,
}

/// The rows of the `"passes"` section, parsed from the file's text (a
/// `serde_json::Value` keeps the last of two equal keys and hides the
/// first).
fn read_passes(path: &Path) -> Vec<PassJson> {
    let text = std::fs::read_to_string(path).expect("the JSON was written");
    let passes = serde_json::from_str::<PassesJson>(&text)
        .unwrap_or_else(|e| panic!("the passes: {e}\n{text}"))
        .passes;
    for p in &passes {
        assert!(
            p.effect == "paper_b" && p.particles == 1024 && p.live <= 1024,
            "{p:?}"
        );
    }
    passes
}
