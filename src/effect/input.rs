//! The forms a node's input may take (a number, a vector, an attribute, a
//! parameter, an expression, a range, a gradient), re-exported from
//! [`crate::effect`].

use super::*;

/// A value a node reads: a literal, a reference, an expression, a random
/// range or a gradient over the particle's life.
pub type Input = Spanned<InputKind>;

/// The forms an [`Input`] may take (`Const(x)` reads as `x`).
#[derive(Debug, Clone, PartialEq)]
pub enum InputKind {
    /// `0.8`: a constant f32.
    Number(f64),
    /// `(0, -9.8, 0)`: a constant vector (2 to 4 components, checked later).
    Vector(Vec<f64>),
    /// `Param("wind")`: a parameter, by name.
    Param(Name),
    /// `Node("gust")`: a `Value` node.
    Node(Name),
    /// `Attr("size")`: an attribute of the particle, by name.
    Attr(Name),
    /// `Expr("sin(time) * 2.0")`, or a bare string.
    Expr(Name),
    /// `Uniform(a, b)`: a fresh random value in [a, b) each time.
    Uniform(Box<Input>, Box<Input>),
    /// `Gradient([(0.0, a), (1.0, b)])`: piecewise linear over age / lifetime;
    /// keys in increasing order (1 to 256 of them), values of one type.
    Gradient(Vec<(Num, Input)>),
}

pub(super) const INPUT_VARIANTS: &[&str] = &[
    "Const", "Param", "Node", "Attr", "Expr", "Uniform", "Gradient",
];

/// Visits every input form except a bare string.
struct InputVisitor;

fn input_visitor() -> InputVisitor {
    InputVisitor
}

const INPUT_EXPECTING: &str = "a number, a vector `(x, y, z)`, an expression string, or one of \
     `Param(..)`, `Node(..)`, `Attr(..)`, `Expr(..)`, `Uniform(a, b)`, `Gradient([..])`";

impl<'de> Visitor<'de> for InputVisitor {
    type Value = InputKind;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(INPUT_EXPECTING)
    }

    fn visit_f64<E: sd::Error>(self, v: f64) -> Result<InputKind, E> {
        Ok(InputKind::Number(v))
    }

    fn visit_i64<E: sd::Error>(self, v: i64) -> Result<InputKind, E> {
        Ok(InputKind::Number(v as f64))
    }

    fn visit_u64<E: sd::Error>(self, v: u64) -> Result<InputKind, E> {
        Ok(InputKind::Number(v as f64))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<InputKind, A::Error> {
        let mut out = Vec::new();
        while let Some(x) = seq.next_element::<f64>()? {
            out.push(x);
        }
        Ok(InputKind::Vector(out))
    }

    fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<InputKind, A::Error> {
        let (name, variant): (String, _) = data.variant()?;
        Ok(match name.as_str() {
            "Const" => variant.newtype_variant::<Input>()?.value,
            "Param" => InputKind::Param(variant.newtype_variant()?),
            "Node" => InputKind::Node(variant.newtype_variant()?),
            "Attr" => InputKind::Attr(variant.newtype_variant()?),
            "Expr" => InputKind::Expr(variant.newtype_variant()?),
            "Uniform" => {
                let (a, b): (Input, Input) = variant.tuple_variant(2, PairVisitor(PhantomData))?;
                InputKind::Uniform(Box::new(a), Box::new(b))
            }
            "Gradient" => InputKind::Gradient(variant.newtype_variant()?),
            other => return Err(sd::Error::unknown_variant(other, INPUT_VARIANTS)),
        })
    }
}

impl<'de> Deserialize<'de> for InputKind {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // A bare string is an expression; it needs the span of the string,
        // so it goes through `Spanned` before becoming an `Expr`.
        let spanned = Spanned::<StringOrInput>::deserialize(d)?;
        Ok(match spanned.value {
            StringOrInput::Str(s) => InputKind::Expr(Spanned::new(s, spanned.span)),
            StringOrInput::Input(i) => i,
        })
    }
}

/// A bare string (an expression) or any other input form.
enum StringOrInput {
    Str(String),
    Input(InputKind),
}

impl<'de> Deserialize<'de> for StringOrInput {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = StringOrInput;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(INPUT_EXPECTING)
            }
            fn visit_str<E: sd::Error>(self, v: &str) -> Result<StringOrInput, E> {
                Ok(StringOrInput::Str(v.to_string()))
            }
            fn visit_f64<E: sd::Error>(self, v: f64) -> Result<StringOrInput, E> {
                Ok(StringOrInput::Input(InputKind::Number(v)))
            }
            fn visit_i64<E: sd::Error>(self, v: i64) -> Result<StringOrInput, E> {
                Ok(StringOrInput::Input(InputKind::Number(v as f64)))
            }
            fn visit_u64<E: sd::Error>(self, v: u64) -> Result<StringOrInput, E> {
                Ok(StringOrInput::Input(InputKind::Number(v as f64)))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<StringOrInput, A::Error> {
                input_visitor().visit_seq(seq).map(StringOrInput::Input)
            }
            fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<StringOrInput, A::Error> {
                input_visitor().visit_enum(data).map(StringOrInput::Input)
            }
        }
        d.deserialize_any(V)
    }
}

struct PairVisitor<T>(PhantomData<T>);

impl<'de, T: Deserialize<'de>> Visitor<'de> for PairVisitor<T> {
    type Value = (T, T);
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("two values `(low, high)`")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(T, T), A::Error> {
        let a = seq
            .next_element()?
            .ok_or_else(|| sd::Error::invalid_length(0, &self))?;
        let b = seq
            .next_element()?
            .ok_or_else(|| sd::Error::invalid_length(1, &self))?;
        if seq.next_element::<sd::IgnoredAny>()?.is_some() {
            return Err(sd::Error::invalid_length(3, &self));
        }
        Ok((a, b))
    }
}

/// An ordered list of `key: value` pairs: keeps the author's order (so
/// generated code is stable) and keeps duplicates for the IR to report.
#[derive(Debug, Clone)]
pub struct Entries<K, V>(pub Vec<(K, V)>);

impl<K, V> Default for Entries<K, V> {
    fn default() -> Self {
        Entries(Vec::new())
    }
}

impl<K, V> Entries<K, V> {
    /// The pairs in the order written, duplicates included.
    pub fn iter(&self) -> impl Iterator<Item = &(K, V)> {
        self.0.iter()
    }
}

impl<'de, K: Deserialize<'de>, V: Deserialize<'de>> Deserialize<'de> for Entries<K, V> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct EntriesVisitor<K, V>(PhantomData<(K, V)>);
        impl<'de, K: Deserialize<'de>, V: Deserialize<'de>> Visitor<'de> for EntriesVisitor<K, V> {
            type Value = Entries<K, V>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a map `{\"name\": ..}`")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some(k) = map.next_key()? {
                    out.push((k, map.next_value()?));
                }
                Ok(Entries(out))
            }
        }
        d.deserialize_map(EntriesVisitor(PhantomData))
    }
}
