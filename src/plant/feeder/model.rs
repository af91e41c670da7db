//! The IEEE 34-bus feeder as typed data, in SI units, from the OpenDSS model (Mod2: each
//! distributed load at a mid-segment bus) read at run time from data/ieee34/opendss_34bus.
//! [`super::circuit`] turns it into circuit elements (THESIS.md chapter 4).

use super::dss::{matrix, DssCircuit, DssError, DssObject};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Metres per 1000 ft and per mile.
const M_PER_KFT: f64 = 304.8;
const M_PER_MILE: f64 = 1609.344;

/// A problem with the feeder data.
#[derive(Debug, Error)]
pub enum FeederError {
    /// The script could not be read.
    #[error(transparent)]
    Dss(#[from] DssError),
    /// An object lacks a property or has a bad one.
    #[error("{file}:{line}: {class}.{name}: {message}")]
    Bad {
        /// File.
        file: PathBuf,
        /// Line.
        line: usize,
        /// Class.
        class: String,
        /// Name.
        name: String,
        /// What is wrong.
        message: String,
    },
}

fn bad(o: &DssObject, message: String) -> FeederError {
    FeederError::Bad {
        file: o.origin.0.clone(),
        line: o.origin.1,
        class: o.class.clone(),
        name: o.name.clone(),
        message,
    }
}

fn num(o: &DssObject, key: &str) -> Result<f64, FeederError> {
    let v = o.props.get(key).ok_or_else(|| bad(o, format!("no `{key}`")))?;
    v.trim().parse().map_err(|_| bad(o, format!("`{key}={v}`: expected a number")))
}

fn num_or(o: &DssObject, key: &str, default: f64) -> Result<f64, FeederError> {
    if o.props.contains_key(key) {
        num(o, key)
    } else {
        Ok(default)
    }
}

/// The properties t2grid applies, by class (a transformer's per-winding ones as `wdgN.key`):
/// any other is refused rather than ignored, so that a script never means more than the model
/// does. `phases` and `nphases` are implied by the terminals and the matrices; a load's shapes
/// (`daily`, `yearly`, `duty`) and a transformer's `bank` label have no effect on the snapshot
/// solution the feeder starts from.
const APPLIED: [(&str, &[&str]); 7] = [
    ("circuit", &["basekv", "pu", "angle", "mvasc3"]),
    ("line", &["bus1", "bus2", "length", "linecode", "phases", "units"]),
    ("linecode", &["nphases", "units", "rmatrix", "xmatrix", "cmatrix", "basefreq"]),
    (
        "load",
        &[
            "bus1", "phases", "conn", "model", "kv", "kw", "kvar", "vlowpu", "vminpu", "vmaxpu", "daily", "yearly",
            "duty",
        ],
    ),
    ("capacitor", &["bus1", "phases", "kv", "kvar"]),
    ("transformer", &["phases", "windings", "buses", "conns", "kvs", "kvas", "xhl", "bank", "ppm"]),
    ("regcontrol", &["transformer", "winding", "vreg", "band", "ptratio", "ctprim", "r", "x", "delay"]),
];

/// Values of applied properties the model supports only in one setting.
const FIXED: [(&str, &str, f64, &str); 4] = [
    ("linecode", "basefreq", 60.0, "line codes are read at 60 Hz"),
    ("transformer", "windings", 2.0, "transformers have two windings"),
    ("transformer", "ppm", 0.0, "no anti-floating shunt is modelled"),
    ("regcontrol", "winding", 2.0, "a regulator watches its transformer's second winding"),
];

/// Refuse an object or property of `c` the model would not apply.
fn check_applied(c: &DssCircuit) -> Result<(), FeederError> {
    for o in &c.objects {
        let Some((_, keys)) = APPLIED.iter().find(|(class, _)| *class == o.class) else {
            let classes: Vec<&str> = APPLIED.iter().map(|(c, _)| *c).collect();
            return Err(bad(
                o,
                format!("class `{}` is not modelled; expected one of: {}", o.class, classes.join(", ")),
            ));
        };
        for (key, value) in &o.props {
            let base = key.split_once('.').filter(|(w, _)| w.starts_with("wdg")).map_or(key.as_str(), |(_, k)| k);
            let winding_key = base != key.as_str();
            let known =
                keys.contains(&base) || (winding_key && ["bus", "conn", "kv", "kva", "%r", "tap"].contains(&base));
            if !known {
                return Err(bad(
                    o,
                    format!("property `{key}={value}` is not applied by t2grid; expected only: {}", keys.join(", ")),
                ));
            }
            if let Some((_, _, want, why)) = FIXED.iter().find(|(c, k, _, _)| *c == o.class && *k == key) {
                if value.trim().parse::<f64>().ok() != Some(*want) {
                    return Err(bad(o, format!("`{key}={value}`: expected {key}={want} ({why})")));
                }
            }
        }
    }
    Ok(())
}

/// A bus and the nodes (phases 1..3) a terminal connects to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Terminal {
    /// Bus name, lowercase.
    pub bus: String,
    /// Phases, 1-based (`[1, 2, 3]` when the script gives none).
    pub phases: Vec<u8>,
}

impl Terminal {
    fn parse(text: &str) -> Self {
        let mut parts = text.trim().split('.');
        let bus = parts.next().unwrap_or("").to_ascii_lowercase();
        let phases: Vec<u8> = parts.filter_map(|p| p.parse().ok()).filter(|p| *p > 0).collect();
        Self { bus, phases: if phases.is_empty() { vec![1, 2, 3] } else { phases } }
    }
}

/// Wye or delta.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Connection {
    /// Wye (line to neutral).
    Wye,
    /// Delta (line to line).
    Delta,
}

fn connection(o: &DssObject, text: Option<&String>) -> Result<Connection, FeederError> {
    match text.map(|s| s.trim().to_ascii_lowercase()).as_deref() {
        None | Some("wye" | "y" | "ln") => Ok(Connection::Wye),
        Some("delta" | "d" | "ll") => Ok(Connection::Delta),
        Some(other) => Err(bad(o, format!("conn={other}: expected wye or delta"))),
    }
}

/// A line section: phase impedance and shunt capacitance matrices of its whole length.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Name.
    pub name: String,
    /// From terminal.
    pub from: Terminal,
    /// To terminal.
    pub to: Terminal,
    /// Length [m].
    pub length_m: f64,
    /// Series resistance [ohm/m], phases x phases.
    pub r_ohm_per_m: Vec<Vec<f64>>,
    /// Series reactance at 60 Hz [ohm/m].
    pub x_ohm_per_m: Vec<Vec<f64>>,
    /// Shunt capacitance [F/m] (Maxwell matrix).
    pub c_f_per_m: Vec<Vec<f64>>,
}

/// How a load's power depends on its voltage (OpenDSS models 1, 2, 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoadModel {
    /// Constant power (1).
    ConstantPq,
    /// Constant impedance (2).
    ConstantZ,
    /// Constant current magnitude (5).
    ConstantI,
}

/// A spot or distributed load.
#[derive(Debug, Clone, PartialEq)]
pub struct Load {
    /// Name.
    pub name: String,
    /// Where.
    pub terminal: Terminal,
    /// Phases of the element (1: single-phase between its nodes).
    pub phases: u8,
    /// Wye or delta.
    pub connection: Connection,
    /// Voltage dependence.
    pub model: LoadModel,
    /// Rated voltage [kV] (line to line for 3-phase and delta, else as given).
    pub kv: f64,
    /// Active power at rated voltage [kW], all phases.
    pub kw: f64,
    /// Reactive power at rated voltage [kvar], all phases.
    pub kvar: f64,
    /// OpenDSS's voltage limits of the model [pu of `kv`]: constant Z below `vlow_pu` (0.5),
    /// interpolated up to `vmin_pu` (0.95), the model itself up to `vmax_pu` (1.05), constant Z
    /// above.
    pub vlow_pu: f64,
    /// Lower limit of the model proper [pu].
    pub vmin_pu: f64,
    /// Upper limit [pu].
    pub vmax_pu: f64,
}

/// A shunt capacitor bank.
#[derive(Debug, Clone, PartialEq)]
pub struct Capacitor {
    /// Name.
    pub name: String,
    /// Where.
    pub terminal: Terminal,
    /// Reactive power at rated voltage [kvar], all phases.
    pub kvar: f64,
    /// Rated voltage [kV line to line].
    pub kv: f64,
}

/// A two-winding transformer (three-phase, or one phase of a regulator bank).
#[derive(Debug, Clone, PartialEq)]
pub struct Transformer {
    /// Name.
    pub name: String,
    /// Phases.
    pub phases: u8,
    /// The two windings: terminal, connection, rated kV (line to line for 3 phases), tap [pu].
    pub windings: [(Terminal, Connection, f64, f64); 2],
    /// Rating [kVA].
    pub kva: f64,
    /// Winding resistances [% on the rating], each.
    pub r_pct: [f64; 2],
    /// Leakage reactance [% on the rating].
    pub x_pct: f64,
}

/// A regulator's control (OpenDSS RegControl, winding 2 side).
#[derive(Debug, Clone, PartialEq)]
pub struct Regulator {
    /// Name.
    pub name: String,
    /// The transformer it taps.
    pub transformer: String,
    /// Band centre [V on the 120 V base].
    pub vreg_v: f64,
    /// Bandwidth [V].
    pub band_v: f64,
    /// PT ratio.
    pub pt_ratio: f64,
    /// CT primary rating [A].
    pub ct_primary_a: f64,
    /// Line-drop compensator R and X [V].
    pub r_v: f64,
    /// X [V].
    pub x_v: f64,
    /// Time delay [s] (OpenDSS default 15 s).
    pub delay_s: f64,
}

/// The feeder.
#[derive(Debug, Clone, PartialEq)]
pub struct FeederData {
    /// Source: base kV (line to line), pu, angle [deg], short-circuit MVA.
    pub source: (f64, f64, f64, f64),
    /// Lines.
    pub lines: Vec<Line>,
    /// Loads.
    pub loads: Vec<Load>,
    /// Capacitors.
    pub capacitors: Vec<Capacitor>,
    /// Transformers, the substation's and the regulators' included.
    pub transformers: Vec<Transformer>,
    /// Regulator controls.
    pub regulators: Vec<Regulator>,
}

fn meters_per_unit(o: &DssObject, units: Option<&String>) -> Result<f64, FeederError> {
    match units.map(|u| u.trim().to_ascii_lowercase()).as_deref() {
        Some("kft") => Ok(M_PER_KFT),
        Some("mi") => Ok(M_PER_MILE),
        Some("ft") => Ok(0.3048),
        Some("km") => Ok(1000.0),
        Some("m") => Ok(1.0),
        Some(u) => Err(bad(o, format!("units={u}: expected kft, mi, ft, km or m"))),
        None => Err(bad(o, "no units".into())),
    }
}

impl FeederData {
    /// Read a run script (e.g. data/ieee34/opendss_34bus/Run_IEEE34Mod2.dss: the model, then its
    /// forced regulator taps) or a model file.
    pub fn load(script: &Path) -> Result<Self, FeederError> {
        let mut c = DssCircuit::default();
        c.read(script)?;
        Self::from_circuit(&c)
    }

    /// Type the objects of a read script.
    pub fn from_circuit(c: &DssCircuit) -> Result<Self, FeederError> {
        check_applied(c)?;
        let circuit = c.of("circuit").next().ok_or_else(|| FeederError::Bad {
            file: PathBuf::new(),
            line: 0,
            class: "circuit".into(),
            name: String::new(),
            message: "no `New object=circuit.NAME`".into(),
        })?;
        let source = (
            num(circuit, "basekv")?,
            num_or(circuit, "pu", 1.0)?,
            num_or(circuit, "angle", 0.0)?,
            num_or(circuit, "mvasc3", 2000.0)?,
        );
        let mut lines = Vec::new();
        for o in c.of("line") {
            let code_name = o.props.get("linecode").ok_or_else(|| bad(o, "no linecode".into()))?;
            let code =
                c.get("linecode", code_name).ok_or_else(|| bad(o, format!("linecode {code_name} is not defined")))?;
            let per_m = meters_per_unit(code, code.props.get("units"))?;
            let length_m = num(o, "length")? * meters_per_unit(o, o.props.get("units"))?;
            let m = |key: &str, scale: f64| -> Result<Vec<Vec<f64>>, FeederError> {
                let text = code.props.get(key).ok_or_else(|| bad(code, format!("no {key}")))?;
                let full = matrix(text).map_err(|e| bad(code, format!("{key}: {e}")))?;
                Ok(full.into_iter().map(|r| r.into_iter().map(|v| v * scale / per_m).collect()).collect())
            };
            lines.push(Line {
                name: o.name.clone(),
                from: Terminal::parse(o.props.get("bus1").ok_or_else(|| bad(o, "no bus1".into()))?),
                to: Terminal::parse(o.props.get("bus2").ok_or_else(|| bad(o, "no bus2".into()))?),
                length_m,
                r_ohm_per_m: m("rmatrix", 1.0)?,
                x_ohm_per_m: m("xmatrix", 1.0)?,
                c_f_per_m: m("cmatrix", 1e-9)?,
            });
        }
        let mut loads = Vec::new();
        for o in c.of("load") {
            let model = match num_or(o, "model", 1.0)? as i64 {
                1 => LoadModel::ConstantPq,
                2 => LoadModel::ConstantZ,
                5 => LoadModel::ConstantI,
                m => return Err(bad(o, format!("model={m}: t2grid reads models 1 (PQ), 2 (Z) and 5 (I)"))),
            };
            loads.push(Load {
                name: o.name.clone(),
                terminal: Terminal::parse(o.props.get("bus1").ok_or_else(|| bad(o, "no bus1".into()))?),
                phases: num_or(o, "phases", 3.0)? as u8,
                connection: connection(o, o.props.get("conn"))?,
                model,
                kv: num(o, "kv")?,
                kw: num(o, "kw")?,
                kvar: num_or(o, "kvar", 0.0)?,
                vlow_pu: num_or(o, "vlowpu", 0.5)?,
                vmin_pu: num_or(o, "vminpu", 0.95)?,
                vmax_pu: num_or(o, "vmaxpu", 1.05)?,
            });
        }
        let capacitors = c
            .of("capacitor")
            .map(|o| {
                Ok(Capacitor {
                    name: o.name.clone(),
                    terminal: Terminal::parse(o.props.get("bus1").ok_or_else(|| bad(o, "no bus1".into()))?),
                    kvar: num(o, "kvar")?,
                    kv: num(o, "kv")?,
                })
            })
            .collect::<Result<Vec<_>, FeederError>>()?;
        let mut transformers = Vec::new();
        for o in c.of("transformer") {
            let list = |key: &str| o.props.get(key).map(|v| v.split_whitespace().map(String::from).collect::<Vec<_>>());
            let (buses, conns, kvs, kvas) = (list("buses"), list("conns"), list("kvs"), list("kvas"));
            let mut windings = Vec::new();
            let mut r_pct = [0.0; 2];
            let mut kva = 0.0;
            for (w, r) in r_pct.iter_mut().enumerate() {
                let key = |k: &str| format!("wdg{}.{k}", w + 1);
                let bus = o.props.get(&key("bus")).cloned().or_else(|| buses.as_ref().and_then(|b| b.get(w).cloned()));
                let conn =
                    o.props.get(&key("conn")).cloned().or_else(|| conns.as_ref().and_then(|b| b.get(w).cloned()));
                let kv_text = o.props.get(&key("kv")).cloned().or_else(|| kvs.as_ref().and_then(|b| b.get(w).cloned()));
                let kva_text =
                    o.props.get(&key("kva")).cloned().or_else(|| kvas.as_ref().and_then(|b| b.get(w).cloned()));
                let bus = bus.ok_or_else(|| bad(o, format!("winding {} has no bus", w + 1)))?;
                let kv: f64 = kv_text
                    .and_then(|v| v.trim().parse().ok())
                    .ok_or_else(|| bad(o, format!("winding {} has no kv", w + 1)))?;
                let tap = o
                    .props
                    .get(&key("tap"))
                    .map_or(Ok(1.0), |v| v.trim().parse().map_err(|_| bad(o, format!("tap={v}"))))?;
                if let Some(k) = kva_text.and_then(|v| v.trim().parse().ok()) {
                    kva = k;
                }
                *r = o.props.get(&key("%r")).and_then(|v| v.trim().parse().ok()).unwrap_or(0.0);
                windings.push((Terminal::parse(&bus), connection(o, conn.as_ref())?, kv, tap));
            }
            if kva <= 0.0 {
                return Err(bad(o, "no kva".into()));
            }
            let [w1, w2]: [(Terminal, Connection, f64, f64); 2] =
                windings.try_into().map_err(|_| bad(o, "expected two windings".into()))?;
            transformers.push(Transformer {
                name: o.name.clone(),
                phases: num_or(o, "phases", 3.0)? as u8,
                windings: [w1, w2],
                kva,
                r_pct,
                x_pct: num(o, "xhl")?,
            });
        }
        let regulators = c
            .of("regcontrol")
            .map(|o| {
                Ok(Regulator {
                    name: o.name.clone(),
                    transformer: o
                        .props
                        .get("transformer")
                        .ok_or_else(|| bad(o, "no transformer".into()))?
                        .to_ascii_lowercase(),
                    vreg_v: num(o, "vreg")?,
                    band_v: num(o, "band")?,
                    pt_ratio: num(o, "ptratio")?,
                    ct_primary_a: num(o, "ctprim")?,
                    r_v: num_or(o, "r", 0.0)?,
                    x_v: num_or(o, "x", 0.0)?,
                    delay_s: num_or(o, "delay", 15.0)?,
                })
            })
            .collect::<Result<Vec<_>, FeederError>>()?;
        Ok(Self { source, lines, loads, capacitors, transformers, regulators })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped script with one more line appended, typed.
    fn with_line(line: &str) -> Result<FeederData, FeederError> {
        let dir = tempfile::tempdir().unwrap();
        let script = dir.path().join("edited.dss");
        let shipped = std::fs::canonicalize("data/ieee34/opendss_34bus/ieee34Mod2.dss").unwrap();
        std::fs::write(&script, format!("Redirect {}\n{line}\n", shipped.display())).unwrap();
        FeederData::load(&script)
    }

    #[test]
    fn a_property_or_class_the_model_does_not_apply_is_refused() {
        assert!(with_line("! nothing").is_ok());
        let e = with_line("Load.S890.enabled=no").unwrap_err().to_string();
        assert!(e.contains("load.s890: property `enabled=no` is not applied"), "{e}");
        let e = with_line("New Generator.g1 bus1=890 kw=100").unwrap_err().to_string();
        assert!(e.contains("class `generator` is not modelled"), "{e}");
        let e = with_line("Linecode.300.basefreq=50").unwrap_err().to_string();
        assert!(e.contains("expected basefreq=60"), "{e}");
    }
}
