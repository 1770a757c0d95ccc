//! Golden diagnostics: every effect in `tests/wrong/` is wrong on purpose,
//! and `NAME.expected` next to it holds the exact text `snowdrift check`
//! prints for it. Adding a `.ron` file (and blessing it) adds a test.
//!
//! Regenerate the expected files after an intended change with
//!
//! ```text
//! SNOWDRIFT_BLESS=1 cargo test --test diagnostics
//! ```
//!
//! and read the diff before committing it.

mod common;

use std::path::{Path, PathBuf};

use common::cli::snowdrift;
use snowdrift::SourceFile;

/// Wrong files, as paths relative to the crate root (what diagnostics show).
fn wrong_files() -> Vec<String> {
    let dir = root().join("tests/wrong");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
        .map(|e| {
            e.expect("directory entry")
                .file_name()
                .into_string()
                .unwrap()
        })
        .filter(|n| n.ends_with(".ron"))
        .map(|n| format!("tests/wrong/{n}"))
        .collect();
    files.sort();
    files
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn expected_path(input: &str) -> PathBuf {
    root().join(Path::new(input).with_extension("expected"))
}

fn blessing() -> bool {
    std::env::var_os("SNOWDRIFT_BLESS").is_some_and(|v| v != "0" && !v.is_empty())
}

/// Compiles `input` (relative to the crate root) through the library and
/// returns what `snowdrift check` would print on stderr, or `Err` if the
/// effect unexpectedly compiled.
fn render(input: &str) -> Result<String, String> {
    let text = std::fs::read_to_string(root().join(input))
        .unwrap_or_else(|e| panic!("cannot read {input}: {e}"));
    let file = SourceFile::new(input, text);
    match snowdrift::compile(&file) {
        Ok(c) => Err(format!(
            "{input} compiled, but every file in tests/wrong/ must fail\n{}",
            snowdrift::diag::render_all(&c.warnings, &file)
        )),
        Err(diags) => {
            if !diags.iter().any(|d| d.is_error()) {
                return Err(format!("{input} failed without any error diagnostic"));
            }
            Ok(snowdrift::diag::render_all(&diags, &file))
        }
    }
}

/// Checks one wrong file against its expected text; `Err` describes every
/// way it does not match.
fn check(input: &str, expected: &str) -> Result<(), String> {
    let actual = render(input)?;
    check_first_line(input, &actual)?;
    if actual != expected {
        return Err(format!(
            "{input}: diagnostics differ from {} (- expected, + actual):\n{}",
            expected_path(input).display(),
            diff(expected, &actual)
        ));
    }
    Ok(())
}

/// The first line must be `FILE:LINE:COL: error: MESSAGE`, with LINE and
/// COL inside the file.
fn check_first_line(input: &str, rendered: &str) -> Result<(), String> {
    let first = rendered.lines().next().unwrap_or("");
    let bad = |why: &str| Err(format!("{input}: first line {first:?} {why}"));
    let Some(rest) = first.strip_prefix(&format!("{input}:")) else {
        return bad("does not start with the file name");
    };
    let Some((place, message)) = rest.split_once(": error: ") else {
        return bad("is not an error");
    };
    if message.trim().is_empty() {
        return bad("has no message");
    }
    let nums: Vec<usize> = place.split(':').filter_map(|n| n.parse().ok()).collect();
    let [line, col] = nums[..] else {
        return bad("has no LINE:COL");
    };
    let text = std::fs::read_to_string(root().join(input)).unwrap();
    let lines: Vec<&str> = text.split('\n').collect();
    if line == 0 || line > lines.len() {
        return bad("points at a line outside the file");
    }
    if col == 0 || col > lines[line - 1].chars().count() + 1 {
        return bad("points at a column outside its line");
    }
    Ok(())
}

/// A line diff (longest common subsequence), enough to read a change.
fn diff(expected: &str, actual: &str) -> String {
    let a: Vec<&str> = expected.lines().collect();
    let b: Vec<&str> = actual.lines().collect();
    let mut lcs = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for i in (0..a.len()).rev() {
        for j in (0..b.len()).rev() {
            lcs[i][j] = if a[i] == b[j] {
                lcs[i + 1][j + 1] + 1
            } else {
                lcs[i + 1][j].max(lcs[i][j + 1])
            };
        }
    }
    let (mut i, mut j) = (0, 0);
    let mut out = String::new();
    while i < a.len() || j < b.len() {
        if i < a.len() && j < b.len() && a[i] == b[j] {
            out += &format!("  {}\n", a[i]);
            i += 1;
            j += 1;
        } else if j < b.len() && (i == a.len() || lcs[i][j + 1] >= lcs[i + 1][j]) {
            out += &format!("+ {}\n", b[j]);
            j += 1;
        } else {
            out += &format!("- {}\n", a[i]);
            i += 1;
        }
    }
    if expected.ends_with('\n') != actual.ends_with('\n') {
        out += "(the two differ in the final line break)\n";
    }
    out
}

#[test]
fn every_wrong_file_prints_its_expected_diagnostics() {
    let files = wrong_files();
    assert!(
        files.len() >= 14,
        "tests/wrong/ should hold at least 14 wrong effects, found {}",
        files.len()
    );
    let mut failures = Vec::new();
    for input in &files {
        let path = expected_path(input);
        if blessing() {
            match render(input) {
                Ok(text) => std::fs::write(&path, text)
                    .unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display())),
                Err(e) => failures.push(e),
            }
            continue;
        }
        let expected = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) => {
                failures.push(format!(
                    "{input}: no expected output at {} ({e}); run with SNOWDRIFT_BLESS=1",
                    path.display()
                ));
                continue;
            }
        };
        if let Err(e) = check(input, &expected) {
            failures.push(e);
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} wrong files failed:\n\n{}",
        failures.len(),
        files.len(),
        failures.join("\n")
    );
}

#[test]
fn every_expected_file_has_its_effect() {
    let dir = root().join("tests/wrong");
    let orphans: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "expected"))
        .filter(|p| !p.with_extension("ron").exists())
        .map(|p| p.display().to_string())
        .collect();
    assert!(
        orphans.is_empty(),
        "expected files without a .ron: {orphans:?}"
    );
}

#[test]
fn every_wrong_file_reports_an_error_first() {
    for input in wrong_files() {
        let text = render(&input).unwrap_or_else(|e| panic!("{e}"));
        check_first_line(&input, &text).unwrap_or_else(|e| panic!("{e}"));
    }
}

#[test]
fn the_checker_itself_notices_a_difference() {
    // Guards the harness: a wrong expectation must be reported, with a diff.
    let input = "tests/wrong/negative_rate.ron";
    let e = check(input, "not what it prints\n").unwrap_err();
    assert!(e.contains("- not what it prints"), "{e}");
    assert!(e.contains("+ tests/wrong/negative_rate.ron:"), "{e}");
    assert!(check_first_line(input, "negative_rate.ron:1:1: error: x").is_err());
    assert!(check_first_line(input, &format!("{input}:1:1: warning: x")).is_err());
    assert!(check_first_line(input, &format!("{input}:999:1: error: x")).is_err());
    assert!(check_first_line(input, &format!("{input}:1:1: error: x")).is_ok());
}

#[test]
fn the_binary_prints_the_same_diagnostics_and_fails() {
    let input = "tests/wrong/misspelt_node_reference.ron";
    let out = snowdrift(["check", input]);
    let stderr = out.stderr;
    assert_eq!(out.code, Some(1), "stderr:\n{stderr}");
    // The binary and the library agree, and both match the golden file
    // (which a concurrent bless run may be rewriting: then it is not read).
    assert_eq!(stderr, render(input).unwrap());
    if !blessing() {
        let expected = std::fs::read_to_string(expected_path(input)).unwrap();
        assert_eq!(stderr, expected);
    }
    assert!(out.stdout.is_empty(), "a failed check prints no summary");
}

#[test]
fn the_binary_accepts_every_shipped_pipeline() {
    let mut pipelines: Vec<String> = std::fs::read_dir(root().join("pipelines"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".ron"))
        .map(|n| format!("pipelines/{n}"))
        .collect();
    pipelines.sort();
    assert!(!pipelines.is_empty(), "no pipelines/*.ron found");
    for p in &pipelines {
        let out = snowdrift(["check", p]);
        let stderr = &out.stderr;
        assert_eq!(out.code, Some(0), "{p} failed:\n{stderr}");
        assert!(!stderr.contains("error"), "{p} printed errors:\n{stderr}");
        let stdout = &out.stdout;
        // One line per system: an effect with `systems` has one `System(`
        // per system.
        let text = std::fs::read_to_string(root().join(p)).unwrap();
        let systems = text.matches("System(").count().max(1);
        assert_eq!(
            stdout.lines().count(),
            systems,
            "{p}: one summary line per system, got {stdout:?}"
        );
    }
}

/// An effect whose emitter's lifetime reads `lifetime` and whose `nodes`
/// also hold `values` (lines `"name": Value(..),`), one node per line: the
/// first value is on line 6.
fn effect_with_values(values: &[String], lifetime: &str) -> String {
    let mut text = String::from("Effect(\n    name: \"values\",\n    capacity: 64,\n");
    text += "    attributes: { \"size\": F32 },\n    nodes: {\n";
    for v in values {
        text += &format!("        {v}\n");
    }
    text += "        \"emit\": Spawn(rate: 10.0, shape: Point((0, 0, 0)), init: {\n";
    text += &format!("            \"lifetime\": \"{lifetime}\",\n");
    text += "            \"size\": \"v0 * 0.01\",\n";
    text += "        }),\n        \"expire\": Kill(Age),\n    },\n";
    text += "    update: [\"expire\"],\n)\n";
    text
}

#[test]
fn values_that_share_inputs_are_lowered_once_each() {
    // Each value reads the one before twice: walking through the value
    // nodes instead of summarising each once would take 2^40 steps.
    let mut values = vec![r#""v0": Value(1.0),"#.to_string()];
    for k in 1..40 {
        values.push(format!(
            r#""v{k}": Value("v{p} * 0.5 + v{p} * 0.5"),"#,
            p = k - 1
        ));
    }
    let text = effect_with_values(&values, "v39");
    let start = std::time::Instant::now();
    let c = snowdrift::compile_str("shared.ron", &text)
        .unwrap_or_else(|(f, d)| panic!("{}", snowdrift::diag::render_all(&d, &f)));
    let ir = &common::one(&c.compiled).ir;
    assert_eq!(ir.values.len(), 40);
    assert!(ir.cpu_lifetimes, "the lifetime is computable at birth");
    // The CPU evaluates each value once too: (0.5 + 0.5) forty times over.
    let lifetime = ir.emitters[0].init[0].1;
    let v = snowdrift::ir::eval::eval(ir, lifetime, &snowdrift::ir::eval::Constants);
    assert_eq!(v.map(|v| v[0]), Some(1.0));
    assert!(
        start.elapsed() < std::time::Duration::from_secs(60),
        "took {:?}",
        start.elapsed()
    );
}

#[test]
fn a_chain_of_250_values_compiles() {
    // A plain reference costs two levels (the input, the name): 250 values
    // nest 499 levels, inside the limit of 512.
    assert_eq!(snowdrift::ir::MAX_NESTING, 512);
    let mut values = vec![r#""v0": Value(1.0),"#.to_string()];
    for k in 1..250 {
        values.push(format!(r#""v{k}": Value("v{}"),"#, k - 1));
    }
    let text = effect_with_values(&values, "abs(v249) + 1.0");
    let c = snowdrift::compile_str("chain250.ron", &text)
        .unwrap_or_else(|(f, d)| panic!("{}", snowdrift::diag::render_all(&d, &f)));
    assert_eq!(common::one(&c.compiled).ir.values.len(), 250);
}

#[test]
fn a_long_value_chain_is_an_error_at_the_node_past_the_limit() {
    // 100 000 values, each reading the one before; the emitter reads the
    // last. Lowering stops instead of overflowing the stack.
    let n = 100_000;
    let mut values = vec![r#""v0": Value(1.0),"#.to_string()];
    for k in 1..n {
        values.push(format!(r#""v{k}": Value("v{}"),"#, k - 1));
    }
    let text = effect_with_values(&values, &format!("v{}", n - 1));
    let start = std::time::Instant::now();
    let Err((file, diags)) = snowdrift::compile_str("chain.ron", &text) else {
        panic!("a chain of {n} values compiled");
    };
    let rendered = snowdrift::diag::render_all(&diags, &file);
    let firsts: Vec<&str> = rendered
        .lines()
        .filter(|l| l.starts_with("chain.ron:"))
        .collect();
    // Line of value k: 6 + k; a plain reference costs two levels. From the
    // emitter down, lowering stops 512 values down (2 x 512 levels: more
    // than any accepted file reaches); from the unused bottom of the chain
    // up, v256 is the first value past 512 levels.
    assert_eq!(
        firsts,
        [
            "chain.ron:262:9: error: value `v256` nests more than 512 levels deep",
            "chain.ron:99494:25: error: value `v99999` nests more than 512 levels deep",
        ],
        "{}",
        &rendered[..rendered.len().min(4000)]
    );
    assert!(rendered.contains("here, in `v99488`, 512 Value nodes down"));
    assert!(rendered.contains("513 levels, with the Value nodes it reads"));
    assert!(
        start.elapsed() < std::time::Duration::from_secs(60),
        "took {:?}",
        start.elapsed()
    );
}

#[test]
fn nested_random_ranges_stay_small() {
    // `Uniform(Uniform(..), ..)` 40 deep: a range that read its low end
    // twice would write 2^40 copies of the innermost one into the shader.
    let mut input = "Uniform(1.0, 2.0)".to_string();
    for _ in 0..40 {
        input = format!("Uniform({input}, 3.0)");
    }
    let values = [format!(r#""v0": Value({input}),"#)];
    let text = effect_with_values(&values, "2.0");
    let c = snowdrift::compile_str("ranges.ron", &text)
        .unwrap_or_else(|(f, d)| panic!("{}", snowdrift::diag::render_all(&d, &f)));
    let birth = &common::one(&c.compiled)
        .pass("birth")
        .expect("a birth pass")
        .wgsl;
    assert!(
        birth.len() < 100_000,
        "birth shader is {} bytes",
        birth.len()
    );
    // One random site per range (each written at most twice).
    let sites: std::collections::BTreeSet<&str> = birth
        .match_indices("rand01(rng, ")
        .map(|(i, _)| &birth[i..i + birth[i..].find('u').unwrap_or(0)])
        .collect();
    // (Sites from 65536 up are the spawn shape's own.)
    let ranges: Vec<&&str> = sites
        .iter()
        .filter(|s| {
            s["rand01(rng, ".len()..]
                .parse::<u32>()
                .is_ok_and(|n| n < 65536)
        })
        .collect();
    assert_eq!(ranges.len(), 41, "{sites:?}");
    assert!(
        birth.matches("rand01(rng, ").count() < 100,
        "linear, not 2^40"
    );
}

#[test]
fn the_deepest_nesting_everywhere_is_an_error_not_a_stack_overflow() {
    // Every limit at once: a chain of 64 values, each reading the one
    // before from under 55 nested `Uniform`s (the file's nesting limit)
    // and 60 unary minus signs (the expression's), on a thread with the
    // stack a test thread gets by default.
    let mut values = vec![r#""v0": Value(1.0),"#.to_string()];
    for k in 1..64 {
        let mut input = format!("\"{}v{}\"", "-".repeat(60), k - 1);
        for _ in 0..55 {
            input = format!("Uniform({input}, 100.0)");
        }
        values.push(format!(r#""v{k}": Value({input}),"#));
    }
    let text = effect_with_values(&values, "abs(v63) + 1.0");
    let result = std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(move || match snowdrift::compile_str("nested.ron", &text) {
            Ok(_) => Err("compiled".to_string()),
            Err((f, d)) => Ok(snowdrift::diag::render_all(&d, &f)),
        })
        .expect("spawn")
        .join()
        .expect("compiling returned instead of overflowing");
    let rendered = result.unwrap_or_else(|e| panic!("{e}"));
    let firsts: Vec<&str> = rendered
        .lines()
        .filter(|l| l.starts_with("nested.ron:"))
        .collect();
    assert_eq!(firsts.len(), 2, "{rendered}");
    assert!(
        firsts
            .iter()
            .all(|l| l.contains("nests more than 512 levels deep")),
        "{rendered}"
    );
}

#[test]
fn a_gradient_has_at_most_256_keys() {
    let keys: Vec<String> = (0..300)
        .map(|k| format!("({}, {k}.0)", k as f64 / 300.0))
        .collect();
    let values = [format!(r#""v0": Value(Gradient([{}])),"#, keys.join(", "))];
    let text = effect_with_values(&values, "2.0");
    let Err((file, diags)) = snowdrift::compile_str("keys.ron", &text) else {
        panic!("a gradient of 300 keys compiled");
    };
    let rendered = snowdrift::diag::render_all(&diags, &file);
    assert!(
        rendered.starts_with("keys.ron:6:")
            && rendered
                .lines()
                .next()
                .unwrap_or("")
                .ends_with("error: a gradient has at most 256 keys"),
        "{rendered}"
    );
    assert!(rendered.contains("key 257"), "{rendered}");
}

/// Every effect in `tests/warn/` compiles, and its warnings are exactly
/// `NAME.expected` (blessed like the wrong files).
#[test]
fn every_warn_file_compiles_with_its_expected_warnings() {
    let dir = root().join("tests/warn");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .expect("tests/warn")
        .map(|e| e.expect("entry").file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".ron"))
        .map(|n| format!("tests/warn/{n}"))
        .collect();
    files.sort();
    assert!(files.len() >= 2, "{files:?}");
    for input in &files {
        let text = std::fs::read_to_string(root().join(input)).expect("readable");
        let file = SourceFile::new(input.as_str(), text);
        let c = snowdrift::compile(&file)
            .unwrap_or_else(|d| panic!("{}", snowdrift::diag::render_all(&d, &file)));
        let rendered = snowdrift::diag::render_all(&c.warnings, &file);
        assert!(
            rendered.starts_with(&format!("{input}:")) && rendered.contains(": warning: "),
            "{input} must warn: {rendered:?}"
        );
        let path = expected_path(input);
        if blessing() {
            std::fs::write(&path, &rendered).expect("writable");
            continue;
        }
        let expected = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("{}: {e}; bless it", path.display()));
        assert!(
            rendered == expected,
            "{input} (- expected, + actual):\n{}",
            diff(&expected, &rendered)
        );
    }
}

#[test]
fn an_open_mesh_warns_with_its_boundary_edges_at_the_file() {
    let input = "tests/warn/open_mesh.ron";
    let file = SourceFile::read(&root().join(input)).expect("readable");
    let c = snowdrift::compile(&file).expect("an open mesh is accepted");
    let rendered = snowdrift::diag::render_all(&c.warnings, &file);
    // The box without its top: the rim of the hole is four edges.
    let first = rendered.lines().next().unwrap_or("");
    assert!(
        first.ends_with(":10:31: warning: the mesh is not watertight: 4 boundary edges. Its depth maps still bound it, but particles may pass through the holes; close it in the modelling tool for reliable collisions"),
        "{rendered}"
    );
}
