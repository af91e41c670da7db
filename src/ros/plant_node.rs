//! The `/plant` node: steps a [`Simulation`] and is its face on ROS 2 - `/clock`, `/dfig/state`
//! and `/plant/breakers` out; `/dfig/wind_speed` and the `/plant/set_breaker` service in; every
//! system parameter a ROS 2 parameter (the live ones: `q_ref_pu`, `wind_m_s`,
//! `telemetry_rate_hz`; the rest are fixed for the run and say so when set).

use super::msgs::{
    type_names, BatteryState, BreakerState, BusVoltages, Clock, DfigState, PvState, SetBreakerRequest,
    SetBreakerResponse,
};
use super::params::{declare, Apply};
use super::record::SharedBag;
use super::telemetry::{Both, Telemetry, TelemetrySink};
use super::topics::{service_qos, PlantTopics};
use super::{spin, RosError};
use crate::params::{ParamMap, ParamValue};
use crate::scenario::Action;
use crate::sim::{ControlLink, SimError, Simulation, System};
use ros2_client::dds::{Context, Node, NodeLoggingHandle, Server, ServiceMapping};
use ros2_client::log::LogLevel;
use ros2_client::{rosout, Name, ServiceTypeName};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Parameters that change the running plant; every other one is fixed for a run.
const LIVE: [&str; 3] = ["q_ref_pu", "wind_m_s", "telemetry_rate_hz"];

/// How a run is paced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pacing {
    /// As fast as the controller answers (lockstep).
    Free,
    /// Simulated time follows the wall clock times `factor` (1 = real time).
    WallClock {
        /// Simulated seconds per wall-clock second.
        factor: f64,
    },
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunEnd {
    /// The scenario's duration was simulated.
    Completed,
    /// Stopped from outside (Ctrl-C) at this simulated time [s].
    Stopped(f64),
}

/// The `/plant` node.
pub struct PlantNode {
    topics: PlantTopics,
    set_breaker: Server<SetBreakerRequest, SetBreakerResponse>,
    changes: Receiver<(String, ParamValue)>,
    telemetry: Telemetry,
    /// The run's bag when the recorder is in this process: telemetry goes there too.
    bag: Option<SharedBag>,
    logger: NodeLoggingHandle,
    deadlines: DeadlineWatch,
    node: Node,
}

/// Validate a set against the whole system (ranges, consistency), then pass live changes on.
fn applier(params: ParamMap, sink: std::sync::mpsc::Sender<(String, ParamValue)>) -> Apply {
    let current = Mutex::new(params);
    Box::new(move |name, value| {
        let mut current = current.lock().map_err(|_| "the parameter lock is poisoned".to_string())?;
        if current.get(name) == Some(&value) {
            return Ok(());
        }
        if !LIVE.contains(&name) {
            return Err(format!(
                "{name} is fixed for the run (set it in the system file); live parameters: {}",
                LIVE.join(", ")
            ));
        }
        let mut next = current.clone();
        next.origin = crate::params::Origin::Runtime;
        next.set(name, value.clone());
        System::from_params(&next).map_err(|e| e.to_string())?;
        current.set(name, value.clone());
        sink.send((name.to_string(), value)).map_err(|_| "the plant has stopped".to_string())
    })
}

impl PlantNode {
    /// `/plant` on `ctx` for `system`.
    pub fn new(ctx: &Context, system: &System) -> Result<Self, RosError> {
        let err = |message: String| RosError { domain_id: ctx.domain_id(), message };
        let (sink, changes) = channel();
        let options = declare(&system.params, applier(system.params.clone(), sink));
        let name = super::naming::node_name("plant").map_err(err)?;
        let mut node = ctx.new_node(name, options).map_err(|e| err(format!("creating /plant: {e:?}")))?;
        let topics = PlantTopics::new(&mut node, &system.unit_names()).map_err(err)?;
        let (pkg, ty) = type_names::SET_BREAKER;
        let (ns, base) = super::naming::topic("/plant", "set_breaker");
        let service = Name::new(&ns, &base).map_err(|e| err(format!("{e:?}")))?;
        let set_breaker = node
            .create_server(
                ServiceMapping::Enhanced,
                &service,
                &ServiceTypeName::new(pkg, ty),
                service_qos(),
                service_qos(),
            )
            .map_err(|e| err(format!("service /plant/set_breaker: {e:?}")))?;
        let logger = node.logging_handle();
        spin::start(ctx, &mut node).map_err(err)?;
        let telemetry = Telemetry::new(system.node.telemetry_rate_hz);
        let deadlines = DeadlineWatch::new(system.node.max_missed_share);
        Ok(Self { topics, set_breaker, changes, telemetry, bag: None, logger, node, deadlines })
    }

    /// Write the telemetry into `bag` as well as publishing it (intra-process recording).
    pub fn recording(mut self, bag: SharedBag) -> Self {
        self.bag = Some(bag);
        self
    }

    /// `emit` with the telemetry schedule and where it goes: the publishers, and the bag too
    /// when the recorder is in this process.
    fn emit(&mut self, emit: impl FnOnce(&mut Telemetry, &mut dyn TelemetrySink)) {
        match &mut self.bag {
            Some(bag) => emit(&mut self.telemetry, &mut Both(&mut self.topics, bag)),
            None => emit(&mut self.telemetry, &mut self.topics),
        }
    }

    /// The node, to create the control-loop topics on.
    pub fn node_mut(&mut self) -> &mut Node {
        &mut self.node
    }

    /// Log to /rosout.
    pub fn log(&self, level: LogLevel, text: &str) {
        rosout!(self.logger, level, "{text}");
    }

    /// Inputs from outside: parameter changes, the wind topic, breaker service calls.
    fn poll_inputs(&mut self, sim: &mut Simulation) {
        while let Ok((name, value)) = self.changes.try_recv() {
            let v = value.as_f64().unwrap_or(f64::NAN);
            let applied = match name.as_str() {
                "q_ref_pu" | "wind_m_s" => sim.apply(&Action::Input { input: format!("dfig.{name}"), value: v }),
                "telemetry_rate_hz" => {
                    self.telemetry.set_rate(v);
                    Ok(())
                }
                _ => continue,
            };
            match applied {
                Ok(()) => sim.record_event(format!("parameter {name} = {value}")),
                Err(e) => self.log(LogLevel::Warn, &format!("parameter {name} = {value} not applied: {e}")),
            }
        }
        // Other nodes' parameter changes (a controller's `ku` ...), at the sample they reach the
        // plant; the plant's own are recorded above, as it applies them.
        while let Ok(Some((e, _))) = self.topics.parameter_events.take() {
            if e.node.trim_start_matches('/') == "plant" {
                continue;
            }
            for p in &e.changed_parameters {
                let value = super::params::from_ros(&p.value.clone().into())
                    .map_or_else(|_| format!("{:?}", p.value), |v| v.to_string());
                sim.record_event(format!("parameter {}: {} = {value}", e.node, p.name));
            }
        }
        while let Ok(Some((m, _))) = self.topics.wind_speed.take() {
            let wind = Action::Input { input: "dfig.wind_m_s".into(), value: m.data };
            if !(m.data.is_finite() && (0.0..=40.0).contains(&m.data)) {
                self.log(LogLevel::Warn, &format!("/dfig/wind_speed {} ignored: expected 0..40 m/s", m.data));
            } else if let Err(e) = sim.apply(&wind) {
                self.log(LogLevel::Warn, &format!("/dfig/wind_speed {} ignored: {e}", m.data));
            } else {
                sim.record_event(format!("/dfig/wind_speed: {} m/s", m.data));
            }
        }
        while let Some(Ok(Some((m, _)))) = self.topics.irradiance.as_ref().map(|s| s.take()) {
            let irradiance = Action::Input { input: "pv.irradiance_w_m2".into(), value: m.data };
            match sim.apply(&irradiance) {
                Ok(()) => sim.record_event(format!("/pv/irradiance: {} W/m2", m.data)),
                Err(e) => self.log(LogLevel::Warn, &format!("/pv/irradiance {} ignored: {e}", m.data)),
            }
        }
        while let Ok(Some((id, req))) = self.set_breaker.receive_request() {
            let response = match sim.operate(&req.name, req.closed) {
                Ok(_) => {
                    let what =
                        format!("/plant/set_breaker: {} {}", req.name, if req.closed { "closed" } else { "opened" });
                    sim.record_event(what.clone());
                    self.log(LogLevel::Info, &what);
                    SetBreakerResponse { accepted: true, message: String::new() }
                }
                Err(e) => SetBreakerResponse { accepted: false, message: e.to_string() },
            };
            if let Err(e) = self.set_breaker.send_response(id, response) {
                self.log(LogLevel::Warn, &format!("/plant/set_breaker response: {e:?}"));
            }
        }
    }

    /// Step `sim` to its end (or until `stop`), with each loop's controller behind its link
    /// (`links` in the order of the plant's loops), publishing /clock and telemetry at the
    /// telemetry rate and the breakers on every change.
    pub fn run(
        &mut self,
        sim: &mut Simulation,
        links: &mut [&mut dyn ControlLink],
        pacing: Pacing,
        stop: &AtomicBool,
    ) -> Result<RunEnd, SimError> {
        let started = Instant::now();
        while !sim.done() {
            if stop.load(Ordering::Relaxed) {
                return Ok(RunEnd::Stopped(sim.time_s()));
            }
            if self.telemetry.due(sim) {
                // A bag that cannot be written (its disk full) ends the run: recording on into
                // nothing would lose the rest without a word.
                if self.bag.as_ref().and_then(|b| b.with(|b| b.failed())).unwrap_or(false) {
                    sim.record_event(format!("the bag could not be written: the run stopped at {:.6} s", sim.time_s()));
                    break;
                }
                self.poll_inputs(sim);
                self.emit(|t, sink| t.emit(sim, sink));
                if let Some(warning) = self.deadlines.look(links) {
                    self.log(LogLevel::Warn, &warning);
                    eprintln!("t2grid: warning: {warning}");
                }
            }
            if let (Pacing::WallClock { factor }, true) = (pacing, sim.at_control_sample()) {
                wait_until(started + Duration::from_secs_f64(sim.time_s() / factor), || {
                    links.iter_mut().for_each(|l| l.idle())
                });
            }
            sim.step(links)?;
        }
        self.emit(|t, sink| t.emit_state(sim, sink));
        Ok(RunEnd::Completed)
    }
}

impl TelemetrySink for PlantTopics {
    // Telemetry must not stop the plant: a full queue loses a sample, nothing more.
    fn clock(&mut self, m: &Clock) {
        let _ = self.clock.publish(*m);
    }
    fn grid_buses(&mut self, m: &BusVoltages) {
        let _ = self.grid_buses.publish(m.clone());
    }
    fn dfig_state(&mut self, m: &DfigState) {
        let _ = self.dfig_state.publish(m.clone());
    }
    fn pv_state(&mut self, m: &PvState) {
        if let Some(p) = &self.pv_state {
            let _ = p.publish(m.clone());
        }
    }
    fn battery_state(&mut self, m: &BatteryState) {
        if let Some(p) = &self.battery_state {
            let _ = p.publish(m.clone());
        }
    }
    fn breakers(&mut self, m: &BreakerState) {
        let _ = self.breakers.publish(m.clone());
    }
}

/// How far ahead of a deadline the plant stops sleeping and spins instead: a sleep on these
/// machines overshoots by up to about this much.
const SLEEP_MARGIN: Duration = Duration::from_micros(100);

/// Wait for `deadline`: take what has arrived (`idle`), sleep to within [`SLEEP_MARGIN`] of it
/// in one go, then spin until it passes.
/// - One sleep a control period, not a poll every 50 us, leaves the cores to the controller and
///   the DDS threads (a polling plant took 60 % of a core at 1 kHz). The loop delays do not
///   need the polling: each command is timed by RustDDS's reception stamp.
/// - The spin does not yield: on a busy machine a yield hands the core to a CPU-bound process
///   for its whole time slice, and the plant was late by a millisecond at the median.
fn wait_until(deadline: Instant, idle: impl FnOnce()) {
    idle();
    let left = deadline.saturating_duration_since(Instant::now());
    if left > SLEEP_MARGIN {
        std::thread::sleep(left - SLEEP_MARGIN);
    }
    while Instant::now() < deadline {
        std::hint::spin_loop();
    }
}

/// Watches a realtime loop's missed deadlines once a second of wall time and says, at most every
/// [`DeadlineWatch::EVERY`], when the last second missed more than the allowed share: the run is
/// then not the real-time loop it is meant to be (commands held, the loop delayed).
struct DeadlineWatch {
    max_share: f64,
    last: (u64, u64),
    next_look: Instant,
    quiet_until: Instant,
}

impl DeadlineWatch {
    const EVERY: Duration = Duration::from_secs(5);

    fn new(max_share: f64) -> Self {
        let now = Instant::now();
        Self { max_share, last: (0, 0), next_look: now + Duration::from_secs(1), quiet_until: now }
    }

    /// Over every loop's link.
    fn look(&mut self, links: &[&mut dyn ControlLink]) -> Option<String> {
        let now = Instant::now();
        if now < self.next_look {
            return None;
        }
        self.next_look = now + Duration::from_secs(1);
        let (missed, samples) =
            links.iter().filter_map(|l| l.deadlines()).reduce(|(m, s), (dm, ds)| (m + dm, s + ds))?;
        let (dm, ds) = (missed - self.last.0, samples - self.last.1);
        self.last = (missed, samples);
        let share = dm as f64 / ds.max(1) as f64;
        if ds == 0 || share <= self.max_share || now < self.quiet_until {
            return None;
        }
        self.quiet_until = now + Self::EVERY;
        Some(format!(
            "realtime: {dm} of the last second's {ds} control deadlines missed ({:.1} %, more than realtime.max_missed_share {:.1} %): the commands are held and the loop is late, so this run's metrics are not those of a real-time loop (a lower control rate, fewer busy programs, or lockstep)",
            100.0 * share,
            100.0 * self.max_share
        ))
    }
}
