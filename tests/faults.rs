//! Faults at run time: a device that is lost mid-run ends `run` with a
//! clear message and whole files; Ctrl-C (SIGINT) during `run --png` stops
//! after the frame being written, leaving only whole frames and no
//! temporary file. (`view` keeping the last good effect on a bad save is
//! tested where it is decided, in `src/render/reload.rs`.)

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::cli::command as bin;

use snowdrift::render::Image;
use snowdrift::runtime::{Backend, Gpu, RuntimeError, Simulation};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("snowdrift-faults-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Every file in `dir` is `frame-NNNNN.png`, numbered 0.. without a gap,
/// and decodes as a whole `w` x `h` PNG; returns how many there are.
fn whole_frames(dir: &Path, size: (u32, u32)) -> usize {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("the frames folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    for (k, name) in names.iter().enumerate() {
        assert_eq!(
            name,
            &format!("frame-{k:05}.png"),
            "only whole frames, numbered without gaps: {names:?}"
        );
        let bytes = std::fs::read(dir.join(name)).expect("readable");
        let img = Image::from_png(&bytes).unwrap_or_else(|e| panic!("{name} is torn: {e}"));
        assert_eq!((img.width, img.height), size, "{name}");
    }
    names.len()
}

#[test]
fn a_lost_device_is_reported_by_check() {
    let gpu = Gpu::headless(Backend::Vulkan)
        .unwrap_or_else(|e| panic!("this test needs a Vulkan adapter: {e}"));
    let text = std::fs::read_to_string("pipelines/fountain.ron").expect("fountain");
    let compiled = snowdrift::compile_str("pipelines/fountain.ron", &text)
        .unwrap_or_else(|(f, d)| panic!("{}", snowdrift::diag::render_all(&d, &f)))
        .compiled;
    let mut sim = Simulation::new(&gpu, &compiled).expect("a simulation");
    sim.step(1.0 / 60.0).expect("a step");
    assert!(gpu.lost().is_none());
    gpu.check().expect("a working device");
    gpu.device().destroy();
    // wgpu runs the device-lost callback when it maintains the device
    // after the work already queued has finished.
    let start = Instant::now();
    while gpu.lost().is_none() && start.elapsed() < Duration::from_secs(20) {
        let _ = gpu.device().poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: Some(Duration::from_millis(200)),
        });
    }
    let why = gpu.lost().expect("wgpu's device-lost callback ran");
    assert!(why.contains("destroyed"), "{why}");
    match gpu.check() {
        Err(RuntimeError::DeviceLost(w)) => assert_eq!(w, why),
        other => panic!("check after the loss: {other:?}"),
    }
    // Stepping on: an error, not a panic or a hang.
    let mut failed = None;
    for _ in 0..4 {
        if let Err(e) = sim.step(1.0 / 60.0).and_then(|()| sim.finish().map(|_| ())) {
            failed = Some(e);
            break;
        }
    }
    let e = failed.expect("steps on a lost device fail");
    assert!(
        e.to_string().contains("lost") || e.to_string().contains("GPU error"),
        "{e}"
    );
}

#[test]
fn a_device_lost_mid_run_ends_it_clearly_with_whole_frames() {
    let dir = temp_dir("lost");
    let out = bin()
        .args([
            "run",
            "pipelines/fountain.ron",
            "--frames",
            "10",
            "--size",
            "64x36",
        ])
        .args(["--lose-device-after", "3", "--png"])
        .arg(&dir)
        .output()
        .expect("the binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        stderr.contains(
            "pipelines/fountain.ron: error: the GPU device was lost after 3 steps (the device \
             was destroyed"
        ),
        "{stderr}"
    );
    assert!(
        stderr.contains("every file it wrote before is complete"),
        "{stderr}"
    );
    // The frames of steps 1 to 3 were drawn before the loss.
    assert_eq!(whole_frames(&dir, (64, 36)), 3, "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigint_during_run_png_leaves_only_whole_frames() {
    let dir = temp_dir("sigint");
    let mut child = bin()
        .args([
            "run",
            "pipelines/fountain.ron",
            "--frames",
            "100000",
            "--size",
            "96x54",
        ])
        .arg("--png")
        .arg(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    // Interrupt once a few frames are on disk, while it is writing more.
    let start = Instant::now();
    loop {
        let n = std::fs::read_dir(&dir).map(|d| d.count()).unwrap_or(0);
        if n >= 4 {
            break;
        }
        if start.elapsed() > Duration::from_secs(300) || child.try_wait().ok().flatten().is_some() {
            let _ = child.kill();
            panic!("the run wrote {n} frames in {:?}", start.elapsed());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success());
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("the run did not stop within a minute of SIGINT");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let out = child.wait_with_output().expect("stderr");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("error: interrupted after ") && stderr.contains("of 100000 steps"),
        "{stderr}"
    );
    let n = whole_frames(&dir, (96, 54));
    assert!((4..100000).contains(&n), "{n} frames");
    // What it says matches what is there: one frame per step.
    assert!(
        stderr.contains(&format!("interrupted after {n} of")),
        "{n} frames; {stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
