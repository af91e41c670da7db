//! A voltage-dependent load element (one phase of a feeder load, between two nodes or a node
//! and ground): constant PQ, I or Z with OpenDSS's low- and high-voltage regions
//! ([`VoltageLaw`]).
//!
//! The element is a fixed parallel G-L (or G-C) branch in the conductance matrix, sized to the
//! admittance it draws at its initial voltage, plus a current injection for the rest:
//! `(scale(v) / scale_0 - 1) i_branch`, where `v` is the element's voltage magnitude estimated
//! each step from the voltage and its value a quarter cycle earlier (`|U|^2 = u(t)^2 +
//! u(t - T/4)^2` for a sinusoid) and `i_branch` is extrapolated to the step being solved.
//! In the steady state of the initial operating point the injection is zero and the element is
//! exactly its impedance; when the voltage moves, the injection makes it follow its law
//! (DESIGN.md §5: constant-power and constant-current parts as injections updated each step).

use super::any_component;
use super::companion::RlCompanion;
use crate::plant::error::{check, PlantError};
use crate::plant::feeder::circuit::VoltageLaw;
use crate::plant::network::{
    Component, InitContext, NodeId, Rhs, Solution, Stamper, StepContext, SwitchId, SwitchState,
};
use num_complex::Complex64 as Cplx;
use std::f64::consts::{SQRT_2, TAU};

/// Time constant of the filter on the load's voltage estimate [s]: a quarter of a 60 Hz cycle,
/// so that the injection follows a sag within a cycle without ringing on the estimate.
const VOLTAGE_FILTER_S: f64 = 0.004;

#[derive(Debug, Clone)]
enum Reactive {
    None,
    Inductor(RlCompanion),
    Capacitor { g_siemens: f64, history_a: f64, voltage_v: f64, current_a: f64 },
}

/// One phase element of a feeder load (see the module docs).
#[derive(Debug, Clone)]
pub struct FeederLoad {
    name: String,
    a: NodeId,
    b: NodeId,
    switch: Option<SwitchId>,
    frequency_hz: f64,
    /// `1 / (sqrt 2 v_base)^2`: the estimate's `u^2 + u(t - T/4)^2` in pu^2.
    inv_peak_sq: f64,
    law: VoltageLaw,
    /// The scale the fixed branch is sized for.
    scale_0: f64,
    g_siemens: f64,
    b_siemens: f64,
    reactive: Reactive,
    initial_u: Cplx,
    dt_s: f64,
    /// Past element voltages, a ring of a little more than a quarter cycle.
    ring: Vec<f64>,
    head: usize,
    /// A quarter cycle in steps, as whole steps and the fraction of one more.
    quarter_steps: (usize, f64),
    scale: f64,
    filter: f64,
    branch_now_a: f64,
    branch_prev_a: f64,
    injection_a: f64,
}

impl FeederLoad {
    /// A load element drawing `scale(v) y_eq_s U` between `a` and `b`, its fixed branch sized
    /// for the initial element voltage `initial_u` [V rms phasor]. With `switch`, it conducts
    /// only while that switch is closed.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: impl Into<String>,
        a: NodeId,
        b: NodeId,
        switch: Option<SwitchId>,
        frequency_hz: f64,
        y_eq_s: Cplx,
        v_base_v: f64,
        law: VoltageLaw,
        initial_u: Cplx,
    ) -> Result<Self, PlantError> {
        let name = name.into();
        check(v_base_v > 0.0, &name, "v_base_v", v_base_v, "a positive rated voltage [V]")?;
        check(frequency_hz > 0.0, &name, "frequency_hz", frequency_hz, "a positive frequency [Hz]")?;
        check(y_eq_s.re >= 0.0, &name, "g_siemens", y_eq_s.re, "a load drawing active power")?;
        let scale_0 = law.scale(initial_u.norm() / v_base_v);
        let y = y_eq_s * scale_0;
        Ok(Self {
            name,
            a,
            b,
            switch,
            frequency_hz,

            inv_peak_sq: 1.0 / (2.0 * v_base_v * v_base_v),
            law,
            scale_0,
            g_siemens: y.re,
            b_siemens: y.im,
            reactive: Reactive::None,
            initial_u,
            dt_s: 0.0,
            ring: Vec::new(),
            head: 0,
            quarter_steps: (0, 0.0),
            scale: scale_0,
            filter: 0.0,
            branch_now_a: 0.0,
            branch_prev_a: 0.0,
            injection_a: 0.0,
        })
    }

    fn closed(&self, s: SwitchState) -> bool {
        self.switch.is_none_or(|sw| s.closed(sw))
    }

    /// The current the element draws from `a` to `b` in the last step [A].
    pub fn current(&self) -> f64 {
        self.branch_now_a + self.injection_a
    }

    /// The square of the voltage magnitude estimate [pu^2 of the rated voltage].
    fn magnitude_sq_pu(&self, u: f64) -> f64 {
        let n = self.ring.len();
        let (k, frac) = self.quarter_steps;
        // ring[head] is the previous step's sample (t - dt); at(j) is t - (j + 1) dt.
        let at = |j: usize| self.ring[if self.head >= j { self.head - j } else { self.head + n - j }];
        let delayed = at(k.max(1) - 1) * (1.0 - frac) + at(k) * frac;
        (u * u + delayed * delayed) * self.inv_peak_sq
    }

    fn reset_reactive(&mut self, u: f64, i: f64) {
        let w = TAU * self.frequency_hz;
        self.reactive = if self.b_siemens < 0.0 {
            let mut l = RlCompanion::new(0.0, -1.0 / (w * self.b_siemens));
            l.init(self.dt_s, u, i);
            Reactive::Inductor(l)
        } else if self.b_siemens > 0.0 {
            let g = 2.0 * self.b_siemens / w / self.dt_s;
            Reactive::Capacitor { g_siemens: g, history_a: -(g * u + i), voltage_v: u, current_a: i }
        } else {
            Reactive::None
        };
    }
}

impl Component for FeederLoad {
    fn name(&self) -> &str {
        &self.name
    }
    fn init(&mut self, ctx: &InitContext) -> Result<(), PlantError> {
        self.dt_s = ctx.dt_s;
        let w = TAU * self.frequency_hz;
        let quarter = 0.25 / self.frequency_hz / ctx.dt_s;
        self.quarter_steps = (quarter.floor() as usize, quarter.fract());
        let n = quarter.ceil() as usize + 2;
        // The past quarter cycle of the initial steady state, newest at t = 0.
        let u0 = self.initial_u;
        let u = |t: f64| SQRT_2 * (u0 * Cplx::from_polar(1.0, w * t)).re;
        self.ring = (0..n).map(|j| u(-(j as f64) * ctx.dt_s)).collect();
        self.ring.reverse();
        self.head = n - 1;
        self.filter = 1.0 - (-ctx.dt_s / VOLTAGE_FILTER_S).exp();
        let y = Cplx::new(self.g_siemens, self.b_siemens);
        let i = |t: f64| SQRT_2 * (u0 * y * Cplx::from_polar(1.0, w * t)).re;
        let i_reactive = SQRT_2 * (u0 * Cplx::new(0.0, self.b_siemens)).re;
        self.reset_reactive(u(0.0), i_reactive);
        self.branch_now_a = i(0.0);
        self.branch_prev_a = i(-ctx.dt_s);
        Ok(())
    }
    fn stamp_matrix(&self, st: &mut Stamper<'_>, s: SwitchState) {
        if !self.closed(s) {
            return;
        }
        let g_reactive = match &self.reactive {
            Reactive::None => 0.0,
            Reactive::Inductor(l) => l.g_siemens,
            Reactive::Capacitor { g_siemens, .. } => *g_siemens,
        };
        st.conductance(self.a, self.b, self.g_siemens + g_reactive);
    }
    fn stamp_rhs(&mut self, rhs: &mut Rhs<'_>, ctx: &StepContext) {
        if !self.closed(ctx.switches) {
            return;
        }
        let history = match &self.reactive {
            Reactive::None => 0.0,
            Reactive::Inductor(l) => l.history_a,
            Reactive::Capacitor { history_a, .. } => *history_a,
        };
        let predicted = 2.0 * self.branch_now_a - self.branch_prev_a;
        self.injection_a = (self.scale / self.scale_0 - 1.0) * predicted;
        rhs.current(self.a, self.b, history + self.injection_a);
    }
    fn post_step(&mut self, sol: &Solution<'_>, ctx: &StepContext) {
        let u = sol.v(self.a) - sol.v(self.b);
        let v2_pu = self.magnitude_sq_pu(u);
        self.head = if self.head + 1 == self.ring.len() { 0 } else { self.head + 1 };
        self.ring[self.head] = u;
        if !self.closed(ctx.switches) {
            self.reset_reactive(u, 0.0);
            (self.branch_now_a, self.branch_prev_a, self.injection_a) = (0.0, 0.0, 0.0);
            return;
        }
        self.scale += self.filter * (self.law.scale_of_square(v2_pu) - self.scale);
        let i_reactive = match &mut self.reactive {
            Reactive::None => 0.0,
            Reactive::Inductor(l) => l.step(u),
            Reactive::Capacitor { g_siemens, history_a, voltage_v, current_a } => {
                *voltage_v = u;
                *current_a = *g_siemens * u + *history_a;
                *history_a = -(*g_siemens * u + *current_a);
                *current_a
            }
        };
        self.branch_prev_a = self.branch_now_a;
        self.branch_now_a = self.g_siemens * u + i_reactive;
    }
    any_component!();
}
