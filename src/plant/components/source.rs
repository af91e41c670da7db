//! Thevenin voltage sources: an EMF behind a series R-L (or R), as a Norton equivalent.

use super::any_component;
use super::companion::RlCompanion;
use crate::plant::error::{check, PlantError};
use crate::plant::network::{Component, InitContext, NodeId, Rhs, Solution, Stamper, StepContext, SwitchState, GROUND};
use std::f64::consts::TAU;

/// An EMF waveform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Waveform {
    /// Constant [V].
    Dc(f64),
    /// `amplitude cos(2 pi f t + phase)`.
    Cosine {
        /// Peak [V].
        amplitude_v: f64,
        /// Frequency [Hz].
        frequency_hz: f64,
        /// Phase [rad].
        phase_rad: f64,
    },
}

impl Waveform {
    /// Value at `t_s` [V].
    pub fn at(&self, t_s: f64) -> f64 {
        match *self {
            Self::Dc(v) => v,
            Self::Cosine { amplitude_v, frequency_hz, phase_rad } => {
                amplitude_v * (TAU * frequency_hz * t_s + phase_rad).cos()
            }
        }
    }
}

/// A single-phase Thevenin source from `neg` to `pos`: EMF `scale * e(t)` behind `r_ohm` in
/// series with `l_h` ([`RlCompanion`]; pure resistive when `l_h = 0`).
#[derive(Debug, Clone)]
pub struct VoltageSource {
    name: String,
    pos: NodeId,
    neg: NodeId,
    emf: Waveform,
    /// Multiplier of the EMF (1 = nominal): a voltage sag is a scale below 1.
    pub scale: f64,
    l_h: f64,
    branch: RlCompanion,
    g_damping_siemens: f64,
    emf_v: f64,
    initial: (f64, f64),
}

impl VoltageSource {
    /// A source with waveform `emf` behind `r_ohm > 0` (or `r_ohm >= 0` with `l_h > 0`).
    pub fn new(
        name: impl Into<String>,
        pos: NodeId,
        neg: NodeId,
        emf: Waveform,
        r_ohm: f64,
        l_h: f64,
    ) -> Result<Self, PlantError> {
        let name = name.into();
        check(r_ohm >= 0.0, &name, "r_ohm", r_ohm, "a resistance >= 0 [ohm]")?;
        check(l_h >= 0.0, &name, "l_h", l_h, "an inductance >= 0 [H]")?;
        check(r_ohm > 0.0 || l_h > 0.0, &name, "r_ohm", r_ohm, "a positive series impedance (r_ohm or l_h)")?;
        let branch = RlCompanion::new(r_ohm, l_h);
        Ok(Self {
            name,
            pos,
            neg,
            emf,
            scale: 1.0,
            l_h,
            branch,
            g_damping_siemens: 0.0,
            emf_v: 0.0,
            initial: (0.0, 0.0),
        })
    }

    /// A DC source of `v` volts behind `r_ohm`.
    pub fn dc(name: impl Into<String>, pos: NodeId, neg: NodeId, v: f64, r_ohm: f64) -> Result<Self, PlantError> {
        Self::new(name, pos, neg, Waveform::Dc(v), r_ohm, 0.0)
    }

    /// Start at t = 0 delivering `current_a` into `pos` with `branch_v` across the series
    /// impedance (EMF minus terminal voltage): a steady-state start.
    pub fn set_initial(&mut self, current_a: f64, branch_v: f64) {
        self.initial = (current_a, branch_v);
    }

    /// Stamp the Norton injection for an EMF value `emf_v` (before scaling) of this step.
    fn stamp_emf(&mut self, rhs: &mut Rhs<'_>, emf_v: f64) {
        self.emf_v = self.scale * emf_v;
        let g = self.branch.g_siemens + self.g_damping_siemens;
        rhs.current(self.neg, self.pos, g * self.emf_v + self.branch.history_a);
    }

    /// Current delivered into `pos` after the last step [A] (without the damping resistor's).
    pub fn current(&self) -> f64 {
        self.branch.current_a
    }
}

impl Component for VoltageSource {
    fn name(&self) -> &str {
        &self.name
    }
    fn init(&mut self, ctx: &InitContext) -> Result<(), PlantError> {
        self.branch.init(ctx.dt_s, self.initial.1, self.initial.0);
        self.g_damping_siemens = ctx.damping_conductance(self.l_h);
        self.emf_v = self.scale * self.emf.at(0.0);
        Ok(())
    }
    fn stamp_matrix(&self, st: &mut Stamper<'_>, _: SwitchState) {
        st.conductance(self.pos, self.neg, self.branch.g_siemens + self.g_damping_siemens);
    }
    fn stamp_rhs(&mut self, rhs: &mut Rhs<'_>, ctx: &StepContext) {
        self.stamp_emf(rhs, self.emf.at(ctx.t_s));
    }
    fn post_step(&mut self, sol: &Solution<'_>, _: &StepContext) {
        // The series branch sees u = e - v.
        self.branch.step(self.emf_v - (sol.v(self.pos) - sol.v(self.neg)));
    }
    any_component!();
}

/// A balanced three-phase Thevenin source (grid equivalent), star-connected with grounded
/// neutral: phase EMFs `scale * sqrt(2/3) V_ll cos(w t + phase - k 2 pi / 3)` behind `r + jwL` each.
pub struct ThreePhaseSource {
    name: String,
    phases: [VoltageSource; 3],
    amplitude_v: f64,
    frequency_hz: f64,
    phase_rad: f64,
}

impl ThreePhaseSource {
    /// A source of RMS line-to-line voltage `v_rms_ll_v` at `frequency_hz`, phase-a angle
    /// `phase_rad`, behind `r_ohm` and `l_h` per phase, on the bus `nodes` (a, b, c).
    pub fn new(
        name: impl Into<String>,
        nodes: [NodeId; 3],
        v_rms_ll_v: f64,
        frequency_hz: f64,
        phase_rad: f64,
        r_ohm: f64,
        l_h: f64,
    ) -> Result<Self, PlantError> {
        let name = name.into();
        check(v_rms_ll_v >= 0.0, &name, "v_rms_ll_v", v_rms_ll_v, "a voltage >= 0 [V]")?;
        check(frequency_hz > 0.0, &name, "frequency_hz", frequency_hz, "a positive frequency [Hz]")?;
        let amplitude_v = v_rms_ll_v * (2.0f64 / 3.0).sqrt();
        let mut phases = Vec::with_capacity(3);
        for (k, node) in nodes.into_iter().enumerate() {
            let emf = Waveform::Cosine { amplitude_v, frequency_hz, phase_rad: phase_rad - k as f64 * TAU / 3.0 };
            phases.push(VoltageSource::new(format!("{name}.{}", ["a", "b", "c"][k]), node, GROUND, emf, r_ohm, l_h)?);
        }
        let phases: [VoltageSource; 3] = phases.try_into().unwrap_or_else(|_| unreachable!("three phases"));
        Ok(Self { name, phases, amplitude_v, frequency_hz, phase_rad })
    }

    /// Scale all three EMFs (1 = nominal; 0.85 = a 0.15 pu sag).
    pub fn set_scale(&mut self, scale: f64) {
        self.phases.iter_mut().for_each(|p| p.scale = scale);
    }

    /// Start from a steady state: per phase the current delivered into the bus and the voltage
    /// across the source impedance at t = 0.
    pub fn set_initial(&mut self, currents_a: [f64; 3], branch_v: [f64; 3]) {
        for (k, p) in self.phases.iter_mut().enumerate() {
            p.set_initial(currents_a[k], branch_v[k]);
        }
    }

    /// Phase currents delivered into the bus [A].
    pub fn currents(&self) -> [f64; 3] {
        self.phases.each_ref().map(VoltageSource::current)
    }
}

impl Component for ThreePhaseSource {
    fn name(&self) -> &str {
        &self.name
    }
    fn init(&mut self, ctx: &InitContext) -> Result<(), PlantError> {
        self.phases.iter_mut().try_for_each(|p| p.init(ctx))
    }
    fn stamp_matrix(&self, st: &mut Stamper<'_>, s: SwitchState) {
        self.phases.iter().for_each(|p| p.stamp_matrix(st, s));
    }
    fn stamp_rhs(&mut self, rhs: &mut Rhs<'_>, ctx: &StepContext) {
        // One sin/cos for the three phases: cos(x - k 2pi/3) = cos x cos(k 2pi/3) + sin x sin(k 2pi/3).
        let (s, c) = crate::frames::trig::sin_cos(TAU * self.frequency_hz * ctx.t_s + self.phase_rad);
        let h = 0.5 * 3.0f64.sqrt();
        let emf = [c, -0.5 * c + h * s, -0.5 * c - h * s].map(|x| self.amplitude_v * x);
        for (p, e) in self.phases.iter_mut().zip(emf) {
            p.stamp_emf(rhs, e);
        }
    }
    fn post_step(&mut self, sol: &Solution<'_>, ctx: &StepContext) {
        self.phases.iter_mut().for_each(|p| p.post_step(sol, ctx));
    }
    any_component!();
}
