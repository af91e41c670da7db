//! `t2grid run` (every node of a run in one process, each its own DDS participant) and
//! `t2grid node` (one node, for runs spread over processes), talking over ROS 2. ROS_DOMAIN_ID
//! and ROS_AUTOMATIC_DISCOVERY_RANGE are honoured; Ctrl-C (or SIGTERM) ends a run cleanly with
//! what was simulated so far written out.

use super::sim::{load, report, ControllerChoice};
use anyhow::{anyhow, Context, Result};
use clap::{Args, Subcommand};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use t2grid::control::DqController;
use t2grid::params::{ParamFile, ParamValue};
use t2grid::ros::controller_node::ControllerNode;
use t2grid::ros::lockstep::LockstepLink;
use t2grid::ros::plant_node::{Pacing, PlantNode, RunEnd};
use t2grid::ros::topics::ControlLoop;
use t2grid::scenario::Scenario;
use t2grid::sim::{Simulation, System};

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scenario name (params/scenarios/NAME.yaml) or path.
    scenario: String,
    #[command(flatten)]
    choice: ControllerChoice,
    #[command(flatten)]
    plant: PlantFlags,
}

/// Flags of the plant's side of a run.
#[derive(Debug, Args)]
pub struct PlantFlags {
    /// Pace the run by the wall clock, FACTOR simulated seconds per second (default 1): the
    /// plant applies the newest command received (zero-order hold) and measures the loop delay.
    #[arg(long, value_name = "FACTOR", num_args = 0..=1, default_missing_value = "1.0")]
    realtime: Option<f64>,
    /// Set a `/plant` parameter for this run, as `--ros-args -p` does (repeatable), e.g.
    /// `-p lockstep.fallback:=zero -p telemetry_rate_hz:=500`.
    #[arg(short = 'p', long = "param", value_name = "NAME:=VALUE")]
    params: Vec<String>,
    /// Output directory (default out/SCENARIO-CONTROLLER-ros).
    #[arg(long)]
    out: Option<PathBuf>,
}

impl PlantFlags {
    /// `system` with the `-p` overrides applied (and validated).
    fn system(&self, system: System) -> Result<System> {
        if self.params.is_empty() {
            return Ok(system);
        }
        let mut map = system.params.clone();
        for p in &self.params {
            let (name, value) = p
                .split_once(":=")
                .ok_or_else(|| anyhow!("-p {p}: expected NAME:=VALUE, e.g. lockstep.fallback:=zero"))?;
            map.set(name.trim(), ParamValue::parse(value.trim()).map_err(|e| anyhow!("-p {p}: {e}"))?);
        }
        System::from_params(&map).context("a -p parameter of /plant")
    }
}

#[derive(Debug, Subcommand)]
pub enum NodeCommand {
    /// The controller node `/dfig_rsc_controller`: answers the plant's samples until stopped.
    Controller(ControllerNodeArgs),
    /// The plant node `/plant`: runs a scenario with a controller node on the domain.
    Plant(PlantNodeArgs),
}

#[derive(Debug, Args)]
pub struct ControllerNodeArgs {
    /// Scenario whose controller files and control period to use.
    scenario: String,
    #[command(flatten)]
    choice: ControllerChoice,
}

#[derive(Debug, Args)]
pub struct PlantNodeArgs {
    /// Scenario name or path.
    scenario: String,
    #[command(flatten)]
    plant: PlantFlags,
}

fn load_controller(scenario: &Scenario, choice: &ControllerChoice) -> Result<(DqController, PathBuf)> {
    let file = choice.file(scenario);
    let (_, map) = ParamFile::load(&file)?.only_node()?;
    Ok((DqController::from_params(map)?, file))
}

fn context() -> Result<ros2_client::dds::Context> {
    let (domain, local) = (t2grid::ros::domain_id_from_env(), t2grid::ros::localhost_only());
    Ok(t2grid::ros::context(domain, local)?)
}

/// A flag set by Ctrl-C / SIGTERM.
fn stop_on_signal() -> Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    ctrlc::set_handler(move || s.store(true, Ordering::Relaxed)).context("installing the Ctrl-C handler")?;
    Ok(stop)
}

/// Serve `controller` as `/dfig_rsc_controller` until `stop`.
fn controller_node(controller: DqController, control_period_s: f64, stop: &AtomicBool) -> Result<()> {
    let node = ControllerNode::new(&context()?, "dfig_rsc_controller", &ControlLoop::dfig_rsc(), controller)?;
    node.serve(control_period_s, stop).map_err(|e| anyhow!("/dfig_rsc_controller: {e}"))
}

/// Run the plant as `/plant` against whichever controller node answers on the domain; write the
/// trace, events and metrics (also when the run failed or was stopped) and print the summary.
fn plant_node(system: System, scenario: &Scenario, flags: &PlantFlags, label: &str, out: PathBuf) -> Result<()> {
    let system = &flags.system(system)?;
    let ctx = context()?;
    let mut node = PlantNode::new(&ctx, system)?;
    let control_loop = ControlLoop::dfig_rsc();
    let (errors, commands) = control_loop.plant_end(node.node_mut()).map_err(|e| anyhow!(e))?;
    let mut link = LockstepLink::new(errors, commands)
        .with_fallback(Duration::from_secs_f64(system.node.timeout_s), system.node.fallback);
    let pacing = match flags.realtime {
        Some(factor) if !(factor.is_finite() && factor > 0.0) => {
            anyhow::bail!("--realtime {factor}: expected a positive factor (1 = real time)")
        }
        Some(factor) => {
            link = link.realtime(control_loop.loop_delay_publisher(node.node_mut()).map_err(|e| anyhow!(e))?);
            Pacing::WallClock { factor }
        }
        None => Pacing::Free,
    };
    let stop = stop_on_signal()?;
    let started = std::time::Instant::now();
    let mut sim = Simulation::new(system, scenario, &mut link)
        .with_context(|| format!("starting {} over ROS 2 (is a controller node running?)", scenario.name))?;
    let end = node.run(&mut sim, &mut link, pacing, &stop);
    let wall = started.elapsed().as_secs_f64();
    let mode = match pacing {
        Pacing::Free => "lockstep".to_string(),
        Pacing::WallClock { factor } => format!("realtime x{factor}"),
    };
    match &end {
        Ok(RunEnd::Stopped(t)) => sim.record_event(format!("run stopped by a signal at {t:.6} s")),
        Err(e) => sim.record_event(format!("run ended: {e}")),
        Ok(RunEnd::Completed) => {}
    }
    let trace = sim.into_trace();
    report(scenario, &format!("{label} over ROS 2 {mode}"), &trace, wall, &out)?;
    if let Pacing::WallClock { .. } = pacing {
        let s = link.stats();
        println!(
            "  loop delay p50 {:.1} us, p99 {:.1} us over {} samples; {} missed deadlines (command held)",
            s.quantile_s(0.5) * 1e6,
            s.quantile_s(0.99) * 1e6,
            s.samples,
            s.missed
        );
    }
    end.map(|_| ()).with_context(|| format!("running {} over ROS 2", scenario.name))
}

fn out_dir(flags: &PlantFlags, scenario: &Scenario, label: &str) -> PathBuf {
    flags.out.clone().unwrap_or_else(|| PathBuf::from(format!("out/{}-{label}-ros", scenario.name)))
}

pub fn run_run(a: RunArgs) -> Result<()> {
    let (scenario, system) = load(&a.scenario)?;
    let (controller, file) = load_controller(&scenario, &a.choice)?;
    let stop = Arc::new(AtomicBool::new(false));
    let stop_c = stop.clone();
    let dt = system.config.control_period_s;
    let node = std::thread::spawn(move || controller_node(controller, dt, &stop_c));
    let out = out_dir(&a.plant, &scenario, a.choice.controller.name());
    let result = plant_node(system, &scenario, &a.plant, &file.display().to_string(), out);
    stop.store(true, Ordering::Relaxed);
    node.join().map_err(|_| anyhow!("the controller node panicked"))??;
    result
}

pub fn run_node(c: NodeCommand) -> Result<()> {
    match c {
        NodeCommand::Controller(a) => {
            let (scenario, system) = load(&a.scenario)?;
            let (controller, file) = load_controller(&scenario, &a.choice)?;
            eprintln!(
                "/dfig_rsc_controller serving {} on domain {}",
                file.display(),
                t2grid::ros::domain_id_from_env()
            );
            let stop = stop_on_signal()?;
            controller_node(controller, system.config.control_period_s, &stop)
        }
        NodeCommand::Plant(a) => {
            let (scenario, system) = load(&a.scenario)?;
            let out = out_dir(&a.plant, &scenario, "node");
            plant_node(system, &scenario, &a.plant, "a controller node", out)
        }
    }
}
