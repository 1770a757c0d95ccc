//! The sort on the command line: `check`'s summary, `run --stats`'s
//! `sortedness` column, `run --dump`'s `rank` column, `--camera`.

mod common;

use std::path::Path;

use common::cli::snowdrift;

#[test]
fn check_summarises_the_network() {
    let run = snowdrift(["check", "pipelines/snow.ron"]);
    let out = &run.stdout;
    assert!(run.ok(), "{}", run.stderr);
    assert!(
        out.contains("sort: odd-even merge, 171 passes, 4 per frame, a full cycle every 43 frames"),
        "{out}"
    );
    assert!(
        out.contains("sort_key_pass, sort_global, sort_local"),
        "{out}"
    );
}

/// `run --stats --dump` of `effect` seen from (0, 4, 9): the sortedness
/// column and the dump.
fn run_sorted(effect: &str, frames: u32, dump: &Path) -> (Vec<f64>, String) {
    let frames = frames.to_string();
    let run = snowdrift([
        "run",
        effect,
        "--frames",
        &frames,
        "--stats",
        "--camera",
        "0,4,9:0,1,0",
        "--dump",
        dump.to_str().expect("utf-8 path"),
    ]);
    let out = &run.stdout;
    assert!(run.ok(), "{}", run.stderr);
    let mut lines = out.lines();
    assert_eq!(
        lines.next(),
        Some("frame,live,spawned,died,dropped,sortedness")
    );
    let rows: Vec<f64> = lines
        .map(|l| {
            l.rsplit(',')
                .next()
                .and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("no sortedness in {l:?}"))
        })
        .collect();
    assert_eq!(rows.len().to_string(), frames, "{out}");
    assert!(rows.iter().all(|v| (0.0..=1.0).contains(v)), "{rows:?}");
    (rows, std::fs::read_to_string(dump).expect("the dump"))
}

/// (distance from `eye`, rank) of every particle of a `--dump` with ranks.
fn distances_and_ranks(csv: &str, eye: [f64; 3]) -> Vec<(f64, u32)> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    assert_eq!(header.first(), Some(&"slot"), "{header:?}");
    assert_eq!(header.last(), Some(&"rank"), "{header:?}");
    let column = |name: &str| {
        header
            .iter()
            .position(|c| *c == name)
            .unwrap_or_else(|| panic!("no {name} in {header:?}"))
    };
    let p = [column("px"), column("py"), column("pz")];
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            let d = (0..3)
                .map(|k| (v[p[k]].parse::<f64>().expect("a coordinate") - eye[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            let rank = v.last().and_then(|r| r.parse().ok()).expect("a rank");
            (d, rank)
        })
        .collect()
}

#[test]
fn run_reports_sortedness_and_ranks() {
    // The shipped snow sorts 4 passes a frame (a cycle in 43 frames), so a
    // frame's order is only partly sorted; its ranks are still distinct.
    let dir = std::env::temp_dir().join(format!("snowdrift-sort-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let (_, csv) = run_sorted("pipelines/snow.ron", 8, &dir.join("snow.csv"));
    let mut ranks: Vec<u32> = distances_and_ranks(&csv, [0.0, 4.0, 9.0])
        .iter()
        .map(|&(_, r)| r)
        .collect();
    let n = ranks.len();
    assert!(n > 1000, "{n} particles");
    ranks.sort_unstable();
    ranks.dedup();
    assert_eq!(ranks.len(), n, "a rank drawn twice");

    // Sorted in full every frame: every frame ends in order (1.000000
    // exactly: one pair out of order in 2^13 would print 0.999878), the
    // ranks are exactly the places 0..n (the live particles first, in a
    // permutation) and drawing in rank order goes from back to front as
    // seen from the camera.
    let text = std::fs::read_to_string("pipelines/snow.ron").expect("snow.ron");
    let full = dir.join("snow_full.ron");
    let variant = common::replace_once(
        &text,
        "sort: OddEvenMerge(passes_per_frame: 4)",
        "sort: Full",
    );
    std::fs::write(&full, variant).expect("write");
    let (sortedness, csv) = run_sorted(full.to_str().expect("utf-8"), 8, &dir.join("full.csv"));
    assert!(sortedness.iter().all(|&v| v == 1.0), "{sortedness:?}");
    let mut by_rank = distances_and_ranks(&csv, [0.0, 4.0, 9.0]);
    let n = by_rank.len();
    assert!(n > 1000, "{n} particles");
    by_rank.sort_by_key(|&(_, r)| r);
    let ranks: Vec<u32> = by_rank.iter().map(|&(_, r)| r).collect();
    assert_eq!(
        ranks,
        (0..n as u32).collect::<Vec<_>>(),
        "not a permutation of 0..{n}"
    );
    // The GPU's and the CPU's distances may differ in the last bits.
    for w in by_rank.windows(2) {
        assert!(
            w[0].0 >= w[1].0 - 1e-4,
            "rank {} at {} m drawn before rank {} at {} m",
            w[0].1,
            w[0].0,
            w[1].1,
            w[1].0
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
