//! Wind turbine aerodynamics, the MPPT power-speed characteristic and the pitch controller
//! (the MathWorks wind-turbine model, REFERENCES.md §3). Per unit: power on the generator
//! rating, speed on the generator's synchronous speed, wind on the base wind speed.

use super::error::{check, PlantError};

/// Power coefficient `cp(lambda, beta)`, `beta` in degrees (REFERENCES.md §3):
/// `cp = c1 (c2 / li - c3 beta - c4) e^(-c5 / li) + c6 lambda`,
/// `1 / li = 1 / (lambda + 0.08 beta) - 0.035 / (beta^3 + 1)`.
pub fn power_coefficient(lambda: f64, beta_deg: f64) -> f64 {
    const C: [f64; 6] = [0.5176, 116.0, 0.4, 5.0, 21.0, 0.0068];
    let inv_li = 1.0 / (lambda + 0.08 * beta_deg) - 0.035 / (beta_deg.powi(3) + 1.0);
    (C[0] * (C[1] * inv_li - C[2] * beta_deg - C[3]) * (-C[4] * inv_li).exp() + C[5] * lambda).max(0.0)
}

/// The turbine's aerodynamic model in per unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turbine {
    /// Mechanical power at base wind speed, optimal tip speed ratio and zero pitch [pu] (0.73).
    pub power_at_base_wind_pu: f64,
    /// Base wind speed [m/s] (12).
    pub base_wind_m_s: f64,
    /// Generator speed at which the tip speed ratio is optimal at base wind [pu] (1.2).
    pub base_speed_pu: f64,
    /// Optimal tip speed ratio (8.1) and the maximum power coefficient there (0.48).
    pub lambda_opt: f64,
    /// Maximum power coefficient.
    pub cp_max: f64,
}

impl Default for Turbine {
    /// The MathWorks 1.5 MW turbine (REFERENCES.md §3).
    fn default() -> Self {
        Self { power_at_base_wind_pu: 0.73, base_wind_m_s: 12.0, base_speed_pu: 1.2, lambda_opt: 8.1, cp_max: 0.48 }
    }
}

impl Turbine {
    /// Mechanical power [pu] at wind `v_m_s`, generator speed `speed_pu`, pitch `beta_deg`:
    /// `P = P_base (cp / cp_max) (v / v_base)^3`, `lambda = lambda_opt (w / w_base) / (v / v_base)`.
    pub fn power_pu(&self, v_m_s: f64, speed_pu: f64, beta_deg: f64) -> f64 {
        if v_m_s <= 0.0 {
            return 0.0;
        }
        let v_pu = v_m_s / self.base_wind_m_s;
        let lambda = self.lambda_opt * (speed_pu / self.base_speed_pu) / v_pu;
        self.power_at_base_wind_pu * power_coefficient(lambda, beta_deg) / self.cp_max * v_pu.powi(3)
    }

    /// Mechanical torque [pu] on the generator shaft (`P / w`; held at the 0.1 pu-speed value
    /// below it, so that a standing turbine has a finite starting torque).
    pub fn torque_pu(&self, v_m_s: f64, speed_pu: f64, beta_deg: f64) -> f64 {
        let w = speed_pu.max(0.1);
        self.power_pu(v_m_s, w, beta_deg) / w
    }
}

/// The MPPT tracking characteristic `P_ref(w)` through the points A-B-C-D of the MathWorks DFIG
/// model: zero below A, linear A-B, the optimal cubic `P_C (w / w_C)^3` B-C, linear C-D up to
/// 1 pu, 1 pu above D.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mppt {
    /// Speeds of A, B, C, D [pu] (0.7, 0.71, 1.2, 1.21).
    pub speeds_pu: [f64; 4],
    /// Power at C [pu] (0.73: the turbine's power at base wind and optimal speed).
    pub power_c_pu: f64,
}

impl Default for Mppt {
    fn default() -> Self {
        Self { speeds_pu: [0.7, 0.71, 1.2, 1.21], power_c_pu: 0.73 }
    }
}

impl Mppt {
    /// Validate the corner speeds.
    pub fn validate(&self) -> Result<(), PlantError> {
        let s = self.speeds_pu;
        let ordered = s.windows(2).all(|w| w[0] < w[1]) && s[0] > 0.0;
        check(ordered, "mppt", "speeds_pu[0]", s[0], "increasing positive speeds A < B < C < D [pu]")?;
        check(
            self.power_c_pu > 0.0 && self.power_c_pu < 1.0,
            "mppt",
            "power_c_pu",
            self.power_c_pu,
            "a power in (0, 1) [pu]",
        )
    }

    /// Power reference [pu] at generator speed `w_pu`.
    pub fn power_pu(&self, w_pu: f64) -> f64 {
        let [a, b, c, d] = self.speeds_pu;
        let cubic = |w: f64| self.power_c_pu * (w / c).powi(3);
        if w_pu <= a {
            0.0
        } else if w_pu < b {
            cubic(b) * (w_pu - a) / (b - a)
        } else if w_pu <= c {
            cubic(w_pu)
        } else if w_pu < d {
            self.power_c_pu + (1.0 - self.power_c_pu) * (w_pu - c) / (d - c)
        } else {
            1.0
        }
    }
}

/// Pitch control: a PI on the speed above its limit, with angle and rate limits (REFERENCES.md
/// §3: Kp 3, Ki 30 deg per pu, 0-45 deg, 2 deg/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PitchController {
    /// Proportional gain [deg/pu].
    pub kp_deg_per_pu: f64,
    /// Integral gain [deg/(pu s)].
    pub ki_deg_per_pu_s: f64,
    /// Speed above which the blades pitch [pu].
    pub speed_limit_pu: f64,
    /// Maximum angle [deg].
    pub max_deg: f64,
    /// Maximum rate [deg/s].
    pub max_rate_deg_s: f64,
    integral_deg: f64,
    angle_deg: f64,
}

impl PitchController {
    /// A controller at zero pitch.
    pub fn new(
        kp_deg_per_pu: f64,
        ki_deg_per_pu_s: f64,
        speed_limit_pu: f64,
        max_deg: f64,
        max_rate_deg_s: f64,
    ) -> Self {
        Self {
            kp_deg_per_pu,
            ki_deg_per_pu_s,
            speed_limit_pu,
            max_deg,
            max_rate_deg_s,
            integral_deg: 0.0,
            angle_deg: 0.0,
        }
    }

    /// The pitch angle [deg].
    pub fn angle_deg(&self) -> f64 {
        self.angle_deg
    }

    /// One step at generator speed `speed_pu`; returns the new angle [deg].
    pub fn step(&mut self, speed_pu: f64, dt_s: f64) -> f64 {
        let e = speed_pu - self.speed_limit_pu;
        let candidate = (self.integral_deg + self.ki_deg_per_pu_s * e * dt_s).clamp(0.0, self.max_deg);
        self.integral_deg = candidate;
        let demand = (self.kp_deg_per_pu * e + self.integral_deg).clamp(0.0, self.max_deg);
        let step = self.max_rate_deg_s * dt_s;
        self.angle_deg += (demand - self.angle_deg).clamp(-step, step);
        self.angle_deg
    }
}

impl Default for PitchController {
    fn default() -> Self {
        Self::new(3.0, 30.0, 1.21, 45.0, 2.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cp_max_is_0_48_at_lambda_8_1() {
        // REFERENCES.md §3: cp_max = 0.48 at lambda = 8.1, beta = 0.
        assert!((power_coefficient(8.1, 0.0) - 0.48).abs() < 1e-3);
        let best = (600..1000)
            .map(|i| i as f64 / 100.0)
            .map(|l| (power_coefficient(l, 0.0), l))
            .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
        assert!((best.1 - 8.1).abs() < 0.1 && (best.0 - 0.48).abs() < 2e-3, "{best:?}");
        assert!(power_coefficient(8.1, 10.0) < 0.3, "pitching reduces cp");
    }

    #[test]
    fn turbine_and_mppt_agree_on_the_optimal_curve() {
        let t = Turbine::default();
        let m = Mppt::default();
        assert!((t.power_pu(12.0, 1.2, 0.0) - 0.73).abs() < 2e-3);
        // 12 -> 10 m/s on the cubic curve: about 0.42 pu at about 1.0 pu speed.
        assert!((t.power_pu(10.0, 1.0, 0.0) - 0.73 * (10.0f64 / 12.0).powi(3)).abs() < 2e-3);
        assert!((m.power_pu(1.0) - 0.4225).abs() < 1e-3);
        assert_eq!(m.power_pu(0.5), 0.0);
        assert_eq!(m.power_pu(1.3), 1.0);
        assert!(m.power_pu(1.205) > 0.73 && m.power_pu(1.205) < 1.0);
    }

    #[test]
    fn pitch_respects_its_rate_and_range() {
        let mut p = PitchController::default();
        for _ in 0..1000 {
            p.step(1.3, 1e-3);
        }
        assert!((p.angle_deg() - 2.0).abs() < 1e-9, "rate limit: 2 deg in 1 s, got {}", p.angle_deg());
        for _ in 0..100_000 {
            p.step(1.0, 1e-3);
        }
        assert_eq!(p.angle_deg(), 0.0);
    }
}
