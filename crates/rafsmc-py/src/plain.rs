//! A serde `Deserializer` over plain Python data, for the hot path of reading scenarios.
//!
//! Plain data is exact `dict` (string keys), `list`, `tuple`, `str`, `bool`, `int` within 64 bits,
//! `float` and `None`, nested at most [`MAX_DEPTH`] deep: what `paper_scenario` and
//! `load_scenario` return and what users write by hand. Anything else, and any error, is
//! [`NotPlain`], carrying no message: the caller then reads the object again with pythonize,
//! whose accepted inputs and error messages stay the API. Why not pythonize alone: it asks every
//! dict for `__dataclass_fields__`, and on Python < 3.13 each miss forms and drops an
//! `AttributeError`: 38 % of the reading in `perf`, which was half the fixed cost of a
//! 64-scenario `rollouts` call; a scenario read in 48 µs through pythonize, 25 µs through this.
//!
//! Where the two readers could differ on success, this one refuses: a struct must be a dict
//! (pythonize does not take a list for one), and a sequence must be read to its end (pythonize
//! checks a tuple's length first).
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde::de::{self, DeserializeSeed, IntoDeserializer, Visitor};

/// Deepest nesting read (the scenario needs 6); a self-containing dict stops here.
pub const MAX_DEPTH: u8 = 32;

/// "Not plain data, or not valid": read it again with the general reader.
#[derive(Debug)]
pub struct NotPlain;

impl core::fmt::Display for NotPlain {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("not plain data")
    }
}

impl std::error::Error for NotPlain {}

impl de::Error for NotPlain {
    fn custom<T: core::fmt::Display>(_: T) -> Self {
        NotPlain
    }
}

/// Deserialises a `T` from plain data, or [`NotPlain`].
pub fn from_plain<T: de::DeserializeOwned>(obj: &Bound<'_, PyAny>) -> Result<T, NotPlain> {
    T::deserialize(Plain { obj, depth: 0 })
}

struct Plain<'a, 'py> {
    obj: &'a Bound<'py, PyAny>,
    depth: u8,
}

impl<'a, 'py> Plain<'a, 'py> {
    fn child<'b>(&self, obj: &'b Bound<'py, PyAny>) -> Result<Plain<'b, 'py>, NotPlain> {
        if self.depth >= MAX_DEPTH {
            return Err(NotPlain);
        }
        Ok(Plain { obj, depth: self.depth + 1 })
    }

    fn dict(&self) -> Result<&'a Bound<'py, PyDict>, NotPlain> {
        self.obj.cast_exact::<PyDict>().map_err(|_| NotPlain)
    }

    fn visit_items<'de, V: Visitor<'de>>(
        &self,
        items: &Bound<'py, PyAny>,
        visitor: V,
    ) -> Result<V::Value, NotPlain> {
        let n = items.len().map_err(|_| NotPlain)?;
        let mut seq = Items { parent: self, items, next: 0, n };
        let value = visitor.visit_seq(&mut seq)?;
        // Every element read, as pythonize's length check demands.
        if seq.next == n {
            Ok(value)
        } else {
            Err(NotPlain)
        }
    }
}

fn text(obj: &Bound<'_, PyAny>) -> Result<String, NotPlain> {
    let s = obj.cast_exact::<PyString>().map_err(|_| NotPlain)?;
    Ok(s.to_cow().map_err(|_| NotPlain)?.into_owned())
}

impl<'de> de::Deserializer<'de> for Plain<'_, '_> {
    type Error = NotPlain;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, NotPlain> {
        let obj = self.obj;
        // Exact types only; `bool` before `int` (it is a subclass, though not an exact `int`).
        if let Ok(f) = obj.cast_exact::<PyFloat>() {
            visitor.visit_f64(f.value())
        } else if let Ok(d) = obj.cast_exact::<PyDict>() {
            let mut map = Entries { parent: &self, iter: d.iter(), value: None };
            visitor.visit_map(&mut map)
        } else if obj.cast_exact::<PyList>().is_ok() || obj.cast_exact::<PyTuple>().is_ok() {
            self.visit_items(obj, visitor)
        } else if let Ok(s) = obj.cast_exact::<PyString>() {
            // Borrowed: keys are most of the strings read, and none needs an owned copy.
            visitor.visit_str(&s.to_cow().map_err(|_| NotPlain)?)
        } else if obj.cast_exact::<PyBool>().is_ok() {
            visitor.visit_bool(obj.is_truthy().map_err(|_| NotPlain)?)
        } else if obj.cast_exact::<PyInt>().is_ok() {
            match obj.extract::<i64>() {
                Ok(i) => visitor.visit_i64(i),
                Err(_) => visitor.visit_u64(obj.extract::<u64>().map_err(|_| NotPlain)?),
            }
        } else if obj.is_none() {
            visitor.visit_unit()
        } else {
            Err(NotPlain)
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, NotPlain> {
        if self.obj.is_none() {
            visitor.visit_none()
        } else {
            visitor.visit_some(self)
        }
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, NotPlain> {
        self.deserialize_map(visitor)
    }

    fn deserialize_map<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, NotPlain> {
        self.dict()?;
        self.deserialize_any(visitor)
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, NotPlain> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, NotPlain> {
        if self.obj.cast_exact::<PyString>().is_ok() {
            // A unit variant by name.
            return visitor.visit_enum(text(self.obj)?.into_deserializer());
        }
        // `{variant: content}`, with one key.
        let d = self.dict()?;
        if d.len() != 1 {
            return Err(NotPlain);
        }
        let (k, v) = d.iter().next().ok_or(NotPlain)?;
        visitor.visit_enum(Variant { name: text(&k)?, content: self.child(&v)? })
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf unit
        unit_struct seq tuple tuple_struct identifier ignored_any
    }
}

struct Items<'p, 'a, 'py, 'i> {
    parent: &'p Plain<'a, 'py>,
    items: &'i Bound<'py, PyAny>,
    next: usize,
    n: usize,
}

impl<'de> de::SeqAccess<'de> for &mut Items<'_, '_, '_, '_> {
    type Error = NotPlain;

    fn next_element_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<Option<T::Value>, NotPlain> {
        if self.next == self.n {
            return Ok(None);
        }
        // Lists and tuples by their own indexing: the generic `get_item` forms an int per element.
        let item = match self.items.cast_exact::<PyList>() {
            Ok(list) => list.get_item(self.next),
            Err(_) => self.items.cast_exact::<PyTuple>().map_err(|_| NotPlain)?.get_item(self.next),
        }
        .map_err(|_| NotPlain)?;
        self.next += 1;
        seed.deserialize(self.parent.child(&item)?).map(Some)
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.n - self.next)
    }
}

struct Entries<'p, 'a, 'py> {
    parent: &'p Plain<'a, 'py>,
    iter: pyo3::types::iter::BoundDictIterator<'py>,
    value: Option<Bound<'py, PyAny>>,
}

impl<'de> de::MapAccess<'de> for &mut Entries<'_, '_, '_> {
    type Error = NotPlain;

    fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, seed: K) -> Result<Option<K::Value>, NotPlain> {
        let Some((k, v)) = self.iter.next() else { return Ok(None) };
        if k.cast_exact::<PyString>().is_err() {
            return Err(NotPlain);
        }
        self.value = Some(v);
        seed.deserialize(self.parent.child(&k)?).map(Some)
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, NotPlain> {
        let v = self.value.take().ok_or(NotPlain)?;
        seed.deserialize(self.parent.child(&v)?)
    }
}

struct Variant<'a, 'py> {
    name: String,
    content: Plain<'a, 'py>,
}

impl<'de, 'a, 'py> de::EnumAccess<'de> for Variant<'a, 'py> {
    type Error = NotPlain;
    type Variant = Plain<'a, 'py>;

    fn variant_seed<V: DeserializeSeed<'de>>(self, seed: V) -> Result<(V::Value, Plain<'a, 'py>), NotPlain> {
        let name: de::value::StringDeserializer<NotPlain> = self.name.into_deserializer();
        Ok((seed.deserialize(name)?, self.content))
    }
}

impl<'de> de::VariantAccess<'de> for Plain<'_, '_> {
    type Error = NotPlain;

    fn unit_variant(self) -> Result<(), NotPlain> {
        // `{variant: None}`, as pythonize reads a unit variant in a dict.
        if self.obj.is_none() {
            Ok(())
        } else {
            Err(NotPlain)
        }
    }

    fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, seed: T) -> Result<T::Value, NotPlain> {
        seed.deserialize(self)
    }

    fn tuple_variant<V: Visitor<'de>>(self, _len: usize, visitor: V) -> Result<V::Value, NotPlain> {
        de::Deserializer::deserialize_seq(self, visitor)
    }

    fn struct_variant<V: Visitor<'de>>(
        self,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, NotPlain> {
        de::Deserializer::deserialize_struct(self, "", fields, visitor)
    }
}
