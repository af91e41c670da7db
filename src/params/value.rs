//! ROS 2 parameter values (rcl_interfaces/msg/ParameterValue without the byte array).

use std::fmt;

/// A ROS 2 parameter value.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// bool
    Bool(bool),
    /// int64
    Integer(i64),
    /// float64
    Double(f64),
    /// string
    String(String),
    /// bool[]
    BoolArray(Vec<bool>),
    /// int64[]
    IntegerArray(Vec<i64>),
    /// float64[]
    DoubleArray(Vec<f64>),
    /// string[]
    StringArray(Vec<String>),
}

impl ParamValue {
    /// The ROS 2 type name (`double`, `string_array` ...).
    pub fn type_name(&self) -> &'static str {
        match self {
            Self::Bool(_) => "bool",
            Self::Integer(_) => "integer",
            Self::Double(_) => "double",
            Self::String(_) => "string",
            Self::BoolArray(_) => "bool_array",
            Self::IntegerArray(_) => "integer_array",
            Self::DoubleArray(_) => "double_array",
            Self::StringArray(_) => "string_array",
        }
    }

    /// The value as a double (an integer converts).
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Self::Double(v) => Some(v),
            Self::Integer(v) => Some(v as f64),
            _ => None,
        }
    }

    /// The value as a double array (an integer array converts).
    pub fn as_f64_array(&self) -> Option<Vec<f64>> {
        match self {
            Self::DoubleArray(v) => Some(v.clone()),
            Self::IntegerArray(v) => Some(v.iter().map(|&i| i as f64).collect()),
            _ => None,
        }
    }

    /// Parse a value as written on a command line (`-p ku:=51.0`, `-p fallback:=zero`,
    /// `-p gains:=[1, 2]`): YAML, as ROS 2's `--ros-args -p` reads it.
    pub fn parse(text: &str) -> Result<Self, String> {
        let y: serde_yaml::Value = serde_yaml::from_str(text).map_err(|e| format!("`{text}` is not a value: {e}"))?;
        Self::from_yaml(&y)
    }

    /// Parse a YAML scalar or sequence into a parameter value.
    pub(super) fn from_yaml(v: &serde_yaml::Value) -> Result<Self, String> {
        use serde_yaml::Value as Y;
        Ok(match v {
            Y::Bool(b) => Self::Bool(*b),
            Y::Number(n) => match n.as_i64() {
                Some(i) => Self::Integer(i),
                None => Self::Double(n.as_f64().ok_or_else(|| format!("number {n} out of range"))?),
            },
            Y::String(s) => Self::String(s.clone()),
            Y::Sequence(items) => {
                if items.is_empty() {
                    return Err("empty arrays have no type; give at least one element".into());
                }
                let scalars = items.iter().map(Self::from_yaml).collect::<Result<Vec<_>, _>>()?;
                let all = |f: fn(&Self) -> bool| scalars.iter().all(f);
                if all(|s| matches!(s, Self::Bool(_))) {
                    Self::BoolArray(scalars.iter().map(|s| matches!(s, Self::Bool(true))).collect())
                } else if all(|s| matches!(s, Self::Integer(_))) {
                    Self::IntegerArray(
                        scalars.iter().filter_map(|s| if let Self::Integer(i) = s { Some(*i) } else { None }).collect(),
                    )
                } else if all(|s| matches!(s, Self::Integer(_) | Self::Double(_))) {
                    Self::DoubleArray(scalars.iter().filter_map(Self::as_f64).collect())
                } else if all(|s| matches!(s, Self::String(_))) {
                    Self::StringArray(
                        scalars
                            .iter()
                            .filter_map(|s| if let Self::String(t) = s { Some(t.clone()) } else { None })
                            .collect(),
                    )
                } else {
                    return Err(format!("array elements must all have one type (bool, number or string), got {v:?}"));
                }
            }
            Y::Null => return Err("empty value".into()),
            Y::Mapping(_) | Y::Tagged(_) => return Err(format!("not a parameter value: {v:?}")),
        })
    }
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fn list<T: fmt::Display>(f: &mut fmt::Formatter<'_>, v: &[T]) -> fmt::Result {
            f.write_str("[")?;
            for (i, x) in v.iter().enumerate() {
                if i > 0 {
                    f.write_str(", ")?;
                }
                write!(f, "{x}")?;
            }
            f.write_str("]")
        }
        match self {
            Self::Bool(v) => write!(f, "{v}"),
            Self::Integer(v) => write!(f, "{v}"),
            Self::Double(v) => write!(f, "{v}"),
            Self::String(v) => write!(f, "{v:?}"),
            Self::BoolArray(v) => list(f, v),
            Self::IntegerArray(v) => list(f, v),
            Self::DoubleArray(v) => list(f, v),
            Self::StringArray(v) => list(f, &v.iter().map(|s| format!("{s:?}")).collect::<Vec<_>>()),
        }
    }
}
