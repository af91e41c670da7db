//! The recorded trace of a run: one row per recording period, its columns those of the plant -
//! time, every unit's measurements ([`crate::plant::unit::Unit::trace_columns`]), every loop's
//! last command, the feeder's measurements - and the run's events.
//!
//! A plant of one unit names its columns as the unit does (`stator_p_pu`); a plant of several
//! prefixes each with its unit's or loop's name (`pv.p_pu`, `pv/inverter.command_d_pu`).

use crate::plant::grid::FeederMeasurements;
use std::io::Write;

/// A column of a trace.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TraceColumn {
    /// Name (with its unit or "pu").
    pub name: String,
    /// A flag: 0 or 1, written as an integer.
    pub flag: bool,
}

/// The columns of the feeder's measurements, NaN where the grid is not the IEEE feeder.
pub const FEEDER_COLUMNS: [&str; 4] = ["substation_v_pu", "substation_p_mw", "substation_q_mvar", "fault_bus_v_pu"];

/// The values of [`FEEDER_COLUMNS`].
pub fn feeder_values(f: Option<FeederMeasurements>) -> [f64; 4] {
    f.map_or([f64::NAN; 4], |f| [f.substation_v_pu, f.substation_p_mw, f.substation_q_mvar, f.fault_bus_v_pu])
}

/// Something that happened during a run: a scenario event, a fallback, a hand input.
#[derive(Debug, Clone, PartialEq)]
pub struct RunEvent {
    /// Simulation time [s].
    pub t_s: f64,
    /// What happened.
    pub what: String,
}

/// A run's rows in time order, and its events. Two traces are equal when their columns,
/// events and every value's bits are (a column of NaN equals itself).
#[derive(Debug, Clone, Default)]
pub struct Trace {
    columns: Vec<TraceColumn>,
    /// Row-major values, `columns.len()` per row.
    values: Vec<f64>,
    /// The events, in time order.
    pub events: Vec<RunEvent>,
}

impl PartialEq for Trace {
    fn eq(&self, other: &Self) -> bool {
        self.columns == other.columns
            && self.events == other.events
            && self.values.len() == other.values.len()
            && self.values.iter().zip(&other.values).all(|(a, b)| a.to_bits() == b.to_bits())
    }
}

impl Trace {
    /// An empty trace of `columns` (`t_s` first) with room for `rows` rows.
    pub fn new(columns: Vec<TraceColumn>, rows: usize) -> Self {
        let values = Vec::with_capacity(rows * columns.len());
        Self { columns, values, events: Vec::new() }
    }

    /// A trace of events alone (a feeder run's, whose rows are its bus voltages).
    pub fn of_events(events: Vec<RunEvent>) -> Self {
        Self { events, ..Self::default() }
    }

    /// The columns.
    pub fn columns(&self) -> &[TraceColumn] {
        &self.columns
    }

    /// Rows recorded.
    pub fn len(&self) -> usize {
        self.values.len().checked_div(self.columns.len()).unwrap_or(0)
    }

    /// True before the first row.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Row `i`'s values.
    pub fn row(&self, i: usize) -> &[f64] {
        let n = self.columns.len();
        &self.values[i * n..(i + 1) * n]
    }

    /// Every row, in time order.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        self.values.chunks_exact(self.columns.len().max(1))
    }

    /// Where column `name` is.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.name == name)
    }

    /// Column `name`'s values in time order.
    pub fn column(&self, name: &str) -> Option<impl Iterator<Item = f64> + '_> {
        let i = self.column_index(name)?;
        Some(self.rows().map(move |r| r[i]))
    }

    /// Append a row: its values are pushed by `fill`, which must push one per column.
    pub fn push_with(&mut self, fill: impl FnOnce(&mut Vec<f64>)) {
        let before = self.values.len();
        fill(&mut self.values);
        debug_assert_eq!(self.values.len() - before, self.columns.len(), "a trace row of the wrong width");
    }

    /// The DFIG's view of every row, when the run's plant has a DFIG (what the chapter-3 and
    /// chapter-4 metrics read).
    pub fn dfig_rows(&self) -> Option<Vec<TraceRow>> {
        let find = |name: &str| self.column_index(name).or_else(|| self.column_index(&format!("dfig.{name}")));
        let command = |axis: &str| {
            find(&format!("command_{axis}_pu")).or_else(|| self.column_index(&format!("dfig/rsc.command_{axis}_pu")))
        };
        let mut at = [0usize; 14];
        for (slot, name) in at.iter_mut().zip(&TraceRow::NAMES[1..12]) {
            *slot = find(name)?;
        }
        (at[11], at[12], at[13]) = (command("d")?, command("q")?, find("crowbar")?);
        let feeder: Option<Vec<usize>> = FEEDER_COLUMNS.iter().map(|n| self.column_index(n)).collect();
        Some(
            self.rows()
                .map(|r| {
                    let v = |i: usize| r[at[i]];
                    let f = feeder.as_ref().map(|f| f.iter().map(|&i| r[i]).collect::<Vec<_>>());
                    TraceRow {
                        t_s: r[0],
                        stator_voltage_pu: v(0),
                        stator_p_pu: v(1),
                        stator_q_pu: v(2),
                        total_p_pu: v(3),
                        dc_link_pu: v(4),
                        rotor_current_pu: v(5),
                        stator_current_pu: v(6),
                        speed_pu: v(7),
                        wind_m_s: v(8),
                        error_d: v(9),
                        error_q: v(10),
                        command_d: v(11),
                        command_q: v(12),
                        crowbar: v(13) != 0.0,
                        feeder: f.filter(|f| !f[0].is_nan()).map(|f| FeederMeasurements {
                            substation_v_pu: f[0],
                            substation_p_mw: f[1],
                            substation_q_mvar: f[2],
                            fault_bus_v_pu: f[3],
                            site_v_pu: [f64::NAN; crate::plant::grid::MAX_SITES],
                        }),
                    }
                })
                .collect(),
        )
    }

    /// Write the events as CSV (`t_s,event`).
    pub fn write_events_csv(&self, mut w: impl Write) -> std::io::Result<()> {
        writeln!(w, "t_s,event")?;
        for e in &self.events {
            writeln!(w, "{},\"{}\"", (e.t_s * 1e9).round() / 1e9, e.what.replace('"', "\"\""))?;
        }
        Ok(())
    }

    /// Write as CSV: the column names, then each row (flags as 0 or 1, NaN as `nan`, numbers in
    /// the shortest form that reads back to the same bits, `1e-7` style below 1e-5).
    ///
    /// The numbers go through zmij rather than `{}`: std's shortest formatting took more time
    /// than a PV run's simulation.
    pub fn write_csv(&self, mut w: impl Write) -> std::io::Result<()> {
        let names: Vec<&str> = self.columns.iter().map(|c| c.name.as_str()).collect();
        writeln!(w, "{}", names.join(","))?;
        let mut number = zmij::Buffer::new();
        let mut line = Vec::with_capacity(32 * self.columns.len());
        for r in self.rows() {
            line.clear();
            for (i, (x, c)) in r.iter().zip(&self.columns).enumerate() {
                if i > 0 {
                    line.push(b',');
                }
                match *x {
                    x if c.flag => write!(line, "{}", x as u8)?,
                    x if x.is_nan() => line.extend_from_slice(b"nan"),
                    x => line.extend_from_slice(number.format(x).as_bytes()),
                }
            }
            line.push(b'\n');
            w.write_all(&line)?;
        }
        Ok(())
    }
}

/// One recorded instant of a DFIG run, per unit unless named otherwise.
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
    /// The feeder around the DFIG, when the grid is a feeder.
    pub feeder: Option<FeederMeasurements>,
}

impl TraceRow {
    /// Where the crowbar is among [`TraceRow::columns`].
    pub const CROWBAR: usize = 14;

    /// The names of [`TraceRow::columns`].
    pub const NAMES: [&'static str; 19] = [
        "t_s",
        "stator_voltage_pu",
        "stator_p_pu",
        "stator_q_pu",
        "total_p_pu",
        "dc_link_pu",
        "rotor_current_pu",
        "stator_current_pu",
        "speed_pu",
        "wind_m_s",
        "error_d_pu",
        "error_q_pu",
        "command_d_pu",
        "command_q_pu",
        "crowbar",
        FEEDER_COLUMNS[0],
        FEEDER_COLUMNS[1],
        FEEDER_COLUMNS[2],
        FEEDER_COLUMNS[3],
    ];

    /// Every value of the row in the order of [`TraceRow::NAMES`]: the crowbar as 0 or 1, the
    /// feeder's four NaN without a feeder.
    pub fn columns(&self) -> [f64; 19] {
        let f = feeder_values(self.feeder);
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
}
