//! Recording cost (target: recording every t2grid topic at the default telemetry rate
//! costs under 10 % of the run's wall time) and bag size per simulated second. Runs each
//! chapter-3 scenario in process with the type-2 controller, without a bag and into a bag,
//! alternating, and prints the best wall time of each over seven rounds (the least disturbed by
//! the machine, whose noise is larger than the effect).
//!
//! Run: `cargo bench --bench bag`.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;
use t2grid::control::DqController;
use t2grid::params::ParamFile;
use t2grid::ros::record::{run_in_process, RunBag};
use t2grid::scenario::Scenario;
use t2grid::sim::{self, ControllerPlacement::SameThread, System};

const ROUNDS: usize = 7;

fn controller() -> DqController {
    let (_, map) = ParamFile::load(Path::new("params/controllers/ch3_rt_it2flc.yaml")).unwrap().only_node().unwrap();
    DqController::from_params(map).unwrap()
}

fn main() {
    let root = Path::new(".");
    let dir = tempfile::tempdir().unwrap();
    let stop = AtomicBool::new(false);
    let (mut plain_total, mut bag_total) = (0.0, 0.0);
    for name in ["ch3_three_phase_fault", "ch3_slg_fault", "ch3_wind_step", "ch3_remote_sag", "ch3_load_loss"] {
        let (scenario, path) = Scenario::load(name, root).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let system = System::of_scenario(&scenario, root).unwrap();
        let (mut plain, mut bagged, mut bytes, mut messages) = (f64::INFINITY, f64::INFINITY, 0, 0);
        for round in 0..ROUNDS {
            let start = Instant::now();
            sim::run(&system, &scenario, &mut controller(), |_| {}).unwrap();
            plain = plain.min(start.elapsed().as_secs_f64());

            let bag_dir = dir.path().join(format!("{name}-{round}"));
            let start = Instant::now();
            let mut bag = RunBag::create(&bag_dir, &["dfig"], &["dfig/rsc"]).unwrap();
            run_in_process(&system, &scenario, &text, &mut [&mut controller()], SameThread, &mut bag, &stop, |_| {})
                .unwrap();
            let metadata = bag.finish().unwrap();
            bagged = bagged.min(start.elapsed().as_secs_f64());
            messages = metadata.topics.iter().map(|t| t.count).sum::<u64>();
            bytes = std::fs::read_dir(&bag_dir).unwrap().map(|e| e.unwrap().metadata().unwrap().len()).sum::<u64>();
        }
        plain_total += plain;
        bag_total += bagged;
        println!(
            "{name} ({:.1} s simulated): {plain:.3} s without a bag, {bagged:.3} s with ({:+.1} %); {messages} messages, {:.2} MB per simulated second",
            scenario.duration_s,
            (bagged / plain - 1.0) * 100.0,
            bytes as f64 / 1e6 / scenario.duration_s
        );
    }
    println!(
        "all five: {plain_total:.3} s without, {bag_total:.3} s with a bag: recording costs {:+.1} % of the run's wall time",
        (bag_total / plain_total - 1.0) * 100.0
    );
}
