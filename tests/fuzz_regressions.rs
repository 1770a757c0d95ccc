//! Inputs the coverage-guided fuzzers (`fuzz/`) found, kept as tests: the
//! ones that once crashed, hung or broke an invariant (each named after
//! what it did, with a comment in `crash_*` files or in the fix saying
//! why), and a small set of interesting ones from the minimised corpus
//! (mutants that still compile, and one of each distinct diagnostic).
//!
//! - `tests/fuzz_regressions/compile/*.ron`: compiled as the `compile`
//!   target does, named `tests/in/fuzz.ron` (so relative texture and mesh
//!   paths resolve the same way). No panic; every diagnostic renders as
//!   `tests/in/fuzz.ron:LINE:COL: error:` at the line and column of its
//!   span; no internal error; an accepted effect's passes parse and
//!   validate with naga again.
//! - `tests/fuzz_regressions/obj/*.obj`: loaded with `mesh::parse_obj` under
//!   the `obj` target's two placements. No panic; an accepted mesh has
//!   triangles, indices in range and finite positions.
//!
//! And each input's outcome is pinned in `NAME.expected` (the diagnostics,
//! or a line saying what was accepted), so a change in what the compiler
//! says about it shows in review. Regenerate with
//! `SNOWDRIFT_BLESS=1 cargo test --test fuzz_regressions` and read the diff.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use naga::valid::{Capabilities, ValidationFlags, Validator};
use snowdrift::diag::SourceFile;
use snowdrift::mesh::{Placement, parse_obj};

/// What the fuzz target calls every input (relative to the crate root,
/// where cargo runs tests).
const NAME: &str = "tests/in/fuzz.ron";

fn dir(kind: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz_regressions")
        .join(kind)
}

fn inputs(kind: &str, ext: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir(kind))
        .unwrap_or_else(|e| panic!("tests/fuzz_regressions/{kind}: {e}"))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    files.sort();
    files
}

fn blessing() -> bool {
    std::env::var_os("SNOWDRIFT_BLESS").is_some_and(|v| v != "0" && !v.is_empty())
}

fn panic_message(e: Box<dyn std::any::Any + Send>) -> String {
    e.downcast_ref::<String>()
        .cloned()
        .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_default()
}

/// 1-based line and column (in characters) of a byte offset.
fn line_col(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, text[start..at].chars().count() + 1)
}

/// The outcome of one compile input, or what is wrong with it.
fn compile_outcome(text: &str) -> Result<String, String> {
    let file = SourceFile::new(NAME, text);
    let result = catch_unwind(AssertUnwindSafe(|| snowdrift::compile(&file)))
        .map_err(|e| format!("panicked: {}", panic_message(e)))?;
    let (diags, accepted) = match &result {
        Ok(c) => (c.warnings.clone(), Some(&c.compiled)),
        Err(ds) => (ds.clone(), None),
    };
    for d in &diags {
        let r = d.render(&file);
        let at = d.span.start as usize;
        if at > text.len() || !text.is_char_boundary(at) || d.span.end as usize > text.len() {
            return Err(format!("span {:?} outside the text:\n{r}", d.span));
        }
        let (l, c) = line_col(text, at);
        let kind = if d.is_error() { "error" } else { "warning" };
        if !r.starts_with(&format!("{NAME}:{l}:{c}: {kind}: ")) {
            return Err(format!("not rendered at {l}:{c}:\n{r}"));
        }
        // The first line holds the whole message: no raw line break or
        // other control character (the fuzzer found "found `\n`").
        if d.message.contains(|c: char| c.is_control()) {
            return Err(format!("a control character in {:?}", d.message));
        }
        if d.message.starts_with("internal error") {
            return Err(format!("internal error:\n{r}"));
        }
    }
    let rendered = snowdrift::diag::render_all(&diags, &file);
    match accepted {
        None if !diags.iter().any(|d| d.is_error()) => Err("failed without an error".into()),
        None => Ok(rendered),
        Some(c) => {
            for p in c.systems.iter().flat_map(|s| &s.passes) {
                let m = naga::front::wgsl::parse_str(&p.wgsl).map_err(|e| {
                    format!("pass `{}`: {}", p.desc.name, e.emit_to_string(&p.wgsl))
                })?;
                Validator::new(ValidationFlags::all(), Capabilities::default())
                    .validate(&m)
                    .map_err(|e| {
                        format!("pass `{}`: {}", p.desc.name, e.emit_to_string(&p.wgsl))
                    })?;
            }
            Ok(format!("accepted: {}{rendered}", snowdrift::summary(c)))
        }
    }
}

/// The `obj` target's placements: none, and one that scales, turns and
/// moves (so overflow in the placement shows).
fn placements() -> [Placement; 2] {
    [
        Placement::default(),
        Placement {
            scale: 2.5,
            rotate_deg: glam::Vec3::new(30.0, 45.0, 60.0),
            translate: glam::Vec3::new(1.0, -2.0, 3.0),
        },
    ]
}

fn obj_outcome(bytes: &[u8]) -> Result<String, String> {
    let mut out = String::new();
    for (k, placement) in placements().iter().enumerate() {
        let r = catch_unwind(AssertUnwindSafe(|| {
            parse_obj(Path::new("fuzz.obj"), bytes, placement)
        }))
        .map_err(|e| format!("panicked: {}", panic_message(e)))?;
        match r {
            Err(e) => out += &format!("placement {k}: error: {e}\n"),
            Ok(l) => {
                let m = &l.mesh;
                let n = m.positions.len();
                if m.triangles.is_empty() {
                    return Err("accepted without triangles".into());
                }
                if let Some(t) = m
                    .triangles
                    .iter()
                    .find(|t| t.iter().any(|&i| i as usize >= n))
                {
                    return Err(format!("triangle {t:?} past {n} positions"));
                }
                if let Some(p) = m.positions.iter().find(|p| !p.is_finite()) {
                    return Err(format!("accepted a position {p}"));
                }
                if m.flat_vertices().iter().flatten().any(|x| !x.is_finite()) {
                    return Err("a flat vertex is not finite".into());
                }
                out += &format!(
                    "placement {k}: {n} positions, {} triangles, {} warnings\n",
                    m.triangles.len(),
                    l.warnings.len()
                );
            }
        }
    }
    Ok(out)
}

/// Compares `actual` with `path.expected` (or writes it when blessing).
fn golden(path: &Path, actual: &str) -> Result<(), String> {
    let expected_path = path.with_extension(format!(
        "{}.expected",
        path.extension().unwrap().to_string_lossy()
    ));
    if blessing() {
        std::fs::write(&expected_path, actual).unwrap();
        return Ok(());
    }
    let expected = std::fs::read_to_string(&expected_path).map_err(|e| {
        format!(
            "{}: {e} (bless with SNOWDRIFT_BLESS=1)",
            expected_path.display()
        )
    })?;
    if expected != actual {
        return Err(format!(
            "outcome changed from {}:\n--- expected\n{expected}--- actual\n{actual}",
            expected_path.display()
        ));
    }
    Ok(())
}

#[test]
fn compile_regressions_fail_cleanly_or_validate() {
    let files = inputs("compile", "ron");
    assert!(!files.is_empty(), "no compile regressions");
    let mut failures = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).expect("UTF-8 input");
        if let Err(e) = compile_outcome(&text).and_then(|o| golden(path, &o)) {
            failures.push(format!("{}: {e}", path.display()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn obj_regressions_load_or_fail_cleanly() {
    let files = inputs("obj", "obj");
    assert!(!files.is_empty(), "no obj regressions");
    let mut failures = Vec::new();
    for path in &files {
        let bytes = std::fs::read(path).unwrap();
        if let Err(e) = obj_outcome(&bytes).and_then(|o| golden(path, &o)) {
            failures.push(format!("{}: {e}", path.display()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn the_checks_catch_what_they_should() {
    // An OBJ whose placement overflows must not be accepted as infinite.
    let far = b"v 3e38 3e38 3e38\nv 0 0 0\nv 1 0 0\nf 1 2 3\n";
    let o = obj_outcome(far).expect("no invariant broken");
    assert!(o.contains("placement 1: error"), "{o}");
    assert!(
        compile_outcome("Effect(")
            .expect("a clean error")
            .contains(":1:")
    );
    assert_eq!(line_col("a\nbc", 3), (2, 2));
}
