//! Controllers of the converter loops: the [`Controller`] trait, PI, and the fuzzy controller
//! (type-1 and interval type-2 are one [`Flc`] with different sets).
//!
//! A controller is a pure function of its error history (DESIGN.md §2): the plant computes the
//! errors `reference - measurement` and adds the decoupling terms to the command. A
//! [`DqController`] runs one single-axis law per axis (d and q), as the thesis does, and is
//! built from a ROS 2 parameter file ([`DqController::load`]); every parameter can change while
//! it runs ([`Controller::set_parameter`]).
//!
//! ```
//! use t2grid::control::{Controller, Dq, DqController};
//! let mut c = DqController::load("params/controllers/ch3_rt_it2flc.yaml".as_ref(), "dfig_rsc_controller").unwrap();
//! let u = c.step(Dq { d: 0.1, q: -0.05 }, 100e-6).unwrap();
//! assert!(u.d > 0.0 && u.q < 0.0);
//! ```

mod dq;
mod flc;
mod fls_params;
mod pi;

pub use dq::{ControllerConfig, DqController};
pub use flc::{DerivativeFilter, Flc, FlcGains};
pub use fls_params::fls_from_params;
pub use pi::{Pi, PiGains};

use crate::fuzzy::EvalError;
use crate::params::{ParamError, ParamMap, ParamValue};
use thiserror::Error;

pub use crate::frames::Dq;

/// Which control law a controller runs (`controller_type` parameter).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ControllerKind {
    /// Proportional-integral (`pi`).
    Pi,
    /// Type-1 fuzzy (`t1flc`): every set has an empty FOU.
    T1Flc,
    /// Interval type-2 fuzzy (`it2flc`).
    It2Flc,
}

impl ControllerKind {
    /// Every kind.
    pub const ALL: [ControllerKind; 3] = [Self::Pi, Self::T1Flc, Self::It2Flc];

    /// The parameter-file name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Pi => "pi",
            Self::T1Flc => "t1flc",
            Self::It2Flc => "it2flc",
        }
    }

    /// Parse a parameter-file name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == s)
    }
}

/// Why a controller step failed.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum ControlError {
    /// An error signal is NaN or infinite.
    #[error("{axis}-axis error signal is {value}; expected a finite number")]
    NonFiniteError {
        /// `d` or `q`.
        axis: char,
        /// The value received.
        value: f64,
    },
    /// The step is not a positive finite time.
    #[error("controller step dt = {0} s; expected a positive finite time")]
    BadStep(f64),
    /// The fuzzy system could not evaluate.
    #[error("fuzzy evaluation failed: {0}")]
    Fuzzy(#[from] EvalError),
}

/// A two-axis controller of one converter loop.
pub trait Controller: Send {
    /// The control law.
    fn kind(&self) -> ControllerKind;
    /// Clear every state (integrators, derivative memory).
    fn reset(&mut self);
    /// Bumpless start: reset, then set the integrators so that a zero error keeps the command at
    /// `output` (a plant started in a steady state keeps it).
    fn initialize(&mut self, output: Dq);
    /// One sample: errors in, commands out (before decoupling), both per unit.
    fn step(&mut self, error: Dq, dt_s: f64) -> Result<Dq, ControlError>;
    /// Change one parameter while running; takes effect at the next step. A rejected value
    /// changes nothing.
    fn set_parameter(&mut self, name: &str, value: ParamValue) -> Result<(), ParamError>;
    /// The current parameters.
    fn parameters(&self) -> &ParamMap;
}

fn check_step(error: Dq, dt_s: f64) -> Result<(), ControlError> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(ControlError::BadStep(dt_s));
    }
    for (axis, value) in [('d', error.d), ('q', error.q)] {
        if !value.is_finite() {
            return Err(ControlError::NonFiniteError { axis, value });
        }
    }
    Ok(())
}
