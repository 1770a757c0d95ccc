//! The sort on the command line: `check`'s summary, `run --stats`'s
//! `sortedness` column, `run --dump`'s `rank` column, `--camera`.

use std::process::Command;

fn snowdrift(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_snowdrift"))
        .args(args)
        .output()
        .expect("the binary runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn check_summarises_the_network() {
    let (ok, out, err) = snowdrift(&["check", "pipelines/snow.ron"]);
    assert!(ok, "{err}");
    assert!(
        out.contains("sort: odd-even merge, 171 passes, 4 per frame, a full cycle every 43 frames"),
        "{out}"
    );
    assert!(
        out.contains("sort_key_pass, sort_global, sort_local"),
        "{out}"
    );
}

#[test]
fn run_reports_sortedness_and_ranks() {
    let dir = std::env::temp_dir().join(format!("snowdrift-sort-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let dump = dir.join("snow.csv");
    let (ok, out, err) = snowdrift(&[
        "run",
        "pipelines/snow.ron",
        "--frames",
        "8",
        "--stats",
        "--camera",
        "0,4,9:0,1,0",
        "--dump",
        dump.to_str().expect("utf-8 path"),
    ]);
    assert!(ok, "{err}");
    let mut lines = out.lines();
    assert_eq!(
        lines.next(),
        Some("frame,live,spawned,died,dropped,sortedness")
    );
    let rows: Vec<f64> = lines
        .filter_map(|l| l.rsplit(',').next()?.parse().ok())
        .collect();
    assert_eq!(rows.len(), 8, "{out}");
    assert!(rows.iter().all(|v| (0.0..=1.0).contains(v)), "{rows:?}");
    let csv = std::fs::read_to_string(&dump).expect("the dump");
    let header = csv.lines().next().expect("a header");
    assert!(
        header.starts_with("slot,") && header.ends_with(",rank"),
        "{header}"
    );
    // Ranks are distinct places in draw order.
    let mut ranks: Vec<u32> = csv
        .lines()
        .skip(1)
        .map(|l| {
            l.rsplit(',')
                .next()
                .and_then(|r| r.parse().ok())
                .expect("a rank")
        })
        .collect();
    let n = ranks.len();
    ranks.sort_unstable();
    ranks.dedup();
    assert_eq!(ranks.len(), n);
    assert!(n > 1000, "{n} particles");
}
