//! The recorded trace of a run (CSV until the bag writer of the bags issue replaces it).

use crate::control::Dq;
use crate::plant::dfig::DfigMeasurements;
use crate::plant::grid::FeederMeasurements;
use std::io::Write;

/// One recorded instant, per unit unless named otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceRow {
    /// Time [s].
    pub t_s: f64,
    /// Stator voltage magnitude.
    pub stator_voltage_pu: f64,
    /// Stator active power, generated.
    pub stator_p_pu: f64,
    /// Stator reactive power, generated.
    pub stator_q_pu: f64,
    /// Active power to the grid (stator + grid-side converter).
    pub total_p_pu: f64,
    /// DC link voltage.
    pub dc_link_pu: f64,
    /// Rotor current magnitude.
    pub rotor_current_pu: f64,
    /// Stator current magnitude.
    pub stator_current_pu: f64,
    /// Generator speed.
    pub speed_pu: f64,
    /// Wind speed [m/s].
    pub wind_m_s: f64,
    /// Rotor-current errors (raw, also while the crowbar is on).
    pub error_d: f64,
    /// q-axis error.
    pub error_q: f64,
    /// Controller command (before decoupling).
    pub command_d: f64,
    /// q-axis command.
    pub command_q: f64,
    /// Crowbar on.
    pub crowbar: bool,
    /// The feeder around the DFIG, when the grid is a feeder (CSV: `nan` otherwise).
    pub feeder: Option<FeederMeasurements>,
}

impl TraceRow {
    /// Where the crowbar is among [`TraceRow::columns`].
    pub const CROWBAR: usize = 14;

    /// Every value of the row in the order of [`Trace::HEADER`]: the crowbar as 0 or 1, the
    /// feeder's four NaN without a feeder.
    pub fn columns(&self) -> [f64; 19] {
        let f = self
            .feeder
            .map_or([f64::NAN; 4], |f| [f.substation_v_pu, f.substation_p_mw, f.substation_q_mvar, f.fault_bus_v_pu]);
        [
            self.t_s,
            self.stator_voltage_pu,
            self.stator_p_pu,
            self.stator_q_pu,
            self.total_p_pu,
            self.dc_link_pu,
            self.rotor_current_pu,
            self.stator_current_pu,
            self.speed_pu,
            self.wind_m_s,
            self.error_d,
            self.error_q,
            self.command_d,
            self.command_q,
            f64::from(u8::from(self.crowbar)),
            f[0],
            f[1],
            f[2],
            f[3],
        ]
    }

    /// A row from the plant's measurements and the last control exchange.
    pub fn new(t_s: f64, m: &DfigMeasurements, feeder: Option<FeederMeasurements>, wind_m_s: f64, command: Dq) -> Self {
        Self {
            t_s,
            stator_voltage_pu: m.stator_voltage_pu,
            stator_p_pu: m.stator_p_pu,
            stator_q_pu: m.stator_q_pu,
            total_p_pu: m.total_p_pu,
            dc_link_pu: m.dc_link_pu,
            rotor_current_pu: m.rotor_current.norm(),
            stator_current_pu: m.stator_current_pu,
            speed_pu: m.speed_pu,
            wind_m_s,
            error_d: m.rotor_current_error.re,
            error_q: m.rotor_current_error.im,
            command_d: command.d,
            command_q: command.q,
            crowbar: m.crowbar_on,
            feeder,
        }
    }
}

/// Something that happened during a run: a scenario event, a fallback, a hand input.
#[derive(Debug, Clone, PartialEq)]
pub struct RunEvent {
    /// Simulation time [s].
    pub t_s: f64,
    /// What happened.
    pub what: String,
}

/// A run's rows in time order, and its events.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trace {
    /// The rows.
    pub rows: Vec<TraceRow>,
    /// The events, in time order.
    pub events: Vec<RunEvent>,
}

impl Trace {
    /// An empty trace with room for `n` rows.
    pub fn with_capacity(n: usize) -> Self {
        Self { rows: Vec::with_capacity(n), events: Vec::new() }
    }

    /// Write the events as CSV (`t_s,event`).
    pub fn write_events_csv(&self, mut w: impl Write) -> std::io::Result<()> {
        writeln!(w, "t_s,event")?;
        for e in &self.events {
            writeln!(w, "{},\"{}\"", (e.t_s * 1e9).round() / 1e9, e.what.replace('"', "\"\""))?;
        }
        Ok(())
    }

    /// Append a row.
    pub fn push(&mut self, row: TraceRow) {
        self.rows.push(row);
    }

    /// The CSV header.
    pub const HEADER: &'static str = "t_s,stator_voltage_pu,stator_p_pu,stator_q_pu,total_p_pu,dc_link_pu,rotor_current_pu,stator_current_pu,speed_pu,wind_m_s,error_d_pu,error_q_pu,command_d_pu,command_q_pu,crowbar,substation_v_pu,substation_p_mw,substation_q_mvar,fault_bus_v_pu";

    /// Write as CSV: [`Trace::HEADER`], then each row's [`TraceRow::columns`] (the crowbar as 0 or
    /// 1, the feeder's columns `nan` without a feeder).
    pub fn write_csv(&self, mut w: impl Write) -> std::io::Result<()> {
        writeln!(w, "{}", Self::HEADER)?;
        for r in &self.rows {
            for (i, x) in r.columns().into_iter().enumerate() {
                let sep = if i == 0 { "" } else { "," };
                match x {
                    _ if i == TraceRow::CROWBAR => write!(w, "{sep}{}", x as u8)?,
                    x if x.is_nan() => write!(w, "{sep}nan")?,
                    x => write!(w, "{sep}{x}")?,
                }
            }
            writeln!(w)?;
        }
        Ok(())
    }
}
