//! Synchronous-reference-frame phase-locked loop: drives the q component of the measured
//! voltage (in its own frame) to zero with a PI on the normalized `v_q / |v|`, so the frame's
//! d axis follows the voltage (stator-voltage orientation, THESIS.md §3.3).

use crate::plant::components::{alpha_beta, expj, Cplx};
use std::f64::consts::TAU;

/// SRF-PLL state and gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pll {
    /// Proportional gain [rad/s per unit of normalized v_q].
    pub kp: f64,
    /// Integral gain [rad/s^2 per unit].
    pub ki: f64,
    nominal_rad_s: f64,
    integral_rad_s: f64,
    /// Frame angle [rad].
    pub angle_rad: f64,
    /// Estimated angular frequency [rad/s].
    pub frequency_rad_s: f64,
    /// `e^{j angle}`: rotates PLL-frame vectors to the stationary frame.
    pub rotation: Cplx,
}

impl Pll {
    /// The loop bandwidth of [`Pll::new`] [Hz].
    pub const BANDWIDTH_HZ: f64 = 20.0;

    /// A PLL at nominal frequency `f_hz`, locked to angle `angle_rad`, with a
    /// [`Pll::BANDWIDTH_HZ`] loop.
    pub fn new(f_hz: f64, angle_rad: f64) -> Self {
        Self::with_bandwidth(f_hz, angle_rad, Self::BANDWIDTH_HZ)
    }

    /// [`Pll::new`] with a loop of `bandwidth_hz`, damping 0.7 (kp = 2 zeta w_n, ki = w_n^2
    /// with w_n = 2 pi bandwidth).
    pub fn with_bandwidth(f_hz: f64, angle_rad: f64, bandwidth_hz: f64) -> Self {
        let wn = TAU * bandwidth_hz;
        Self {
            kp: 2.0 * 0.7 * wn,
            ki: wn * wn,
            nominal_rad_s: TAU * f_hz,
            integral_rad_s: 0.0,
            angle_rad,
            frequency_rad_s: TAU * f_hz,
            rotation: expj(angle_rad),
        }
    }

    /// The frequency estimate without the proportional path's ripple (the integrator's): what
    /// a frequency meter on the terminals reads [rad/s]. An unbalanced bus puts a 120 Hz ripple
    /// on `frequency_rad_s` through the proportional gain; the integrator filters it.
    pub fn mean_frequency_rad_s(&self) -> f64 {
        self.nominal_rad_s + self.integral_rad_s
    }

    /// Track the phase voltages `v_abc`; returns the voltage vector in the new frame.
    pub fn step(&mut self, v_abc: [f64; 3], dt_s: f64) -> Cplx {
        let v = alpha_beta(v_abc) * self.rotation.conj();
        let norm = v.norm_sqr().sqrt();
        let err = if norm > 1e-9 { v.im / norm } else { 0.0 };
        self.integral_rad_s += self.ki * err * dt_s;
        self.frequency_rad_s = self.nominal_rad_s + self.kp * err + self.integral_rad_s;
        self.angle_rad = wrap_angle(self.angle_rad + self.frequency_rad_s * dt_s);
        self.rotation = expj(self.angle_rad);
        v
    }
}

/// `a.rem_euclid(2 pi)`, bit for bit, without the `fmod` call for the usual case of a step past
/// one end of the range (`a - 2 pi` is exact there, by Sterbenz's lemma).
fn wrap_angle(a: f64) -> f64 {
    if (0.0..TAU).contains(&a) {
        a
    } else if (TAU..2.0 * TAU).contains(&a) {
        a - TAU
    } else {
        a.rem_euclid(TAU)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::components::dq_to_abc;

    #[test]
    fn wrapping_equals_rem_euclid() {
        for i in -20_000..20_000 {
            let a = i as f64 * 1e-3 + (i % 7) as f64 * 1e-17;
            assert_eq!(wrap_angle(a).to_bits(), a.rem_euclid(TAU).to_bits(), "at {a}");
        }
        for a in [TAU, 2.0 * TAU, -TAU, -1e-300, f64::EPSILON, TAU - 1e-15] {
            assert_eq!(wrap_angle(a).to_bits(), a.rem_euclid(TAU).to_bits(), "at {a}");
        }
    }

    #[test]
    fn locks_onto_a_phase_and_frequency_step() {
        let mut pll = Pll::new(60.0, 0.0);
        let dt = 50e-6;
        let w = TAU * 61.0;
        let mut v = Cplx::new(0.0, 0.0);
        for k in 0..40_000 {
            let t = k as f64 * dt;
            // A 61 Hz voltage starting 0.5 rad ahead.
            v = pll.step(dq_to_abc(Cplx::new(100.0, 0.0), w * t + 0.5), dt);
        }
        assert!(v.im.abs() < 1e-3 * 100.0, "q component {}", v.im);
        assert!((pll.frequency_rad_s - w).abs() < 1e-3 * w);
    }
}
