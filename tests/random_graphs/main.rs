//! Random effect graphs, valid and almost valid, compiled and run.
//!
//! A seeded generator writes whole effect files: every node kind (Spawn
//! with every shape, Value, Gravity, Drag, Wind, Attractor and Vortex with
//! every falloff, Turbulence with both noises, Force, Set, Collide with
//! every collider and contact, Kill with every rule), every input form
//! (numbers, vectors, `Const`, `Param`, `Node`, `Attr`, `Expr` and bare
//! strings, `Uniform`, `Gradient`), random top-level settings (allocator,
//! pass layout, integrator, time step, sort, render, view) and author
//! attributes and parameters of every type.
//!
//! About a third of the files get exactly one value out of its range (a
//! negative drag, a zero normal, a restitution of 1.5, a lifetime of 0, a
//! cone angle of 200, an unknown node, ..). The generator knows the byte
//! offset of that value, so the test asserts that the compiler rejects the
//! file with an error *at that value*, rendered as `NAME:LINE:COL: error:`
//! with the right line and column. Every other file must be accepted; its
//! passes must parse and validate with naga again, and it must run for a
//! few frames on the Vulkan adapter (lavapipe) with every attribute of
//! every live particle finite, lifetimes positive, ages no older than the
//! run and, under `Kill(Age)`, no older than the lifetime.
//!
//! **Author-made NaN versus compiler-made NaN.** The random expressions are
//! restricted to total functions on bounded values, so *no* expression the
//! generator writes can produce a NaN or an infinity: state reads (position,
//! velocity, attributes, age) enter through `clamp(.., -50, 50)`; a product
//! has a factor of magnitude at most 1 (`sin`, `cos`, `tanh`, `saturate`,
//! `fract`, `noise`, `rand()`, ..); divisors and `mod` are `1 + abs(..)`;
//! `sqrt` and `log` see `abs(..)` and `1 + abs(..)`; `asin`/`acos` see
//! values in [-1, 1]; `exp`, `sinh`, `cosh`, `pow` only bounded ones;
//! `normalize` a vector that cannot be zero; `smoothstep` and `clamp` have
//! constant edges in order; and inputs that must not be negative (drag,
//! coupling, sprite size) are non-negative by construction. Every value
//! node is itself clamped. So any non-finite attribute is the compiler's
//! or the runtime's doing (a collider, a spawn shape, integration, the
//! allocator), and the test fails on it. Authors *can* write `log(0.0)`:
//! that is not what this test is about.
//!
//! The suite runs `CASES` files (a minute or less on lavapipe with two
//! cores); `SNOWDRIFT_RANDOM_GRAPHS=N` runs N instead and
//! `SNOWDRIFT_RANDOM_SEED` moves the seeds, for a longer hunt. A failure
//! prints the case number and the whole file, and
//! `SNOWDRIFT_RANDOM_CASE=K` reruns case K alone.

#[path = "../common/mod.rs"]
mod common;
mod exprs;
mod nodes;

use naga::valid::{Capabilities, ValidationFlags, Validator};
use snowdrift::diag::SourceFile;
use snowdrift::runtime::Simulation;

/// Files per test run (GPU runs only for the accepted ones).
const CASES: u64 = 60;
/// Frames each accepted effect runs.
const FRAMES: u32 = 6;

fn env_u64(name: &str) -> Option<u64> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

/// splitmix64: a seed per case, the same on every machine.
struct Rng(u64);

impl Rng {
    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub(crate) fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    pub(crate) fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }
    /// Uniform in [lo, hi).
    pub(crate) fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }
    pub(crate) fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ty {
    F32,
    V2,
    V3,
    V4,
}

impl Ty {
    pub(crate) fn width(self) -> usize {
        match self {
            Ty::F32 => 1,
            Ty::V2 => 2,
            Ty::V3 => 3,
            Ty::V4 => 4,
        }
    }
    pub(crate) fn of_width(n: usize) -> Ty {
        [Ty::F32, Ty::V2, Ty::V3, Ty::V4][n - 1]
    }
    pub(crate) fn file_name(self) -> &'static str {
        match self {
            Ty::F32 => "F32",
            Ty::V2 => "Vec2",
            Ty::V3 => "Vec3",
            Ty::V4 => "Vec4",
        }
    }
}

const NUMERIC: [Ty; 4] = [Ty::F32, Ty::V2, Ty::V3, Ty::V4];

/// Where an input is read: what it may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ctx {
    /// A Spawn's `init`: randomness and `direction`.
    Birth,
    /// An operation: randomness, no `direction`.
    Update,
    /// `render` and the sort key: neither.
    Frame,
}

/// Markers around the one out-of-range value (removed before compiling).
const BAD_OPEN: char = '\u{1}';
const BAD_CLOSE: char = '\u{2}';

struct Gen {
    rng: Rng,
    /// Author attributes.
    attrs: Vec<(String, Ty)>,
    /// Parameters with their values (all in [-10, 10]; `nonneg` ones >= 0).
    params: Vec<(String, Ty, bool)>,
    /// Value nodes so far: name, type, whether it uses randomness, the
    /// attributes it reads.
    values: Vec<(String, Ty, bool, Vec<String>)>,
    /// Attributes the init being written must not read (the ones written
    /// after it), so initial values never depend on each other in a cycle.
    forbidden: Vec<String>,
    /// Attributes read by the expression being written.
    reads: Vec<String>,
    /// Whether the one bad value may still be placed.
    bad_left: bool,
    /// Chance in percent of placing it at each range-checked site.
    bad_chance: u64,
    /// What the bad value is, for the failure message.
    bad_what: Option<String>,
    /// Whether some `Set` writes `lifetime` (ages may then pass it).
    sets_lifetime: bool,
    uses_mesh: bool,
}

/// One generated file and what the compiler must say about it.
struct Case {
    text: String,
    /// `Some((offset, what))`: the byte offset of the out-of-range value.
    bad: Option<(usize, String)>,
    kill_age: bool,
    sets_lifetime: bool,
}

fn f(x: f64) -> String {
    format!("{x:.3}")
}

impl Gen {
    pub(crate) fn new(seed: u64) -> Gen {
        let mut rng = Rng(seed);
        let bad = rng.chance(35);
        Gen {
            rng,
            attrs: Vec::new(),
            params: Vec::new(),
            values: Vec::new(),
            forbidden: Vec::new(),
            reads: Vec::new(),
            bad_left: bad,
            bad_chance: 12,
            bad_what: None,
            sets_lifetime: false,
            uses_mesh: false,
        }
    }

    /// `good` normally; at a range-checked site, now and then (once per
    /// file) `bad` between markers instead.
    pub(crate) fn site(
        &mut self,
        good: String,
        bad: impl FnOnce(&mut Rng) -> String,
        what: &str,
    ) -> String {
        if self.bad_left && self.rng.chance(self.bad_chance) {
            self.bad_left = false;
            let b = bad(&mut self.rng);
            self.bad_what = Some(format!("{what}: {b}"));
            format!("{BAD_OPEN}{b}{BAD_CLOSE}")
        } else {
            good
        }
    }

    pub(crate) fn num(&mut self, lo: f64, hi: f64) -> String {
        f(self.rng.range(lo, hi))
    }

    pub(crate) fn vec_lit(&mut self, n: usize, lo: f64, hi: f64) -> String {
        let c: Vec<String> = (0..n).map(|_| self.num(lo, hi)).collect();
        format!("({})", c.join(", "))
    }

    /// A direction: never near zero unless bad.
    pub(crate) fn direction(&mut self, what: &str) -> String {
        let mut v = [0.0; 3];
        while (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) < 0.01f64 {
            v = [0, 1, 2].map(|_| self.rng.range(-1.0, 1.0));
        }
        let good = format!("({}, {}, {})", f(v[0]), f(v[1]), f(v[2]));
        self.site(good, |_| "(0.0, 0.0, 0.0)".into(), what)
    }

    pub(crate) fn positive(&mut self, lo: f64, hi: f64, what: &str) -> String {
        let good = self.num(lo, hi);
        self.site(good, |r| f(-r.range(0.0, 3.0)), what)
    }

    pub(crate) fn non_negative(&mut self, lo: f64, hi: f64, what: &str) -> String {
        let good = self.num(lo, hi);
        self.site(good, |r| f(-r.range(0.01, 3.0)), what)
    }

    pub(crate) fn unit(&mut self, what: &str) -> String {
        let good = self.num(0.0, 1.0);
        self.site(
            good,
            |r| {
                if r.chance(50) {
                    f(r.range(1.01, 3.0))
                } else {
                    f(-r.range(0.01, 3.0))
                }
            },
            what,
        )
    }

    pub(crate) fn half_extents(&mut self, what: &str) -> String {
        let good = self.vec_lit(3, 0.2, 2.0);
        self.site(
            good,
            |r| format!("({}, 0.0, {})", f(r.range(0.2, 2.0)), f(r.range(0.2, 2.0))),
            what,
        )
    }
}

/// What happened to one file.
#[derive(Debug, Default)]
struct Counts {
    cases: u64,
    accepted: u64,
    rejected: u64,
    ran: u64,
    particles: u64,
    stateless: u64,
    frames: u64,
    with_mesh: u64,
}

fn validate_again(c: &snowdrift::Compiled) -> Result<(), String> {
    for p in &common::one(c).passes {
        let module = naga::front::wgsl::parse_str(&p.wgsl).map_err(|e| {
            format!(
                "pass `{}` does not parse: {}",
                p.desc.name,
                e.emit_to_string(&p.wgsl)
            )
        })?;
        Validator::new(ValidationFlags::all(), Capabilities::default())
            .validate(&module)
            .map_err(|e| {
                format!(
                    "pass `{}` does not validate: {}",
                    p.desc.name,
                    e.emit_to_string(&p.wgsl)
                )
            })?;
    }
    Ok(())
}

/// The file's 1-based line and column (in characters) of a byte offset.
fn line_col(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, text[start..at].chars().count() + 1)
}

fn run_case(id: u64, seed: u64, counts: &mut Counts) -> Result<(), String> {
    let case = Gen::new(seed).case(id);
    counts.cases += 1;
    let name = "random.ron";
    let file = SourceFile::new(name, case.text.as_str());
    let result = snowdrift::compile(&file);
    let rendered = |ds: &[snowdrift::Diagnostic]| snowdrift::diag::render_all(ds, &file);
    match (result, &case.bad) {
        (Err(ds), Some((at, what))) => {
            counts.rejected += 1;
            let (line, col) = line_col(&case.text, *at);
            let here = format!("{name}:{line}:{col}: error: ");
            let found = ds.iter().any(|d| {
                d.is_error() && d.span.start as usize == *at && d.render(&file).starts_with(&here)
            });
            if !found {
                return Err(format!(
                    "rejected, but no error at the bad value ({what}) at {line}:{col}:\n{}",
                    rendered(&ds)
                ));
            }
            // Every diagnostic is well formed, at a place in the text.
            for d in &ds {
                let r = d.render(&file);
                let (l, c) = line_col(&case.text, d.span.start as usize);
                if !r.starts_with(&format!("{name}:{l}:{c}: ")) {
                    return Err(format!("a diagnostic not at {l}:{c}:\n{r}"));
                }
            }
            Ok(())
        }
        (Err(ds), None) => Err(format!("a valid file was rejected:\n{}", rendered(&ds))),
        (Ok(_), Some((at, what))) => {
            let (line, col) = line_col(&case.text, *at);
            Err(format!(
                "accepted with a bad value ({what}) at {line}:{col}"
            ))
        }
        (Ok(c), None) => {
            counts.accepted += 1;
            validate_again(&c.compiled)?;
            if c.compiled.systems.iter().all(|s| s.desc.is_stateless()) {
                counts.stateless += 1;
            }
            if case.text.contains("Mesh(") {
                counts.with_mesh += 1;
            }
            run_on_gpu(&c.compiled, &case, counts)
        }
    }
}

fn run_on_gpu(
    compiled: &snowdrift::Compiled,
    case: &Case,
    counts: &mut Counts,
) -> Result<(), String> {
    let mut sim =
        Simulation::new(common::gpu(), compiled).map_err(|e| format!("Simulation::new: {e}"))?;
    let dt = compiled.time_step;
    for k in 0..FRAMES {
        sim.step(dt).map_err(|e| format!("step {k}: {e}"))?;
    }
    let p = common::only(&mut sim)
        .particles()
        .map_err(|e| format!("particles: {e}"))?;
    counts.ran += 1;
    counts.frames += FRAMES as u64;
    counts.particles += p.len() as u64;
    if p.len() as u32 > common::one(compiled).desc.capacity {
        return Err(format!(
            "{} particles, capacity {}",
            p.len(),
            common::one(compiled).desc.capacity
        ));
    }
    let run_time = FRAMES as f32 * dt;
    for i in 0..p.len() {
        let row = p.row(i);
        if let Some(j) = row.iter().position(|x| !x.is_finite()) {
            return Err(format!(
                "slot {}: `{}` = {} after {FRAMES} frames (row {row:?}, columns {:?})",
                p.slots[i], p.columns[j], row[j], p.columns
            ));
        }
        let (age, life) = (p.age(i), p.lifetime(i));
        if !(life > 0.0 && age >= 0.0 && age <= run_time * 1.0001 + 1e-6) {
            return Err(format!(
                "slot {}: age {age}, lifetime {life} after {run_time} s",
                p.slots[i]
            ));
        }
        if case.kill_age && !case.sets_lifetime && age > life {
            return Err(format!(
                "slot {}: age {age} past its lifetime {life} under Kill(Age)",
                p.slots[i]
            ));
        }
    }
    Ok(())
}

#[test]
fn random_graphs_compile_run_or_are_rejected_at_the_value() {
    let base = env_u64("SNOWDRIFT_RANDOM_SEED").unwrap_or(0x6A5F_0000);
    let cases = env_u64("SNOWDRIFT_RANDOM_GRAPHS").unwrap_or(CASES);
    let only = env_u64("SNOWDRIFT_RANDOM_CASE");
    let mut counts = Counts::default();
    let mut failures = Vec::new();
    for id in 0..cases {
        if only.is_some_and(|k| k != id) {
            continue;
        }
        let seed = base.wrapping_add(id.wrapping_mul(0x1_0001));
        if let Err(why) = run_case(id, seed, &mut counts) {
            let text = Gen::new(seed).case(id).text;
            failures.push(format!("case {id}: {why}\n--- file ---\n{text}--- end ---"));
            if failures.len() >= 5 {
                break;
            }
        }
    }
    println!("random graphs: {counts:?}");
    assert!(
        failures.is_empty(),
        "{} of {} random graphs failed:\n\n{}",
        failures.len(),
        counts.cases,
        failures.join("\n\n")
    );
    if only.is_none() {
        // The mix must exercise both sides, or the test proves little.
        assert!(counts.accepted * 3 >= counts.cases, "{counts:?}");
        assert!(counts.rejected * 10 >= counts.cases, "{counts:?}");
        assert!(counts.particles > 0, "{counts:?}");
    }
}

#[test]
fn the_generator_is_deterministic_and_marks_the_bad_value() {
    let a = Gen::new(42).case(0);
    let b = Gen::new(42).case(0);
    assert_eq!(a.text, b.text);
    assert!(!a.text.contains([BAD_OPEN, BAD_CLOSE]));
    // Some seed yields a bad value, and its offset lies in the text.
    let bad = (0..200)
        .map(|s| Gen::new(s).case(s))
        .find_map(|c| c.bad.map(|(at, _)| (at, c.text)))
        .expect("no seed produced a bad value");
    assert!(bad.0 < bad.1.len());
    assert_eq!(line_col("ab\ncd", 4), (2, 2));
}
