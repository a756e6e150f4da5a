//! Enum flags by their serde names: `--integrator rk4` and `--model full` parse exactly as
//! `"integrator": "rk4"` and `"model": "full"` do in a scenario file, so the command line
//! has no vocabulary of its own. [`serde_names`] reads a unit-variant enum's names from its
//! `Deserialize` impl (the list serde itself checks against), and [`parser`] turns them into
//! a clap value parser that lists them in `--help` and in its error.

use clap::builder::{PossibleValuesParser, TypedValueParser};
use serde::de::{self, DeserializeOwned, Deserializer, IntoDeserializer, Visitor};

/// The error [`serde_names`]' deserializer stops with; it carries the names it saw.
#[derive(Debug)]
struct Names(Option<&'static [&'static str]>);

impl std::fmt::Display for Names {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("not an enum")
    }
}

impl std::error::Error for Names {}

impl de::Error for Names {
    fn custom<T: std::fmt::Display>(_: T) -> Self {
        Names(None)
    }
}

/// A deserializer that only answers `deserialize_enum`, by recording the variant names.
struct NameProbe;

impl<'de> Deserializer<'de> for NameProbe {
    type Error = Names;

    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Names> {
        Err(Names(None))
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        variants: &'static [&'static str],
        _: V,
    ) -> Result<V::Value, Names> {
        Err(Names(Some(variants)))
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map struct identifier
        ignored_any
    }
}

/// The serde names of `T`'s variants, in declaration order (empty if `T` is not an enum
/// deserialized by name).
pub fn serde_names<T: DeserializeOwned>() -> &'static [&'static str] {
    match T::deserialize(NameProbe) {
        Err(Names(Some(names))) => names,
        _ => &[],
    }
}

/// `T` from its serde name.
fn from_name<T: DeserializeOwned>(name: &str) -> Result<T, de::value::Error> {
    T::deserialize(name.into_deserializer())
}

/// A clap value parser for `T` by its serde names (listed in `--help` and in the error of a
/// name that is not one of them).
pub fn parser<T: DeserializeOwned + Clone + Send + Sync + 'static>() -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(serde_names::<T>()).try_map(|name| from_name::<T>(&name))
}

#[cfg(test)]
mod tests {
    use super::*;
    use lwa4_ctrl::BiasModel;
    use lwa4_sim::IntegratorKind;

    #[test]
    fn the_names_are_serdes() {
        assert_eq!(serde_names::<IntegratorKind>(), ["rk3", "rk4", "bs23"]);
        assert_eq!(serde_names::<BiasModel>(), ["gravity", "full"]);
        assert!(serde_names::<f64>().is_empty());
        assert_eq!(from_name::<IntegratorKind>("bs23").unwrap(), IntegratorKind::Bs23);
        assert!(from_name::<IntegratorKind>("euler").unwrap_err().to_string().contains("rk3"));
    }
}
