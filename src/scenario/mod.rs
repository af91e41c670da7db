//! Scenario files (`params/scenarios/NAME.yaml`, DESIGN.md §7): a system, a duration and timed
//! events. The same file drives `t2grid sim` and (with the ROS 2 issue) the scenario node.
//!
//! ```yaml
//! name: ch3_three_phase_fault
//! description: three-phase short circuit at the DFIG terminals for 0.08 s (THESIS.md 3.7.4)
//! system: smib
//! duration_s: 3.0
//! events:
//!   - {at_s: 1.0, fault: fault_3ph, on: true}
//!   - {at_s: 1.08, fault: fault_3ph, on: false}
//!   - {at_s: 2.0, wind_m_s: 10.0}
//!   - {at_s: 2.0, grid_voltage_pu: 0.85}
//!   - {at_s: 2.0, q_ref_pu: 0.1}
//! ```

use crate::plant::switches::SwitchKind;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A scenario file could not be used.
#[derive(Debug, Error)]
#[error("scenario {path}: {message}")]
pub struct ScenarioError {
    /// The file.
    pub path: String,
    /// What is wrong.
    pub message: String,
}

/// One timed event.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged, deny_unknown_fields)]
pub enum Action {
    /// Apply (`on: true`) or clear a fault switch of the system.
    Fault {
        /// Fault switch name (`fault_3ph`, `fault_slg`).
        fault: String,
        /// Applied or cleared.
        on: bool,
    },
    /// Open (`closed: false`) or close a breaker of the system (`load_breaker`).
    Breaker {
        /// Breaker name.
        breaker: String,
        /// Closed or open.
        closed: bool,
    },
    /// Step the wind speed [m/s].
    Wind {
        /// New wind speed [m/s].
        wind_m_s: f64,
    },
    /// Scale the grid's EMF (a remote sag: 0.85 for 0.15 pu).
    GridVoltage {
        /// EMF scale [pu].
        grid_voltage_pu: f64,
    },
    /// Change the reactive power reference [pu, generated].
    ReactivePower {
        /// New reference [pu].
        q_ref_pu: f64,
    },
    /// Step the PV array's irradiance [W/m2].
    Irradiance {
        /// New irradiance [W/m2].
        irradiance_w_m2: f64,
    },
    /// Set any input of the plant by name (`dfig.wind_m_s`, `grid.voltage_pu`: the plant's
    /// inputs are listed when a name is unknown).
    Input {
        /// Input name, `UNIT.NAME`.
        input: String,
        /// New value.
        value: f64,
    },
}

/// What an action does to the plant: operate a named switch, or set a named input. Every way
/// into the plant (scenario events, `/plant/set_breaker`, input topics) resolves to one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target<'a> {
    /// Close (apply) or open (clear) a breaker or fault.
    Switch {
        /// Its name.
        name: &'a str,
        /// Closed (a fault: applied).
        closed: bool,
        /// What the event says it is.
        kind: SwitchKind,
    },
    /// Set an input.
    Input {
        /// `UNIT.NAME`.
        name: &'a str,
        /// The value.
        value: f64,
    },
}

impl Action {
    /// What the action does to the plant.
    pub fn target(&self) -> Target<'_> {
        match self {
            Self::Fault { fault, on } => Target::Switch { name: fault, closed: *on, kind: SwitchKind::Fault },
            Self::Breaker { breaker, closed } => {
                Target::Switch { name: breaker, closed: *closed, kind: SwitchKind::Breaker }
            }
            Self::Wind { wind_m_s } => Target::Input { name: "dfig.wind_m_s", value: *wind_m_s },
            Self::GridVoltage { grid_voltage_pu } => Target::Input { name: "grid.voltage_pu", value: *grid_voltage_pu },
            Self::ReactivePower { q_ref_pu } => Target::Input { name: "dfig.q_ref_pu", value: *q_ref_pu },
            Self::Irradiance { irradiance_w_m2 } => {
                Target::Input { name: "pv.irradiance_w_m2", value: *irradiance_w_m2 }
            }
            Self::Input { input, value } => Target::Input { name: input, value: *value },
        }
    }
}

impl std::fmt::Display for Action {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Fault { fault, on } => write!(f, "{fault} {}", if *on { "applied" } else { "cleared" }),
            Self::Breaker { breaker, closed } => write!(f, "{breaker} {}", if *closed { "closed" } else { "opened" }),
            Self::Wind { wind_m_s } => write!(f, "wind speed {wind_m_s} m/s"),
            Self::GridVoltage { grid_voltage_pu } => write!(f, "grid EMF {grid_voltage_pu} pu"),
            Self::ReactivePower { q_ref_pu } => write!(f, "reactive power reference {q_ref_pu} pu"),
            Self::Irradiance { irradiance_w_m2 } => write!(f, "irradiance {irradiance_w_m2} W/m2"),
            Self::Input { input, value } => write!(f, "{input} = {value}"),
        }
    }
}

/// An event: when and what.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Event {
    /// Simulation time [s].
    pub at_s: f64,
    /// What happens.
    #[serde(flatten)]
    pub action: Action,
}

/// A kind's controller files: one file (a system with one loop), or one per loop by the loop's
/// name (`dfig/rsc: FILE`, `pv/inverter: FILE`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum KindFiles {
    /// The file of the system's one loop.
    One(PathBuf),
    /// A file per loop name.
    PerLoop(std::collections::BTreeMap<String, PathBuf>),
}

/// Controller files per kind, when a scenario uses others than the chapter-3 real-time ones.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ControllerFiles {
    /// PI controller files.
    pub pi: Option<KindFiles>,
    /// Type-1 FLC files.
    pub t1: Option<KindFiles>,
    /// Interval type-2 FLC files.
    pub it2: Option<KindFiles>,
}

impl ControllerFiles {
    /// The file of controller kind `pi`, `t1` or `it2` for loop `loop_name` (`""`: a system's
    /// one loop): the scenario's (its one file serves any loop); for a scenario that names none,
    /// the DFIG's loop gets the chapter-3 real-time one. `None` for a kind or loop the scenario
    /// leaves out (a PV scenario has no type-1 file), or for another kind.
    pub fn loop_file(&self, kind: &str, loop_name: &str) -> Option<PathBuf> {
        let (chosen, stem) = match kind {
            "pi" => (&self.pi, "ch3_rt_pi"),
            "t1" => (&self.t1, "ch3_rt_t1flc"),
            "it2" => (&self.it2, "ch3_rt_it2flc"),
            _ => return None,
        };
        let names_none = self.pi.is_none() && self.t1.is_none() && self.it2.is_none();
        let file = match chosen {
            Some(KindFiles::One(f)) => f.clone(),
            Some(KindFiles::PerLoop(files)) => files.get(loop_name)?.clone(),
            None if names_none && matches!(loop_name, "" | "dfig/rsc") => {
                PathBuf::from(format!("params/controllers/{stem}.yaml"))
            }
            None => return None,
        };
        Some(crate::share::resolve(&file))
    }

    /// The file of kind `kind` of a system with one loop: [`ControllerFiles::loop_file`] where
    /// the scenario names one file for the kind (or none at all).
    pub fn file(&self, kind: &str) -> Option<PathBuf> {
        self.loop_file(kind, "")
    }

    /// The kinds this scenario has files of, in the order pi, t1, it2.
    pub fn kinds(&self) -> Vec<&'static str> {
        let names_none = self.pi.is_none() && self.t1.is_none() && self.it2.is_none();
        [("pi", &self.pi), ("t1", &self.t1), ("it2", &self.it2)]
            .into_iter()
            .filter(|(_, files)| names_none || files.is_some())
            .map(|(k, _)| k)
            .collect()
    }
}

/// A scenario.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name (the file stem by convention).
    pub name: String,
    /// What it reproduces.
    #[serde(default)]
    pub description: String,
    /// System name (`params/systems/NAME.yaml`).
    pub system: String,
    /// Simulated time [s].
    pub duration_s: f64,
    /// Timed events, applied in time order.
    #[serde(default)]
    pub events: Vec<Event>,
    /// The window whose metrics the comparison reports: fault on and clearing times [s].
    #[serde(default)]
    pub disturbance_s: Option<[f64; 2]>,
    /// Controller files per kind (default: params/controllers/ch3_rt_*.yaml).
    #[serde(default)]
    pub controllers: ControllerFiles,
    /// Parameters of the system file this scenario changes (`feeder: {hold_taps: true}`).
    #[serde(default)]
    pub system_params: Option<serde_yaml::Value>,
}

impl Scenario {
    /// Parse and validate scenario text; `path` names it in errors.
    pub fn from_yaml_str(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        let err = |message: String| ScenarioError { path: path.display().to_string(), message };
        crate::input::check_yaml_nesting(text).map_err(|e| err(e.to_string()))?;
        let mut s: Scenario =
            serde_yaml::from_str(text).map_err(|e| err(event_problem(text).unwrap_or(e.to_string())))?;
        if !(s.duration_s.is_finite() && s.duration_s > 0.0) {
            return Err(err(format!("duration_s = {} is invalid; expected a positive time [s]", s.duration_s)));
        }
        if let Some([on, off]) = s.disturbance_s {
            if !(on.is_finite() && off.is_finite() && 0.0 <= on && on <= off && off < s.duration_s) {
                return Err(err(format!(
                    "disturbance_s = [{on}, {off}] is not inside the run; expected [on, off] with 0 <= on <= off < duration_s ({} s)",
                    s.duration_s
                )));
            }
        }
        for (i, e) in s.events.iter().enumerate() {
            if !(e.at_s.is_finite() && e.at_s >= 0.0 && e.at_s <= s.duration_s) {
                return Err(err(format!("event {i}: at_s = {} is outside the run [0, {}] s", e.at_s, s.duration_s)));
            }
            let bad = match &e.action {
                Action::Wind { wind_m_s } => !(wind_m_s.is_finite() && *wind_m_s >= 0.0 && *wind_m_s < 60.0),
                Action::GridVoltage { grid_voltage_pu } => {
                    !(grid_voltage_pu.is_finite() && *grid_voltage_pu >= 0.0 && *grid_voltage_pu < 2.0)
                }
                Action::ReactivePower { q_ref_pu } => !(q_ref_pu.is_finite() && q_ref_pu.abs() <= 1.0),
                Action::Irradiance { irradiance_w_m2 } => !(irradiance_w_m2.is_finite() && *irradiance_w_m2 >= 0.0),
                Action::Input { value, .. } => !value.is_finite(),
                Action::Fault { .. } | Action::Breaker { .. } => false,
            };
            if bad {
                return Err(err(format!(
                    "event {i}: {:?} is out of range (wind 0-60 m/s, grid voltage 0-2 pu, q_ref -1..1 pu)",
                    e.action
                )));
            }
        }
        s.events.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
        Ok(s)
    }

    /// Load a scenario by path, or by name from `params/scenarios/NAME.yaml` under `root`.
    pub fn load(name_or_path: &str, root: &Path) -> Result<(Self, PathBuf), ScenarioError> {
        let as_path = Path::new(name_or_path);
        let path = if as_path.extension().is_some() || as_path.components().count() > 1 {
            as_path.to_path_buf()
        } else {
            root.join("params/scenarios").join(format!("{name_or_path}.yaml"))
        };
        let text = crate::input::read_text(&path).map_err(|e| {
            let known = known_scenarios(root).join(", ");
            ScenarioError { path: path.display().to_string(), message: format!("{e}; known scenarios: {known}") }
        })?;
        Ok((Self::from_yaml_str(&text, &path)?, path))
    }
}

/// The keys of each kind of event, beside `at_s`.
const EVENT_FORMS: [&[&str]; 6] =
    [&["fault", "on"], &["breaker", "closed"], &["wind_m_s"], &["grid_voltage_pu"], &["q_ref_pu"], &["input", "value"]];

/// What is wrong with the first event of `text` that is none of the event forms, said with the
/// valid forms (serde's own message for an untagged enum names none of them).
fn event_problem(text: &str) -> Option<String> {
    let doc: serde_yaml::Value = serde_yaml::from_str(text).ok()?;
    let events = doc.get("events")?.as_sequence()?;
    let forms = EVENT_FORMS.map(|f| f.join(" + ")).join(", ");
    for (i, e) in events.iter().enumerate() {
        let Some(map) = e.as_mapping() else {
            return Some(format!("event {i}: expected a mapping with at_s and one of: {forms}"));
        };
        let mut keys: Vec<&str> = map.keys().filter_map(|k| k.as_str()).filter(|k| *k != "at_s").collect();
        keys.sort_unstable();
        let fits = EVENT_FORMS.iter().any(|f| {
            let mut f = f.to_vec();
            f.sort_unstable();
            f == keys
        });
        if !fits || !map.contains_key("at_s") {
            return Some(format!(
                "event {i}: keys {} are no event; an event has at_s and one of: {forms}",
                keys.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ")
            ));
        }
    }
    None
}

/// Names of the scenario files under `root/params/scenarios`.
pub fn known_scenarios(root: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(root.join("params/scenarios"))
        .map(|d| {
            d.filter_map(|e| e.ok())
                .filter_map(|e| e.path().file_stem().map(|s| s.to_string_lossy().into_owned()))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_events_and_rejects_unknown_keys() {
        let text = "name: x\nsystem: smib\nduration_s: 2\nevents:\n  - {at_s: 1.5, wind_m_s: 10}\n  - {at_s: 1.0, fault: fault_3ph, on: true}\n";
        let s = Scenario::from_yaml_str(text, Path::new("x.yaml")).unwrap();
        assert_eq!(s.events[0].action, Action::Fault { fault: "fault_3ph".into(), on: true });
        assert_eq!(s.events[1].action, Action::Wind { wind_m_s: 10.0 });
        let e = Scenario::from_yaml_str("name: x\nsystem: smib\nduration_s: 2\nsteps: 3\n", Path::new("x.yaml"))
            .unwrap_err();
        assert!(e.to_string().contains("unknown field `steps`"), "{e}");
        let typo = "name: x\nsystem: smib\nduration_s: 2\nevents:\n  - {at_s: 1.0, fualt: fault_3ph, on: true}\n";
        let e = Scenario::from_yaml_str(typo, Path::new("x.yaml")).unwrap_err().to_string();
        assert!(
            e.contains("event 0: keys `fualt`, `on` are no event") && e.contains("fault + on, breaker + closed"),
            "{e}"
        );
        let e = Scenario::from_yaml_str(
            "name: x\nsystem: smib\nduration_s: 2\nevents:\n  - {at_s: 3, wind_m_s: 9}\n",
            Path::new("x.yaml"),
        )
        .unwrap_err();
        assert!(e.to_string().contains("outside the run"), "{e}");
        let e = Scenario::from_yaml_str(
            "name: x\nsystem: smib\nduration_s: 2\nevents:\n  - {at_s: 1, wind: 9}\n",
            Path::new("x.yaml"),
        )
        .unwrap_err();
        assert!(e.to_string().contains("x.yaml"), "{e}");
    }
}
