//! The fuzzy controller of THESIS.md Fig 3.5: error and error derivative, scaled by `Ke` and
//! `Kd` and clamped to the input universes, mapped by a fuzzy system, scaled by `Ku` and
//! integrated (the `1/s` after `Ku`), with output limits.

use super::ControlError;
use crate::fuzzy::{Fls, Workspace};

/// Gains, limits and derivative filter of a fuzzy controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlcGains {
    /// Error scaling `Ke` (THESIS.md eq 3.19).
    pub ke: f64,
    /// Error-derivative scaling `Kd` [s] (eq 3.20).
    pub kd: f64,
    /// Output scaling `Ku` [pu/s]: the fuzzy output times `Ku` is the rate of the command.
    pub ku: f64,
    /// Lower output limit [pu].
    pub output_min_pu: f64,
    /// Upper output limit [pu].
    pub output_max_pu: f64,
    /// Time constant of the first-order filter on the error derivative [s]; 0 = unfiltered.
    pub derivative_filter_s: f64,
}

/// Discrete derivative with an optional first-order low-pass (backward Euler):
/// `d_k = d_{k-1} + dt / (tau + dt) * ((e_k - e_{k-1}) / dt - d_{k-1})`.
/// The first sample after a reset has derivative 0 (bumpless start).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DerivativeFilter {
    previous: Option<f64>,
    filtered: f64,
}

impl DerivativeFilter {
    /// The derivative estimate after sample `e`.
    pub fn step(&mut self, e: f64, dt_s: f64, tau_s: f64) -> f64 {
        let raw = self.previous.map_or(0.0, |p| (e - p) / dt_s);
        self.previous = Some(e);
        self.filtered = if tau_s > 0.0 { self.filtered + dt_s / (tau_s + dt_s) * (raw - self.filtered) } else { raw };
        self.filtered
    }
}

/// One axis of a fuzzy PI-type controller.
#[derive(Debug, Clone)]
pub struct Flc {
    /// Gains and limits (may change between steps).
    pub gains: FlcGains,
    fls: Fls,
    ws: Workspace,
    derivative: DerivativeFilter,
    output: f64,
}

impl Flc {
    /// A controller over a two-input (e, de) fuzzy system, with zero state.
    ///
    /// # Panics
    /// If `fls` does not have exactly two inputs.
    pub fn new(gains: FlcGains, fls: Fls) -> Self {
        assert_eq!(fls.inputs().len(), 2, "an FLC needs a two-input (e, de) fuzzy system");
        let ws = fls.workspace();
        Self { gains, fls, ws, derivative: DerivativeFilter::default(), output: 0.0 }
    }

    /// The fuzzy system.
    pub fn fls(&self) -> &Fls {
        &self.fls
    }

    /// Replace the fuzzy system, keeping the controller state.
    ///
    /// # Panics
    /// If `fls` does not have exactly two inputs.
    pub fn set_fls(&mut self, fls: Fls) {
        assert_eq!(fls.inputs().len(), 2, "an FLC needs a two-input (e, de) fuzzy system");
        self.ws = fls.workspace();
        self.fls = fls;
    }

    /// Zero the integrator and the derivative memory.
    pub fn reset(&mut self) {
        self.derivative = DerivativeFilter::default();
        self.output = 0.0;
    }

    /// Set the integrated output (clamped to the limits); the derivative memory is kept.
    pub fn preset(&mut self, output: f64) {
        self.output = output.clamp(self.gains.output_min_pu, self.gains.output_max_pu);
    }

    /// The integrated output [pu].
    pub fn output(&self) -> f64 {
        self.output
    }

    /// The scaled, clamped fuzzy inputs for an error and its derivative.
    pub fn scaled_inputs(&self, e: f64, de: f64) -> [f64; 2] {
        let inputs = self.fls.inputs();
        let clamp = |x: f64, i: usize| x.clamp(inputs[i].range[0], inputs[i].range[1]);
        [clamp(self.gains.ke * e, 0), clamp(self.gains.kd * de, 1)]
    }

    /// One sample. Allocates nothing. The integrator is clamped to the output limits, which is
    /// its anti-windup: on a limit it leaves as soon as the fuzzy output changes sign.
    pub fn step(&mut self, e: f64, dt_s: f64) -> Result<f64, ControlError> {
        let g = self.gains;
        let de = self.derivative.step(e, dt_s, g.derivative_filter_s);
        let x = self.scaled_inputs(e, de);
        let y = self.fls.eval(&x, &mut self.ws)?.y;
        self.output = (self.output + g.ku * y * dt_s).clamp(g.output_min_pu, g.output_max_pu);
        Ok(self.output)
    }

    /// Clamp the state into new limits (after a parameter change).
    pub(super) fn clamp_state(&mut self) {
        self.output = self.output.clamp(self.gains.output_min_pu, self.gains.output_max_pu);
    }
}
