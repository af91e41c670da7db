//! Two-mass drive train (turbine and generator inertias joined by a flexible shaft), per unit on
//! the generator rating and synchronous speed, referred to the generator side:
//! `2 H_t dw_t/dt = T_m - T_sh`, `2 H_g dw_g/dt = T_sh - T_e`, `dtheta/dt = w_base (w_t - w_g)`,
//! `T_sh = K theta + D (w_t - w_g)` (T_e: generator convention, positive when generating).

use super::error::{check, PlantError};

/// Drive-train data (defaults: the MathWorks 1.5 MW turbine, REFERENCES.md §3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveTrainParams {
    /// Turbine inertia constant [s] (4.32).
    pub h_turbine_s: f64,
    /// Generator inertia constant [s] (0.685).
    pub h_generator_s: f64,
    /// Shaft stiffness [pu torque / electrical rad] (1.11).
    pub stiffness_pu_per_rad: f64,
    /// Shaft damping [pu torque / pu speed] (1.5).
    pub damping_pu: f64,
    /// Base angular frequency [rad/s] (2 pi 60).
    pub base_rad_s: f64,
}

impl Default for DriveTrainParams {
    fn default() -> Self {
        Self {
            h_turbine_s: 4.32,
            h_generator_s: 0.685,
            stiffness_pu_per_rad: 1.11,
            damping_pu: 1.5,
            base_rad_s: std::f64::consts::TAU * 60.0,
        }
    }
}

/// The two-mass drive train's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveTrain {
    /// Parameters.
    pub p: DriveTrainParams,
    /// Turbine speed [pu].
    pub turbine_speed_pu: f64,
    /// Generator speed [pu].
    pub generator_speed_pu: f64,
    /// Shaft twist [electrical rad].
    pub twist_rad: f64,
}

impl DriveTrain {
    /// A drive train at a steady state: both masses at `speed_pu`, the shaft carrying `torque_pu`.
    pub fn new(p: DriveTrainParams, speed_pu: f64, torque_pu: f64) -> Result<Self, PlantError> {
        check(p.h_turbine_s > 0.0, "drive_train", "h_turbine_s", p.h_turbine_s, "a positive inertia constant [s]")?;
        check(
            p.h_generator_s > 0.0,
            "drive_train",
            "h_generator_s",
            p.h_generator_s,
            "a positive inertia constant [s]",
        )?;
        check(
            p.stiffness_pu_per_rad > 0.0,
            "drive_train",
            "stiffness_pu_per_rad",
            p.stiffness_pu_per_rad,
            "a positive stiffness",
        )?;
        check(p.damping_pu >= 0.0, "drive_train", "damping_pu", p.damping_pu, "a damping >= 0")?;
        Ok(Self {
            p,
            turbine_speed_pu: speed_pu,
            generator_speed_pu: speed_pu,
            twist_rad: torque_pu / p.stiffness_pu_per_rad,
        })
    }

    /// Shaft torque [pu].
    pub fn shaft_torque_pu(&self) -> f64 {
        self.p.stiffness_pu_per_rad * self.twist_rad
            + self.p.damping_pu * (self.turbine_speed_pu - self.generator_speed_pu)
    }

    /// Advance `dt_s` with turbine torque `t_mech_pu` and generator torque `t_elec_pu` held
    /// (semi-implicit Euler: speeds first, then the twist with the new speeds; symplectic, so an
    /// undamped shaft keeps its energy).
    pub fn step(&mut self, t_mech_pu: f64, t_elec_pu: f64, dt_s: f64) {
        let t_shaft = self.shaft_torque_pu();
        self.turbine_speed_pu += dt_s * (t_mech_pu - t_shaft) / (2.0 * self.p.h_turbine_s);
        self.generator_speed_pu += dt_s * (t_shaft - t_elec_pu) / (2.0 * self.p.h_generator_s);
        self.twist_rad += dt_s * self.p.base_rad_s * (self.turbine_speed_pu - self.generator_speed_pu);
    }

    /// Natural frequency of the undamped shaft mode [rad/s]:
    /// `sqrt(K w_base (H_t + H_g) / (2 H_t H_g))`.
    pub fn shaft_mode_rad_s(&self) -> f64 {
        let p = &self.p;
        (p.stiffness_pu_per_rad * p.base_rad_s * (p.h_turbine_s + p.h_generator_s)
            / (2.0 * p.h_turbine_s * p.h_generator_s))
            .sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steady_state_is_held() {
        let mut d = DriveTrain::new(DriveTrainParams::default(), 1.2, 0.6).unwrap();
        for _ in 0..20_000 {
            d.step(0.6, 0.6, 50e-6);
        }
        assert!((d.generator_speed_pu - 1.2).abs() < 1e-12 && (d.shaft_torque_pu() - 0.6).abs() < 1e-12);
    }

    #[test]
    fn undamped_shaft_oscillates_at_the_analytic_frequency() {
        let p = DriveTrainParams { damping_pu: 0.0, ..DriveTrainParams::default() };
        let mut d = DriveTrain::new(p, 1.0, 0.5).unwrap();
        let dt = 50e-6;
        // Drop the electrical torque: the shaft rings; count zero crossings of the speed difference.
        let (mut crossings, mut last, mut first_t, mut last_t) = (0, 0.0f64, None, 0.0);
        for k in 0..400_000 {
            d.step(0.5, 0.0, dt);
            let diff = d.turbine_speed_pu - d.generator_speed_pu;
            if k > 0 && diff.signum() != last.signum() {
                crossings += 1;
                let t = k as f64 * dt;
                first_t.get_or_insert(t);
                last_t = t;
            }
            last = diff;
        }
        let period = 2.0 * (last_t - first_t.unwrap()) / (crossings - 1) as f64;
        let expected = std::f64::consts::TAU / d.shaft_mode_rad_s();
        assert!((period - expected).abs() < 0.01 * expected, "period {period} s vs {expected} s");
    }
}
