//! `snowdrift run --png/--gif`: the files appear, and bad pictures
//! arguments are clear errors.

mod common;

use common::cli::snowdrift;

#[test]
fn png_frames_and_a_gif_are_written() {
    let dir = std::env::temp_dir().join(format!("snowdrift-render-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let png = dir.join("frames");
    let gif = dir.join("anim.gif");
    let run = snowdrift([
        "run",
        "pipelines/fountain.ron",
        "--frames",
        "6",
        "--frame-every",
        "2",
        "--size",
        "64x36",
        "--png",
        png.to_str().expect("utf-8 path"),
        "--gif",
        gif.to_str().expect("utf-8 path"),
    ]);
    let err = &run.stderr;
    assert!(run.ok(), "{err}");
    for k in 0..3 {
        let p = png.join(format!("frame-{k:05}.png"));
        let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}\n{err}", p.display()));
        let img = snowdrift::render::Image::from_png(&bytes).expect("a PNG");
        assert_eq!((img.width, img.height), (64, 36));
    }
    assert!(!png.join("frame-00003.png").exists(), "one frame in two");
    let g = std::fs::read(&gif).expect("the GIF");
    assert!(g.starts_with(b"GIF89a"));
    // No temporary files left beside the outputs.
    let stray: Vec<_> = std::fs::read_dir(&png)
        .expect("dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_picture_arguments_are_clear_errors() {
    let cases: [(&[&str], &str); 5] = [
        (&["--size", "0x10"], "at least 1 pixel"),
        (&["--size", "640"], "WIDTHxHEIGHT"),
        (&["--size", "20000x10"], "at most 16384 pixels a side"),
        (&["--camera", "1,2"], "--camera `1,2`"),
        (&["--background", "2,0,0"], "between 0 and 1"),
    ];
    for (extra, want) in cases {
        let mut args = vec!["run", "pipelines/fountain.ron", "--frames", "1", "--png"];
        let dir = std::env::temp_dir().join("snowdrift-render-cli-never-written");
        let dir = dir.to_str().expect("utf-8").to_string();
        args.push(&dir);
        args.extend_from_slice(extra);
        let run = snowdrift(&args);
        let err = &run.stderr;
        assert!(!run.ok(), "{extra:?} succeeded");
        assert!(err.contains(want), "{extra:?}: {err}");
        assert!(err.lines().any(|l| l.contains("error:")), "{err}");
    }
}
