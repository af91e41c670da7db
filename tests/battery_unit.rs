//! The battery unit at a point of common coupling (`battery_island`): floating while the
//! utility is connected; islanded, it forms the island's frequency and voltage, and their
//! steady deviations equal the droop slopes times the load (closed form) within 1 %, inside
//! IEEE 1547's continuous-operation ranges; its state of charge follows its DC current.

use std::path::Path;
use t2grid::scenario::Scenario;
use t2grid::sim::{self, System};

fn run(events: &str, duration_s: f64) -> t2grid::sim::Trace {
    let system = System::load_named("battery_island", Path::new(".")).unwrap();
    let text = format!("name: t\nsystem: battery_island\nduration_s: {duration_s}\nevents:\n{events}");
    let scenario = Scenario::from_yaml_str(&text, Path::new("t.yaml")).unwrap();
    let (_, map) =
        t2grid::params::ParamFile::load(Path::new("params/controllers/battery_pi.yaml")).unwrap().only_node().unwrap();
    let mut c = t2grid::control::DqController::from_params(map).unwrap();
    sim::run(&system, &scenario, &mut c, |_| {}).unwrap()
}

/// Column `name`'s mean over `[t0, t1]`.
fn mean(trace: &t2grid::sim::Trace, name: &str, [t0, t1]: [f64; 2]) -> f64 {
    let t: Vec<f64> = trace.column("t_s").unwrap().collect();
    let v: Vec<f64> = trace.column(name).unwrap().collect();
    let w: Vec<f64> = t.iter().zip(&v).filter(|(t, _)| **t >= t0 && **t <= t1).map(|(_, v)| *v).collect();
    w.iter().sum::<f64>() / w.len() as f64
}

/// The droop's closed form at the island's steady P and Q: `f = f0 (1 - m_f P)`,
/// `V = 1 - m_v Q` (set points 0, floating).
fn check_droop(trace: &t2grid::sim::Trace, window: [f64; 2]) -> (f64, f64) {
    let system = System::load_named("battery_island", Path::new(".")).unwrap();
    let b = system.units().unwrap().units[0].clone();
    let t2grid::plant::UnitParams::Battery(b) = b else { panic!("a battery") };
    let (p, q) = (mean(trace, "p_pu", window), mean(trace, "q_pu", window));
    let (f, v) = (mean(trace, "frequency_hz", window), mean(trace, "terminal_voltage_pu", window));
    let (df_expected, dv_expected) = (60.0 * b.droop_f_pu * p, b.droop_v_pu * q);
    assert!(((60.0 - f) - df_expected).abs() < 0.01 * df_expected, "df {} against m_f P f0 {df_expected}", 60.0 - f);
    assert!(((1.0 - v) - dv_expected).abs() < 0.01 * dv_expected, "dV {} against m_v Q {dv_expected}", 1.0 - v);
    (p, q)
}

#[test]
fn the_island_settles_on_its_droops() {
    let trace = run("  - {at_s: 0.5, breaker: utility, closed: false}\n", 2.5);
    // Connected: floating.
    assert!(mean(&trace, "p_pu", [0.1, 0.45]).abs() < 1e-3 && mean(&trace, "q_pu", [0.1, 0.45]).abs() < 1e-3);
    let (p, q) = check_droop(&trace, [1.5, 2.5]);
    // The island's load: 0.5 MW + 0.2 Mvar at 1 pu on 1 MVA, constant impedance, at the island's
    // voltage.
    let v = mean(&trace, "terminal_voltage_pu", [1.5, 2.5]);
    assert!((p - 0.5 * v * v).abs() < 0.02 && (q - 0.2 * v * v).abs() < 0.03, "P {p} Q {q} at {v} pu");
    // IEEE 1547 (2018) continuous operation from 0.2 s after the breaker opened.
    let t: Vec<f64> = trace.column("t_s").unwrap().collect();
    let f: Vec<f64> = trace.column("frequency_hz").unwrap().collect();
    let vt: Vec<f64> = trace.column("terminal_voltage_pu").unwrap().collect();
    for ((t, f), v) in t.iter().zip(&f).zip(&vt).filter(|((t, _), _)| **t > 0.7) {
        assert!((58.8..=61.2).contains(f) && (0.88..=1.10).contains(v), "t {t}: {f} Hz, {v} pu");
    }
}

#[test]
fn a_load_step_in_the_island_moves_down_the_droops() {
    let events =
        "  - {at_s: 0.5, breaker: utility, closed: false}\n  - {at_s: 2.0, breaker: step_load_breaker, closed: true}\n";
    let trace = run(events, 4.0);
    let before = check_droop(&trace, [1.5, 2.0]);
    let after = check_droop(&trace, [3.5, 4.0]);
    assert!(after.0 > before.0 + 0.15 && after.1 > before.1 + 0.07, "{before:?} -> {after:?}");
}

#[test]
fn the_state_of_charge_follows_the_dc_current() {
    let trace = run("  - {at_s: 0.2, breaker: utility, closed: false}\n", 3.0);
    let system = System::load_named("battery_island", Path::new(".")).unwrap();
    let t2grid::plant::UnitParams::Battery(b) = system.units().unwrap().units[0].clone() else { panic!() };
    let (t, a, soc): (Vec<f64>, Vec<f64>, Vec<f64>) = (
        trace.column("t_s").unwrap().collect(),
        trace.column("dc_a").unwrap().collect(),
        trace.column("soc").unwrap().collect(),
    );
    let dt = t[1] - t[0];
    let charge_ah: f64 = a.iter().map(|i| i * dt / 3600.0).sum();
    let drop = soc[0] - soc[soc.len() - 1];
    let expected = charge_ah / b.pack.capacity_ah();
    assert!(drop > 0.0 && (drop - expected).abs() < 0.01 * expected, "SOC drop {drop} against {expected}");
}
