//! A parameter carries the ranges of the places that read it (an
//! emitter's rate takes 0 or more): a value outside them is an error
//! naming the parameter, the range and the place, whether it is the
//! file's default (a golden file in `tests/wrong/`), `--set` on the command
//! line, or `Simulation::set_param`. And a rate too large to count says so.

mod common;

use std::process::Command;

fn fountain() -> snowdrift::Compiled {
    let text = std::fs::read_to_string("pipelines/fountain.ron").expect("the fountain");
    common::compile(&text)
}

#[test]
fn set_param_refuses_a_negative_rate_and_keeps_the_old_one() {
    let compiled = fountain();
    let mut sim = common::sim(&compiled);
    let e = sim.set_param("rate", &[-5.0]).expect_err("a negative rate");
    let shown = e.to_string();
    assert!(shown.contains("`rate`"), "{shown}");
    assert!(shown.contains("-5 is outside 0 or more"), "{shown}");
    assert!(shown.contains("the rate of emitter `jet`"), "{shown}");
    // Still the file's rate: the fountain spawns.
    sim.set_param("rate", &[600.0]).expect("a rate of 600");
    common::steps(&mut sim, 4, 1.0 / 60.0);
    let spawned: u32 = common::stats(&mut sim).iter().map(|s| s.spawned).sum();
    assert!(
        (35..=45).contains(&spawned),
        "{spawned} births at 600/s over 4 steps"
    );
}

fn run(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_snowdrift"))
        .args(args)
        .output()
        .expect("the snowdrift binary runs")
}

#[test]
fn set_on_the_command_line_refuses_a_negative_rate() {
    let out = run(&[
        "run",
        "pipelines/fountain.ron",
        "--frames",
        "1",
        "--set",
        "rate=-5",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("-5 is outside 0 or more"), "{err}");
    assert!(err.contains("the rate of emitter `jet`"), "{err}");
}

#[test]
fn a_rate_past_any_counter_says_so() {
    let out = run(&[
        "run",
        "pipelines/fountain.ron",
        "--frames",
        "4",
        "--stats",
        "--set",
        "rate=3e38",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(
        err.contains("more births were dropped a frame than a 64-bit counter holds"),
        "{err}"
    );
    // The column stays a number: u64::MAX, which the warning explains.
    let last = stdout.lines().last().expect("a row");
    assert!(last.ends_with(&u64::MAX.to_string()), "{stdout}");
}
