//! Snapshots of what the compiler emits for every shipped pipeline: each
//! pass's WGSL (`snapshots__{effect}__{pass}.snap`) and the pass
//! description the runtime consumes (`snapshots__{effect}__desc.snap`).
//! Also every pass of the small test inputs in `tests/in/*.ron`
//! (`snapshots__in_{stem}__{pass}.snap`), which cover what no shipped
//! effect uses (`passes: Split`, `Verlet`, the GPU free list's `prepare`
//! pass, a movable collider), as naga's `tests/in` does.
//!
//! After an intended change to code generation, review and accept with
//! `cargo insta review` (or `INSTA_UPDATE=always cargo test --test
//! snapshots`, then read the diff).

use std::path::PathBuf;

use ron::ser::PrettyConfig;
use snowdrift::codegen::CompiledSystem;
use snowdrift::{Compiled, SourceFile};

fn pipelines() -> Vec<PathBuf> {
    ron_files("pipelines")
}

/// `tests/in/*.ron`, sorted.
fn inputs() -> Vec<PathBuf> {
    ron_files("tests/in")
}

fn ron_files(dir: &str) -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no {}/*.ron", dir.display());
    files
}

/// The effect's file stem (`pipelines/snow.ron` -> `snow`).
fn stem(path: &std::path::Path) -> String {
    path.file_stem().unwrap().to_string_lossy().into_owned()
}

fn compile(path: &std::path::Path) -> Compiled {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let rel = path
        .strip_prefix(root)
        .unwrap_or(path)
        .display()
        .to_string();
    let text = std::fs::read_to_string(path).unwrap();
    let file = SourceFile::new(rel, text);
    match snowdrift::compile(&file) {
        Ok(c) => c.compiled,
        Err(d) => panic!("{}", snowdrift::diag::render_all(&d, &file)),
    }
}

fn description(c: &CompiledSystem) -> String {
    ron::ser::to_string_pretty(&c.desc, PrettyConfig::new().struct_names(true))
        .expect("the description serializes")
}

/// Every system of the effect with its snapshot name: `effect` for the
/// one-system form's, `effect.system` in an effect with `systems`.
fn systems(effect: &str, compiled: &Compiled) -> Vec<(String, CompiledSystem)> {
    compiled
        .systems
        .iter()
        .map(|c| {
            let name = match compiled.form {
                snowdrift::ir::Form::Systems => format!("{effect}.{}", c.name()),
                snowdrift::ir::Form::OneSystem => effect.to_string(),
            };
            (name, c.clone())
        })
        .collect()
}

/// Every pass of every system, in order.
fn passes(c: &Compiled) -> Vec<&snowdrift::codegen::CompiledPass> {
    c.systems.iter().flat_map(|s| &s.passes).collect()
}

#[test]
fn wgsl_of_every_pass() {
    for path in pipelines() {
        let effect = stem(&path);
        for (system, compiled) in systems(&effect, &compile(&path)) {
            assert!(!compiled.passes.is_empty(), "{system} has no passes");
            for pass in &compiled.passes {
                let name = format!("{system}__{}", pass.desc.name);
                insta::assert_snapshot!(name, pass.wgsl);
            }
        }
    }
}

#[test]
fn wgsl_of_every_pass_of_the_test_inputs() {
    let mut names = Vec::new();
    for path in inputs() {
        let effect = format!("in_{}", stem(&path));
        for (system, compiled) in systems(&effect, &compile(&path)) {
            assert!(!compiled.passes.is_empty(), "{system} has no passes");
            for pass in &compiled.passes {
                names.push(pass.desc.name.clone());
                let name = format!("{system}__{}", pass.desc.name);
                insta::assert_snapshot!(name, pass.wgsl);
            }
        }
    }
    // What the inputs are for: each of these passes appears somewhere.
    for needed in ["velocity", "position", "prepare"] {
        assert!(
            names.iter().any(|p| p == needed),
            "no test input has a `{needed}` pass"
        );
    }
}

#[test]
fn pass_descriptions() {
    for path in pipelines() {
        let effect = stem(&path);
        for (system, compiled) in systems(&effect, &compile(&path)) {
            insta::assert_snapshot!(format!("{system}__desc"), description(&compiled));
        }
    }
}

#[test]
fn compiling_twice_gives_the_same_bytes() {
    for path in pipelines() {
        let effect = stem(&path);
        let (a, b) = (compile(&path), compile(&path));
        let (pa, pb) = (passes(&a), passes(&b));
        assert_eq!(pa.len(), pb.len(), "{effect}: pass count");
        for (x, y) in pa.iter().zip(&pb) {
            assert_eq!(x.desc.name, y.desc.name, "{effect}: pass order");
            assert!(
                x.wgsl == y.wgsl,
                "{effect}: pass `{}` differs between two compilations",
                x.desc.name
            );
        }
        let descriptions = |c: &Compiled| c.systems.iter().map(description).collect::<Vec<_>>();
        assert_eq!(descriptions(&a), descriptions(&b), "{effect}: description");
        // And on another thread, whose hash maps are seeded differently.
        let p = path.clone();
        let c = std::thread::spawn(move || compile(&p)).join().unwrap();
        let pc = passes(&c);
        let same = pa.iter().zip(&pc).all(|(x, y)| x.wgsl == y.wgsl);
        assert!(same && pa.len() == pc.len(), "{effect}: thread");
        assert_eq!(descriptions(&a), descriptions(&c), "{effect}: description");
    }
}
