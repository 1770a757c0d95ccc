//! The expression language: lexer, parser and the table of functions.
//!
//! A small typed language, WGSL-flavoured, for `Value` nodes and any input
//! written as a string:
//!
//! ```text
//! params.wind * (1.0 + params.gust * sin(time * 0.7 + position.x))
//! age > 0.5 && length(velocity) < 2.0 ? 1.0 : 0.0
//! ```
//!
//! Literals are f32; `vec2/vec3/vec4(..)` build vectors; `.x`/`.xyz`/`.rgba`
//! swizzle; `params.NAME` reads a parameter; other names are attributes,
//! value nodes or built-ins (`time`, `dt`, `life`, `direction`, `pi`,
//! `tau`, `true`, `false`). The functions are those of [`FUNCTIONS`], plus
//! [`SPECIAL_FUNCTIONS`] (constructors and random numbers).
//! Operators: `+ - * / %` (a scalar mixes with a vector), comparisons and
//! `&& || !` on scalars, and `cond ? a : b`.
//!
//! This module produces an untyped syntax tree with offsets into the
//! expression text; [`super::lower`] resolves names and checks types.

use std::ops::Range;

use super::{BinOp, Func, UnOp};

/// One node of a parsed expression, before names are resolved or types
/// checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Ast {
    /// What the node is.
    pub kind: AstKind,
    /// Byte range in the expression text.
    pub range: Range<usize>,
}

/// The forms of an expression node.
#[derive(Clone, Debug, PartialEq)]
pub enum AstKind {
    /// A number literal (`1`, `2.5`, `1e-3`, `1.0f`).
    Num(f64),
    /// A bare name: an attribute, value node or built-in (`time`, `pi`,
    /// `true`, ..), resolved later.
    Name(String),
    /// `base.field`: a swizzle, or `params.NAME`; the range is the field's.
    Member(Box<Ast>, String, Range<usize>),
    /// `name(args)`; the range is the name's.
    Call(String, Range<usize>, Vec<Ast>),
    /// `-a` or `!a`.
    Unary(UnOp, Box<Ast>),
    /// `a op b`.
    Binary(BinOp, Box<Ast>, Box<Ast>),
    /// `cond ? a : b`: the condition, then the value if true, then if false.
    Ternary(Box<Ast>, Box<Ast>, Box<Ast>),
}

/// Why an expression string does not parse, and where.
#[derive(Clone, Debug, PartialEq)]
pub struct SyntaxError {
    /// The diagnostic's message ("expected `)`, found `,`").
    pub message: String,
    /// Byte range in the expression text (lowering maps it into the file).
    pub range: Range<usize>,
    /// Text for under the carets; empty when there is nothing to add.
    pub label: String,
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Punct(&'static str),
    End,
}

const PUNCTS: &[&str] = &[
    "&&", "||", "<=", ">=", "==", "!=", "+", "-", "*", "/", "%", "<", ">", "!", "?", ":", "(", ")",
    ",", ".",
];

struct Lexer<'a> {
    text: &'a str,
    pos: usize,
}

impl Lexer<'_> {
    fn next(&mut self) -> Result<(Tok, Range<usize>), SyntaxError> {
        let rest = &self.text[self.pos..];
        let trimmed = rest.trim_start();
        self.pos += rest.len() - trimmed.len();
        let start = self.pos;
        let Some(c) = trimmed.chars().next() else {
            return Ok((Tok::End, start..start));
        };
        if c.is_ascii_digit()
            || (c == '.' && trimmed[1..].starts_with(|c: char| c.is_ascii_digit()))
        {
            let mut end = 0;
            let bytes = trimmed.as_bytes();
            let mut seen_dot = false;
            let mut seen_exp = false;
            while end < bytes.len() {
                let b = bytes[end];
                if b.is_ascii_digit() {
                    end += 1;
                } else if b == b'.' && !seen_dot && !seen_exp {
                    // `1.x` would be a swizzle of a literal: not allowed, but
                    // `1.` and `1.5` are numbers.
                    if bytes.get(end + 1).is_some_and(|n| n.is_ascii_alphabetic()) {
                        break;
                    }
                    seen_dot = true;
                    end += 1;
                } else if (b == b'e' || b == b'E') && !seen_exp {
                    let sign = matches!(bytes.get(end + 1), Some(b'+' | b'-'));
                    let digit_at = end + 1 + usize::from(sign);
                    if !bytes.get(digit_at).is_some_and(u8::is_ascii_digit) {
                        break;
                    }
                    seen_exp = true;
                    end = digit_at;
                } else {
                    break;
                }
            }
            // An `f`/`u` suffix, as WGSL allows, is accepted for f32 only.
            let text = &trimmed[..end];
            let mut len = end;
            if trimmed[end..].starts_with('f') {
                len += 1;
            }
            if trimmed[len..].starts_with(|c: char| c.is_ascii_alphanumeric() || c == '_') {
                let bad_end = trimmed[len..]
                    .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                    .map_or(trimmed.len(), |i| i + len);
                return Err(SyntaxError {
                    message: format!("`{}` is not a number", &trimmed[..bad_end]),
                    range: start..start + bad_end,
                    label: "numbers are f32 literals like `1.5` or `2e-3`".into(),
                });
            }
            self.pos += len;
            let v: f64 = text.parse().map_err(|_| SyntaxError {
                message: format!("`{text}` is not a number"),
                range: start..start + len,
                label: String::new(),
            })?;
            return Ok((Tok::Num(v), start..self.pos));
        }
        if c.is_ascii_alphabetic() || c == '_' {
            let len = trimmed
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(trimmed.len());
            self.pos += len;
            return Ok((Tok::Ident(trimmed[..len].to_string()), start..self.pos));
        }
        for p in PUNCTS {
            if trimmed.starts_with(p) {
                self.pos += p.len();
                return Ok((Tok::Punct(p), start..self.pos));
            }
        }
        let len = c.len_utf8();
        Err(SyntaxError {
            message: format!("unexpected character `{c}`"),
            range: start..start + len,
            label: "not part of the expression language".into(),
        })
    }
}

/// Parses one expression: the whole text, nothing after it. Fails at the
/// first lexical or syntax error, on an empty text, or past 64 levels of
/// nesting.
pub fn parse(text: &str) -> Result<Ast, SyntaxError> {
    let mut lexer = Lexer { text, pos: 0 };
    let mut toks = Vec::new();
    loop {
        let t = lexer.next()?;
        let end = t.0 == Tok::End;
        toks.push(t);
        if end {
            break;
        }
    }
    let mut p = Parser {
        toks,
        at: 0,
        depth: 0,
    };
    if p.peek() == &Tok::End {
        return Err(SyntaxError {
            message: "empty expression".into(),
            range: 0..text.len(),
            label: "write a value here".into(),
        });
    }
    let ast = p.expr()?;
    if p.peek() != &Tok::End {
        let (tok, range) = p.toks[p.at].clone();
        return Err(SyntaxError {
            message: format!("unexpected {} after the expression", describe(&tok)),
            range,
            label: "expected an operator or the end of the expression".into(),
        });
    }
    Ok(ast)
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Num(n) => format!("number `{n}`"),
        Tok::Ident(i) => format!("`{i}`"),
        Tok::Punct(p) => format!("`{p}`"),
        Tok::End => "the end of the expression".into(),
    }
}

struct Parser {
    toks: Vec<(Tok, Range<usize>)>,
    at: usize,
    depth: u32,
}

/// Deeper nesting than this is refused rather than risking the stack.
const MAX_DEPTH: u32 = 64;

impl Parser {
    fn peek(&self) -> &Tok {
        &self.toks[self.at].0
    }

    fn range(&self) -> Range<usize> {
        self.toks[self.at].1.clone()
    }

    fn bump(&mut self) -> (Tok, Range<usize>) {
        let t = self.toks[self.at].clone();
        if self.at + 1 < self.toks.len() {
            self.at += 1;
        }
        t
    }

    fn eat(&mut self, p: &str) -> bool {
        if matches!(self.peek(), Tok::Punct(q) if *q == p) {
            self.bump();
            true
        } else {
            false
        }
    }

    fn error(&self, expected: &str) -> SyntaxError {
        SyntaxError {
            message: format!("expected {expected}, found {}", describe(self.peek())),
            range: self.range(),
            label: String::new(),
        }
    }

    fn expr(&mut self) -> Result<Ast, SyntaxError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(SyntaxError {
                message: "expression is nested too deeply".into(),
                range: self.range(),
                label: format!("more than {MAX_DEPTH} levels"),
            });
        }
        let r = self.ternary();
        self.depth -= 1;
        r
    }

    fn ternary(&mut self) -> Result<Ast, SyntaxError> {
        let cond = self.binary(0)?;
        if self.eat("?") {
            let a = self.expr()?;
            if !self.eat(":") {
                return Err(self.error("`:` of `cond ? a : b`"));
            }
            let b = self.expr()?;
            let range = cond.range.start..b.range.end;
            return Ok(Ast {
                kind: AstKind::Ternary(Box::new(cond), Box::new(a), Box::new(b)),
                range,
            });
        }
        Ok(cond)
    }

    /// Precedence climbing over the binary operators.
    fn binary(&mut self, min_prec: u8) -> Result<Ast, SyntaxError> {
        let mut lhs = self.unary()?;
        while let Tok::Punct(p) = self.peek() {
            let Some((op, prec)) = binop(p) else { break };
            if prec < min_prec {
                break;
            }
            self.bump();
            let rhs = self.binary(prec + 1)?;
            let range = lhs.range.start..rhs.range.end;
            lhs = Ast {
                kind: AstKind::Binary(op, Box::new(lhs), Box::new(rhs)),
                range,
            };
        }
        Ok(lhs)
    }

    fn unary(&mut self) -> Result<Ast, SyntaxError> {
        let start = self.range().start;
        let op = if self.eat("-") {
            Some(UnOp::Neg)
        } else if self.eat("!") {
            Some(UnOp::Not)
        } else {
            None
        };
        if let Some(op) = op {
            self.depth += 1;
            if self.depth > MAX_DEPTH {
                return Err(SyntaxError {
                    message: "expression is nested too deeply".into(),
                    range: self.range(),
                    label: format!("more than {MAX_DEPTH} levels"),
                });
            }
            let inner = self.unary()?;
            self.depth -= 1;
            let range = start..inner.range.end;
            return Ok(Ast {
                kind: AstKind::Unary(op, Box::new(inner)),
                range,
            });
        }
        self.postfix()
    }

    fn postfix(&mut self) -> Result<Ast, SyntaxError> {
        let mut base = self.primary()?;
        while self.eat(".") {
            let (tok, range) = self.bump();
            let Tok::Ident(field) = tok else {
                self.at -= 1;
                return Err(self.error("a field or swizzle name after `.`"));
            };
            let full = base.range.start..range.end;
            base = Ast {
                kind: AstKind::Member(Box::new(base), field, range),
                range: full,
            };
        }
        Ok(base)
    }

    fn primary(&mut self) -> Result<Ast, SyntaxError> {
        let (tok, range) = self.bump();
        match tok {
            Tok::Num(n) => Ok(Ast {
                kind: AstKind::Num(n),
                range,
            }),
            Tok::Ident(name) => {
                if self.eat("(") {
                    let mut args = Vec::new();
                    if !self.eat(")") {
                        loop {
                            args.push(self.expr()?);
                            if self.eat(")") {
                                break;
                            }
                            if !self.eat(",") {
                                return Err(self.error("`,` or `)`"));
                            }
                        }
                    }
                    let end = self.toks[self.at.saturating_sub(1)].1.end;
                    Ok(Ast {
                        kind: AstKind::Call(name, range.clone(), args),
                        range: range.start..end,
                    })
                } else {
                    Ok(Ast {
                        kind: AstKind::Name(name),
                        range,
                    })
                }
            }
            Tok::Punct("(") => {
                let inner = self.expr()?;
                if !self.eat(")") {
                    return Err(self.error("`)`"));
                }
                Ok(inner)
            }
            other => {
                self.at -= usize::from(other != Tok::End);
                Err(self.error("a value"))
            }
        }
    }
}

fn binop(p: &str) -> Option<(BinOp, u8)> {
    Some(match p {
        "||" => (BinOp::Or, 1),
        "&&" => (BinOp::And, 2),
        "==" => (BinOp::Eq, 3),
        "!=" => (BinOp::Ne, 3),
        "<" => (BinOp::Lt, 4),
        "<=" => (BinOp::Le, 4),
        ">" => (BinOp::Gt, 4),
        ">=" => (BinOp::Ge, 4),
        "+" => (BinOp::Add, 5),
        "-" => (BinOp::Sub, 5),
        "*" => (BinOp::Mul, 6),
        "/" => (BinOp::Div, 6),
        "%" => (BinOp::Rem, 6),
        _ => return None,
    })
}

/// How a built-in function types its arguments.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Signature {
    /// Component-wise over f32 or vecN; scalar arguments widen to the
    /// vector width of the other arguments. The result has that width.
    Componentwise(usize),
    /// vecN (or f32) -> f32
    Reduce1,
    /// (vecN, vecN) -> f32
    Reduce2,
    /// vec only, one argument, same type back.
    VectorUnary,
    /// (vec3, vec3) -> vec3
    Cross,
    /// (vecN, vecN) -> vecN
    VectorBinary,
    /// vec3 -> f32
    NoiseScalar,
    /// vec3 -> vec3
    NoiseVector,
    /// (f32, f32) -> f32: a kernel of a distance and a radius.
    Kernel,
    /// (vec3, f32) -> vec3: a kernel's gradient at an offset, a vector
    /// clamped to a length.
    KernelGrad,
}

/// One built-in function of the language.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FuncDef {
    /// What authors write.
    pub name: &'static str,
    /// The IR function it lowers to.
    pub func: Func,
    /// How it types its arguments.
    pub signature: Signature,
    /// The WGSL spelling: a WGSL built-in, except for three helpers from
    /// `shaders/` (`mod_` + the type's name, e.g. `mod_vec3`, for the
    /// floored modulo; `value_noise`; `curl_noise`; the SPH kernels
    /// `sd_poly6`, `sd_spiky_grad`, `sd_visc_lap`).
    pub wgsl: &'static str,
}

const fn fd(name: &'static str, func: Func, signature: Signature, wgsl: &'static str) -> FuncDef {
    FuncDef {
        name,
        func,
        signature,
        wgsl,
    }
}

/// The one table of functions: names, IR functions, signatures and WGSL
/// spellings. Lowering, codegen, "did you mean" hints and the fuzzer all
/// read it.
pub const FUNCTIONS: &[FuncDef] = {
    use Signature::*;
    &[
        fd("abs", Func::Abs, Componentwise(1), "abs"),
        fd("sign", Func::Sign, Componentwise(1), "sign"),
        fd("floor", Func::Floor, Componentwise(1), "floor"),
        fd("ceil", Func::Ceil, Componentwise(1), "ceil"),
        fd("fract", Func::Fract, Componentwise(1), "fract"),
        fd("round", Func::Round, Componentwise(1), "round"),
        fd("sqrt", Func::Sqrt, Componentwise(1), "sqrt"),
        fd(
            "inverse_sqrt",
            Func::InverseSqrt,
            Componentwise(1),
            "inverseSqrt",
        ),
        fd("exp", Func::Exp, Componentwise(1), "exp"),
        fd("exp2", Func::Exp2, Componentwise(1), "exp2"),
        fd("log", Func::Log, Componentwise(1), "log"),
        fd("log2", Func::Log2, Componentwise(1), "log2"),
        fd("sin", Func::Sin, Componentwise(1), "sin"),
        fd("cos", Func::Cos, Componentwise(1), "cos"),
        fd("tan", Func::Tan, Componentwise(1), "tan"),
        fd("asin", Func::Asin, Componentwise(1), "asin"),
        fd("acos", Func::Acos, Componentwise(1), "acos"),
        fd("atan", Func::Atan, Componentwise(1), "atan"),
        fd("sinh", Func::Sinh, Componentwise(1), "sinh"),
        fd("cosh", Func::Cosh, Componentwise(1), "cosh"),
        fd("tanh", Func::Tanh, Componentwise(1), "tanh"),
        fd("saturate", Func::Saturate, Componentwise(1), "saturate"),
        fd("min", Func::Min, Componentwise(2), "min"),
        fd("max", Func::Max, Componentwise(2), "max"),
        fd("pow", Func::Pow, Componentwise(2), "pow"),
        fd("step", Func::Step, Componentwise(2), "step"),
        fd("atan2", Func::Atan2, Componentwise(2), "atan2"),
        fd("mod", Func::Mod, Componentwise(2), "mod_"),
        fd("clamp", Func::Clamp, Componentwise(3), "clamp"),
        fd("mix", Func::Mix, Componentwise(3), "mix"),
        fd(
            "smoothstep",
            Func::Smoothstep,
            Componentwise(3),
            "smoothstep",
        ),
        fd("normalize", Func::Normalize, VectorUnary, "normalize"),
        fd("length", Func::Length, Reduce1, "length"),
        fd("distance", Func::Distance, Reduce2, "distance"),
        fd("dot", Func::Dot, Reduce2, "dot"),
        fd("cross", Func::Cross, Cross, "cross"),
        fd("reflect", Func::Reflect, VectorBinary, "reflect"),
        fd("noise", Func::Noise, NoiseScalar, "value_noise"),
        fd("curl", Func::Curl, NoiseVector, "curl_noise"),
        fd("poly6", Func::Poly6, Kernel, "sd_poly6"),
        fd("spiky_grad", Func::SpikyGrad, KernelGrad, "sd_spiky_grad"),
        fd("visc_lap", Func::ViscLap, Kernel, "sd_visc_lap"),
        fd(
            "clamp_length",
            Func::ClampLength,
            KernelGrad,
            "sd_clamp_length",
        ),
    ]
};

/// Functions lowering builds itself rather than as a [`Func`]: vector
/// constructors and random numbers.
pub const SPECIAL_FUNCTIONS: &[&str] = &["vec2", "vec3", "vec4", "rand", "uniform", "rand_dir"];

/// The function an author's name stands for, and how it types its arguments.
pub fn function(name: &str) -> Option<(Func, Signature)> {
    FUNCTIONS
        .iter()
        .find(|f| f.name == name)
        .map(|f| (f.func, f.signature))
}

/// Every function name (the table's, then the special ones), for hints.
pub fn function_names() -> impl Iterator<Item = &'static str> + Clone {
    FUNCTIONS
        .iter()
        .map(|f| f.name)
        .chain(SPECIAL_FUNCTIONS.iter().copied())
}

impl Func {
    fn def(self) -> &'static FuncDef {
        FUNCTIONS
            .iter()
            .find(|f| f.func == self)
            .expect("every Func has a row in FUNCTIONS (tested)")
    }

    /// The name authors write.
    pub fn name(self) -> &'static str {
        self.def().name
    }

    /// How the function is spelt in WGSL (see [`FuncDef::wgsl`]).
    pub fn wgsl_name(self) -> &'static str {
        self.def().wgsl
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shape(text: &str) -> String {
        fn go(a: &Ast) -> String {
            match &a.kind {
                AstKind::Num(n) => format!("{n}"),
                AstKind::Name(n) => n.clone(),
                AstKind::Member(b, f, _) => format!("{}.{f}", go(b)),
                AstKind::Call(n, _, args) => {
                    format!("{n}({})", args.iter().map(go).collect::<Vec<_>>().join(","))
                }
                AstKind::Unary(op, x) => format!("({op:?} {})", go(x)),
                AstKind::Binary(op, x, y) => format!("({} {} {})", go(x), op.symbol(), go(y)),
                AstKind::Ternary(c, x, y) => format!("({} ? {} : {})", go(c), go(x), go(y)),
            }
        }
        go(&parse(text).unwrap())
    }

    #[test]
    fn precedence_and_associativity() {
        assert_eq!(shape("1 + 2 * 3"), "(1 + (2 * 3))");
        assert_eq!(shape("1 - 2 - 3"), "((1 - 2) - 3)");
        assert_eq!(shape("-a.x * 2"), "((Neg a.x) * 2)");
        assert_eq!(
            shape("a < 1 && b >= 2 || c"),
            "(((a < 1) && (b >= 2)) || c)"
        );
        assert_eq!(shape("c ? 1 : d ? 2 : 3"), "(c ? 1 : (d ? 2 : 3))");
        assert_eq!(shape("params.wind.xz"), "params.wind.xz");
        assert_eq!(shape("mix(a, b, 0.5e1)"), "mix(a,b,5)");
        assert_eq!(shape(".5 + 1."), "(0.5 + 1)");
    }

    #[test]
    fn every_func_has_one_row() {
        use crate::ir::Func::*;
        let all = [
            Abs,
            Sign,
            Floor,
            Ceil,
            Fract,
            Round,
            Sqrt,
            InverseSqrt,
            Exp,
            Exp2,
            Log,
            Log2,
            Sin,
            Cos,
            Tan,
            Asin,
            Acos,
            Atan,
            Sinh,
            Cosh,
            Tanh,
            Saturate,
            Normalize,
            Min,
            Max,
            Pow,
            Step,
            Atan2,
            Mod,
            Clamp,
            Mix,
            Smoothstep,
            Length,
            Distance,
            Dot,
            Cross,
            Reflect,
            Noise,
            Curl,
            Poly6,
            SpikyGrad,
            ViscLap,
            ClampLength,
        ];
        assert_eq!(all.len(), FUNCTIONS.len());
        for f in all {
            assert_eq!(FUNCTIONS.iter().filter(|d| d.func == f).count(), 1, "{f:?}");
            assert_eq!(function(f.name()), Some((f, f.def().signature)));
        }
        assert_eq!(Func::InverseSqrt.wgsl_name(), "inverseSqrt");
        assert_eq!(Func::Curl.wgsl_name(), "curl_noise");
        let names: Vec<&str> = function_names().collect();
        for (i, n) in names.iter().enumerate() {
            assert!(!names[..i].contains(n), "{n} twice");
        }
    }

    #[test]
    fn errors_carry_ranges() {
        let e = parse("1 + * 2").unwrap_err();
        assert_eq!(e.message, "expected a value, found `*`");
        assert_eq!(e.range, 4..5);
        let e = parse("sin(1").unwrap_err();
        assert_eq!(
            e.message,
            "expected `,` or `)`, found the end of the expression"
        );
        let e = parse("2 3").unwrap_err();
        assert_eq!(e.range, 2..3);
        assert!(parse("").is_err());
        assert!(parse("1.0q").is_err());
        assert!(parse("a # b").is_err());
        let deep = "(".repeat(200) + "1" + &")".repeat(200);
        assert!(parse(&deep).is_err());
    }
}
