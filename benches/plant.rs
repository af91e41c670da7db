//! Plant benchmarks (issue 3 target: `smib`, 10 s at 50 us with the IT2 controller, at least
//! 100 times faster than real time in process). Prints the real-time factor of a 10 s run per
//! controller and placement (the median and range of runs taken in turn: this VM's host has slow
//! spells of up to 1.6x), the controller thread's hand-over cost, then criterion figures for one
//! step of each stage.
//!
//! The IEEE 34-bus feeder (issue 6 target: `ieee34_dfig` at 50 us at least 20 times faster than
//! real time): `ieee34_dfig` 10 s runs, the feeder alone, and how the cost of a network step
//! grows with its nodes (a radial chain of coupled three-phase pi sections).
//!
//! Run: `cargo bench --bench plant`; add `--features profiling` for the per-stage breakdown.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use std::path::Path;
use t2grid::control::{Controller, Dq, DqController};
use t2grid::params::ParamFile;
use t2grid::plant::dfig_plant::{DfigPlant, DfigPlantParams};
use t2grid::plant::network::{Factors, LinearSolver, Network};
use t2grid::scenario::Scenario;
use t2grid::sim::{self, ControllerPlacement, System};

fn controller(file: &str) -> DqController {
    let (_, map) = ParamFile::load(format!("params/controllers/{file}").as_ref()).unwrap().only_node().unwrap();
    DqController::from_params(map).unwrap()
}

/// Real-time factor of a 10 s run with a fault from 5 s to 5.08 s, per controller file and
/// placement, over `rounds` rounds that take every configuration in turn (so that a slow spell
/// of the host falls on all of them alike): the median and the range. The per-stage breakdown
/// with `--features profiling`, from the first round.
fn real_time_factors(system_name: &str, controllers: &[&str], rounds: usize) {
    let system = System::load_named(system_name, Path::new(".")).unwrap();
    let text = format!("name: bench\nsystem: {system_name}\nduration_s: 10.0\nevents:\n  - {{at_s: 5.0, fault: fault_3ph, on: true}}\n  - {{at_s: 5.08, fault: fault_3ph, on: false}}\n");
    let scenario = Scenario::from_yaml_str(&text, Path::new("bench")).unwrap();
    let placements = [ControllerPlacement::SameThread, ControllerPlacement::OwnThread];
    let configs: Vec<_> = controllers.iter().flat_map(|f| placements.map(|p| (*f, p))).collect();
    let mut walls = vec![Vec::with_capacity(rounds); configs.len()];
    for round in 0..rounds {
        for ((file, placement), wall) in configs.iter().zip(&mut walls) {
            let mut c = controller(file);
            t2grid::profiling::take();
            let start = std::time::Instant::now();
            let trace = sim::run_placed(&system, &scenario, &mut c, *placement, |_| {}).unwrap();
            wall.push(start.elapsed().as_secs_f64());
            black_box(trace);
            let t = t2grid::profiling::take();
            if t.solve_s > 0.0 && round == 0 && *placement == ControllerPlacement::SameThread {
                let us = |s: f64| s / 200_000.0 * 1e6;
                println!(
                    "{system_name} with {file}, per step [us]: stamp {:.3}, solve {:.3}, post-step (machine, branches) {:.3}, plant controls {:.3}, controller {:.3} (timer overhead included)",
                    us(t.stamp_s),
                    us(t.solve_s),
                    us(t.post_step_s),
                    us(t.plant_controls_s),
                    us(t.controller_s)
                );
            }
        }
    }
    for ((file, placement), wall) in configs.iter().zip(&mut walls) {
        wall.sort_by(f64::total_cmp);
        let (median, fastest, slowest) = (wall[wall.len() / 2], wall[0], wall[wall.len() - 1]);
        let where_ = match placement {
            ControllerPlacement::SameThread => "controller on the plant's thread",
            ControllerPlacement::OwnThread => "controller on its own thread",
        };
        println!(
            "{system_name} 10 s at 50 us with {file}, {where_}: {:.1}x faster than real time (median of {rounds}; {:.1}x-{:.1}x), {:.2} us per step",
            10.0 / median,
            10.0 / slowest,
            10.0 / fastest,
            median / 200_000.0 * 1e6
        );
    }
}

/// The hand-over of a sample to a controller on its own thread and back, with a PI (whose own
/// work is a few ns): what the own-thread placement pays per sample. It is the machine's
/// core-to-core round trip plus the mailbox's bookkeeping.
fn hand_over_round_trip() {
    use t2grid::sim::ControlLink;
    let mut c = controller("ch3_rt_pi.yaml");
    let samples = 200_000;
    let wall = sim::with_controller_thread(&mut c, |link| {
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
    let with_dfig = DfigPlant::new(system.dfig().unwrap().clone(), 50e-6).unwrap();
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

fn plant(c: &mut Criterion) {
    real_time_factors("smib", &["ch3_rt_pi.yaml", "ch3_rt_t1flc.yaml", "ch3_rt_it2flc.yaml"], 9);
    hand_over_round_trip();
    real_time_factors("ieee34_dfig", &["ch4_pi.yaml", "ch4_it2flc.yaml"], 3);
    feeder_real_time_factor();
    for sections in [5, 10, 20, 40, 80] {
        let (step, solve) = chain_step_us(sections);
        println!("radial chain of {sections} pi sections ({} nodes): {step:.2} us per step, of which the solve {solve:.2} us", 3 * (sections + 1));
    }
    let mut p = DfigPlant::new(DfigPlantParams::default(), 50e-6).unwrap();
    let u = p.steady_rotor_command();
    p.set_rotor_command(u);
    c.bench_function("smib_plant_step_50us", |b| b.iter(|| p.step().unwrap()));
    let mut it2 = controller("ch3_rt_it2flc.yaml");
    c.bench_function("smib_rotor_errors_and_it2_sample", |b| {
        b.iter(|| {
            let e = p.rotor_current_errors();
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
