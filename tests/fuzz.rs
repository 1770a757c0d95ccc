//! A deterministic mutation fuzzer over the shipped effects.
//!
//! Each `pipelines/*.ron` is mutated several hundred times: tokens and
//! characters deleted, duplicated and swapped; numbers replaced by extreme
//! values; names swapped for other names in the file; truncation; random
//! characters; unbalanced brackets and very deep nesting; and expression
//! strings replaced by random (mostly well-typed) expressions. Every
//! mutant is compiled, and:
//!
//! - compiling (and rendering the diagnostics) never panics;
//! - every diagnostic renders as `NAME:LINE:COL: error:` (or `warning:`)
//!   with its spans inside the text, on character boundaries, and its
//!   message on that one line (no control characters);
//! - no diagnostic is an internal error (generated code naga rejected);
//! - whenever compilation succeeds, every pass's WGSL parses and validates
//!   with naga again, independently of the compiler's own check.
//!
//! The random generator is a fixed-seed xorshift64* (`common::rng`), so a
//! failure reproduces.
//! Run with `--nocapture` to see the statistics.

mod common;

use std::fmt::Write as _;
use std::ops::Range;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use common::rng::Rng;
use naga::valid::{Capabilities, ValidationFlags, Validator};
use snowdrift::Diagnostic;
use snowdrift::diag::{Severity, SourceFile};

/// Mutants per shipped pipeline. `SNOWDRIFT_FUZZ_CASES` and
/// `SNOWDRIFT_FUZZ_SEED` change the count and the seeds for a longer hunt;
/// the defaults are what the test suite runs.
const CASES_PER_FILE: usize = 2000;

fn env_number(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Tok {
    Space,
    Comment,
    Str,
    Num,
    Ident,
    Punct,
}

/// A rough RON tokenizer: enough to mutate whole tokens.
fn tokens(text: &str) -> Vec<(Tok, Range<usize>)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let start = i;
        let c = b[i];
        let kind = if c.is_ascii_whitespace() {
            while i < b.len() && b[i].is_ascii_whitespace() {
                i += 1;
            }
            Tok::Space
        } else if text[i..].starts_with("//") {
            i += text[i..].find('\n').unwrap_or(b.len() - i);
            Tok::Comment
        } else if c == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i = (i + 1).min(b.len());
            while !text.is_char_boundary(i) {
                i += 1;
            }
            Tok::Str
        } else if c.is_ascii_digit() || (c == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit()
                    || b[i] == b'.'
                    || b[i] == b'e'
                    || (b[i] == b'-' && b[i - 1] == b'e'))
            {
                i += 1;
            }
            Tok::Num
        } else if c.is_ascii_alphabetic() || c == b'_' {
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            Tok::Ident
        } else {
            i += text[i..].chars().next().unwrap().len_utf8();
            Tok::Punct
        };
        out.push((kind, start..i));
    }
    out
}

/// Every name in the file: identifiers and the contents of strings that
/// look like names (node, attribute and parameter names).
fn names(text: &str) -> Vec<String> {
    let mut out: Vec<String> = tokens(text)
        .into_iter()
        .filter_map(|(k, r)| match k {
            Tok::Ident => Some(text[r].to_string()),
            Tok::Str if r.len() >= 2 => {
                let s = &text[r.start + 1..r.end - 1];
                s.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_')
                    .then(|| s.to_string())
            }
            _ => None,
        })
        .filter(|s| !s.is_empty())
        .collect();
    out.sort();
    out.dedup();
    out
}

const NUMBERS: &[&str] = &[
    "0",
    "-1",
    "1e30",
    "-1e30",
    "NaN",
    "inf",
    "-inf",
    "99999999999999999999999",
    "18446744073709551616",
    "4294967296",
    "-0.0",
    "0.0",
    "1e-30",
    "1e-45",
    "1e39",
    "-1e39",
    "1e308",
    "3.4028235e38",
    "3e38",
    "-3e38",
    "1e20",
    "1e-40",
    "0x7fffffffffffffff",
    "1",
    "0.5",
];

const JUNK: &[&str] = &[
    "(", ")", "[", "]", "{", "}", ",", ":", "\"", "'", "\\", "/*", "*/", "//", "#", "r#\"", "é",
    "€", "\u{0}", "\t", "\r", "\n", "😀", "-", ".", "e", "Some(", "None",
];

/// Types for the expression generator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ty {
    F32,
    V2,
    V3,
    V4,
    Bool,
}

const TYPES: &[Ty] = &[Ty::F32, Ty::V2, Ty::V3, Ty::V4, Ty::Bool];

impl Ty {
    /// A small expression of this type, to find which types fit a place.
    fn probe(self) -> &'static str {
        match self {
            Ty::F32 => "0.5",
            Ty::V2 => "vec2(0.5)",
            Ty::V3 => "vec3(0.5)",
            Ty::V4 => "vec4(0.5)",
            Ty::Bool => "age > 0.5",
        }
    }

    fn vector(n: usize) -> Ty {
        match n {
            1 => Ty::F32,
            2 => Ty::V2,
            3 => Ty::V3,
            _ => Ty::V4,
        }
    }

    fn width(self) -> usize {
        match self {
            Ty::F32 | Ty::Bool => 1,
            Ty::V2 => 2,
            Ty::V3 => 3,
            Ty::V4 => 4,
        }
    }
}

const FLOATS: &[&str] = &[
    "0.0", "1.0", "0.5", "2.0", "-3.5", "1e30", "1e-30", "7", ".25", "100.0", "0.0001", "1e38",
];
/// The language's component-wise functions taking `arity` arguments, from
/// its own table, so new functions are fuzzed without touching this file.
fn funcs(arity: usize) -> Vec<&'static str> {
    use snowdrift::ir::expr::{FUNCTIONS, Signature};
    FUNCTIONS
        .iter()
        .filter(|f| f.signature == Signature::Componentwise(arity))
        .map(|f| f.name)
        .collect()
}

/// Random expressions of a wanted type: mostly well-typed, now and then a
/// wrong piece, so the type checker gets exercised too.
struct ExprGen<'a> {
    rng: &'a mut Rng,
    /// Names from the file, for attributes, values and parameters.
    names: &'a [String],
}

impl ExprGen<'_> {
    fn gen_expr(&mut self, ty: Ty, depth: u32) -> String {
        if self.rng.chance(3) {
            let other = *self.rng.pick(TYPES);
            return self.leaf(other);
        }
        if depth == 0 || self.rng.chance(25) {
            return self.leaf(ty);
        }
        let d = depth - 1;
        if ty == Ty::Bool {
            return match self.rng.below(4) {
                0 => {
                    let op = *self.rng.pick(&["<", "<=", ">", ">=", "==", "!="]);
                    let (a, b) = (self.gen_expr(Ty::F32, d), self.gen_expr(Ty::F32, d));
                    format!("{a} {op} {b}")
                }
                1 => {
                    let op = *self.rng.pick(&["&&", "||"]);
                    let (a, b) = (self.gen_expr(Ty::Bool, d), self.gen_expr(Ty::Bool, d));
                    format!("({a}) {op} ({b})")
                }
                2 => format!("!({})", self.gen_expr(Ty::Bool, d)),
                _ => self.leaf(Ty::Bool),
            };
        }
        match self.rng.below(9) {
            0 | 1 => {
                let op = *self.rng.pick(&["+", "-", "*", "/", "%"]);
                let rhs = if self.rng.chance(30) { Ty::F32 } else { ty };
                let (a, b) = (self.gen_expr(ty, d), self.gen_expr(rhs, d));
                format!("({a} {op} {b})")
            }
            2 => format!("-{}", self.gen_expr(ty, d)),
            3 => {
                let f = *self.rng.pick(&funcs(1));
                format!("{f}({})", self.gen_expr(ty, d))
            }
            4 => {
                let f = *self.rng.pick(&funcs(2));
                let (a, b) = (self.gen_expr(ty, d), self.gen_expr(ty, d));
                format!("{f}({a}, {b})")
            }
            5 => {
                let f = *self.rng.pick(&funcs(3));
                let last = if self.rng.chance(50) { Ty::F32 } else { ty };
                let (a, b) = (self.gen_expr(ty, d), self.gen_expr(ty, d));
                let c = self.gen_expr(last, d);
                format!("{f}({a}, {b}, {c})")
            }
            6 => {
                let c = self.gen_expr(Ty::Bool, d);
                let (a, b) = (self.gen_expr(ty, d), self.gen_expr(ty, d));
                format!("({c} ? {a} : {b})")
            }
            7 => self.special(ty, d),
            _ => self.construct(ty, d),
        }
    }

    /// Functions whose types are not component-wise.
    fn special(&mut self, ty: Ty, d: u32) -> String {
        let v = Ty::vector(2 + self.rng.below(3));
        match (ty, self.rng.below(4)) {
            (Ty::F32, 0) => format!("length({})", self.gen_expr(v, d)),
            (Ty::F32, 1) => {
                let (a, b) = (self.gen_expr(v, d), self.gen_expr(v, d));
                format!("dot({a}, {b})")
            }
            (Ty::F32, 2) => {
                let (a, b) = (self.gen_expr(v, d), self.gen_expr(v, d));
                format!("distance({a}, {b})")
            }
            (Ty::F32, _) => format!("noise({})", self.gen_expr(Ty::V3, d)),
            (Ty::V3, 0) => {
                let (a, b) = (self.gen_expr(ty, d), self.gen_expr(ty, d));
                format!("cross({a}, {b})")
            }
            (Ty::V3, 1) => format!("curl({})", self.gen_expr(ty, d)),
            (_, 2) => {
                let (a, b) = (self.gen_expr(ty, d), self.gen_expr(ty, d));
                format!("reflect({a}, {b})")
            }
            _ => format!("normalize({})", self.gen_expr(ty, d)),
        }
    }

    /// `vecN(..)` from pieces, or a swizzle of a vector.
    fn construct(&mut self, ty: Ty, d: u32) -> String {
        let n = ty.width();
        if self.rng.chance(30) {
            let from = Ty::vector((n + self.rng.below(2)).clamp(2, 4));
            let set = if self.rng.chance(50) { "xyzw" } else { "rgba" };
            let sw: String = (0..n)
                .map(|_| set.as_bytes()[self.rng.below(from.width())] as char)
                .collect();
            return format!("({}).{sw}", self.gen_expr(from, d));
        }
        let mut parts = Vec::new();
        let mut left = n;
        while left > 0 {
            let k = 1 + self.rng.below(left);
            parts.push(self.gen_expr(Ty::vector(k), d));
            left -= k;
        }
        if n == 1 {
            return parts.remove(0);
        }
        format!("vec{n}({})", parts.join(", "))
    }

    fn leaf(&mut self, ty: Ty) -> String {
        let name = |g: &mut Self| g.rng.pick(g.names).clone();
        match ty {
            Ty::Bool => match self.rng.below(3) {
                0 => "true".into(),
                1 => "false".into(),
                _ => format!("life > {}", self.rng.pick(FLOATS)),
            },
            Ty::F32 => match self.rng.below(12) {
                0 => "time".into(),
                1 => "age".into(),
                2 => "life".into(),
                3 => "dt".into(),
                4 => "pi".into(),
                5 => "lifetime".into(),
                6 => "rand()".into(),
                7 => format!("params.{}", name(self)),
                8 => name(self),
                9 => format!("position.{}", self.rng.pick(&["x", "y", "z"])),
                _ => self.rng.pick(FLOATS).to_string(),
            },
            Ty::V3 => match self.rng.below(7) {
                0 => "position".into(),
                1 => "velocity".into(),
                2 => "direction".into(),
                3 => "rand_dir()".into(),
                4 => format!("params.{}", name(self)),
                5 => name(self),
                _ => format!("vec3({})", self.rng.pick(FLOATS)),
            },
            _ => match self.rng.below(3) {
                0 => format!("params.{}", name(self)),
                1 => name(self),
                _ => format!("vec{}({})", ty.width(), self.rng.pick(FLOATS)),
            },
        }
    }
}

/// A number for a node's field: usually modest, sometimes extreme.
fn number(rng: &mut Rng) -> String {
    if rng.chance(10) {
        return rng.pick(NUMBERS).to_string();
    }
    let magnitude = [0.01, 0.1, 1.0, 10.0][rng.below(4)];
    let sign = if rng.chance(15) { -1.0 } else { 1.0 };
    format!("{:?}", sign * magnitude * (1 + rng.below(9)) as f64)
}

fn vec3(rng: &mut Rng) -> String {
    format!("({}, {}, {})", number(rng), number(rng), number(rng))
}

fn expr_of(rng: &mut Rng, names: &[String], ty: Ty) -> String {
    let depth = 1 + rng.below(3) as u32;
    let e = ExprGen { rng, names }.gen_expr(ty, depth);
    format!("\"{e}\"")
}

/// A scalar input: a number, or now and then an expression.
fn scalar(rng: &mut Rng, names: &[String]) -> String {
    if rng.chance(20) {
        expr_of(rng, names, Ty::F32)
    } else {
        number(rng)
    }
}

fn volume(rng: &mut Rng) -> String {
    if rng.chance(50) {
        format!("Box(center: {}, half: {})", vec3(rng), vec3(rng))
    } else {
        format!("Sphere(center: {}, radius: {})", vec3(rng), number(rng))
    }
}

/// An operation node of a random kind, in file syntax.
fn random_node(rng: &mut Rng, names: &[String]) -> String {
    let falloff = |rng: &mut Rng| *rng.pick(&["Constant", "Linear", "InverseSquare"]);
    match rng.below(13) {
        0 => format!("Gravity({})", vec3(rng)),
        1 => format!("Drag({})", scalar(rng, names)),
        2 => format!(
            "Wind(velocity: {}, coupling: {})",
            vec3(rng),
            scalar(rng, names)
        ),
        3 => format!(
            "Attractor(center: {}, strength: {}, falloff: {}, radius: {})",
            vec3(rng),
            scalar(rng, names),
            falloff(rng),
            number(rng)
        ),
        4 => format!(
            "Vortex(center: {}, axis: {}, strength: {}, falloff: {}, radius: {}, pull: {})",
            vec3(rng),
            vec3(rng),
            scalar(rng, names),
            falloff(rng),
            number(rng),
            scalar(rng, names)
        ),
        5 => format!(
            "Turbulence(strength: {}, scale: {}, noise: {}, speed: {})",
            scalar(rng, names),
            number(rng),
            rng.pick(&["Curl", "Value"]),
            number(rng)
        ),
        6 => format!("Force({})", expr_of(rng, names, Ty::V3)),
        7 => format!(
            "Set(attr: \"velocity\", value: {})",
            expr_of(rng, names, Ty::V3)
        ),
        8 | 9 => {
            let shape = match rng.below(3) {
                0 => format!("Plane(normal: {}, offset: {})", vec3(rng), number(rng)),
                1 => format!(
                    "Sphere(center: {}, radius: {}, inside: {})",
                    vec3(rng),
                    number(rng),
                    rng.chance(50)
                ),
                _ => format!(
                    "Box(center: {}, half: {}, inside: {})",
                    vec3(rng),
                    vec3(rng),
                    rng.chance(50)
                ),
            };
            format!(
                "Collide(shape: {shape}, restitution: {}, friction: {}, on_contact: {}, radius: {}, movable: {})",
                number(rng),
                number(rng),
                rng.pick(&["Bounce", "Stick", "Kill"]),
                number(rng),
                rng.chance(30)
            )
        }
        10 => format!("Kill(SpeedBelow({}))", scalar(rng, names)),
        11 => format!(
            "Kill({}({}))",
            rng.pick(&["Outside", "Inside"]),
            volume(rng)
        ),
        _ => format!("Kill(When({}))", expr_of(rng, names, Ty::Bool)),
    }
}

fn splice(text: &str, range: Range<usize>, with: &str) -> String {
    let mut s = String::with_capacity(text.len() + with.len());
    s.push_str(&text[..range.start]);
    s.push_str(with);
    s.push_str(&text[range.end..]);
    s
}

/// A character boundary at or before `i`.
fn floor_boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// One source file prepared for mutation.
struct Seed {
    name: String,
    text: String,
    names: Vec<String>,
    /// Expression strings (ranges of their contents) and the types that
    /// compile in each place.
    exprs: Vec<(Range<usize>, Vec<Ty>)>,
}

impl Seed {
    fn new(name: &str, text: String) -> Seed {
        let mut exprs = Vec::new();
        for (k, r) in tokens(&text) {
            if k != Tok::Str || r.len() < 2 {
                continue;
            }
            let inner = r.start + 1..r.end - 1;
            let fits: Vec<Ty> = TYPES
                .iter()
                .copied()
                .filter(|t| {
                    let probe = splice(&text, inner.clone(), t.probe());
                    snowdrift::compile_str(name, &probe).is_ok()
                })
                .collect();
            if !fits.is_empty() {
                exprs.push((inner, fits));
            }
        }
        Seed {
            name: name.to_string(),
            names: names(&text),
            text,
            exprs,
        }
    }

    /// One mutant and a description of what was done to it.
    fn mutate(&self, rng: &mut Rng) -> (String, String) {
        let mut text = self.text.clone();
        let mut what = Vec::new();
        for _ in 0..1 + rng.below(3) {
            let (t, w) = self.mutate_once(&text, rng);
            text = t;
            what.push(w);
        }
        (text, what.join("; "))
    }

    fn mutate_once(&self, text: &str, rng: &mut Rng) -> (String, String) {
        let toks = tokens(text);
        let solid: Vec<Range<usize>> = toks
            .iter()
            .filter(|(k, _)| *k != Tok::Space && *k != Tok::Comment)
            .map(|(_, r)| r.clone())
            .collect();
        let of_kind = |rng: &mut Rng, kind: Tok| {
            let c: Vec<&Range<usize>> = toks
                .iter()
                .filter(|(k, _)| *k == kind)
                .map(|(_, r)| r)
                .collect();
            (!c.is_empty()).then(|| c[rng.below(c.len())].clone())
        };
        let at = |rng: &mut Rng| floor_boundary(text, rng.below(text.len() + 1));
        if solid.is_empty() {
            return (format!("{text}("), "append `(` to an empty text".into());
        }
        let any_tok = |rng: &mut Rng| solid[rng.below(solid.len())].clone();
        match rng.below(20) {
            0 => {
                let r = any_tok(rng);
                let what = format!("delete token {:?}", &text[r.clone()]);
                (splice(text, r, ""), what)
            }
            1 => {
                let r = any_tok(rng);
                let t = text[r.clone()].to_string();
                (
                    splice(text, r.end..r.end, &t),
                    format!("duplicate token {t:?}"),
                )
            }
            2 => {
                let (a, b) = (any_tok(rng), any_tok(rng));
                let (a, b) = if a.start <= b.start { (a, b) } else { (b, a) };
                if a.end > b.start {
                    return (text.to_string(), "swap a token with itself".into());
                }
                let s = [
                    &text[..a.start],
                    &text[b.clone()],
                    &text[a.end..b.start],
                    &text[a.clone()],
                    &text[b.end..],
                ]
                .concat();
                (s, format!("swap {:?} and {:?}", &text[a], &text[b]))
            }
            3 => {
                let i = at(rng);
                let end = i + text[i..].chars().next().map_or(0, char::len_utf8);
                (
                    splice(text, i..end, ""),
                    format!("delete the character at {i}"),
                )
            }
            4 => {
                let i = at(rng);
                let c: String = text[i..].chars().take(1).collect();
                (
                    splice(text, i..i, &c),
                    format!("duplicate the character at {i}"),
                )
            }
            5 | 6 => match of_kind(rng, Tok::Num) {
                Some(r) => {
                    let n = *rng.pick(NUMBERS);
                    let what = format!("number {:?} -> {n}", &text[r.clone()]);
                    (splice(text, r, n), what)
                }
                None => (text.to_string(), "no number to replace".into()),
            },
            7 | 8 => {
                let kind = if rng.chance(50) { Tok::Ident } else { Tok::Str };
                match of_kind(rng, kind) {
                    Some(r) => {
                        let n = rng.pick(&self.names).clone();
                        let with = if kind == Tok::Str {
                            format!("\"{n}\"")
                        } else {
                            n
                        };
                        let what = format!("name {:?} -> {with}", &text[r.clone()]);
                        (splice(text, r, &with), what)
                    }
                    None => (text.to_string(), "no name to replace".into()),
                }
            }
            9 => {
                let i = at(rng);
                (text[..i].to_string(), format!("truncate at {i}"))
            }
            10 => {
                let i = at(rng);
                let j = *rng.pick(JUNK);
                (splice(text, i..i, j), format!("insert {j:?} at {i}"))
            }
            11 => {
                let i = at(rng);
                let n = *rng.pick(&[10, 63, 64, 65, 500, 5000]);
                let open = *rng.pick(&["(", "[", "{", "Some("]);
                let close = match open {
                    "[" => "]",
                    "{" => "}",
                    _ => ")",
                };
                let balanced = rng.chance(50);
                let mut s = open.repeat(n);
                if balanced {
                    s += "1";
                    s += &close.repeat(n);
                }
                let what = format!("insert {n} x {open:?} (balanced: {balanced}) at {i}");
                (splice(text, i..i, &s), what)
            }
            16 | 17 => self.insert_node(text, rng),
            18 => {
                // A setting the shipped effects leave at its default.
                let opt = *rng.pick(&[
                    "allocator: GpuFreeList,",
                    "allocator: CpuHeap,",
                    "passes: Split,",
                    "passes: Fused,",
                    "integrate: Verlet,",
                    "sort: Full,",
                    "sort: OddEvenMerge(passes_per_frame: 1),",
                    "time_step: 0.001,",
                    "seed: 4294967295,",
                ]);
                match text.find("capacity:") {
                    Some(i) => (
                        splice(text, i..i, &format!("{opt}\n    ")),
                        format!("set {opt}"),
                    ),
                    None => (text.to_string(), "no place for a setting".into()),
                }
            }
            12 => match self.expr_in(text, rng) {
                Some((r, _)) => {
                    let n = *rng.pick(&[10, 63, 64, 65, 500]);
                    let s = format!("{}1.0{}", "(".repeat(n), ")".repeat(n));
                    (
                        splice(text, r, &s),
                        format!("an expression nested {n} deep"),
                    )
                }
                None => (text.to_string(), "no expression to nest".into()),
            },
            _ => match self.expr_in(text, rng) {
                Some((r, fits)) => {
                    let ty = *rng.pick(&fits);
                    let depth = 1 + rng.below(4) as u32;
                    let mut g = ExprGen {
                        rng,
                        names: &self.names,
                    };
                    let e = g.gen_expr(ty, depth);
                    let what = format!("expression ({ty:?}) {:?} -> {e:?}", &text[r.clone()]);
                    (splice(text, r, &e), what)
                }
                None => (text.to_string(), "no expression to replace".into()),
            },
        }
    }

    /// Adds a random operation node (of any kind, with mostly sensible and
    /// sometimes extreme values) and lists it first in `update`.
    fn insert_node(&self, text: &str, rng: &mut Rng) -> (String, String) {
        let (Some(nodes), Some(update)) = (text.find("nodes: {"), text.find("update: [")) else {
            return (text.to_string(), "no place for a node".into());
        };
        let node = random_node(rng, &self.names);
        let name = format!("fz{}", rng.below(1000));
        let at_nodes = nodes + "nodes: {".len();
        let at_update = update + "update: [".len();
        let s = splice(text, at_update..at_update, &format!("\"{name}\", "));
        let s = splice(
            &s,
            at_nodes..at_nodes,
            &format!("\n        \"{name}\": {node},"),
        );
        (s, format!("add node {name}: {node}"))
    }

    /// An expression string of the original file, if the text still has it
    /// where it was (earlier mutations may have moved it).
    fn expr_in(&self, text: &str, rng: &mut Rng) -> Option<(Range<usize>, Vec<Ty>)> {
        if self.exprs.is_empty() {
            return None;
        }
        let (r, fits) = rng.pick(&self.exprs).clone();
        let same = text.get(r.clone()) == self.text.get(r.clone())
            && text.as_bytes().get(r.end) == Some(&b'"');
        same.then_some((r, fits))
    }
}

/// Compiles one text; `Ok(true)` if it compiled and every pass validates,
/// `Ok(false)` if it failed properly, `Err` with what is wrong otherwise.
fn judge(name: &str, text: &str) -> Result<bool, String> {
    let result = catch_unwind(AssertUnwindSafe(|| {
        let r = snowdrift::compile_str(name, text);
        // Rendering must not panic either.
        let rendered: Vec<(Diagnostic, String)> = match &r {
            Ok(c) => {
                let f = SourceFile::new(name, text);
                c.warnings
                    .iter()
                    .map(|d| (d.clone(), d.render(&f)))
                    .collect()
            }
            Err((f, ds)) => ds.iter().map(|d| (d.clone(), d.render(f))).collect(),
        };
        (r.map(|c| c.compiled), rendered)
    }));
    let (result, rendered) = match result {
        Ok(x) => x,
        Err(e) => {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            return Err(format!("panicked: {msg}"));
        }
    };
    for (d, text_of) in &rendered {
        check_diagnostic(name, text, d, text_of)?;
    }
    let compiled = match result {
        Err(_) if rendered.iter().any(|(d, _)| d.is_error()) => return Ok(false),
        Err(_) => return Err("failed without an error diagnostic".into()),
        Ok(c) => c,
    };
    let passes: Vec<_> = compiled.systems.iter().flat_map(|s| &s.passes).collect();
    if passes.is_empty() {
        return Err("compiled to no passes".into());
    }
    for p in passes {
        let module = naga::front::wgsl::parse_str(&p.wgsl).map_err(|e| {
            let e = e.emit_to_string(&p.wgsl);
            format!("pass `{}` does not parse:\n{e}", p.desc.name)
        })?;
        Validator::new(ValidationFlags::all(), Capabilities::default())
            .validate(&module)
            .map_err(|e| {
                let e = e.emit_to_string(&p.wgsl);
                format!("pass `{}` does not validate:\n{e}", p.desc.name)
            })?;
    }
    Ok(true)
}

fn check_diagnostic(name: &str, text: &str, d: &Diagnostic, rendered: &str) -> Result<(), String> {
    let kind = match d.severity {
        Severity::Error => "error",
        Severity::Warning => "warning",
    };
    let first = rendered.lines().next().unwrap_or("");
    let well_formed = first
        .strip_prefix(&format!("{name}:"))
        .and_then(|rest| rest.split_once(&format!(": {kind}: ")))
        .is_some_and(|(place, msg)| {
            let nums: Vec<&str> = place.split(':').collect();
            nums.len() == 2
                && nums.iter().all(|n| n.parse::<usize>().is_ok_and(|n| n > 0))
                && !msg.is_empty()
        });
    if !well_formed {
        return Err(format!(
            "diagnostic does not start with `{name}:LINE:COL: {kind}:`:\n{rendered}"
        ));
    }
    if d.message.starts_with("internal error") {
        return Err(format!(
            "internal error (generated code naga rejected):\n{rendered}"
        ));
    }
    // The first line holds the whole message (cargo-fuzz found a raw line
    // break in one: tests/fuzz_regressions/compile/error_16.ron).
    if d.message.contains(|c: char| c.is_control()) {
        return Err(format!("a control character in {:?}", d.message));
    }
    let spans = std::iter::once(d.span).chain(d.related.iter().map(|(s, _)| *s));
    for s in spans {
        let (a, b) = (s.start as usize, s.end as usize);
        if a > b || b > text.len() || !text.is_char_boundary(a) || !text.is_char_boundary(b) {
            return Err(format!(
                "span {a}..{b} is not inside the text ({} bytes) on character boundaries:\n{rendered}",
                text.len()
            ));
        }
    }
    Ok(())
}

/// Mutants that once broke the compiler, kept as regressions: in the named
/// pipeline, each first text (which occurs once) becomes the second.
const REGRESSIONS: &[(&str, &[(&str, &str)])] = &[
    // A drag so weak that the closed form's (a + w) / k overflowed: naga
    // folds the literal expression and rejects the infinity.
    ("sparks_stateless.ron", &[("Drag(0.6)", "Drag(1e-45)")]),
    // Likewise an acceleration near f32::MAX divided by the drag.
    (
        "sparks_stateless.ron",
        &[(
            "Gravity((0.0, -9.81, 0.0))",
            "Gravity((3.4028235e38, -9.81, 0.0))",
        )],
    ),
    // Node names went into `//` comments raw; a line break ended the
    // comment and the rest of the name became code.
    ("fountain.ron", &[("\"jet\": Spawn", "\"j\net\": Spawn")]),
    (
        "fountain.ron",
        &[
            ("\"air\": Drag", "\"a\ni\r\": Drag"),
            ("\"air\", \"ground\"", "\"a\ni\r\", \"ground\""),
        ],
    ),
];

fn pipelines() -> Vec<(String, String)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let name = format!("pipelines/{}", p.file_name().unwrap().to_string_lossy());
            let text = std::fs::read_to_string(&p).unwrap();
            (name, text)
        })
        .collect()
}

#[test]
fn mutated_pipelines_never_break_the_compiler() {
    let seeds: Vec<Seed> = pipelines()
        .into_iter()
        .map(|(name, text)| Seed::new(&name, text))
        .collect();
    assert!(!seeds.is_empty(), "no pipelines to mutate");
    let mut failures = Vec::new();
    let (mut cases, mut compiled) = (0usize, 0usize);
    for (i, seed) in seeds.iter().enumerate() {
        assert_eq!(
            judge(&seed.name, &seed.text),
            Ok(true),
            "{} must compile unmutated",
            seed.name
        );
        let mut rng = Rng::new(env_number("SNOWDRIFT_FUZZ_SEED", 0x5EED_0000) + i as u64);
        let mut file_compiled = 0;
        let per_file = env_number("SNOWDRIFT_FUZZ_CASES", CASES_PER_FILE as u64) as usize;
        for case in 0..per_file {
            let (text, what) = seed.mutate(&mut rng);
            cases += 1;
            match judge(&seed.name, &text) {
                Ok(true) => file_compiled += 1,
                Ok(false) => {}
                Err(why) if failures.len() < 5 => {
                    let mut f = String::new();
                    let _ = writeln!(f, "{} case {case}: {what}", seed.name);
                    let _ = writeln!(f, "{why}");
                    let _ = writeln!(f, "--- mutated text ---\n{text}\n--- end ---");
                    failures.push(f);
                }
                Err(why) => {
                    let why = why.lines().next().unwrap_or("");
                    failures.push(format!("{} case {case}: {what}: {why}", seed.name));
                }
            }
        }
        println!(
            "{}: {per_file} mutants, {file_compiled} compiled, {} expression sites",
            seed.name,
            seed.exprs.len()
        );
        compiled += file_compiled;
    }
    println!(
        "fuzz: {cases} mutants, {compiled} compiled, {} failures",
        failures.len()
    );
    assert!(
        failures.is_empty(),
        "{} of {cases} mutants broke the compiler:\n\n{}",
        failures.len(),
        failures.join("\n")
    );
    // The mutants must reach code generation often, or (c) checks little.
    assert!(
        compiled * 10 >= cases,
        "only {compiled} of {cases} mutants compiled"
    );
}

#[test]
fn regressions_stay_fixed() {
    let pipelines = pipelines();
    for (base, edits) in REGRESSIONS {
        let (name, text) = pipelines
            .iter()
            .find(|(n, _)| n.ends_with(base))
            .unwrap_or_else(|| panic!("no pipeline {base}"));
        let mut mutant = text.clone();
        for (from, to) in *edits {
            assert_eq!(
                mutant.matches(from).count(),
                1,
                "{base}: {from:?} must occur once"
            );
            mutant = mutant.replacen(from, to, 1);
        }
        // Each of these compiles, and its WGSL must validate.
        assert_eq!(judge(name, &mutant), Ok(true), "{base} with {edits:?}");
    }
}

#[test]
fn the_judge_catches_what_it_should() {
    use snowdrift::diag::Span;
    // A span past the end of the text and malformed first lines are caught.
    let text = "x";
    let d = Diagnostic::error(Span::new(0, 5), "m");
    assert!(check_diagnostic("a.ron", text, &d, "a.ron:1:1: error: m\n").is_err());
    let d = Diagnostic::error(Span::new(0, 1), "m");
    assert!(check_diagnostic("a.ron", text, &d, "a.ron:1:1: error: m\n").is_ok());
    assert!(check_diagnostic("a.ron", text, &d, "a.ron: error: m\n").is_err());
    assert!(check_diagnostic("a.ron", text, &d, "b.ron:1:1: error: m\n").is_err());
    assert!(check_diagnostic("a.ron", text, &d, "a.ron:1:1: warning: m\n").is_err());
    // A text that compiles is judged to, and one that does not is not.
    let (name, good) = &pipelines()[0];
    assert_eq!(judge(name, good), Ok(true));
    assert_eq!(judge(name, &good[..good.len() / 2]), Ok(false));
    // The tokenizer sees whole tokens.
    let kinds: Vec<Tok> = tokens("a: \"b c\", -1.5e3 // x")
        .iter()
        .map(|t| t.0)
        .collect();
    use Tok::*;
    assert_eq!(
        kinds,
        [Ident, Punct, Space, Str, Punct, Space, Num, Space, Comment]
    );
    // The generator is deterministic.
    let (mut a, mut b) = (Rng::new(1), Rng::new(1));
    assert!((0..100).all(|_| a.next_u64() == b.next_u64()));
}
