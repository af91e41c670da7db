//! Breakers and fault switches: conductances that depend on a switch bit. A switch operation
//! selects another cached factorization; the step code is the same.

use super::any_component;
use crate::plant::error::{check, PlantError};
use crate::plant::network::{
    Component, Handle, Network, NodeId, Rhs, Solution, Stamper, StepContext, SwitchId, SwitchSet, SwitchState, GROUND,
};

/// A breaker: one switch bit operating every pole `(a_i, b_i)` together. Closed: `r_on_ohm`;
/// open: `r_off_ohm` (large, so that no node floats). It opens at the commanded instant, not at a
/// current zero (the averaged-model convention).
pub struct Breaker {
    name: String,
    poles: Vec<(NodeId, NodeId)>,
    switch: SwitchId,
    g_on: f64,
    g_off: f64,
    currents_a: Vec<f64>,
}

impl Breaker {
    /// A breaker on `poles` controlled by `switch`.
    pub fn new(
        name: impl Into<String>,
        poles: Vec<(NodeId, NodeId)>,
        switch: SwitchId,
        r_on_ohm: f64,
        r_off_ohm: f64,
    ) -> Result<Self, PlantError> {
        let name = name.into();
        check(r_on_ohm > 0.0, &name, "r_on_ohm", r_on_ohm, "a positive closed resistance [ohm]")?;
        check(r_off_ohm > r_on_ohm, &name, "r_off_ohm", r_off_ohm, "an open resistance above r_on_ohm [ohm]")?;
        let n = poles.len();
        Ok(Self { name, poles, switch, g_on: 1.0 / r_on_ohm, g_off: 1.0 / r_off_ohm, currents_a: vec![0.0; n] })
    }

    /// Pole currents `a -> b` after the last step [A].
    pub fn currents(&self) -> &[f64] {
        &self.currents_a
    }
}

impl Component for Breaker {
    fn name(&self) -> &str {
        &self.name
    }
    fn stamp_matrix(&self, st: &mut Stamper<'_>, s: SwitchState) {
        let g = if s.closed(self.switch) { self.g_on } else { self.g_off };
        for &(a, b) in &self.poles {
            st.conductance(a, b, g);
        }
    }
    fn stamp_rhs(&mut self, _: &mut Rhs<'_>, _: &StepContext) {}
    fn post_step(&mut self, sol: &Solution<'_>, ctx: &StepContext) {
        let g = if ctx.switches.closed(self.switch) { self.g_on } else { self.g_off };
        for (i, &(a, b)) in self.currents_a.iter_mut().zip(&self.poles) {
            *i = g * (sol.v(a) - sol.v(b));
        }
    }
    any_component!();
}

/// Which conductors a fault connects.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultKind {
    /// All three phases to ground, each through the fault resistance.
    ThreePhase,
    /// One phase (index 0..3) to ground through the fault resistance.
    LineToGround(usize),
}

/// A fault at a three-phase bus: each faulted phase to ground through the fault resistance while
/// that phase's switch bit is closed. One bit per phase, so that a clearing breaker can open each
/// phase at its own current zero ([`Fault::phases_past_current_zero`]), as a real one does.
pub struct Fault {
    name: String,
    phases: Vec<NodeId>,
    switches: Vec<SwitchId>,
    /// The bits of `switches` in a [`SwitchState`].
    switch_mask: SwitchSet,
    g_siemens: f64,
    currents_a: Vec<f64>,
    crossed: Vec<bool>,
    /// Every phase open with its current zero: nothing to update until a phase closes.
    at_rest: bool,
}

impl Fault {
    /// A fault of `kind` at `bus` through `r_fault_ohm > 0`, one switch per faulted phase
    /// (three for a three-phase fault, one for a line-to-ground fault).
    pub fn new(
        name: impl Into<String>,
        bus: [NodeId; 3],
        kind: FaultKind,
        r_fault_ohm: f64,
        switches: &[SwitchId],
    ) -> Result<Self, PlantError> {
        let name = name.into();
        check(r_fault_ohm > 0.0, &name, "r_fault_ohm", r_fault_ohm, "a positive fault resistance [ohm]")?;
        let phases: Vec<NodeId> = match kind {
            FaultKind::ThreePhase => bus.to_vec(),
            FaultKind::LineToGround(p) => {
                check(p < 3, &name, "phase", p as f64, "0, 1 or 2 (a, b, c)")?;
                vec![bus[p]]
            }
        };
        check(
            switches.len() == phases.len(),
            &name,
            "switches",
            switches.len() as f64,
            "one switch per faulted phase",
        )?;
        let n = phases.len();
        Ok(Self {
            name,
            phases,
            switches: switches.to_vec(),
            switch_mask: switches.iter().copied().collect(),
            g_siemens: 1.0 / r_fault_ohm,
            currents_a: vec![0.0; n],
            crossed: vec![false; n],
            at_rest: true,
        })
    }

    /// The switch of every faulted phase.
    pub fn switches(&self) -> &[SwitchId] {
        &self.switches
    }

    /// Fault current of every faulted phase after the last step [A] (to ground).
    pub fn currents(&self) -> &[f64] {
        &self.currents_a
    }

    /// The switches of the closed phases whose current passed through zero in the last step.
    pub fn phases_past_current_zero(&self) -> impl Iterator<Item = SwitchId> + '_ {
        self.switches.iter().zip(&self.crossed).filter(|(_, c)| **c).map(|(s, _)| *s)
    }
}

impl Component for Fault {
    fn name(&self) -> &str {
        &self.name
    }
    fn stamp_matrix(&self, st: &mut Stamper<'_>, s: SwitchState) {
        for (&n, &sw) in self.phases.iter().zip(&self.switches) {
            if s.closed(sw) {
                st.conductance(n, GROUND, self.g_siemens);
            }
        }
    }
    fn stamp_rhs(&mut self, _: &mut Rhs<'_>, _: &StepContext) {}
    fn post_step(&mut self, sol: &Solution<'_>, ctx: &StepContext) {
        let open = !ctx.switches.any_closed(&self.switch_mask);
        if open && self.at_rest {
            return;
        }
        self.at_rest = open;
        for k in 0..self.phases.len() {
            let closed = ctx.switches.closed(self.switches[k]);
            let i = if closed { self.g_siemens * sol.v(self.phases[k]) } else { 0.0 };
            self.crossed[k] = closed && i * self.currents_a[k] <= 0.0 && self.currents_a[k] != 0.0;
            self.currents_a[k] = i;
        }
    }
    any_component!();
}

/// Faults told to clear: each phase opens at its next current zero, as a circuit breaker does.
#[derive(Default, Clone)]
pub struct FaultClearing {
    pending: Vec<Handle<Fault>>,
}

impl FaultClearing {
    /// Apply fault `h` at once (`on`) or start clearing it.
    pub fn set(&mut self, net: &mut Network, h: Handle<Fault>, on: bool) {
        self.pending.retain(|c| c.index() != h.index());
        if on {
            let switches = net.get(h).switches().to_vec();
            switches.into_iter().for_each(|s| net.set_switch(s, true));
        } else {
            self.pending.push(h);
        }
    }

    /// After a step: open the phases of clearing faults that passed a current zero.
    pub fn after_step(&mut self, net: &mut Network) {
        if self.pending.is_empty() {
            return;
        }
        for k in 0..self.pending.len() {
            let mut zeros: [Option<SwitchId>; 3] = [None; 3];
            for (slot, s) in zeros.iter_mut().zip(net.get(self.pending[k]).phases_past_current_zero()) {
                *slot = Some(s);
            }
            zeros.into_iter().flatten().for_each(|s| net.set_switch(s, false));
        }
        let state = net.switches();
        let net = &*net;
        self.pending.retain(|h| net.get(*h).switches().iter().any(|s| state.closed(*s)));
    }

    /// Is fault `h` applied (any phase conducting)?
    pub fn applied(net: &Network, h: Handle<Fault>) -> bool {
        let state = net.switches();
        net.get(h).switches().iter().any(|s| state.closed(*s))
    }
}
