//! Plant benchmarks. Prints the real-time factor of a 10 s run of `smib`, `ieee34_dfig` and
//! `pv_smib` per controller and placement of the controller, idle and beside one and two CPU-bound processes
//! the bench starts itself (the median and range of runs taken in turn: a virtual machine's host
//! has slow spells), with the ratio to the run on one core; the controller thread's hand-over
//! cost; the IEEE 34-bus feeder alone and how the cost of a network step grows with its nodes (a
//! radial chain of coupled three-phase pi sections); the chapter-5 microgrid with its three
//! loops; then criterion figures for one step of each stage.
//!
//! Run: `cargo bench --bench plant`; `-- NAME` for the figures of one system (`smib`,
//! `ieee34_dfig`, `pv_smib`, `ieee34_microgrid`, `ieee34_feeder`); add `--features profiling`
//! for the per-stage breakdown.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use std::path::Path;
use t2grid::control::{Controller, Dq, DqController};
use t2grid::params::ParamFile;
use t2grid::plant::dfig::DfigParams;
use t2grid::plant::network::{Factors, LinearSolver, Network};
use t2grid::plant::{Plant, PlantSpec};
use t2grid::scenario::Scenario;
use t2grid::sim::{self, ControllerPlacement, System};

fn controller(file: &str) -> DqController {
    let (_, map) = ParamFile::load(format!("params/controllers/{file}").as_ref()).unwrap().only_node().unwrap();
    DqController::from_params(map).unwrap()
}

/// CPU-bound processes beside the benchmark (`sh` busy loops), as a user's machine has them;
/// killed when dropped.
struct BusyProcesses(Vec<std::process::Child>);

impl BusyProcesses {
    fn start(n: usize) -> Self {
        let spawn = || std::process::Command::new("sh").args(["-c", "while :; do :; done"]).spawn().expect("sh");
        let busy = Self((0..n).map(|_| spawn()).collect());
        // Let the scheduler place them before anything is timed.
        std::thread::sleep(std::time::Duration::from_millis(200));
        busy
    }
}

impl Drop for BusyProcesses {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// The per-stage breakdown of a 10 s run at 50 us (`--features profiling`) per step [us].
fn print_stages(run: &str, t: &t2grid::profiling::StageTimes) {
    let us = |s: f64| s / 200_000.0 * 1e6;
    println!(
        "{run}, per step [us]: stamp {:.3}, solve {:.3}, post-step (machine, branches) {:.3}, plant controls {:.3}, controllers {:.3} (timer overhead included)",
        us(t.stamp_s),
        us(t.solve_s),
        us(t.post_step_s),
        us(t.plant_controls_s),
        us(t.controller_s)
    );
}

/// The placements compared, with the number of rounds each gets under load (the forced own
/// thread is tens of times slower there: one round tells).
const PLACEMENTS: [(ControllerPlacement, &str); 3] = [
    (ControllerPlacement::SameThread, "plant's thread (one core)"),
    (ControllerPlacement::Adaptive, "adaptive (what runs use)"),
    (ControllerPlacement::OwnThread, "own thread, always"),
];

/// Real-time factor of a 10 s run with a fault from 5 s to 5.08 s, per controller file and
/// placement, idle and beside one and two busy processes, each the median of `rounds` rounds
/// that take every configuration in turn (so that a slow spell of the host falls on all of
/// them alike), with the range and the ratio to the plant's thread (one core) under the same
/// load. The per-stage breakdown with `--features profiling`, from the first idle round.
fn real_time_factors(system_name: &str, controllers: &[&str], rounds: usize) {
    let system = System::load_named(system_name, Path::new(".")).unwrap();
    let text = format!("name: bench\nsystem: {system_name}\nduration_s: 10.0\nevents:\n  - {{at_s: 5.0, fault: fault_3ph, on: true}}\n  - {{at_s: 5.08, fault: fault_3ph, on: false}}\n");
    let scenario = Scenario::from_yaml_str(&text, Path::new("bench")).unwrap();
    let configs: Vec<_> = controllers.iter().flat_map(|f| PLACEMENTS.map(|(p, name)| (*f, p, name))).collect();
    // factors[config][load]: (median, slowest, fastest) real-time factor.
    let mut factors = vec![[(f64::NAN, f64::NAN, f64::NAN); 3]; configs.len()];
    for busy in 0..3 {
        let _load = BusyProcesses::start(busy);
        let mut walls = vec![Vec::with_capacity(rounds); configs.len()];
        for round in 0..rounds {
            for ((file, placement, _), wall) in configs.iter().zip(&mut walls) {
                if busy > 0 && *placement == ControllerPlacement::OwnThread && round > 0 {
                    continue;
                }
                let mut c = controller(file);
                t2grid::profiling::take();
                let start = std::time::Instant::now();
                let trace = sim::run_placed(&system, &scenario, &mut c, *placement, |_| {}).unwrap();
                wall.push(start.elapsed().as_secs_f64());
                black_box(trace);
                let t = t2grid::profiling::take();
                if t.solve_s > 0.0 && round == 0 && busy == 0 && *placement == ControllerPlacement::SameThread {
                    print_stages(&format!("{system_name} with {file}"), &t);
                }
            }
        }
        for (wall, f) in walls.iter_mut().zip(&mut factors) {
            wall.sort_by(f64::total_cmp);
            f[busy] = (10.0 / wall[wall.len() / 2], 10.0 / wall[wall.len() - 1], 10.0 / wall[0]);
        }
    }
    println!("{system_name}, 10 s at 50 us with a three-phase fault: real-time factor, median of {rounds} (range; ratio to the plant's thread under the same load)");
    println!(
        "{:<22} {:<26} {:>30} {:>30} {:>30}",
        "controller", "placement", "idle", "one busy process", "two busy processes"
    );
    for (i, ((file, placement, name), f)) in configs.iter().zip(&factors).enumerate() {
        let one_core = &factors[i - PLACEMENTS.iter().position(|(p, _)| p == placement).unwrap()];
        let cell = |load: usize| {
            let (median, lo, hi) = f[load];
            format!("{median:.1}x ({lo:.1}-{hi:.1}; {:.2})", median / one_core[load].0)
        };
        println!("{file:<22} {name:<26} {:>30} {:>30} {:>30}", cell(0), cell(1), cell(2));
    }
    let one_core_median = factors[controllers.len() * PLACEMENTS.len() - PLACEMENTS.len()][0].0;
    println!(
        "{system_name} with {}, one core, idle: {:.2} us per step",
        controllers.last().unwrap(),
        10.0 / one_core_median / 200_000.0 * 1e6
    );
}

/// Real-time factor of 10 s of the chapter-5 microgrid (`ieee34_microgrid`: the DFIG, the PV and
/// the battery on the IEEE feeder, one controller per loop, all on this thread) islanded at 5 s,
/// with chapter 5's PI and type-2 controller sets, idle and beside one and two busy processes
/// (the median and range of `rounds` runs).
fn microgrid_real_time_factors(rounds: usize) {
    let system = System::load_named("ieee34_microgrid", Path::new(".")).unwrap();
    let text = "name: bench\nsystem: ieee34_microgrid\nduration_s: 10.0\nevents:\n  - {at_s: 5.0, breaker: utility, closed: false}\n";
    let scenario = Scenario::from_yaml_str(text, Path::new("bench")).unwrap();
    let sets: [(&str, [&str; 3]); 2] = [
        ("PI", ["ch5_dfig_pi.yaml", "ch5_pv_pi.yaml", "battery_pi.yaml"]),
        ("type-2", ["ch5_dfig_it2flc.yaml", "ch5_pv_it2flc.yaml", "battery_pi.yaml"]),
    ];
    let net_plant = Plant::new(system.units().unwrap(), 50e-6).unwrap();
    let net = net_plant.network();
    println!("ieee34_microgrid network ({} nodes): the solve {:.2} us", net.node_count(), solve_us(net));
    println!("ieee34_microgrid, 10 s at 50 us islanded at 5 s, one core: real-time factor, median of {rounds} (range)");
    println!("{:<12} {:>24} {:>24} {:>24}", "controllers", "idle", "one busy process", "two busy processes");
    let mut cells = vec![Vec::new(); sets.len()];
    for busy in 0..3 {
        let _load = BusyProcesses::start(busy);
        let mut walls = vec![Vec::with_capacity(rounds); sets.len()];
        for round in 0..rounds {
            for ((label, files), wall) in sets.iter().zip(&mut walls) {
                let mut cs: Vec<DqController> = files.iter().map(|f| controller(f)).collect();
                let mut loops: Vec<&mut dyn Controller> = cs.iter_mut().map(|c| c as &mut dyn Controller).collect();
                t2grid::profiling::take();
                let start = std::time::Instant::now();
                black_box(sim::run_loops(&system, &scenario, &mut loops, |_| {}).unwrap());
                wall.push(start.elapsed().as_secs_f64());
                let t = t2grid::profiling::take();
                if t.solve_s > 0.0 && round == 0 && busy == 0 {
                    print_stages(&format!("ieee34_microgrid with {label}"), &t);
                }
            }
        }
        for (wall, cell) in walls.iter_mut().zip(&mut cells) {
            wall.sort_by(f64::total_cmp);
            let (median, lo, hi) = (10.0 / wall[wall.len() / 2], 10.0 / wall[wall.len() - 1], 10.0 / wall[0]);
            cell.push(format!("{median:.1}x ({lo:.1}-{hi:.1})"));
        }
    }
    for ((label, _), cell) in sets.iter().zip(&cells) {
        println!("{label:<12} {:>24} {:>24} {:>24}", cell[0], cell[1], cell[2]);
    }
}

/// The hand-over of a sample to a controller on its own thread and back, with a PI (whose own
/// work is a few ns): what the own-thread placement pays per sample. It is the machine's
/// core-to-core round trip plus the mailbox's bookkeeping.
fn hand_over_round_trip() {
    use t2grid::sim::ControlLink;
    let mut c = controller("ch3_rt_pi.yaml");
    let samples = 200_000;
    let wall = sim::with_controller_thread(&mut c, false, |link| {
        link.initialize(Dq { d: 0.0, q: 0.0 })?;
        let start = std::time::Instant::now();
        for k in 0..samples {
            black_box(link.exchange(k, k as f64 * 1e-4, Dq { d: 1e-3, q: -1e-3 }, 1e-4)?);
        }
        Ok(start.elapsed().as_secs_f64())
    })
    .unwrap();
    println!("controller hand-over to its own thread and back (PI): {:.0} ns a sample", wall / samples as f64 * 1e9);
}

fn feeder_real_time_factor() {
    use t2grid::plant::feeder::emt::TapSettings;
    use t2grid::plant::feeder_plant::{FeederPlant, FeederPlantParams};
    let params = FeederPlantParams {
        script: "data/ieee34/opendss_34bus/Run_IEEE34Mod2.dss".into(),
        frequency_hz: 60.0,
        taps: TapSettings::default(),
        load_scale: 1.0,
        fault_bus: "890".into(),
        fault_r_ohm: 1e-3,
    };
    let mut p = FeederPlant::new(&params, 50e-6).unwrap();
    let steps = 40_000;
    let start = std::time::Instant::now();
    for _ in 0..steps {
        p.step().unwrap();
    }
    let wall = start.elapsed().as_secs_f64();
    println!(
        "ieee34 feeder alone, 2 s at 50 us: {wall:.3} s wall, {:.1}x faster than real time, {:.2} us per step ({} nodes), of which the solve {:.2} us",
        2.0 / wall,
        wall / steps as f64 * 1e6,
        p.network().node_count(),
        solve_us(p.network())
    );
    let system = System::load_named("ieee34_dfig", Path::new(".")).unwrap();
    let with_dfig = Plant::new(system.units().unwrap(), 50e-6).unwrap();
    let net = with_dfig.network();
    println!("ieee34_dfig network ({} nodes): the solve {:.2} us", net.node_count(), solve_us(net));
}

/// One solve of `net`'s matrix in its present switch state, factorized as the network does
/// [us]: the network solve's share of a step.
fn solve_us(net: &Network) -> f64 {
    let n = net.node_count();
    let factors = Factors::factorize(n, &net.conductance_matrix()).unwrap();
    let rhs: Vec<f64> = (0..n).map(|i| (0.37 * i as f64).sin()).collect();
    let mut x = vec![0.0; n];
    let reps = 20_000;
    let start = std::time::Instant::now();
    for _ in 0..reps {
        factors.solve(black_box(&rhs), &mut x);
        black_box(&mut x);
    }
    start.elapsed().as_secs_f64() / reps as f64 * 1e6
}

/// Per-step cost of a radial chain of `sections` coupled three-phase pi sections behind a
/// source, and of its solve alone [us]: how a network step grows with its nodes.
fn chain_step_us(sections: usize) -> (f64, f64) {
    use t2grid::plant::components::{Bank, CoupledRl, CoupledShunt, Resistor, ThreePhaseSource};
    use t2grid::plant::network::{NetworkBuilder, GROUND};
    let mut b = NetworkBuilder::new();
    let mut bus = b.bus3("0");
    b.add(ThreePhaseSource::new("src", bus, 24.9e3, 60.0, 0.0, 0.1, 1e-3).unwrap());
    let r = [0.3, 0.1, 0.1, 0.1, 0.3, 0.1, 0.1, 0.1, 0.3];
    let l = [2e-3, 0.8e-3, 0.7e-3, 0.8e-3, 2e-3, 0.8e-3, 0.7e-3, 0.8e-3, 2e-3];
    let c = [10e-9, -2e-9, -1e-9, -2e-9, 10e-9, -2e-9, -1e-9, -2e-9, 10e-9];
    // The lines and the shunts in one bank each, as the feeder has them.
    let (mut lines, mut shunts) = (Vec::new(), Vec::new());
    for k in 1..=sections {
        let next = b.bus3(&k.to_string());
        let ports = (0..3).map(|p| vec![(bus[p], 1.0), (next[p], -1.0)]).collect();
        lines.push(CoupledRl::new(format!("l{k}"), ports, &r, &l).unwrap());
        shunts.push(CoupledShunt::new(format!("c{k}"), &next, &c).unwrap());
        for (p, n) in next.iter().enumerate() {
            b.add(Resistor::new(format!("load{k}.{p}"), *n, GROUND, 2000.0).unwrap());
        }
        bus = next;
    }
    b.add(CoupledRl::bank(lines).unwrap());
    b.add(CoupledShunt::bank(shunts).unwrap());
    let mut net = b.build(50e-6).unwrap();
    let steps = 20_000;
    let start = std::time::Instant::now();
    for _ in 0..steps {
        net.step().unwrap();
    }
    (start.elapsed().as_secs_f64() / steps as f64 * 1e6, solve_us(&net))
}

/// Whether the printed figures named `name` were asked for: `cargo bench --bench plant -- NAME`
/// runs those whose name contains NAME (and the criterion figures NAME matches), no filter all.
fn selected(name: &str) -> bool {
    let filters: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    filters.is_empty() || filters.iter().any(|f| name.contains(f.as_str()))
}

fn plant(c: &mut Criterion) {
    if selected("smib") {
        real_time_factors("smib", &["ch3_rt_pi.yaml", "ch3_rt_t1flc.yaml", "ch3_rt_it2flc.yaml"], 7);
        hand_over_round_trip();
    }
    if selected("ieee34_dfig") {
        real_time_factors("ieee34_dfig", &["ch4_pi.yaml", "ch4_it2flc.yaml"], 3);
    }
    if selected("pv_smib") {
        real_time_factors("pv_smib", &["ch5_pv_pi.yaml", "ch5_pv_it2flc.yaml"], 3);
    }
    if selected("ieee34_microgrid") {
        microgrid_real_time_factors(3);
    }
    if selected("ieee34_feeder") {
        feeder_real_time_factor();
        for sections in [5, 10, 20, 40, 80] {
            let (step, solve) = chain_step_us(sections);
            println!("radial chain of {sections} pi sections ({} nodes): {step:.2} us per step, of which the solve {solve:.2} us", 3 * (sections + 1));
        }
    }
    let mut p = Plant::new(&PlantSpec::dfig_on_stiff_grid(DfigParams::default()), 50e-6).unwrap();
    let u = p.steady_command(0);
    p.set_command(0, u);
    c.bench_function("smib_plant_step_50us", |b| b.iter(|| p.step().unwrap()));
    let pv_system = System::load_named("pv_smib", Path::new(".")).unwrap();
    let mut pv = Plant::new(pv_system.units().unwrap(), 50e-6).unwrap();
    let u = pv.steady_command(0);
    pv.set_command(0, u);
    c.bench_function("pv_smib_plant_step_50us", |b| b.iter(|| pv.step().unwrap()));
    let battery_system = System::load_named("battery_island", Path::new(".")).unwrap();
    let mut battery = Plant::new(battery_system.units().unwrap(), 50e-6).unwrap();
    let u = battery.steady_command(0);
    battery.set_command(0, u);
    c.bench_function("battery_island_plant_step_50us", |b| b.iter(|| battery.step().unwrap()));
    let microgrid_system = System::load_named("ieee34_microgrid", Path::new(".")).unwrap();
    let mut microgrid = Plant::new(microgrid_system.units().unwrap(), 50e-6).unwrap();
    for l in 0..microgrid.loops().len() {
        let u = microgrid.steady_command(l);
        microgrid.set_command(l, u);
    }
    c.bench_function("ieee34_microgrid_plant_step_50us", |b| b.iter(|| microgrid.step().unwrap()));
    c.bench_function("pv_array_current_at_a_voltage", |b| {
        let array = pv_system.units().unwrap().pv().unwrap().array.at(800.0, 40.0);
        b.iter(|| black_box(array.current_a(black_box(900.0))))
    });
    let mut it2 = controller("ch3_rt_it2flc.yaml");
    c.bench_function("smib_rotor_errors_and_it2_sample", |b| {
        b.iter(|| {
            let e = p.errors(0);
            black_box(it2.step(Dq { d: e.d.clamp(-0.1, 0.1), q: e.q.clamp(-0.1, 0.1) }, 100e-6).unwrap())
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = plant
}
criterion_main!(benches);
