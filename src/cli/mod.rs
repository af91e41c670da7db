//! Command definitions (clap) and dispatch. Each subcommand's flags are defined once, with their
//! docs, in its own module.

mod bag;
mod controllers;
mod flc;
mod microgrid;
mod pv;
mod ros;
mod sim;
mod sweep;
mod tune;

use anyhow::{Context as _, Result};
use clap::{Parser, Subcommand};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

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
    /// Run one scenario with PI, type-1 and type-2 (those it has files of): the thesis's
    /// comparison table and plots.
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
    /// Tune a controller's parameters with the genetic algorithm of THESIS.md §3.6.
    Tune(tune::TuneArgs),
    /// Run a scenario over perturbed plants and FOU widths for PI, type-1 and type-2.
    Sweep(sweep::SweepArgs),
    /// Join the CSVs of a sharded sweep and plot them.
    SweepMerge(sweep::MergeArgs),
    /// PV modules and arrays: I-V and P-V curves.
    #[command(subcommand)]
    Pv(pv::PvCommand),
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
        Command::Tune(a) => tune::run_tune(a),
        Command::Sweep(a) => sweep::run_sweep(a),
        Command::SweepMerge(a) => sweep::run_merge(a),
        Command::Pv(c) => pv::run(c),
    }
}

/// How many runs go at once.
#[derive(Debug, clap::Args)]
pub struct JobsArg {
    /// Runs at once (default: one per core). The output is the same for any number.
    #[arg(long, short = 'j', value_name = "N")]
    jobs: Option<usize>,
}

impl JobsArg {
    /// The pool of worker threads.
    pub(crate) fn pool(&self) -> Result<t2grid::sim::Jobs> {
        Ok(t2grid::sim::Jobs::new(self.jobs)?)
    }
}

/// Take the standard ROS 2 arguments out of `args` (everything from `--ros-args` to `--` or the
/// end, as rcl reads them): `-r`/`--remap` rules set the process's names
/// (`t2grid::ros::naming`: `__ns:=/turbine1`, `__node:=NAME`, `FROM:=TO`), `-p`/`--param
/// NAME:=VALUE` joins t2grid's own `-p` (the plant's parameters). The rest is returned for clap.
pub fn ros_args(args: Vec<String>) -> Result<Vec<String>> {
    let Some(start) = args.iter().position(|a| a == "--ros-args") else { return Ok(args) };
    let end = args[start..].iter().position(|a| a == "--").map_or(args.len(), |i| start + i);
    let (mut rest, ros): (Vec<String>, Vec<String>) = (
        args[..start].iter().chain(args.get(end + 1..).unwrap_or_default()).cloned().collect(),
        args[start + 1..end].to_vec(),
    );
    let mut remaps = Vec::new();
    let mut it = ros.iter();
    while let Some(flag) = it.next() {
        let mut value =
            |what: &str| it.next().cloned().with_context(|| format!("--ros-args {flag}: expected {what} after it"));
        match flag.as_str() {
            "-r" | "--remap" => {
                let rule = value("a rule FROM:=TO")?;
                let (from, to) =
                    rule.split_once(":=").with_context(|| format!("--ros-args -r {rule}: expected FROM:=TO"))?;
                remaps.push((from.to_string(), to.to_string()));
            }
            "-p" | "--param" => {
                let p = value("NAME:=VALUE")?;
                rest.extend(["-p".to_string(), p]);
            }
            other => anyhow::bail!(
                "--ros-args {other}: not supported; t2grid takes -r/--remap FROM:=TO (with __ns:= and __node:=) and -p/--param NAME:=VALUE"
            ),
        }
    }
    let naming = t2grid::ros::naming::Naming::from_remaps(remaps.iter().map(|(a, b)| (a.as_str(), b.as_str())))
        .context("--ros-args")?;
    if naming.renames_node() && rest.get(1).is_some_and(|c| c == "run") {
        anyhow::bail!(
            "--ros-args -r __node:=...: `t2grid run` starts several nodes; rename one with `t2grid node ...`"
        );
    }
    t2grid::ros::naming::set(naming).context("--ros-args")?;
    Ok(rest)
}

/// A command stopped by Ctrl-C or SIGTERM, after writing what it had: exit status 130, as a
/// shell reports a process its SIGINT ended, so that a script can tell it from a finished run.
#[derive(Debug, thiserror::Error)]
#[error("stopped by a signal; {0}")]
pub struct Interrupted(pub &'static str);

/// A node whose run started and then ended without finishing (its plant fell silent): exit
/// status 1, as a run that failed.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct RunFailed(pub String);

/// `Err(Interrupted)` when a signal has stopped this process's work.
fn interrupted(what_was_kept: &'static str) -> Result<()> {
    if stop_flag()?.load(Ordering::Relaxed) {
        return Err(Interrupted(what_was_kept).into());
    }
    Ok(())
}

/// Make output directory `dir` before any work is done, so that a run never ends by finding it
/// cannot write its results: a file of that name, or a directory that cannot be made, is an
/// error now.
fn make_out_dir(dir: &std::path::Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        anyhow::bail!("--out {}: is a file; expected a directory (made if missing)", dir.display());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("--out {}: cannot make the directory", dir.display()))
}

/// Write `path` whole or not at all: into `NAME.partial` beside it, renamed over `path` once
/// written and flushed, so that a full disk never leaves a file that looks complete (the partial
/// file is removed).
fn write_whole(
    path: &std::path::Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<()> {
    use std::io::Write as _;
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    let partial = path.with_file_name(name);
    let written = std::fs::File::create(&partial).and_then(|f| {
        let mut w = std::io::BufWriter::new(f);
        write(&mut w)?;
        w.flush()?;
        w.get_ref().sync_data()
    });
    match written.and_then(|()| std::fs::rename(&partial, path)) {
        Ok(()) => Ok(()),
        Err(e) => {
            let _ = std::fs::remove_file(&partial);
            Err(anyhow::Error::new(e).context(format!("writing {}", path.display())))
        }
    }
}

/// [`write_whole`] of bytes.
fn write_bytes(path: &std::path::Path, bytes: impl AsRef<[u8]>) -> Result<()> {
    write_whole(path, |w| std::io::Write::write_all(w, bytes.as_ref()))
}

/// The ROS 2 context of this process: `ROS_DOMAIN_ID`, and loopback only with
/// `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`.
fn ros_context() -> Result<ros2_client::dds::Context> {
    let (domain, local) = (t2grid::ros::domain_id_from_env(), t2grid::ros::localhost_only());
    Ok(t2grid::ros::context(domain, local)?)
}

/// The flag Ctrl-C / SIGTERM sets: one handler for the whole process, whichever command asks
/// first; runs watch it to stop cleanly with their record written.
fn stop_flag() -> Result<&'static AtomicBool> {
    static FLAG: AtomicBool = AtomicBool::new(false);
    static HANDLER: OnceLock<Result<(), String>> = OnceLock::new();
    HANDLER
        .get_or_init(|| ctrlc::set_handler(|| FLAG.store(true, Ordering::Relaxed)).map_err(|e| e.to_string()))
        .clone()
        .map_err(anyhow::Error::msg)
        .context("installing the Ctrl-C handler")?;
    Ok(&FLAG)
}

#[cfg(test)]
mod write_tests {
    use super::*;

    /// A write that fails half-way (a full disk) leaves neither the file nor its partial copy,
    /// and an earlier whole file of that name stays as it was.
    #[test]
    fn a_failed_write_leaves_no_file_that_looks_complete() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("trace.csv");
        write_bytes(&path, "t_s\n0\n").unwrap();
        let full = write_whole(&path, |w| {
            std::io::Write::write_all(w, &[b'1'; 100_000])?;
            Err(std::io::Error::new(std::io::ErrorKind::StorageFull, "No space left on device"))
        });
        let e = format!("{:#}", full.unwrap_err());
        assert!(e.contains("writing") && e.contains("trace.csv") && e.contains("No space left"), "{e}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "t_s\n0\n");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, ["trace.csv"]);
    }
}
