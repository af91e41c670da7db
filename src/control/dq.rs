//! The two-axis controller built from a parameter file, with live parameter updates.

use super::{check_step, ControlError, Controller, ControllerKind, Dq, Flc, FlcGains, Pi, PiGains};
use crate::fuzzy::Fls;
use crate::params::{Origin, ParamError, ParamErrorKind, ParamMap, ParamReader, ParamValue};
use std::path::Path;

/// A validated controller configuration (the parameters of one controller node).
#[derive(Debug, Clone)]
pub enum ControllerConfig {
    /// `controller_type: pi`.
    Pi(PiGains),
    /// `controller_type: t1flc | it2flc`.
    Flc {
        /// Type-1 or interval type-2.
        kind: ControllerKind,
        /// Gains, limits, derivative filter.
        gains: FlcGains,
        /// The fuzzy map.
        fls: Box<Fls>,
    },
}

fn limits(r: &ParamReader<'_>) -> Result<(f64, f64), ParamError> {
    let lo = r.f64_in("output_min_pu", Some(-1.0), -1e6, 1e6)?;
    let hi = r.f64_in("output_max_pu", Some(1.0), -1e6, 1e6)?;
    r.ensure(lo < hi, "output_max_pu", hi, &format!("a value above output_min_pu ({lo})"))?;
    Ok((lo, hi))
}

impl ControllerConfig {
    /// Validate a node's parameters. Every key must be known; the error names the key, the value
    /// and what is allowed.
    pub fn from_params(map: &ParamMap) -> Result<Self, ParamError> {
        Ok(Self::with_declared(map)?.0)
    }

    /// Validate, and return the parameters with every default filled in (what the node declares).
    pub fn with_declared(map: &ParamMap) -> Result<(Self, ParamMap), ParamError> {
        let r = ParamReader::new(map);
        let kind = ControllerKind::from_name(r.choice("controller_type", None, &["pi", "t1flc", "it2flc"])?)
            .unwrap_or(ControllerKind::Pi);
        let config = match kind {
            ControllerKind::Pi => {
                let (output_min_pu, output_max_pu) = limits(&r)?;
                let kp = r.f64_in("kp", None, 0.0, 1e6)?;
                let ti_s = r.f64_in("ti_s", None, 0.0, 1e6)?;
                r.ensure(ti_s > 0.0, "ti_s", ti_s, "a positive integral time constant [s]")?;
                Self::Pi(PiGains { kp, ti_s, output_min_pu, output_max_pu })
            }
            ControllerKind::T1Flc | ControllerKind::It2Flc => {
                let (output_min_pu, output_max_pu) = limits(&r)?;
                let gains = FlcGains {
                    ke: r.f64_in("ke", None, 0.0, 1e6)?,
                    kd: r.f64_in("kd", None, 0.0, 1e6)?,
                    ku: r.f64_in("ku", None, 0.0, 1e6)?,
                    output_min_pu,
                    output_max_pu,
                    derivative_filter_s: r.f64_in("derivative_filter_s", Some(0.0), 0.0, 10.0)?,
                };
                let fls = super::fls_from_params(&r)?;
                if kind == ControllerKind::T1Flc && !fls.is_type1() {
                    return Err(r.error(
                        "controller_type",
                        ParamErrorKind::Invalid(
                            "t1flc needs type-1 sets (lower MF = upper MF, lower_height 1); use it2flc for sets with a FOU"
                                .into(),
                        ),
                    ));
                }
                Self::Flc { kind, gains, fls: Box::new(fls) }
            }
        };
        let declared = r.with_defaults();
        r.finish()?;
        Ok((config, declared))
    }

    /// The control law.
    pub fn kind(&self) -> ControllerKind {
        match self {
            Self::Pi(_) => ControllerKind::Pi,
            Self::Flc { kind, .. } => *kind,
        }
    }
}

#[derive(Debug, Clone)]
enum Axes {
    Pi([Pi; 2]),
    Flc(Box<[Flc; 2]>),
}

/// A controller of one dq loop: one single-axis law per axis, built from parameters.
#[derive(Debug, Clone)]
pub struct DqController {
    params: ParamMap,
    kind: ControllerKind,
    axes: Axes,
}

impl DqController {
    /// Build from a node's parameters.
    pub fn from_params(params: ParamMap) -> Result<Self, ParamError> {
        let (config, params) = ControllerConfig::with_declared(&params)?;
        let kind = config.kind();
        let axes = match config {
            ControllerConfig::Pi(g) => Axes::Pi([Pi::new(g), Pi::new(g)]),
            ControllerConfig::Flc { gains, fls, .. } => {
                Axes::Flc(Box::new([Flc::new(gains, (*fls).clone()), Flc::new(gains, *fls)]))
            }
        };
        Ok(Self { params, kind, axes })
    }

    /// Load the section of `node` from a parameter file.
    pub fn load(path: &Path, node: &str) -> Result<Self, ParamError> {
        Self::from_params(ParamMap::load(path, node)?)
    }

    /// The fuzzy system of a fuzzy controller.
    pub fn fls(&self) -> Option<&Fls> {
        match &self.axes {
            Axes::Flc(a) => Some(a[0].fls()),
            Axes::Pi(_) => None,
        }
    }
}

impl Controller for DqController {
    fn kind(&self) -> ControllerKind {
        self.kind
    }

    fn reset(&mut self) {
        match &mut self.axes {
            Axes::Pi(a) => a.iter_mut().for_each(Pi::reset),
            Axes::Flc(a) => a.iter_mut().for_each(Flc::reset),
        }
    }

    fn initialize(&mut self, output: Dq) {
        self.reset();
        match &mut self.axes {
            Axes::Pi([d, q]) => {
                d.preset(output.d);
                q.preset(output.q);
            }
            Axes::Flc(axes) => {
                let [d, q] = &mut **axes;
                d.preset(output.d);
                q.preset(output.q);
            }
        }
    }

    fn step(&mut self, error: Dq, dt_s: f64) -> Result<Dq, ControlError> {
        check_step(error, dt_s)?;
        Ok(match &mut self.axes {
            Axes::Pi([d, q]) => Dq { d: d.step(error.d, dt_s), q: q.step(error.q, dt_s) },
            Axes::Flc(axes) => {
                let [d, q] = &mut **axes;
                Dq { d: d.step(error.d, dt_s)?, q: q.step(error.q, dt_s)? }
            }
        })
    }

    fn set_parameter(&mut self, name: &str, value: ParamValue) -> Result<(), ParamError> {
        let err = |kind| ParamError::new(Origin::Runtime, name, kind);
        if name == "controller_type" {
            return Err(err(ParamErrorKind::ReadOnly));
        }
        if self.params.get(name).is_none() {
            let known = self.params.iter().map(|(k, _)| k).collect::<Vec<_>>().join(", ");
            return Err(err(ParamErrorKind::Unknown { known }));
        }
        let mut params = self.params.clone();
        params.origin = Origin::Runtime;
        params.set(name, value);
        let config = ControllerConfig::from_params(&params)?;
        params.origin = self.params.origin.clone();
        match (&mut self.axes, config) {
            (Axes::Pi(axes), ControllerConfig::Pi(g)) => axes.iter_mut().for_each(|a| a.gains = g),
            (Axes::Flc(axes), ControllerConfig::Flc { gains, fls, .. }) => {
                for a in axes.iter_mut() {
                    a.gains = gains;
                    a.set_fls((*fls).clone());
                    a.clamp_state();
                }
            }
            _ => return Err(err(ParamErrorKind::ReadOnly)),
        }
        self.params = params;
        Ok(())
    }

    fn parameters(&self) -> &ParamMap {
        &self.params
    }
}
