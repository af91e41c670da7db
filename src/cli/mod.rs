//! Command definitions (clap) and dispatch. Each subcommand's flags are defined once, with their
//! docs, in its own module.

mod bag;
mod flc;
mod ros;
mod sim;

use clap::{Parser, Subcommand};

/// t2grid: a ROS 2 testbench for interval type-2 fuzzy control of DFIG wind turbines and
/// microgrids.
#[derive(Debug, Parser)]
#[command(name = "t2grid", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Evaluate, tabulate and plot fuzzy controllers from their parameter files.
    #[command(subcommand)]
    Flc(flc::FlcCommand),
    /// Run one scenario in process with one controller: trace CSV, metrics JSON.
    Sim(sim::SimArgs),
    /// Run one scenario with PI, type-1 and type-2: the thesis's comparison table and plots.
    Compare(sim::CompareArgs),
    /// Reproduce a chapter: every scenario x every controller, one report directory.
    Reproduce(sim::ReproduceArgs),
    /// Run a scenario with every node in this process, talking over ROS 2 (DDS) in lockstep.
    Run(ros::RunArgs),
    /// Run one node of a ROS 2 run (the others in other processes).
    #[command(subcommand)]
    Node(ros::NodeCommand),
    /// Read bags back: info, CSV export, recovery of a killed recording.
    #[command(subcommand)]
    Bag(bag::BagCommand),
}

/// Run the parsed command.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Flc(c) => flc::run(c),
        Command::Sim(a) => sim::run_sim(a),
        Command::Compare(a) => sim::run_compare(a),
        Command::Reproduce(a) => sim::run_reproduce(a),
        Command::Run(a) => ros::run_run(a),
        Command::Node(c) => ros::run_node(c),
        Command::Bag(c) => bag::run(c),
    }
}
