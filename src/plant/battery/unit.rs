//! The battery unit (THESIS.md ch 5.3): the pack ([`super::cell`]) on the DC side of the LCL
//! inverter the PV uses (src/plant/inverter.rs), grid-following while the utility is connected
//! and grid-forming, with P-f and Q-V droop, from the intentional-islanding command on.
//!
//! Its loop `battery/inverter`:
//! - **grid-following**: the unit forms `P_ref - P` (d) and `Q_ref - Q` (q) at its terminals
//!   [pu of its rating] (floating: `P_ref = 0`); the controller answers with the grid current
//!   reference, active (d) and reactive generated (q) [pu], as the PV's;
//! - **grid-forming**: the unit turns its own frame at the droop frequency
//!   `f = f0 (1 - m_f (P - P_ref))` and forms `V_ref - v_d` (d) and `-v_q` (q) of its terminal
//!   voltage in that frame, `V_ref = 1 - m_v (Q - Q_ref)` (P and Q through a first-order filter);
//!   the controller answers with the current it adds to what the terminals draw [pu], the
//!   converter charging the filter capacitor with it. The loop is then the island's voltage loop.
//!
//! The DC side: the pack's terminal voltage at the current the converter draws
//! (`V i = P`, `V = E - R i`); the active current is limited so that the pack's C-rate and
//! state-of-charge limits hold.

use super::cell::{Battery, BatteryPack};
use crate::frames::Dq;
use crate::plant::components::Cplx;
use crate::plant::converter_control::limit_magnitude;
use crate::plant::error::{check, PlantError, PlantErrorKind};
use crate::plant::grid::Connection;
use crate::plant::inverter::{InverterSite, InverterSteady, LclInverter, LclParams};
use crate::plant::network::{Network, NetworkBuilder, NodeId};
use crate::plant::unit::{Bases, InputSpec, LoopSpec, Unit};
use std::f64::consts::TAU;

/// Parameters of a battery unit (defaults: the chapter-5 battery of 1 MWh; docs/choices.md says
/// why each).
#[derive(Debug, Clone, PartialEq)]
pub struct BatteryParams {
    /// The pack.
    pub pack: BatteryPack,
    /// State of charge at the start (0.6).
    pub soc: f64,
    /// Inverter rating [VA] (1 MVA: the pack's 1 C).
    pub rating_va: f64,
    /// Terminal line-to-line voltage [V rms] (480).
    pub v_rms_ll_v: f64,
    /// Frequency [Hz] (60).
    pub frequency_hz: f64,
    /// Transformer leakage reactance and resistance [pu of the rating] (0.06, 0.006).
    pub transformer_x_pu: f64,
    /// Transformer resistance [pu].
    pub transformer_r_pu: f64,
    /// The LCL filter and its current loop (the PV's).
    pub filter: LclParams,
    /// Largest current reference [pu] (1.1).
    pub current_limit_pu: f64,
    /// Active power set point, generated [pu] (0: floating).
    pub p_ref_pu: f64,
    /// Reactive power set point, generated [pu] (0).
    pub q_ref_pu: f64,
    /// P-f droop: frequency drop per pu of power [pu of f0 per pu] (0.01: 0.6 Hz at full power).
    pub droop_f_pu: f64,
    /// Q-V droop: voltage drop per pu of reactive power [pu per pu] (0.05).
    pub droop_v_pu: f64,
    /// The droop's power filter [s] (0.02).
    pub power_filter_s: f64,
}

impl Default for BatteryParams {
    fn default() -> Self {
        Self {
            pack: BatteryPack::ONE_MWH,
            soc: 0.6,
            rating_va: 1.0e6,
            v_rms_ll_v: 480.0,
            frequency_hz: 60.0,
            transformer_x_pu: 0.06,
            transformer_r_pu: 0.006,
            filter: LclParams::default(),
            current_limit_pu: 1.1,
            p_ref_pu: 0.0,
            q_ref_pu: 0.0,
            droop_f_pu: 0.01,
            droop_v_pu: 0.05,
            power_filter_s: 0.02,
        }
    }
}

/// The battery's loop.
pub const LOOPS: [LoopSpec; 1] = [LoopSpec {
    name: "battery/inverter",
    node: "battery_controller",
    error_is: "power [pu] connected; terminal voltage [pu] islanded",
}];
const INPUTS: [InputSpec; 2] = [
    InputSpec { name: "p_ref_pu", range: (-1.0, 1.0), what: "active power set point, generated [pu]" },
    InputSpec { name: "q_ref_pu", range: (-1.0, 1.0), what: "reactive power set point, generated [pu]" },
];
const TRACE_COLUMNS: [(&str, bool); 10] = [
    ("p_pu", false),
    ("q_pu", false),
    ("terminal_voltage_pu", false),
    ("frequency_hz", false),
    ("soc", false),
    ("dc_v", false),
    ("dc_a", false),
    ("error_d_pu", false),
    ("error_q_pu", false),
    ("forming", true),
];

/// The battery unit's measurements, per unit of its rating unless named.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BatteryMeasurements {
    /// Active power delivered at the terminals [pu].
    pub p_pu: f64,
    /// Reactive power delivered [pu].
    pub q_pu: f64,
    /// Terminal voltage magnitude [pu].
    pub terminal_voltage_pu: f64,
    /// The terminal voltage's frequency, as the PLL measures it [Hz].
    pub frequency_hz: f64,
    /// State of charge [0-1].
    pub soc: f64,
    /// Pack voltage [V] and current, discharge positive [A].
    pub dc_v: f64,
    /// Pack current [A].
    pub dc_a: f64,
    /// The loop's errors [pu].
    pub error: Dq,
    /// Grid-forming (islanded).
    pub forming: bool,
}

/// A battery unit before its network exists.
pub struct BatteryStart {
    p: BatteryParams,
    bases: Bases,
    battery: Battery,
}

/// The battery's steady state for the grid.
#[derive(Debug, Clone, Copy)]
pub struct BatterySteadyState(InverterSteady);

impl BatteryStart {
    /// Check the parameters.
    pub fn new(p: BatteryParams) -> Result<Self, PlantError> {
        let c = |ok, name, v, expected| check(ok, "battery", name, v, expected);
        c(p.rating_va > 0.0, "rating_va", p.rating_va, "a positive rating [VA]")?;
        c(p.droop_f_pu >= 0.0, "droop_f_pu", p.droop_f_pu, "a droop >= 0 [pu/pu]")?;
        c(p.droop_v_pu >= 0.0, "droop_v_pu", p.droop_v_pu, "a droop >= 0 [pu/pu]")?;
        c(p.power_filter_s > 0.0, "power_filter_s", p.power_filter_s, "a positive time constant [s]")?;
        p.filter.validate("battery")?;
        let battery = Battery::new(p.pack, p.soc)?;
        let bases = Bases::new(p.rating_va, p.v_rms_ll_v, p.frequency_hz);
        Ok(Self { p, bases, battery })
    }

    /// The unit's rating [VA].
    pub fn rating_va(&self) -> f64 {
        self.p.rating_va
    }

    /// The steady state at terminal voltage `v_mag` [pu] delivering its set points.
    pub fn operating_point(&self, v_mag: f64) -> Result<(BatterySteadyState, Connection), PlantError> {
        let p = &self.p;
        let v_t = Cplx::new(v_mag, 0.0);
        let i2 = Cplx::new(p.p_ref_pu, -p.q_ref_pu) / v_mag;
        let s = p.filter.steady(v_t, i2);
        let z_t = Cplx::new(p.transformer_r_pu, p.transformer_x_pu);
        let c = Connection {
            bases: self.bases,
            v_rms_ll_v: p.v_rms_ll_v,
            frequency_hz: p.frequency_hz,
            z_transformer: z_t,
            i_out: i2,
            v_hv: v_t - z_t * i2,
        };
        Ok((BatterySteadyState(s), c))
    }

    /// Add the inverter at `terminal`, in steady state `s`.
    pub fn add(
        self,
        b: &mut NetworkBuilder,
        terminal: [NodeId; 3],
        s: BatterySteadyState,
        rotation: Cplx,
    ) -> Result<BatteryUnit, PlantError> {
        let Self { p, bases, battery } = self;
        let site = InverterSite { name: "battery", terminal, rotation };
        let inverter = LclInverter::add(b, site, p.filter, (bases, p.frequency_hz), &s.0)?;
        let (i2, v_t) = (s.0.i2, s.0.v_t);
        let s_out = v_t * i2.conj();
        let dc_a = battery.current_for_power_a(s.0.dc_power_pu() * bases.s);
        Ok(BatteryUnit {
            inverter,
            battery,
            dc_a,
            command: Dq { d: i2.re, q: -i2.im },
            forming: false,
            p_filtered_pu: s_out.re,
            q_filtered_pu: s_out.im,
            last_error: Dq::default(),
            bases,
            p,
        })
    }
}

/// The battery unit.
pub struct BatteryUnit {
    p: BatteryParams,
    bases: Bases,
    inverter: LclInverter,
    battery: Battery,
    /// The pack's current in the last step, discharge positive [A].
    dc_a: f64,
    command: Dq,
    forming: bool,
    p_filtered_pu: f64,
    q_filtered_pu: f64,
    last_error: Dq,
}

impl BatteryUnit {
    /// The unit's parameters.
    pub fn params(&self) -> &BatteryParams {
        &self.p
    }

    /// The pack in operation.
    pub fn battery(&self) -> &Battery {
        &self.battery
    }

    /// The droop's frequency [rad/s] and voltage reference [pu] at the filtered P and Q.
    fn droop(&self) -> (f64, f64) {
        let w0 = TAU * self.p.frequency_hz;
        let w = w0 * (1.0 - self.p.droop_f_pu * (self.p_filtered_pu - self.p.p_ref_pu));
        (w, 1.0 - self.p.droop_v_pu * (self.q_filtered_pu - self.p.q_ref_pu))
    }

    /// The largest active current the pack allows now [pu]: its C-rate and state-of-charge
    /// limits at its present voltage (discharge, charge).
    fn active_current_limits_pu(&self) -> (f64, f64) {
        let (lo_a, hi_a) = self.battery.current_limits_a();
        let v = self.battery.voltage_v(self.dc_a);
        let per_w = 1.0 / self.bases.s;
        (hi_a * v * per_w, lo_a * v * per_w)
    }

    /// Measurements for telemetry and metrics.
    pub fn measurements(&self, net: &Network) -> BatteryMeasurements {
        let (i, v) = self.inverter.terminal(net);
        let s = v * i.conj();
        BatteryMeasurements {
            p_pu: s.re,
            q_pu: s.im,
            terminal_voltage_pu: v.norm(),
            frequency_hz: self.inverter.pll_frequency_rad_s() / TAU,
            soc: self.battery.soc(),
            dc_v: self.battery.voltage_v(self.dc_a),
            dc_a: self.dc_a,
            error: self.last_error,
            forming: self.forming,
        }
    }
}

impl Unit for BatteryUnit {
    fn name(&self) -> &'static str {
        "battery"
    }
    fn loops(&self) -> &'static [LoopSpec] {
        &LOOPS
    }
    fn steady_command(&self, _ix: usize) -> Dq {
        self.command
    }
    fn errors(&mut self, net: &Network, _ix: usize) -> Dq {
        let (i, v) = self.inverter.terminal(net);
        self.last_error = if self.forming {
            let (_, v_ref) = self.droop();
            Dq { d: v_ref - v.re, q: -v.im }
        } else {
            let s = v * i.conj();
            Dq { d: self.p.p_ref_pu - s.re, q: self.p.q_ref_pu - s.im }
        };
        self.last_error
    }
    fn set_command(&mut self, _ix: usize, c: Dq) {
        self.command = c;
    }
    fn before_step(&mut self, net: &mut Network) {
        let dt = net.dt_s();
        let (i, v) = self.inverter.terminal(net);
        let s = v * i.conj();
        let k = (dt / self.p.power_filter_s).min(1.0);
        self.p_filtered_pu += (s.re - self.p_filtered_pu) * k;
        self.q_filtered_pu += (s.im - self.q_filtered_pu) * k;
        let (discharge, charge) = self.active_current_limits_pu();
        // The grid current reference in the frame's convention (q: minus the reactive current).
        let i2_ref = if self.forming {
            i + Cplx::new(self.command.d, self.command.q)
        } else {
            Cplx::new(self.command.d, -self.command.q)
        };
        let i2_ref = Cplx::new(i2_ref.re.clamp(charge, discharge), i2_ref.im);
        let i2_ref = limit_magnitude(i2_ref, self.p.current_limit_pu);
        let (w, _) = self.droop();
        let dc_v = self.battery.voltage_v(self.dc_a);
        self.inverter.drive(net, i2_ref, dc_v, w);
    }
    fn after_step(&mut self, net: &mut Network) -> Result<(), PlantError> {
        let dt = net.dt_s();
        self.inverter.after_step(net);
        self.dc_a = self.battery.current_for_power_a(self.inverter.dc_power_w(net));
        self.battery.step(self.dc_a, dt);
        if !self.dc_a.is_finite() {
            let kind = PlantErrorKind::Diverged { variable: "battery current".into(), value: self.dc_a };
            return Err(PlantError::new(kind).at(net.time_s()));
        }
        Ok(())
    }
    fn grid_connected(&mut self, connected: bool) {
        if self.forming == connected {
            self.forming = !connected;
            self.inverter.form(self.forming);
        }
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &INPUTS
    }
    fn set_input(&mut self, name: &str, value: f64) {
        match name {
            "p_ref_pu" => self.p.p_ref_pu = value,
            "q_ref_pu" => self.p.q_ref_pu = value,
            _ => {}
        }
    }
    fn trace_columns(&self) -> &'static [(&'static str, bool)] {
        &TRACE_COLUMNS
    }
    fn push_trace(&self, net: &Network, out: &mut Vec<f64>) {
        let m = self.measurements(net);
        out.extend([
            m.p_pu,
            m.q_pu,
            m.terminal_voltage_pu,
            m.frequency_hz,
            m.soc,
            m.dc_v,
            m.dc_a,
            m.error.d,
            m.error.q,
            f64::from(u8::from(m.forming)),
        ]);
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
