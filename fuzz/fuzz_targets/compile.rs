//! Text in, through `snowdrift::compile` (what `snowdrift check` runs), out
//! come diagnostics or validated modules. Asserts, for every input:
//!
//! - no panic (libFuzzer reports one as a crash);
//! - every diagnostic (warnings too) renders as `NAME:LINE:COL: error:` or
//!   `warning:`, with LINE:COL a place inside the text, and every span
//!   (related ones too) inside the text on character boundaries;
//! - no diagnostic is an internal error (generated code naga rejected);
//! - a failed compile has at least one error;
//! - an accepted effect has passes, and each pass's WGSL parses and
//!   validates with naga again, independently of the compiler's own check.
//!
//! The input is named as a file in `tests/in/`, so the relative texture and
//! mesh paths of the seeds resolve as they do in the test suite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use naga::valid::{Capabilities, ValidationFlags, Validator};
use snowdrift::Diagnostic;
use snowdrift::diag::{Severity, SourceFile};

const NAME: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/in/fuzz.ron");

fuzz_target!(|data: &[u8]| {
    // The CLI reads files as UTF-8 and reports anything else before the
    // compiler sees it; the compiler's input is a `&str`.
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let file = SourceFile::new(NAME, text);
    match snowdrift::compile(&file) {
        Ok(c) => {
            for d in &c.warnings {
                check_diagnostic(&file, d);
            }
            let passes = &c.compiled.passes;
            assert!(!passes.is_empty(), "an accepted effect with no passes");
            for p in passes {
                let module = naga::front::wgsl::parse_str(&p.wgsl).unwrap_or_else(|e| {
                    panic!(
                        "accepted pass `{}` does not parse:\n{}",
                        p.desc.name,
                        e.emit_to_string(&p.wgsl)
                    )
                });
                if let Err(e) = Validator::new(ValidationFlags::all(), Capabilities::default())
                    .validate(&module)
                {
                    panic!(
                        "accepted pass `{}` does not validate:\n{}",
                        p.desc.name,
                        e.emit_to_string(&p.wgsl)
                    );
                }
            }
        }
        Err(ds) => {
            assert!(
                ds.iter().any(Diagnostic::is_error),
                "a failed compile without an error"
            );
            for d in &ds {
                check_diagnostic(&file, d);
            }
        }
    }
});

fn check_diagnostic(file: &SourceFile, d: &Diagnostic) {
    let text = file.text();
    let rendered = d.render(file);
    let kind = match d.severity {
        Severity::Error => "error",
        Severity::Warning => "warning",
    };
    let first = rendered.lines().next().unwrap_or("");
    let rest = first
        .strip_prefix(NAME)
        .and_then(|r| r.strip_prefix(':'))
        .unwrap_or_else(|| panic!("diagnostic does not start with the file name:\n{rendered}"));
    let (place, msg) = rest
        .split_once(&format!(": {kind}: "))
        .unwrap_or_else(|| panic!("diagnostic without `: {kind}: `:\n{rendered}"));
    assert!(!msg.is_empty(), "empty message:\n{rendered}");
    // The first line is the whole message: no raw line break or other
    // control character in it.
    assert!(
        !d.message.contains(|c: char| c.is_control()),
        "a control character in the message {:?}",
        d.message
    );
    let (line, col) = place
        .split_once(':')
        .and_then(|(l, c)| Some((l.parse::<usize>().ok()?, c.parse::<usize>().ok()?)))
        .unwrap_or_else(|| panic!("no LINE:COL in:\n{rendered}"));
    // LINE:COL is inside the text: a line that exists, a column at most one
    // past its last character.
    let lines: Vec<&str> = text.split('\n').collect();
    assert!(
        (1..=lines.len()).contains(&line),
        "line {line} of {}:\n{rendered}",
        lines.len()
    );
    let chars = lines[line - 1].chars().count();
    assert!(
        (1..=chars + 1).contains(&col),
        "column {col} of a {chars}-character line:\n{rendered}"
    );
    assert!(
        !d.message.starts_with("internal error"),
        "internal error (generated code naga rejected):\n{rendered}"
    );
    for s in std::iter::once(d.span).chain(d.related.iter().map(|(s, _)| *s)) {
        let (a, b) = (s.start as usize, s.end as usize);
        assert!(
            a <= b && b <= text.len() && text.is_char_boundary(a) && text.is_char_boundary(b),
            "span {a}..{b} not inside the text ({} bytes) on character boundaries:\n{rendered}",
            text.len()
        );
    }
}
