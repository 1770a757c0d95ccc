//! The literals of the RON syntax: numbers, strings (escapes, raw), chars,
//! and mapping an offset inside a string's content back to the file.

use super::{Kind, PResult, Parser, is_ident_char, is_ident_start};
use crate::diag::{Diagnostic, Span};

impl Parser<'_> {
    pub(super) fn number(&mut self) -> PResult<Kind> {
        let start = self.pos;
        let negative = self.eat('-');
        if !negative {
            self.eat('+');
        }
        let rest = self.rest();
        if rest.starts_with("inf") {
            self.pos += 3;
            return Ok(Kind::Float(if negative {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            }));
        }
        if rest.starts_with("NaN") {
            self.pos += 3;
            return Ok(Kind::Float(f64::NAN));
        }
        let radix = if rest.starts_with("0x") {
            16
        } else if rest.starts_with("0o") {
            8
        } else if rest.starts_with("0b") {
            2
        } else {
            10
        };
        if radix != 10 {
            self.pos += 2;
            let digits_start = self.pos;
            while self.peek().is_some_and(|c| c.is_digit(radix) || c == '_') {
                self.bump();
            }
            let digits: String = self.text[digits_start..self.pos].replace('_', "");
            let span = Span::new(start, self.pos);
            let v = i128::from_str_radix(&digits, radix)
                .map_err(|_| Diagnostic::error(span, "this integer is not valid"))?;
            return Ok(Kind::Int(if negative { -v } else { v }));
        }
        let mut is_float = false;
        while let Some(c) = self.peek() {
            if c.is_ascii_digit() || c == '_' {
                self.bump();
            } else if c == '.' && !is_float {
                is_float = true;
                self.bump();
            } else if (c == 'e' || c == 'E') && self.pos > start {
                is_float = true;
                self.bump();
                if !self.eat('-') {
                    self.eat('+');
                }
            } else {
                break;
            }
        }
        if self.peek().is_some_and(is_ident_start) {
            // `1.0f32`, `3x`: a number glued to letters.
            while self.peek().is_some_and(is_ident_char) {
                self.bump();
            }
            let span = Span::new(start, self.pos);
            return Err(Diagnostic::error(
                span,
                format!("`{}` is not a number", &self.text[span.range()]),
            ));
        }
        let span = Span::new(start, self.pos);
        let text: String = self.text[span.range()].replace('_', "");
        let bad = || Diagnostic::error(span, format!("`{text}` is not a number"));
        if text == "-" || text == "+" || text == "." || text.is_empty() {
            return Err(self.expected_at(start, "a value"));
        }
        if is_float {
            text.parse::<f64>().map(Kind::Float).map_err(|_| bad())
        } else {
            text.parse::<i128>().map(Kind::Int).map_err(|_| bad())
        }
    }

    pub(super) fn expected_at(&mut self, pos: usize, what: &str) -> Diagnostic {
        self.pos = pos;
        self.expected(what)
    }

    pub(super) fn string(&mut self) -> PResult<String> {
        let start = self.pos;
        self.bump(); // '"'
        let mut out = String::new();
        loop {
            let Some(c) = self.bump() else {
                return Err(
                    Diagnostic::error(Span::new(start, start + 1), "unterminated string")
                        .with_label("this string is never closed"),
                );
            };
            match c {
                '"' => return Ok(out),
                '\\' => out.push(self.escape()?),
                c => out.push(c),
            }
        }
    }

    pub(super) fn escape(&mut self) -> PResult<char> {
        let at = self.pos - 1;
        let bad = |p: &Self| Diagnostic::error(Span::new(at, p.pos), "unknown escape sequence");
        Ok(match self.bump() {
            Some('n') => '\n',
            Some('t') => '\t',
            Some('r') => '\r',
            Some('0') => '\0',
            Some('\\') => '\\',
            Some('"') => '"',
            Some('\'') => '\'',
            Some('x') => {
                let hex = self.rest().get(..2).unwrap_or("").to_string();
                self.pos += hex.len();
                u8::from_str_radix(&hex, 16)
                    .ok()
                    .filter(|b| b.is_ascii())
                    .map(char::from)
                    .ok_or_else(|| bad(self))?
            }
            Some('u') => {
                if !self.eat('{') {
                    return Err(bad(self));
                }
                let end = self.rest().find('}').ok_or_else(|| bad(self))?;
                let hex = &self.rest()[..end];
                let c = u32::from_str_radix(hex, 16)
                    .ok()
                    .and_then(char::from_u32)
                    .ok_or_else(|| bad(self))?;
                self.pos += end + 1;
                c
            }
            _ => return Err(bad(self)),
        })
    }

    pub(super) fn raw_string(&mut self) -> PResult<String> {
        let start = self.pos;
        self.bump(); // 'r'
        let mut hashes = 0;
        while self.eat('#') {
            hashes += 1;
        }
        if !self.eat('"') {
            return Err(self.expected("`\"` to start a raw string"));
        }
        let close = format!("\"{}", "#".repeat(hashes));
        match self.rest().find(&close) {
            Some(end) => {
                let s = self.rest()[..end].to_string();
                self.pos += end + close.len();
                Ok(s)
            }
            None => Err(
                Diagnostic::error(Span::new(start, start + 1), "unterminated raw string")
                    .with_label(format!("this string is never closed with `{close}`")),
            ),
        }
    }

    pub(super) fn char_lit(&mut self) -> PResult<char> {
        let start = self.pos;
        self.bump();
        let c = match self.bump() {
            Some('\\') => self.escape()?,
            Some(c) => c,
            None => {
                return Err(Diagnostic::error(
                    Span::new(start, self.pos),
                    "unterminated character",
                ));
            }
        };
        if !self.eat('\'') {
            return Err(Diagnostic::error(
                Span::new(start, self.pos),
                "unterminated character",
            ));
        }
        Ok(c)
    }
}

/// Maps an offset inside a string literal's *content* to a byte offset in
/// the file, walking escapes, so errors inside expression strings land on
/// the right character. `literal` is the span of the literal, quotes included.
pub fn string_content_offset(file_text: &str, literal: Span, content_offset: usize) -> usize {
    let raw = &file_text[literal.range()];
    let mut i = 0; // byte index in raw
    // Skip the opening delimiter.
    if raw.starts_with('r') {
        i = raw.find('"').map_or(0, |q| q + 1);
    } else if raw.starts_with('"') {
        i = 1;
    }
    let is_raw = raw.starts_with('r');
    let mut produced = 0; // bytes of content produced so far
    let bytes = raw.as_bytes();
    while produced < content_offset && i < raw.len() {
        if !is_raw && bytes[i] == b'\\' {
            // One escape produces one char; find its length in the raw text.
            let esc_len = match bytes.get(i + 1) {
                Some(b'x') => 4,
                Some(b'u') => raw[i..].find('}').map_or(2, |e| e + 1),
                _ => 2,
            };
            let produced_char = decode_escape_len(&raw[i..i + esc_len.min(raw.len() - i)]);
            produced += produced_char;
            i += esc_len;
        } else {
            let c = raw[i..].chars().next().unwrap_or(' ');
            produced += c.len_utf8();
            i += c.len_utf8();
        }
    }
    literal.start as usize + i
}

/// The UTF-8 length of the char an escape sequence stands for.
fn decode_escape_len(esc: &str) -> usize {
    let mut p = Parser {
        text: esc,
        pos: 1,
        depth: 0,
    };
    p.escape().map(|c| c.len_utf8()).unwrap_or(1)
}
