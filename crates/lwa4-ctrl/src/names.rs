//! One vocabulary: the names of enum values are their serde names.
//!
//! Every enum a user names in text — an integrator (`"rk3"`), the `N_c` model
//! (`"gravity"`), a forward-dynamics algorithm (`"aba"`), a pseudo-inverse policy
//! (`"damped"`), an escape law (`"soi"`), an objective (`"singularity"`) — has exactly one
//! set of names: the ones its `#[derive(Serialize, Deserialize)]` gives it
//! (`rename_all = "snake_case"`, or the `"type"` tag of a tagged enum). Scenario files
//! (JSON, TOML), the command line and the Python module all read and write those names
//! through the three functions here, so nobody writes a `match` from strings to variants
//! or back, and a variant added to the enum is at once accepted everywhere.
//!
//! | function | does | for |
//! |---|---|---|
//! | [`parse`] | `"rk4"` → `IntegratorKind::Rk4`, or an error listing the valid names | unit enums |
//! | [`name`] | `IntegratorKind::Rk4` → `"rk4"`; `PinvPolicy::Damped {..}` → `"damped"` | unit and tagged enums |
//! | [`variants`] | `["rk3", "rk4", "bs23"]` | unit enums (help texts, error messages) |
//!
//! A *unit* enum has only field-less variants (`BiasModel`); its value is its name. A
//! *tagged* enum (`#[serde(tag = "type")]`, e.g. [`crate::PinvPolicy`]) carries fields
//! beside the name; [`name`] gives its tag, and it is read whole from JSON data
//! (`{"type": "damped", "threshold": 0.05}`), not from a name alone.
//!
//! ```
//! use lwa4_ctrl::{BiasModel, CtrlError, PinvPolicy, names};
//! let m: BiasModel = names::parse("model", "full")?;
//! assert_eq!(m, BiasModel::Full);
//! assert_eq!(names::name(&m), "full");
//! assert_eq!(names::name(&PinvPolicy::damped()), "damped");
//! assert_eq!(names::variants::<BiasModel>(), ["gravity", "full"]);
//! let e = names::parse::<BiasModel>("model", "fast").unwrap_err();
//! assert_eq!(e.to_string(), "model: unknown name 'fast'; expected one of 'gravity', 'full'");
//! assert!(matches!(e, CtrlError::UnknownName { .. }));
//! # Ok::<(), CtrlError>(())
//! ```
//!
//! A command-line parser (clap's `value_parser`) uses them the same way:
//! `value_parser(|s: &str| names::parse::<IntegratorKind>("--integrator", s))` with
//! `names::variants::<IntegratorKind>()` for the help text.

use std::fmt;

use serde::Serialize;
use serde::de::value::StrDeserializer;
use serde::de::{self, DeserializeOwned, Visitor};

use crate::error::{CtrlError, Result};

/// Reads the value of a unit enum `T` from its serde name `text` (exact, case-sensitive).
///
/// `what` names the setting in the error, e.g. `"integrator"` or `"--model"`. An unknown
/// name is [`CtrlError::UnknownName`], whose message lists every valid name:
/// `integrator: unknown name 'rk5'; expected one of 'rk3', 'rk4', 'bs23'`.
pub fn parse<T: DeserializeOwned>(what: &str, text: &str) -> Result<T> {
    T::deserialize(StrDeserializer::<de::value::Error>::new(text)).map_err(|_| CtrlError::UnknownName {
        what: what.to_string(),
        got: text.to_string(),
        expected: variants::<T>().to_vec(),
    })
}

/// The serde name of `value`: a unit variant's name (`"gravity"`), or the `"type"` tag of
/// a tagged enum's variant (`"damped"`). Empty for a value that is neither (a struct, a
/// number), which no caller here passes.
pub fn name<T: Serialize>(value: &T) -> String {
    value.serialize(NameSerializer).unwrap_or_default()
}

/// The serde names of the variants of the unit enum `T`, in declaration order (empty for
/// a type that is not a unit enum).
pub fn variants<T: DeserializeOwned>() -> &'static [&'static str] {
    let mut found: &'static [&'static str] = &[];
    let _ = T::deserialize(VariantsProbe { found: &mut found });
    found
}

/// The names `expected` as `'a', 'b', 'c'` (for messages).
pub fn quoted(expected: &[&str]) -> String {
    expected.iter().map(|n| format!("'{n}'")).collect::<Vec<_>>().join(", ")
}

// ------------------------------------------------------------------- name: a serializer

/// A serializer that yields the variant name of a unit variant, or the tag of a tagged
/// (internally tagged) variant, which serde writes as the struct's first field.
struct NameSerializer;

/// The error of [`NameSerializer`] (the value has no name).
#[derive(Debug)]
struct NoName;

impl fmt::Display for NoName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("value has no serde name")
    }
}
impl std::error::Error for NoName {}
impl serde::ser::Error for NoName {
    fn custom<M: fmt::Display>(_: M) -> Self {
        NoName
    }
}

/// Finds the tag field of an internally tagged variant (serialized as a map or struct).
struct TagFinder {
    tag: Option<String>,
    key_is_tag: bool,
}

/// The parts of a `serde::Serializer` impl that [`NameSerializer`] and [`StrOf`] share:
/// the associated types (`types: Map` names the map/struct serializer) and the
/// `serialize_*` methods that refuse their value with `Err(NoName)` (`refuse: ...`, the
/// `common` ones are those both refuse; `<T>` marks a generic value argument).
macro_rules! no_name {
    (types: $map:ty) => {
        type Ok = String;
        type Error = NoName;
        type SerializeSeq = serde::ser::Impossible<String, NoName>;
        type SerializeTuple = serde::ser::Impossible<String, NoName>;
        type SerializeTupleStruct = serde::ser::Impossible<String, NoName>;
        type SerializeTupleVariant = serde::ser::Impossible<String, NoName>;
        type SerializeMap = $map;
        type SerializeStruct = $map;
        type SerializeStructVariant = serde::ser::Impossible<String, NoName>;
    };
    (refuse: common) => {
        no_name!(refuse:
            serialize_bool(bool),
            serialize_i8(i8),
            serialize_i16(i16),
            serialize_i32(i32),
            serialize_i64(i64),
            serialize_u8(u8),
            serialize_u16(u16),
            serialize_u32(u32),
            serialize_u64(u64),
            serialize_f32(f32),
            serialize_f64(f64),
            serialize_char(char),
            serialize_bytes(&[u8]),
            serialize_none(),
            serialize_unit(),
            serialize_unit_struct(&'static str),
            serialize_seq(Option<usize>) -> Self::SerializeSeq,
            serialize_tuple(usize) -> Self::SerializeTuple,
            serialize_tuple_struct(&'static str, usize) -> Self::SerializeTupleStruct,
            serialize_tuple_variant(&'static str, u32, &'static str, usize) -> Self::SerializeTupleVariant,
            serialize_struct_variant(&'static str, u32, &'static str, usize) -> Self::SerializeStructVariant,
        );
    };
    (refuse: $($f:ident $(<$g:ident>)? ($($t:ty),*) $(-> $r:ty)?),* $(,)?) => {
        $(fn $f $(<$g: ?Sized + Serialize>)? (self, $(_: $t),*) -> std::result::Result<no_name!(@ok $($r)?), NoName> {
            Err(NoName)
        })*
    };
    (@ok) => { String };
    (@ok $r:ty) => { $r };
}

impl serde::Serializer for NameSerializer {
    no_name!(types: TagFinder);
    no_name!(refuse: common);
    no_name!(refuse: serialize_str(&str));

    fn serialize_some<T: ?Sized + Serialize>(self, value: &T) -> std::result::Result<String, NoName> {
        value.serialize(self)
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
    ) -> std::result::Result<String, NoName> {
        Ok(variant.to_string())
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        value: &T,
    ) -> std::result::Result<String, NoName> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: &T,
    ) -> std::result::Result<String, NoName> {
        Ok(variant.to_string())
    }
    fn serialize_map(self, _: Option<usize>) -> std::result::Result<Self::SerializeMap, NoName> {
        Ok(TagFinder { tag: None, key_is_tag: false })
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> std::result::Result<Self::SerializeStruct, NoName> {
        Ok(TagFinder { tag: None, key_is_tag: false })
    }
}

/// The key a tagged enum writes its variant name under (every lwa4 tagged enum uses it).
const TAG: &str = "type";

impl serde::ser::SerializeStruct for TagFinder {
    type Ok = String;
    type Error = NoName;
    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> std::result::Result<(), NoName> {
        if key == TAG && self.tag.is_none() {
            self.tag = value.serialize(StrOf).ok();
        }
        Ok(())
    }
    fn end(self) -> std::result::Result<String, NoName> {
        self.tag.ok_or(NoName)
    }
}

impl serde::ser::SerializeMap for TagFinder {
    type Ok = String;
    type Error = NoName;
    fn serialize_key<T: ?Sized + Serialize>(&mut self, key: &T) -> std::result::Result<(), NoName> {
        self.key_is_tag = key.serialize(StrOf).is_ok_and(|k| k == TAG);
        Ok(())
    }
    fn serialize_value<T: ?Sized + Serialize>(&mut self, value: &T) -> std::result::Result<(), NoName> {
        if self.key_is_tag && self.tag.is_none() {
            self.tag = value.serialize(StrOf).ok();
        }
        Ok(())
    }
    fn end(self) -> std::result::Result<String, NoName> {
        self.tag.ok_or(NoName)
    }
}

/// A serializer that accepts only strings (the tag's value).
struct StrOf;

impl serde::Serializer for StrOf {
    no_name!(types: serde::ser::Impossible<String, NoName>);
    no_name!(refuse: common);
    no_name!(refuse:
        serialize_unit_variant(&'static str, u32, &'static str),
        serialize_some<T>(&T),
        serialize_newtype_struct<T>(&'static str, &T),
        serialize_newtype_variant<T>(&'static str, u32, &'static str, &T),
        serialize_map(Option<usize>) -> Self::SerializeMap,
        serialize_struct(&'static str, usize) -> Self::SerializeStruct,
    );

    fn serialize_str(self, v: &str) -> std::result::Result<String, NoName> {
        Ok(v.to_string())
    }
}

// -------------------------------------------------------------- variants: a deserializer

/// A deserializer that records the variant list a derived enum passes to
/// `deserialize_enum`, then stops.
struct VariantsProbe<'a> {
    found: &'a mut &'static [&'static str],
}

impl<'de> de::Deserializer<'de> for VariantsProbe<'_> {
    type Error = de::value::Error;

    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> std::result::Result<V::Value, Self::Error> {
        Err(de::Error::custom("not an enum"))
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _: &'static str,
        variants: &'static [&'static str],
        _: V,
    ) -> std::result::Result<V::Value, Self::Error> {
        *self.found = variants;
        Err(de::Error::custom("probe"))
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf option unit unit_struct newtype_struct seq tuple
        tuple_struct map struct identifier ignored_any
    }
}
