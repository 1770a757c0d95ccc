//! `snowdrift view` under Xvfb (lavapipe draws, Xvfb shows): `--frames N
//! --screenshot PATH` saves a picture of the sprites over the ground.
//! Needs `xvfb-run` (`apt-get install xvfb xauth`; scripts/test.sh
//! installs it): without it this test fails, it does not skip.

#![cfg(feature = "window")]

mod common;

use std::process::Command;

use common::cli::{Run, command, snowdrift};

fn xvfb_run() -> &'static str {
    let found = Command::new("sh")
        .args(["-c", "command -v xvfb-run"])
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        found,
        "xvfb-run is missing: install it (`apt-get install xvfb xauth`, or run scripts/test.sh, \
         which does) to test `snowdrift view`"
    );
    "xvfb-run"
}

#[test]
fn a_screenshot_under_xvfb_shows_the_sprites() {
    let dir = std::env::temp_dir().join(format!("snowdrift-view-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let shot = dir.join("view.png");
    let out = Command::new(xvfb_run())
        .args(["-a", env!("CARGO_BIN_EXE_snowdrift"), "view"])
        .args([
            "pipelines/fountain.ron",
            "--frames",
            "30",
            "--size",
            "320x180",
        ])
        .arg("--screenshot")
        .arg(&shot)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("xvfb-run runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "view failed:\n{err}");
    assert!(
        !err.lines().any(|l| l.starts_with("error:")),
        "a successful view printed an error line:\n{err}"
    );
    let bytes = std::fs::read(&shot).unwrap_or_else(|e| panic!("{}: {e}\n{err}", shot.display()));
    let img = snowdrift::render::Image::from_png(&bytes).expect("a PNG");
    assert_eq!((img.width, img.height), (320, 180), "the window's size");
    // The background (0.02, 0.02, 0.04) in the corner...
    let bg = img.pixel(0, 0);
    assert!(bg[0] <= 8 && bg[2] <= 14, "background {bg:?}");
    // ...and a fountain of sprites and the ground plane on it, told apart
    // by colour: the ground is grey (0.55, 0.56, 0.6, shaded: about 123,
    // 125, 134) like the background, the sprites add light tinted (0.6,
    // 0.8, 1.0), so blue exceeds red by 0.4 of what a sprite adds, or they
    // saturate to white. A window showing the ground alone has no sprite
    // pixels; this one has about 1150 (deterministic: fixed seed and dt).
    let (mut sprites, mut ground) = (0, 0);
    for p in img.rgba.chunks_exact(4) {
        let (r, b) = (p[0] as i32, p[2] as i32);
        if b - r > 24 || p[..3].iter().all(|&c| c >= 200) {
            sprites += 1;
        } else if (60..200).contains(&r) && (b - r).abs() <= 16 {
            ground += 1;
        }
    }
    assert!(sprites > 500, "only {sprites} pixels of sprites");
    assert!(ground > 2000, "only {ground} pixels of ground");
    // No temporary file left beside the screenshot.
    let stray: Vec<_> = std::fs::read_dir(&dir)
        .expect("dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_effect_with_errors_is_reported_before_any_window_opens() {
    // No display is needed to say that the file is wrong.
    let out: Run = command()
        .args(["view", "tests/wrong/capacity_zero.ron", "--frames", "1"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("the binary runs")
        .into();
    let err = &out.stderr;
    assert!(!out.ok());
    assert!(
        err.contains("tests/wrong/capacity_zero.ron:") && err.contains("error:"),
        "{err}"
    );
}

#[test]
fn screenshot_needs_frames() {
    let out = snowdrift(["view", "pipelines/fountain.ron", "--screenshot", "x.png"]);
    let err = &out.stderr;
    assert!(!out.ok());
    assert!(err.contains("--frames"), "{err}");
}

#[test]
fn the_window_reloads_on_save_and_keeps_the_last_good_effect_on_errors() {
    use std::io::BufRead as _;
    use std::sync::mpsc;
    use std::time::Duration;

    let dir = std::env::temp_dir().join(format!("snowdrift-view-reload-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("effect.ron");
    let good = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/pipelines/fountain.ron"
    ))
    .expect("fountain.ron");
    let good = common::replace_once(&good, "capacity: 65536", "capacity: 4096");
    std::fs::write(&path, &good).expect("write");
    let mut child = Command::new(xvfb_run())
        .args(["-a", env!("CARGO_BIN_EXE_snowdrift"), "view"])
        .arg(&path)
        .args(["--frames", "1500", "--size", "160x90"])
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("xvfb-run runs");
    let stderr = child.stderr.take().expect("stderr");
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stderr)
            .lines()
            .map_while(Result::ok)
        {
            let _ = tx.send(line);
        }
    });
    let mut log = String::new();
    let mut wait_for = |what: &str| {
        loop {
            match rx.recv_timeout(Duration::from_secs(60)) {
                Ok(line) => {
                    log.push_str(&line);
                    log.push('\n');
                    if line.contains(what) {
                        return log.clone();
                    }
                }
                Err(_) => panic!("no line with `{what}` from the window:\n{log}"),
            }
        }
    };
    wait_for("adapter:");
    // A typo: the diagnostics are printed, the fountain keeps running.
    std::fs::write(
        &path,
        common::replace_once(&good, "\"gravity\", \"air\"", "\"gravty\", \"air\""),
    )
    .expect("write");
    let log = wait_for("keeping the last good effect");
    assert!(log.contains("unknown node `gravty`"), "{log}");
    assert!(log.contains("effect.ron:33:"), "{log}");
    // Fixed: recompiled and restarted.
    let smaller = common::replace_once(&good, "capacity: 4096", "capacity: 2048");
    std::fs::write(&path, smaller).expect("write");
    wait_for("reloaded");
    let status = child.wait().expect("the window exits after its frames");
    assert!(status.success(), "{log}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The live particles of `--stats`' `all` row for `frame` (0-based).
fn all_row_live(stats: &str, frame: u32) -> u64 {
    let header: Vec<&str> = stats
        .lines()
        .find(|l| l.starts_with("system,"))
        .expect("the --stats header")
        .split(',')
        .collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (frame_col, live_col) = (col("frame"), col("live"));
    let row = stats
        .lines()
        .map(|l| l.split(',').collect::<Vec<_>>())
        .find(|r| r[0] == "all" && r[frame_col] == frame.to_string())
        .unwrap_or_else(|| panic!("no `all` row for frame {frame}:\n{stats}"));
    row[live_col].parse().expect("a count")
}

#[test]
fn the_title_the_stats_and_the_dumps_count_the_same_particles() {
    // Three systems (a CPU emitter, its deaths' splashes, their mist), 90
    // steps: the window's title, `--stats`' total row and `run`'s last
    // line all say the sum of the three systems' dumps.
    const FX: &str = "tests/effects/three_systems.ron";
    const FRAMES: u32 = 90;
    let dir = std::env::temp_dir().join(format!("snowdrift-agree-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let dump = dir.join("p.csv");
    let run: Run = command()
        .arg("run")
        .args([FX, "--frames", &FRAMES.to_string(), "--stats", "--dump"])
        .arg(&dump)
        .output()
        .expect("run")
        .into();
    assert!(run.ok(), "{}", run.stderr);
    let mut per_system = Vec::new();
    for system in ["rain", "splash", "mist"] {
        let path = dir.join(format!("p.{system}.csv"));
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        per_system.push(text.lines().count() as u64 - 1);
    }
    assert!(
        per_system.iter().all(|&n| n > 100),
        "every system has particles: {per_system:?}"
    );
    let sum: u64 = per_system.iter().sum();
    assert_eq!(
        all_row_live(&run.stdout, FRAMES - 1),
        sum,
        "--stats' all row"
    );
    let last = run.stderr.lines().last().unwrap_or("");
    assert!(
        last.ends_with(&format!("; {sum} live")),
        "run's last line: {last}"
    );
    let view: Run = Command::new(xvfb_run())
        .args(["-a", env!("CARGO_BIN_EXE_snowdrift"), "view", FX])
        .args(["--frames", &FRAMES.to_string(), "--size", "160x90"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("xvfb-run runs")
        .into();
    assert!(view.ok(), "view failed:\n{}", view.stderr);
    let title = view
        .stdout
        .lines()
        .find(|l| l.starts_with("snowdrift view: three systems | "))
        .unwrap_or_else(|| panic!("no title printed:\n{}", view.stdout));
    assert!(
        title.contains(&format!(" | {sum} live | ")),
        "the title `{title}` does not count the {per_system:?} particles of the dumps"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
