//! `t2grid run` (every node of a run in one process, each its own DDS participant) and
//! `t2grid node` (one node, for runs spread over processes), talking over ROS 2. ROS_DOMAIN_ID
//! and ROS_AUTOMATIC_DISCOVERY_RANGE are honoured; Ctrl-C (or SIGTERM) ends a run cleanly with
//! what was simulated so far written out.

use super::sim::{default_bag_dir, load, report, BagFlags, ControllerChoice};
use anyhow::{anyhow, Context, Result};
use clap::{Args, Subcommand};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use t2grid::control::DqController;
use t2grid::params::ParamValue;
use t2grid::plant::unit::LoopSpec;
use t2grid::ros::controller_node::ControllerNode;
use t2grid::ros::lockstep::LockstepLink;
use t2grid::ros::plant_node::{Pacing, PlantNode, RunEnd};
use t2grid::ros::record::{RunBag, SharedBag};
use t2grid::ros::recorder_node::{wait_for_recorder, RecorderNode};
use t2grid::ros::scenario_node::{receive_timeline, ScenarioNode};
use t2grid::ros::topics::ControlLoop;
use t2grid::scenario::Scenario;
use t2grid::sim::{ControlLink, Simulation, System};

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scenario name (params/scenarios/NAME.yaml) or path.
    scenario: String,
    #[command(flatten)]
    choice: ControllerChoice,
    #[command(flatten)]
    plant: PlantFlags,
    #[command(flatten)]
    bag: BagFlags,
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
    /// Hold the first sample until a `/recorder` announces itself (so its bag holds the whole
    /// run); `t2grid run` sets it when it records.
    #[arg(long)]
    wait_for_recorder: bool,
    #[command(flatten)]
    strict: super::sim::StrictFlag,
}

impl PlantFlags {
    /// The flags' own values, checked before any node joins the domain.
    fn check(&self) -> Result<()> {
        if let Some(factor) = self.realtime.filter(|f| !(f.is_finite() && *f > 0.0)) {
            anyhow::bail!("--realtime {}: expected a positive factor (1 = real time)", t2grid::params::short(factor));
        }
        Ok(())
    }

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
    /// A controller node (`/dfig_rsc_controller`, `/pv_controller`): answers its loop's samples
    /// until stopped.
    Controller(ControllerNodeArgs),
    /// The plant node `/plant`: runs the scenario of a `/scenario` node (or the one named here)
    /// with a controller node on the domain.
    Plant(PlantNodeArgs),
    /// The scenario node `/scenario`: publishes a scenario to the plant and follows the run.
    Scenario(ScenarioNodeArgs),
    /// The recorder node `/recorder`: every run topic into a bag, until the run ends or Ctrl-C.
    Record(RecordNodeArgs),
}

#[derive(Debug, Args)]
pub struct RecordNodeArgs {
    /// Bag directory (default bags/run-ros-TIME); an existing one is refused.
    #[arg(long)]
    bag: Option<PathBuf>,
    /// The run's scenario, for its plant's topics (default: a DFIG run's).
    #[arg(long)]
    scenario: Option<String>,
}

#[derive(Debug, Args)]
pub struct ScenarioNodeArgs {
    /// Scenario name (params/scenarios/NAME.yaml) or path.
    scenario: String,
}

#[derive(Debug, Args)]
pub struct ControllerNodeArgs {
    /// Scenario whose controller files and control period to use.
    scenario: String,
    #[command(flatten)]
    choice: ControllerChoice,
    /// The sample time the controller integrates with [s], when the plant runs with another
    /// `control_period_s` than its system file's.
    #[arg(long)]
    control_period_s: Option<f64>,
    /// The loop to serve (`dfig/rsc`, `pv/inverter`; default: the system's one loop).
    #[arg(long = "loop", value_name = "LOOP")]
    control_loop: Option<String>,
}

#[derive(Debug, Args)]
pub struct PlantNodeArgs {
    /// Scenario name or path; without it the plant waits for a `/scenario` node's timeline.
    scenario: Option<String>,
    #[command(flatten)]
    plant: PlantFlags,
}

/// Serve `controller` on loop `spec` as its node (`/dfig_rsc_controller`, `/pv_controller`)
/// until `stop`.
fn controller_node(spec: LoopSpec, controller: DqController, control_period_s: f64, stop: &AtomicBool) -> Result<()> {
    let mut node = ControllerNode::new(&super::ros_context()?, spec.node, &ControlLoop::new(spec.name), controller)?;
    node.serve(control_period_s, stop).map_err(|e| anyhow!("/{}: {e}", spec.node))
}

/// The names of a system's loops.
fn loop_names(system: &System) -> Vec<&'static str> {
    system.loops().iter().map(|l| l.name).collect()
}

/// A realtime run's loop delays and missed deadlines, over every loop and per loop: what its
/// metrics.json records.
fn realtime_record(specs: &[LoopSpec], links: &[LockstepLink], max_share: f64) -> serde_json::Value {
    let (missed, samples) = links.iter().fold((0, 0), |(m, n), l| (m + l.stats().missed, n + l.stats().samples));
    let worst = |q: f64| links.iter().map(|l| l.stats().quantile_s(q)).fold(f64::NAN, f64::max);
    let share = missed as f64 / samples.max(1) as f64;
    let per_loop: serde_json::Map<String, serde_json::Value> = specs
        .iter()
        .zip(links)
        .map(|(spec, l)| {
            let s = l.stats();
            let v = serde_json::json!({
                "loop_delay_p50_s": s.quantile_s(0.5),
                "loop_delay_p99_s": s.quantile_s(0.99),
                "samples": s.samples,
                "missed_deadlines": s.missed,
            });
            (spec.name.to_string(), v)
        })
        .collect();
    serde_json::json!({
        "loop_delay_p50_s": worst(0.5),
        "loop_delay_p99_s": worst(0.99),
        "samples": samples,
        "missed_deadlines": missed,
        "missed_share": share,
        "max_missed_share": max_share,
        "reliable": share <= max_share,
        "loops": per_loop,
    })
}

/// Run the plant as `/plant` against whichever controller nodes answer its loops on the domain;
/// write the trace, events and metrics (also when the run failed or was stopped) and print the
/// summary. `bag`: the run's bag when the recorder is in this process (the plant writes its
/// messages into it directly).
fn plant_node(
    scenario: Option<&str>,
    flags: &PlantFlags,
    label: &str,
    out: impl Fn(&Scenario) -> PathBuf,
    bag: Option<SharedBag>,
) -> Result<()> {
    flags.check()?;
    let ctx = super::ros_context()?;
    let (scenario, system) = match scenario {
        Some(s) => load(s)?,
        None => {
            // A plain node to receive the timeline on; /plant itself needs the system first.
            let mut listener = ctx
                .new_node(
                    t2grid::ros::naming::node_name("plant_waiting_for_scenario").map_err(|e| anyhow!(e))?,
                    Default::default(),
                )
                .map_err(|e| anyhow!("{e:?}"))?;
            eprintln!("/plant waiting for /scenario/timeline on domain {}", t2grid::ros::domain_id_from_env());
            let s = receive_timeline(&mut listener, Duration::from_secs(60)).map_err(|e| anyhow!(e))?;
            let system = System::of_scenario(&s, t2grid::share::root()?)
                .with_context(|| format!("system `{}` of scenario {} (from /scenario)", s.system, s.name))?;
            (s, system)
        }
    };
    let (scenario, out) = (&scenario, out(&scenario));
    super::make_out_dir(&out)?;
    let system = &flags.system(system)?;
    system.units()?;
    let mut node = PlantNode::new(&ctx, system)?;
    let specs = system.loops();
    let mut links = Vec::with_capacity(specs.len());
    for (ix, spec) in specs.iter().enumerate() {
        let control_loop = ControlLoop::new(spec.name);
        let (errors, commands) = control_loop.plant_end(node.node_mut()).map_err(|e| anyhow!(e))?;
        let mut link = LockstepLink::new(errors, commands)
            .named(control_loop.namespace())
            .with_fallback(Duration::from_secs_f64(system.node.timeout_s), system.node.fallback);
        if let Some(bag) = &bag {
            link = link.recording(bag.clone(), ix);
        }
        if flags.realtime.is_some() {
            link = link.realtime(control_loop.loop_delay_publisher(node.node_mut()).map_err(|e| anyhow!(e))?);
        }
        links.push(link);
    }
    if let Some(bag) = bag {
        node = node.recording(bag);
    }
    let pacing = match flags.realtime {
        Some(factor) => Pacing::WallClock { factor },
        None => Pacing::Free,
    };
    if flags.wait_for_recorder {
        let bag = wait_for_recorder(node.node_mut(), Duration::from_secs(60)).map_err(|e| anyhow!(e))?;
        eprintln!("/recorder is recording into {bag}");
    }
    let stop = super::stop_flag()?;
    let started = std::time::Instant::now();
    let mut dyn_links: Vec<&mut dyn ControlLink> = links.iter_mut().map(|l| l as &mut dyn ControlLink).collect();
    let mut sim = Simulation::new(system, scenario, &mut dyn_links).with_context(|| {
        let nodes: Vec<String> = specs.iter().map(|s| format!("/{}", s.node)).collect();
        format!("starting {} over ROS 2 (is a controller node running: {}?)", scenario.name, nodes.join(", "))
    })?;
    let end = node.run(&mut sim, &mut dyn_links, pacing, stop);
    drop(dyn_links);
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
    // A realtime run that missed too many deadlines says so in its record.
    let max_share = system.node.max_missed_share;
    let realtime = matches!(pacing, Pacing::WallClock { .. }).then(|| realtime_record(&specs, &links, max_share));
    let unreliable = realtime.as_ref().is_some_and(|r| r["reliable"] == false);
    if let Some(r) = realtime.as_ref().filter(|_| unreliable) {
        sim.record_event(format!(
            "realtime: {} of {} control deadlines missed, more than realtime.max_missed_share {max_share}: the metrics are unreliable",
            r["missed_deadlines"], r["samples"]
        ));
    }
    let trace = sim.into_trace();
    let warnings = report(scenario, system, &format!("{label} over ROS 2 {mode}"), &trace, wall, &out)?;
    if let Some(r) = realtime {
        for (spec, link) in specs.iter().zip(&links) {
            let s = link.stats();
            let which = if specs.len() > 1 { format!(" {}", spec.name) } else { String::new() };
            println!(
                "  loop{which} delay p50 {:.1} us, p99 {:.1} us over {} samples; {} missed deadlines (command held)",
                s.quantile_s(0.5) * 1e6,
                s.quantile_s(0.99) * 1e6,
                s.samples,
                s.missed
            );
        }
        if unreliable {
            println!(
                "  UNRELIABLE: {:.1} % of the deadlines were missed (realtime.max_missed_share {:.1} %): the loop was not real time, and these metrics are not those of a real-time loop; use a lower control rate (a longer control_period_s), fewer busy programs, or lockstep",
                100.0 * r["missed_share"].as_f64().unwrap_or(f64::NAN),
                100.0 * max_share
            );
        }
        let path = out.join("metrics.json");
        let mut metrics: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path)?)?;
        metrics["realtime"] = r;
        super::write_bytes(&path, serde_json::to_string_pretty(&metrics)?)?;
    }
    match end.with_context(|| format!("running {} over ROS 2", scenario.name))? {
        RunEnd::Stopped(_) => Err(super::Interrupted("the trace, events and metrics so far are written").into()),
        RunEnd::Completed => flags.strict.check(&warnings),
    }
}

fn out_dir(flags: &PlantFlags, scenario: &Scenario, label: &str) -> PathBuf {
    flags.out.clone().unwrap_or_else(|| PathBuf::from(format!("out/{}-{label}-ros", scenario.name)))
}

/// `/scenario` for the scenario file at `path`, conducting until `stop`.
fn scenario_node(scenario: Scenario, path: &std::path::Path, stop: &AtomicBool) -> Result<()> {
    let text = t2grid::input::read_text(path).with_context(|| format!("reading {}", path.display()))?;
    let node = ScenarioNode::new(&super::ros_context()?, scenario, text)?;
    node.conduct(stop).map_err(|e| super::RunFailed(format!("/scenario: {e}")).into())
}

/// `/recorder` (made by `node`) into `dir`: wait for the run's publishers, announce, record
/// until the run ends.
fn recorder_node(
    node: impl FnOnce(&ros2_client::Context) -> Result<RecorderNode, t2grid::ros::RosError>,
    dir: &std::path::Path,
    stop: &AtomicBool,
) -> Result<()> {
    let mut node = node(&super::ros_context()?)?;
    node.wait_ready(Duration::from_secs(60), stop).map_err(|e| anyhow!("/recorder: {e}"))?;
    let m = node.record(stop)?;
    let (meta, silent) = (&m.metadata, m.plant_silent_at_s);
    eprintln!(
        "/recorder wrote {} messages on {} topics into {}",
        meta.message_count(),
        meta.topics.len(),
        dir.display()
    );
    if let Some(t) = silent {
        return Err(super::RunFailed(format!(
            "/recorder: the plant's /clock stopped at t = {t} s before the run's end (the plant ended or failed); the bag is closed with what came before"
        ))
        .into());
    }
    Ok(())
}

/// Every node of a run in this process, each its own participant: `/scenario` hands the plant
/// its scenario over DDS, `/plant` runs it, a controller node per loop (`/dfig_rsc_controller`,
/// `/pv_controller`, `/battery_controller`) closes it, `/recorder` writes the bag. The plant's
/// and controllers' messages reach the bag in process (the plant writes what it publishes and
/// receives), not as a second DDS delivery.
pub fn run_run(mut a: RunArgs) -> Result<()> {
    a.plant.check()?;
    let (scenario, system) = load(&a.scenario)?;
    let (_, path) = Scenario::load(&a.scenario, t2grid::share::root()?)?;
    let system = a.plant.system(system)?;
    let controllers = a.choice.resolve(&scenario, &system)?;
    let loaded = controllers.load()?;
    let label = controllers.kind.name();
    let stop = Arc::new(AtomicBool::new(false));
    let dt = system.config.control_period_s;
    let serving: Vec<_> = controllers
        .loops
        .iter()
        .zip(loaded)
        .map(|(&(spec, _), controller)| {
            let stop_c = stop.clone();
            std::thread::spawn(move || controller_node(spec, controller, dt, &stop_c))
        })
        .collect();
    let bag = a.bag.dir(&scenario.name, &format!("{label}-ros"));
    let stop_r = stop.clone();
    let (units, loops) = (system.unit_names(), loop_names(&system));
    let shared = bag.as_deref().map(|dir| RunBag::create(dir, &units, &loops)).transpose()?.map(SharedBag::new);
    let recorder = bag.clone().zip(shared.clone()).map(|(dir, shared)| {
        std::thread::spawn(move || {
            recorder_node(|ctx| RecorderNode::in_process(ctx, shared, &units, &loops), &dir, &stop_r)
        })
    });
    a.plant.wait_for_recorder |= recorder.is_some();
    let stop_s = stop.clone();
    let conductor = std::thread::spawn(move || scenario_node(scenario, &path, &stop_s));
    let result = plant_node(None, &a.plant, &controllers.label(), |s| out_dir(&a.plant, s, label), shared);
    // The plant has published its last message: the recorder drains what is in flight and closes.
    stop.store(true, Ordering::Relaxed);
    if let Some(r) = recorder {
        let recorded = r.join().map_err(|_| anyhow!("the recorder node panicked"))?;
        if let (Some(dir), Err(e)) = (&bag, &recorded) {
            eprintln!("t2grid: the bag {} may be incomplete: {e:#}", dir.display());
        }
        recorded.map_err(|e| super::RunFailed(format!("{e:#}; the trace, events and metrics are written")))?;
        if let Some(dir) = &bag {
            println!("bag: {}", dir.display());
        }
    }
    stop.store(true, Ordering::Relaxed);
    for node in serving {
        node.join().map_err(|_| anyhow!("a controller node panicked"))??;
    }
    conductor.join().map_err(|_| anyhow!("the scenario node panicked"))??;
    result
}

pub fn run_node(c: NodeCommand) -> Result<()> {
    let ended = run_one_node(c);
    if ended.is_ok() {
        super::interrupted("the node ended cleanly")?;
    }
    ended
}

fn run_one_node(c: NodeCommand) -> Result<()> {
    match c {
        NodeCommand::Controller(a) => {
            let (scenario, system) = load(&a.scenario)?;
            let loops = system.loops();
            let spec = match &a.control_loop {
                None => system.single_loop()?,
                Some(name) => *loops.iter().find(|l| l.name == name).ok_or_else(|| {
                    let known: Vec<&str> = loops.iter().map(|l| l.name).collect();
                    anyhow!("--loop {name}: system `{}` has the loops {}", system.name, known.join(", "))
                })?,
            };
            let controllers = a.choice.resolve(&scenario, &system)?;
            let file = controllers.file(spec.name).cloned().unwrap_or_default();
            let controller = super::controllers::load_controller(&file)?;
            let dt = a.control_period_s.unwrap_or(system.config.control_period_s);
            anyhow::ensure!(
                dt.is_finite() && dt > 0.0 && dt <= 1.0,
                "--control-period-s {}: expected a time in (0, 1] s",
                t2grid::params::short(dt)
            );
            eprintln!(
                "/{} serving {} on /{} (domain {})",
                spec.node,
                file.display(),
                spec.name,
                t2grid::ros::domain_id_from_env()
            );
            let stop = super::stop_flag()?;
            controller_node(spec, controller, dt, stop)
        }
        NodeCommand::Plant(a) => {
            plant_node(a.scenario.as_deref(), &a.plant, "a controller node", |s| out_dir(&a.plant, s, "node"), None)
        }
        NodeCommand::Record(a) => {
            let dir = a.bag.unwrap_or_else(|| default_bag_dir("run", "ros"));
            eprintln!("/recorder recording into {} on domain {}", dir.display(), t2grid::ros::domain_id_from_env());
            let (units, loops) = match &a.scenario {
                Some(s) => {
                    let (_, system) = load(s)?;
                    (system.unit_names(), loop_names(&system))
                }
                None => (vec!["dfig"], vec!["dfig/rsc"]),
            };
            recorder_node(|ctx| RecorderNode::new(ctx, &dir, &units, &loops), &dir, super::stop_flag()?)
        }
        NodeCommand::Scenario(a) => {
            let (scenario, path) = Scenario::load(&a.scenario, t2grid::share::root()?)?;
            eprintln!("/scenario conducting {} on domain {}", scenario.name, t2grid::ros::domain_id_from_env());
            scenario_node(scenario, &path, super::stop_flag()?)
        }
    }
}
