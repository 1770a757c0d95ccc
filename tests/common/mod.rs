//! Shared by the test binaries: one headless device per binary, small
//! helpers for inline effects and variants of effect files, the one
//! random generator ([`rng`]), the one way to run the binary ([`cli`]) and
//! to run a WGSL kernel ([`kernel`]).
//!
//! The device is opened once, lazily, on Vulkan (Mesa lavapipe on machines
//! without a GPU). Without an adapter every test that needs it panics with
//! the reason: these tests never skip.

#![allow(dead_code)] // each test binary uses a different part of this

pub mod app;
pub mod cli;
pub mod kernel;
pub mod rng;

use std::sync::OnceLock;

use snowdrift::runtime::{Backend, Gpu, Particles, RunningSystem, Simulation, StepStats};
use snowdrift::{Compiled, Overrides};

/// The one device of this test binary.
pub fn gpu() -> &'static Gpu {
    static GPU: OnceLock<Gpu> = OnceLock::new();
    GPU.get_or_init(|| match Gpu::headless(Backend::Vulkan) {
        Ok(gpu) => gpu,
        Err(e) => panic!("the GPU tests need a Vulkan adapter (lavapipe) and found none: {e}"),
    })
}

/// Compiles inline RON, panicking with the rendered diagnostics on failure.
pub fn compile(text: &str) -> Compiled {
    compile_with(text, &Overrides::default())
}

pub fn compile_with(text: &str, overrides: &Overrides) -> Compiled {
    let file = snowdrift::SourceFile::new("inline.ron", text);
    match snowdrift::compile_with(&file, overrides) {
        Ok(c) => c.compiled,
        Err(d) => panic!(
            "test effect does not compile:\n{}\n{text}",
            snowdrift::diag::render_all(&d, &file)
        ),
    }
}

pub fn sim(compiled: &Compiled) -> Simulation {
    Simulation::new(gpu(), compiled).unwrap_or_else(|e| panic!("Simulation::new: {e}"))
}

pub fn step(sim: &mut Simulation, dt: f32) {
    sim.step(dt)
        .unwrap_or_else(|e| panic!("step {}: {e}", sim.steps()));
}

pub fn steps(sim: &mut Simulation, n: u32, dt: f32) {
    for _ in 0..n {
        step(sim, dt);
    }
}

/// The one compiled system of an effect in the one-system form (most test
/// effects are): panics for an effect of several.
#[track_caller]
pub fn one(c: &Compiled) -> &snowdrift::codegen::CompiledSystem {
    let n = c.systems.len();
    assert_eq!(n, 1, "a test of one system, given an effect of {n}");
    &c.systems[0]
}

/// The one running system of `sim`, to read (see [`only`]).
#[track_caller]
pub fn one_running(sim: &Simulation) -> &RunningSystem {
    let n = sim.systems().len();
    assert_eq!(n, 1, "a test of one system, given an effect of {n}");
    &sim.systems()[0]
}

/// The one system of an effect in the one-system form (most test effects
/// are): panics for an effect of several.
#[track_caller]
pub fn only(sim: &mut Simulation) -> &mut RunningSystem {
    let n = sim.systems().len();
    assert_eq!(n, 1, "a test of one system, given an effect of {n}");
    &mut sim.systems_mut()[0]
}

/// The live particles of the one system (see [`only`]).
#[track_caller]
pub fn particles(sim: &mut Simulation) -> Particles {
    let steps = sim.steps();
    only(sim)
        .particles()
        .unwrap_or_else(|e| panic!("particles() after step {steps}: {e}"))
}

/// The particles of system `name`.
#[track_caller]
pub fn particles_of(sim: &mut Simulation, name: &str) -> Particles {
    sim.system_mut(name)
        .unwrap_or_else(|| panic!("no system `{name}`"))
        .particles()
        .unwrap_or_else(|e| panic!("particles() of `{name}`: {e}"))
}

/// Every step's stats of the one system, waiting for the ones in flight.
#[track_caller]
pub fn stats(sim: &mut Simulation) -> Vec<StepStats> {
    sim.finish().unwrap_or_else(|e| panic!("finish(): {e}"));
    only(sim).stats().to_vec()
}

/// `text` with its one occurrence of `from` replaced by `to`. Panics when
/// `from` occurs no times or more than once: a variant built by replacing
/// text in an effect must not silently be the original (or change more than
/// meant) when that effect is edited.
#[track_caller]
pub fn replace_once(text: &str, from: &str, to: &str) -> String {
    let n = text.matches(from).count();
    assert_eq!(n, 1, "`{from}` occurs {n} times, not once, in:\n{text}");
    text.replacen(from, to, 1)
}

/// A shipped effect's text (`pipelines/FILE`), and the same text with the
/// node that starts `start` (up to the line that closes it, `        ),`)
/// replaced by `expansion`: how the README's expansions of a node are
/// held to the node.
pub fn expand_node(file: &str, start: &str, expansion: &str) -> (String, String) {
    let path = format!("{}/pipelines/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let at = text
        .find(start)
        .unwrap_or_else(|| panic!("no `{start}` in {path}"));
    let close = "\n        ),\n";
    let end = at + text[at..].find(close).expect("the node's end") + close.len();
    let expanded = format!("{}{expansion}{}", &text[..at], &text[end..]);
    (text, expanded)
}

/// The particles of an effect's text, read as the file `path` (where its
/// meshes are found from), after `n` steps of `dt` from its start.
pub fn particles_after(path: &str, text: &str, n: u32, dt: f32) -> Particles {
    let file = snowdrift::SourceFile::new(path, text);
    let compiled = snowdrift::compile(&file)
        .unwrap_or_else(|d| panic!("{}\n{text}", snowdrift::diag::render_all(&d, &file)))
        .compiled;
    let mut s = sim(&compiled);
    steps(&mut s, n, dt);
    particles(&mut s)
}

pub fn length(v: [f32; 3]) -> f64 {
    v.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt()
}

pub fn dist(a: [f32; 3], b: [f64; 3]) -> f64 {
    (0..3)
        .map(|i| (a[i] as f64 - b[i]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// A RON vector literal `(x, y, z)` with enough digits to round-trip.
pub fn v3(v: [f64; 3]) -> String {
    format!("({:?}, {:?}, {:?})", v[0], v[1], v[2])
}
