//! A run's topics in a bag (DESIGN.md §8), by either path: [`RunBag`] is fed straight from the
//! simulation (`t2grid sim`: telemetry through [`TelemetrySink`], the loop through
//! [`RecordingLink`]) or by the `/recorder` node from DDS ([`super::recorder_node`]). Every
//! message is logged at its own sim-time stamp (the header's, /clock's; others at the last
//! /clock), so both paths give the same bag for the same run.

use super::msgs::{
    type_names, BatteryState, BreakerState, BusVoltages, Clock, DfigState, ErrorSignals, Header, PvState, StringMsg,
    Time, VoltageCommand,
};
use super::telemetry::Telemetry;
use super::telemetry::TelemetrySink;
use crate::bag::{BackgroundWriter, BagError, BagWriter, Metadata, TopicId};
use crate::control::Controller;
use crate::control::Dq;
use crate::scenario::Scenario;
use crate::sim::{
    with_controller_thread, ControlLink, ControllerPlacement, InProcess, SimError, Simulation, System, Trace,
};
use serde::Serialize;
use std::cell::RefCell;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

/// A topic a run may record; a loop's topics carry the loop's place among the plant's loops.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum RunTopic {
    Timeline,
    Clock,
    Breakers,
    DfigState,
    PvState,
    BatteryState,
    WindSpeed,
    Irradiance,
    ParameterEvents,
    GridBuses,
    Error(usize),
    Command(usize),
    LoopDelay(usize),
}

/// The most control loops a run records: one per loop name of DESIGN.md §3.
pub const MAX_LOOPS: usize = 4;

/// How many topics a run may have: the ten of the plant, three per loop.
const RUN_TOPIC_COUNT: usize = 10 + 3 * MAX_LOOPS;

impl RunTopic {
    /// The topic's place in a bag's table of channels.
    fn slot(self) -> usize {
        match self {
            Self::Timeline => 0,
            Self::Clock => 1,
            Self::Breakers => 2,
            Self::DfigState => 3,
            Self::PvState => 4,
            Self::BatteryState => 5,
            Self::WindSpeed => 6,
            Self::Irradiance => 7,
            Self::ParameterEvents => 8,
            Self::GridBuses => 9,
            Self::Error(l) => 10 + 3 * l,
            Self::Command(l) => 11 + 3 * l,
            Self::LoopDelay(l) => 12 + 3 * l,
        }
    }
}

/// The topics of a run of a plant with `units` (`dfig`, `pv`) and its loops `loops` (at most
/// [`MAX_LOOPS`]), each with its name and type, in the order a bag lists them: the run's, each
/// unit's state, each loop's, each unit's inputs, the parameter events and the feeder's buses.
/// Every run of the same system lists the same topics, with or without messages.
pub fn run_topics(units: &[&str], loops: &[&str]) -> Vec<(RunTopic, String, (&'static str, &'static str))> {
    let t = |topic, name: &str, ty| (topic, name.to_string(), ty);
    let mut topics = vec![
        t(RunTopic::Timeline, "/scenario/timeline", type_names::STRING),
        t(RunTopic::Clock, "/clock", type_names::CLOCK),
        t(RunTopic::Breakers, "/plant/breakers", type_names::BREAKER_STATE),
    ];
    for unit in units {
        match *unit {
            "dfig" => topics.push(t(RunTopic::DfigState, "/dfig/state", type_names::DFIG_STATE)),
            "pv" => topics.push(t(RunTopic::PvState, "/pv/state", type_names::PV_STATE)),
            "battery" => topics.push(t(RunTopic::BatteryState, "/battery/state", type_names::BATTERY_STATE)),
            _ => {}
        }
    }
    for (l, name) in loops.iter().enumerate().take(MAX_LOOPS) {
        topics.extend([
            t(RunTopic::Error(l), &format!("/{name}/error"), type_names::ERROR_SIGNALS),
            t(RunTopic::Command(l), &format!("/{name}/command"), type_names::VOLTAGE_COMMAND),
            t(RunTopic::LoopDelay(l), &format!("/{name}/loop_delay"), type_names::FLOAT64),
        ]);
    }
    for unit in units {
        match *unit {
            "dfig" => topics.push(t(RunTopic::WindSpeed, "/dfig/wind_speed", type_names::FLOAT64)),
            "pv" => topics.push(t(RunTopic::Irradiance, "/pv/irradiance", type_names::FLOAT64)),
            _ => {}
        }
    }
    topics.push(t(RunTopic::ParameterEvents, "/parameter_events", type_names::PARAMETER_EVENT));
    topics.push(t(RunTopic::GridBuses, "/grid/buses", type_names::BUS_VOLTAGES));
    topics
}

/// Whether a message of sample `seq` is new: the plant re-sends an unanswered sample and the
/// controller answers repeats again, and a recorder keeps each seq once, as the in-process path
/// does. `last` is the last seq kept.
pub fn first_of_seq(last: &mut Option<u64>, seq: u64) -> bool {
    let new = last.is_none_or(|l| seq > l);
    if new {
        *last = Some(seq);
    }
    new
}

/// Sim time [s] as log time [ns].
pub fn log_time_ns(t: Time) -> u64 {
    t.sec.max(0) as u64 * 1_000_000_000 + t.nanosec as u64
}

/// The bag of one run, written on its own thread (the run only serializes).
pub struct RunBag {
    writer: BackgroundWriter,
    /// Each run topic's channel, when the run has it.
    ids: [Option<TopicId>; RUN_TOPIC_COUNT],
    last_clock_ns: u64,
    /// The first write error (telemetry sinks cannot fail; [`RunBag::finish`] reports it).
    error: Option<BagError>,
}

impl RunBag {
    /// Create the bag directory `dir` with every topic of a run of `units` and loops `loops`
    /// ([`run_topics`]).
    pub fn create(dir: &Path, units: &[&str], loops: &[&str]) -> Result<Self, BagError> {
        let mut writer = BagWriter::create(dir)?;
        let mut ids = [None; RUN_TOPIC_COUNT];
        for (topic, name, (pkg, ty)) in run_topics(units, loops) {
            ids[topic.slot()] = Some(writer.add_topic(&super::naming::get().full(&name), &format!("{pkg}/msg/{ty}"))?);
        }
        Ok(Self { writer: BackgroundWriter::new(writer)?, ids, last_clock_ns: 0, error: None })
    }

    /// The bag directory.
    pub fn dir(&self) -> &Path {
        self.writer.dir()
    }

    /// Write `msg` on `topic` at `log_time_ns`.
    pub fn write<M: Serialize>(&mut self, topic: RunTopic, log_time_ns: u64, msg: &M) {
        if topic == RunTopic::Clock {
            self.last_clock_ns = log_time_ns;
        }
        let Some(id) = self.ids[topic.slot()] else { return };
        if let Err(e) = self.writer.write(id, log_time_ns, msg) {
            self.error.get_or_insert(e);
        }
    }

    /// Write `msg` at the last /clock time (messages without a stamp).
    pub fn write_now<M: Serialize>(&mut self, topic: RunTopic, msg: &M) {
        self.write(topic, self.last_clock_ns, msg);
    }

    /// Whether writing the bag has failed (a full disk): a run stops rather than go on
    /// recording into nothing.
    pub fn failed(&self) -> bool {
        self.error.is_some() || self.writer.failed()
    }

    /// The last /clock written [s].
    pub fn clock_s(&self) -> f64 {
        self.last_clock_ns as f64 * 1e-9
    }

    /// The scenario file's text, at t = 0.
    pub fn timeline(&mut self, text: &str) {
        self.write(RunTopic::Timeline, 0, &StringMsg { data: text.to_string() });
    }

    /// Close the bag (summary, metadata.yaml); the first write error, if any, is the result.
    pub fn finish(self) -> Result<Metadata, BagError> {
        let metadata = self.writer.finish()?;
        match self.error {
            Some(e) => Err(e),
            None => Ok(metadata),
        }
    }
}

impl TelemetrySink for RunBag {
    fn clock(&mut self, m: &Clock) {
        self.write(RunTopic::Clock, log_time_ns(m.clock), m);
    }
    fn dfig_state(&mut self, m: &DfigState) {
        self.write(RunTopic::DfigState, log_time_ns(m.header.stamp), m);
    }
    fn pv_state(&mut self, m: &PvState) {
        self.write(RunTopic::PvState, log_time_ns(m.header.stamp), m);
    }
    fn battery_state(&mut self, m: &BatteryState) {
        self.write(RunTopic::BatteryState, log_time_ns(m.header.stamp), m);
    }
    fn breakers(&mut self, m: &BreakerState) {
        self.write(RunTopic::Breakers, log_time_ns(m.header.stamp), m);
    }
    fn grid_buses(&mut self, m: &BusVoltages) {
        self.write(RunTopic::GridBuses, log_time_ns(m.header.stamp), m);
    }
}

/// One run's bag shared by the nodes of one process (`t2grid run`): what the plant publishes
/// and receives goes straight in (intra-process delivery, as ROS 2's intra-process
/// communication does), the `/recorder` adds what arrives over DDS from elsewhere. Without it
/// every control-loop message would cross DDS twice, once to a fourth participant.
#[derive(Clone)]
pub struct SharedBag(Arc<Mutex<Option<RunBag>>>);

impl SharedBag {
    /// Share `bag`.
    pub fn new(bag: RunBag) -> Self {
        Self(Arc::new(Mutex::new(Some(bag))))
    }

    /// `f` on the bag, unless it is closed (a node that panicked while writing poisons nothing:
    /// the bag's state is consistent between writes).
    pub fn with<R>(&self, f: impl FnOnce(&mut RunBag) -> R) -> Option<R> {
        self.0.lock().unwrap_or_else(PoisonError::into_inner).as_mut().map(f)
    }

    /// Close the bag (summary, metadata.yaml); later writes are dropped.
    pub fn finish(&self) -> Result<Metadata, BagError> {
        let bag = self.0.lock().unwrap_or_else(PoisonError::into_inner).take();
        bag.ok_or(BagError::Closed)?.finish()
    }
}

impl TelemetrySink for SharedBag {
    fn clock(&mut self, m: &Clock) {
        self.with(|b| b.clock(m));
    }
    fn dfig_state(&mut self, m: &DfigState) {
        self.with(|b| b.dfig_state(m));
    }
    fn pv_state(&mut self, m: &PvState) {
        self.with(|b| b.pv_state(m));
    }
    fn battery_state(&mut self, m: &BatteryState) {
        self.with(|b| b.battery_state(m));
    }
    fn breakers(&mut self, m: &BreakerState) {
        self.with(|b| b.breakers(m));
    }
    fn grid_buses(&mut self, m: &BusVoltages) {
        self.with(|b| b.grid_buses(m));
    }
}

/// A link that records one control loop - each sample and its answer, as the plant and the
/// controller publish them over DDS - into a [`RunBag`] that the run's other links share.
pub struct RecordingLink<'a, 'b> {
    inner: &'a mut dyn ControlLink,
    bag: &'a RefCell<&'b mut RunBag>,
    /// The loop's place among the plant's loops.
    loop_ix: usize,
    /// The sample sent whose answer is awaited: seq, time [s], errors.
    in_flight: Option<(u64, f64, Dq)>,
}

impl<'a, 'b> RecordingLink<'a, 'b> {
    /// Record `inner`, the link of the plant's loop `loop_ix`, into `bag`.
    pub fn new(inner: &'a mut dyn ControlLink, bag: &'a RefCell<&'b mut RunBag>, loop_ix: usize) -> Self {
        Self { inner, bag, loop_ix, in_flight: None }
    }

    fn record(&mut self, seq: u64, t_s: f64, error: Dq, command: Dq) {
        let header = Header { stamp: Time::from_secs(t_s), frame_id: String::new() };
        let t = log_time_ns(header.stamp);
        let e = ErrorSignals { header: header.clone(), seq, d: error.d, q: error.q };
        let mut bag = self.bag.borrow_mut();
        bag.write(RunTopic::Error(self.loop_ix), t, &e);
        bag.write(RunTopic::Command(self.loop_ix), t, &VoltageCommand { header, seq, d: command.d, q: command.q });
    }
}

impl ControlLink for RecordingLink<'_, '_> {
    fn initialize(&mut self, steady_command: Dq) -> Result<(), SimError> {
        self.inner.initialize(steady_command)?;
        self.record(0, 0.0, steady_command, steady_command);
        Ok(())
    }

    fn exchange(&mut self, seq: u64, t_s: f64, error: Dq, dt_s: f64) -> Result<Dq, SimError> {
        match self.send(seq, t_s, error, dt_s)? {
            Some(command) => Ok(command),
            None => self.receive(),
        }
    }

    fn send(&mut self, seq: u64, t_s: f64, error: Dq, dt_s: f64) -> Result<Option<Dq>, SimError> {
        let sent = self.inner.send(seq, t_s, error, dt_s)?;
        match sent {
            Some(command) => self.record(seq, t_s, error, command),
            None => self.in_flight = Some((seq, t_s, error)),
        }
        Ok(sent)
    }

    fn receive(&mut self) -> Result<Dq, SimError> {
        let command = self.inner.receive()?;
        if let Some((seq, t_s, error)) = self.in_flight.take() {
            self.record(seq, t_s, error, command);
        }
        Ok(command)
    }

    fn idle(&mut self) {
        self.inner.idle();
    }

    fn take_event(&mut self) -> Option<String> {
        self.inner.take_event()
    }
}

/// Run `scenario` in process with one controller per loop (in the order of the plant's loops),
/// writing every run topic into `bag` as the DDS nodes would publish them (`scenario_text`: the
/// scenario file, for /scenario/timeline). The controller of a plant with one loop computes
/// where `placement` says; several loops compute on this thread. `progress(t)` is called every
/// simulated 0.1 s; `stop` ends the run early (the trace says when).
#[allow(clippy::too_many_arguments)]
pub fn run_in_process(
    system: &System,
    scenario: &Scenario,
    scenario_text: &str,
    controllers: &mut [&mut dyn Controller],
    placement: ControllerPlacement,
    bag: &mut RunBag,
    stop: &AtomicBool,
    progress: impl FnMut(f64),
) -> Result<Trace, SimError> {
    bag.timeline(scenario_text);
    let bag = RefCell::new(bag);
    match (controllers, placement) {
        ([one], ControllerPlacement::OwnThread | ControllerPlacement::Adaptive) => {
            with_controller_thread(&mut **one, placement == ControllerPlacement::Adaptive, |link| {
                record_run(system, scenario, &mut [RecordingLink::new(link, &bag, 0)], &bag, stop, progress)
            })
        }
        (controllers, _) => {
            let mut in_process: Vec<InProcess<'_>> = controllers.iter_mut().map(|c| InProcess(&mut **c)).collect();
            let mut links: Vec<RecordingLink<'_, '_>> =
                in_process.iter_mut().enumerate().map(|(l, link)| RecordingLink::new(link, &bag, l)).collect();
            record_run(system, scenario, &mut links, &bag, stop, progress)
        }
    }
}

fn record_run(
    system: &System,
    scenario: &Scenario,
    links: &mut [RecordingLink<'_, '_>],
    bag: &RefCell<&mut RunBag>,
    stop: &AtomicBool,
    mut progress: impl FnMut(f64),
) -> Result<Trace, SimError> {
    let mut links: Vec<&mut dyn ControlLink> = links.iter_mut().map(|l| l as &mut dyn ControlLink).collect();
    let mut sim = Simulation::new(system, scenario, &mut links)?;
    let mut telemetry = Telemetry::new(system.node.telemetry_rate_hz);
    let progress_every = (0.1 / system.config.step_s).round().max(1.0) as u64;
    while !sim.done() {
        if sim.step_index().is_multiple_of(progress_every) {
            progress(sim.time_s());
            if bag.borrow().failed() {
                sim.record_event(format!("the bag could not be written: the run stopped at {:.6} s", sim.time_s()));
                break;
            }
        }
        if telemetry.due(&sim) {
            telemetry.emit(&sim, &mut **bag.borrow_mut());
        }
        if stop.load(Ordering::Relaxed) {
            sim.record_event(format!("run stopped by a signal at {:.6} s", sim.time_s()));
            break;
        }
        sim.step(&mut links)?;
    }
    telemetry.emit_state(&sim, &mut **bag.borrow_mut());
    Ok(sim.into_trace())
}

/// Records a feeder-only run (system `ieee34`) into a [`RunBag`] as a plant node would publish
/// it: /clock at the telemetry rate, /plant/breakers on every change, /grid/buses once a cycle.
pub struct FeederRecorder<'a> {
    /// The bag.
    pub bag: &'a mut RunBag,
    clock_period_s: f64,
    cycle_s: f64,
    next_clock_s: f64,
    next_buses_s: f64,
    /// The switch state last seen: the breakers are looked at only when it changes.
    switches: Option<crate::plant::network::SwitchState>,
    closed: Option<Vec<bool>>,
}

impl<'a> FeederRecorder<'a> {
    /// Record into `bag`, /clock at `telemetry_rate_hz`, /grid/buses at `frequency_hz`.
    pub fn new(bag: &'a mut RunBag, telemetry_rate_hz: f64, frequency_hz: f64) -> Self {
        Self {
            bag,
            clock_period_s: 1.0 / telemetry_rate_hz,
            cycle_s: 1.0 / frequency_hz,
            next_clock_s: 0.0,
            next_buses_s: 0.0,
            switches: None,
            closed: None,
        }
    }
}

impl crate::sim::feeder::FeederObserver for FeederRecorder<'_> {
    fn observe(&mut self, plant: &crate::plant::feeder_plant::FeederPlant) {
        let t = plant.time_s();
        let eps = 1e-9;
        if t + eps >= self.next_clock_s {
            self.bag.clock(&Clock { clock: Time::from_secs(t) });
            self.next_clock_s += self.clock_period_s;
        }
        let switches = plant.network().switches();
        if self.switches != Some(switches) {
            self.switches = Some(switches);
            let (names, closed): (Vec<String>, Vec<bool>) = plant.breaker_states().into_iter().unzip();
            if self.closed.as_ref() != Some(&closed) {
                let header = Header { stamp: Time::from_secs(t), frame_id: String::new() };
                self.bag.breakers(&BreakerState { header, names, closed: closed.clone() });
                self.closed = Some(closed);
            }
        }
        if t + eps >= self.next_buses_s {
            self.bag.grid_buses(&super::telemetry::bus_voltages(t, plant.bus_phasors()));
            self.next_buses_s += self.cycle_s;
        }
    }
}
