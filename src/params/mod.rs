//! ROS 2 parameter files: the one configuration format of every t2grid node.
//!
//! The standard layout (rclcpp/rclpy `--params-file`): a node name (optionally with a leading
//! `/`, or `/**` for every node) mapping to `ros__parameters`, whose nested maps flatten into
//! dotted parameter names (`fls.e.NL.mean`). Values are the ROS 2 parameter types: bool, integer,
//! double, string and homogeneous arrays of them. A double parameter also accepts an integer
//! literal (`ku: 51`).
//!
//! [`ParamReader`] reads typed values out of a [`ParamMap`] and remembers which keys it read, so
//! that an unknown key in a file is an error naming the file and the key.

mod reader;
mod value;

pub use reader::{short, ParamReader};
pub use value::ParamValue;

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Where a parameter came from, for error messages: a file, or a live `set_parameter` call.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Origin {
    /// A parameter file, and the node name inside it.
    File {
        /// Path of the file.
        path: PathBuf,
        /// Node name (key above `ros__parameters`).
        node: String,
    },
    /// Built in code or changed at run time.
    #[default]
    Runtime,
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::File { path, node } => write!(f, "{} (node {node})", path.display()),
            Self::Runtime => f.write_str("parameter update"),
        }
    }
}

/// A parameter problem: where, which key, and what is wrong.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{origin}: {}{kind}", key_prefix(.key))]
pub struct ParamError {
    /// The file (and node) or run-time update the value came from.
    pub origin: Box<Origin>,
    /// The parameter name (dotted), empty for file-level problems.
    pub key: String,
    /// What is wrong.
    pub kind: Box<ParamErrorKind>,
}

impl ParamError {
    /// An error about `key` from `origin`.
    pub fn new(origin: Origin, key: impl Into<String>, kind: ParamErrorKind) -> Self {
        Self { origin: Box::new(origin), key: key.into(), kind: Box::new(kind) }
    }
}

fn key_prefix(key: &str) -> String {
    if key.is_empty() {
        String::new()
    } else {
        format!("parameter `{key}`: ")
    }
}

/// What is wrong with a parameter.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ParamErrorKind {
    /// The file could not be read.
    #[error("the file {0}")]
    Io(String),
    /// The file is not YAML, or not in the ROS 2 parameter-file layout.
    #[error("{0}")]
    Format(String),
    /// The file has no section for the node.
    #[error("no section for node `{node}` (the file has: {found})")]
    NoNode {
        /// Node looked for.
        node: String,
        /// Nodes in the file.
        found: String,
    },
    /// A required parameter is missing.
    #[error("missing; expected {expected}")]
    Missing {
        /// What was expected.
        expected: String,
    },
    /// The value has the wrong type.
    #[error("is {found}, expected {expected}")]
    WrongType {
        /// Expected type.
        expected: String,
        /// Type (and value) found.
        found: String,
    },
    /// The value is out of its allowed range or set.
    #[error("{value} is not allowed; expected {expected}")]
    OutOfRange {
        /// The value given.
        value: String,
        /// The allowed range or values.
        expected: String,
    },
    /// The key is not a parameter of this node.
    #[error("unknown parameter; expected one of: {known}")]
    Unknown {
        /// Known parameters (or their prefixes).
        known: String,
    },
    /// The parameter cannot change while the node runs.
    #[error("is read-only while the node runs")]
    ReadOnly,
    /// The value is well typed but does not make a valid model (message says why).
    #[error("{0}")]
    Invalid(String),
}

/// The flat parameters of one node: dotted name -> value.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParamMap {
    /// Where these parameters came from.
    pub origin: Origin,
    values: BTreeMap<String, ParamValue>,
}

impl ParamMap {
    /// An empty map with this origin.
    pub fn new(origin: Origin) -> Self {
        Self { origin, values: BTreeMap::new() }
    }

    /// The value of `key`, if set.
    pub fn get(&self, key: &str) -> Option<&ParamValue> {
        self.values.get(key)
    }

    /// Set `key` (no validation: the node's reader validates).
    pub fn set(&mut self, key: impl Into<String>, value: ParamValue) {
        self.values.insert(key.into(), value);
    }

    /// Set every leaf of a YAML mapping (nested keys joined with dots), over what is there.
    pub fn apply_yaml(&mut self, value: &serde_yaml::Value) -> Result<(), ParamError> {
        let mut out = BTreeMap::new();
        flatten(value, "", &mut out).map_err(|(key, kind)| ParamError::new(self.origin.clone(), key, kind))?;
        self.values.extend(out);
        Ok(())
    }

    /// The map as a ROS 2 parameter file for `node` (`node: ros__parameters: ...`, dotted names
    /// nested again; doubles always with a decimal point, so that ROS 2 reads them as doubles).
    pub fn to_yaml(&self, node: &str) -> String {
        fn double(v: f64) -> String {
            let s = format!("{v:?}");
            match s.find('e') {
                Some(i) if !s[..i].contains('.') => format!("{}.0{}", &s[..i], &s[i..]),
                _ => s,
            }
        }
        fn value(v: &ParamValue) -> String {
            let list = |items: Vec<String>| format!("[{}]", items.join(", "));
            match v {
                ParamValue::Double(x) => double(*x),
                ParamValue::DoubleArray(a) => list(a.iter().map(|x| double(*x)).collect()),
                ParamValue::String(s) => format!("{s:?}"),
                ParamValue::StringArray(a) => list(a.iter().map(|s| format!("{s:?}")).collect()),
                other => other.to_string(),
            }
        }
        let mut out = format!("{node}:\n  ros__parameters:\n");
        let mut open: Vec<&str> = Vec::new();
        for (key, v) in &self.values {
            let parts: Vec<&str> = key.split('.').collect();
            let (path, leaf) = parts.split_at(parts.len() - 1);
            let common = open.iter().zip(path).take_while(|(a, b)| a == b).count();
            open.truncate(common);
            for p in &path[common..] {
                out.push_str(&format!("{}{p}:\n", "  ".repeat(open.len() + 2)));
                open.push(p);
            }
            out.push_str(&format!("{}{}: {}\n", "  ".repeat(open.len() + 2), leaf[0], value(v)));
        }
        out
    }

    /// All parameters, sorted by name.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &ParamValue)> {
        self.values.iter().map(|(k, v)| (k.as_str(), v))
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// True when there are no parameters.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Parse the `ros__parameters` of `node` from YAML text. `node` matches `node`, `/node` and
    /// `/**` sections (a later, more specific section overrides `/**`).
    pub fn from_yaml_str(text: &str, path: &Path, node: &str) -> Result<Self, ParamError> {
        let file = ParamFile::from_yaml_str(text, path)?;
        file.node(node)
    }

    /// Read the `ros__parameters` of `node` from a parameter file.
    pub fn load(path: &Path, node: &str) -> Result<Self, ParamError> {
        ParamFile::load(path)?.node(node)
    }
}

/// A whole parameter file: every node section in it.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamFile {
    /// Path of the file.
    pub path: PathBuf,
    /// Node name (as written, leading `/` removed) -> flat parameters.
    pub nodes: BTreeMap<String, BTreeMap<String, ParamValue>>,
}

impl ParamFile {
    /// Read and parse a parameter file.
    pub fn load(path: &Path) -> Result<Self, ParamError> {
        let text = crate::input::read_text(path).map_err(|e| {
            let origin = Origin::File { path: path.to_path_buf(), node: "-".into() };
            ParamError::new(origin, "", ParamErrorKind::Io(e.to_string()))
        })?;
        Self::from_yaml_str(&text, path)
    }

    /// Parse parameter-file text; `path` names it in errors.
    pub fn from_yaml_str(text: &str, path: &Path) -> Result<Self, ParamError> {
        let err = |node: &str, key: &str, kind| {
            ParamError::new(Origin::File { path: path.to_path_buf(), node: node.to_string() }, key, kind)
        };
        let doc: serde_yaml::Value = crate::input::parse_yaml(text)
            .map_err(|e| err("-", "", ParamErrorKind::Format(format!("not valid YAML: {e}"))))?;
        let top = doc.as_mapping().ok_or_else(|| {
            err("-", "", ParamErrorKind::Format("expected a map of node names to `ros__parameters`".into()))
        })?;
        let mut nodes = BTreeMap::new();
        for (name, section) in top {
            let name = name
                .as_str()
                .ok_or_else(|| err("-", "", ParamErrorKind::Format(format!("node name {name:?} is not a string"))))?;
            let node = name.trim_start_matches('/').to_string();
            let node = if name == "/**" { "/**".to_string() } else { node };
            let params = section.as_mapping().and_then(|m| m.get("ros__parameters")).ok_or_else(|| {
                err(&node, "", ParamErrorKind::Format("expected a `ros__parameters:` map under the node name".into()))
            })?;
            if section.as_mapping().map_or(0, |m| m.len()) != 1 {
                return Err(err(
                    &node,
                    "",
                    ParamErrorKind::Format("only `ros__parameters` may sit under a node name".into()),
                ));
            }
            let mut flat = BTreeMap::new();
            flatten(params, "", &mut flat).map_err(|(key, kind)| err(&node, &key, kind))?;
            nodes.insert(node, flat);
        }
        Ok(Self { path: path.to_path_buf(), nodes })
    }

    /// The parameters of `node`: its own section over the `/**` wildcard section.
    pub fn node(&self, node: &str) -> Result<ParamMap, ParamError> {
        let node = node.trim_start_matches('/');
        let own = self.nodes.get(node);
        let wild = self.nodes.get("/**");
        if own.is_none() && wild.is_none() {
            return Err(ParamError::new(
                Origin::File { path: self.path.clone(), node: node.to_string() },
                "",
                ParamErrorKind::NoNode {
                    node: node.to_string(),
                    found: self.nodes.keys().cloned().collect::<Vec<_>>().join(", "),
                },
            ));
        }
        let mut values = wild.cloned().unwrap_or_default();
        values.extend(own.cloned().unwrap_or_default());
        Ok(ParamMap { origin: Origin::File { path: self.path.clone(), node: node.to_string() }, values })
    }

    /// The single node section of a file that has exactly one (besides `/**`).
    pub fn only_node(&self) -> Result<(String, ParamMap), ParamError> {
        let named: Vec<&String> = self.nodes.keys().filter(|k| *k != "/**").collect();
        match named.as_slice() {
            [one] => Ok(((*one).clone(), self.node(one)?)),
            _ => Err(ParamError::new(
                Origin::File { path: self.path.clone(), node: "-".into() },
                "",
                ParamErrorKind::Format(format!(
                    "expected exactly one node section, found {}",
                    if named.is_empty() {
                        "none".to_string()
                    } else {
                        named.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")
                    }
                )),
            )),
        }
    }
}

fn flatten(
    v: &serde_yaml::Value,
    prefix: &str,
    out: &mut BTreeMap<String, ParamValue>,
) -> Result<(), (String, ParamErrorKind)> {
    match v {
        serde_yaml::Value::Mapping(m) => {
            for (k, child) in m {
                let k = match k {
                    serde_yaml::Value::String(s) => s.clone(),
                    serde_yaml::Value::Number(n) => n.to_string(),
                    serde_yaml::Value::Bool(b) => b.to_string(),
                    other => {
                        return Err((
                            prefix.to_string(),
                            ParamErrorKind::Format(format!("key {other:?} is not a string")),
                        ))
                    }
                };
                let key = if prefix.is_empty() { k } else { format!("{prefix}.{k}") };
                flatten(child, &key, out)?;
            }
            Ok(())
        }
        other => {
            let value =
                ParamValue::from_yaml(other).map_err(|what| (prefix.to_string(), ParamErrorKind::Format(what)))?;
            out.insert(prefix.to_string(), value);
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_a_file_that_reads_back_the_same() {
        let text = "n:\n  ros__parameters:\n    ku: 40.0\n    small: 1.0e-5\n    fls:\n      e:\n        terms: [NL, ZR]\n        NL: {shape: gaussian, mean: [-1.0, -0.9]}\n      t_norm: min\n    kind: it2flc\n";
        let m = ParamMap::from_yaml_str(text, Path::new("t.yaml"), "n").unwrap();
        let back = ParamMap::from_yaml_str(&m.to_yaml("n"), Path::new("t.yaml"), "n").unwrap();
        assert_eq!(m.values, back.values, "{}", m.to_yaml("n"));
        assert!(m.to_yaml("n").contains("ku: 40.0") && m.to_yaml("n").contains("small: 1.0e-5"));
    }

    #[test]
    fn flattens_nested_maps_and_merges_wildcards() {
        let text = "/**:\n  ros__parameters:\n    use_sim_time: true\n/ctl:\n  ros__parameters:\n    ke: 0.9\n    fls:\n      e:\n        terms: [N, Z]\n        N: {mean: [-1, -0.9]}\n";
        let m = ParamMap::from_yaml_str(text, Path::new("x.yaml"), "ctl").unwrap();
        assert_eq!(m.get("use_sim_time"), Some(&ParamValue::Bool(true)));
        assert_eq!(m.get("ke"), Some(&ParamValue::Double(0.9)));
        assert_eq!(m.get("fls.e.terms"), Some(&ParamValue::StringArray(vec!["N".into(), "Z".into()])));
        assert_eq!(m.get("fls.e.N.mean"), Some(&ParamValue::DoubleArray(vec![-1.0, -0.9])));
    }

    #[test]
    fn errors_name_file_node_and_problem() {
        let e = ParamMap::from_yaml_str("a:\n  ros__parameters: {x: 1}\n", Path::new("f.yaml"), "b").unwrap_err();
        assert_eq!(e.to_string(), "f.yaml (node b): no section for node `b` (the file has: a)");
        let e = ParamMap::from_yaml_str("a:\n  params: {x: 1}\n", Path::new("f.yaml"), "a").unwrap_err();
        assert!(e.to_string().contains("ros__parameters"), "{e}");
        let e = ParamMap::from_yaml_str("a:\n  ros__parameters: {x: [1, a]}\n", Path::new("f.yaml"), "a").unwrap_err();
        assert!(e.to_string().contains("parameter `x`"), "{e}");
    }
}
