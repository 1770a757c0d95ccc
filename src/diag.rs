//! Diagnostics: source files, byte spans and the `file:line:col: error:` text.
//!
//! Every error the compiler reports about an author's file is a
//! [`Diagnostic`] that carries the byte span of the offending text. The
//! renderer prints the location line first (so editors and `grep` can jump
//! to it), then the source line with a caret under the span, then notes:
//!
//! ```text
//! pipelines/snow.ron:15:40: error: unknown node `wnd`
//!    |
//! 15 |         "air": Wind(velocity: Node("wnd"), coupling: 0.8),
//!    |                                    ^^^^^ not a node of this effect
//!    = help: did you mean `wind`?
//! ```
//!
//! This module knows nothing about RON, the IR or naga; it only maps byte
//! offsets to lines and renders text. Output is plain (no colour) so golden
//! tests can compare it byte for byte.

use std::fmt::Write as _;
use std::ops::Range;
use std::path::Path;

/// A half-open byte range into a [`SourceFile`]'s text.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Span {
    /// Byte offset of the first byte covered.
    pub start: u32,
    /// Byte offset one past the last byte covered (`start` for an empty span).
    pub end: u32,
}

impl Span {
    /// The span `start..end`; an `end` before `start` gives the empty span
    /// at `start`. Offsets are stored as `u32` (cast, not checked).
    pub fn new(start: usize, end: usize) -> Span {
        Span {
            start: start as u32,
            end: end.max(start) as u32,
        }
    }

    /// The smallest span that covers both.
    pub fn join(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }

    /// The span as a `usize` range, for slicing the file's text.
    pub fn range(self) -> Range<usize> {
        self.start as usize..self.end as usize
    }

    /// Whether the span covers no bytes (a point between two bytes).
    pub fn is_empty(self) -> bool {
        self.start == self.end
    }
}

/// The text of one effect file, with its name as the user gave it.
#[derive(Clone, Debug)]
pub struct SourceFile {
    name: String,
    text: String,
    line_starts: Vec<usize>,
}

impl SourceFile {
    /// A file from its name (as diagnostics should show it) and its text;
    /// indexes the line starts once, so it allocates in proportion to the
    /// number of lines.
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> SourceFile {
        let text = text.into();
        let line_starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        SourceFile {
            name: name.into(),
            text,
            line_starts,
        }
    }

    /// Reads a file; the name shown in diagnostics is the path as given.
    /// Fails if the file cannot be read or is not UTF-8.
    pub fn read(path: &Path) -> std::io::Result<SourceFile> {
        let text = std::fs::read_to_string(path)?;
        Ok(SourceFile::new(path.display().to_string(), text))
    }

    /// The name diagnostics show for the file (the path as given, or the
    /// name passed to [`SourceFile::new`]).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The file's whole text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The text a span covers (empty if the span is out of range).
    pub fn slice(&self, span: Span) -> &str {
        self.text.get(span.range()).unwrap_or("")
    }

    /// 1-based line and column (in characters) of a byte offset. An offset
    /// past the end counts as the end; one inside a multi-byte character
    /// counts as that character's start.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = match self.line_starts.binary_search(&offset) {
            Ok(i) => i,
            Err(i) => i - 1,
        };
        let start = self.line_starts[line];
        let col = self.text[start..floor_char_boundary(&self.text, offset)]
            .chars()
            .count();
        (line + 1, col + 1)
    }

    /// The text of a 1-based line, without its line break (`\n` or `\r\n`).
    ///
    /// Panics if `line` is 0 or past the file's last line.
    pub fn line_text(&self, line: usize) -> &str {
        let start = self.line_starts[line - 1];
        let end = self
            .line_starts
            .get(line)
            .copied()
            .unwrap_or(self.text.len());
        self.text[start..end].trim_end_matches(['\n', '\r'])
    }
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// How serious a [`Diagnostic`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// The effect does not compile (`error:`; `check` exits with code 1).
    Error,
    /// The effect compiles anyway (`warning:`).
    Warning,
}

/// Control characters escaped (`\n` as the two characters `\` `n`): a
/// message quotes the author's text (a name, a token), and a raw line
/// break there split the `file:line:col: error: message` line (found by
/// the fuzzers: a node named "grav<newline>ity", `r#` before a newline).
fn one_line(s: String) -> String {
    if !s.contains(char::is_control) {
        return s;
    }
    s.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_debug().collect()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// One message about a place in the author's file.
///
/// Built with [`Diagnostic::error`] or [`Diagnostic::warning`] and the
/// `with_*` methods, which escape control characters so the rendered
/// `file:line:col: error: message` line stays one line.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// The one-line message after `error:` or `warning:`.
    pub message: String,
    /// The text the message is about: its start gives the line and column,
    /// and the carets underline it.
    pub span: Span,
    /// Short text printed after the carets.
    pub label: String,
    /// Secondary places ("first defined here").
    pub related: Vec<(Span, String)>,
    /// `= note:` and `= help:` lines.
    pub notes: Vec<String>,
}

impl Diagnostic {
    /// An error at `span`, with no label, related places or notes.
    pub fn error(span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Error,
            message: one_line(message.into()),
            span,
            label: String::new(),
            related: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// A warning at `span`, with no label, related places or notes.
    pub fn warning(span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(span, message)
        }
    }

    /// Sets the short text printed after the carets (replacing any).
    pub fn with_label(mut self, label: impl Into<String>) -> Diagnostic {
        self.label = one_line(label.into());
        self
    }

    /// Adds a secondary place, rendered after the main one with its own
    /// `= file:line:col:` line and carets.
    pub fn with_related(mut self, span: Span, label: impl Into<String>) -> Diagnostic {
        self.related.push((span, one_line(label.into())));
        self
    }

    /// Adds a `= help:` line (a suggestion: "did you mean ..").
    pub fn with_help(mut self, help: impl Into<String>) -> Diagnostic {
        self.notes.push(format!("help: {}", one_line(help.into())));
        self
    }

    /// Adds a `= note:` line (background: why, or what the rule is).
    pub fn with_note(mut self, note: impl Into<String>) -> Diagnostic {
        self.notes.push(format!("note: {}", one_line(note.into())));
        self
    }

    /// Whether this is an [`Severity::Error`].
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// Renders the diagnostic against the file it refers to.
    pub fn render(&self, file: &SourceFile) -> String {
        let mut out = String::new();
        let (line, col) = file.line_col(self.span.start as usize);
        let kind = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        let _ = writeln!(
            out,
            "{}:{line}:{col}: {kind}: {}",
            file.name(),
            self.message
        );
        let mut places = vec![(self.span, self.label.as_str())];
        places.extend(self.related.iter().map(|(s, l)| (*s, l.as_str())));
        let width = places
            .iter()
            .map(|(s, _)| file.line_col(s.start as usize).0.to_string().len())
            .max()
            .unwrap_or(1);
        let pad = " ".repeat(width);
        let _ = writeln!(out, "{pad} |");
        for (i, (span, label)) in places.iter().enumerate() {
            if i > 0 {
                let (l, c) = file.line_col(span.start as usize);
                let _ = writeln!(out, "{pad} = {}:{l}:{c}:", file.name());
            }
            render_excerpt(&mut out, file, *span, label, width);
        }
        for note in &self.notes {
            let _ = writeln!(out, "{pad} = {note}");
        }
        out
    }
}

/// One source line with carets under the part of `span` on that line.
fn render_excerpt(out: &mut String, file: &SourceFile, span: Span, label: &str, width: usize) {
    let (line, col) = file.line_col(span.start as usize);
    let text = file.line_text(line);
    let (end_line, end_col) = file.line_col(span.end as usize);
    let text_chars = text.chars().count();
    let caret_end = if end_line == line {
        end_col
    } else {
        text_chars + 1
    };
    let carets = caret_end.saturating_sub(col).max(1);
    // Tabs keep their width in the caret line so the carets line up.
    let lead: String = text
        .chars()
        .take(col - 1)
        .map(|c| if c == '\t' { '\t' } else { ' ' })
        .collect();
    let _ = writeln!(out, "{line:>width$} | {text}");
    let label = if label.is_empty() {
        String::new()
    } else {
        format!(" {label}")
    };
    let _ = writeln!(out, "{:width$} | {lead}{}{label}", "", "^".repeat(carets));
}

/// Renders a list of diagnostics, errors and warnings in the order given.
pub fn render_all(diags: &[Diagnostic], file: &SourceFile) -> String {
    diags.iter().map(|d| d.render(file)).collect()
}

/// The names closest to `wanted` by edit distance, best first, for
/// "did you mean" hints. Only names within a third of the length count.
pub fn suggest<'a>(wanted: &str, names: impl IntoIterator<Item = &'a str>) -> Vec<&'a str> {
    let limit = (wanted.chars().count() / 3).max(1);
    let mut scored: Vec<(usize, &str)> = names
        .into_iter()
        .map(|n| (edit_distance(wanted, n), n))
        .filter(|(d, _)| *d <= limit)
        .collect();
    scored.sort();
    scored.dedup();
    scored.into_iter().map(|(_, n)| n).collect()
}

/// Levenshtein distance over characters, case-insensitive for ASCII.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().map(|c| c.to_ascii_lowercase()).collect();
    let b: Vec<char> = b.chars().map(|c| c.to_ascii_lowercase()).collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        cur[0] = i;
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            cur[j] = (prev[j] + 1).min(cur[j - 1] + 1).min(prev[j - 1] + cost);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// A "did you mean" help line, or a list of what exists when nothing is close.
pub fn name_help<'a>(
    what: &str,
    wanted: &str,
    names: impl IntoIterator<Item = &'a str> + Clone,
) -> String {
    let close = suggest(wanted, names.clone());
    if let Some(best) = close.first() {
        return format!("did you mean `{best}`?");
    }
    let all: Vec<String> = names.into_iter().map(|n| format!("`{n}`")).collect();
    if all.is_empty() {
        format!("this effect declares no {what}")
    } else {
        format!("{what} that exist: {}", all.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_in_messages_are_escaped() {
        let d = Diagnostic::error(Span::new(0, 1), "unknown node `a\nb`")
            .with_label("x\ty")
            .with_help("\u{0}");
        assert_eq!(d.message, "unknown node `a\\nb`");
        assert_eq!(d.label, "x\\ty");
        assert_eq!(d.notes, ["help: \\0"]);
        let f = SourceFile::new("a.ron", "ab");
        assert_eq!(
            d.render(&f).lines().next(),
            Some("a.ron:1:1: error: unknown node `a\\nb`")
        );
    }

    #[test]
    fn line_col_counts_characters_from_one() {
        let f = SourceFile::new("x.ron", "ab\ncdé f\n");
        assert_eq!(f.line_col(0), (1, 1));
        assert_eq!(f.line_col(3), (2, 1));
        // 'é' is two bytes; the column after it is 4.
        assert_eq!(f.line_col(3 + "cdé".len()), (2, 4));
    }

    #[test]
    fn render_points_at_the_span() {
        let f = SourceFile::new("x.ron", "a: Node(\"wnd\"),\n");
        let d = Diagnostic::error(Span::new(8, 13), "unknown node `wnd`")
            .with_label("not a node")
            .with_help("did you mean `wind`?");
        assert_eq!(
            d.render(&f),
            "x.ron:1:9: error: unknown node `wnd`\n  |\n1 | a: Node(\"wnd\"),\n  |         ^^^^^ not a node\n  = help: did you mean `wind`?\n"
        );
    }

    #[test]
    fn suggestions_are_close_names_only() {
        assert_eq!(suggest("wnd", ["wind", "gravity"]), vec!["wind"]);
        assert!(suggest("zzzzzz", ["wind"]).is_empty());
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }
}
