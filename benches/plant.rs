//! Plant benchmarks (issue 3 target: `smib`, 10 s at 50 us with the IT2 controller, at least
//! 100 times faster than real time in process). Prints the real-time factor of a 10 s run per
//! controller, then criterion figures for one step of each stage.
//!
//! Run: `cargo bench --bench plant`; add `--features profiling` for the per-stage breakdown.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use std::path::Path;
use t2grid::control::{Controller, Dq, DqController};
use t2grid::params::ParamFile;
use t2grid::plant::dfig_plant::{DfigPlant, DfigPlantParams};
use t2grid::scenario::Scenario;
use t2grid::sim::{self, System};

fn controller(file: &str) -> DqController {
    let (_, map) = ParamFile::load(format!("params/controllers/{file}").as_ref()).unwrap().only_node().unwrap();
    DqController::from_params(map).unwrap()
}

fn real_time_factors() {
    let system = System::load_named("smib", Path::new(".")).unwrap();
    let text = "name: bench\nsystem: smib\nduration_s: 10.0\nevents:\n  - {at_s: 5.0, fault: fault_3ph, on: true}\n  - {at_s: 5.08, fault: fault_3ph, on: false}\n";
    let scenario = Scenario::from_yaml_str(text, Path::new("bench")).unwrap();
    for file in ["ch3_rt_pi.yaml", "ch3_rt_t1flc.yaml", "ch3_rt_it2flc.yaml"] {
        let mut c = controller(file);
        t2grid::profiling::take();
        let start = std::time::Instant::now();
        let trace = sim::run(&system, &scenario, &mut c, |_| {}).unwrap();
        let wall = start.elapsed().as_secs_f64();
        black_box(trace);
        println!(
            "smib 10 s at 50 us with {file}: {wall:.3} s wall, {:.1}x faster than real time, {:.2} us per step",
            10.0 / wall,
            wall / 200_000.0 * 1e6
        );
        let t = t2grid::profiling::take();
        if t.solve_s > 0.0 {
            let us = |s: f64| s / 200_000.0 * 1e6;
            println!(
                "  per step [us]: stamp {:.3}, solve {:.3}, post-step (machine, branches) {:.3}, plant controls {:.3}, controller {:.3} (timer overhead included)",
                us(t.stamp_s),
                us(t.solve_s),
                us(t.post_step_s),
                us(t.plant_controls_s),
                us(t.controller_s)
            );
        }
    }
}

fn plant(c: &mut Criterion) {
    real_time_factors();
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
