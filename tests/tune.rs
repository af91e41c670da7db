//! The genetic algorithm (src/tune) on standard test functions with known optima, its
//! reproducibility, and `t2grid tune` lowering a detuned controller's ISE on the chapter-3 fault.

use std::process::Command;
use t2grid::tune::ga::{minimize, GaSettings};

fn sphere(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

/// Rastrigin: global minimum 0 at the origin among a lattice of local minima.
fn rastrigin(x: &[f64]) -> f64 {
    10.0 * x.len() as f64 + x.iter().map(|v| v * v - 10.0 * (std::f64::consts::TAU * v).cos()).sum::<f64>()
}

#[test]
fn finds_the_minimum_of_the_sphere() {
    let s = GaSettings { generations: 200, ..GaSettings::default() };
    let r = minimize(sphere, &[(-5.0, 5.0); 5], &s, |_| {}).unwrap();
    assert!(r.best_fitness < 1e-2, "{} at {:?}", r.best_fitness, r.best);
    assert!(r.best.iter().all(|x| x.abs() < 0.1), "{:?}", r.best);
    assert_eq!(r.history.len(), 201);
    assert!(r.history.windows(2).all(|w| w[1].best <= w[0].best), "elites keep the best");
}

#[test]
fn finds_the_global_minimum_of_rastrigin() {
    let s = GaSettings { population: 40, generations: 150, ..GaSettings::default() };
    let r = minimize(rastrigin, &[(-5.12, 5.12); 2], &s, |_| {}).unwrap();
    // The global basin: every other local minimum is at f >= 0.99, a unit away.
    assert!(r.best_fitness < 0.9, "{} at {:?}", r.best_fitness, r.best);
    assert!(r.best.iter().all(|x| x.abs() < 0.2), "{:?}", r.best);
}

#[test]
fn a_seed_gives_the_same_run() {
    let s = GaSettings { generations: 30, seed: 7, ..GaSettings::default() };
    let a = minimize(rastrigin, &[(-5.12, 5.12); 3], &s, |_| {}).unwrap();
    let b = minimize(rastrigin, &[(-5.12, 5.12); 3], &s, |_| {}).unwrap();
    assert_eq!(a, b);
    let c = minimize(rastrigin, &[(-5.12, 5.12); 3], &GaSettings { seed: 8, ..s }, |_| {}).unwrap();
    assert_ne!(a.best, c.best);
}

#[test]
fn a_diverging_evaluation_is_the_worst_fitness_not_a_crash() {
    let s = GaSettings { generations: 50, ..GaSettings::default() };
    // NaN on half of the box: the GA must still find the minimum on the other half.
    let f = |x: &[f64]| if x[0] < 0.0 { f64::NAN } else { (x[0] - 1.0).powi(2) };
    let r = minimize(f, &[(-3.0, 3.0)], &s, |_| {}).unwrap();
    assert!((r.best[0] - 1.0).abs() < 0.2, "{:?}", r.best);
}

fn t2grid(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_t2grid")).args(args).output().expect("run t2grid")
}

#[test]
fn tune_lowers_the_ise_of_a_detuned_flc_and_the_tuned_file_runs() {
    let dir = tempfile::tempdir().unwrap();
    // The chapter-3 type-2 FLC with its output gain raised from 51 to 150: the current loops
    // ring after the fault.
    let text = std::fs::read_to_string("params/controllers/ch3_rt_it2flc.yaml").unwrap();
    let detuned = text.replace("ku: 51.0", "ku: 150.0");
    assert_ne!(detuned, text);
    let controller = dir.path().join("detuned.yaml");
    std::fs::write(&controller, detuned).unwrap();
    let config = dir.path().join("tune.yaml");
    std::fs::write(
        &config,
        format!(
            "controller: {}\nscenario: ch3_three_phase_fault\nwindow_s: [1.15, 1.5]\ngenes:\n  - {{name: ku, min: 5.0, max: 80.0}}\n  - {{name: fls.u.PS.centre, min: 0.1, max: 0.5, mirror: fls.u.NS.centre}}\nga: {{population: 8, subpopulations: 2, generations: 5, seed: 3}}\n",
            controller.display()
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = t2grid(&["tune", config.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}{}", stdout, String::from_utf8_lossy(&o.stderr));
    let ise = |prefix: &str| -> f64 {
        let line = stdout.lines().find(|l| l.trim_start().starts_with(prefix)).unwrap_or_else(|| panic!("{stdout}"));
        line.split("ISE ").nth(1).unwrap().split_whitespace().next().unwrap().parse().unwrap()
    };
    let (before, after) = (ise("starting file:"), ise("tuned:"));
    assert!(after < 0.5 * before, "ISE {before} -> {after}\n{stdout}");
    let csv = std::fs::read_to_string(out.join("convergence.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6, "{csv}");
    assert!(out.join("convergence.png").exists());
    let tuned = out.join("tuned.yaml");
    let o = t2grid(&[
        "sim",
        "ch3_three_phase_fault",
        "--controller-file",
        tuned.to_str().unwrap(),
        "--no-bag",
        "--out",
        dir.path().join("sim").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A sweep split into two shards and merged gives the CSV of the whole sweep, byte for byte;
/// the plots are written.
#[test]
fn sharded_sweep_merges_into_the_whole() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("sweep.yaml");
    std::fs::write(
        &config,
        "scenario: ch3_three_phase_fault\nwindow_s: [1.15, 1.5]\ncontrollers: [pi, it2]\nsamples: {monte_carlo: 2, seed: 5}\nperturb:\n  - {name: machine.rs_pu, scale: [0.8, 1.2]}\n  - {name: grid.short_circuit_ratio, values: [10.0, 20.0]}\nfou_widths: [0.0, 0.08]\n",
    )
    .unwrap();
    let run = |args: &[&str]| {
        let o = t2grid(args);
        assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let p = |s: &str| dir.path().join(s).to_str().unwrap().to_string();
    let whole = run(&["sweep", config.to_str().unwrap(), "--out", &p("whole")]);
    assert!(whole.contains("6 runs in all"), "{whole}");
    for i in ["0/2", "1/2"] {
        run(&["sweep", config.to_str().unwrap(), "--shard", i, "--out", &p("parts")]);
    }
    run(&[
        "sweep-merge",
        &p("parts/sweep_shard_0_of_2.csv"),
        &p("parts/sweep_shard_1_of_2.csv"),
        "--out",
        &p("merged"),
    ]);
    let a = std::fs::read_to_string(dir.path().join("whole/sweep.csv")).unwrap();
    let b = std::fs::read_to_string(dir.path().join("merged/sweep.csv")).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.lines().count(), 7, "{a}");
    assert!(a.lines().next().unwrap().contains("machine.rs_pu,grid.short_circuit_ratio,ise"), "{a}");
    for png in ["whole/distributions.png", "whole/fou_width.png", "merged/fou_width.png"] {
        assert!(dir.path().join(png).exists(), "{png}");
    }
    // A parameter the system does not have is named.
    std::fs::write(
        &config,
        "scenario: ch3_three_phase_fault\nperturb:\n  - {name: machine.xx_pu, scale: [0.8, 1.2]}\n",
    )
    .unwrap();
    let o = t2grid(&["sweep", config.to_str().unwrap(), "--out", &p("bad")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("machine.xx_pu"), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The linearized inverter model as the fitness (the thesis's): the GA lowers the ISE of the
/// rotor-current step, never above the starting file's (it is in the first generation).
#[test]
fn tunes_on_the_linearized_rotor_current_loop() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("lin.yaml");
    std::fs::write(
        &config,
        "controller: params/controllers/ch3_rt_it2flc.yaml\nscenario: ch3_three_phase_fault\nfitness: {model: linear, step_pu: 0.2, duration_s: 0.2}\ngenes:\n  - {name: ku, min: 10.0, max: 120.0}\n  - {name: ke, min: 0.2, max: 1.0}\nga: {population: 10, subpopulations: 2, generations: 8, seed: 2}\n",
    )
    .unwrap();
    let c = t2grid::tune::TuneConfig::load(&config).unwrap();
    let start = c.ise(&c.start()).unwrap();
    let r = t2grid::tune::tune(&c, |_| {}).unwrap();
    assert!(r.best_fitness < start, "{start} -> {}", r.best_fitness);
    // A bad model is named.
    std::fs::write(&config, "controller: params/controllers/ch3_rt_it2flc.yaml\nscenario: ch3_three_phase_fault\nfitness: {model: cubic}\ngenes:\n  - {name: ku, min: 10.0, max: 120.0}\n").unwrap();
    let e = t2grid::tune::TuneConfig::load(&config).unwrap_err().to_string();
    assert!(e.contains("cubic") && e.contains("linear"), "{e}");
}
