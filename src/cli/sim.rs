//! `t2grid sim` and `t2grid compare`: run chapter-3 scenarios in process.

pub(super) use super::controllers::ControllerChoice;
use super::controllers::{Kind, RunControllers};
use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use t2grid::control::Controller;
use t2grid::metrics::microgrid::MicrogridMetrics;
use t2grid::metrics::{thesis_feeder_values, thesis_values, RunMetrics};
use t2grid::plot::{time_series, Panel};
use t2grid::ros::record::{run_in_process, FeederRecorder, RunBag};
use t2grid::scenario::Scenario;
use t2grid::sim::{self, ControllerPlacement, Jobs, System, Trace};

#[derive(Debug, Args)]
pub struct SimArgs {
    /// Scenario name (params/scenarios/NAME.yaml) or path.
    pub(super) scenario: String,
    #[command(flatten)]
    pub(super) choice: ControllerChoice,
    /// Output directory (default out/SCENARIO-CONTROLLER).
    #[arg(long)]
    pub(super) out: Option<PathBuf>,
    #[command(flatten)]
    pub(super) bag: BagFlags,
    /// Write the fundamental phasor of every bus phase over the run's last cycle to FILE
    /// (feeder systems; the columns of the OpenDSS golden files).
    #[arg(long, value_name = "FILE")]
    pub(super) buses_csv: Option<PathBuf>,
    #[command(flatten)]
    pub(super) strict: StrictFlag,
}

/// `--strict`: a run that left its physical envelope fails.
#[derive(Debug, Args)]
pub struct StrictFlag {
    /// Exit with status 1 when the run left its physical envelope (a collapsed DC link, a
    /// crowbar held on, a controller sitting at its limits): the warnings its summary prints.
    #[arg(long)]
    strict: bool,
}

impl StrictFlag {
    /// `Err(RunFailed)` under `--strict` when `warnings` is not empty.
    pub(super) fn check(&self, warnings: &[String]) -> Result<()> {
        if self.strict && !warnings.is_empty() {
            return Err(super::RunFailed(format!(
                "--strict: the run left its physical envelope ({} warning(s); the trace, events and metrics are written)",
                warnings.len()
            ))
            .into());
        }
        Ok(())
    }
}

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Scenario name (params/scenarios/NAME.yaml) or path.
    scenario: String,
    /// Output directory (default out/SCENARIO).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write no bags (by default each run leaves one in bags/).
    #[arg(long)]
    no_bag: bool,
    #[command(flatten)]
    jobs: super::JobsArg,
}

/// Where a run's bag goes, and whether there is one.
#[derive(Debug, Args)]
pub struct BagFlags {
    /// Bag directory (default bags/SCENARIO-CONTROLLER-TIME); an existing one is refused.
    #[arg(long)]
    pub(super) bag: Option<PathBuf>,
    /// Write no bag.
    #[arg(long, conflicts_with = "bag")]
    pub(super) no_bag: bool,
}

impl BagFlags {
    /// The bag directory for a run of `scenario` with `controller`, if any.
    pub(super) fn dir(&self, scenario: &str, controller: &str) -> Option<PathBuf> {
        if self.no_bag {
            return None;
        }
        Some(self.bag.clone().unwrap_or_else(|| default_bag_dir(scenario, controller)))
    }
}

/// `bags/SCENARIO-CONTROLLER-YYYYMMDD-HHMMSS` (UTC), with `-2`, `-3` ... when taken.
pub(super) fn default_bag_dir(scenario: &str, controller: &str) -> PathBuf {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + (month <= 2) as i64;
    let stamp = format!("{year:04}{month:02}{day:02}-{:02}{:02}{:02}", rem / 3600, rem % 3600 / 60, rem % 60);
    let base = PathBuf::from("bags").join(format!("{scenario}-{controller}-{stamp}"));
    let mut dir = base.clone();
    let mut n = 1;
    while dir.exists() {
        n += 1;
        dir = PathBuf::from(format!("{}-{n}", base.display()));
    }
    dir
}

/// Stop with [`super::Interrupted`] if a signal stopped the last run (after its files were written).
fn bail_if_interrupted() -> Result<()> {
    super::interrupted("what was simulated is written and the bag is closed")
}

/// The text of a scenario file (it travels on /scenario/timeline and into the bag).
pub(super) fn scenario_text(name_or_path: &str) -> Result<String> {
    let (_, path) = Scenario::load(name_or_path, t2grid::share::root()?)?;
    t2grid::input::read_text(&path).with_context(|| format!("reading {}", path.display()))
}

/// A progress bar over `total_s` simulated seconds (of one run or of a whole job).
fn progress_bar(total_s: f64, message: String) -> ProgressBar {
    let bar = ProgressBar::new((total_s * 10.0).round() as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} x0.1 s simulated")
            .unwrap_or(ProgressStyle::default_bar()),
    );
    bar.set_message(message);
    bar
}

/// Run one scenario with its controllers, writing its bag into `bag`, the controller of a
/// one-loop plant where `placement` puts it; `progress(t)` every simulated 0.1 s.
fn run_one(
    system: &System,
    scenario: &Scenario,
    text: &str,
    controllers: &RunControllers,
    bag: Option<&Path>,
    placement: ControllerPlacement,
    progress: impl FnMut(f64),
) -> Result<(Trace, Option<anyhow::Error>)> {
    let mut loaded = controllers.load()?;
    let mut each: Vec<&mut dyn Controller> = loaded.iter_mut().map(|c| c as &mut dyn Controller).collect();
    let context = || format!("running {} with {}", scenario.name, controllers.label());
    let trace = match bag {
        Some(dir) => {
            // Bad input leaves no bag behind.
            sim::check_scenario(system, scenario).with_context(context)?;
            let loops: Vec<&str> = controllers.loops.iter().map(|(l, _)| l.name).collect();
            let mut run_bag = RunBag::create(dir, &system.unit_names(), &loops)?;
            let stop = super::stop_flag()?;
            let trace = run_in_process(system, scenario, text, &mut each, placement, &mut run_bag, stop, progress);
            // The bag is closed whatever happened: what was recorded is kept. A bag that could
            // not be written stopped the run; its trace is still the caller's to write.
            let closed = run_bag.finish().with_context(|| format!("writing the bag {}", dir.display()));
            return Ok((trace.with_context(context)?, closed.err()));
        }
        None => match (&mut each[..], placement) {
            ([one], placement) => sim::run_placed(system, scenario, &mut **one, placement, progress),
            (all, _) => sim::run_loops(system, scenario, all, progress),
        }
        .with_context(context)?,
    };
    Ok((trace, None))
}

pub(super) fn load(scenario: &str) -> Result<(Scenario, System)> {
    let root = t2grid::share::root()?;
    let (s, path) = Scenario::load(scenario, root)?;
    let system =
        System::of_scenario(&s, root).with_context(|| format!("system `{}` of {}", s.system, path.display()))?;
    Ok((s, system))
}

fn write_trace(trace: &Trace, path: &Path) -> Result<()> {
    super::write_whole(path, |w| trace.write_csv(w))
}

fn fmt(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.3}"))
}

/// A value that a run may not have (a PV's rotor current) as [`fmt`] writes an absent one.
fn fmt_value(x: f64) -> String {
    fmt(Some(x).filter(|x| x.is_finite()))
}

pub fn run_sim(a: SimArgs) -> Result<()> {
    let (scenario, system) = load(&a.scenario)?;
    if let sim::PlantParams::Feeder(_) = system.plant {
        return run_feeder_sim(&a, &scenario, &system);
    }
    if a.buses_csv.is_some() {
        bail!("--buses-csv: system `{}` has no feeder buses (ieee34 has)", system.name);
    }
    let controllers = a.choice.resolve(&scenario, &system)?;
    let kind = controllers.kind;
    let out = a.out.unwrap_or_else(|| PathBuf::from(format!("out/{}-{}", scenario.name, kind.name())));
    super::make_out_dir(&out)?;
    let started = std::time::Instant::now();
    let bag = a.bag.dir(&scenario.name, kind.name());
    let bar = progress_bar(scenario.duration_s, format!("{} / {}", scenario.name, controllers.label()));
    let progress = |t: f64| bar.set_position((t * 10.0) as u64);
    let text = scenario_text(&a.scenario)?;
    let placement = ControllerPlacement::for_run(1);
    let (trace, bag_failed) = run_one(&system, &scenario, &text, &controllers, bag.as_deref(), placement, progress)?;
    bar.finish_and_clear();
    if let Some(dir) = &bag {
        println!("bag: {}", dir.display());
    }
    let warnings = report(&scenario, &system, &controllers.label(), &trace, started.elapsed().as_secs_f64(), &out)?;
    if let Some(e) = bag_failed {
        return Err(super::RunFailed(format!("{e:#}; the trace, events and metrics up to then are written")).into());
    }
    bail_if_interrupted()?;
    a.strict.check(&warnings)
}

/// A feeder run: no controller, the bus voltages and events into `out`, the final phasors into
/// `--buses-csv`.
fn run_feeder_sim(a: &SimArgs, scenario: &Scenario, system: &System) -> Result<()> {
    let started = std::time::Instant::now();
    let bar = progress_bar(scenario.duration_s, scenario.name.clone());
    let progress = |t: f64| bar.set_position((t * 10.0) as u64);
    let context = || format!("running {}", scenario.name);
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from(format!("out/{}", scenario.name)));
    super::make_out_dir(&out)?;
    if let Some(parent) = a.buses_csv.as_deref().and_then(Path::parent).filter(|p| !p.as_os_str().is_empty()) {
        anyhow::ensure!(parent.is_dir(), "--buses-csv: {} is not a directory", parent.display());
    }
    // Bad input leaves no bag behind.
    let plant = sim::feeder::prepare_feeder(system, scenario).with_context(context)?;
    let bag_dir = a.bag.dir(&scenario.name, "feeder");
    let trace = match &bag_dir {
        Some(dir) => {
            let mut bag = RunBag::create(dir, &["dfig"], &["dfig/rsc"])?;
            bag.timeline(&scenario_text(&a.scenario)?);
            let f = system.params.get("frequency_hz").and_then(|v| v.as_f64()).unwrap_or(60.0);
            let result = {
                let mut recorder = FeederRecorder::new(&mut bag, system.node.telemetry_rate_hz, f);
                sim::feeder::run_feeder(plant, system, scenario, &mut recorder, progress)
            };
            // The bag is closed whatever happened: what was recorded is kept.
            bag.finish().with_context(|| format!("closing the bag {}", dir.display()))?;
            result.with_context(context)?
        }
        None => sim::feeder::run_feeder(plant, system, scenario, &mut (), progress).with_context(context)?,
    };
    bar.finish_and_clear();
    if let Some(dir) = &bag_dir {
        println!("bag: {}", dir.display());
    }
    let wall = started.elapsed().as_secs_f64();
    super::write_whole(&out.join("buses.csv"), |w| trace.write_csv(w))?;
    let events = Trace::of_events(trace.events.clone());
    super::write_whole(&out.join("events.csv"), |w| events.write_events_csv(w))?;
    println!(
        "{}: {} ({} s simulated in {:.2} s wall, {})",
        scenario.name,
        scenario.description,
        scenario.duration_s,
        wall,
        speed(scenario.duration_s / wall)
    );
    let (p, q) = trace.source_kw_kvar;
    println!("  substation input {p:.1} kW, {q:.1} kvar");
    for bus in ["800", "814r", "852r", "848", "890"] {
        let v: Vec<String> = trace
            .final_phasors
            .iter()
            .filter(|r| r.bus == bus)
            .map(|r| format!("{:.4} pu / {:.2} deg", r.v_pu, r.angle_deg))
            .collect();
        if !v.is_empty() {
            println!("  bus {bus:>4}: {}", v.join(", "));
        }
    }
    for e in trace.events.iter() {
        println!("  event at {:.4} s: {}", e.t_s, e.what);
    }
    if let Some(path) = &a.buses_csv {
        super::write_whole(path, |w| trace.write_buses_csv(w))?;
        println!("wrote {}", path.display());
    }
    println!("wrote {} and events.csv", out.join("buses.csv").display());
    bail_if_interrupted()
}

/// Simulated over wall time, to two significant digits ("52x real time", "0.34x real time").
fn speed(factor: f64) -> String {
    let digits = if factor >= 10.0 {
        0
    } else if factor >= 1.0 {
        1
    } else {
        2
    };
    format!("{factor:.digits$}x real time")
}

/// Write a run's trace and metrics into `out` and print its summary.
pub(super) fn report(
    scenario: &Scenario,
    system: &System,
    controller: &str,
    trace: &Trace,
    wall: f64,
    out: &Path,
) -> Result<Vec<String>> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    // Every output is attempted, whichever fails: a full disk loses no more than it must. A
    // failed write is a run that failed after it started (status 1).
    let failed = |e: anyhow::Error| anyhow::Error::from(super::RunFailed(format!("{e:#}")));
    let trace_written = write_trace(trace, &out.join("trace.csv")).map_err(failed);
    let events_written = super::write_whole(&out.join("events.csv"), |w| trace.write_events_csv(w)).map_err(failed);
    let [on, off] = scenario.disturbance_s.unwrap_or([0.0, 0.0]);
    println!(
        "{}: {} with {} ({} s simulated in {:.2} s wall, {})",
        scenario.name,
        scenario.description,
        controller,
        scenario.duration_s,
        wall,
        speed(scenario.duration_s / wall)
    );
    let ratings = system.units().map(|u| u.ratings_va()).unwrap_or_default();
    let warnings = t2grid::metrics::health::warnings(trace);
    let write_metrics = |mut m: serde_json::Value| -> Result<()> {
        m["warnings"] = serde_json::json!(warnings);
        let path = out.join("metrics.json");
        super::write_bytes(&path, serde_json::to_string_pretty(&m)?).map_err(failed)
    };
    if let Some(m) = MicrogridMetrics::of(trace, &ratings, on, off) {
        write_metrics(serde_json::to_value(&m)?)?;
        let powers: Vec<String> = m
            .powers
            .iter()
            .map(|p| format!("{} {:.3} -> {:.3} MW (settling {} s)", p.name, p.before_mw, p.end_mw, fmt(p.settling_s)))
            .collect();
        println!("  power: {}", powers.join(", "));
        let buses: Vec<String> =
            m.buses.iter().map(|b| format!("{} {:.3}..{:.3} pu", b.bus, b.min_pu, b.max_pu)).collect();
        println!("  bus voltages after the disturbance: {}", buses.join(", "));
        if let (Some(lo), Some(hi)) = (m.frequency_min_hz, m.frequency_max_hz) {
            println!(
                "  island frequency {lo:.3}..{hi:.3} Hz, settling {} s, at the end {} Hz",
                fmt(m.frequency_settling_s),
                fmt(m.frequency_end_hz)
            );
        }
    } else {
        let m = RunMetrics::of(trace, on, off);
        write_metrics(serde_json::to_value(m)?)?;
        println!(
            "  voltage during fault {} pu, DC link peak {} pu, rotor current peak {} pu",
            fmt(m.voltage_during_fault_pu),
            fmt_value(m.dc_link_peak_pu),
            fmt_value(m.rotor_current_peak_pu)
        );
        println!(
            "  settling after clearing: stator current {} s, rotor current {} s, power {} s; ISE {:.4}",
            fmt(m.stator_current_settling_s),
            fmt(m.rotor_current_settling_s),
            fmt(m.power_settling_s),
            m.ise
        );
    }
    for e in trace.events.iter().filter(|e| !e.what.starts_with("scenario:")) {
        println!("  event at {:.4} s: {}", e.t_s, e.what);
    }
    for w in &warnings {
        println!("  WARNING: {w}");
    }
    trace_written?;
    events_written?;
    println!("wrote {}, events.csv and metrics.json", out.join("trace.csv").display());
    Ok(warnings)
}

pub fn run_compare(a: CompareArgs) -> Result<()> {
    let out = a.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "out/{}",
            Path::new(&a.scenario).file_stem().map_or(a.scenario.clone(), |s| s.to_string_lossy().into_owned())
        ))
    });
    let comparison = Comparison::plan(&a.scenario, out, !a.no_bag)?;
    for w in compare_all(std::slice::from_ref(&comparison), &a.jobs.pool()?)? {
        print!("{}{}", w.table, w.wrote);
    }
    Ok(())
}

#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// The chapter to reproduce: ch3 (the DFIG alone), ch4 (the DFIG on the IEEE 34-bus feeder)
    /// or ch5 (the microgrid: the DFIG, a PV and a battery on the feeder, islanding).
    #[arg(value_parser = ["ch3", "ch4", "ch5"])]
    chapter: String,
    /// Output directory (default out/reproduce_CHAPTER).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write no bags (by default each run leaves one in bags/).
    #[arg(long)]
    no_bag: bool,
    #[command(flatten)]
    jobs: super::JobsArg,
}

/// Every scenario of the chapter x every controller: one report directory.
pub fn run_reproduce(a: ReproduceArgs) -> Result<()> {
    let out = a.out.unwrap_or_else(|| PathBuf::from(format!("out/reproduce_{}", a.chapter)));
    let scenarios: Vec<String> = t2grid::scenario::known_scenarios(t2grid::share::root()?)
        .into_iter()
        .filter(|s| s.starts_with(&format!("{}_", a.chapter)))
        .collect();
    if scenarios.is_empty() {
        bail!("no {} scenarios in params/scenarios", a.chapter);
    }
    let comparisons =
        scenarios.iter().map(|s| Comparison::plan(s, out.join(s), !a.no_bag)).collect::<Result<Vec<_>>>()?;
    let written = compare_all(&comparisons, &a.jobs.pool()?)?;
    let mut report = format!(
        "# t2grid reproduce {}\n\nEvery scenario with each controller the thesis tested on it; ours | the thesis's (- where it gives no number).\n\n",
        a.chapter
    );
    for ((s, w), c) in scenarios.iter().zip(&written).zip(&comparisons) {
        println!("{}{}", w.table, w.wrote);
        let table = &w.table;
        let kinds: Vec<&str> = c.runs.iter().map(|(run, _)| run.kind.title()).collect();
        report.push_str(&format!("```\n{table}```\n\n![{s}: {}]({s}/responses.png)\n\n", kinds.join(", ")));
    }
    super::write_bytes(&out.join("report.md"), &report)
        .with_context(|| format!("writing {}", out.join("report.md").display()))?;
    println!("wrote {}/report.md and a directory per scenario", out.display());
    Ok(())
}

/// One scenario run with each kind of controller it has files of, and where its files go.
struct Comparison {
    scenario: Scenario,
    system: System,
    text: String,
    out: PathBuf,
    /// The runs, each with its controllers and bag (if any).
    runs: Vec<(RunControllers, Option<PathBuf>)>,
}

/// The panels of a PV's or battery's comparison: every one of its trace columns that a
/// comparison plots, by name, as the runs have it.
fn unit_panels<'a>(runs: &'a [(RunControllers, Option<PathBuf>)], traces: &'a [Trace]) -> Vec<Panel<'a>> {
    const COLUMNS: [(&str, &str, &str); 7] = [
        ("terminal_voltage_pu", "terminal voltage", "pu"),
        ("p_pu", "active power to the grid", "pu"),
        ("q_pu", "reactive power to the grid", "pu"),
        ("dc_link_v", "DC link voltage", "V"),
        ("frequency_hz", "frequency", "Hz"),
        ("soc", "state of charge", "-"),
        ("current_d_pu", "active current", "pu"),
    ];
    COLUMNS
        .iter()
        .filter(|(c, _, _)| traces.iter().all(|t| t.column_index(c).is_some()))
        .map(|&(c, title, y_label)| {
            let series = runs
                .iter()
                .zip(traces)
                .map(|((run, _), t)| {
                    let pts = t.column("t_s").into_iter().flatten().zip(t.column(c).into_iter().flatten()).collect();
                    (run.kind.name(), pts)
                })
                .collect();
            Panel { title, y_label, series }
        })
        .collect()
}

impl Comparison {
    /// Read the scenario and its system, choose the bags' directories: nothing runs yet.
    fn plan(scenario_name: &str, out: PathBuf, bags_on: bool) -> Result<Self> {
        let (scenario, system) = load(scenario_name)?;
        let text = scenario_text(scenario_name)?;
        super::make_out_dir(&out)?;
        // The kinds the scenario has a file of: PI against type-2, and type-1 where it has one.
        let runs = scenario
            .controllers
            .kinds()
            .into_iter()
            .map(|name| {
                let kind = Kind::from_name(name);
                let bag = bags_on.then(|| default_bag_dir(&scenario.name, kind.name()));
                Ok((RunControllers::of_kind(&scenario, &system, kind)?, bag))
            })
            .collect::<Result<_>>()?;
        Ok(Self { scenario, system, text, out, runs })
    }
}

/// Run every run of `comparisons` on `jobs` (one progress bar for all), then write each
/// comparison's files; the tables in the order of `comparisons`.
/// A comparison's table (what a report holds) and what was written where (what the console
/// says besides).
struct Written {
    table: String,
    wrote: String,
}

fn compare_all(comparisons: &[Comparison], jobs: &Jobs) -> Result<Vec<Written>> {
    let runs: Vec<(usize, usize)> =
        comparisons.iter().enumerate().flat_map(|(c, cmp)| (0..cmp.runs.len()).map(move |r| (c, r))).collect();
    let total_s: f64 = runs.iter().map(|&(c, _)| comparisons[c].scenario.duration_s).sum();
    let what = match comparisons {
        [one] => one.scenario.name.clone(),
        all => format!("{} scenarios", all.len()),
    };
    let bar = progress_bar(total_s, format!("{what}, {} runs on {} jobs", runs.len(), jobs.threads().min(runs.len())));
    let placement = jobs.placement(runs.len());
    let traces = jobs.map(&runs, |&(c, r)| {
        let cmp = &comparisons[c];
        let (controllers, bag) = &cmp.runs[r];
        let mut shown = 0;
        let step = |t: f64| {
            let at = (t * 10.0) as u64;
            if at > shown {
                bar.inc(at - shown);
                shown = at;
            }
        };
        let trace = run_one(&cmp.system, &cmp.scenario, &cmp.text, controllers, bag.as_deref(), placement, step)
            .and_then(|(trace, bag_failed)| bag_failed.map_or(Ok(trace), Err));
        bar.inc(((cmp.scenario.duration_s * 10.0).round() as u64).saturating_sub(shown));
        trace
    });
    bar.finish_and_clear();
    let mut traces = traces.into_iter();
    let mut per_comparison = Vec::with_capacity(comparisons.len());
    for cmp in comparisons {
        per_comparison
            .push(cmp.runs.iter().map(|_| traces.next().expect("a trace per run")).collect::<Result<Vec<_>>>()?);
    }
    bail_if_interrupted()?;
    let work: Vec<(&Comparison, Vec<Trace>)> = comparisons.iter().zip(per_comparison).collect();
    jobs.map(&work, |(cmp, traces)| cmp.write(traces)).into_iter().collect()
}

impl Comparison {
    /// Write the comparison's traces, table, CSV, JSON and plot into its directory; the table.
    fn write(&self, traces: &[Trace]) -> Result<Written> {
        let (scenario, out) = (&self.scenario, &self.out);
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        let [on, off] = scenario.disturbance_s.unwrap_or([0.0, 0.0]);
        for ((controllers, _), trace) in self.runs.iter().zip(traces) {
            write_trace(trace, &out.join(format!("trace_{}.csv", controllers.kind.name())))?;
        }
        let bag_list = || -> String {
            let bags: Vec<String> =
                self.runs.iter().filter_map(|r| r.1.as_ref()).map(|b| b.display().to_string()).collect();
            if bags.is_empty() {
                String::new()
            } else {
                format!("bags: {}\n", bags.join(", "))
            }
        };
        if self.system.units()?.unit_names().len() > 1 {
            let runs: Vec<&RunControllers> = self.runs.iter().map(|(c, _)| c).collect();
            let ratings = self.system.units()?.ratings_va();
            let (table, wrote) = super::microgrid::write(scenario, &runs, traces, &ratings, out)?;
            return Ok(Written { table, wrote: wrote + &bag_list() });
        }
        let mut rows = Vec::new();
        for ((controllers, _), trace) in self.runs.iter().zip(traces) {
            let kind = &controllers.kind;
            let (metrics, dfig) = match trace.dfig_rows() {
                Some(rows) => (RunMetrics::of_rows(&rows, on, off), rows),
                None => (RunMetrics::of(trace, on, off), Vec::new()),
            };
            rows.push((*kind, metrics, dfig));
        }
        if rows.is_empty() {
            bail!("no controller ran");
        }
        let mut table = format!("{} - {}\n", scenario.name, scenario.description);
        let head = [
            "V during fault",
            "DC link peak",
            "stator I settling",
            "rotor I settling",
            "rotor I peak",
            "P settling",
            "ISE",
        ];
        let units = [
            "[pu] ours|thesis",
            "[pu] ours|thesis",
            "[s] ours|thesis",
            "[s] ours|thesis",
            "[pu]",
            "[s] ours|thesis",
            "[pu2 s]",
        ];
        for h in [head, units] {
            table.push_str(&format!(
                "{:<6}{:>18}{:>18}{:>20}{:>20}{:>13}{:>17}{:>10}\n",
                "", h[0], h[1], h[2], h[3], h[4], h[5], h[6]
            ));
        }
        let mut csv = String::from("controller,voltage_during_fault_pu,thesis_voltage_pu,dc_link_peak_pu,thesis_dc_link_peak_pu,stator_current_settling_s,thesis_stator_settling_s,rotor_current_settling_s,thesis_rotor_settling_s,rotor_current_peak_pu,power_settling_s,thesis_power_settling_s,ise\n");
        let mut json = Vec::new();
        for (kind, m, _) in &rows {
            let t = thesis_values(&scenario.name, kind.name());
            let th = |i: usize| fmt(t[i]);
            table.push_str(&format!(
                "{:<6}{:>18}{:>18}{:>20}{:>20}{:>13}{:>17}{:>10.4}\n",
                kind.name(),
                format!("{}|{}", fmt(m.voltage_during_fault_pu), th(0)),
                format!("{}|{}", fmt_value(m.dc_link_peak_pu), th(1)),
                format!("{}|{}", fmt(m.stator_current_settling_s), th(2)),
                format!("{}|{}", fmt(m.rotor_current_settling_s), th(3)),
                fmt_value(m.rotor_current_peak_pu),
                format!("{}|{}", fmt(m.power_settling_s), th(4)),
                m.ise
            ));
            csv.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                kind.name(),
                fmt(m.voltage_during_fault_pu),
                th(0),
                m.dc_link_peak_pu,
                th(1),
                fmt(m.stator_current_settling_s),
                th(2),
                fmt(m.rotor_current_settling_s),
                th(3),
                m.rotor_current_peak_pu,
                fmt(m.power_settling_s),
                th(4),
                m.ise
            ));
            json.push(serde_json::json!({"controller": kind.name(), "metrics": m, "thesis": t}));
        }
        // The feeder around the DFIG (chapter 4).
        if rows.iter().any(|(_, m, _)| m.feeder.is_some()) {
            let t = thesis_feeder_values(&scenario.name);
            table.push_str(&format!(
                "{:<6}{:>24}{:>22}{:>20}{:>20}\n{:<6}{:>24}{:>22}{:>20}{:>20}\n",
                "feeder",
                "bus 800 V fault|thesis",
                "bus 890 V fault|end",
                "grid P end|thesis",
                "grid Q end|thesis",
                "",
                "[pu]",
                "[pu] (thesis end)",
                "[MW]",
                "[Mvar]"
            ));
            for (kind, m, _) in &rows {
                if let Some(f) = m.feeder {
                    table.push_str(&format!(
                        "{:<6}{:>24}{:>22}{:>20}{:>20}\n",
                        kind.name(),
                        format!("{}|{}", fmt(f.substation_v_during_pu), fmt(t[0])),
                        format!("{}|{:.3} ({})", fmt(f.fault_bus_v_during_pu), f.fault_bus_v_end_pu, fmt(t[1])),
                        format!("{:.3}|{}", f.substation_p_end_mw, fmt(t[2])),
                        format!("{:.3}|{}", f.substation_q_end_mvar, fmt(t[3])),
                    ));
                }
            }
        }
        // Ride-through against every grid-code curve (params/grid_codes/*.csv).
        let mut curves: Vec<PathBuf> = std::fs::read_dir(t2grid::share::resolve(Path::new("params/grid_codes")))
            .map(|d| {
                d.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "csv"))
                    .collect()
            })
            .unwrap_or_default();
        curves.sort();
        // The grid codes judge a DFIG's stator voltage.
        let dfig_runs = rows.iter().all(|(_, _, tr)| !tr.is_empty());
        if dfig_runs && (on < off || scenario.name.contains("fault") || scenario.name.contains("sag")) {
            for path in &curves {
                let curve = t2grid::metrics::RideThroughCurve::load(path).map_err(anyhow::Error::msg)?;
                let verdicts: Vec<String> = rows
                    .iter()
                    .map(|(k, _, tr)| {
                        let v = curve.check(tr, on);
                        format!(
                            "{} {} (worst margin {:+.3} pu at {:.3} s)",
                            k.name(),
                            if v.pass { "pass" } else { "FAIL" },
                            v.worst_margin_pu,
                            v.worst_at_s
                        )
                    })
                    .collect();
                table.push_str(&format!("ride-through {}: {}\n", curve.name, verdicts.join("; ")));
            }
        }
        super::write_bytes(&out.join("comparison.csv"), csv)?;
        super::write_bytes(&out.join("comparison.json"), serde_json::to_string_pretty(&json)?)?;
        let series = |f: fn(&t2grid::sim::TraceRow) -> f64| -> Vec<(&str, Vec<(f64, f64)>)> {
            rows.iter().map(|(k, _, tr)| (k.name(), tr.iter().map(|r| (r.t_s, f(r))).collect())).collect()
        };
        let mut panels = if dfig_runs {
            vec![
                Panel { title: "stator voltage", y_label: "pu", series: series(|r| r.stator_voltage_pu) },
                Panel { title: "active power to the grid", y_label: "pu", series: series(|r| r.total_p_pu) },
                Panel { title: "stator reactive power", y_label: "pu", series: series(|r| r.stator_q_pu) },
                Panel { title: "DC link voltage", y_label: "pu", series: series(|r| r.dc_link_pu) },
                Panel { title: "rotor current", y_label: "pu", series: series(|r| r.rotor_current_pu) },
            ]
        } else {
            unit_panels(&self.runs, traces)
        };
        // On a feeder (chapter 4): the substation and fault buses and the grid's power.
        if rows.iter().all(|(_, m, _)| m.feeder.is_some()) {
            panels.extend([
                Panel {
                    title: "substation bus (800) voltage",
                    y_label: "pu",
                    series: series(|r| r.feeder.map_or(f64::NAN, |f| f.substation_v_pu)),
                },
                Panel {
                    title: "fault bus (890) voltage",
                    y_label: "pu",
                    series: series(|r| r.feeder.map_or(f64::NAN, |f| f.fault_bus_v_pu)),
                },
                Panel {
                    title: "active power from the grid",
                    y_label: "MW",
                    series: series(|r| r.feeder.map_or(f64::NAN, |f| f.substation_p_mw)),
                },
            ]);
        }
        time_series(&out.join("responses.png"), &panels)?;
        let wrote = format!("wrote {}/comparison.csv, comparison.json, responses.png and the traces\n", out.display());
        Ok(Written { table, wrote: wrote + &bag_list() })
    }
}
