//! The in-process simulator: the plant, a controller and a scenario's events stepped together
//! without DDS (batch work, tests, tuning), or with the controller behind a [`ControlLink`].
//! A controller's command is applied `command_delay_periods` samples after it was computed, as
//! a sampled controller board does; with `hil.enabled` errors and commands pass through the
//! emulated 16-bit +-10 V analog link. [`Simulation`] gives the order of a step.

mod controller_thread;
pub mod feeder;
mod jobs;
mod sampling;
mod system;
mod trace;

pub use controller_thread::{with_controller_thread, ControllerThread, ThreadUsage};
pub use jobs::{Jobs, JobsError};
pub use system::{load_pv_module, AnalogChannel, Fallback, NodeSettings, PlantParams, SimConfig, System};
pub use trace::{RunEvent, Trace, TraceColumn, TraceRow};

use crate::control::{ControlError, Controller, Dq};
use crate::plant::switches::SwitchKind;
use crate::plant::{Plant, PlantError, PlantErrorKind};
use crate::scenario::{Action, Event, Scenario, Target};
use std::collections::VecDeque;
use thiserror::Error;

/// Why a run stopped.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SimError {
    /// The plant failed while running (diverged, singular network ...).
    #[error("plant")]
    Plant(#[from] PlantError),
    /// The plant could not be built from its parameters (bad input, before anything ran).
    #[error("building the plant")]
    Setup(#[source] PlantError),
    /// The link to the controller failed (timeout, transport).
    #[error("controller link at t = {time_s:.6} s: {message}")]
    Link {
        /// Simulation time [s].
        time_s: f64,
        /// What failed.
        message: String,
    },
    /// The scenario does not fit the system (an event names a breaker it does not have).
    #[error("scenario event at t = {time_s} s")]
    BadScenario {
        /// When the event is due [s].
        time_s: f64,
        /// What the plant said.
        source: PlantError,
    },
    /// The controller stopped answering and the fallback is `trip`: the run stopped.
    #[error("tripped at t = {time_s:.6} s: {reason}")]
    Tripped {
        /// Simulation time [s].
        time_s: f64,
        /// Why.
        reason: String,
    },
    /// The system's plant is not the kind this run needs (a controller run on a feeder alone).
    #[error("system `{system}` {message}")]
    WrongPlant {
        /// System name.
        system: String,
        /// What it lacks.
        message: String,
    },
    /// The run's trace would not fit in memory.
    #[error(
        "duration_s {duration_s}: the trace would hold {rows} rows ({gib:.1} GiB) at record_period_s {record_period_s} s, more than the {budget} GiB a run may keep; shorten the run or raise the system's record_period_s",
        gib = *rows as f64 * std::mem::size_of::<TraceRow>() as f64 / GIB,
        budget = TRACE_BUDGET_GIB
    )]
    TooLong {
        /// The scenario's duration [s].
        duration_s: f64,
        /// The trace's recording period [s].
        record_period_s: f64,
        /// Rows the trace would hold.
        rows: u64,
    },
    /// Shorter than one recording period: the trace would hold no row after the start.
    #[error("duration_s {duration_s} is shorter than the system's record_period_s {record_period_s} s; expected a run of at least one recorded period")]
    TooShort {
        /// The scenario's duration [s].
        duration_s: f64,
        /// The trace's recording period [s].
        record_period_s: f64,
    },
    /// The controller failed.
    #[error("controller at t = {time_s:.6} s")]
    Control {
        /// Simulation time [s].
        time_s: f64,
        /// The controller's error.
        source: ControlError,
    },
}

const GIB: f64 = (1u64 << 30) as f64;
/// The most memory a run's trace may take [GiB]: a run is refused before it starts rather than
/// aborted when its trace outgrows the machine.
pub const TRACE_BUDGET_GIB: f64 = 8.0;
/// Rows reserved for the trace before a run; it grows past them as the run goes.
const TRACE_RESERVE_ROWS: u64 = 1 << 20;

impl SimError {
    /// True when the run never started because its input was wrong (not a failure of a run).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Self::BadScenario { .. }
                | Self::WrongPlant { .. }
                | Self::Setup(_)
                | Self::TooLong { .. }
                | Self::TooShort { .. }
        )
    }
}

/// How the plant reaches its controller: called directly (in process) or over a transport
/// (ROS 2 lockstep, `crate::ros`). The same run gives the same trace through any link.
pub trait ControlLink {
    /// Before the first sample: the command that holds the plant's initial steady state (the
    /// controller presets its integrators to it: a bumpless start).
    fn initialize(&mut self, steady_command: Dq) -> Result<(), SimError>;
    /// Sample `seq` (1, 2, ...) taken at `t_s`: the errors in, the controller's command out.
    fn exchange(&mut self, seq: u64, t_s: f64, error: Dq, dt_s: f64) -> Result<Dq, SimError>;
    /// Sample `seq` out: `Some(command)` from a link that answers at once (by default through
    /// [`ControlLink::exchange`]), `None` from one that computes it concurrently
    /// ([`ControllerThread`]) and answers in [`ControlLink::receive`], which the simulation
    /// calls when the command is due: with a command delay of a period or more, the plant steps
    /// on meanwhile.
    fn send(&mut self, seq: u64, t_s: f64, error: Dq, dt_s: f64) -> Result<Option<Dq>, SimError> {
        self.exchange(seq, t_s, error, dt_s).map(Some)
    }
    /// The command of the last sample, when [`ControlLink::send`] returned `None`.
    fn receive(&mut self) -> Result<Dq, SimError> {
        Err(SimError::Link { time_s: f64::NAN, message: "receive without a sample in flight".into() })
    }
    /// Called while the plant waits for the wall clock (realtime runs): take what has arrived.
    fn idle(&mut self) {}
    /// Something the link did that belongs in the run's record (a fallback), once.
    fn take_event(&mut self) -> Option<String> {
        None
    }
    /// A link that paces a realtime loop: the control deadlines missed so far (the command of
    /// a sample had not arrived by the next sample) and the samples taken.
    fn deadlines(&self) -> Option<(u64, u64)> {
        None
    }
}

/// The in-process link: the controller called directly.
pub struct InProcess<'a>(pub &'a mut dyn Controller);

impl ControlLink for InProcess<'_> {
    fn initialize(&mut self, steady_command: Dq) -> Result<(), SimError> {
        self.0.initialize(steady_command);
        Ok(())
    }
    fn exchange(&mut self, _seq: u64, t_s: f64, error: Dq, dt_s: f64) -> Result<Dq, SimError> {
        self.0.step(error, dt_s).map_err(|source| SimError::Control { time_s: t_s, source })
    }
}

/// Where an in-process run's controller computes. Every placement gives the same trace, bit
/// for bit; they differ only in speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ControllerPlacement {
    /// Called by the plant's thread between steps.
    #[default]
    SameThread,
    /// On a thread of its own for every sample, concurrently with the plant's steps
    /// ([`ControllerThread`]), when the command applies a period or more after its sample
    /// (`command_delay_periods` >= 1, the default). Faster with a core to spare, far slower
    /// without one: for benchmarks and tests; runs use [`ControllerPlacement::Adaptive`].
    OwnThread,
    /// On its own thread while that measurably beats the plant's thread, on the plant's thread
    /// otherwise, decided as the run goes (src/sim/controller_thread.rs): never much slower
    /// than [`ControllerPlacement::SameThread`], whatever else the machine is doing.
    Adaptive,
}

impl ControllerPlacement {
    /// The placement for one of `concurrent_runs` runs going on at once in this process: the
    /// adaptive thread when the machine has a core beyond one per run, the plant's thread
    /// otherwise (a second thread per run would take a core another run of the job needs).
    pub fn for_run(concurrent_runs: usize) -> Self {
        match std::thread::available_parallelism() {
            Ok(n) if n.get() > concurrent_runs.max(1) => Self::Adaptive,
            _ => Self::SameThread,
        }
    }
}

/// Run `scenario` on `system` with `controller` in process, on this thread. `progress(t)` is
/// called every simulated 0.1 s.
pub fn run(
    system: &System,
    scenario: &Scenario,
    controller: &mut dyn Controller,
    progress: impl FnMut(f64),
) -> Result<Trace, SimError> {
    run_placed(system, scenario, controller, ControllerPlacement::SameThread, progress)
}

/// [`run`] with the controller where `placement` says.
pub fn run_placed(
    system: &System,
    scenario: &Scenario,
    controller: &mut dyn Controller,
    placement: ControllerPlacement,
    progress: impl FnMut(f64),
) -> Result<Trace, SimError> {
    match placement {
        ControllerPlacement::SameThread => run_with(system, scenario, &mut [&mut InProcess(controller)], progress),
        ControllerPlacement::OwnThread | ControllerPlacement::Adaptive => {
            let adaptive = placement == ControllerPlacement::Adaptive;
            with_controller_thread(controller, adaptive, |link| run_with(system, scenario, &mut [link], progress))
        }
    }
}

/// Run `scenario` on `system` with one controller per loop, in the order of the plant's loops
/// ([`Plant::loops`]), in process on this thread.
pub fn run_loops(
    system: &System,
    scenario: &Scenario,
    controllers: &mut [&mut dyn Controller],
    progress: impl FnMut(f64),
) -> Result<Trace, SimError> {
    let mut in_process: Vec<InProcess<'_>> = controllers.iter_mut().map(|c| InProcess(&mut **c)).collect();
    let mut links: Vec<&mut dyn ControlLink> = in_process.iter_mut().map(|l| l as &mut dyn ControlLink).collect();
    run_with(system, scenario, &mut links, progress)
}

/// Run `scenario` on `system` with each loop's controller behind its link (`links` in the order
/// of the plant's loops).
pub fn run_with(
    system: &System,
    scenario: &Scenario,
    links: &mut [&mut dyn ControlLink],
    mut progress: impl FnMut(f64),
) -> Result<Trace, SimError> {
    let mut sim = Simulation::new(system, scenario, links)?;
    let progress_every = (0.1 / system.config.step_s).round().max(1.0) as u64;
    while !sim.done() {
        if sim.step_index().is_multiple_of(progress_every) {
            progress(sim.time_s());
        }
        sim.step(links)?;
    }
    Ok(sim.into_trace())
}

/// Every breaker, fault and input a scenario's events name exists in the plant, and every input
/// value is in its range (before anything runs).
fn check_events(plant: &Plant, scenario: &Scenario) -> Result<(), SimError> {
    for e in &scenario.events {
        let bad = |kind| SimError::BadScenario { time_s: e.at_s, source: PlantError::new(kind) };
        match e.action.target() {
            Target::Switch { name, kind, .. } => {
                if plant.switch_kind(name) != Some(kind) {
                    let what = kind.word();
                    return Err(bad(PlantErrorKind::UnknownName { what, name: name.into() }));
                }
            }
            Target::Input { name, value } => {
                plant.check_input(name, value).map_err(|source| SimError::BadScenario { time_s: e.at_s, source })?;
            }
        }
    }
    Ok(())
}

/// The steps of a run and the rows of its trace; an error when the trace would outgrow
/// [`TRACE_BUDGET_GIB`].
fn trace_size(system: &System, scenario: &Scenario) -> Result<(u64, u64), SimError> {
    let cfg = system.config;
    let steps = (scenario.duration_s / cfg.step_s).round() as u64;
    let rows = steps / cfg.record_steps() as u64 + 1;
    if rows < 2 {
        return Err(SimError::TooShort { duration_s: scenario.duration_s, record_period_s: cfg.record_period_s });
    }
    if rows as f64 * std::mem::size_of::<TraceRow>() as f64 > TRACE_BUDGET_GIB * GIB {
        return Err(SimError::TooLong { duration_s: scenario.duration_s, record_period_s: cfg.record_period_s, rows });
    }
    Ok((steps, rows))
}

/// Check that `scenario` fits `system` (the breakers and faults its events name, the length of
/// its trace), without running it: what [`Simulation::new`] checks first.
pub fn check_scenario(system: &System, scenario: &Scenario) -> Result<(), SimError> {
    trace_size(system, scenario)?;
    check_events(&Plant::new(system.units()?, system.config.step_s).map_err(SimError::Setup)?, scenario)
}

/// A run in progress, one network step at a time, so that a caller (the ROS 2 plant node) can
/// interleave its own work - inputs from outside, telemetry, pacing - between steps. Each step:
/// 1. apply the scenario events due at this time;
/// 2. at a control sample, for every loop in turn: send the sample over the loop's link, queue
///    its command (received at once, or from a concurrent controller when it is due) and apply
///    the one due now;
/// 3. step the plant;
/// 4. record a trace row at the recording period.
pub struct Simulation {
    config: SimConfig,
    plant: Plant,
    events: Vec<Event>,
    next_event: usize,
    steps: u64,
    k: u64,
    /// When the controllers sample (src/sim/sampling.rs).
    sampling: sampling::Sampling,
    /// Steps per trace row, and the step's place in it: a counter, because the step's own
    /// arithmetic is cheaper than a division every step.
    record_steps: u64,
    step_in_row: u64,
    /// Samples taken (every loop samples at once).
    seq: u64,
    loops: Vec<LoopState>,
    trace: Trace,
}

/// One loop's commands between its controller and the plant.
struct LoopState {
    queue: VecDeque<Dq>,
    /// The last command received.
    command: Dq,
    /// A sample was sent whose command has not been received yet.
    in_flight: bool,
}

impl Simulation {
    /// The plant of `system` in its initial steady state, each loop's controller behind its link
    /// (in the order of [`Plant::loops`]) initialized for a bumpless start.
    pub fn new(system: &System, scenario: &Scenario, links: &mut [&mut dyn ControlLink]) -> Result<Self, SimError> {
        let cfg = system.config;
        let (steps, rows) = trace_size(system, scenario)?;
        let plant = Plant::new(system.units()?, cfg.step_s).map_err(SimError::Setup)?;
        check_events(&plant, scenario)?;
        if links.len() != plant.loops().len() {
            let names: Vec<&str> = plant.loops().iter().map(|l| l.spec.name).collect();
            let message = format!(
                "has {} control loop(s) ({}), and the run has {} controller(s)",
                names.len(),
                names.join(", "),
                links.len()
            );
            return Err(SimError::WrongPlant { system: system.name.clone(), message });
        }
        let mut loops = Vec::with_capacity(links.len());
        for (l, link) in links.iter_mut().enumerate() {
            let steady = plant.steady_command(l);
            link.initialize(steady)?;
            let queue = std::iter::repeat_n(steady, cfg.command_delay_periods).collect();
            loops.push(LoopState { queue, command: steady, in_flight: false });
        }
        let columns = trace_columns(&plant);
        Ok(Self {
            config: cfg,
            events: scenario.events.clone(),
            next_event: 0,
            steps,
            k: 0,
            sampling: sampling::Sampling::new(cfg.control_period_s, cfg.step_s).ok_or(SimError::WrongPlant {
                system: system.name.clone(),
                message: "has a control period that is neither whole plant steps nor whole nanoseconds".into(),
            })?,
            record_steps: cfg.record_steps() as u64,
            step_in_row: 0,
            seq: 0,
            loops,
            trace: Trace::new(columns, rows.min(TRACE_RESERVE_ROWS) as usize),
            plant,
        })
    }

    /// True when the scenario's duration has been simulated.
    pub fn done(&self) -> bool {
        self.k >= self.steps
    }

    /// Steps taken.
    pub fn step_index(&self) -> u64 {
        self.k
    }

    /// Simulation time [s].
    pub fn time_s(&self) -> f64 {
        self.plant.time_s()
    }

    /// The plant, for what reads it from outside (a feeder's bus voltages).
    pub fn plant_mut(&mut self) -> &mut Plant {
        &mut self.plant
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The stepping settings.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The last command received from loop `l`'s controller.
    pub fn last_command(&self, l: usize) -> Dq {
        self.loops[l].command
    }

    /// True when the next step takes a control sample.
    pub fn at_control_sample(&self) -> bool {
        self.sampling.samples(self.k) > 0
    }

    /// The trace so far.
    pub fn trace(&self) -> &Trace {
        &self.trace
    }

    /// The trace, ending the run.
    pub fn into_trace(self) -> Trace {
        self.trace
    }

    /// Record an event from outside the scenario (a breaker operated by hand ...).
    pub fn record_event(&mut self, what: String) {
        self.trace.events.push(RunEvent { t_s: self.time_s(), what });
    }

    /// Apply one action to the plant: the one way in for scenario events, `/plant/set_breaker`
    /// and the input topics and parameters.
    pub fn apply(&mut self, action: &Action) -> Result<(), PlantError> {
        match action.target() {
            Target::Switch { name, closed, kind } => self.plant.operate(name, closed, Some(kind)).map(drop),
            Target::Input { name, value } => self.plant.set_input(name, value),
        }
    }

    /// Operate a breaker or fault by name whichever it is (`/plant/set_breaker`: `closed` is
    /// applied for a fault); what it was.
    pub fn operate(&mut self, name: &str, closed: bool) -> Result<SwitchKind, PlantError> {
        let kind = self.plant.switch_kind(name).ok_or_else(|| {
            PlantError::new(PlantErrorKind::UnknownName { what: "breaker or fault", name: name.into() })
        })?;
        let action = match kind {
            SwitchKind::Fault => Action::Fault { fault: name.into(), on: closed },
            SwitchKind::Breaker => Action::Breaker { breaker: name.into(), closed },
        };
        self.apply(&action)?;
        Ok(kind)
    }

    /// Queue loop `l`'s command of the last sample (through the analog link, if any); record
    /// what the link has to say.
    fn accept(&mut self, l: usize, command: Dq, link: &mut dyn ControlLink, t_s: f64) {
        let hil = self.config.hil;
        let state = &mut self.loops[l];
        state.command = command;
        state.queue.push_back(match hil {
            Some(ch) => Dq { d: ch.pass(command.d), q: ch.pass(command.q) },
            None => command,
        });
        while let Some(what) = link.take_event() {
            self.trace.events.push(RunEvent { t_s, what });
        }
    }

    /// Receive loop `l`'s command of a sample in flight, if one is.
    fn collect(&mut self, l: usize, link: &mut dyn ControlLink, t_s: f64) -> Result<(), SimError> {
        if self.loops[l].in_flight {
            self.loops[l].in_flight = false;
            let command = crate::timed!(crate::profiling::Stage::Controller, link.receive())?;
            self.accept(l, command, link, t_s);
        }
        Ok(())
    }

    /// One network step, each loop's controller behind its link.
    pub fn step(&mut self, links: &mut [&mut dyn ControlLink]) -> Result<(), SimError> {
        let cfg = self.config;
        let dt = cfg.step_s;
        let t = self.k as f64 * dt;
        while self.next_event < self.events.len() && self.events[self.next_event].at_s <= t + 0.5 * dt {
            let action = self.events[self.next_event].action.clone();
            self.next_event += 1;
            self.apply(&action).map_err(|e| e.at(t))?;
            self.trace.events.push(RunEvent { t_s: t, what: format!("scenario: {action}") });
        }
        for _ in 0..self.sampling.samples(self.k) {
            self.seq += 1;
            let seq = self.seq;
            for (l, link) in links.iter_mut().enumerate() {
                let link = &mut **link;
                self.collect(l, link, t)?;
                let mut error = self.plant.errors(l);
                if let Some(ch) = cfg.hil {
                    error = Dq { d: ch.pass(error.d), q: ch.pass(error.q) };
                }
                let sent = crate::timed!(
                    crate::profiling::Stage::Controller,
                    link.send(seq, self.plant.time_s(), error, cfg.control_period_s)
                )?;
                match sent {
                    Some(command) => self.accept(l, command, link, t),
                    None => self.loops[l].in_flight = true,
                }
                if cfg.command_delay_periods == 0 {
                    self.collect(l, link, t)?;
                }
                if let Some(applied) = self.loops[l].queue.pop_front() {
                    self.plant.set_command(l, applied);
                }
            }
        }
        self.plant.step()?;
        // Rows at whole recording periods (t = 0.5 ms, 1 ms ...), where telemetry is sampled too.
        self.step_in_row += 1;
        if self.step_in_row == self.record_steps {
            self.step_in_row = 0;
            for (l, link) in links.iter_mut().enumerate() {
                self.collect(l, &mut **link, t)?;
            }
            let (plant, loops) = (&self.plant, &self.loops);
            self.trace.push_with(|row| {
                row.push(plant.time_s());
                plant.push_trace(row);
                for state in loops {
                    row.extend([state.command.d, state.command.q]);
                }
                let feeder = plant.feeder_measurements();
                row.extend(trace::feeder_values(feeder));
                let sites = feeder.map_or([f64::NAN; crate::plant::grid::MAX_SITES], |f| f.site_v_pu);
                row.extend(&sites[..plant.site_buses().len()]);
            });
        }
        self.sampling.advance(self.k);
        self.k += 1;
        Ok(())
    }
}

/// A run's trace columns: time, every unit's, every loop's last command, the feeder's. A plant
/// of one unit and one loop names them as the unit does; a plant of several prefixes each with
/// its unit's (`pv.`) or loop's (`pv/inverter.`) name.
fn trace_columns(plant: &Plant) -> Vec<TraceColumn> {
    let column = |name: String, flag| TraceColumn { name, flag };
    let several = plant.unit_count() > 1 || plant.loops().len() > 1;
    let mut columns = vec![column("t_s".into(), false)];
    for (unit, name, flag) in plant.trace_columns() {
        columns.push(column(if several { format!("{unit}.{name}") } else { name.into() }, flag));
    }
    for l in plant.loops() {
        for axis in ["d", "q"] {
            let name = format!("command_{axis}_pu");
            columns.push(column(if several { format!("{}.{name}", l.spec.name) } else { name }, false));
        }
    }
    columns.extend(trace::FEEDER_COLUMNS.iter().map(|n| column(n.to_string(), false)));
    columns.extend(plant.site_buses().iter().map(|bus| column(format!("bus_{bus}_v_pu"), false)));
    columns
}
