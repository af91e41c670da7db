//! A unit: one converter-interfaced source of a plant (DFIG, PV, battery), its converter
//! controls and protection, and the control loops it offers to controllers (DESIGN.md §5).
//!
//! A plant steps its units around each network step: [`Unit::before_step`] sets the
//! converters' voltages for the step from the controls' state and the commands; after the
//! network's solution [`Unit::after_step`] updates what depends on it (DC links, protection).
//! A loop's errors are formed by the unit ([`Unit::errors`]: reference minus measurement, after
//! its own reference calculator) and its command goes back to it ([`Unit::set_command`]); the
//! controller in between is outside the plant.

use super::error::PlantError;
use super::network::Network;
use crate::frames::Dq;
use std::any::Any;

/// One of a unit's control loops: its name (DESIGN.md §3: `dfig/rsc`, `pv/inverter`,
/// `battery/inverter`), which names its topics and its controller node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LoopSpec {
    /// Loop name, `UNIT/LOOP`.
    pub name: &'static str,
    /// The default controller node's name (`dfig_rsc_controller`).
    pub node: &'static str,
    /// What the errors measure (`rotor current [pu]`), for messages and docs.
    pub error_is: &'static str,
}

/// A named input of a unit that a scenario, a topic or a parameter may set (`wind_m_s`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputSpec {
    /// Name within the unit.
    pub name: &'static str,
    /// Allowed range, inclusive.
    pub range: (f64, f64),
    /// Unit and meaning, for messages.
    pub what: &'static str,
}

/// A converter-interfaced unit.
pub trait Unit: Send {
    /// Name: the prefix of its topics, inputs and trace columns (`dfig`).
    fn name(&self) -> &'static str;
    /// Its control loops, in order; a loop's index is its place here.
    fn loops(&self) -> &'static [LoopSpec];
    /// The command of loop `ix` that holds the initial steady state (a bumpless start).
    fn steady_command(&self, ix: usize) -> Dq;
    /// Loop `ix`'s errors for its controller now (reference minus measurement) [pu].
    fn errors(&mut self, net: &Network, ix: usize) -> Dq;
    /// Loop `ix`'s command from its controller, applied from the next step.
    fn set_command(&mut self, ix: usize, command: Dq);
    /// Before a network step: the converters' voltages and the unit's mechanics.
    fn before_step(&mut self, net: &mut Network);
    /// After a network step: DC links, protection; an error when the unit diverged.
    fn after_step(&mut self, net: &mut Network) -> Result<(), PlantError>;
    /// The utility breaker closed (`true`) or opened: the intentional-islanding command. A unit
    /// that forms an island's grid changes its control on it; others ignore it.
    fn grid_connected(&mut self, _connected: bool) {}
    /// The inputs it takes.
    fn inputs(&self) -> &'static [InputSpec];
    /// Set an input (in its range: [`Unit::inputs`]; the plant checks before it calls).
    fn set_input(&mut self, name: &str, value: f64);
    /// Its columns in a run's trace: `(name with its unit or pu, a 0/1 flag)`.
    fn trace_columns(&self) -> &'static [(&'static str, bool)];
    /// One value per trace column, now, pushed onto `out`.
    fn push_trace(&self, net: &Network, out: &mut Vec<f64>);
    /// The unit as `Any`, for what reads one kind of unit's own measurements (telemetry).
    fn as_any(&self) -> &dyn Any;
}

/// A unit's per-unit bases (peak phase quantities: `P = v_d i_d + v_q i_q` in pu).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bases {
    /// Peak phase voltage [V].
    pub v: f64,
    /// Peak phase current [A].
    pub i: f64,
    /// Impedance [ohm].
    pub z: f64,
    /// Angular frequency [rad/s].
    pub w: f64,
    /// Power [W].
    pub s: f64,
}

impl Bases {
    /// The bases of rating `s_va` at line-to-line voltage `v_rms_ll_v` and `frequency_hz`.
    pub fn new(s_va: f64, v_rms_ll_v: f64, frequency_hz: f64) -> Self {
        let v = v_rms_ll_v * (2.0f64 / 3.0).sqrt();
        let i = s_va / (1.5 * v);
        Self { v, i, z: v / i, w: std::f64::consts::TAU * frequency_hz, s: s_va }
    }
}
