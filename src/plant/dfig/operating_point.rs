//! The DFIG's steady state: what a run starts in (THESIS.md eqs 3.14-3.16 in steady state).

use crate::plant::components::{Cplx, DfigPu};
use crate::plant::turbine::Mppt;

/// The steady state the unit starts in, per unit in the PLL frame (stator voltage on the d
/// axis), currents towards the grid where named `i_gen`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct OperatingPoint {
    pub v_s: Cplx,
    pub i_r: Cplx,
    pub i_s: Cplx,
    pub v_r: Cplx,
    /// Grid-side converter current into the stator bus.
    pub i_g: Cplx,
    /// Current from the stator bus towards the grid (through the transformer).
    pub i_gen: Cplx,
    /// Voltage behind the transformer's leakage (its grid side, referred).
    pub v_b: Cplx,
}

impl OperatingPoint {
    /// MPPT power at `speed_pu`, reactive power `q_ref_pu`, stator voltage `v_mag` on the d axis.
    pub(super) fn new(lp: &DfigPu, mppt: &Mppt, speed_pu: f64, v_mag: f64, q_ref_pu: f64, z_t: Cplx) -> Self {
        let p_total = mppt.power_pu(speed_pu);
        let slip = 1.0 - speed_pu;
        let (ls, lr, lm) = (lp.lls + lp.lm, lp.llr + lp.lm, lp.lm);
        let v_s = Cplx::new(v_mag, 0.0);
        let i_r = rotor_reference(lp, v_s, p_total / (1.0 - slip), q_ref_pu);
        // Stator current from v_s = R_s i_s + j psi_s, psi_s = L_s i_s + L_m i_r (pu, w = 1).
        let i_s = (v_s - Cplx::new(0.0, lm) * i_r) / Cplx::new(lp.rs, ls);
        let psi_r = i_r * lr + i_s * lm;
        let v_r = i_r * lp.rr + Cplx::new(0.0, slip) * psi_r;
        // Power into the rotor; the grid-side converter delivers what the rotor draws from the
        // DC link (into the bus).
        let p_rotor = (v_r * i_r.conj()).re;
        let i_g = Cplx::new(-p_rotor / v_s.re, 0.0);
        let i_gen = i_g - i_s;
        Self { v_s, i_r, i_s, v_r, i_g, i_gen, v_b: v_s - z_t * i_gen }
    }
}

/// Rotor current references (eq 3.16 in per unit, stator-voltage orientation, motor-convention
/// currents): `i_rd = (L_s / (L_m v_sd)) P_gen`, `i_rq = -(L_s / (L_m v_sd)) Q_gen - v_sd / L_m`.
pub fn rotor_reference(m: &DfigPu, v_s: Cplx, p_gen_pu: f64, q_gen_pu: f64) -> Cplx {
    let ls = m.lls + m.lm;
    let k = ls / (m.lm * v_s.re);
    Cplx::new(k * p_gen_pu, -k * q_gen_pu - v_s.re / m.lm)
}
