//! A PV array by the single-diode five-parameter model (THESIS.md eqs 5.1-5.6):
//! `I = I_L - I_0 (exp((V + I R_s) / a) - 1) - (V + I R_s) / R_sh`, with the irradiance and
//! temperature dependence of De Soto, Klein and Beckman (Solar Energy 80, 2006), the model the
//! CEC module database is fitted to:
//! - `I_L = G / G_ref (I_L,ref + alpha_sc (T - T_ref))` (eq 5.5, `alpha_sc` the thesis's `K_I`);
//! - `I_0 = I_0,ref (T / T_ref)^3 exp(E_g,ref / (k T_ref) - E_g / (k T))`,
//!   `E_g = E_g,ref (1 + dE_g/dT (T - T_ref))` (eq 5.6);
//! - `R_sh = R_sh,ref G_ref / G`, `a = a_ref T / T_ref`, `R_s` constant.
//!
//! The equation is solved in the explicit Lambert-W form (Jain and Kapoor, Solar Energy Materials
//! 81, 2004; pvlib's `i_from_v` / `v_from_i`), with `W` computed in log space so that no
//! exponential overflows: a current for any voltage, a voltage for any current, no iteration
//! that can fail to converge.

use crate::plant::error::{check, PlantError};

/// Boltzmann's constant over the elementary charge [V/K] (CODATA 2018, exact; the thesis rounds
/// both to 1.38e-23 J/K and 1.6e-19 C).
pub const K_OVER_Q_V_PER_K: f64 = 1.380649e-23 / 1.602176634e-19;
/// 0 degC [K].
const ZERO_CELSIUS_K: f64 = 273.15;

/// A module's single-diode parameters at its reference conditions, as the CEC database gives
/// them (per module).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PvModule {
    /// Light current at reference conditions [A].
    pub i_l_ref_a: f64,
    /// Diode saturation current at reference conditions [A].
    pub i_o_ref_a: f64,
    /// Series resistance [ohm].
    pub r_s_ohm: f64,
    /// Shunt resistance at reference irradiance [ohm].
    pub r_sh_ref_ohm: f64,
    /// Modified ideality factor `n N_s k T_ref / q` at reference temperature [V].
    pub a_ref_v: f64,
    /// Short-circuit current temperature coefficient [A/degC] (the thesis's `K_I`).
    pub alpha_sc_a_per_c: f64,
    /// Reference cell temperature [degC] (25: the conditions the module's parameters are fitted at).
    pub t_ref_c: f64,
    /// Reference irradiance [W/m2] (1000).
    pub g_ref_w_m2: f64,
    /// Band gap at reference temperature [eV] (1.121, silicon, De Soto et al.).
    pub eg_ref_ev: f64,
    /// Band gap temperature coefficient [1/K] (-0.0002677, De Soto et al.).
    pub d_eg_dt_per_k: f64,
}

impl PvModule {
    /// The Kyocera KD240GX-LFB multicrystalline module (240 W, 60 cells, Vmp 29.8 V, Imp 8.06 A)
    /// as the CEC module database gives it (pvlib's `CECMod`, SAM 2018.11.11): its `alpha_sc` of
    /// 1.718 mA/degC is the thesis's `K_I` = 0.0017 A/degC.
    pub const KYOCERA_KD240GX_LFB: Self = Self {
        i_l_ref_a: 8.599964,
        i_o_ref_a: 8.580804e-11,
        r_s_ohm: 0.341548,
        r_sh_ref_ohm: 294.439728,
        a_ref_v: 1.457577,
        alpha_sc_a_per_c: 0.001718,
        t_ref_c: 25.0,
        g_ref_w_m2: 1000.0,
        eg_ref_ev: 1.121,
        d_eg_dt_per_k: -0.0002677,
    };

    /// Check every parameter's range.
    pub fn validate(&self) -> Result<(), PlantError> {
        let c = |ok, name, v, expected| check(ok, "pv_module", name, v, expected);
        c(self.i_l_ref_a > 0.0, "i_l_ref_a", self.i_l_ref_a, "a positive light current [A]")?;
        c(self.i_o_ref_a > 0.0, "i_o_ref_a", self.i_o_ref_a, "a positive saturation current [A]")?;
        c(self.r_s_ohm >= 0.0, "r_s_ohm", self.r_s_ohm, "a series resistance >= 0 [ohm]")?;
        c(self.r_sh_ref_ohm > 0.0, "r_sh_ref_ohm", self.r_sh_ref_ohm, "a positive shunt resistance [ohm]")?;
        c(self.a_ref_v > 0.0, "a_ref_v", self.a_ref_v, "a positive modified ideality factor [V]")?;
        c(self.alpha_sc_a_per_c.is_finite(), "alpha_sc_a_per_c", self.alpha_sc_a_per_c, "a finite coefficient")?;
        c(self.t_ref_c > -ZERO_CELSIUS_K, "t_ref_c", self.t_ref_c, "a temperature above 0 K [degC]")?;
        c(self.g_ref_w_m2 > 0.0, "g_ref_w_m2", self.g_ref_w_m2, "a positive irradiance [W/m2]")?;
        c(self.eg_ref_ev > 0.0, "eg_ref_ev", self.eg_ref_ev, "a positive band gap [eV]")
    }

    /// The diode's parameters at irradiance `g_w_m2` and cell temperature `t_c` (De Soto's
    /// translation, pvlib's `calcparams_desoto`).
    pub fn at(&self, g_w_m2: f64, t_c: f64) -> Diode {
        let g = g_w_m2.max(0.0);
        let (t_k, t_ref_k) = (t_c + ZERO_CELSIUS_K, self.t_ref_c + ZERO_CELSIUS_K);
        let eg = self.eg_ref_ev * (1.0 + self.d_eg_dt_per_k * (t_k - t_ref_k));
        let i_o =
            self.i_o_ref_a * (t_k / t_ref_k).powi(3) * ((self.eg_ref_ev / t_ref_k - eg / t_k) / K_OVER_Q_V_PER_K).exp();
        Diode {
            i_l_a: g / self.g_ref_w_m2 * (self.i_l_ref_a + self.alpha_sc_a_per_c * (t_k - t_ref_k)),
            i_o_a: i_o,
            r_s_ohm: self.r_s_ohm,
            // No light: no shunt leakage term worth the name (pvlib: an infinite R_sh).
            g_sh_s: g / (self.r_sh_ref_ohm * self.g_ref_w_m2),
            a_v: self.a_ref_v * t_k / t_ref_k,
        }
    }
}

/// The single diode at one irradiance and temperature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diode {
    /// Light current [A].
    pub i_l_a: f64,
    /// Saturation current [A].
    pub i_o_a: f64,
    /// Series resistance [ohm].
    pub r_s_ohm: f64,
    /// Shunt conductance `1 / R_sh` [S] (0 in the dark).
    pub g_sh_s: f64,
    /// Modified ideality factor [V].
    pub a_v: f64,
}

impl Diode {
    /// The current at terminal voltage `v_v` (pvlib's `_lambertw_i_from_v`):
    /// `I = (I_L + I_0 - V G_sh) / (1 + R_s G_sh) - (a / R_s) W(theta)`,
    /// `theta = R_s I_0 / (a (1 + R_s G_sh)) exp((R_s (I_L + I_0) + V) / (a (1 + R_s G_sh)))`.
    pub fn current_a(&self, v_v: f64) -> f64 {
        let Self { i_l_a: il, i_o_a: io, r_s_ohm: rs, g_sh_s: gsh, a_v: a } = *self;
        if rs == 0.0 {
            return il - io * (v_v / a).exp_m1() - gsh * v_v;
        }
        let k = 1.0 + rs * gsh;
        let ln_theta = (rs * io / (a * k)).ln() + (rs * (il + io) + v_v) / (a * k);
        (il + io - v_v * gsh) / k - a / rs * lambert_w_of_exp(ln_theta)
    }

    /// The voltage at terminal current `i_a` (pvlib's `_lambertw_v_from_i`):
    /// `V = (I_L + I_0 - I) R_sh - I R_s - a W(psi)`, `psi = I_0 R_sh / a exp(R_sh (I_L + I_0 - I) / a)`;
    /// in the dark (`G_sh = 0`) the diode's own inverse.
    pub fn voltage_v(&self, i_a: f64) -> f64 {
        let Self { i_l_a: il, i_o_a: io, r_s_ohm: rs, g_sh_s: gsh, a_v: a } = *self;
        if gsh == 0.0 {
            return a * ((il - i_a) / io).ln_1p() - i_a * rs;
        }
        let r_sh = 1.0 / gsh;
        let ln_psi = (io * r_sh / a).ln() + r_sh * (il + io - i_a) / a;
        (il + io - i_a) * r_sh - i_a * rs - a * lambert_w_of_exp(ln_psi)
    }

    /// Short-circuit current [A].
    pub fn short_circuit_a(&self) -> f64 {
        self.current_a(0.0)
    }

    /// Open-circuit voltage [V] (0 in the dark).
    pub fn open_circuit_v(&self) -> f64 {
        if self.i_l_a <= 0.0 {
            0.0
        } else {
            self.voltage_v(0.0)
        }
    }

    /// The maximum power point `(V, I)`: golden-section search of `V I(V)` over `[0, V_oc]` (the
    /// power is unimodal there), to a voltage within 1e-9 of `V_oc`.
    pub fn max_power_point(&self) -> (f64, f64) {
        let (mut lo, mut hi) = (0.0, self.open_circuit_v());
        let ratio = 0.5 * (5f64.sqrt() - 1.0);
        let power = |v: f64| v * self.current_a(v);
        let tolerance = 1e-9 * hi.max(1e-9);
        let (mut x1, mut x2) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
        let (mut p1, mut p2) = (power(x1), power(x2));
        while hi - lo > tolerance {
            if p1 > p2 {
                (hi, x2, p2) = (x2, x1, p1);
                x1 = hi - ratio * (hi - lo);
                p1 = power(x1);
            } else {
                (lo, x1, p1) = (x1, x2, p2);
                x2 = lo + ratio * (hi - lo);
                p2 = power(x2);
            }
        }
        let v = 0.5 * (lo + hi);
        (v, self.current_a(v))
    }
}

/// An array of identical modules: `series` per string, `strings` in parallel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PvArray {
    /// The module.
    pub module: PvModule,
    /// Modules in series per string.
    pub series: u32,
    /// Strings in parallel.
    pub strings: u32,
}

impl PvArray {
    /// Check the module and the array's size.
    pub fn validate(&self) -> Result<(), PlantError> {
        self.module.validate()?;
        check(self.series > 0, "pv_array", "series", f64::from(self.series), "at least one module per string")?;
        check(self.strings > 0, "pv_array", "strings", f64::from(self.strings), "at least one string")
    }

    /// The array at irradiance `g_w_m2` and cell temperature `t_c`.
    pub fn at(&self, g_w_m2: f64, t_c: f64) -> ArrayDiode {
        ArrayDiode {
            module: self.module.at(g_w_m2, t_c),
            series: f64::from(self.series),
            strings: f64::from(self.strings),
        }
    }
}

/// An array's modules at one irradiance and temperature, in array quantities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArrayDiode {
    /// One module's diode.
    pub module: Diode,
    series: f64,
    strings: f64,
}

impl ArrayDiode {
    /// The array's current at its terminal voltage `v_v` [A].
    pub fn current_a(&self, v_v: f64) -> f64 {
        self.module.current_a(v_v / self.series) * self.strings
    }

    /// The array's voltage at its current `i_a` [V].
    pub fn voltage_v(&self, i_a: f64) -> f64 {
        self.module.voltage_v(i_a / self.strings) * self.series
    }

    /// Open-circuit voltage [V].
    pub fn open_circuit_v(&self) -> f64 {
        self.module.open_circuit_v() * self.series
    }

    /// Short-circuit current [A].
    pub fn short_circuit_a(&self) -> f64 {
        self.module.short_circuit_a() * self.strings
    }

    /// The maximum power point `(V, I)` [V, A].
    pub fn max_power_point(&self) -> (f64, f64) {
        let (v, i) = self.module.max_power_point();
        (v * self.series, i * self.strings)
    }
}

/// The principal branch of Lambert's W at `e^ln_x`, for any real `ln_x` (`x` may be far beyond
/// f64's range): the root of `w + ln w = ln_x` by Newton's method. The function is concave and
/// increasing, so from a start below the root every step stays below it and rises towards it
/// (quadratically); the starts `ln_x - ln ln_x` (for `ln_x >= 1`) and `x / e` (below) are below
/// it. Converged to the last bit in at most a handful of steps over the whole range.
pub fn lambert_w_of_exp(ln_x: f64) -> f64 {
    if ln_x < -700.0 {
        // W(x) = x - x^2 + ... : x itself, to the precision of a double.
        return ln_x.exp();
    }
    if ln_x.is_nan() || ln_x == f64::INFINITY {
        return ln_x;
    }
    let mut w = if ln_x >= 1.0 { ln_x - ln_x.ln() } else { (ln_x - 1.0).exp() };
    for _ in 0..64 {
        let next = w - (w + w.ln() - ln_x) / (1.0 + 1.0 / w);
        if next <= w * (1.0 + 4.0 * f64::EPSILON) {
            return next.max(w);
        }
        w = next;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lambert_w_inverts_w_exp_w() {
        assert_eq!(lambert_w_of_exp(-750.0), (-750f64).exp());
        for ln_x in [-300.0, -20.0, -1.0, 0.0, 0.5, 1.0, 2.0, 10.0, 100.0, 1e4, 1e8, 1e300] {
            let w = lambert_w_of_exp(ln_x);
            let residual = w + w.ln() - ln_x;
            assert!(residual.abs() <= 1e-12 * ln_x.abs().max(1.0), "ln_x {ln_x}: w {w}, residual {residual}");
        }
        assert!((lambert_w_of_exp(1.0) - 1.0).abs() < 1e-15, "W(e) = 1");
        assert!((lambert_w_of_exp(0.0) - 0.567_143_290_409_783_8).abs() < 1e-15, "the omega constant");
    }

    #[test]
    fn module_meets_its_datasheet_at_reference_conditions() {
        let m = PvModule::KYOCERA_KD240GX_LFB;
        let d = m.at(1000.0, 25.0);
        // Datasheet: Isc 8.59 A, Voc 36.9 V, Vmp 29.8 V, Imp 8.06 A (the CEC fit's own targets).
        assert!((d.short_circuit_a() - 8.59).abs() < 0.01, "Isc {}", d.short_circuit_a());
        assert!((d.open_circuit_v() - 36.9).abs() < 0.05, "Voc {}", d.open_circuit_v());
        let (v, i) = d.max_power_point();
        assert!((v - 29.8).abs() < 0.1 && (i - 8.06).abs() < 0.03, "mpp {v} V {i} A");
        assert!((v * i - 240.188).abs() < 0.5, "Pmp {}", v * i);
    }

    #[test]
    fn current_and_voltage_are_inverses_over_the_whole_range() {
        let m = PvModule::KYOCERA_KD240GX_LFB;
        for g in [0.0, 1.0, 200.0, 600.0, 1000.0, 1200.0] {
            for t in [-10.0, 25.0, 75.0] {
                let d = m.at(g, t);
                let voc = d.open_circuit_v();
                for k in 0..=40 {
                    let v = voc * f64::from(k) / 40.0;
                    let i = d.current_a(v);
                    assert!(i.is_finite() && i >= -1e-9, "G {g} T {t} V {v}: I {i}");
                    if g > 0.0 {
                        let back = d.voltage_v(i);
                        assert!((back - v).abs() < 1e-6 * voc.max(1.0), "G {g} T {t}: V {v} -> I {i} -> V {back}");
                    }
                }
                assert!(d.current_a(voc).abs() < 1e-9 * d.i_l_a.max(1.0));
            }
        }
        // Far beyond Voc: the reverse current through the series resistance, no overflow.
        let d = m.at(1000.0, 25.0);
        let i = d.current_a(1000.0);
        assert!(i.is_finite() && i < -(1000.0 - 100.0) / d.r_s_ohm, "I(1000 V) {i}");
    }

    #[test]
    fn warmer_cells_give_more_current_and_less_voltage() {
        let m = PvModule::KYOCERA_KD240GX_LFB;
        let (cold, hot) = (m.at(1000.0, 0.0), m.at(1000.0, 50.0));
        let d_isc = hot.short_circuit_a() - cold.short_circuit_a();
        assert!((d_isc - 50.0 * m.alpha_sc_a_per_c).abs() < 0.01, "dIsc {d_isc}");
        // The datasheet's -0.36 %/degC of Voc (beta_oc -0.1218 V/degC in the CEC record).
        let beta = (hot.open_circuit_v() - cold.open_circuit_v()) / 50.0;
        assert!((beta + 0.1218).abs() < 0.01, "beta_oc {beta}");
    }

    #[test]
    fn an_array_scales_voltage_by_series_and_current_by_strings() {
        let array = PvArray { module: PvModule::KYOCERA_KD240GX_LFB, series: 26, strings: 193 };
        array.validate().unwrap();
        let (a, m) = (array.at(800.0, 40.0), PvModule::KYOCERA_KD240GX_LFB.at(800.0, 40.0));
        assert!((a.open_circuit_v() - 26.0 * m.open_circuit_v()).abs() < 1e-9);
        assert!((a.current_a(500.0) - 193.0 * m.current_a(500.0 / 26.0)).abs() < 1e-9);
        let bad = PvArray { strings: 0, ..array };
        assert!(bad.validate().unwrap_err().to_string().contains("strings"));
    }
}
