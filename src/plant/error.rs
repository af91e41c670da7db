//! Errors of building and stepping the plant.

use thiserror::Error;

/// A plant error: what failed, with the simulation time where one applies.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{kind}{}", .time_s.map(|t| format!(" (at t = {t} s)")).unwrap_or_default())]
pub struct PlantError {
    /// What failed.
    pub kind: PlantErrorKind,
    /// Simulation time [s], when the error happened while stepping.
    pub time_s: Option<f64>,
}

/// What failed in the plant.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PlantErrorKind {
    /// The conductance matrix of a switch state is singular (a floating node, typically).
    #[error("conductance matrix singular at node {node} for switch state {switch_state:#x}: is the node connected to ground through some branch?")]
    Singular {
        /// The switch state.
        switch_state: crate::plant::network::SwitchState,
        /// Node (matrix row) where elimination found no pivot.
        node: usize,
    },
    /// More switches than a switch state can hold.
    #[error("too many switches: {0} (at most {max})", max = crate::plant::network::MAX_SWITCHES)]
    TooManySwitches(usize),
    /// A component parameter out of its physical range.
    #[error("component `{component}`: {parameter} = {value} is invalid; expected {expected}")]
    InvalidParameter {
        /// Component name.
        component: String,
        /// Parameter name (with unit).
        parameter: String,
        /// Value given.
        value: f64,
        /// Allowed range.
        expected: String,
    },
    /// A state or node voltage became NaN or infinite.
    #[error("the simulation diverged: {variable} = {value}")]
    Diverged {
        /// Which variable.
        variable: String,
        /// Its value.
        value: f64,
    },
    /// The feeder's data could not be read, or its power flow has no solution.
    #[error("feeder: {0}")]
    Feeder(String),
    /// A plant input (`dfig.wind_m_s`) that the plant does not have.
    #[error("no input named `{name}`; the plant's inputs: {known}")]
    UnknownInput {
        /// The name asked for.
        name: String,
        /// The plant's inputs.
        known: String,
    },
    /// A plant whose units and grid do not make a plant t2grid can build.
    #[error("{0}")]
    Structure(String),
    /// A name that no component, node or switch has.
    #[error("no {what} named `{name}`")]
    UnknownName {
        /// Node, switch or component.
        what: &'static str,
        /// The name.
        name: String,
    },
}

impl PlantError {
    /// An error without a time.
    pub fn new(kind: PlantErrorKind) -> Self {
        Self { kind, time_s: None }
    }

    /// The same error at simulation time `t_s`.
    pub fn at(mut self, t_s: f64) -> Self {
        self.time_s = Some(t_s);
        self
    }
}

/// Check a parameter: `Err(InvalidParameter)` unless `ok`.
pub(crate) fn check(ok: bool, component: &str, parameter: &str, value: f64, expected: &str) -> Result<(), PlantError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(PlantError::new(PlantErrorKind::InvalidParameter {
            component: component.to_string(),
            parameter: parameter.to_string(),
            value,
            expected: expected.to_string(),
        }))
    }
}
