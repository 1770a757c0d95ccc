//! An edit's text to what the command line would say of it, for the page.
//!
//! The page shows exactly what `snowdrift check FILE` prints (its standard
//! error: every diagnostic, warnings included, rendered by
//! [`snowdrift::diag::render_all`]; its standard output: one summary line
//! per system) and the WGSL `snowdrift build FILE` writes
//! ([`snowdrift::codegen::wgsl_files`]). The file is named as on the
//! command line run from the repository root (`pipelines/NAME.ron`) and
//! its meshes come from [`crate::files::assets`], so the same text gives
//! the same bytes in both places; the browser test compares them.

use serde::Serialize;
use snowdrift::{Compiled, Overrides, SourceFile};

use crate::controls::{Control, controls};

/// What the page gets back from a compile.
#[derive(Debug, Serialize)]
pub struct Report {
    /// Whether the effect compiled (it may still have warnings).
    pub ok: bool,
    /// The name the diagnostics call the file.
    pub file: String,
    /// What `snowdrift check` prints on standard error.
    pub stderr: String,
    /// What `snowdrift check` prints on standard output (empty on failure).
    pub stdout: String,
    /// Every diagnostic, where the editor marks it.
    pub diagnostics: Vec<Marker>,
    /// Each pass's WGSL, as `snowdrift build` names and writes it.
    pub wgsl: Vec<WgslFile>,
    /// The parameters' controls (empty on failure).
    pub controls: Vec<Control>,
    /// The capacity of each system, summed (0 on failure).
    pub capacity: u64,
}

/// One diagnostic, placed for the editor.
#[derive(Debug, Serialize)]
pub struct Marker {
    /// `"error"` or `"warning"`.
    pub severity: &'static str,
    /// The message (the first line of the rendered diagnostic, after
    /// `file:line:col: error: `).
    pub message: String,
    /// 1-based line and column (in characters), as the rendered text says.
    pub line: usize,
    /// See `line`.
    pub col: usize,
    /// The marked range as offsets in UTF-16 code units (JavaScript's
    /// string indices, CodeMirror's positions).
    pub from: usize,
    /// See `from`; at least `from`.
    pub to: usize,
}

/// One pass's WGSL file.
#[derive(Debug, Serialize)]
pub struct WgslFile {
    /// `EFFECT.PASS.wgsl` (`EFFECT.SYSTEM.PASS.wgsl` in an effect with
    /// `systems`).
    pub file: String,
    /// The text naga validated.
    pub text: String,
}

/// Compiles `text` as `file`; `capacity` (0: the file's own) replaces the
/// capacity of every system. The report, and the effect when it compiled.
pub fn check(file: &str, text: &str, capacity: u32) -> (Report, Option<Compiled>) {
    let source = SourceFile::new(file, text);
    let overrides = Overrides {
        capacity: (capacity > 0).then_some(capacity),
        ..Default::default()
    };
    let result = snowdrift::compile_with_assets(&source, &overrides, &crate::files::assets());
    let (diags, compiled) = match result {
        Ok(c) => (c.warnings, Some(c.compiled)),
        Err(d) => (d, None),
    };
    let mut report = Report {
        ok: compiled.is_some(),
        file: file.to_string(),
        stderr: snowdrift::diag::render_all(&diags, &source),
        stdout: String::new(),
        diagnostics: diags.iter().map(|d| marker(d, &source)).collect(),
        wgsl: Vec::new(),
        controls: Vec::new(),
        capacity: 0,
    };
    if let Some(c) = &compiled {
        report.stdout = snowdrift::summary(c);
        report.wgsl = snowdrift::codegen::wgsl_files(c)
            .into_iter()
            .map(|(file, text)| WgslFile {
                file,
                text: text.to_string(),
            })
            .collect();
        report.controls = controls(c.params.iter());
        report.capacity = c.capacity();
    }
    (report, compiled)
}

/// [`check`]'s report as JSON.
pub fn check_json(file: &str, text: &str, capacity: u32) -> String {
    to_json(&check(file, text, capacity).0)
}

/// Any report as JSON (serialising these types cannot fail: no maps with
/// non-string keys, no non-finite floats the page would need).
pub fn to_json(value: &impl Serialize) -> String {
    serde_json::to_string(value).unwrap_or_else(|e| {
        serde_json::json!({ "ok": false, "stderr": format!("internal error: {e}") }).to_string()
    })
}

fn marker(d: &snowdrift::Diagnostic, file: &SourceFile) -> Marker {
    let text = file.text();
    let utf16 = |byte: usize| {
        let mut b = byte.min(text.len());
        while !text.is_char_boundary(b) {
            b -= 1;
        }
        text[..b].encode_utf16().count()
    };
    let (line, col) = file.line_col(d.span.start as usize);
    let from = utf16(d.span.start as usize);
    Marker {
        severity: if d.is_error() { "error" } else { "warning" },
        message: d.message.clone(),
        line,
        col,
        from,
        to: utf16(d.span.end as usize).max(from),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_good_file_reports_its_summary_and_every_pass() {
        let (name, file, text) = crate::files::EXAMPLES[0];
        let (r, c) = check(file, text, 0);
        assert!(r.ok, "{}", r.stderr);
        let c = c.unwrap();
        assert_eq!(r.stdout, snowdrift::summary(&c));
        let passes: usize = c.systems.iter().map(|s| s.passes.len()).sum();
        assert_eq!(r.wgsl.len(), passes);
        assert!(
            r.wgsl[0].file.starts_with(&format!("{name}.")),
            "{:?}",
            r.wgsl[0].file
        );
        assert_eq!(r.capacity, c.capacity());
        assert!(r.diagnostics.iter().all(|m| m.severity == "warning"));
    }

    #[test]
    fn a_broken_file_is_marked_where_check_says() {
        let (_, file, text) = crate::files::EXAMPLES[0];
        let broken = text.replacen("Drag(0.1)", "Drag(\"slow\")", 1);
        let (r, c) = check(file, &broken, 0);
        assert!(!r.ok && c.is_none());
        let m = &r.diagnostics[0];
        let head = format!("{file}:{}:{}: error: {}\n", m.line, m.col, m.message);
        assert!(r.stderr.starts_with(&head), "{}\nvs\n{head}", r.stderr);
        let at: String = broken.encode_utf16().collect::<Vec<_>>()[m.from..m.to]
            .iter()
            .map(|&u| u as u8 as char)
            .collect();
        assert_eq!(at, "slow", "{r:?}");
    }

    #[test]
    fn a_capacity_override_reaches_every_system() {
        let (_, file, text) = crate::files::EXAMPLES
            .iter()
            .copied()
            .find(|(name, ..)| *name == "fireworks")
            .expect("the fireworks are shipped");
        let (plain, c) = check(file, text, 0);
        let c = c.expect("the fireworks compile");
        let n = c.systems.len() as u64;
        assert!(n >= 3, "an effect of several systems: {n}");
        // Each system has its own capacity in the file; the override gives
        // every one of them the same.
        assert_ne!(plain.capacity, n * 4096);
        let (r, c) = check(file, text, 4096);
        assert_eq!(r.capacity, n * 4096);
        let c = c.expect("compiles with the override");
        assert!(c.systems.iter().all(|s| s.desc.capacity == 4096));
    }

    #[test]
    fn markers_count_utf16_units_past_wide_characters() {
        let (_, file, text) = crate::files::EXAMPLES[0];
        let broken = format!(
            "// é 🎆\n{}",
            text.replacen("Drag(0.1)", "Drag(\"bogus\")", 1)
        );
        let (r, _) = check(file, &broken, 0);
        let m = &r.diagnostics[0];
        let units: Vec<u16> = broken.encode_utf16().collect();
        assert_eq!(String::from_utf16(&units[m.from..m.to]).unwrap(), "bogus");
    }
}
