//! A RON parser that keeps the byte span of every value.
//!
//! The `ron` crate turns text straight into serde types and forgets where
//! each value came from, so a wrong node name could only be reported at the
//! start of the file. This parser reads the same syntax into a small tree of
//! [`Value`]s, each with its [`Span`]; [`super::de`] then feeds that tree to
//! serde, attaching the span of whatever value an error is about.
//!
//! Supported: comments (`//`, nested `/* */`), `#![enable(..)]` headers,
//! booleans, integers (decimal, `0x`, `0o`, `0b`, `_` separators), floats
//! (exponents, `inf`, `NaN`), strings (escapes, raw `r#".."#`), chars, unit
//! `()`, tuples, anonymous and named structs, lists, maps and enum variants.

use crate::diag::{Diagnostic, Span};

mod literals;
pub use literals::string_content_offset;

/// One RON value and the byte span of its text.
#[derive(Clone, Debug, PartialEq)]
pub struct Value {
    /// What was written.
    pub kind: Kind,
    /// From the value's first byte to just past its last (for a named
    /// value, from the start of its name to its closing bracket).
    pub span: Span,
}

/// The forms a RON value can take.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// `true` or `false`.
    Bool(bool),
    /// An integer literal, any radix, sign applied.
    Int(i128),
    /// A number with a `.` or an exponent, or `inf`, `-inf`, `NaN`.
    Float(f64),
    /// A string, escapes resolved (raw strings as written).
    Str(String),
    /// A character literal `'c'`.
    Char(char),
    /// `()`
    Unit,
    /// A bare identifier: a unit variant, `None`.
    Ident(String),
    /// `[a, b]`
    List(Vec<Value>),
    /// `(a, b)`
    Tuple(Vec<Value>),
    /// `(a: 1, b: 2)`
    Struct(Vec<Field>),
    /// `{k: v}`
    Map(Vec<(Value, Value)>),
    /// `Name(..)`: a named struct, tuple struct or enum variant with data.
    Named {
        /// The name before the brackets (without an `r#` prefix).
        name: String,
        /// Where the name is written.
        name_span: Span,
        /// What is inside the brackets.
        body: Body,
    },
}

/// The inside of `Name(..)`.
#[derive(Clone, Debug, PartialEq)]
pub enum Body {
    /// `Name(a, b)`: values by position (also `Name()`).
    Tuple(Vec<Value>),
    /// `Name(a: 1, b: 2)`: values by field name.
    Struct(Vec<Field>),
}

/// One `name: value` field of a struct, in the order written (the parser
/// refuses a field given twice).
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    /// The field's name (without an `r#` prefix).
    pub name: String,
    /// Where the name is written.
    pub name_span: Span,
    /// The field's value.
    pub value: Value,
}

impl Value {
    /// Where an error about this value as a whole should point: the name of
    /// a named value, else the value itself.
    pub fn head(&self) -> Span {
        match &self.kind {
            Kind::Named { name_span, .. } => *name_span,
            _ => self.span,
        }
    }

    /// A short description for "expected X, found Y" messages.
    pub fn describe(&self) -> String {
        match &self.kind {
            Kind::Bool(b) => format!("boolean `{b}`"),
            Kind::Int(i) => format!("integer `{i}`"),
            Kind::Float(f) => format!("number `{f:?}`"),
            Kind::Str(s) => format!("string {s:?}"),
            Kind::Char(c) => format!("character {c:?}"),
            Kind::Unit => "`()`".into(),
            Kind::Ident(i) => format!("`{i}`"),
            Kind::List(_) => "a list `[..]`".into(),
            Kind::Tuple(items) => format!("a tuple of {} values", items.len()),
            Kind::Struct(_) => "a struct `(..: ..)`".into(),
            Kind::Map(_) => "a map `{..}`".into(),
            Kind::Named { name, .. } => format!("`{name}(..)`"),
        }
    }
}

/// Parses a whole RON document: one value, optionally after `#![..]`
/// headers, with nothing but comments and whitespace after it. Fails with
/// a diagnostic at the first syntax error, or at nesting deeper than 64
/// brackets.
pub fn parse(text: &str) -> Result<Value, Diagnostic> {
    let mut p = Parser {
        text,
        pos: 0,
        depth: 0,
    };
    p.skip_trivia()?;
    p.skip_extensions()?;
    let value = p.value()?;
    p.skip_trivia()?;
    if p.pos < text.len() {
        let tok = p.token_span();
        return Err(Diagnostic::error(
            tok,
            format!("unexpected {} after the end of the value", p.found()),
        )
        .with_label("the effect should end here"));
    }
    Ok(value)
}

struct Parser<'a> {
    text: &'a str,
    pos: usize,
    /// Brackets open at the cursor.
    depth: u32,
}

/// Deeper nesting than this is refused rather than risking the stack
/// (a real effect nests a handful of levels).
const MAX_DEPTH: u32 = 64;

type PResult<T> = Result<T, Diagnostic>;

fn is_ident_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_'
}

fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

impl<'a> Parser<'a> {
    fn rest(&self) -> &'a str {
        &self.text[self.pos..]
    }

    fn peek(&self) -> Option<char> {
        self.rest().chars().next()
    }

    fn bump(&mut self) -> Option<char> {
        let c = self.peek()?;
        self.pos += c.len_utf8();
        Some(c)
    }

    /// The span of the token at the cursor, for "unexpected X" errors.
    fn token_span(&self) -> Span {
        let rest = self.rest();
        let mut chars = rest.char_indices();
        let len = match chars.next() {
            None => 0,
            Some((_, c)) if is_ident_char(c) => rest
                .find(|c: char| !is_ident_char(c) && c != '.')
                .unwrap_or(rest.len()),
            // A string on one line is one token: `found "size"`, not `found "`.
            Some((_, '"')) => rest[1..]
                .find(['"', '\n'])
                .filter(|&i| rest.as_bytes()[i + 1] == b'"')
                .map_or(1, |i| i + 2),
            Some((_, c)) => c.len_utf8(),
        };
        Span::new(self.pos, self.pos + len)
    }

    fn found(&self) -> String {
        match self.peek() {
            None => "the end of the file".into(),
            // Escaped: a raw line break here split the message's first line
            // (the fuzzer found `r#` then a newline).
            Some(c) if c.is_whitespace() || c.is_control() => format!("character {c:?}"),
            Some(_) => format!("`{}`", &self.text[self.token_span().range()]),
        }
    }

    fn expected(&self, what: &str) -> Diagnostic {
        let span = self.token_span();
        Diagnostic::error(span, format!("expected {what}, found {}", self.found()))
    }

    fn skip_trivia(&mut self) -> PResult<()> {
        loop {
            let rest = self.rest();
            if let Some(c) = rest.chars().next().filter(|c| c.is_whitespace()) {
                self.pos += c.len_utf8();
            } else if rest.starts_with("//") {
                self.pos += rest.find('\n').unwrap_or(rest.len());
            } else if rest.starts_with("/*") {
                let start = self.pos;
                self.pos += 2;
                let mut depth = 1;
                while depth > 0 {
                    let rest = self.rest();
                    if rest.is_empty() {
                        return Err(Diagnostic::error(
                            Span::new(start, start + 2),
                            "unterminated block comment",
                        )
                        .with_label("this comment is never closed with `*/`"));
                    } else if rest.starts_with("/*") {
                        depth += 1;
                        self.pos += 2;
                    } else if rest.starts_with("*/") {
                        depth -= 1;
                        self.pos += 2;
                    } else {
                        self.bump();
                    }
                }
            } else {
                return Ok(());
            }
        }
    }

    /// `#![enable(implicit_some)]` headers: accepted and ignored, since this
    /// reader always accepts both `Some(x)` and a bare `x` for optional values.
    fn skip_extensions(&mut self) -> PResult<()> {
        while self.rest().starts_with("#!") {
            let start = self.pos;
            match self.rest().find(']') {
                Some(end) => self.pos += end + 1,
                None => {
                    return Err(Diagnostic::error(
                        Span::new(start, start + 2),
                        "unterminated `#![..]` attribute",
                    ));
                }
            }
            self.skip_trivia()?;
        }
        Ok(())
    }

    fn eat(&mut self, c: char) -> bool {
        if self.peek() == Some(c) {
            self.pos += c.len_utf8();
            true
        } else {
            false
        }
    }

    fn value(&mut self) -> PResult<Value> {
        self.skip_trivia()?;
        if self.depth >= MAX_DEPTH {
            return Err(
                Diagnostic::error(self.token_span(), "the effect is nested too deeply")
                    .with_label(format!("more than {MAX_DEPTH} levels of brackets")),
            );
        }
        self.depth += 1;
        let v = self.value_inner();
        self.depth -= 1;
        v
    }

    fn value_inner(&mut self) -> PResult<Value> {
        let start = self.pos;
        let kind = match self.peek() {
            None => return Err(self.expected("a value")),
            Some('(') => return self.paren(start),
            Some('[') => {
                self.bump();
                let items = self.items(start, ']')?;
                Kind::List(items)
            }
            Some('{') => {
                self.bump();
                Kind::Map(self.map_entries(start)?)
            }
            Some('"') => Kind::Str(self.string()?),
            Some('\'') => Kind::Char(self.char_lit()?),
            Some('r') if self.rest().starts_with("r\"") || self.rest().starts_with("r#") => {
                Kind::Str(self.raw_string()?)
            }
            Some(c) if c.is_ascii_digit() || c == '-' || c == '+' || c == '.' => self.number()?,
            Some(c) if is_ident_start(c) => {
                let name = self.ident();
                let name_span = Span::new(start, self.pos);
                match name.as_str() {
                    "true" => Kind::Bool(true),
                    "false" => Kind::Bool(false),
                    "inf" => Kind::Float(f64::INFINITY),
                    "NaN" => Kind::Float(f64::NAN),
                    _ => {
                        let before = self.pos;
                        self.skip_trivia()?;
                        if self.peek() == Some('(') {
                            let body = self.named_body()?;
                            return Ok(Value {
                                kind: Kind::Named {
                                    name,
                                    name_span,
                                    body,
                                },
                                span: Span::new(start, self.pos),
                            });
                        }
                        self.pos = before;
                        Kind::Ident(name)
                    }
                }
            }
            Some(_) => return Err(self.expected("a value")),
        };
        Ok(Value {
            kind,
            span: Span::new(start, self.pos),
        })
    }

    fn ident(&mut self) -> String {
        let start = self.pos;
        if self.rest().starts_with("r#") {
            self.pos += 2;
        }
        while self.peek().is_some_and(is_ident_char) {
            self.bump();
        }
        self.text[start..self.pos]
            .trim_start_matches("r#")
            .to_string()
    }

    /// After `(`: unit, anonymous struct or tuple.
    fn paren(&mut self, start: usize) -> PResult<Value> {
        self.bump();
        self.skip_trivia()?;
        if self.eat(')') {
            return Ok(Value {
                kind: Kind::Unit,
                span: Span::new(start, self.pos),
            });
        }
        let kind = if self.at_field() {
            Kind::Struct(self.fields(start)?)
        } else {
            Kind::Tuple(self.items(start, ')')?)
        };
        Ok(Value {
            kind,
            span: Span::new(start, self.pos),
        })
    }

    fn named_body(&mut self) -> PResult<Body> {
        let open = self.pos;
        self.bump(); // '('
        self.skip_trivia()?;
        if self.at_field() {
            Ok(Body::Struct(self.fields(open)?))
        } else {
            Ok(Body::Tuple(self.items(open, ')')?))
        }
    }

    /// Whether the cursor is at `ident :` (but not `ident ::`).
    fn at_field(&self) -> bool {
        let rest = self.rest();
        let Some(c) = rest.chars().next() else {
            return false;
        };
        if !is_ident_start(c) {
            return false;
        }
        let after = rest.trim_start_matches("r#");
        let len = after
            .find(|c: char| !is_ident_char(c))
            .unwrap_or(after.len());
        let mut tail = &after[len..];
        loop {
            tail = tail.trim_start();
            if let Some(t) = tail.strip_prefix("//") {
                tail = t.find('\n').map_or("", |i| &t[i..]);
            } else {
                break;
            }
        }
        tail.starts_with(':') && !tail.starts_with("::")
    }

    /// The fields of a struct whose `(` is at `open`.
    fn fields(&mut self, open: usize) -> PResult<Vec<Field>> {
        let mut fields: Vec<Field> = Vec::new();
        loop {
            self.skip_trivia()?;
            if self.eat(')') {
                return Ok(fields);
            }
            if !self.peek().is_some_and(is_ident_start) {
                let d = self.expected("a field name or `)`");
                return Err(self.unclosed(d, open, ")"));
            }
            let start = self.pos;
            let name = self.ident();
            let name_span = Span::new(start, self.pos);
            if let Some(first) = fields.iter().find(|f| f.name == name) {
                return Err(
                    Diagnostic::error(name_span, format!("field `{name}` is given twice"))
                        .with_related(first.name_span, "first given here"),
                );
            }
            self.skip_trivia()?;
            if !self.eat(':') {
                return Err(self.expected(&format!("`:` after field `{name}`")));
            }
            let value = self.value()?;
            fields.push(Field {
                name,
                name_span,
                value,
            });
            self.skip_trivia()?;
            if self.eat(')') {
                return Ok(fields);
            }
            if !self.eat(',') {
                let prev = &fields[fields.len() - 1].value;
                return Err(self.missing_comma(prev, open, ")"));
            }
        }
    }

    /// The items of a list or tuple whose bracket is at `open`.
    fn items(&mut self, open: usize, close: char) -> PResult<Vec<Value>> {
        let close_str = close.to_string();
        let mut items = Vec::new();
        loop {
            self.skip_trivia()?;
            if self.eat(close) {
                return Ok(items);
            }
            if self.peek().is_none() {
                let d = self.expected(&format!("a value or `{close}`"));
                return Err(self.unclosed(d, open, &close_str));
            }
            items.push(self.value()?);
            self.skip_trivia()?;
            if self.eat(close) {
                return Ok(items);
            }
            if !self.eat(',') {
                return Err(self.missing_comma(&items[items.len() - 1], open, &close_str));
            }
        }
    }

    /// The entries of a map whose `{` is at `open`.
    fn map_entries(&mut self, open: usize) -> PResult<Vec<(Value, Value)>> {
        let mut entries: Vec<(Value, Value)> = Vec::new();
        loop {
            self.skip_trivia()?;
            if self.eat('}') {
                return Ok(entries);
            }
            if self.peek().is_none() {
                let d = self.expected("a map key or `}`");
                return Err(self.unclosed(d, open, "}"));
            }
            let key = self.value()?;
            self.skip_trivia()?;
            if !self.eat(':') {
                return Err(self.expected("`:` after the map key"));
            }
            let value = self.value()?;
            entries.push((key, value));
            self.skip_trivia()?;
            if self.eat('}') {
                return Ok(entries);
            }
            if !self.eat(',') {
                return Err(self.missing_comma(&entries[entries.len() - 1].1, open, "}"));
            }
        }
    }

    /// "expected `,` or `)`" after `prev`, with a hint at the likely
    /// mistake: a string whose closing quote is missing (it swallowed the
    /// lines after it), a forgotten comma (the next token sits on a later
    /// line), or a bracket that was never closed.
    fn missing_comma(&self, prev: &Value, open: usize, close: &str) -> Diagnostic {
        let d = self.expected(&format!("`,` or `{close}`"));
        let value_end = prev.span.end as usize;
        if matches!(&prev.kind, Kind::Str(s) if s.contains('\n')) {
            let quote = Span::new(prev.span.start as usize, prev.span.start as usize + 1);
            d.with_related(
                quote,
                "this string runs over several lines: is its closing `\"` missing?",
            )
        } else if self.peek().is_some() && self.text[value_end..self.pos].contains('\n') {
            d.with_related(Span::new(value_end, value_end), "a `,` may be missing here")
        } else {
            self.unclosed(d, open, close)
        }
    }

    /// Adds a note at the opening bracket when the cursor shows it was never
    /// closed: the file ends, or a `:` or another kind of bracket comes
    /// where an item or the closing bracket should.
    fn unclosed(&self, d: Diagnostic, open: usize, close: &str) -> Diagnostic {
        let bracket = &self.text[open..open + 1];
        match self.peek() {
            None => d.with_related(
                Span::new(open, open + 1),
                format!("this `{bracket}` is never closed"),
            ),
            Some(c) if c == ':' || (")]}".contains(c) && !close.starts_with(c)) => d.with_related(
                Span::new(open, open + 1),
                format!("this `{bracket}` may be missing its `{close}`"),
            ),
            Some(_) => d,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kind(text: &str) -> Kind {
        parse(text).unwrap().kind
    }

    #[test]
    fn parses_the_value_forms() {
        assert_eq!(kind("true"), Kind::Bool(true));
        assert_eq!(kind("-12"), Kind::Int(-12));
        assert_eq!(kind("0x1F"), Kind::Int(31));
        assert_eq!(kind("1_000"), Kind::Int(1000));
        assert_eq!(kind("2.5e1"), Kind::Float(25.0));
        assert_eq!(kind("-inf"), Kind::Float(f64::NEG_INFINITY));
        assert!(matches!(kind("NaN"), Kind::Float(f) if f.is_nan()));
        assert_eq!(kind("\"a\\n\\u{e9}\""), Kind::Str("a\né".into()));
        assert_eq!(kind("r#\"say \"hi\"\"#"), Kind::Str("say \"hi\"".into()));
        assert_eq!(kind("()"), Kind::Unit);
        assert_eq!(kind("None"), Kind::Ident("None".into()));
        assert!(matches!(kind("(1, 2,)"), Kind::Tuple(v) if v.len() == 2));
        assert!(matches!(kind("(a: 1, b: 2)"), Kind::Struct(v) if v.len() == 2));
        assert!(matches!(kind("[1, /* c */ 2] // tail"), Kind::List(v) if v.len() == 2));
        assert!(matches!(kind("{\"a\": 1}"), Kind::Map(v) if v.len() == 1));
        assert!(matches!(
            kind("#![enable(implicit_some)]\nX(a: 1)"),
            Kind::Named {
                body: Body::Struct(_),
                ..
            }
        ));
        assert!(matches!(
            kind("Some(3)"),
            Kind::Named {
                body: Body::Tuple(_),
                ..
            }
        ));
    }

    #[test]
    fn spans_cover_the_value() {
        let text = "Effect(name: \"x\", rate: 1.5)";
        let v = parse(text).unwrap();
        let Kind::Named {
            body: Body::Struct(fields),
            name_span,
            ..
        } = v.kind
        else {
            panic!("not a named struct")
        };
        assert_eq!(&text[name_span.range()], "Effect");
        assert_eq!(&text[fields[1].name_span.range()], "rate");
        assert_eq!(&text[fields[1].value.span.range()], "1.5");
    }

    #[test]
    fn syntax_errors_point_at_the_token() {
        let e = parse("(a: 1 b: 2)").unwrap_err();
        assert_eq!(e.message, "expected `,` or `)`, found `b`");
        assert_eq!(e.span, Span::new(6, 7));
        let e = parse("[1, 2").unwrap_err();
        assert_eq!(e.message, "expected `,` or `]`, found the end of the file");
        assert!(parse("\"abc").is_err());
        assert!(parse("1.0f32").is_err());
        assert!(parse("/* open").is_err());
    }

    #[test]
    fn string_offsets_map_through_escapes() {
        let text = r#"x: "a\"bc""#;
        let lit = Span::new(3, text.len());
        // content is a"bc; offset 2 ('b') sits after the two-byte escape.
        assert_eq!(string_content_offset(text, lit, 2), 7);
        assert_eq!(&text[7..8], "b");
    }
}
