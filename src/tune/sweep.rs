//! Robustness sweeps: one scenario run over a grid or a Monte Carlo sample of plant
//! perturbations, for PI, type-1 and type-2, and over the type-2 controller's FOU width
//! (0 = type-1 sets) - the thesis's claim that the type-2 controller keeps working when the
//! plant is not the one it was tuned on, and that the FOU should be neither too wide nor too
//! narrow. Runs are independent: they run in parallel, and a shard (`index % n == i`) is a
//! deterministic part of the whole, so a cluster job array can split a sweep and
//! [`merge`] put the parts together.
//!
//! A sweep config (YAML, `params/sweeps/*.yaml`):
//! ```yaml
//! scenario: ch3_three_phase_fault
//! window_s: [1.15, 1.75]             # ISE window (default: the whole run)
//! controllers: [pi, t1, it2]         # kinds, with the scenario's files (or `{it2: FILE}` ...)
//! samples: {monte_carlo: 40, seed: 1}   # or {grid: true}: every combination of `values`
//! perturb:                           # system parameters: a relative range or listed values
//!   - {name: machine.rs_pu, scale: [0.8, 1.2]}
//!   - {name: grid.short_circuit_ratio, values: [5.0, 10.0, 20.0]}
//! fou_widths: [0.0, 0.02, 0.04, 0.08, 0.16]   # type-2 runs at each FOU half-width (nominal plant)
//! ```

use super::window_ise;
use crate::control::DqController;
use crate::metrics::RunMetrics;
use crate::params::{ParamFile, ParamMap, ParamValue};
use crate::scenario::Scenario;
use crate::sim::{self, System};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A problem with a sweep config or its parts.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct SweepError {
    /// The file.
    pub path: String,
    /// What is wrong.
    pub message: String,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct Perturbation {
    name: String,
    #[serde(default)]
    scale: Option<[f64; 2]>,
    #[serde(default)]
    values: Option<Vec<f64>>,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct Samples {
    #[serde(default)]
    monte_carlo: Option<usize>,
    #[serde(default)]
    grid: bool,
    #[serde(default)]
    seed: u64,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
enum ControllerList {
    Kinds(Vec<String>),
    Files(BTreeMap<String, PathBuf>),
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConfigFile {
    scenario: String,
    #[serde(default)]
    window_s: Option<[f64; 2]>,
    #[serde(default)]
    controllers: Option<ControllerList>,
    #[serde(default)]
    samples: Samples,
    #[serde(default)]
    perturb: Vec<Perturbation>,
    #[serde(default)]
    fou_widths: Vec<f64>,
}

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRun {
    /// Position in the whole sweep (shards split on it).
    pub index: usize,
    /// Controller label (`pi`, `t1`, `it2`, or `it2_fou` for the FOU curve).
    pub controller: String,
    /// FOU half-width applied to the type-2 sets, for the FOU curve.
    pub fou_width: Option<f64>,
    /// System parameter values of this run (empty: nominal).
    pub plant: Vec<(String, f64)>,
}

/// A sweep, read and expanded into its runs.
#[derive(Debug, Clone)]
pub struct Sweep {
    scenario: Scenario,
    window_s: [f64; 2],
    controllers: Vec<(String, ParamMap)>,
    /// Every run, in index order.
    pub runs: Vec<SweepRun>,
    /// The perturbed parameters' names, in column order.
    pub parameters: Vec<String>,
}

/// The metrics of one run (NaN where it failed).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepResult {
    /// The run.
    pub run: SweepRun,
    /// ISE over the window [pu^2 s].
    pub ise: f64,
    /// DC link peak [pu].
    pub dc_link_peak_pu: f64,
    /// Power settling time after the disturbance [s].
    pub power_settling_s: f64,
    /// Rotor current peak [pu].
    pub rotor_current_peak_pu: f64,
    /// Empty, or why the run failed.
    pub failure: String,
}

fn nominal(map: &ParamMap, name: &str) -> Option<f64> {
    map.get(name).and_then(ParamValue::as_f64)
}

impl Sweep {
    /// Read a sweep config and expand it into runs.
    pub fn load(path: &Path) -> Result<Self, SweepError> {
        let err = |message: String| SweepError { path: path.display().to_string(), message };
        let text = crate::input::read_text(path).map_err(|e| err(e.to_string()))?;
        let c: ConfigFile = crate::input::parse_yaml(&text).map_err(err)?;
        let root = crate::share::root().map_err(|e| err(e.to_string()))?;
        let (scenario, _) = Scenario::load(&c.scenario, root).map_err(|e| err(e.to_string()))?;
        let system = System::of_scenario(&scenario, root).map_err(|e| err(e.to_string()))?;
        let window_s = super::ise_window(c.window_s, &scenario).map_err(err)?;
        let default_file = |kind: &str| scenario.controllers.file(kind);
        let chosen: Vec<(String, PathBuf)> = match c.controllers {
            None => {
                scenario.controllers.kinds().iter().filter_map(|k| Some((k.to_string(), default_file(k)?))).collect()
            }
            Some(ControllerList::Kinds(k)) => k
                .iter()
                .map(|k| {
                    default_file(k)
                        .map(|f| (k.clone(), f))
                        .ok_or_else(|| err(format!("controller `{k}`: expected pi, t1 or it2")))
                })
                .collect::<Result<_, _>>()?,
            Some(ControllerList::Files(m)) => m.into_iter().collect(),
        };
        let mut controllers = Vec::new();
        for (label, file) in chosen {
            let (_, map) = ParamFile::load(&file).and_then(|f| f.only_node()).map_err(|e| err(e.to_string()))?;
            controllers.push((label, map));
        }
        // Plant samples.
        let mut parameters = Vec::new();
        let mut axes: Vec<Vec<f64>> = Vec::new();
        let mut ranges: Vec<(f64, f64)> = Vec::new();
        for p in &c.perturb {
            let base = nominal(&system.params, &p.name).ok_or_else(|| {
                err(format!("perturb {}: system `{}` has no such number parameter", p.name, system.name))
            })?;
            match (&p.scale, &p.values) {
                (Some([lo, hi]), None) if lo <= hi => {
                    axes.push(vec![base * lo, base, base * hi]);
                    ranges.push((base * lo, base * hi));
                }
                (None, Some(v)) if !v.is_empty() => {
                    axes.push(v.clone());
                    ranges.push((
                        v.iter().copied().fold(f64::INFINITY, f64::min),
                        v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                    ));
                }
                _ => return Err(err(format!("perturb {}: give `scale: [low, high]` or `values: [...]`", p.name))),
            }
            parameters.push(p.name.clone());
        }
        let plants: Vec<Vec<f64>> = if parameters.is_empty() {
            vec![Vec::new()]
        } else if c.samples.grid {
            axes.iter().fold(vec![Vec::new()], |acc, axis| {
                acc.iter().flat_map(|prefix| axis.iter().map(move |v| [prefix.clone(), vec![*v]].concat())).collect()
            })
        } else {
            let n = c.samples.monte_carlo.unwrap_or(20);
            let mut rng = ChaCha8Rng::seed_from_u64(c.samples.seed);
            (0..n)
                .map(|_| {
                    c.perturb
                        .iter()
                        .zip(&axes)
                        .zip(&ranges)
                        .map(|((p, axis), &(lo, hi))| {
                            if p.values.is_some() {
                                axis[rng.gen_range(0..axis.len())]
                            } else {
                                rng.gen_range(lo..=hi)
                            }
                        })
                        .collect()
                })
                .collect()
        };
        let mut runs = Vec::new();
        for plant in &plants {
            for (label, _) in &controllers {
                let values = parameters.iter().cloned().zip(plant.iter().copied()).collect();
                runs.push(SweepRun { index: runs.len(), controller: label.clone(), fou_width: None, plant: values });
            }
        }
        if !c.fou_widths.is_empty() {
            if !controllers.iter().any(|(l, _)| l == "it2") {
                return Err(err("fou_widths needs an `it2` controller".into()));
            }
            for &w in &c.fou_widths {
                if !(w >= 0.0 && w.is_finite()) {
                    return Err(err(format!("fou_widths: {w} is not a half-width >= 0")));
                }
                runs.push(SweepRun {
                    index: runs.len(),
                    controller: "it2_fou".into(),
                    fou_width: Some(w),
                    plant: Vec::new(),
                });
            }
        }
        Ok(Self { scenario, window_s, controllers, runs, parameters })
    }

    /// Run the runs of shard `i` of `n` (all for `0/1`) in parallel; `done` is called as each ends.
    pub fn run(&self, shard: (usize, usize), done: impl Fn() + Sync) -> Vec<SweepResult> {
        let mine: Vec<&SweepRun> = self.runs.iter().filter(|r| r.index % shard.1 == shard.0).collect();
        let results: Vec<SweepResult> = mine
            .par_iter()
            .map(|r| {
                let out = self.run_one(r);
                done();
                out
            })
            .collect();
        results
    }

    fn run_one(&self, run: &SweepRun) -> SweepResult {
        let failed = |failure: String| SweepResult {
            run: run.clone(),
            ise: f64::NAN,
            dc_link_peak_pu: f64::NAN,
            power_settling_s: f64::NAN,
            rotor_current_peak_pu: f64::NAN,
            failure,
        };
        let label = if run.fou_width.is_some() { "it2" } else { run.controller.as_str() };
        let Some((_, params)) = self.controllers.iter().find(|(l, _)| l == label) else {
            return failed(format!("no controller {label}"));
        };
        let mut params = params.clone();
        if let Some(w) = run.fou_width {
            set_fou(&mut params, w);
        }
        let mut scenario = self.scenario.clone();
        let mut over = serde_yaml::Mapping::new();
        if let Some(serde_yaml::Value::Mapping(m)) = &scenario.system_params {
            over.extend(m.clone());
        }
        for (name, v) in &run.plant {
            over.insert(serde_yaml::Value::String(name.clone()), serde_yaml::Value::from(*v));
        }
        scenario.system_params = Some(serde_yaml::Value::Mapping(over));
        let root = match crate::share::root() {
            Ok(r) => r,
            Err(e) => return failed(e.to_string()),
        };
        let system = match System::of_scenario(&scenario, root) {
            Ok(s) => s,
            Err(e) => return failed(e.to_string()),
        };
        let mut c = match DqController::from_params(params) {
            Ok(c) => c,
            Err(e) => return failed(e.to_string()),
        };
        match sim::run(&system, &scenario, &mut c, |_| {}) {
            Ok(trace) => {
                let [on, off] = scenario.disturbance_s.unwrap_or([0.0, 0.0]);
                let m = RunMetrics::of(&trace, on, off);
                SweepResult {
                    run: run.clone(),
                    ise: window_ise(&trace, self.window_s),
                    dc_link_peak_pu: m.dc_link_peak_pu,
                    power_settling_s: m.power_settling_s.unwrap_or(f64::NAN),
                    rotor_current_peak_pu: m.rotor_current_peak_pu,
                    failure: String::new(),
                }
            }
            Err(e) => failed(e.to_string()),
        }
    }

    /// The CSV header of [`Sweep::write_csv`].
    pub fn header(&self) -> String {
        let mut h = vec!["index".to_string(), "controller".into(), "fou_width".into()];
        h.extend(self.parameters.iter().cloned());
        h.extend(["ise", "dc_link_peak_pu", "power_settling_s", "rotor_current_peak_pu", "failure"].map(String::from));
        h.join(",")
    }

    /// Write results as CSV (sorted by index).
    pub fn write_csv(&self, results: &[SweepResult], mut w: impl Write) -> std::io::Result<()> {
        writeln!(w, "{}", self.header())?;
        let mut sorted: Vec<&SweepResult> = results.iter().collect();
        sorted.sort_by_key(|r| r.run.index);
        for r in sorted {
            let mut cols = vec![
                r.run.index.to_string(),
                r.run.controller.clone(),
                r.run.fou_width.map_or(String::new(), |w| w.to_string()),
            ];
            for p in &self.parameters {
                cols.push(r.run.plant.iter().find(|(n, _)| n == p).map_or(String::new(), |(_, v)| v.to_string()));
            }
            cols.extend([r.ise, r.dc_link_peak_pu, r.power_settling_s, r.rotor_current_peak_pu].map(|x| x.to_string()));
            cols.push(format!("\"{}\"", r.failure.replace('"', "'")));
            writeln!(w, "{}", cols.join(","))?;
        }
        Ok(())
    }
}

/// Set every uncertain Gaussian mean's half-width to `w` around its centre.
fn set_fou(params: &mut ParamMap, w: f64) {
    let keys: Vec<String> = params
        .iter()
        .filter(|(k, v)| k.ends_with(".mean") && v.as_f64_array().is_some_and(|a| a.len() == 2))
        .map(|(k, _)| k.to_string())
        .collect();
    for k in keys {
        if let Some(a) = params.get(&k).and_then(ParamValue::as_f64_array) {
            let c = (a[0] + a[1]) / 2.0;
            params.set(k, ParamValue::DoubleArray(vec![c - w, c + w]));
        }
    }
}

/// Merge shard CSVs (the same header) into one, sorted by index; an error names a file whose
/// header differs.
pub fn merge(parts: &[PathBuf]) -> Result<String, SweepError> {
    let mut header: Option<String> = None;
    let mut rows: Vec<(usize, String)> = Vec::new();
    for p in parts {
        let err = |message: String| SweepError { path: p.display().to_string(), message };
        let text = crate::input::read_text(p).map_err(|e| err(e.to_string()))?;
        let mut lines = text.lines();
        let h = lines.next().ok_or_else(|| err("empty file".into()))?.to_string();
        match &header {
            None => header = Some(h),
            Some(first) if *first != h => return Err(err(format!("header `{h}` differs from `{first}`"))),
            _ => {}
        }
        for l in lines.filter(|l| !l.is_empty()) {
            let i = l.split(',').next().and_then(|x| x.parse().ok()).ok_or_else(|| err(format!("bad row `{l}`")))?;
            rows.push((i, l.to_string()));
        }
    }
    rows.sort_by_key(|r| r.0);
    rows.dedup_by_key(|r| r.0);
    let mut out = header.unwrap_or_default();
    out.push('\n');
    for (_, l) in rows {
        out.push_str(&l);
        out.push('\n');
    }
    Ok(out)
}
