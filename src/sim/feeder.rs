//! A run of a feeder alone (system `ieee34`): no control loop, the scenario's faults and load
//! breakers at their exact steps, every bus phase's fundamental voltage recorded once per
//! recording period, the regulators' tap changes as events.

use super::{RunEvent, SimError, System};
use crate::plant::feeder::BusPhasor;
use crate::plant::feeder_plant::FeederPlant;
use crate::plant::{PlantError, PlantErrorKind};
use crate::scenario::{Action, Scenario};
use std::io::Write;

/// What a feeder run recorded.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FeederTrace {
    /// Column names: `BUS.PHASE` of every node.
    pub names: Vec<String>,
    /// Rows: time [s] and every node's fundamental voltage [pu].
    pub rows: Vec<(f64, Vec<f64>)>,
    /// Scenario events and tap changes.
    pub events: Vec<RunEvent>,
    /// Every bus phase's phasor over the run's last cycle.
    pub final_phasors: Vec<BusPhasor>,
    /// Power the source delivered over the last cycle [kW, kvar].
    pub source_kw_kvar: (f64, f64),
}

impl FeederTrace {
    /// The voltage rows as CSV (`t_s` and one column per bus phase).
    pub fn write_csv(&self, mut w: impl Write) -> std::io::Result<()> {
        writeln!(w, "t_s,{}", self.names.join(","))?;
        for (t, v) in &self.rows {
            let cols: Vec<String> = v.iter().map(|x| format!("{x:.6}")).collect();
            writeln!(w, "{},{}", (t * 1e9).round() / 1e9, cols.join(","))?;
        }
        Ok(())
    }

    /// The final phasors in the columns of the OpenDSS golden files.
    pub fn write_buses_csv(&self, mut w: impl Write) -> std::io::Result<()> {
        writeln!(w, "{}", BusPhasor::CSV_HEADER)?;
        for p in &self.final_phasors {
            writeln!(w, "{}", p.csv_row())?;
        }
        Ok(())
    }
}

/// An event the feeder cannot take: a breaker or fault it lacks, or a DFIG input.
fn wrong_action(t: f64, action: &Action) -> SimError {
    let kind = match action {
        Action::Fault { fault, .. } => PlantErrorKind::UnknownName { what: "fault", name: fault.clone() },
        Action::Breaker { breaker, .. } => PlantErrorKind::UnknownName { what: "breaker", name: breaker.clone() },
        other => PlantErrorKind::Feeder(format!("`{other}` needs a DFIG, and this system is the feeder alone")),
    };
    SimError::BadScenario { time_s: t, source: PlantError::new(kind) }
}

/// Something that watches a feeder run after each step (a bag recorder).
pub trait FeederObserver {
    /// After the step that ended at `plant.time_s()` (and once before the first).
    fn observe(&mut self, plant: &FeederPlant);
}

/// No observer.
impl FeederObserver for () {
    fn observe(&mut self, _: &FeederPlant) {}
}

/// The feeder of `system` in its initial steady state, once every event of `scenario` is known
/// to name something it has: what [`run_feeder`] needs, checked before anything is written.
pub fn prepare_feeder(system: &System, scenario: &Scenario) -> Result<FeederPlant, SimError> {
    let super::PlantParams::Feeder(params) = &system.plant else {
        return Err(SimError::WrongPlant { system: system.name.clone(), message: "is not a feeder".into() });
    };
    let plant = FeederPlant::new(params, system.config.step_s).map_err(SimError::Setup)?;
    // Every event must name something the feeder has, before anything runs.
    let names: Vec<String> = plant.breaker_states().into_iter().map(|(n, _)| n).collect();
    for e in &scenario.events {
        let ok = match &e.action {
            Action::Fault { fault: n, .. } => n.starts_with("fault_") && names.contains(n),
            Action::Breaker { breaker: n, .. } => !n.starts_with("fault_") && names.contains(n),
            _ => false,
        };
        if !ok {
            return Err(wrong_action(e.at_s, &e.action));
        }
    }
    Ok(plant)
}

/// Run `scenario` on `plant` (from [`prepare_feeder`] for `system`); `progress` gets the
/// simulated time now and then, `observer` sees the plant after every step.
pub fn run_feeder(
    mut plant: FeederPlant,
    system: &System,
    scenario: &Scenario,
    observer: &mut dyn FeederObserver,
    mut progress: impl FnMut(f64),
) -> Result<FeederTrace, SimError> {
    let cfg = system.config;
    let dt = cfg.step_s;
    observer.observe(&plant);
    let mut events = scenario.events.clone();
    events.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
    let mut trace = FeederTrace {
        names: plant.bus_phasors().iter().map(|p| format!("{}.{}", p.bus, p.node)).collect(),
        ..FeederTrace::default()
    };
    let steps = (scenario.duration_s / dt).round() as u64;
    let record = cfg.record_steps() as u64;
    let progress_every = (0.1 / dt).round().max(1.0) as u64;
    let (mut next, mut taps_seen) = (0, 0);
    for k in 0..steps {
        let t = k as f64 * dt;
        while next < events.len() && events[next].at_s <= t + 0.5 * dt {
            let (name, closed) = match &events[next].action {
                Action::Fault { fault, on } => (fault, *on),
                Action::Breaker { breaker, closed } => (breaker, *closed),
                other => return Err(wrong_action(t, other)),
            };
            plant.operate(name, closed).map_err(|e| e.at(t))?;
            trace.events.push(RunEvent { t_s: t, what: format!("scenario: {}", events[next].action) });
            next += 1;
        }
        if k.is_multiple_of(progress_every) {
            progress(t);
        }
        plant.step()?;
        observer.observe(&plant);
        for c in &plant.feeder().tap_changes()[taps_seen..] {
            let what = format!("tap: {} to {} ({:.2} V compensated)", c.regulator, c.tap, c.v_compensated_v);
            trace.events.push(RunEvent { t_s: c.t_s, what });
        }
        taps_seen = plant.feeder().tap_changes().len();
        if (k + 1).is_multiple_of(record) {
            let row = plant.bus_phasors().iter().map(|p| p.v_pu).collect();
            trace.rows.push((plant.time_s(), row));
        }
    }
    trace.final_phasors = plant.bus_phasors();
    let s = plant.source_power_va() / 1e3;
    trace.source_kw_kvar = (s.re, s.im);
    Ok(trace)
}
