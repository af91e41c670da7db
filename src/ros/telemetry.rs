//! What the plant tells the world besides the control loop, and when: `/clock` and
//! `/dfig/state` at the telemetry rate (in simulated time), `/plant/breakers` on every change,
//! `/grid/buses` (every bus phase of a feeder, fundamental over the last cycle) once a cycle.
//! One schedule for both outlets - the plant node's DDS publishers and the in-process bag - so
//! that a run recorded either way holds the same messages.

use super::msgs::{BatteryState, BreakerState, BusVoltages, Clock, DfigState, Header, PvState, Time};
use crate::sim::Simulation;

/// Where telemetry goes.
pub trait TelemetrySink {
    /// `/clock`.
    fn clock(&mut self, m: &Clock);
    /// `/dfig/state`.
    fn dfig_state(&mut self, m: &DfigState);
    /// `/pv/state`.
    fn pv_state(&mut self, m: &PvState);
    /// `/battery/state`.
    fn battery_state(&mut self, m: &BatteryState);
    /// `/plant/breakers`.
    fn breakers(&mut self, m: &BreakerState);
    /// `/grid/buses`.
    fn grid_buses(&mut self, m: &BusVoltages);
}

/// Telemetry to two sinks: the plant's publishers and a bag in the same process.
pub struct Both<'a>(pub &'a mut dyn TelemetrySink, pub &'a mut dyn TelemetrySink);

impl TelemetrySink for Both<'_> {
    fn clock(&mut self, m: &Clock) {
        self.0.clock(m);
        self.1.clock(m);
    }
    fn dfig_state(&mut self, m: &DfigState) {
        self.0.dfig_state(m);
        self.1.dfig_state(m);
    }
    fn pv_state(&mut self, m: &PvState) {
        self.0.pv_state(m);
        self.1.pv_state(m);
    }
    fn battery_state(&mut self, m: &BatteryState) {
        self.0.battery_state(m);
        self.1.battery_state(m);
    }
    fn breakers(&mut self, m: &BreakerState) {
        self.0.breakers(m);
        self.1.breakers(m);
    }
    fn grid_buses(&mut self, m: &BusVoltages) {
        self.0.grid_buses(m);
        self.1.grid_buses(m);
    }
}

/// The telemetry schedule of a run.
#[derive(Debug, Clone)]
pub struct Telemetry {
    rate_hz: f64,
    next_s: f64,
    /// Every breaker's state, one bit each (at most 64: each holds a switch of the network).
    /// The switch states last sent (empty before the first).
    breakers: Vec<bool>,
    /// The next /grid/buses [s]: once a cycle of the grid frequency.
    next_buses_s: f64,
}

impl Telemetry {
    /// Telemetry at `rate_hz` of simulated time, from t = 0.
    pub fn new(rate_hz: f64) -> Self {
        Self { rate_hz, next_s: 0.0, breakers: Vec::new(), next_buses_s: 0.0 }
    }

    /// Change the rate (the `telemetry_rate_hz` parameter), from the next emission on.
    pub fn set_rate(&mut self, rate_hz: f64) {
        self.rate_hz = rate_hz;
    }

    /// True when telemetry is due before the next step of `sim`.
    pub fn due(&self, sim: &Simulation) -> bool {
        sim.time_s() + 0.5 * sim.config().step_s >= self.next_s
    }

    /// Emit what is due: the breakers if they changed, then /clock and /dfig/state.
    pub fn emit(&mut self, sim: &Simulation, sink: &mut dyn TelemetrySink) {
        let states = sim.plant().breaker_states().map(|(_, closed)| closed);
        if self.breakers.is_empty() || !states.eq(self.breakers.iter().copied()) {
            self.breakers = sim.plant().breaker_states().map(|(_, closed)| closed).collect();
            sink.breakers(&breaker_state(sim));
        }
        self.emit_state(sim, sink);
        self.next_s += 1.0 / self.rate_hz;
        if sim.time_s() + 0.5 * sim.config().step_s >= self.next_buses_s {
            if let Some(m) = grid_buses(sim) {
                sink.grid_buses(&m);
            }
            let w = std::f64::consts::TAU * sim.plant().frequency_hz();
            self.next_buses_s += 1.0 / w * std::f64::consts::TAU;
        }
    }

    /// The last word at the end of a run: /clock and /dfig/state at the final time.
    pub fn emit_state(&mut self, sim: &Simulation, sink: &mut dyn TelemetrySink) {
        sink.clock(&Clock { clock: Time::from_secs(sim.time_s()) });
        if let Some(state) = dfig_state(sim) {
            sink.dfig_state(&state);
        }
        if let Some(state) = pv_state(sim) {
            sink.pv_state(&state);
        }
        if let Some(state) = battery_state(sim) {
            sink.battery_state(&state);
        }
    }
}

fn header(t_s: f64) -> Header {
    Header { stamp: Time::from_secs(t_s), frame_id: String::new() }
}

/// `/plant/breakers` now.
pub fn breaker_state(sim: &Simulation) -> BreakerState {
    let (names, closed) = sim.plant().breaker_states().map(|(n, c)| (n.to_string(), c)).unzip();
    BreakerState { header: header(sim.time_s()), names, closed }
}

/// `/dfig/state` now, when the plant has a DFIG.
pub fn dfig_state(sim: &Simulation) -> Option<DfigState> {
    let dfig = sim.plant().dfig()?;
    let m = dfig.measurements(sim.plant().network());
    Some(DfigState {
        header: header(sim.time_s()),
        stator_voltage_pu: m.stator_voltage_pu,
        stator_p_pu: m.stator_p_pu,
        stator_q_pu: m.stator_q_pu,
        total_p_pu: m.total_p_pu,
        dc_link_pu: m.dc_link_pu,
        rotor_current_d_pu: m.rotor_current.re,
        rotor_current_q_pu: m.rotor_current.im,
        stator_current_pu: m.stator_current_pu,
        speed_pu: m.speed_pu,
        torque_pu: m.torque_pu,
        mechanical_p_pu: m.mechanical_p_pu,
        pitch_deg: m.pitch_deg,
        wind_m_s: dfig.wind_m_s(),
        crowbar_on: m.crowbar_on,
        chopper_on: m.chopper_on,
    })
}

/// `/pv/state` now, when the plant has a PV unit.
pub fn pv_state(sim: &Simulation) -> Option<PvState> {
    let m = sim.plant().pv_measurements()?;
    Some(PvState {
        header: header(sim.time_s()),
        irradiance_w_m2: m.irradiance_w_m2,
        temperature_c: m.temperature_c,
        array_v: m.dc_link_v,
        array_a: m.array_current_a,
        p_pu: m.p_pu,
        q_pu: m.q_pu,
        voltage_pu: m.terminal_voltage_pu,
    })
}

/// `/battery/state` now, when the plant has a battery.
pub fn battery_state(sim: &Simulation) -> Option<BatteryState> {
    let m = sim.plant().battery_measurements()?;
    Some(BatteryState {
        header: header(sim.time_s()),
        state_of_charge: m.soc,
        dc_v: m.dc_v,
        dc_a: m.dc_a,
        p_pu: m.p_pu,
        q_pu: m.q_pu,
        voltage_pu: m.terminal_voltage_pu,
    })
}

/// `/grid/buses` now, when the plant's grid is a feeder: every bus phase (`848.a`), its
/// fundamental magnitude [pu] and angle against the substation bus's phase a [deg].
pub fn grid_buses(sim: &Simulation) -> Option<BusVoltages> {
    Some(bus_voltages(sim.time_s(), sim.plant().bus_phasors()?))
}

/// `/grid/buses` from bus phasors at `t_s`.
pub fn bus_voltages(t_s: f64, rows: Vec<crate::plant::feeder::BusPhasor>) -> BusVoltages {
    let mut m = BusVoltages { header: header(t_s), ..BusVoltages::default() };
    for r in rows {
        let phase = ["a", "b", "c"].get(usize::from(r.node).saturating_sub(1)).copied().unwrap_or("?");
        m.names.push(format!("{}.{phase}", r.bus));
        m.v_pu.push(r.v_pu);
        m.angle_deg.push(r.angle_deg);
    }
    m
}
