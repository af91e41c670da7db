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
//!
//! A feeder's load elements are one component ([`Bank`]): they share the frequency and the
//! step, so one ring holds their past voltages, a row of every element per step, and the
//! quarter-cycle lookup is found once a step for all of them.

use super::any_component;
use super::Bank;
use crate::plant::error::{check, PlantError};
use crate::plant::feeder::circuit::VoltageLaw;
use crate::plant::feeder::model::LoadModel;
use crate::plant::network::{
    Component, InitContext, NodeId, Rhs, Solution, Stamper, StepContext, SwitchId, SwitchState,
};
use num_complex::Complex64 as Cplx;
use std::f64::consts::{SQRT_2, TAU};

/// Time constant of the filter on the load's voltage estimate [s]: a quarter of a 60 Hz cycle,
/// so that the injection follows a sag within a cycle without ringing on the estimate.
const VOLTAGE_FILTER_S: f64 = 0.004;

/// The element's reactive branch as a trapezoidal companion, one form for both kinds:
/// `i = g u + h`, then `h = c_u u + c_i i`. An inductance `L`: `g = dt / 2L`, `c_u = g`,
/// `c_i = g 2L/dt` (1); a capacitance `C`: `g = 2C / dt`, `c_u = -g`, `c_i = -1`; none: zeros.
/// The step then has no branch on the kind.
#[derive(Debug, Clone, Copy, Default)]
struct Reactive {
    g_siemens: f64,
    c_u: f64,
    c_i: f64,
    history_a: f64,
}

impl Reactive {
    /// The branch of susceptance `b_siemens` at `w` [rad/s] for step `dt_s`, at voltage `u` and
    /// current `i`.
    fn new(b_siemens: f64, w: f64, dt_s: f64, u: f64, i: f64) -> Self {
        let (g, c_u, c_i) = if b_siemens < 0.0 {
            let k_ohm = 2.0 * (-1.0 / (w * b_siemens)) / dt_s;
            let g = 1.0 / k_ohm;
            (g, g, g * k_ohm)
        } else if b_siemens > 0.0 {
            let g = 2.0 * b_siemens / w / dt_s;
            (g, -g, -1.0)
        } else {
            (0.0, 0.0, 0.0)
        };
        Self { g_siemens: g, c_u, c_i, history_a: c_u * u + c_i * i }
    }

    /// Its current at voltage `u`; the history moves on.
    #[inline]
    fn step(&mut self, u: f64) -> f64 {
        let i = self.g_siemens * u + self.history_a;
        self.history_a = self.c_u * u + self.c_i * i;
        i
    }
}

/// One phase element of a feeder load: its terminals, its law and its branch's state.
#[derive(Debug, Clone)]
struct LoadElement {
    name: String,
    a: NodeId,
    b: NodeId,
    switch: Option<SwitchId>,
    /// `1 / (sqrt 2 v_base)^2`: the estimate's `u^2 + u(t - T/4)^2` in pu^2.
    inv_peak_sq: f64,
    law: VoltageLaw,
    /// The scale the fixed branch is sized for.
    scale_0: f64,
    g_siemens: f64,
    b_siemens: f64,
    reactive: Reactive,
    initial_u: Cplx,
    scale: f64,
    branch_now_a: f64,
    branch_prev_a: f64,
    injection_a: f64,
}

impl LoadElement {
    /// The bank steps its elements in runs of one law, so that the step's branches on the law
    /// are taken the same way element after element (interleaved laws cost a mispredicted
    /// branch an element); constant Z first, which needs no voltage estimate and no injection.
    fn step_order(&self) -> u8 {
        match self.law.model {
            LoadModel::ConstantZ => 0,
            LoadModel::ConstantPq => 1,
            LoadModel::ConstantI => 2,
        }
    }

    fn closed(&self, s: SwitchState) -> bool {
        self.switch.is_none_or(|sw| s.closed(sw))
    }

    fn reset_reactive(&mut self, u: f64, i: f64, w: f64, dt_s: f64) {
        self.reactive = Reactive::new(self.b_siemens, w, dt_s, u, i);
    }
}

/// Phase elements of feeder loads, one or a bank of them (see the module docs).
#[derive(Debug, Clone)]
pub struct FeederLoad {
    elements: Vec<LoadElement>,
    frequency_hz: f64,
    dt_s: f64,
    filter: f64,
    /// Elements `..dependent` are constant Z (sorted first, [`LoadElement::step_order`]): their
    /// branch is exactly their law, with no voltage estimate or injection.
    dependent: usize,
    /// Past voltages of the other elements: `rows` rows of each one's voltage, a ring of a
    /// little more than a quarter cycle; row `head` is the previous step's.
    ring: Vec<f64>,
    rows: usize,
    head: usize,
    /// A quarter cycle in steps, as whole steps and the fraction of one more.
    quarter_steps: (usize, f64),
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
        let element = LoadElement {
            name,
            a,
            b,
            switch,
            inv_peak_sq: 1.0 / (2.0 * v_base_v * v_base_v),
            law,
            scale_0,
            g_siemens: y.re,
            b_siemens: y.im,
            reactive: Reactive::default(),
            initial_u,
            scale: scale_0,
            branch_now_a: 0.0,
            branch_prev_a: 0.0,
            injection_a: 0.0,
        };
        Ok(Self {
            elements: vec![element],
            frequency_hz,
            dt_s: 0.0,
            filter: 0.0,
            dependent: 0,
            ring: Vec::new(),
            rows: 0,
            head: 0,
            quarter_steps: (0, 0.0),
        })
    }
}

impl Bank for FeederLoad {
    /// # Panics
    /// If `other`'s frequency is not this bank's (its elements share one quarter-cycle ring).
    fn push(&mut self, other: Self) -> usize {
        assert_eq!(self.frequency_hz, other.frequency_hz, "feeder loads of one bank share the frequency");
        let first = self.elements.len();
        self.elements.extend(other.elements);
        first
    }
}

impl Component for FeederLoad {
    fn name(&self) -> &str {
        &self.elements[0].name
    }
    fn init(&mut self, ctx: &InitContext) -> Result<(), PlantError> {
        let dt = ctx.dt_s;
        self.dt_s = dt;
        let w = TAU * self.frequency_hz;
        let quarter = 0.25 / self.frequency_hz / dt;
        self.quarter_steps = (quarter.floor() as usize, quarter.fract());
        self.filter = 1.0 - (-dt / VOLTAGE_FILTER_S).exp();
        self.elements.sort_by_key(LoadElement::step_order);
        let constant_z = |el: &LoadElement| el.law.model == LoadModel::ConstantZ;
        self.dependent = self.elements.iter().position(|el| !constant_z(el)).unwrap_or(self.elements.len());
        let (rows, n) = (quarter.ceil() as usize + 2, self.elements.len() - self.dependent);
        (self.rows, self.head) = (rows, rows - 1);
        self.ring = vec![0.0; rows * n];
        for (e, el) in self.elements.iter_mut().enumerate() {
            // The past quarter cycle of the initial steady state, newest (row `head`) at t = 0.
            let u0 = el.initial_u;
            let u = |t: f64| SQRT_2 * (u0 * Cplx::from_polar(1.0, w * t)).re;
            if let Some(e) = e.checked_sub(self.dependent) {
                for r in 0..rows {
                    self.ring[r * n + e] = u(-((rows - 1 - r) as f64) * dt);
                }
            }
            let y = Cplx::new(el.g_siemens, el.b_siemens);
            let i = |t: f64| SQRT_2 * (u0 * y * Cplx::from_polar(1.0, w * t)).re;
            let i_reactive = SQRT_2 * (u0 * Cplx::new(0.0, el.b_siemens)).re;
            el.reset_reactive(u(0.0), i_reactive, w, dt);
            el.branch_now_a = i(0.0);
            el.branch_prev_a = i(-dt);
        }
        Ok(())
    }
    fn stamp_matrix(&self, st: &mut Stamper<'_>, s: SwitchState) {
        for el in self.elements.iter().filter(|el| el.closed(s)) {
            st.conductance(el.a, el.b, el.g_siemens + el.reactive.g_siemens);
        }
    }
    fn stamp_rhs(&mut self, rhs: &mut Rhs<'_>, ctx: &StepContext) {
        let (constant_z, dependent) = self.elements.split_at_mut(self.dependent);
        for el in constant_z.iter().filter(|el| el.closed(ctx.switches)) {
            rhs.current(el.a, el.b, el.reactive.history_a);
        }
        for el in dependent.iter_mut().filter(|el| el.closed(ctx.switches)) {
            let history = el.reactive.history_a;
            let predicted = 2.0 * el.branch_now_a - el.branch_prev_a;
            el.injection_a = (el.scale / el.scale_0 - 1.0) * predicted;
            rhs.current(el.a, el.b, history + el.injection_a);
        }
    }
    fn post_step(&mut self, sol: &Solution<'_>, ctx: &StepContext) {
        let (w, dt) = (TAU * self.frequency_hz, self.dt_s);
        let (constant_z, dependent) = self.elements.split_at_mut(self.dependent);
        for el in constant_z {
            let u = sol.v(el.a) - sol.v(el.b);
            if el.closed(ctx.switches) {
                el.reactive.step(u);
            } else {
                el.reset_reactive(u, 0.0, w, dt);
            }
        }
        let (rows, n, head) = (self.rows, dependent.len(), self.head);
        let (k, frac) = self.quarter_steps;
        // Row `head` is the previous step's sample (t - dt); row at(j) is t - (j + 1) dt.
        let at = |j: usize| if head >= j { head - j } else { head + rows - j };
        let (near, far) = (at(k.max(1) - 1) * n, at(k) * n);
        let next = if head + 1 == rows { 0 } else { head + 1 };
        for (e, el) in dependent.iter_mut().enumerate() {
            let u = sol.v(el.a) - sol.v(el.b);
            let delayed = self.ring[near + e] * (1.0 - frac) + self.ring[far + e] * frac;
            let v2_pu = (u * u + delayed * delayed) * el.inv_peak_sq;
            self.ring[next * n + e] = u;
            if !el.closed(ctx.switches) {
                el.reset_reactive(u, 0.0, w, dt);
                (el.branch_now_a, el.branch_prev_a, el.injection_a) = (0.0, 0.0, 0.0);
                continue;
            }
            el.scale += self.filter * (el.law.scale_of_square(v2_pu) - el.scale);
            let i_reactive = el.reactive.step(u);
            el.branch_prev_a = el.branch_now_a;
            el.branch_now_a = el.g_siemens * u + i_reactive;
        }
        self.head = next;
    }
    any_component!();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::components::{SeriesRl, VoltageSource, Waveform};
    use crate::plant::network::{NetworkBuilder, GROUND};

    /// Six elements (constant PQ, I and Z; inductive, capacitive and resistive; grounded and
    /// between two nodes), one of them opened and closed again, stepped through a sag: as one
    /// bank they give the node voltages of six separate components, bit for bit.
    #[test]
    fn a_bank_steps_each_element_as_it_would_alone() {
        let run = |banked: bool| {
            let mut b = NetworkBuilder::new();
            let (src, bus) = (b.bus3("src"), b.bus3("bus"));
            let sag = b.switch("sag", false);
            for p in 0..3 {
                let emf = Waveform::Cosine { amplitude_v: 100.0, frequency_hz: 60.0, phase_rad: -2.1 * p as f64 };
                b.add(VoltageSource::new(format!("e{p}"), src[p], GROUND, emf, 0.2, 1e-3).unwrap());
                b.add(SeriesRl::new(format!("z{p}"), src[p], bus[p], 0.5, 2e-3).unwrap());
            }
            let poles = bus.iter().map(|&n| (n, GROUND)).collect();
            b.add(crate::plant::components::Breaker::new("sag", poles, sag, 2.0, 1e9).unwrap());
            let switch = b.switch("load", true);
            let law = |model| VoltageLaw { model, vlow_pu: 0.5, vmin_pu: 0.9, vmax_pu: 1.1 };
            let elements = [
                (bus[0], GROUND, None, Cplx::new(0.02, -0.01), LoadModel::ConstantPq),
                (bus[1], GROUND, None, Cplx::new(0.01, 0.005), LoadModel::ConstantI),
                (bus[2], GROUND, Some(switch), Cplx::new(0.03, 0.0), LoadModel::ConstantZ),
                (bus[0], bus[1], None, Cplx::new(0.01, -0.02), LoadModel::ConstantPq),
                (bus[1], bus[2], Some(switch), Cplx::new(0.015, 0.01), LoadModel::ConstantI),
                (bus[2], bus[0], None, Cplx::new(0.005, -0.001), LoadModel::ConstantZ),
            ];
            let loads = elements.iter().enumerate().map(|(k, &(a, n, sw, y, model))| {
                let u = Cplx::from_polar(70.0, -2.1 * k as f64);
                FeederLoad::new(format!("l{k}"), a, n, sw, 60.0, y, 70.0, law(model), u).unwrap()
            });
            if banked {
                b.add(FeederLoad::bank(loads).unwrap());
            } else {
                // In the bank's order: its injections are added run by run.
                let mut loads: Vec<_> = loads.collect();
                loads.sort_by_key(|l| l.elements[0].step_order());
                for l in loads {
                    b.add(l);
                }
            }
            let mut net = b.build(50e-6).unwrap();
            let mut out = Vec::new();
            for step in 0..3000 {
                match step {
                    500 => net.set_switch(sag, true),
                    1000 => net.set_switch(switch, false),
                    1500 => net.set_switch(sag, false),
                    2000 => net.set_switch(switch, true),
                    _ => {}
                }
                net.step().unwrap();
                out.extend(bus.iter().map(|&n| net.voltage(n).to_bits()));
            }
            out
        };
        let (alone, banked) = (run(false), run(true));
        assert!(alone.iter().any(|&v| f64::from_bits(v).abs() > 10.0));
        assert_eq!(alone, banked);
    }
}
