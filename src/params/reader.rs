//! Typed reads out of a [`ParamMap`] that remember which keys were read.

use super::{ParamError, ParamErrorKind, ParamMap, ParamValue};
use std::cell::RefCell;
use std::collections::BTreeSet;

/// Parameters every ROS 2 node accepts; never reported as unknown.
const STANDARD: &[&str] = &["use_sim_time"];

/// Reads typed parameters; [`ParamReader::finish`] then rejects every key nobody read.
#[derive(Debug)]
pub struct ParamReader<'a> {
    map: &'a ParamMap,
    used: RefCell<BTreeSet<String>>,
    defaults: RefCell<Vec<(String, ParamValue)>>,
}

impl<'a> ParamReader<'a> {
    /// A reader over `map`.
    pub fn new(map: &'a ParamMap) -> Self {
        Self { map, used: RefCell::new(BTreeSet::new()), defaults: RefCell::new(Vec::new()) }
    }

    /// An error about `key` with this map's origin.
    pub fn error(&self, key: &str, kind: ParamErrorKind) -> ParamError {
        ParamError::new(self.map.origin.clone(), key, kind)
    }

    /// An `OutOfRange` error unless `ok`.
    pub fn ensure(&self, ok: bool, key: &str, value: impl ToString, expected: &str) -> Result<(), ParamError> {
        if ok {
            Ok(())
        } else {
            Err(self
                .error(key, ParamErrorKind::OutOfRange { value: value.to_string(), expected: expected.to_string() }))
        }
    }

    /// The raw value of `key`, marking it read.
    pub fn value(&self, key: &str) -> Option<&'a ParamValue> {
        self.used.borrow_mut().insert(key.to_string());
        self.map.get(key)
    }

    fn wrong(&self, key: &str, expected: &str, v: &ParamValue) -> ParamError {
        self.error(
            key,
            ParamErrorKind::WrongType { expected: expected.into(), found: format!("{} {v}", v.type_name()) },
        )
    }

    fn missing(&self, key: &str, expected: &str) -> ParamError {
        self.error(key, ParamErrorKind::Missing { expected: expected.into() })
    }

    /// A bool with a default (recorded as the node's declared value).
    pub fn bool_or(&self, key: &str, default: bool) -> Result<bool, ParamError> {
        let b = match self.value(key) {
            None => default,
            Some(ParamValue::Bool(b)) => *b,
            Some(v) => return Err(self.wrong(key, "bool", v)),
        };
        self.defaulted(key, ParamValue::Bool(b));
        Ok(b)
    }

    /// An optional finite double.
    pub fn opt_f64(&self, key: &str) -> Result<Option<f64>, ParamError> {
        match self.value(key) {
            None => Ok(None),
            Some(v) => match v.as_f64() {
                Some(x) if x.is_finite() => Ok(Some(x)),
                Some(x) => Err(self.error(
                    key,
                    ParamErrorKind::OutOfRange { value: x.to_string(), expected: "a finite number".into() },
                )),
                None => Err(self.wrong(key, "double", v)),
            },
        }
    }

    /// A required finite double.
    pub fn f64(&self, key: &str) -> Result<f64, ParamError> {
        self.opt_f64(key)?.ok_or_else(|| self.missing(key, "a double"))
    }

    /// A finite double within `[min, max]`, or `default` when absent.
    pub fn f64_in(&self, key: &str, default: Option<f64>, min: f64, max: f64) -> Result<f64, ParamError> {
        let v = match (self.opt_f64(key)?, default) {
            (Some(v), _) => v,
            (None, Some(v)) => {
                self.defaulted(key, ParamValue::Double(v));
                v
            }
            (None, None) => return Err(self.missing(key, &range_text(min, max))),
        };
        self.ensure((min..=max).contains(&v), key, short(v), &range_text(min, max))?;
        Ok(v)
    }

    /// An optional double array of `len` finite elements (any length when `len` is `None`).
    pub fn opt_f64_array(&self, key: &str, len: Option<usize>) -> Result<Option<Vec<f64>>, ParamError> {
        let Some(v) = self.value(key) else { return Ok(None) };
        let arr = v.as_f64_array().ok_or_else(|| self.wrong(key, "double_array", v))?;
        if let Some(n) = len {
            self.ensure(arr.len() == n, key, v, &format!("an array of {n} doubles"))?;
        }
        self.ensure(arr.iter().all(|x| x.is_finite()), key, v, "finite numbers")?;
        Ok(Some(arr))
    }

    /// A required double array (see [`ParamReader::opt_f64_array`]).
    pub fn f64_array(&self, key: &str, len: Option<usize>) -> Result<Vec<f64>, ParamError> {
        let what = len.map_or("a double_array".to_string(), |n| format!("an array of {n} doubles"));
        self.opt_f64_array(key, len)?.ok_or_else(|| self.missing(key, &what))
    }

    /// An optional string.
    pub fn opt_string(&self, key: &str) -> Result<Option<&'a str>, ParamError> {
        match self.value(key) {
            None => Ok(None),
            Some(ParamValue::String(s)) => Ok(Some(s.as_str())),
            Some(v) => Err(self.wrong(key, "string", v)),
        }
    }

    /// A required string that must be one of `allowed` (or `default` when absent).
    pub fn choice(&self, key: &str, default: Option<&'a str>, allowed: &[&str]) -> Result<&'a str, ParamError> {
        let expected = format!("one of {}", allowed.join(" | "));
        let s = match (self.opt_string(key)?, default) {
            (Some(s), _) => s,
            (None, Some(s)) => {
                self.defaulted(key, ParamValue::String(s.to_string()));
                s
            }
            (None, None) => return Err(self.missing(key, &expected)),
        };
        self.ensure(allowed.contains(&s), key, format!("{s:?}"), &expected)?;
        Ok(s)
    }

    /// A required, non-empty string array.
    pub fn string_array(&self, key: &str) -> Result<&'a [String], ParamError> {
        match self.value(key) {
            Some(ParamValue::StringArray(v)) => Ok(v),
            Some(v) => Err(self.wrong(key, "string_array", v)),
            None => Err(self.missing(key, "a string_array")),
        }
    }

    /// An optional non-negative integer within `[min, max]`.
    pub fn usize_in(&self, key: &str, default: usize, min: usize, max: usize) -> Result<usize, ParamError> {
        let v = match self.value(key) {
            None => {
                self.defaulted(key, ParamValue::Integer(default as i64));
                return Ok(default);
            }
            Some(ParamValue::Integer(i)) => *i,
            Some(v) => return Err(self.wrong(key, "integer", v)),
        };
        self.ensure(v >= min as i64 && v <= max as i64, key, v, &format!("an integer in [{min}, {max}]"))?;
        Ok(v as usize)
    }

    /// Record that `key` was absent and took `value` (see [`ParamReader::with_defaults`]).
    pub fn defaulted(&self, key: &str, value: ParamValue) {
        self.defaults.borrow_mut().push((key.to_string(), value));
    }

    /// The map with every defaulted parameter filled in: what a node declares.
    pub fn with_defaults(&self) -> ParamMap {
        let mut m = self.map.clone();
        for (k, v) in self.defaults.borrow().iter() {
            m.set(k.clone(), v.clone());
        }
        m
    }

    /// Every key that was read (whether set or not).
    pub fn read_keys(&self) -> Vec<String> {
        self.used.borrow().iter().cloned().collect()
    }

    /// Reject every key of the map that was not read.
    pub fn finish(self) -> Result<(), ParamError> {
        let used = self.used.borrow();
        if let Some((key, _)) = self.map.iter().find(|(k, _)| !used.contains(*k) && !STANDARD.contains(k)) {
            // Suggest the known keys beside the unknown one (same parent), or the top level.
            let parent = key.rfind('.').map_or("", |i| &key[..=i]);
            let siblings = |p: &str| -> Vec<&str> {
                used.iter().filter(|k| k.starts_with(p) && !k[p.len()..].contains('.')).map(|k| k.as_str()).collect()
            };
            let mut known = siblings(parent);
            if known.is_empty() {
                known = siblings("");
            }
            let known = known.join(", ");
            return Err(self.error(key, ParamErrorKind::Unknown { known }));
        }
        Ok(())
    }
}

/// `a double in [min, max]` as a person writes it: a bound that only excludes zero as `(0`,
/// very small or large bounds in exponent form.
fn range_text(min: f64, max: f64) -> String {
    if min > 0.0 && min <= f64::MIN_POSITIVE {
        format!("a double in (0, {}]", short(max))
    } else {
        format!("a double in [{}, {}]", short(min), short(max))
    }
}

/// A number as a message shows it: plain from 1e-4 to 1e16, in exponent form beyond (`1e300`,
/// not three hundred digits).
pub fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e16).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

#[cfg(test)]
mod range_tests {
    use super::range_text;

    #[test]
    fn limits_read_as_a_person_writes_them() {
        assert_eq!(range_text(f64::MIN_POSITIVE, 1.0), "a double in (0, 1]");
        assert_eq!(range_text(0.0, 1e6), "a double in [0, 1000000]");
        assert_eq!(range_text(-1e-9, 1e300), "a double in [-1e-9, 1e300]");
    }
}
