//! `snowdrift build FILE --check DIR [--bless]`: an author's snapshot test
//! of the generated shaders. An unchanged effect passes; a changed one
//! fails with a unified diff of each file that differs; `--bless` makes the
//! directory what build writes, and leaves other effects' files alone.

mod common;

use std::path::{Path, PathBuf};

use common::cli::{Run, snowdrift};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("snowdrift-check-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// `pipelines/snow.ron` (no asset files) written into `dir`, with its
/// gravity replaced when `gravity` is given.
fn snow_copy(dir: &Path, gravity: Option<&str>) -> PathBuf {
    let text = std::fs::read_to_string("pipelines/snow.ron").expect("snow.ron");
    let old = "Gravity((0.0, -0.8, 0.0))";
    assert!(
        text.contains(old),
        "snow.ron's gravity moved: update this test"
    );
    let text = match gravity {
        Some(g) => text.replace(old, &format!("Gravity((0.0, {g}, 0.0))")),
        None => text,
    };
    let p = dir.join("snow.ron");
    std::fs::write(&p, text).expect("write the effect");
    p
}

fn snapshot(effect: &Path, dir: &Path) {
    let run = snowdrift(["build", s(effect), "--out", s(dir)]);
    assert!(run.ok(), "build --out failed: {}", run.stderr);
}

fn check(effect: &Path, dir: &Path, extra: &[&str]) -> Run {
    let mut args = vec!["build", s(effect), "--check", s(dir)];
    args.extend_from_slice(extra);
    snowdrift(args)
}

#[test]
fn an_unchanged_effect_passes() {
    let dir = temp_dir("same");
    let snaps = dir.join("snaps");
    let effect = snow_copy(&dir, None);
    snapshot(&effect, &snaps);
    let run = check(&effect, &snaps, &[]);
    assert!(run.ok(), "{}{}", run.stdout, run.stderr);
    let written = std::fs::read_dir(&snaps).expect("snaps").count();
    assert!(
        run.stdout.contains(&format!("{written} files match")),
        "{}",
        run.stdout
    );
    assert!(
        !run.stdout.contains("@@"),
        "no diff expected: {}",
        run.stdout
    );
}

#[test]
fn a_changed_effect_fails_with_a_unified_diff() {
    let dir = temp_dir("changed");
    let snaps = dir.join("snaps");
    snapshot(&snow_copy(&dir, None), &snaps);
    let before = std::fs::read(snaps.join("snow.update.wgsl")).expect("snapshot");
    let effect = snow_copy(&dir, Some("-1.6"));
    let run = check(&effect, &snaps, &[]);
    assert_eq!(run.code, Some(1), "{}{}", run.stdout, run.stderr);
    let out = &run.stdout;
    let old_header = format!("--- {}", s(&snaps.join("snow.update.wgsl")));
    assert!(out.contains(&old_header), "{out}");
    assert!(out.contains("+++ build/snow.update.wgsl"), "{out}");
    assert!(out.contains("\n@@ -"), "{out}");
    let minus = out
        .lines()
        .find(|l| l.starts_with('-') && l.contains("-0.8"));
    let plus = out
        .lines()
        .find(|l| l.starts_with('+') && l.contains("-1.6"));
    assert!(minus.is_some() && plus.is_some(), "{out}");
    // Only the update pass reads the gravity.
    assert_eq!(
        out.lines().filter(|l| l.starts_with("+++ ")).count(),
        1,
        "{out}"
    );
    assert!(
        run.stderr.contains("1 of the effect's files differ"),
        "{}",
        run.stderr
    );
    assert!(run.stderr.contains("--bless"), "{}", run.stderr);
    // A check writes nothing.
    let after = std::fs::read(snaps.join("snow.update.wgsl")).expect("snapshot");
    assert_eq!(before, after);
}

#[test]
fn bless_rewrites_the_effects_files_and_leaves_others_alone() {
    let dir = temp_dir("bless");
    let snaps = dir.join("snaps");
    snapshot(&snow_copy(&dir, None), &snaps);
    // A pass that build no longer writes, another effect's file and this
    // effect in a language not checked.
    std::fs::write(snaps.join("snow.gone.wgsl"), "// old\n").unwrap();
    std::fs::write(snaps.join("other.update.wgsl"), "// other\n").unwrap();
    std::fs::write(snaps.join("snow.update.metal"), "// metal\n").unwrap();
    let effect = snow_copy(&dir, Some("-1.6"));

    let run = check(&effect, &snaps, &[]);
    assert_eq!(run.code, Some(1));
    assert!(
        run.stdout.contains("+++ /dev/null"),
        "the stale pass: {}",
        run.stdout
    );
    assert!(run.stdout.contains("snow.gone.wgsl"), "{}", run.stdout);
    assert!(!run.stdout.contains("other.update"), "{}", run.stdout);
    assert!(!run.stdout.contains("snow.update.metal"), "{}", run.stdout);
    assert!(
        run.stderr.contains("2 of the effect's files differ"),
        "{}",
        run.stderr
    );

    let run = check(&effect, &snaps, &["--bless"]);
    assert!(run.ok(), "{}{}", run.stdout, run.stderr);
    assert!(run.stdout.contains("(2 changed)"), "{}", run.stdout);
    assert!(!snaps.join("snow.gone.wgsl").exists());
    assert!(snaps.join("other.update.wgsl").exists());
    assert!(snaps.join("snow.update.metal").exists());
    let run = check(&effect, &snaps, &[]);
    assert!(run.ok(), "after --bless: {}{}", run.stdout, run.stderr);
}

#[test]
fn a_missing_directory_fails_and_bless_creates_it() {
    let dir = temp_dir("missing");
    let snaps = dir.join("not-yet");
    let effect = snow_copy(&dir, None);
    let run = check(&effect, &snaps, &[]);
    assert_eq!(run.code, Some(1));
    assert!(run.stdout.contains("--- /dev/null"), "{}", run.stdout);
    assert!(!snaps.exists(), "a check creates nothing");
    let run = check(&effect, &snaps, &["--bless"]);
    assert!(run.ok(), "{}{}", run.stdout, run.stderr);
    let run = check(&effect, &snaps, &[]);
    assert!(run.ok(), "{}{}", run.stdout, run.stderr);
}

#[test]
fn a_binary_target_is_named_not_diffed() {
    let dir = temp_dir("spirv");
    let snaps = dir.join("snaps");
    let effect = snow_copy(&dir, None);
    let run = snowdrift(["build", s(&effect), "--out", s(&snaps), "--target", "spirv"]);
    assert!(run.ok(), "{}", run.stderr);
    let effect = snow_copy(&dir, Some("-1.6"));
    let run = check(&effect, &snaps, &["--target", "spirv"]);
    assert_eq!(run.code, Some(1), "{}{}", run.stdout, run.stderr);
    assert!(
        run.stdout.contains("Binary files") && run.stdout.contains("snow.update.spv differ"),
        "{}",
        run.stdout
    );
}

#[test]
fn out_and_check_are_one_or_the_other() {
    let run = snowdrift(["build", "pipelines/snow.ron", "--bless"]);
    assert_eq!(run.code, Some(2), "a usage error: {}", run.stderr);
    assert!(run.stderr.contains("--check"), "{}", run.stderr);
    let run = snowdrift([
        "build",
        "pipelines/snow.ron",
        "--out",
        "/nonexistent/a",
        "--check",
        "/nonexistent/b",
    ]);
    assert_eq!(run.code, Some(2), "{}", run.stderr);
    assert!(run.stderr.contains("cannot be used with"), "{}", run.stderr);
}
