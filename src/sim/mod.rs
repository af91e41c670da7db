//! The in-process simulator: the plant, a controller and a scenario's events stepped together
//! without DDS (batch work, tests, tuning). Each network step, in order:
//! 1. apply the scenario events due at this time;
//! 2. at a control sample: read the control errors, step the controller, queue its command
//!    (applied `command_delay_periods` samples later, as a sampled controller board does); with
//!    `hil.enabled` both pass through the emulated 16-bit +-10 V analog link;
//! 3. step the plant;
//! 4. record a trace row at the recording period.

mod system;
mod trace;

pub use system::{AnalogChannel, SimConfig, System};
pub use trace::{Trace, TraceRow};

use crate::control::{ControlError, Controller, Dq};
use crate::plant::dfig_plant::DfigPlant;
use crate::plant::PlantError;
use crate::scenario::{Action, Scenario};
use std::collections::VecDeque;
use thiserror::Error;

/// Why a run stopped.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SimError {
    /// The plant failed (diverged, singular network ...).
    #[error("plant: {0}")]
    Plant(#[from] PlantError),
    /// The link to the controller failed (timeout, transport).
    #[error("controller link at t = {time_s} s: {message}")]
    Link {
        /// Simulation time [s].
        time_s: f64,
        /// What failed.
        message: String,
    },
    /// The controller failed.
    #[error("controller at t = {time_s} s: {source}")]
    Control {
        /// Simulation time [s].
        time_s: f64,
        /// The controller's error.
        source: ControlError,
    },
}

/// How the plant reaches its controller: called directly (in process) or over a transport
/// (ROS 2 lockstep, `crate::ros`). The same run gives the same trace through any link.
pub trait ControlLink {
    /// Before the first sample: the command that holds the plant's initial steady state (the
    /// controller presets its integrators to it: a bumpless start).
    fn initialize(&mut self, steady_command: Dq) -> Result<(), SimError>;
    /// Sample `seq` (1, 2, ...) taken at `t_s`: the errors in, the controller's command out.
    fn exchange(&mut self, seq: u64, t_s: f64, error: Dq, dt_s: f64) -> Result<Dq, SimError>;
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

/// Run `scenario` on `system` with `controller` in process. `progress(t)` is called every
/// simulated 0.1 s.
pub fn run(
    system: &System,
    scenario: &Scenario,
    controller: &mut dyn Controller,
    progress: impl FnMut(f64),
) -> Result<Trace, SimError> {
    run_with(system, scenario, &mut InProcess(controller), progress)
}

/// Run `scenario` on `system` with the controller behind `link`.
pub fn run_with(
    system: &System,
    scenario: &Scenario,
    link: &mut dyn ControlLink,
    mut progress: impl FnMut(f64),
) -> Result<Trace, SimError> {
    let cfg = &system.config;
    let dt = cfg.step_s;
    let mut plant = DfigPlant::new(system.plant.clone(), dt)?;
    link.initialize(plant.steady_rotor_command())?;
    let steps = (scenario.duration_s / dt).round() as usize;
    let control_every = cfg.control_steps();
    let record_every = cfg.record_steps();
    let progress_every = (0.1 / dt).round().max(1.0) as usize;
    let mut queue: VecDeque<Dq> =
        std::iter::repeat_n(plant.steady_rotor_command(), cfg.command_delay_periods).collect();
    let mut events = scenario.events.iter().peekable();
    let mut trace = Trace::with_capacity(steps / record_every + 1);
    let mut command = plant.steady_rotor_command();
    for k in 0..steps {
        let t = k as f64 * dt;
        while let Some(e) = events.next_if(|e| e.at_s <= t + 0.5 * dt) {
            match &e.action {
                Action::Fault { fault, on } => plant.set_fault(fault, *on).map_err(|e| e.at(t))?,
                Action::Breaker { breaker, closed } => plant.set_breaker(breaker, *closed).map_err(|e| e.at(t))?,
                Action::Wind { wind_m_s } => plant.wind_m_s = *wind_m_s,
                Action::GridVoltage { grid_voltage_pu } => plant.set_grid_voltage_scale(*grid_voltage_pu),
                Action::ReactivePower { q_ref_pu } => plant.q_ref_pu = *q_ref_pu,
            }
        }
        if k % control_every == 0 {
            let mut error = plant.rotor_current_errors();
            if let Some(ch) = cfg.hil {
                error = Dq { d: ch.pass(error.d), q: ch.pass(error.q) };
            }
            let seq = (k / control_every) as u64 + 1;
            command = crate::timed!(
                crate::profiling::Stage::Controller,
                link.exchange(seq, plant.time_s(), error, cfg.control_period_s)
            )?;
            queue.push_back(match cfg.hil {
                Some(ch) => Dq { d: ch.pass(command.d), q: ch.pass(command.q) },
                None => command,
            });
            if let Some(applied) = queue.pop_front() {
                plant.set_rotor_command(applied);
            }
        }
        plant.step()?;
        if k % record_every == 0 {
            trace.push(TraceRow::new(plant.time_s(), &plant.measurements(), plant.wind_m_s, command));
        }
        if k % progress_every == 0 {
            progress(t);
        }
    }
    Ok(trace)
}
