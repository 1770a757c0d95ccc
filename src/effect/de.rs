//! serde over the spanned RON tree: turns a [`Value`] into the file-format
//! types and puts the span of the offending value on every error.
//!
//! An error raised while a value is being read (a wrong type, an unknown
//! variant, a missing field) gets the span of the innermost value or name it
//! is about. [`Spanned`](super::Spanned) fields receive the span of their
//! value, so later stages can point at names and numbers too.

use std::fmt;

use serde::de::{self, DeserializeSeed, Error as _, IntoDeserializer, Visitor};

use super::spanned::{SPANNED_FIELDS, SPANNED_NAME};
use super::tree::{Body, Field, Kind, Value};
use crate::diag::{Diagnostic, Span, name_help};

/// A deserialization error, with the place it is about once known.
#[derive(Debug, Clone, PartialEq)]
pub struct DeError {
    /// What is wrong, in the author's terms ("unknown node kind `Grav`").
    pub message: String,
    /// A `help:` line for the diagnostic (close names, what exists).
    pub help: Option<String>,
    /// The value or name the error is about; `None` until the error has
    /// travelled up to a value that sets it (the innermost wins).
    pub span: Option<Span>,
    /// An unknown variant whose enum is not named yet: serde's derived
    /// code reports it without the type; [`ValueDe::deserialize_enum`]
    /// knows the type and words the message.
    unknown_variant: Option<(String, &'static [&'static str])>,
}

impl DeError {
    fn variant_of(what: &str, variant: &str, expected: &'static [&'static str]) -> DeError {
        DeError {
            message: format!("unknown {what} `{variant}`"),
            help: Some(with_all(
                name_help(&format!("{what}s"), variant, expected.iter().copied()),
                expected,
            )),
            span: None,
            unknown_variant: None,
        }
    }

    /// Words an unknown variant of the enum `type_name`, if this is one.
    fn in_enum(self, type_name: &str) -> DeError {
        match &self.unknown_variant {
            Some((variant, expected)) => DeError {
                span: self.span,
                ..DeError::variant_of(&variant_noun(type_name), variant, expected)
            },
            None => self,
        }
    }

    fn at(mut self, span: Span) -> DeError {
        self.span.get_or_insert(span);
        self
    }

    /// serde calls a name or `Name(..)` where another type was expected
    /// "enum"; say what was written instead.
    fn found_enum(mut self, v: &Value) -> DeError {
        if let Some(head) = self.message.strip_suffix(", found enum") {
            self.message = format!("{head}, found {}", v.describe());
        }
        self
    }

    /// The error as a [`Diagnostic`], with its help line; at the start of
    /// the file when no span was ever set.
    pub fn into_diagnostic(self) -> Diagnostic {
        let mut d = Diagnostic::error(self.span.unwrap_or_default(), self.message);
        if let Some(h) = self.help {
            d = d.with_help(h);
        }
        d
    }
}

impl fmt::Display for DeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for DeError {}

fn one_of(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl de::Error for DeError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        DeError {
            message: msg.to_string(),
            help: None,
            span: None,
            unknown_variant: None,
        }
    }

    fn invalid_type(unexp: de::Unexpected, exp: &dyn de::Expected) -> Self {
        // serde names Rust types (`i64`, `floating point`); an author
        // thinks of integers and numbers.
        let exp = match exp.to_string().as_str() {
            "i8" | "i16" | "i32" | "i64" | "u8" | "u16" | "u32" | "u64" => "an integer".to_string(),
            "f32" | "f64" => "a number".to_string(),
            other => other.to_string(),
        };
        let unexp = match unexp {
            de::Unexpected::Float(f) => format!("number `{f:?}`"),
            other => other.to_string(),
        };
        Self::custom(format_args!("expected {exp}, found {unexp}"))
    }

    fn invalid_length(len: usize, exp: &dyn de::Expected) -> Self {
        let s = if len == 1 { "" } else { "s" };
        Self::custom(format_args!("expected {exp}, found {len} value{s}"))
    }

    fn unknown_variant(variant: &str, expected: &'static [&'static str]) -> Self {
        // Inputs are read by a visitor of our own, without a type name.
        if expected == super::INPUT_VARIANTS {
            return DeError::variant_of("input form", variant, expected);
        }
        let mut e = DeError::variant_of("variant", variant, expected);
        e.unknown_variant = Some((variant.to_string(), expected));
        e
    }

    fn unknown_field(field: &str, expected: &'static [&'static str]) -> Self {
        unknown_field(field, expected)
    }

    fn missing_field(field: &'static str) -> Self {
        Self::custom(format_args!("missing field `{field}`"))
    }

    fn duplicate_field(field: &'static str) -> Self {
        Self::custom(format_args!("field `{field}` is given twice"))
    }
}

/// What the variants of a format enum are called, by the enum's type name.
fn variant_noun(type_name: &str) -> String {
    match type_name {
        "Node" => "node kind".into(),
        "Shape" => "spawn shape".into(),
        "Collider" => "collider shape".into(),
        "Volume" => "volume shape".into(),
        "KillRule" => "kill rule".into(),
        "Allocator" => "allocator".into(),
        "PassLayout" => "pass layout".into(),
        "Integrator" => "integrator".into(),
        "Contact" => "contact response".into(),
        "AttrType" => "attribute type".into(),
        "ParamValue" => "parameter type".into(),
        "Falloff" => "falloff".into(),
        "NoiseKind" => "noise kind".into(),
        "Sort" => "sort".into(),
        "Render" => "renderer".into(),
        "Blend" => "blend mode".into(),
        "MapDecl" => "depth map kind".into(),
        "MapLayers" => "map layers".into(),
        "MapFormat" => "map format".into(),
        "NormalDecode" => "normal decoding".into(),
        // A type added later: its name in words ("NoiseKind" -> "noise
        // kind"), without the article `type_words` adds (the fuzzer found
        // "unknown a map layers `X`" before the three above were named).
        other => words(other),
    }
}

fn with_all(help: String, all: &[&str]) -> String {
    if help.starts_with("did you mean") {
        format!("{help} (one of {})", one_of(all))
    } else {
        help
    }
}

/// "unknown field `field`", with the closest of `expected` and the whole
/// list as help (no span yet).
pub fn unknown_field(field: &str, expected: &[&str]) -> DeError {
    DeError {
        message: format!("unknown field `{field}`"),
        help: Some(if expected.is_empty() {
            "this takes no fields".into()
        } else {
            with_all(
                name_help("fields", field, expected.iter().copied()),
                expected,
            )
        }),
        span: None,
        unknown_variant: None,
    }
}

/// The field names of struct `T`, as its derived `Deserialize` asks for
/// them: the one list of a struct's fields, so code that sorts a tree's
/// fields between two structs writes neither list again.
pub fn struct_fields<T: de::DeserializeOwned>() -> &'static [&'static str] {
    struct Probe<'a>(&'a mut &'static [&'static str]);
    impl<'de> de::Deserializer<'de> for Probe<'_> {
        type Error = DeError;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> R<V::Value> {
            Err(DeError::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _name: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> R<V::Value> {
            *self.0 = fields;
            Err(DeError::custom("probed"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
            bytes byte_buf option unit unit_struct newtype_struct seq tuple
            tuple_struct map enum identifier ignored_any
        }
    }
    let mut fields: &'static [&'static str] = &[];
    let _ = T::deserialize(Probe(&mut fields));
    fields
}

/// Deserializes any file-format type from a parsed tree.
pub fn from_value<T: de::DeserializeOwned>(value: &Value) -> Result<T, DeError> {
    T::deserialize(ValueDe(value))
}

/// A serde [`Deserializer`](de::Deserializer) over one tree [`Value`]:
/// what [`from_value`] uses, and what spanned and nested values are read
/// through.
#[derive(Clone, Copy)]
pub struct ValueDe<'a>(pub &'a Value);

type R<T> = Result<T, DeError>;

fn invalid(value: &Value, exp: &str) -> DeError {
    DeError::custom(format!("expected {exp}, found {}", value.describe())).at(value.head())
}

impl<'de> de::Deserializer<'de> for ValueDe<'_> {
    type Error = DeError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> R<V::Value> {
        let v = self.0;
        let r = match &v.kind {
            Kind::Bool(b) => visitor.visit_bool(*b),
            Kind::Int(i) => {
                if let Ok(i) = i64::try_from(*i) {
                    visitor.visit_i64(i)
                } else if let Ok(u) = u64::try_from(*i) {
                    visitor.visit_u64(u)
                } else {
                    return Err(DeError::custom(format!("integer `{i}` is too large")).at(v.span));
                }
            }
            Kind::Float(f) => visitor.visit_f64(*f),
            Kind::Str(s) => visitor.visit_str(s),
            Kind::Char(c) => visitor.visit_char(*c),
            Kind::Unit => visitor.visit_unit(),
            Kind::Ident(i) if i == "None" => visitor.visit_none(),
            Kind::Ident(_) => visitor
                .visit_enum(EnumDe { value: v })
                .map_err(|e| e.found_enum(v)),
            Kind::List(items) | Kind::Tuple(items) => visitor.visit_seq(SeqDe::new(items)),
            Kind::Struct(fields) => visitor.visit_map(FieldsDe::new(fields)),
            Kind::Map(entries) => visitor.visit_map(MapDe::new(entries)),
            Kind::Named {
                name,
                body: Body::Tuple(items),
                ..
            } if name == "Some" && items.len() == 1 => visitor.visit_some(ValueDe(&items[0])),
            Kind::Named { .. } => visitor
                .visit_enum(EnumDe { value: v })
                .map_err(|e| e.found_enum(v)),
        };
        r.map_err(|e| e.at(v.head()))
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> R<V::Value> {
        let v = self.0;
        let r = match &v.kind {
            Kind::Ident(i) if i == "None" => visitor.visit_none(),
            Kind::Named {
                name,
                body: Body::Tuple(items),
                ..
            } if name == "Some" && items.len() == 1 => visitor.visit_some(ValueDe(&items[0])),
            _ => visitor.visit_some(self),
        };
        r.map_err(|e| e.at(v.head()))
    }

    fn deserialize_unit<V: Visitor<'de>>(self, visitor: V) -> R<V::Value> {
        match &self.0.kind {
            Kind::Unit => visitor.visit_unit(),
            _ => Err(invalid(self.0, "`()`")),
        }
    }

    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        visitor: V,
    ) -> R<V::Value> {
        match &self.0.kind {
            Kind::Unit => visitor.visit_unit(),
            Kind::Ident(i) if i == name => visitor.visit_unit(),
            _ => Err(invalid(self.0, &format!("`{name}`"))),
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        visitor: V,
    ) -> R<V::Value> {
        let v = self.0;
        let r = match &v.kind {
            Kind::Named {
                name: n,
                body: Body::Tuple(items),
                ..
            } if n == name && items.len() == 1 => visitor.visit_newtype_struct(ValueDe(&items[0])),
            _ => visitor.visit_newtype_struct(self),
        };
        r.map_err(|e| e.at(v.head()))
    }

    fn deserialize_seq<V: Visitor<'de>>(self, visitor: V) -> R<V::Value> {
        let v = self.0;
        let r = match &v.kind {
            Kind::List(items) | Kind::Tuple(items) => visitor.visit_seq(SeqDe::new(items)),
            Kind::Unit => visitor.visit_seq(SeqDe::new(&[])),
            _ => return Err(invalid(v, "a list `[..]`")),
        };
        r.map_err(|e| e.at(v.head()))
    }

    fn deserialize_tuple<V: Visitor<'de>>(self, len: usize, visitor: V) -> R<V::Value> {
        let v = self.0;
        let r = match &v.kind {
            Kind::List(items) | Kind::Tuple(items) => visitor.visit_seq(SeqDe::new(items)),
            _ => return Err(invalid(v, &format!("a tuple of {len} values `(..)`"))),
        };
        r.map_err(|e| e.at(v.head()))
    }

    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        len: usize,
        visitor: V,
    ) -> R<V::Value> {
        let v = self.0;
        let r = match &v.kind {
            Kind::Named {
                name: n,
                name_span,
                body: Body::Tuple(items),
            } => {
                if n != name {
                    return Err(wrong_name(name, n, *name_span));
                }
                visitor.visit_seq(SeqDe::new(items))
            }
            Kind::Tuple(items) => visitor.visit_seq(SeqDe::new(items)),
            _ => return Err(invalid(v, &format!("`{name}(..)` with {len} values"))),
        };
        r.map_err(|e| e.at(v.head()))
    }

    fn deserialize_map<V: Visitor<'de>>(self, visitor: V) -> R<V::Value> {
        let v = self.0;
        let r = match &v.kind {
            Kind::Map(entries) => visitor.visit_map(MapDe::new(entries)),
            _ => return Err(invalid(v, "a map `{..}`")),
        };
        r.map_err(|e| e.at(v.head()))
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> R<V::Value> {
        let v = self.0;
        if name == SPANNED_NAME {
            return visitor.visit_map(SpannedDe { value: v, state: 0 });
        }
        let r = match &v.kind {
            Kind::Named {
                name: n,
                name_span,
                body,
            } => {
                if n != name {
                    return Err(wrong_name(name, n, *name_span));
                }
                match body {
                    Body::Struct(fs) => visitor.visit_map(FieldsDe::new(fs)),
                    Body::Tuple(items) if items.is_empty() => visitor.visit_map(FieldsDe::new(&[])),
                    Body::Tuple(_) => {
                        return Err(DeError::custom(format!(
                            "`{name}` takes named fields: {}",
                            field_list(fields)
                        ))
                        .at(*name_span));
                    }
                }
            }
            Kind::Struct(fs) => visitor.visit_map(FieldsDe::new(fs)),
            Kind::Unit if fields.is_empty() => visitor.visit_map(FieldsDe::new(&[])),
            _ => {
                return Err(invalid(v, &format!("`{name}(..)`")));
            }
        };
        r.map_err(|e| e.at(v.head()))
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> R<V::Value> {
        let v = self.0;
        match &v.kind {
            Kind::Ident(_) | Kind::Named { .. } => visitor
                .visit_enum(EnumDe { value: v })
                .map_err(|e| e.in_enum(name).at(v.head())),
            _ => Err(DeError {
                message: format!("expected {}, found {}", type_words(name), v.describe()),
                help: Some(format!("write one of {}", one_of(variants))),
                span: Some(v.head()),
                unknown_variant: None,
            }),
        }
    }

    fn deserialize_str<V: Visitor<'de>>(self, visitor: V) -> R<V::Value> {
        let v = self.0;
        match &v.kind {
            Kind::Str(s) => visitor.visit_str(s).map_err(|e: DeError| e.at(v.span)),
            Kind::Ident(name) => Err(DeError {
                message: format!("expected a string, found `{name}`"),
                help: Some(format!("names are written in quotes: `\"{name}\"`")),
                span: Some(v.span),
                unknown_variant: None,
            }),
            _ => Err(invalid(v, "a string")),
        }
    }

    fn deserialize_string<V: Visitor<'de>>(self, visitor: V) -> R<V::Value> {
        self.deserialize_str(visitor)
    }

    fn deserialize_identifier<V: Visitor<'de>>(self, visitor: V) -> R<V::Value> {
        let v = self.0;
        match &v.kind {
            Kind::Str(s) | Kind::Ident(s) => {
                visitor.visit_str(s).map_err(|e: DeError| e.at(v.span))
            }
            _ => Err(invalid(v, "a name")),
        }
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, visitor: V) -> R<V::Value> {
        visitor.visit_unit()
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char
        bytes byte_buf
    }
}

/// `KillRule` -> "kill rule".
fn words(name: &str) -> String {
    let mut words = String::new();
    for c in name.chars() {
        if c.is_ascii_uppercase() && !words.is_empty() {
            words.push(' ');
        }
        words.push(c.to_ascii_lowercase());
    }
    words
}

/// `KillRule` -> "a kill rule": a type name as an author would say it.
fn type_words(name: &str) -> String {
    let words = words(name);
    let article = if words.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {words}")
}

fn wrong_name(expected: &str, found: &str, span: Span) -> DeError {
    DeError {
        message: format!("expected `{expected}`, found `{found}`"),
        help: None,
        span: Some(span),
        unknown_variant: None,
    }
}

fn field_list(fields: &[&str]) -> String {
    fields
        .iter()
        .map(|f| format!("`{f}: ..`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A name (struct field or variant) with its span.
struct NameDe<'a> {
    name: &'a str,
    span: Span,
}

impl<'de> de::Deserializer<'de> for NameDe<'_> {
    type Error = DeError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> R<V::Value> {
        visitor
            .visit_str(self.name)
            .map_err(|e: DeError| e.at(self.span))
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> R<V::Value> {
        if name == SPANNED_NAME {
            // A spanned struct field name: serve it like a string value.
            let value = Value {
                kind: Kind::Str(self.name.to_string()),
                span: self.span,
            };
            return visitor.visit_map(SpannedDe {
                value: &value,
                state: 0,
            });
        }
        self.deserialize_any(visitor)
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf option unit unit_struct newtype_struct seq tuple
        tuple_struct map enum identifier ignored_any
    }
}

struct SeqDe<'a> {
    items: std::slice::Iter<'a, Value>,
}

impl<'a> SeqDe<'a> {
    fn new(items: &'a [Value]) -> Self {
        SeqDe {
            items: items.iter(),
        }
    }
}

impl<'de> de::SeqAccess<'de> for SeqDe<'_> {
    type Error = DeError;

    fn next_element_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> R<Option<T::Value>> {
        match self.items.next() {
            Some(v) => seed.deserialize(ValueDe(v)).map(Some),
            None => Ok(None),
        }
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.items.len())
    }
}

struct FieldsDe<'a> {
    fields: std::slice::Iter<'a, Field>,
    current: Option<&'a Field>,
}

impl<'a> FieldsDe<'a> {
    fn new(fields: &'a [Field]) -> Self {
        FieldsDe {
            fields: fields.iter(),
            current: None,
        }
    }
}

impl<'de> de::MapAccess<'de> for FieldsDe<'_> {
    type Error = DeError;

    fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, seed: K) -> R<Option<K::Value>> {
        match self.fields.next() {
            Some(f) => {
                self.current = Some(f);
                seed.deserialize(NameDe {
                    name: &f.name,
                    span: f.name_span,
                })
                .map(Some)
            }
            None => Ok(None),
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> R<V::Value> {
        let f = self
            .current
            .take()
            .expect("serde asks for a value after its key");
        seed.deserialize(ValueDe(&f.value))
    }
}

struct MapDe<'a> {
    entries: std::slice::Iter<'a, (Value, Value)>,
    current: Option<&'a Value>,
}

impl<'a> MapDe<'a> {
    fn new(entries: &'a [(Value, Value)]) -> Self {
        MapDe {
            entries: entries.iter(),
            current: None,
        }
    }
}

impl<'de> de::MapAccess<'de> for MapDe<'_> {
    type Error = DeError;

    fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, seed: K) -> R<Option<K::Value>> {
        match self.entries.next() {
            Some((k, v)) => {
                self.current = Some(v);
                seed.deserialize(ValueDe(k)).map(Some)
            }
            None => Ok(None),
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> R<V::Value> {
        let v = self
            .current
            .take()
            .expect("serde asks for a value after its key");
        seed.deserialize(ValueDe(v))
    }
}

struct EnumDe<'a> {
    value: &'a Value,
}

impl<'de, 'a> de::EnumAccess<'de> for EnumDe<'a> {
    type Error = DeError;
    type Variant = VariantDe<'a>;

    fn variant_seed<V: DeserializeSeed<'de>>(self, seed: V) -> R<(V::Value, VariantDe<'a>)> {
        let (name, span, body) = match &self.value.kind {
            Kind::Ident(n) => (n.as_str(), self.value.span, None),
            Kind::Named {
                name,
                name_span,
                body,
            } => (name.as_str(), *name_span, Some(body)),
            _ => unreachable!("EnumDe is built for identifiers and named values only"),
        };
        let variant = seed.deserialize(NameDe { name, span })?;
        Ok((
            variant,
            VariantDe {
                value: self.value,
                name,
                span,
                body,
            },
        ))
    }
}

struct VariantDe<'a> {
    value: &'a Value,
    name: &'a str,
    span: Span,
    body: Option<&'a Body>,
}

impl<'de> de::VariantAccess<'de> for VariantDe<'_> {
    type Error = DeError;

    fn unit_variant(self) -> R<()> {
        match self.body {
            None => Ok(()),
            Some(Body::Tuple(items)) if items.is_empty() => Ok(()),
            Some(_) => Err(DeError::custom(format!(
                "`{}` takes no arguments: write `{}`",
                self.name, self.name
            ))
            .at(self.span)),
        }
    }

    fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, seed: T) -> R<T::Value> {
        match self.body {
            None => Err(DeError::custom(format!(
                "`{}` needs a value: write `{}(..)`",
                self.name, self.name
            ))
            .at(self.span)),
            Some(Body::Tuple(items)) if items.len() == 1 => seed.deserialize(ValueDe(&items[0])),
            // `Gravity(0, -9.8, 0)` and `Collide(shape: ..)`: the parentheses
            // of the variant double as those of its single value.
            Some(Body::Tuple(items)) => {
                let inner = Value {
                    kind: Kind::Tuple(items.clone()),
                    span: self.value.span,
                };
                seed.deserialize(ValueDe(&inner))
            }
            Some(Body::Struct(fields)) => {
                let inner = Value {
                    kind: Kind::Struct(fields.clone()),
                    span: self.value.span,
                };
                seed.deserialize(ValueDe(&inner))
                    .map_err(|e| e.at(self.span))
            }
        }
    }

    fn tuple_variant<V: Visitor<'de>>(self, _len: usize, visitor: V) -> R<V::Value> {
        match self.body {
            Some(Body::Tuple(items)) => visitor.visit_seq(SeqDe::new(items)),
            _ => Err(
                DeError::custom(format!("`{}` takes values: `{}(..)`", self.name, self.name))
                    .at(self.span),
            ),
        }
    }

    fn struct_variant<V: Visitor<'de>>(
        self,
        fields: &'static [&'static str],
        visitor: V,
    ) -> R<V::Value> {
        match self.body {
            Some(Body::Struct(fs)) => visitor.visit_map(FieldsDe::new(fs)),
            Some(Body::Tuple(items)) if items.is_empty() => visitor.visit_map(FieldsDe::new(&[])),
            None if fields.is_empty() => visitor.visit_map(FieldsDe::new(&[])),
            _ => Err(DeError::custom(format!(
                "`{}` takes named fields: {}",
                self.name,
                field_list(fields)
            ))
            .at(self.span)),
        }
    }
}

/// Serves `$__start`, `$__end` and `$__value` to [`super::spanned::Spanned`].
struct SpannedDe<'a> {
    value: &'a Value,
    state: u8,
}

impl<'de> de::MapAccess<'de> for SpannedDe<'_> {
    type Error = DeError;

    fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, seed: K) -> R<Option<K::Value>> {
        let Some(key) = SPANNED_FIELDS.get(self.state as usize) else {
            return Ok(None);
        };
        seed.deserialize(IntoDeserializer::<DeError>::into_deserializer(*key))
            .map(Some)
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> R<V::Value> {
        let state = self.state;
        self.state += 1;
        match state {
            0 => seed.deserialize(IntoDeserializer::<DeError>::into_deserializer(
                self.value.span.start,
            )),
            1 => seed.deserialize(IntoDeserializer::<DeError>::into_deserializer(
                self.value.span.end,
            )),
            _ => seed.deserialize(ValueDe(self.value)),
        }
    }
}
