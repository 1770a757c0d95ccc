//! [`Spanned<T>`]: a value together with where it was written.

use std::fmt;
use std::marker::PhantomData;
use std::ops::Deref;

use serde::de::{self, Deserialize, Deserializer, MapAccess, Visitor};

use crate::diag::Span;

/// The struct name the spanned deserializer recognises. Any other
/// deserializer sees an ordinary struct with three fields and fails.
pub(crate) const SPANNED_NAME: &str = "$__snowdrift_Spanned";
pub(crate) const SPANNED_FIELDS: &[&str] = &["$__start", "$__end", "$__value"];

/// A value from the effect file and the byte span of its text.
#[derive(Clone, Debug, PartialEq)]
///
/// It derefs to the value. It deserializes only through this crate's reader
/// ([`super::de`]), which supplies the span; any other serde deserializer
/// fails on it.
pub struct Spanned<T> {
    /// The value as read.
    pub value: T,
    /// Where its text is in the effect file (a named value's span starts
    /// at its name).
    pub span: Span,
}

impl<T> Spanned<T> {
    /// A value with the span it is to be reported at.
    pub fn new(value: T, span: Span) -> Self {
        Spanned { value, span }
    }
}

impl<T> Deref for Spanned<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.value
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Spanned<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct SpannedVisitor<T>(PhantomData<T>);

        impl<'de, T: Deserialize<'de>> Visitor<'de> for SpannedVisitor<T> {
            type Value = Spanned<T>;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a value")
            }

            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Spanned<T>, A::Error> {
                let mut start = None;
                let mut end = None;
                let mut value = None;
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "$__start" => start = Some(map.next_value::<u32>()?),
                        "$__end" => end = Some(map.next_value::<u32>()?),
                        "$__value" => value = Some(map.next_value::<T>()?),
                        _ => return Err(de::Error::custom("not a spanned value")),
                    }
                }
                match (start, end, value) {
                    (Some(start), Some(end), Some(value)) => Ok(Spanned {
                        value,
                        span: Span { start, end },
                    }),
                    _ => Err(de::Error::custom(
                        "spanned values need the snowdrift reader",
                    )),
                }
            }
        }

        d.deserialize_struct(SPANNED_NAME, SPANNED_FIELDS, SpannedVisitor(PhantomData))
    }
}
