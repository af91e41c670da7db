//! A serde serializer to little-endian plain CDR (what ROS 2 puts on the wire and in bags:
//! XCDR1, each primitive aligned to its size from the start of the payload, strings with a
//! `uint32` length that counts the closing NUL, sequences with a `uint32` count), appending to
//! a byte vector.
//!
//! Why not cdr-encoding's serializer (which the DDS side uses, and which tests compare this
//! against byte for byte): it writes every field through `io::Write` and a byte counter, about
//! 250 instructions for a control-loop message, and a run records 20 000 of those a simulated
//! second. Here a field is a bounds-checked append.

use serde::ser::{self, Serialize};
use std::fmt;

/// A value serde could give that ROS 2 messages never have (maps, enums with data, `None`).
#[derive(Debug)]
/// (Boxed: a one-word error keeps every field's `Result` in a register.)
pub struct Unsupported(Box<str>);

impl fmt::Display for Unsupported {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "not a ROS 2 message value: {}", self.0)
    }
}

impl std::error::Error for Unsupported {}

impl ser::Error for Unsupported {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Self(msg.to_string().into())
    }
}

/// Append the CDR of `value` to `out`, aligned from `out[origin..]` (where the payload starts,
/// after the encapsulation header).
pub fn append<T: Serialize + ?Sized>(value: &T, out: &mut Vec<u8>, origin: usize) -> Result<(), Unsupported> {
    value.serialize(&mut Cdr { out, origin })
}

struct Cdr<'a> {
    out: &'a mut Vec<u8>,
    origin: usize,
}

impl Cdr<'_> {
    /// `bytes` aligned to their size: up to 7 zero bytes, then the value. The padding goes in
    /// as a fixed 8-byte store cut back to length, which is cheaper than a variable-length fill.
    #[inline(always)]
    fn put<const N: usize>(&mut self, bytes: [u8; N]) {
        let len = self.out.len();
        let pad = self.origin.wrapping_sub(len) & (N - 1);
        self.out.extend_from_slice(&[0; 8]);
        self.out.truncate(len + pad);
        self.out.extend_from_slice(&bytes);
    }

    #[inline(always)]
    fn count(&mut self, n: usize) -> Result<(), Unsupported> {
        let n = u32::try_from(n).map_err(|_| Unsupported(format!("a sequence of {n} elements").into()))?;
        self.put(n.to_le_bytes());
        Ok(())
    }
}

fn unsupported<T>(what: &str) -> Result<T, Unsupported> {
    Err(Unsupported(what.into()))
}

/// Numbers: little-endian, aligned to their size.
macro_rules! primitives {
    ($($method:ident: $ty:ty),* $(,)?) => {
        $(
            #[inline(always)]
            fn $method(self, v: $ty) -> Result<(), Unsupported> {
                self.put(v.to_le_bytes());
                Ok(())
            }
        )*
    };
}

impl ser::Serializer for &mut Cdr<'_> {
    type Ok = ();
    type Error = Unsupported;
    type SerializeSeq = Self;
    type SerializeTuple = Self;
    type SerializeTupleStruct = Self;
    type SerializeTupleVariant = ser::Impossible<(), Unsupported>;
    type SerializeMap = ser::Impossible<(), Unsupported>;
    type SerializeStruct = Self;
    type SerializeStructVariant = ser::Impossible<(), Unsupported>;

    #[inline(always)]
    fn serialize_bool(self, v: bool) -> Result<(), Unsupported> {
        self.out.push(v as u8);
        Ok(())
    }
    #[inline(always)]
    fn serialize_u8(self, v: u8) -> Result<(), Unsupported> {
        self.out.push(v);
        Ok(())
    }
    primitives!(serialize_i8: i8, serialize_i16: i16, serialize_i32: i32, serialize_i64: i64,
        serialize_u16: u16, serialize_u32: u32, serialize_u64: u64, serialize_f32: f32, serialize_f64: f64);
    /// A ROS `char` is one byte.
    #[inline(always)]
    fn serialize_char(self, v: char) -> Result<(), Unsupported> {
        let byte =
            u8::try_from(v).map_err(|_| Unsupported(format!("the char {v:?} (a ROS char is one byte)").into()))?;
        self.serialize_u8(byte)
    }
    #[inline(always)]
    fn serialize_str(self, v: &str) -> Result<(), Unsupported> {
        self.count(v.len() + 1)?;
        self.out.extend_from_slice(v.as_bytes());
        self.out.push(0);
        Ok(())
    }
    #[inline(always)]
    fn serialize_bytes(self, v: &[u8]) -> Result<(), Unsupported> {
        self.count(v.len())?;
        self.out.extend_from_slice(v);
        Ok(())
    }
    #[inline(always)]
    fn serialize_none(self) -> Result<(), Unsupported> {
        unsupported("an Option")
    }
    #[inline(always)]
    fn serialize_some<T: Serialize + ?Sized>(self, _: &T) -> Result<(), Unsupported> {
        unsupported("an Option")
    }
    #[inline(always)]
    fn serialize_unit(self) -> Result<(), Unsupported> {
        Ok(())
    }
    #[inline(always)]
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), Unsupported> {
        Ok(())
    }
    /// A field-less enum goes as its index (a `uint32`, as CDR enums).
    #[inline(always)]
    fn serialize_unit_variant(self, _: &'static str, index: u32, _: &'static str) -> Result<(), Unsupported> {
        self.serialize_u32(index)
    }
    #[inline(always)]
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, v: &T) -> Result<(), Unsupported> {
        v.serialize(self)
    }
    #[inline(always)]
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        name: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<(), Unsupported> {
        unsupported(&format!("the enum {name} with data"))
    }
    #[inline(always)]
    fn serialize_seq(self, len: Option<usize>) -> Result<Self, Unsupported> {
        match len {
            Some(n) => self.count(n).map(|()| self),
            None => unsupported("a sequence of unknown length"),
        }
    }
    /// Fixed-size arrays: no count.
    #[inline(always)]
    fn serialize_tuple(self, _: usize) -> Result<Self, Unsupported> {
        Ok(self)
    }
    #[inline(always)]
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Self, Unsupported> {
        Ok(self)
    }
    #[inline(always)]
    fn serialize_tuple_variant(
        self,
        name: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, Unsupported> {
        unsupported(&format!("the enum {name} with data"))
    }
    #[inline(always)]
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, Unsupported> {
        unsupported("a map")
    }
    #[inline(always)]
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, Unsupported> {
        Ok(self)
    }
    #[inline(always)]
    fn serialize_struct_variant(
        self,
        name: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, Unsupported> {
        unsupported(&format!("the enum {name} with data"))
    }
}

/// Sequences, arrays and structs are their elements in order.
macro_rules! elements {
    ($trait:ident, $method:ident $(, $key:ty)?) => {
        impl ser::$trait for &mut Cdr<'_> {
            type Ok = ();
            type Error = Unsupported;
            #[inline(always)]
            fn $method<T: Serialize + ?Sized>(&mut self, $(_: $key,)? value: &T) -> Result<(), Unsupported> {
                value.serialize(&mut **self)
            }
            fn end(self) -> Result<(), Unsupported> {
                Ok(())
            }
        }
    };
}

elements!(SerializeSeq, serialize_element);
elements!(SerializeTuple, serialize_element);
elements!(SerializeTupleStruct, serialize_field);
elements!(SerializeStruct, serialize_field, &'static str);
