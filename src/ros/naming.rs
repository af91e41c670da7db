//! ROS 2 names under the process's `--ros-args`: a namespace (`-r __ns:=/turbine1`) moves every
//! node, topic and service of t2grid - `/turbine1/plant`, `/turbine1/dfig/rsc/error`,
//! `/turbine1/plant/set_breaker` - except the global ones (`/clock`, `/rosout`,
//! `/parameter_events`), as rcl does for a node's relative names; `-r __node:=NAME` renames the
//! node of a one-node process; `-r FROM:=TO` remaps one topic or service (FROM as t2grid names
//! it or as the namespace made it; TO absolute, or relative to the namespace). Set once, before
//! the first node ([`set`]); without it, every name is t2grid's own.

use std::sync::OnceLock;
use thiserror::Error;

/// A `--ros-args` name rule that cannot be applied.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum NamingError {
    /// A namespace or name that ROS 2 does not allow.
    #[error("{what} `{name}`: expected {expected}")]
    BadName {
        /// Which rule.
        what: &'static str,
        /// The name given.
        name: String,
        /// What a valid one looks like.
        expected: &'static str,
    },
    /// [`set`] after names were already in use.
    #[error("the ROS names were set already")]
    AlreadySet,
}

/// The process's name rules.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Naming {
    /// `""` or an absolute namespace without a trailing slash (`/turbine1`).
    namespace: String,
    /// A new name for the process's node, if any.
    node: Option<String>,
    /// Remaps, `(from, to)`, both absolute.
    remaps: Vec<(String, String)>,
}

/// Topics that stay where they are under a namespace.
const GLOBAL: [&str; 3] = ["/clock", "/rosout", "/parameter_events"];

fn valid_token(s: &str) -> bool {
    !s.is_empty()
        && !s.starts_with(|c: char| c.is_ascii_digit())
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn valid_absolute(s: &str) -> bool {
    s.starts_with('/') && (s == "/" || s[1..].split('/').all(valid_token))
}

impl Naming {
    /// Rules from `-r` arguments (`__ns:=/ns`, `__node:=name`, `from:=to`).
    pub fn from_remaps<'a>(rules: impl IntoIterator<Item = (&'a str, &'a str)>) -> Result<Self, NamingError> {
        let mut n = Self::default();
        let mut remaps = Vec::new();
        for (from, to) in rules {
            match from {
                "__ns" => {
                    let ns = if to.starts_with('/') { to.to_string() } else { format!("/{to}") };
                    let ns = ns.trim_end_matches('/').to_string();
                    if !(ns.is_empty() || valid_absolute(&ns)) {
                        let expected = "a namespace like /turbine1 (letters, digits, _ between slashes)";
                        return Err(NamingError::BadName { what: "__ns", name: to.into(), expected });
                    }
                    n.namespace = ns;
                }
                "__node" | "__name" => {
                    if !valid_token(to) {
                        let expected = "a node name (letters, digits, _; not starting with a digit)";
                        return Err(NamingError::BadName { what: "__node", name: to.into(), expected });
                    }
                    n.node = Some(to.to_string());
                }
                _ => remaps.push((from.to_string(), to.to_string())),
            }
        }
        for (from, to) in remaps {
            let absolute = |s: &str| if s.starts_with('/') { s.to_string() } else { format!("{}/{s}", n.namespace) };
            let (from, to) = (absolute(&from), absolute(&to));
            for (what, name) in [("remap source", &from), ("remap target", &to)] {
                if !valid_absolute(name) {
                    return Err(NamingError::BadName { what, name: name.clone(), expected: "a topic or service name" });
                }
            }
            n.remaps.push((from, to));
        }
        Ok(n)
    }

    /// The namespace (`""` without one).
    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    /// True when a node rename was asked for.
    pub fn renames_node(&self) -> bool {
        self.node.is_some()
    }

    /// Where t2grid's absolute topic or service name `name` goes.
    pub fn full(&self, name: &str) -> String {
        let moved = if GLOBAL.contains(&name) || self.namespace.is_empty() {
            name.to_string()
        } else {
            format!("{}{name}", self.namespace)
        };
        self.remaps.iter().find(|(from, _)| *from == name || *from == moved).map_or(moved, |(_, to)| to.clone())
    }

    /// A node t2grid calls `name`: its namespace and name.
    pub fn node(&self, name: &str) -> (String, String) {
        let ns = if self.namespace.is_empty() { "/".to_string() } else { self.namespace.clone() };
        (ns, self.node.clone().unwrap_or_else(|| name.to_string()))
    }
}

static NAMING: OnceLock<Naming> = OnceLock::new();

/// Set the process's rules, before the first node is made.
pub fn set(naming: Naming) -> Result<(), NamingError> {
    NAMING.set(naming).map_err(|_| NamingError::AlreadySet)
}

/// The process's rules (t2grid's own names when none were set).
pub fn get() -> &'static Naming {
    NAMING.get_or_init(Naming::default)
}

/// `(namespace, base)` of t2grid's topic `namespace/base` under the process's rules, as
/// `ros2_client::Name::new` takes them.
pub fn topic(namespace: &str, base: &str) -> (String, String) {
    let name = if namespace == "/" { format!("/{base}") } else { format!("{namespace}/{base}") };
    split(&get().full(&name))
}

/// The `NodeName` of the node t2grid calls `name`, under the process's rules.
pub fn node_name(name: &str) -> Result<ros2_client::NodeName, String> {
    let (ns, base) = get().node(name);
    ros2_client::NodeName::new(&ns, &base).map_err(|e| format!("node name {ns}/{base}: {e:?}"))
}

/// `(namespace, base)` of an absolute name.
pub fn split(name: &str) -> (String, String) {
    match name.rsplit_once('/') {
        Some(("", base)) => ("/".into(), base.into()),
        Some((ns, base)) => (ns.into(), base.into()),
        None => ("/".into(), name.into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_namespace_moves_every_name_but_the_global_ones_and_remaps_win() {
        let n = Naming::from_remaps([("__ns", "/turbine1"), ("/dfig/state", "/t1_state"), ("wind", "/gusts")]).unwrap();
        assert_eq!(n.full("/dfig/rsc/error"), "/turbine1/dfig/rsc/error");
        assert_eq!(n.full("/plant/set_breaker"), "/turbine1/plant/set_breaker");
        assert_eq!(n.full("/clock"), "/clock");
        assert_eq!(n.full("/dfig/state"), "/t1_state");
        assert_eq!(n.full("/turbine1/wind"), "/gusts");
        assert_eq!(n.node("plant"), ("/turbine1".into(), "plant".into()));
        assert_eq!(split("/turbine1/dfig/state"), ("/turbine1/dfig".into(), "state".into()));
        assert_eq!(split("/clock"), ("/".into(), "clock".into()));
        let plain = Naming::default();
        assert_eq!(plain.full("/dfig/state"), "/dfig/state");
        assert_eq!(plain.node("plant"), ("/".into(), "plant".into()));
        assert!(Naming::from_remaps([("__ns", "/bad name")]).is_err());
        assert!(Naming::from_remaps([("__node", "9lives")]).is_err());
    }
}
