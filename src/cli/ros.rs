//! `t2grid run` (every node of a run in one process, each its own DDS participant) and
//! `t2grid node` (one node, for runs spread over processes), talking over ROS 2 in lockstep.
//! ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE are honoured.

use super::sim::{load, report, ControllerChoice};
use anyhow::{anyhow, Context, Result};
use clap::{Args, Subcommand};
use ros2_client::{NodeName, NodeOptions};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use t2grid::control::DqController;
use t2grid::params::ParamFile;
use t2grid::ros::lockstep::{serve, LockstepLink};
use t2grid::ros::topics::ControlLoop;
use t2grid::scenario::Scenario;
use t2grid::sim::{self, System};

/// `t2grid run` takes the flags of `t2grid sim`.
pub type RunArgs = super::sim::SimArgs;

#[derive(Debug, Subcommand)]
pub enum NodeCommand {
    /// The controller node `/dfig_rsc_controller`: answers the plant's samples until stopped.
    Controller(ControllerNodeArgs),
    /// The plant node `/plant`: runs a scenario in lockstep with a controller node on the domain.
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
    /// Output directory (default out/SCENARIO-ros).
    #[arg(long)]
    out: Option<PathBuf>,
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

/// Serve `controller` as `/dfig_rsc_controller` until `stop`.
fn controller_node(mut controller: DqController, control_period_s: f64, stop: &AtomicBool) -> Result<()> {
    let ctx = context()?;
    let name = NodeName::new("/", "dfig_rsc_controller").map_err(|e| anyhow!("{e:?}"))?;
    let mut node =
        ctx.new_node(name, NodeOptions::new()).map_err(|e| anyhow!("creating the controller node: {e:?}"))?;
    let (errors, commands) = ControlLoop::dfig_rsc().controller_end(&mut node).map_err(|e| anyhow!(e))?;
    serve(&mut controller, &errors, &commands, control_period_s, stop).map_err(|e| anyhow!("controller node: {e}"))
}

/// Run the plant as `/plant` against whichever controller node answers on the domain.
fn plant_node(system: &System, scenario: &Scenario) -> Result<sim::Trace> {
    let ctx = context()?;
    let name = NodeName::new("/", "plant").map_err(|e| anyhow!("{e:?}"))?;
    let mut node = ctx.new_node(name, NodeOptions::new()).map_err(|e| anyhow!("creating the plant node: {e:?}"))?;
    let (errors, commands) = ControlLoop::dfig_rsc().plant_end(&mut node).map_err(|e| anyhow!(e))?;
    let mut link = LockstepLink::new(errors, commands);
    sim::run_with(system, scenario, &mut link, |_| {}).with_context(|| format!("running {} over ROS 2", scenario.name))
}

pub fn run_run(a: RunArgs) -> Result<()> {
    let (scenario, system) = load(&a.scenario)?;
    let (controller, file) = load_controller(&scenario, &a.choice)?;
    let stop = Arc::new(AtomicBool::new(false));
    let stop_c = stop.clone();
    let dt = system.config.control_period_s;
    let node = std::thread::spawn(move || controller_node(controller, dt, &stop_c));
    let started = std::time::Instant::now();
    let trace = plant_node(&system, &scenario);
    let wall = started.elapsed().as_secs_f64();
    stop.store(true, Ordering::Relaxed);
    node.join().map_err(|_| anyhow!("the controller node panicked"))??;
    let trace = trace?;
    let out =
        a.out.unwrap_or_else(|| PathBuf::from(format!("out/{}-{}-ros", scenario.name, a.choice.controller.name())));
    report(&scenario, &format!("{} over ROS 2 lockstep", file.display()), &trace, wall, &out)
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
            controller_node(controller, system.config.control_period_s, &AtomicBool::new(false))
        }
        NodeCommand::Plant(a) => {
            let (scenario, system) = load(&a.scenario)?;
            let started = std::time::Instant::now();
            let trace = plant_node(&system, &scenario)?;
            let out = a.out.unwrap_or_else(|| PathBuf::from(format!("out/{}-ros", scenario.name)));
            report(&scenario, "a controller node over ROS 2 lockstep", &trace, started.elapsed().as_secs_f64(), &out)
        }
    }
}
