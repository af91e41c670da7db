//! Proportional-integral law with output limits and clamping anti-windup.

use super::ControlError;

/// PI gains and limits. The thesis gives the integral part as a time constant (the RSCAD PI
/// block's convention: Table 3.3 "P 1.387, I 0.02808"), so `ki = kp / ti_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiGains {
    /// Proportional gain [pu/pu].
    pub kp: f64,
    /// Integral time constant [s] (`ki = kp / ti_s`).
    pub ti_s: f64,
    /// Lower output limit [pu].
    pub output_min_pu: f64,
    /// Upper output limit [pu].
    pub output_max_pu: f64,
}

impl PiGains {
    /// Integral gain `kp / ti_s` [1/s].
    pub fn ki(&self) -> f64 {
        self.kp / self.ti_s
    }
}

/// One axis of a PI controller: `u = kp e + ki ∫ e dt`, clamped to the limits. Anti-windup by
/// conditional integration: the integrator holds while the output sits on a limit and the error
/// drives it further out.
#[derive(Debug, Clone, PartialEq)]
pub struct Pi {
    /// Gains and limits (may change between steps).
    pub gains: PiGains,
    integral: f64,
}

impl Pi {
    /// A PI with zero integrator.
    pub fn new(gains: PiGains) -> Self {
        Self { gains, integral: 0.0 }
    }

    /// Zero the integrator.
    pub fn reset(&mut self) {
        self.integral = 0.0;
    }

    /// Set the integrator so that zero error gives `output` (clamped to the limits).
    pub fn preset(&mut self, output: f64) {
        self.integral = output.clamp(self.gains.output_min_pu, self.gains.output_max_pu);
    }

    /// The integrator state [pu].
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// One sample (backward Euler integral). `e` and `dt_s` must be finite, `dt_s > 0`.
    pub fn step(&mut self, e: f64, dt_s: f64) -> f64 {
        let g = &self.gains;
        let candidate = self.integral + g.ki() * e * dt_s;
        let u = g.kp * e + candidate;
        let winding_up = (u > g.output_max_pu && e > 0.0) || (u < g.output_min_pu && e < 0.0);
        if !winding_up {
            self.integral = candidate;
        }
        (g.kp * e + self.integral).clamp(g.output_min_pu, g.output_max_pu)
    }

    /// Checked step for callers outside the [`super::Controller`] path.
    pub fn try_step(&mut self, e: f64, dt_s: f64) -> Result<f64, ControlError> {
        super::check_step(super::Dq { d: e, q: 0.0 }, dt_s)?;
        Ok(self.step(e, dt_s))
    }
}
