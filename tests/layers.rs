//! The layers ARCHITECTURE.md states, checked against the source: the
//! runtime names neither the renderer nor the benchmark, the renderer not
//! the benchmark; the compiler (format, IR, codegen) opens no file and
//! reads no clock (so it runs in a browser, where there is neither). A
//! line that breaks a rule fails here with its file and line.

use std::path::Path;

/// Every `.rs` file under `dir`, with its text.
fn sources(dir: &str) -> Vec<(String, String)> {
    fn walk(dir: &Path, out: &mut Vec<(String, String)>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.expect("entry").path())
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let text = std::fs::read_to_string(&p).expect("source");
                out.push((p.display().to_string(), text));
            }
        }
    }
    let mut out = Vec::new();
    walk(&Path::new(env!("CARGO_MANIFEST_DIR")).join(dir), &mut out);
    assert!(!out.is_empty(), "no sources under {dir}");
    out
}

/// The lines of `dirs` that contain any of `banned`, outside comments.
fn offenders(dirs: &[&str], banned: &[&str]) -> Vec<String> {
    let mut found = Vec::new();
    for dir in dirs {
        for (path, text) in sources(dir) {
            for (i, line) in text.lines().enumerate() {
                let code = line.split("//").next().unwrap_or("");
                if banned.iter().any(|b| code.contains(b)) {
                    found.push(format!("{path}:{}: {}", i + 1, line.trim()));
                }
            }
        }
    }
    found
}

#[test]
fn the_runtime_names_neither_the_renderer_nor_the_benchmark() {
    let found = offenders(&["src/runtime"], &["crate::render", "crate::bench"]);
    assert!(found.is_empty(), "{}", found.join("\n"));
    let found = offenders(&["src/render"], &["crate::bench", "crate::cli"]);
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn the_compiler_opens_no_file_and_reads_no_clock() {
    let compiler = [
        "src/effect",
        "src/ir",
        "src/codegen",
        "src/scene",
        "src/sort",
    ];
    let found = offenders(
        &compiler,
        &["std::fs", "File::open", "Instant", "SystemTime", "wgpu::"],
    );
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn the_checks_see_a_breach() {
    // The scan itself: a banned name in code is found, in a comment not.
    let found = offenders(&["src/runtime"], &["fn try_take"]);
    assert!(!found.is_empty(), "the scan found nothing it should");
    let found = offenders(&["src/runtime"], &["the core only ever asks whether"]);
    assert!(found.is_empty(), "a comment counted: {found:?}");
}
