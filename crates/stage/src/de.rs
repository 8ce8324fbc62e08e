//! A deserializer over a parsed TOML tree that hands every table's `type` key first.
//!
//! typetag reads a plugin table (`{ type = "pid", kd_s_per_m = … }`) without buffering it
//! only when `type` is the first key it sees; otherwise it copies the table into a buffer
//! and errors inside it lose their key path (`axis[0].controller` instead of
//! `axis[0].controller.kd_s_per_m`). `toml::Table` iterates its keys sorted, so this
//! deserializer reorders: `type` first, the rest in the table's order. Values reach the
//! visitors exactly as `toml::Value`'s own deserializer hands them (integers as i64,
//! floats as f64), so the configuration it produces is the same.

use serde::de::value::{Error, MapAccessDeserializer, MapDeserializer, SeqDeserializer};
use serde::de::{self, IntoDeserializer, Visitor};
use serde::forward_to_deserialize_any;

/// A borrowed TOML value as a serde deserializer (tables with `type` first).
#[derive(Clone, Copy)]
pub(crate) struct ValueDe<'a>(pub &'a toml::Value);

fn type_first(t: &toml::Table) -> impl Iterator<Item = (&str, ValueDe<'_>)> {
    let tag = t.get_key_value("type");
    tag.into_iter()
        .chain(t.iter().filter(|(k, _)| k.as_str() != "type"))
        .map(|(k, v)| (k.as_str(), ValueDe(v)))
}

impl<'de, 'a> de::Deserializer<'de> for ValueDe<'a> {
    type Error = Error;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        match self.0 {
            toml::Value::String(s) => visitor.visit_str(s),
            toml::Value::Integer(i) => visitor.visit_i64(*i),
            toml::Value::Float(f) => visitor.visit_f64(*f),
            toml::Value::Boolean(b) => visitor.visit_bool(*b),
            toml::Value::Datetime(d) => visitor.visit_string(d.to_string()),
            toml::Value::Array(a) => {
                let mut seq = SeqDeserializer::new(a.iter().map(ValueDe));
                let value = visitor.visit_seq(&mut seq)?;
                seq.end()?;
                Ok(value)
            }
            toml::Value::Table(t) => {
                let mut map = MapDeserializer::new(type_first(t));
                let value = visitor.visit_map(&mut map)?;
                map.end()?;
                Ok(value)
            }
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        visitor.visit_some(self)
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, Error> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Error> {
        match self.0 {
            toml::Value::String(s) => visitor.visit_enum(s.as_str().into_deserializer()),
            toml::Value::Table(t) if t.len() == 1 => visitor.visit_enum(
                MapAccessDeserializer::new(MapDeserializer::new(type_first(t))),
            ),
            _ => self.deserialize_any(visitor),
        }
    }

    forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf unit unit_struct seq tuple tuple_struct map struct identifier
        ignored_any
    }
}

impl<'de, 'a> IntoDeserializer<'de, Error> for ValueDe<'a> {
    type Deserializer = Self;

    fn into_deserializer(self) -> Self {
        self
    }
}

/// serde's "invalid type: string \"1000\", expected f64" as a reader would say it:
/// "expected a number, found the string \"1000\"". Other messages pass unchanged.
pub(crate) fn plain_message(message: &str) -> String {
    let message = message.trim().replace('\n', " ");
    for prefix in ["invalid type: ", "invalid value: "] {
        if let Some(rest) = message.strip_prefix(prefix)
            && let Some((found, expected)) = rest.rsplit_once(", expected ")
        {
            return format!(
                "expected {}, found {}",
                expected_plain(expected),
                found_plain(found)
            );
        }
    }
    message
}

fn expected_plain(expected: &str) -> String {
    match expected {
        "f64" | "f32" => "a number".into(),
        "u8" | "u16" | "u32" | "u64" | "usize" => {
            let max = match expected {
                "u8" => u8::MAX as u64,
                "u16" => u16::MAX as u64,
                "u32" => u32::MAX as u64,
                _ => u64::MAX,
            };
            format!("a whole number from 0 to {max}")
        }
        "i8" | "i16" | "i32" | "i64" | "isize" => "a whole number".into(),
        "a boolean" | "bool" => "true or false".into(),
        "a string" | "a borrowed string" => "a string".into(),
        e if e.starts_with("struct ") || e.starts_with("dyn ") => {
            format!("a table ({e})")
        }
        e if e.starts_with("a sequence") || e.starts_with("an array") => {
            format!("an array ({e})")
        }
        e => e.to_string(),
    }
}

fn found_plain(found: &str) -> String {
    let unquote = |s: &str| s.trim_matches('`').to_string();
    if let Some(s) = found.strip_prefix("string ") {
        format!("the string {s}")
    } else if let Some(i) = found.strip_prefix("integer ") {
        format!("the integer {}", unquote(i))
    } else if let Some(f) = found.strip_prefix("floating point ") {
        format!("the number {}", unquote(f))
    } else if let Some(b) = found.strip_prefix("boolean ") {
        unquote(b)
    } else if found == "map" {
        "a table".into()
    } else if found == "sequence" {
        "an array".into()
    } else {
        found.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_read_as_sentences() {
        assert_eq!(
            plain_message("invalid type: string \"1000\", expected f64"),
            "expected a number, found the string \"1000\""
        );
        assert_eq!(
            plain_message("invalid value: integer `4294967296`, expected u32"),
            "expected a whole number from 0 to 4294967295, found the integer 4294967296"
        );
        assert_eq!(
            plain_message("invalid type: floating point `1.5`, expected u32"),
            "expected a whole number from 0 to 4294967295, found the number 1.5"
        );
        assert_eq!(plain_message("missing field `x`"), "missing field `x`");
    }

    #[test]
    fn type_comes_first() {
        let t: toml::Table = toml::from_str("a = 1\ntype = \"x\"\nz = 2\n").unwrap();
        let keys: Vec<&str> = type_first(&t).map(|(k, _)| k).collect();
        assert_eq!(keys, ["type", "a", "z"]);
    }
}
