//! A CDR decoder driven by `.msg` definitions: any message of a known type into flat
//! `(field path, value)` pairs (`header.stamp.sec`, `names.0` ...), for `t2grid bag export` and
//! for tests that compare bags without knowing the types.

use super::schemas::{definition, fields, Field};
use std::fmt;

/// A decoded scalar.
#[derive(Debug, Clone, PartialEq)]
pub enum Scalar {
    /// bool.
    Bool(bool),
    /// Any integer type.
    Int(i128),
    /// float32 / float64.
    Float(f64),
    /// string.
    Str(String),
}

impl fmt::Display for Scalar {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Bool(b) => write!(f, "{}", *b as u8),
            Self::Int(i) => write!(f, "{i}"),
            Self::Float(x) => write!(f, "{x}"),
            Self::Str(s) => write!(f, "{s}"),
        }
    }
}

struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn align(&mut self, n: usize) {
        self.pos = self.pos.div_ceil(n) * n;
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self.pos + n;
        let s = self
            .data
            .get(self.pos..end)
            .ok_or_else(|| format!("message ends at byte {} (needed {end})", self.data.len()))?;
        self.pos = end;
        Ok(s)
    }

    fn fixed<const N: usize>(&mut self) -> Result<[u8; N], String> {
        self.align(N.min(8));
        let s = self.take(N)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.fixed::<4>()?))
    }
}

fn primitive(ty: &str, c: &mut Cursor<'_>) -> Result<Scalar, String> {
    Ok(match ty {
        "bool" => Scalar::Bool(c.fixed::<1>()?[0] != 0),
        "byte" | "char" | "uint8" => Scalar::Int(c.fixed::<1>()?[0] as i128),
        "int8" => Scalar::Int(c.fixed::<1>()?[0] as i8 as i128),
        "int16" => Scalar::Int(i16::from_le_bytes(c.fixed()?) as i128),
        "uint16" => Scalar::Int(u16::from_le_bytes(c.fixed()?) as i128),
        "int32" => Scalar::Int(i32::from_le_bytes(c.fixed()?) as i128),
        "uint32" => Scalar::Int(u32::from_le_bytes(c.fixed()?) as i128),
        "int64" => Scalar::Int(i64::from_le_bytes(c.fixed()?) as i128),
        "uint64" => Scalar::Int(u64::from_le_bytes(c.fixed()?) as i128),
        "float32" => Scalar::Float(f32::from_le_bytes(c.fixed()?) as f64),
        "float64" => Scalar::Float(f64::from_le_bytes(c.fixed()?)),
        "string" => {
            let n = c.u32()? as usize;
            let bytes = c.take(n)?;
            Scalar::Str(String::from_utf8_lossy(bytes.strip_suffix(&[0]).unwrap_or(bytes)).into_owned())
        }
        other => return Err(format!("unsupported primitive type {other}")),
    })
}

fn value(f: &Field, path: &str, c: &mut Cursor<'_>, out: &mut Vec<(String, Scalar)>) -> Result<(), String> {
    let one = |path: &str, c: &mut Cursor<'_>, out: &mut Vec<(String, Scalar)>| -> Result<(), String> {
        if f.is_primitive() {
            out.push((path.to_string(), primitive(&f.ty, c)?));
            Ok(())
        } else {
            message(&f.ty, path, c, out)
        }
    };
    match f.array {
        None => one(path, c, out),
        Some(len) => {
            let n = match len {
                Some(n) => n,
                None => c.u32()? as usize,
            };
            for i in 0..n {
                one(&format!("{path}.{i}"), c, out)?;
            }
            Ok(())
        }
    }
}

fn message(type_name: &str, prefix: &str, c: &mut Cursor<'_>, out: &mut Vec<(String, Scalar)>) -> Result<(), String> {
    let text = definition(type_name).ok_or_else(|| format!("no definition for {type_name}"))?;
    let pkg = type_name.split('/').next().unwrap_or("");
    for f in fields(pkg, text) {
        let path = if prefix.is_empty() { f.name.clone() } else { format!("{prefix}.{}", f.name) };
        value(&f, &path, c, out)?;
    }
    Ok(())
}

/// Decode a CDR message (with its 4-byte encapsulation header) of `type_name`.
pub fn decode(type_name: &str, cdr: &[u8]) -> Result<Vec<(String, Scalar)>, String> {
    match cdr.get(..2) {
        Some([0, 1]) => {}
        Some(h) => return Err(format!("encapsulation {h:02x?}: only little-endian plain CDR (00 01) is read")),
        None => return Err("empty message".into()),
    }
    let mut c = Cursor { data: &cdr[4.min(cdr.len())..], pos: 0 };
    let mut out = Vec::new();
    message(type_name, "", &mut c, &mut out)?;
    Ok(out)
}
