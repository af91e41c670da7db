//! Tuning (THESIS.md §3.6): a genetic algorithm ([`ga`]) over a chosen set of controller
//! parameters ([`Gene`]), the fitness being the integral square error of the rotor-current
//! errors over a window of a scenario run on the full nonlinear plant; a run that fails
//! (diverges, trips) scores [`ga::WORST_FITNESS`] instead of stopping the search.
//!
//! A tuning config (YAML, `params/tune/*.yaml`):
//! ```yaml
//! controller: params/controllers/ch3_rt_it2flc.yaml   # the file tuned (its one node)
//! scenario: ch3_three_phase_fault                     # a name or a path
//! window_s: [1.0, 1.6]                                # ISE window (default: the whole run)
//! genes:
//!   - {name: ku, min: 20.0, max: 80.0}                # any double parameter
//!   - {name: fls.e.PS.centre, min: 0.1, max: 0.6, mirror: fls.e.NS.centre}
//!   - {name: fls.u.ZR.fou, min: 0.0, max: 0.1}        # FOU half-width of an uncertain mean
//! ga: {population: 20, subpopulations: 2, generations: 100, seed: 1}   # Table 3.2 defaults
//! ```
//! `fitness: {model: linear, step_pu: 0.2, duration_s: 0.3}` instead scores the ISE of a rotor
//! current step on the linearized inverter model the thesis tuned on: the decoupled rotor
//! circuit `v = R_r i + (sigma L_r / w_b) di/dt` per axis (the machine of the scenario's system),
//! sampled at its control period with a zero-order hold.
//!
//! `NAME.centre` moves a Gaussian MF's mean (both ends of an uncertain mean, keeping its FOU);
//! `NAME.fou` sets an uncertain mean's half-width around its centre; `mirror` applies the
//! negated value to a second parameter (symmetric sets stay symmetric).

pub mod ga;
pub mod sweep;

use crate::control::DqController;
use crate::params::{ParamError, ParamFile, ParamMap, ParamValue};
use crate::scenario::Scenario;
use crate::sim::{self, System};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use thiserror::Error;

pub use ga::{GaError, GaResult, GaSettings, GenerationStats};

/// A problem with a tuning config.
#[derive(Debug, Error)]
pub enum TuneError {
    /// The config file.
    #[error("{path}: {message}")]
    Config {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The controller file.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// The GA settings.
    #[error(transparent)]
    Ga(#[from] GaError),
    /// The run before tuning failed (the starting controller must run).
    #[error("the starting controller's run failed: {0}")]
    Baseline(String),
}

/// One tuned parameter and its bounds.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gene {
    /// Parameter name, or `MF.centre` / `MF.fou` of a Gaussian MF (`fls.e.PS.centre`).
    pub name: String,
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
    /// A parameter that takes the negated value.
    #[serde(default)]
    pub mirror: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct GaConfig {
    population: Option<usize>,
    subpopulations: Option<usize>,
    generations: Option<usize>,
    elite: Option<usize>,
    crossover_fraction: Option<f64>,
    migration_interval: Option<usize>,
    migration_fraction: Option<f64>,
    seed: Option<u64>,
}

/// What the GA minimizes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fitness {
    /// The ISE over `window_s` of the scenario on the full nonlinear plant (the default).
    Scenario,
    /// The ISE of a rotor-current step on the linearized inverter model.
    Linear {
        /// Reference step on both axes [pu].
        step_pu: f64,
        /// Length of the response scored [s].
        duration_s: f64,
    },
}

/// `fitness: {model: scenario}` or `{model: linear, step_pu: 0.2, duration_s: 0.3}`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct FitnessConfig {
    model: String,
    #[serde(default)]
    step_pu: Option<f64>,
    #[serde(default)]
    duration_s: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConfigFile {
    controller: PathBuf,
    scenario: String,
    #[serde(default)]
    window_s: Option<[f64; 2]>,
    #[serde(default)]
    fitness: Option<FitnessConfig>,
    genes: Vec<Gene>,
    #[serde(default)]
    ga: GaConfig,
}

/// A tuning problem, read and checked.
#[derive(Debug, Clone)]
pub struct TuneConfig {
    /// The controller's node name and parameters (the starting point).
    pub node: String,
    /// Its parameters.
    pub params: ParamMap,
    /// The controller file.
    pub controller: PathBuf,
    /// The scenario.
    pub scenario: Scenario,
    /// Its system.
    pub system: System,
    /// ISE window [s].
    pub window_s: [f64; 2],
    /// The genes.
    pub genes: Vec<Gene>,
    /// GA settings.
    pub ga: GaSettings,
    /// What is minimized.
    pub fitness: Fitness,
}

impl TuneConfig {
    /// Read a config; a scenario by name is found under the share root (crate::share).
    pub fn load(path: &Path) -> Result<Self, TuneError> {
        let err = |message: String| TuneError::Config { path: path.display().to_string(), message };
        let text = crate::input::read_text(path).map_err(|e| err(e.to_string()))?;
        let c: ConfigFile = crate::input::parse_yaml(&text).map_err(err)?;
        let root = crate::share::root().map_err(|e| err(e.to_string()))?;
        let (scenario, _) = Scenario::load(&c.scenario, root).map_err(|e| err(e.to_string()))?;
        let system = System::of_scenario(&scenario, root)?;
        let (node, params) = ParamFile::load(&c.controller)?.only_node()?;
        let window_s = ise_window(c.window_s, &scenario).map_err(err)?;
        if c.genes.is_empty() {
            return Err(err("no genes: list the parameters to tune under `genes`".into()));
        }
        for g in &c.genes {
            if !(g.min.is_finite() && g.max.is_finite() && g.min <= g.max) {
                return Err(err(format!("gene {}: min {} / max {} is not an interval", g.name, g.min, g.max)));
            }
            // Every gene must apply to the starting file.
            apply(&params, std::slice::from_ref(g), &[(g.min + g.max) / 2.0]).map_err(&err)?;
        }
        let d = GaSettings::default();
        let g = c.ga;
        let ga = GaSettings {
            population: g.population.unwrap_or(d.population),
            subpopulations: g.subpopulations.unwrap_or(d.subpopulations),
            generations: g.generations.unwrap_or(d.generations),
            elite: g.elite.unwrap_or(d.elite),
            crossover_fraction: g.crossover_fraction.unwrap_or(d.crossover_fraction),
            migration_interval: g.migration_interval.unwrap_or(d.migration_interval),
            migration_fraction: g.migration_fraction.unwrap_or(d.migration_fraction),
            seed: g.seed.unwrap_or(d.seed),
        };
        let fitness = match c.fitness {
            None => Fitness::Scenario,
            Some(f) => match (f.model.as_str(), f.step_pu, f.duration_s) {
                ("scenario", None, None) => Fitness::Scenario,
                ("linear", step, duration) => {
                    Fitness::Linear { step_pu: step.unwrap_or(0.2), duration_s: duration.unwrap_or(0.3) }
                }
                _ => {
                    return Err(err(format!(
                        "fitness model `{}`: expected `scenario` or `linear` (with step_pu, duration_s)",
                        f.model
                    )))
                }
            },
        };
        if let Fitness::Linear { step_pu, duration_s } = fitness {
            if !(step_pu.is_finite() && step_pu != 0.0 && duration_s > 0.0 && duration_s.is_finite()) {
                return Err(err(format!("fitness linear: step_pu {step_pu} / duration_s {duration_s}: expected a non-zero step and a positive time")));
            }
        }
        Ok(Self { node, params, controller: c.controller, scenario, system, window_s, genes: c.genes, ga, fitness })
    }

    /// The bounds of the genes.
    pub fn bounds(&self) -> Vec<(f64, f64)> {
        self.genes.iter().map(|g| (g.min, g.max)).collect()
    }

    /// The starting file's gene values (clamped to the bounds).
    pub fn start(&self) -> Vec<f64> {
        self.genes.iter().map(|g| read(&self.params, &g.name).unwrap_or(g.min).clamp(g.min, g.max)).collect()
    }

    /// The ISE of the controller with these gene values: `None` when they make an invalid
    /// controller or the run fails.
    pub fn ise(&self, genes: &[f64]) -> Option<f64> {
        let map = apply(&self.params, &self.genes, genes).ok()?;
        let mut c = DqController::from_params(map).ok()?;
        if let Fitness::Linear { step_pu, duration_s } = self.fitness {
            return self.linear_ise(&mut c, step_pu, duration_s);
        }
        let mut scenario = self.scenario.clone();
        scenario.duration_s = self.window_s[1];
        scenario.events.retain(|e| e.at_s <= self.window_s[1]);
        let trace = sim::run(&self.system, &scenario, &mut c, |_| {}).ok()?;
        Some(window_ise(&trace, self.window_s))
    }

    /// The step response of the linearized rotor current loop (see the module docs).
    fn linear_ise(&self, c: &mut DqController, step_pu: f64, duration_s: f64) -> Option<f64> {
        use crate::control::{Controller, Dq};
        let m = self.system.dfig().ok()?.machine_pu;
        let w_b = std::f64::consts::TAU * self.system.dfig().ok()?.frequency_hz;
        let (ls, lr) = (m.lls + m.lm, m.llr + m.lm);
        let sigma_lr = (1.0 - m.lm * m.lm / (ls * lr)) * lr;
        let dt = self.system.config.control_period_s;
        // Exact discretization of di/dt = (w_b / sigma L_r)(v - R_r i) over one sample.
        let a = (-m.rr * w_b / sigma_lr * dt).exp();
        let b = (1.0 - a) / m.rr;
        c.initialize(Dq::default());
        let (mut i, mut ise) = (Dq::default(), 0.0);
        for _ in 0..(duration_s / dt).round() as usize {
            let e = Dq { d: step_pu - i.d, q: step_pu - i.q };
            ise += (e.d * e.d + e.q * e.q) * dt;
            let v = c.step(e, dt).ok()?;
            i = Dq { d: a * i.d + b * v.d, q: a * i.q + b * v.q };
            if !(i.d.is_finite() && i.q.is_finite()) || i.d.abs() > 1e6 {
                return None;
            }
        }
        Some(ise)
    }

    /// The parameters with these gene values.
    pub fn params_with(&self, genes: &[f64]) -> Result<ParamMap, String> {
        apply(&self.params, &self.genes, genes)
    }
}

/// The ISE window a config gives, checked against its scenario (default: the whole run).
fn ise_window(window_s: Option<[f64; 2]>, scenario: &Scenario) -> Result<[f64; 2], String> {
    let w = window_s.unwrap_or([0.0, scenario.duration_s]);
    if w[0] >= 0.0 && w[0] < w[1] && w[1] <= scenario.duration_s {
        Ok(w)
    } else {
        Err(format!("window_s = {w:?}: expected [start, end] within the scenario's {} s", scenario.duration_s))
    }
}

/// ISE of the rotor-current errors over `[t0, t1]` from a DFIG run's trace [pu^2 s] (0 without
/// a DFIG).
pub fn window_ise(trace: &sim::Trace, [t0, t1]: [f64; 2]) -> f64 {
    let rows = trace.dfig_rows().unwrap_or_default();
    let dt = if rows.len() > 1 { rows[1].t_s - rows[0].t_s } else { 0.0 };
    rows.iter()
        .filter(|r| r.t_s > t0 && r.t_s <= t1 + 1e-12)
        .map(|r| (r.error_d * r.error_d + r.error_q * r.error_q) * dt)
        .sum()
}

/// The value a gene has in `params`.
fn read(params: &ParamMap, name: &str) -> Option<f64> {
    if let Some(mf) = name.strip_suffix(".centre") {
        let v = params.get(&format!("{mf}.mean"))?;
        return v.as_f64().or_else(|| v.as_f64_array().filter(|a| a.len() == 2).map(|a| (a[0] + a[1]) / 2.0));
    }
    if let Some(mf) = name.strip_suffix(".fou") {
        let a = params.get(&format!("{mf}.mean"))?.as_f64_array()?;
        return (a.len() == 2).then(|| (a[1] - a[0]) / 2.0);
    }
    params.get(name)?.as_f64()
}

/// `params` with each gene's value written (and its mirror's negation); an error names a gene
/// that does not apply.
fn apply(params: &ParamMap, genes: &[Gene], values: &[f64]) -> Result<ParamMap, String> {
    let mut m = params.clone();
    for (g, &v) in genes.iter().zip(values) {
        set(&mut m, &g.name, v)?;
        if let Some(mirror) = &g.mirror {
            set(&mut m, mirror, -v)?;
        }
    }
    Ok(m)
}

fn set(m: &mut ParamMap, name: &str, v: f64) -> Result<(), String> {
    let missing = || format!("gene {name}: the controller file has no such parameter");
    if let Some(mf) = name.strip_suffix(".centre") {
        let key = format!("{mf}.mean");
        let value = match m.get(&key).ok_or_else(missing)? {
            ParamValue::DoubleArray(a) if a.len() == 2 => {
                let h = (a[1] - a[0]) / 2.0;
                ParamValue::DoubleArray(vec![v - h, v + h])
            }
            ParamValue::Double(_) | ParamValue::Integer(_) => ParamValue::Double(v),
            other => return Err(format!("gene {name}: {key} = {other} is not a Gaussian mean")),
        };
        m.set(key, value);
    } else if let Some(mf) = name.strip_suffix(".fou") {
        let key = format!("{mf}.mean");
        let a =
            m.get(&key).and_then(ParamValue::as_f64_array).filter(|a| a.len() == 2).ok_or_else(|| {
                format!("gene {name}: {key} must be an uncertain mean [m1, m2] (a type-2 Gaussian MF)")
            })?;
        let c = (a[0] + a[1]) / 2.0;
        m.set(key, ParamValue::DoubleArray(vec![c - v.abs(), c + v.abs()]));
    } else {
        match m.get(name).ok_or_else(missing)? {
            ParamValue::Double(_) | ParamValue::Integer(_) => m.set(name, ParamValue::Double(v)),
            other => return Err(format!("gene {name}: {other} is not a number")),
        }
    }
    Ok(())
}

/// Minimize the ISE of `config`, the starting file's genes among the first generation;
/// `progress` sees each generation.
pub fn tune(config: &TuneConfig, progress: impl FnMut(&GenerationStats)) -> Result<GaResult, TuneError> {
    let f = |x: &[f64]| config.ise(x).unwrap_or(ga::WORST_FITNESS);
    Ok(ga::minimize_from(f, &config.bounds(), Some(&config.start()), &config.ga, progress)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_keeps_the_fou_and_mirror_negates() {
        let mut m = ParamMap::new(Default::default());
        m.set("fls.e.PS.mean", ParamValue::DoubleArray(vec![0.29, 0.37]));
        m.set("fls.e.NS.mean", ParamValue::DoubleArray(vec![-0.37, -0.29]));
        let g = Gene { name: "fls.e.PS.centre".into(), min: 0.0, max: 1.0, mirror: Some("fls.e.NS.centre".into()) };
        let out = apply(&m, &[g], &[0.5]).unwrap();
        let a = out.get("fls.e.PS.mean").unwrap().as_f64_array().unwrap();
        let b = out.get("fls.e.NS.mean").unwrap().as_f64_array().unwrap();
        assert!((a[0] - 0.46).abs() < 1e-12 && (a[1] - 0.54).abs() < 1e-12, "{a:?}");
        assert!((b[0] + 0.54).abs() < 1e-12 && (b[1] + 0.46).abs() < 1e-12, "{b:?}");
        assert!(apply(&m, &[Gene { name: "kx".into(), min: 0.0, max: 1.0, mirror: None }], &[0.1]).is_err());
    }
}
