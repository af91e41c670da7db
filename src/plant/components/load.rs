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
    Component, InitContext, NodeId, Rhs, Solution, Stamper, StepContext, SwitchId, SwitchState, GROUND,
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
    /// Never ground ([`FeederLoad::new`] turns an element from ground around).
    a: NodeId,
    b: NodeId,
    /// The matrix indices of `a` and `b` (`ib` unused when `b` is ground), set at `init`.
    ia: usize,
    ib: usize,
    /// The bit of the element's switch in a [`SwitchState`], 0 for an element without one:
    /// closed when `state & mask == mask` in word `mask_word`, with no branch on the switch's
    /// presence.
    mask: u64,
    mask_word: usize,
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
}

impl LoadElement {
    /// The bank steps its elements in runs of one law and one kind of connection (to ground or
    /// between two nodes), each run a loop of its own with no branch on either; constant Z
    /// first, which needs no voltage estimate and no injection.
    fn step_order(&self) -> usize {
        let law = match self.law.model {
            LoadModel::ConstantZ => 0,
            LoadModel::ConstantPq => 1,
            LoadModel::ConstantI => 2,
        };
        2 * law + usize::from(self.b != GROUND)
    }

    #[inline]
    fn closed(&self, s: SwitchState) -> bool {
        s.word(self.mask_word) & self.mask == self.mask
    }

    /// The element's voltage `u_a - u_b` [V]; `DELTA` false for an element to ground.
    #[inline(always)]
    fn voltage<const DELTA: bool>(&self, sol: &Solution<'_>) -> f64 {
        if DELTA {
            sol.at(self.ia) - sol.at(self.ib)
        } else {
            sol.at(self.ia)
        }
    }

    /// Draw `i_a` from `a` into `b` (ground unless `DELTA`).
    #[inline(always)]
    fn inject<const DELTA: bool>(&self, rhs: &mut Rhs<'_>, i_a: f64) {
        if DELTA {
            rhs.between(self.ia, self.ib, i_a);
        } else {
            rhs.to_ground(self.ia, i_a);
        }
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
    /// The elements sorted by [`LoadElement::step_order`]: run `k` is `starts[k]..starts[k + 1]`.
    /// Runs 0 and 1 are constant Z: their branch is exactly their law, with no voltage estimate
    /// or injection; the others, from `starts[2]`, are the voltage-dependent elements.
    starts: [usize; 7],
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
        // An element is the same branch either way round: keep the ground terminal second.
        let (a, b, initial_u) = if a == GROUND { (b, a, -initial_u) } else { (a, b, initial_u) };
        let element = LoadElement {
            name,
            a,
            b,
            ia: 0,
            ib: 0,
            mask: switch.map_or(0, |s| s.word_bit().1),
            mask_word: switch.map_or(0, |s| s.word_bit().0),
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
        };
        Ok(Self {
            elements: vec![element],
            frequency_hz,
            dt_s: 0.0,
            filter: 0.0,
            starts: [0; 7],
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
        for (k, start) in self.starts.iter_mut().enumerate() {
            *start = self.elements.iter().take_while(|el| el.step_order() < k).count();
        }
        for el in &mut self.elements {
            // Ground is only ever `b` (`new`), and `ib` is not read for a grounded element.
            (el.ia, el.ib) = (el.a.index().unwrap_or(0), el.b.index().unwrap_or(0));
        }
        let dependent = self.starts[2];
        let (rows, n) = (quarter.ceil() as usize + 2, self.elements.len() - dependent);
        (self.rows, self.head) = (rows, rows - 1);
        self.ring = vec![0.0; rows * n];
        for (e, el) in self.elements.iter_mut().enumerate() {
            // The past quarter cycle of the initial steady state, newest (row `head`) at t = 0.
            let u0 = el.initial_u;
            let u = |t: f64| SQRT_2 * (u0 * Cplx::from_polar(1.0, w * t)).re;
            if let Some(e) = e.checked_sub(dependent) {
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
        let s = ctx.switches;
        let [z, z_delta, pq, pq_delta, i, i_delta] = runs(&mut self.elements, &self.starts);
        stamp_constant_z::<false>(z, rhs, s);
        stamp_constant_z::<true>(z_delta, rhs, s);
        stamp_dependent::<false>(pq, rhs, s);
        stamp_dependent::<true>(pq_delta, rhs, s);
        stamp_dependent::<false>(i, rhs, s);
        stamp_dependent::<true>(i_delta, rhs, s);
    }
    fn post_step(&mut self, sol: &Solution<'_>, ctx: &StepContext) {
        let (s, w, dt) = (ctx.switches, TAU * self.frequency_hz, self.dt_s);
        let columns = self.elements.len() - self.starts[2];
        let [z, z_delta, pq, pq_delta, i, i_delta] = runs(&mut self.elements, &self.starts);
        post_constant_z::<false>(z, sol, s, w, dt);
        post_constant_z::<true>(z_delta, sol, s, w, dt);
        let (rows, head) = (self.rows, self.head);
        let (k, frac) = self.quarter_steps;
        // Row `head` is the previous step's sample (t - dt); row at(j) is t - (j + 1) dt.
        let at = |j: usize| if head >= j { head - j } else { head + rows - j };
        let next = if head + 1 == rows { 0 } else { head + 1 };
        let mut delay = Delay { ring: &mut self.ring, columns, rows: [at(k.max(1) - 1), at(k), next], frac };
        let post = Post { sol, switches: s, filter: self.filter, w, dt };
        let mut column = 0;
        column += post.dependent::<false>(pq, LoadModel::ConstantPq, &mut delay, column);
        column += post.dependent::<true>(pq_delta, LoadModel::ConstantPq, &mut delay, column);
        column += post.dependent::<false>(i, LoadModel::ConstantI, &mut delay, column);
        post.dependent::<true>(i_delta, LoadModel::ConstantI, &mut delay, column);
        self.head = next;
    }
    any_component!();
}

/// The bank's six runs (see [`LoadElement::step_order`]).
fn runs<'a>(elements: &'a mut [LoadElement], starts: &[usize; 7]) -> [&'a mut [LoadElement]; 6] {
    let mut rest = elements;
    std::array::from_fn(|k| {
        let (run, tail) = std::mem::take(&mut rest).split_at_mut(starts[k + 1] - starts[k]);
        rest = tail;
        run
    })
}

/// The injections of a run of constant-Z elements: their branch's history.
fn stamp_constant_z<const DELTA: bool>(run: &[LoadElement], rhs: &mut Rhs<'_>, s: SwitchState) {
    for el in run.iter().filter(|el| el.closed(s)) {
        el.inject::<DELTA>(rhs, el.reactive.history_a);
    }
}

/// The injections of a run of voltage-dependent elements: history plus the law's correction
/// on the branch current extrapolated to the step being solved.
fn stamp_dependent<const DELTA: bool>(run: &mut [LoadElement], rhs: &mut Rhs<'_>, s: SwitchState) {
    for el in run.iter_mut().filter(|el| el.closed(s)) {
        let history = el.reactive.history_a;
        let predicted = 2.0 * el.branch_now_a - el.branch_prev_a;
        let injection_a = (el.scale / el.scale_0 - 1.0) * predicted;
        el.inject::<DELTA>(rhs, history + injection_a);
    }
}

/// A run of constant-Z elements after the solve: the branch's history moves on.
fn post_constant_z<const DELTA: bool>(run: &mut [LoadElement], sol: &Solution<'_>, s: SwitchState, w: f64, dt: f64) {
    for el in run {
        let u = el.voltage::<DELTA>(sol);
        if el.closed(s) {
            el.reactive.step(u);
        } else {
            el.reset_reactive(u, 0.0, w, dt);
        }
    }
}

/// The ring of past voltages during a step: `columns` per row, and the rows of the quarter-
/// cycle delay (the nearer and farther sample, `frac` of the way to the farther) and of this
/// step's sample.
struct Delay<'a> {
    ring: &'a mut [f64],
    columns: usize,
    rows: [usize; 3],
    frac: f64,
}

/// What a step's post-solve pass over the voltage-dependent runs shares.
struct Post<'a, 's> {
    sol: &'a Solution<'s>,
    switches: SwitchState,
    filter: f64,
    w: f64,
    dt: f64,
}

impl Post<'_, '_> {
    /// A run of voltage-dependent elements of law `model`, ring columns from `column`: the
    /// voltage estimate, the filtered scale, the branch currents. Returns the run's length.
    #[inline(always)]
    fn dependent<const DELTA: bool>(
        &self,
        run: &mut [LoadElement],
        model: LoadModel,
        delay: &mut Delay<'_>,
        column: usize,
    ) -> usize {
        let n = delay.columns;
        let [near, far, next] = delay.rows.map(|r| r * n + column);
        for (e, el) in run.iter_mut().enumerate() {
            let u = el.voltage::<DELTA>(self.sol);
            let delayed = delay.ring[near + e] * (1.0 - delay.frac) + delay.ring[far + e] * delay.frac;
            let v2_pu = (u * u + delayed * delayed) * el.inv_peak_sq;
            delay.ring[next + e] = u;
            if !el.closed(self.switches) {
                el.reset_reactive(u, 0.0, self.w, self.dt);
                (el.branch_now_a, el.branch_prev_a) = (0.0, 0.0);
                continue;
            }
            el.scale += self.filter * (el.law.scale_of_square_as(model, v2_pu) - el.scale);
            let i_reactive = el.reactive.step(u);
            el.branch_prev_a = el.branch_now_a;
            el.branch_now_a = el.g_siemens * u + i_reactive;
        }
        run.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::components::{SeriesRl, VoltageSource, Waveform};
    use crate::plant::network::NetworkBuilder;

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

    /// An element given from ground to its node is the element from the node to ground: the
    /// same node voltages, bit for bit, through a sag.
    #[test]
    fn an_element_from_ground_is_turned_around() {
        let run = |from_ground: bool| {
            let mut b = NetworkBuilder::new();
            let (src, bus) = (b.node("src"), b.node("bus"));
            let emf = Waveform::Cosine { amplitude_v: 100.0, frequency_hz: 60.0, phase_rad: 0.3 };
            b.add(VoltageSource::new("e", src, GROUND, emf, 0.2, 1e-3).unwrap());
            b.add(SeriesRl::new("z", src, bus, 0.5, 2e-3).unwrap());
            let sag = b.switch("sag", false);
            b.add(crate::plant::components::Breaker::new("sag", vec![(bus, GROUND)], sag, 2.0, 1e9).unwrap());
            let law = VoltageLaw { model: LoadModel::ConstantPq, vlow_pu: 0.5, vmin_pu: 0.9, vmax_pu: 1.1 };
            let u = Cplx::from_polar(70.0, 0.3);
            let y = Cplx::new(0.02, -0.01);
            let (a, n, u) = if from_ground { (GROUND, bus, -u) } else { (bus, GROUND, u) };
            b.add(FeederLoad::new("l", a, n, None, 60.0, y, 70.0, law, u).unwrap());
            let mut net = b.build(50e-6).unwrap();
            (0..2000)
                .map(|step| {
                    if step == 500 {
                        net.set_switch(sag, true);
                    }
                    net.step().unwrap();
                    net.voltage(bus).to_bits()
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(false), run(true));
    }
}
