//! Resistor, capacitor and series R-L branch (an inductor is the R = 0 case), trapezoidal
//! companion models.

use super::any_component;
use super::companion::RlCompanion;
use crate::plant::error::{check, PlantError};
use crate::plant::network::{Component, InitContext, NodeId, Rhs, Solution, Stamper, StepContext};

/// A resistor between two nodes.
#[derive(Debug, Clone)]
pub struct Resistor {
    name: String,
    a: NodeId,
    b: NodeId,
    g_siemens: f64,
}

impl Resistor {
    /// `r_ohm > 0` between `a` and `b`.
    pub fn new(name: impl Into<String>, a: NodeId, b: NodeId, r_ohm: f64) -> Result<Self, PlantError> {
        let name = name.into();
        check(r_ohm > 0.0, &name, "r_ohm", r_ohm, "a positive resistance [ohm]")?;
        Ok(Self { name, a, b, g_siemens: 1.0 / r_ohm })
    }

    /// Current from `a` to `b` for a solution [A].
    pub fn current(&self, sol: &Solution<'_>) -> f64 {
        self.g_siemens * (sol.v(self.a) - sol.v(self.b))
    }
}

impl Component for Resistor {
    fn name(&self) -> &str {
        &self.name
    }
    fn stamp_matrix(&self, st: &mut Stamper<'_>, _: crate::plant::network::SwitchState) {
        st.conductance(self.a, self.b, self.g_siemens);
    }
    fn stamp_rhs(&mut self, _: &mut Rhs<'_>, _: &StepContext) {}
    any_component!();
}

/// A series R-L branch from `a` to `b` (an inductor when `r_ohm = 0`), trapezoidal
/// ([`RlCompanion`]).
#[derive(Debug, Clone)]
pub struct SeriesRl {
    name: String,
    a: NodeId,
    b: NodeId,
    l_h: f64,
    branch: RlCompanion,
    g_damping_siemens: f64,
    initial: (f64, f64),
}

impl SeriesRl {
    /// `r_ohm >= 0`, `l_h > 0` between `a` and `b`, initially without current.
    pub fn new(name: impl Into<String>, a: NodeId, b: NodeId, r_ohm: f64, l_h: f64) -> Result<Self, PlantError> {
        let name = name.into();
        check(r_ohm >= 0.0, &name, "r_ohm", r_ohm, "a resistance >= 0 [ohm]")?;
        check(l_h > 0.0, &name, "l_h", l_h, "a positive inductance [H]")?;
        Ok(Self { name, a, b, l_h, branch: RlCompanion::new(r_ohm, l_h), g_damping_siemens: 0.0, initial: (0.0, 0.0) })
    }

    /// Start at `t = 0` with current `i_a` (from `a` to `b`) and branch voltage `v_v`; for a DC
    /// steady state `v_v = R i_a`. The first trapezoidal step averages this voltage with the next.
    pub fn with_initial(mut self, i_a: f64, v_v: f64) -> Self {
        self.initial = (i_a, v_v);
        self
    }

    /// Branch current from `a` to `b` after the last step [A] (the R-L current, without the
    /// numerical damping resistor's).
    pub fn current(&self) -> f64 {
        self.branch.current_a
    }
}

impl Component for SeriesRl {
    fn name(&self) -> &str {
        &self.name
    }
    fn init(&mut self, ctx: &InitContext) -> Result<(), PlantError> {
        self.branch.init(ctx.dt_s, self.initial.1, self.initial.0);
        self.g_damping_siemens = ctx.damping_conductance(self.l_h);
        Ok(())
    }
    fn stamp_matrix(&self, st: &mut Stamper<'_>, _: crate::plant::network::SwitchState) {
        st.conductance(self.a, self.b, self.branch.g_siemens + self.g_damping_siemens);
    }
    fn stamp_rhs(&mut self, rhs: &mut Rhs<'_>, _: &StepContext) {
        rhs.current(self.a, self.b, self.branch.history_a);
    }
    fn post_step(&mut self, sol: &Solution<'_>, _: &StepContext) {
        self.branch.step(sol.v(self.a) - sol.v(self.b));
    }
    any_component!();
}

/// A capacitor between two nodes. Trapezoidal: `i_n = G v_n + h_n`, `G = 2C/dt`,
/// `h_{n+1} = -(G v_n + i_n)`.
#[derive(Debug, Clone)]
pub struct Capacitor {
    name: String,
    a: NodeId,
    b: NodeId,
    c_f: f64,
    g_siemens: f64,
    history_a: f64,
    voltage_v: f64,
    current_a: f64,
}

impl Capacitor {
    /// `c_f > 0` between `a` and `b`, initially uncharged.
    pub fn new(name: impl Into<String>, a: NodeId, b: NodeId, c_f: f64) -> Result<Self, PlantError> {
        let name = name.into();
        check(c_f > 0.0, &name, "c_f", c_f, "a positive capacitance [F]")?;
        Ok(Self { name, a, b, c_f, g_siemens: 0.0, history_a: 0.0, voltage_v: 0.0, current_a: 0.0 })
    }

    /// Start charged to `v` volts (a to b), without current.
    pub fn with_voltage(self, v: f64) -> Self {
        self.with_initial(v, 0.0)
    }

    /// Start at `v` volts carrying `i` amperes (a to b): a sinusoidal steady-state start.
    pub fn with_initial(mut self, v: f64, i: f64) -> Self {
        self.voltage_v = v;
        self.current_a = i;
        self
    }

    /// Voltage `a - b` after the last step [V].
    pub fn voltage(&self) -> f64 {
        self.voltage_v
    }

    /// Current from `a` to `b` after the last step [A].
    pub fn current(&self) -> f64 {
        self.current_a
    }
}

impl Component for Capacitor {
    fn name(&self) -> &str {
        &self.name
    }
    fn init(&mut self, ctx: &InitContext) -> Result<(), PlantError> {
        self.g_siemens = 2.0 * self.c_f / ctx.dt_s;
        self.history_a = -(self.g_siemens * self.voltage_v + self.current_a);
        Ok(())
    }
    fn stamp_matrix(&self, st: &mut Stamper<'_>, _: crate::plant::network::SwitchState) {
        st.conductance(self.a, self.b, self.g_siemens);
    }
    fn stamp_rhs(&mut self, rhs: &mut Rhs<'_>, _: &StepContext) {
        rhs.current(self.a, self.b, self.history_a);
    }
    fn post_step(&mut self, sol: &Solution<'_>, _: &StepContext) {
        self.voltage_v = sol.v(self.a) - sol.v(self.b);
        self.current_a = self.g_siemens * self.voltage_v + self.history_a;
        self.history_a = -(self.g_siemens * self.voltage_v + self.current_a);
    }
    any_component!();
}
