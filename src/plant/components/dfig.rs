//! Doubly fed induction machine, stator and rotor flux dynamics (THESIS.md eqs 3.1-3.11), joined
//! to the network as a voltage behind the transient inductance (docs/models/dfig.md).
//!
//! Space vectors `x = (2/3) e^{-j theta} (x_a + a x_b + a^2 x_c)` (amplitude invariant, so
//! `P = 1.5 Re(v i*)`, eq 3.13) in a frame turning at the nominal grid frequency; motor
//! convention (stator and rotor currents into the machine); rotor quantities referred to the
//! stator. Eliminating the rotor current with `i_r = (psi_r - L_m i_s) / L_r` gives, per phase,
//!
//! `v_s = (R_s + k^2 R_r) i_s + L' di_s/dt + e'`, `L' = L_s - L_m^2 / L_r`, `k = L_m / L_r`,
//! `e' = k (v_r - (R_r / L_r) psi_r + j w_r psi_r)`
//!
//! so the stator is an R-L branch (the network integrates the stator flux, and with it the DC
//! offsets of fault currents) behind an EMF of the rotor flux, which the component integrates:
//! `dpsi_r/dt = v_r - R_r i_r - j (w - w_r) psi_r`.

use super::any_component;
use super::companion::RlCompanion;
use crate::plant::error::{check, PlantError};
use crate::plant::network::{
    Component, InitContext, NodeId, Rhs, Solution, Stamper, StepContext, SwitchId, SwitchState, GROUND,
};
use std::f64::consts::TAU;

pub use crate::frames::{abc_of, abc_to_dq, alpha_beta, dq_to_abc, expj, Cplx};

const J: Cplx = Cplx::new(0.0, 1.0);

/// Machine parameters in SI, rotor referred to the stator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DfigParams {
    /// Stator resistance [ohm].
    pub rs_ohm: f64,
    /// Stator leakage inductance [H].
    pub lls_h: f64,
    /// Magnetizing inductance [H].
    pub lm_h: f64,
    /// Rotor resistance, referred [ohm].
    pub rr_ohm: f64,
    /// Rotor leakage inductance, referred [H].
    pub llr_h: f64,
    /// Pole pairs.
    pub pole_pairs: f64,
    /// Nominal (grid) frequency of the machine frame [Hz].
    pub frequency_hz: f64,
}

impl DfigParams {
    /// From per-unit data on the base `s_va` (three-phase), `v_rms_ll_v`, `frequency_hz`.
    pub fn from_pu(s_va: f64, v_rms_ll_v: f64, frequency_hz: f64, pu: DfigPu) -> Self {
        let z = v_rms_ll_v * v_rms_ll_v / s_va;
        let l = z / (TAU * frequency_hz);
        Self {
            rs_ohm: pu.rs * z,
            lls_h: pu.lls * l,
            lm_h: pu.lm * l,
            rr_ohm: pu.rr * z,
            llr_h: pu.llr * l,
            pole_pairs: pu.pole_pairs,
            frequency_hz,
        }
    }

    /// Stator self inductance `L_s = L_ls + L_m` [H].
    pub fn ls_h(&self) -> f64 {
        self.lls_h + self.lm_h
    }

    /// Rotor self inductance `L_r = L_lr + L_m` [H].
    pub fn lr_h(&self) -> f64 {
        self.llr_h + self.lm_h
    }

    /// Leakage factor `sigma = 1 - L_m^2 / (L_s L_r)`.
    pub fn sigma(&self) -> f64 {
        1.0 - self.lm_h * self.lm_h / (self.ls_h() * self.lr_h())
    }

    fn validate(&self, name: &str) -> Result<(), PlantError> {
        check(self.rs_ohm >= 0.0, name, "rs_ohm", self.rs_ohm, "a resistance >= 0 [ohm]")?;
        check(self.rr_ohm > 0.0, name, "rr_ohm", self.rr_ohm, "a positive resistance [ohm]")?;
        check(self.lls_h > 0.0, name, "lls_h", self.lls_h, "a positive inductance [H]")?;
        check(self.llr_h > 0.0, name, "llr_h", self.llr_h, "a positive inductance [H]")?;
        check(self.lm_h > 0.0, name, "lm_h", self.lm_h, "a positive inductance [H]")?;
        check(self.pole_pairs >= 1.0, name, "pole_pairs", self.pole_pairs, "at least 1")?;
        check(self.frequency_hz > 0.0, name, "frequency_hz", self.frequency_hz, "a positive frequency [Hz]")
    }
}

/// Per-unit machine data (machine base), as REFERENCES.md §3 gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DfigPu {
    /// Stator resistance [pu].
    pub rs: f64,
    /// Stator leakage [pu].
    pub lls: f64,
    /// Magnetizing [pu].
    pub lm: f64,
    /// Rotor resistance, referred [pu].
    pub rr: f64,
    /// Rotor leakage, referred [pu].
    pub llr: f64,
    /// Pole pairs.
    pub pole_pairs: f64,
}

impl DfigPu {
    /// The MathWorks 1.5 MW DFIG of the 9 MW wind-farm demo (REFERENCES.md §3).
    pub const MATHWORKS_1_5MW: Self = Self { rs: 0.023, lls: 0.18, lm: 2.9, rr: 0.016, llr: 0.16, pole_pairs: 3.0 };
}

/// The DFIG as a network component: stator terminals at a three-phase bus (star, neutral to
/// ground), rotor voltage and rotor speed as inputs.
pub struct Dfig {
    name: String,
    bus: [NodeId; 3],
    p: DfigParams,
    /// Rotor voltage, referred, in the machine frame [V] (set by the rotor-side converter).
    pub rotor_voltage: Cplx,
    /// Electrical rotor speed [rad/s] (set by the drive train).
    pub rotor_speed_rad_s: f64,
    w_s: f64,
    l_transient_h: f64,
    k_r: f64,
    /// `1 / L_r` [1/H] and `R_rotor / L_r` of the present crowbar state [1/s]: the rotor
    /// equations' divisions, formed when the state changes instead of every step.
    per_lr_h: f64,
    rr_per_lr_s: f64,
    stator: [RlCompanion; 3],
    g_damping_siemens: f64,
    emf_v: [f64; 3],
    psi_r: Cplx,
    psi_r_predicted: Cplx,
    dpsi_previous: Cplx,
    i_s: Cplx,
    v_s: Cplx,
    i_s_abc: [f64; 3],
    /// `e^{j theta}` of the machine frame at the step being solved.
    rotation: Cplx,
    /// Crowbar: its switch bit and resistance (referred) [ohm]; while closed the rotor is shorted
    /// through it and the converter's voltage is ignored.
    crowbar: Option<(SwitchId, f64)>,
    crowbar_on: bool,
    /// Phase voltage, EMF and current at t = 0 for the history terms (steady-state start).
    pending_history: Option<([f64; 3], [f64; 3], [f64; 3])>,
}

impl Dfig {
    /// A machine at rest (zero fluxes) at `bus`, rotor speed `rotor_speed_rad_s` (electrical).
    pub fn new(
        name: impl Into<String>,
        bus: [NodeId; 3],
        p: DfigParams,
        rotor_speed_rad_s: f64,
    ) -> Result<Self, PlantError> {
        let name = name.into();
        p.validate(&name)?;
        let lr = p.lr_h();
        let k_r = p.lm_h / lr;
        let mut machine = Self {
            name,
            bus,
            p,
            rotor_voltage: Cplx::default(),
            rotor_speed_rad_s,
            w_s: TAU * p.frequency_hz,
            l_transient_h: p.ls_h() - p.lm_h * k_r,
            k_r,
            per_lr_h: 1.0 / lr,
            rr_per_lr_s: 0.0,
            stator: [RlCompanion::new(p.rs_ohm + k_r * k_r * p.rr_ohm, p.ls_h() - p.lm_h * k_r); 3],
            g_damping_siemens: 0.0,
            emf_v: [0.0; 3],
            psi_r: Cplx::default(),
            psi_r_predicted: Cplx::default(),
            dpsi_previous: Cplx::default(),
            i_s: Cplx::default(),
            v_s: Cplx::default(),
            i_s_abc: [0.0; 3],
            rotation: Cplx::new(1.0, 0.0),
            pending_history: None,
            crowbar: None,
            crowbar_on: false,
        };
        machine.rr_per_lr_s = machine.rr_per_lr();
        Ok(machine)
    }

    /// Add a crowbar of `r_ohm` (referred to the stator) switched by `switch`.
    pub fn with_crowbar(mut self, switch: SwitchId, r_ohm: f64) -> Result<Self, PlantError> {
        check(r_ohm > 0.0, &self.name, "crowbar_r_ohm", r_ohm, "a positive resistance [ohm]")?;
        self.crowbar = Some((switch, r_ohm));
        Ok(self)
    }

    /// True while the crowbar shorts the rotor.
    pub fn crowbar_on(&self) -> bool {
        self.crowbar_on
    }

    /// Rotor circuit resistance: the winding, plus the crowbar while it is on [ohm].
    fn rotor_r(&self) -> f64 {
        self.p.rr_ohm + self.crowbar.filter(|_| self.crowbar_on).map_or(0.0, |c| c.1)
    }

    /// `R_rotor / L_r` of the present crowbar state [1/s] (kept in `rr_per_lr_s`).
    fn rr_per_lr(&self) -> f64 {
        self.rotor_r() * self.per_lr_h
    }

    /// The rotor voltage the rotor sees: the converter's, or 0 while the crowbar shorts it.
    fn v_r(&self) -> Cplx {
        if self.crowbar_on {
            Cplx::new(0.0, 0.0)
        } else {
            self.rotor_voltage
        }
    }

    /// The stator branch resistance `R_s + k^2 R_rotor` for a crowbar state [ohm].
    fn stator_r(&self, crowbar_on: bool) -> f64 {
        let rr = self.p.rr_ohm + self.crowbar.filter(|_| crowbar_on).map_or(0.0, |c| c.1);
        self.p.rs_ohm + self.k_r * self.k_r * rr
    }

    /// Machine parameters.
    pub fn params(&self) -> &DfigParams {
        &self.p
    }

    /// `e^{j theta}` of the machine frame after the last step (rotates machine-frame vectors to
    /// the stationary frame).
    pub fn frame_rotation(&self) -> Cplx {
        self.rotation
    }

    /// Frame angle at `t_s`.
    fn theta(&self, t_s: f64) -> f64 {
        self.w_s * t_s
    }

    /// `dpsi_r/dt` at a state (rotor flux, stator current).
    fn dpsi(&self, psi_r: Cplx, i_s: Cplx) -> Cplx {
        let i_r = self.rotor_current_of(psi_r, i_s);
        let slip_w = self.w_s - self.rotor_speed_rad_s;
        self.v_r() - i_r * self.rotor_r() - J * psi_r * slip_w
    }

    fn rotor_current_of(&self, psi_r: Cplx, i_s: Cplx) -> Cplx {
        (psi_r - i_s * self.p.lm_h) * self.per_lr_h
    }

    /// The EMF behind the transient inductance for a rotor flux.
    fn emf(&self, psi_r: Cplx) -> Cplx {
        let rr_lr = self.rr_per_lr_s;
        (self.v_r() - psi_r * rr_lr + J * psi_r * self.rotor_speed_rad_s) * self.k_r
    }

    /// Stator current (into the machine), machine frame [A].
    pub fn stator_current(&self) -> Cplx {
        self.i_s
    }

    /// Stator current phase values after the last step [A].
    pub fn stator_current_abc(&self) -> [f64; 3] {
        self.i_s_abc
    }

    /// Stator terminal voltage, machine frame [V].
    pub fn stator_voltage(&self) -> Cplx {
        self.v_s
    }

    /// Rotor current (into the rotor, referred), machine frame [A].
    pub fn rotor_current(&self) -> Cplx {
        self.rotor_current_of(self.psi_r, self.i_s)
    }

    /// Rotor flux, machine frame [Wb].
    pub fn rotor_flux(&self) -> Cplx {
        self.psi_r
    }

    /// Stator flux `L' i_s + k psi_r`, machine frame [Wb].
    pub fn stator_flux(&self) -> Cplx {
        self.i_s * self.l_transient_h + self.psi_r * self.k_r
    }

    /// Electromagnetic torque, motor convention (negative when generating) [N m]:
    /// `T = 1.5 p Im(psi_s* i_s)` (eq 3.9).
    pub fn torque_nm(&self) -> f64 {
        1.5 * self.p.pole_pairs * (self.stator_flux().conj() * self.i_s).im
    }

    /// Stator active and reactive power into the machine [W, var]: `1.5 v i*` (eq 3.13).
    pub fn stator_power(&self) -> (f64, f64) {
        let s = self.v_s * self.i_s.conj() * 1.5;
        (s.re, s.im)
    }

    /// Rotor active power into the rotor [W]: `1.5 Re(v_r i_r*)`.
    pub fn rotor_power_w(&self) -> f64 {
        1.5 * (self.v_r() * self.rotor_current().conj()).re
    }

    /// Put the machine in the steady state for stator voltage `v_s` (machine frame), the
    /// present rotor voltage and speed: solves eqs 3.1-3.4 with `d/dt = 0` for the currents.
    pub fn set_steady_state(&mut self, v_s: Cplx) {
        let (i_s, i_r) = steady_state_currents(&self.p, v_s, self.rotor_voltage, self.w_s, self.rotor_speed_rad_s);
        self.i_s = i_s;
        self.v_s = v_s;
        self.psi_r = i_r * self.p.lr_h() + i_s * self.p.lm_h;
        self.psi_r_predicted = self.psi_r;
        self.dpsi_previous = self.dpsi(self.psi_r, self.i_s);
        self.i_s_abc = dq_to_abc(i_s, 0.0);
        let e = dq_to_abc(self.emf(self.psi_r), 0.0);
        self.emf_v = e;
        self.pending_history = Some((dq_to_abc(v_s, 0.0), e, self.i_s_abc));
    }
}

/// Steady-state stator and rotor currents for stator voltage `v_s` and rotor voltage `v_r`
/// (both in the frame at `w_s`), from `v_s = R_s i_s + j w_s psi_s`,
/// `v_r = R_r i_r + j (w_s - w_r) psi_r`.
pub fn steady_state_currents(p: &DfigParams, v_s: Cplx, v_r: Cplx, w_s: f64, w_r: f64) -> (Cplx, Cplx) {
    let ws = w_s;
    let wsl = w_s - w_r;
    // [a11 a12; a21 a22] [i_s; i_r] = [v_s; v_r]
    let a11 = Cplx::new(p.rs_ohm, ws * p.ls_h());
    let a12 = Cplx::new(0.0, ws * p.lm_h);
    let a21 = Cplx::new(0.0, wsl * p.lm_h);
    let a22 = Cplx::new(p.rr_ohm, wsl * p.lr_h());
    let det = a11 * a22 - a12 * a21;
    let i_s = (v_s * a22 - a12 * v_r) / det;
    let i_r = (a11 * v_r - a21 * v_s) / det;
    (i_s, i_r)
}

impl Component for Dfig {
    fn name(&self) -> &str {
        &self.name
    }
    fn init(&mut self, ctx: &InitContext) -> Result<(), PlantError> {
        self.g_damping_siemens = ctx.damping_conductance(self.l_transient_h);
        let (v, e, i) = self.pending_history.take().unwrap_or(([0.0; 3], [0.0; 3], [0.0; 3]));
        for ph in 0..3 {
            // u(0) = v - e across the branch: the first step starts from the steady state.
            self.stator[ph].init(ctx.dt_s, v[ph] - e[ph], i[ph]);
        }
        Ok(())
    }
    fn stamp_matrix(&self, st: &mut Stamper<'_>, switches: SwitchState) {
        let crowbar = self.crowbar.is_some_and(|c| switches.closed(c.0));
        let g = self.stator[0].conductance_with(self.stator_r(crowbar)) + self.g_damping_siemens;
        for &n in &self.bus {
            st.conductance(n, GROUND, g);
        }
    }
    fn stamp_rhs(&mut self, rhs: &mut Rhs<'_>, ctx: &StepContext) {
        let crowbar = self.crowbar.is_some_and(|c| ctx.switches.closed(c.0));
        if crowbar != self.crowbar_on {
            self.crowbar_on = crowbar;
            self.rr_per_lr_s = self.rr_per_lr();
            let r = self.stator_r(crowbar);
            self.stator.iter_mut().for_each(|b| b.set_resistance(r));
        }
        self.rotation = expj(self.theta(ctx.t_s));
        self.emf_v = abc_of(self.emf(self.psi_r_predicted) * self.rotation);
        for ((&n, branch), &e) in self.bus.iter().zip(&self.stator).zip(&self.emf_v) {
            // Current leaving the node into the machine: G (v - e) + h.
            rhs.current(GROUND, n, (branch.g_siemens + self.g_damping_siemens) * e - branch.history_a);
        }
    }
    fn post_step(&mut self, sol: &Solution<'_>, ctx: &StepContext) {
        let v_abc = self.bus.map(|n| sol.v(n));
        for ((i, branch), (v, e)) in self.i_s_abc.iter_mut().zip(&mut self.stator).zip(v_abc.iter().zip(&self.emf_v)) {
            *i = branch.step(v - e);
        }
        let back = self.rotation.conj();
        self.i_s = alpha_beta(self.i_s_abc) * back;
        self.v_s = alpha_beta(v_abc) * back;
        // Trapezoidal corrector for the rotor flux given the new stator current (linear in
        // psi_r, solved exactly), then an Adams-Bashforth-2 predictor for the next step's EMF.
        let h = 0.5 * ctx.dt_s;
        let rr_lr = self.rr_per_lr_s;
        let slip_w = self.w_s - self.rotor_speed_rad_s;
        let forced = self.v_r() + self.i_s * (rr_lr * self.p.lm_h);
        let rhs = self.psi_r + self.dpsi_previous * h + forced * h;
        let d = Cplx::new(1.0 + h * rr_lr, h * slip_w);
        let psi_new = rhs * d.conj() * (1.0 / d.norm_sqr());
        let dpsi_new = self.dpsi(psi_new, self.i_s);
        self.psi_r_predicted = psi_new + dpsi_new * (1.5 * ctx.dt_s) - self.dpsi_previous * (0.5 * ctx.dt_s);
        self.psi_r = psi_new;
        self.dpsi_previous = dpsi_new;
    }
    any_component!();
}
