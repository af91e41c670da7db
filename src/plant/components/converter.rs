//! Averaged voltage-source converter: three EMFs (the modulated phase voltages, averaged over a
//! switching period) behind the converter's choke, into a three-phase bus.

use super::any_component;
use super::companion::RlCompanion;
use crate::plant::error::{check, PlantError};
use crate::plant::network::{Component, InitContext, NodeId, Rhs, Solution, Stamper, StepContext, SwitchState, GROUND};

/// An averaged converter with choke `r_ohm`, `l_h` per phase. Its owner sets the phase EMFs
/// before each step ([`AveragedConverter::set_emf`]).
pub struct AveragedConverter {
    name: String,
    bus: [NodeId; 3],
    choke: [RlCompanion; 3],
    l_h: f64,
    g_damping_siemens: f64,
    emf_v: [f64; 3],
    currents_a: [f64; 3],
    voltages_v: [f64; 3],
}

impl AveragedConverter {
    /// A converter at `bus` behind `r_ohm >= 0`, `l_h > 0` per phase.
    pub fn new(name: impl Into<String>, bus: [NodeId; 3], r_ohm: f64, l_h: f64) -> Result<Self, PlantError> {
        let name = name.into();
        check(r_ohm >= 0.0, &name, "r_ohm", r_ohm, "a resistance >= 0 [ohm]")?;
        check(l_h > 0.0, &name, "l_h", l_h, "a positive choke inductance [H]")?;
        Ok(Self {
            name,
            bus,
            choke: [RlCompanion::new(r_ohm, l_h); 3],
            l_h,
            g_damping_siemens: 0.0,
            emf_v: [0.0; 3],
            currents_a: [0.0; 3],
            voltages_v: [0.0; 3],
        })
    }

    /// The phase EMFs [V] for the next step.
    pub fn set_emf(&mut self, emf_v: [f64; 3]) {
        self.emf_v = emf_v;
    }

    /// Start from a steady state: bus voltages, EMFs and currents (into the bus) at t = 0.
    pub fn set_initial(&mut self, bus_v: [f64; 3], emf_v: [f64; 3], currents_a: [f64; 3]) {
        self.emf_v = emf_v;
        self.voltages_v = bus_v;
        self.currents_a = currents_a;
    }

    /// Phase currents into the bus after the last step [A].
    pub fn currents(&self) -> [f64; 3] {
        self.currents_a
    }

    /// Bus phase voltages after the last step [V].
    pub fn bus_voltages(&self) -> [f64; 3] {
        self.voltages_v
    }

    /// Power the converter's EMFs deliver (AC side, into the choke) [W].
    pub fn emf_power_w(&self) -> f64 {
        self.emf_v.iter().zip(&self.currents_a).map(|(e, i)| e * i).sum()
    }
}

impl Component for AveragedConverter {
    fn name(&self) -> &str {
        &self.name
    }
    fn init(&mut self, ctx: &InitContext) -> Result<(), PlantError> {
        self.g_damping_siemens = ctx.damping_conductance(self.l_h);
        for ph in 0..3 {
            let u0 = self.emf_v[ph] - self.voltages_v[ph];
            self.choke[ph].init(ctx.dt_s, u0, self.currents_a[ph]);
        }
        Ok(())
    }
    fn stamp_matrix(&self, st: &mut Stamper<'_>, _: SwitchState) {
        for (&n, c) in self.bus.iter().zip(&self.choke) {
            st.conductance(n, GROUND, c.g_siemens + self.g_damping_siemens);
        }
    }
    fn stamp_rhs(&mut self, rhs: &mut Rhs<'_>, _: &StepContext) {
        for ((&n, c), &e) in self.bus.iter().zip(&self.choke).zip(&self.emf_v) {
            rhs.current(GROUND, n, (c.g_siemens + self.g_damping_siemens) * e + c.history_a);
        }
    }
    fn post_step(&mut self, sol: &Solution<'_>, _: &StepContext) {
        for ph in 0..3 {
            let v = sol.v(self.bus[ph]);
            self.voltages_v[ph] = v;
            self.currents_a[ph] = self.choke[ph].step(self.emf_v[ph] - v);
        }
    }
    any_component!();
}
