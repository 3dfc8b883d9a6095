//! Parsing a scenario so that every TOML error points at the offending key's line.
//!
//! The `[plant]` and `[controller]` tables are tagged by their `kind` key. serde's derive for
//! internally tagged enums buffers the whole table before it looks at the tag, and the buffered
//! values have lost their positions: a misspelt key on line 34 was reported at the table's
//! header. So each section is read on its own, straight from the text: first its `kind`, then
//! the table into the one config type of that kind ([`Tagged`] hides the `kind` key from it),
//! so the TOML deserializer still knows where each key and value is.

use serde::de::{
    self, DeserializeOwned, DeserializeSeed, Deserializer, IgnoredAny, MapAccess, Visitor,
};
use std::fmt;
use std::marker::PhantomData;

/// Deserializes `T` from a table that also holds a `kind` key, which is skipped.
pub(crate) struct Tagged<T>(pub T);

impl<'de, T: de::Deserialize<'de>> de::Deserialize<'de> for Tagged<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct TableVisitor<T>(PhantomData<T>);
        impl<'de, T: de::Deserialize<'de>> Visitor<'de> for TableVisitor<T> {
            type Value = T;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a table")
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
                T::deserialize(de::value::MapAccessDeserializer::new(WithoutKind(map)))
            }
        }
        d.deserialize_map(TableVisitor(PhantomData)).map(Tagged)
    }
}

/// A table's entries without its `kind` entry.
struct WithoutKind<A>(A);

impl<'de, A: MapAccess<'de>> MapAccess<'de> for WithoutKind<A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        mut seed: K,
    ) -> Result<Option<K::Value>, A::Error> {
        loop {
            // The key goes to `seed` inside the inner map's own key call, so an unknown key is
            // reported at its position.
            match self.0.next_key_seed(SkipKindKey(seed))? {
                None => return Ok(None),
                Some(Ok(key)) => return Ok(Some(key)),
                Some(Err(returned)) => {
                    seed = returned;
                    self.0.next_value::<IgnoredAny>()?;
                }
            }
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, A::Error> {
        self.0.next_value_seed(seed)
    }
}

/// A key seed that hands `kind` back (`Err(seed)`) and every other key to the wrapped seed.
struct SkipKindKey<K>(K);

impl<'de, K: DeserializeSeed<'de>> DeserializeSeed<'de> for SkipKindKey<K> {
    type Value = Result<K::Value, K>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_str(SkipKindKey(self.0))
    }
}

impl<'de, K: DeserializeSeed<'de>> Visitor<'de> for SkipKindKey<K> {
    type Value = Result<K::Value, K>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a key")
    }
    fn visit_str<E: de::Error>(self, key: &str) -> Result<Self::Value, E> {
        if key == "kind" {
            Ok(Err(self.0))
        } else {
            self.0
                .deserialize(de::value::StrDeserializer::<E>::new(key))
                .map(Ok)
        }
    }
}

/// Reads `[section]` of the document `text` as `T` (with [`Tagged`] when the table has a
/// `kind`), ignoring every other top-level entry.
pub(crate) fn section<T: DeserializeOwned>(
    text: &str,
    section: &'static str,
) -> Result<T, toml::de::Error> {
    struct DocumentVisitor<T> {
        section: &'static str,
        _t: PhantomData<T>,
    }
    impl<'de, T: de::Deserialize<'de>> Visitor<'de> for DocumentVisitor<T> {
        type Value = T;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a scenario document")
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<T, A::Error> {
            let mut found = None;
            while let Some(key) = map.next_key::<String>()? {
                if key == self.section && found.is_none() {
                    found = Some(map.next_value::<T>()?);
                } else {
                    map.next_value::<IgnoredAny>()?;
                }
            }
            found.ok_or_else(|| de::Error::missing_field(self.section))
        }
    }
    toml::Deserializer::new(text).deserialize_map(DocumentVisitor {
        section,
        _t: PhantomData,
    })
}

/// The `kind` of `[section]`, checked against `kinds` (the error is at the value's position and
/// lists the valid kinds).
pub(crate) fn section_kind(
    text: &str,
    section_name: &'static str,
    kinds: &'static [&'static str],
) -> Result<&'static str, toml::de::Error> {
    struct KindOnly {
        kinds: &'static [&'static str],
    }
    struct Kind(&'static str);
    impl<'de> DeserializeSeed<'de> for KindOnly {
        type Value = Kind;
        fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Kind, D::Error> {
            d.deserialize_str(self)
        }
    }
    impl<'de> Visitor<'de> for KindOnly {
        type Value = Kind;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            write!(f, "one of {}", self.kinds.join(", "))
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<Kind, E> {
            self.kinds
                .iter()
                .find(|k| **k == v)
                .map(|k| Kind(k))
                .ok_or_else(|| de::Error::unknown_variant(v, self.kinds))
        }
    }
    struct TableKind(&'static [&'static str]);
    impl<'de> DeserializeSeed<'de> for TableKind {
        type Value = &'static str;
        fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<&'static str, D::Error> {
            d.deserialize_map(self)
        }
    }
    impl<'de> Visitor<'de> for TableKind {
        type Value = &'static str;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a table with a `kind` key")
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<&'static str, A::Error> {
            let mut kind = None;
            while let Some(key) = map.next_key::<String>()? {
                if key == "kind" {
                    kind = Some(map.next_value_seed(KindOnly { kinds: self.0 })?.0);
                } else {
                    map.next_value::<IgnoredAny>()?;
                }
            }
            kind.ok_or_else(|| de::Error::missing_field("kind"))
        }
    }
    struct DocumentVisitor {
        section: &'static str,
        kinds: &'static [&'static str],
    }
    impl<'de> Visitor<'de> for DocumentVisitor {
        type Value = &'static str;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a scenario document")
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<&'static str, A::Error> {
            let mut found = None;
            while let Some(key) = map.next_key::<String>()? {
                if key == self.section && found.is_none() {
                    found = Some(map.next_value_seed(TableKind(self.kinds))?);
                } else {
                    map.next_value::<IgnoredAny>()?;
                }
            }
            found.ok_or_else(|| de::Error::missing_field(self.section))
        }
    }
    toml::Deserializer::new(text).deserialize_map(DocumentVisitor {
        section: section_name,
        kinds,
    })
}
