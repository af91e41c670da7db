//! The EMT network engine against closed-form circuit transients.

use std::f64::consts::TAU;
use t2grid::plant::components::{
    Breaker, Capacitor, Fault, FaultKind, Resistor, SeriesRl, ThreePhaseSource, VoltageSource,
};
use t2grid::plant::network::{NetworkBuilder, GROUND};

/// RL step: a 100 V DC source behind 1 ohm into 9 ohm + 10 mH from rest.
/// Reference: i(t) = V / R (1 - e^(-t R / L)), R = 10 ohm, tau = 1 ms. The trapezoidal rule sees
/// a step at t = 0 as a step at dt / 2 (it averages the voltages at both ends of the first step),
/// so the reference is taken at t - dt / 2; then the error is O(dt^2): tolerance 0.05 % of 10 A.
#[test]
fn rl_step_matches_the_exponential() {
    let mut b = NetworkBuilder::new();
    let n1 = b.node("n1");
    b.add(VoltageSource::dc("src", n1, GROUND, 100.0, 1.0).unwrap());
    let rl = b.add(SeriesRl::new("rl", n1, GROUND, 9.0, 10e-3).unwrap());
    let mut net = b.build(50e-6).unwrap();
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        net.step().unwrap();
        let t = net.time_s();
        let exact = 10.0 * (1.0 - (-(t - 25e-6) * 10.0 / 10e-3).exp());
        worst = worst.max((net.get(rl).current() - exact).abs());
    }
    assert!(worst < 5e-3, "max error {worst} A of 10 A");
}

/// RLC ring-down: 100 uF charged to 100 V discharging through 2 ohm + 10 mH.
/// Reference: v(t) = V0 e^(-a t) (cos(wd t) + a / wd sin(wd t)), a = R / 2L, wd = sqrt(1/LC - a^2).
/// Trapezoidal at 10 us over 20 ms: tolerance 0.1 % of V0.
#[test]
fn rlc_ring_down_matches_the_damped_cosine() {
    let (r, l, c, v0) = (2.0, 10e-3, 100e-6, 100.0);
    let mut b = NetworkBuilder::new();
    let n1 = b.node("n1");
    let cap = b.add(Capacitor::new("c", n1, GROUND, c).unwrap().with_voltage(v0));
    b.add(SeriesRl::new("rl", n1, GROUND, r, l).unwrap().with_initial(0.0, v0));
    let mut net = b.build(10e-6).unwrap();
    let a = r / (2.0 * l);
    let wd = (1.0 / (l * c) - a * a).sqrt();
    let mut worst: f64 = 0.0;
    for _ in 0..2000 {
        net.step().unwrap();
        let t = net.time_s();
        let exact = v0 * (-a * t).exp() * ((wd * t).cos() + a / wd * (wd * t).sin());
        worst = worst.max((net.get(cap).voltage() - exact).abs());
    }
    assert!(worst < 0.1, "max error {worst} V of 100 V");
}

/// AC steady state of a three-phase source into a per-phase R-L load.
/// Reference: the phasor solution I = E / (Zs + Zload), peak and phase of phase a.
#[test]
fn three_phase_steady_state_matches_the_phasor_solution() {
    let (v_ll, f) = (400.0, 50.0);
    let (rs, ls, rl, ll) = (0.1, 1e-3, 5.0, 20e-3);
    let mut b = NetworkBuilder::new();
    let bus = b.bus3("bus");
    let src = b.add(ThreePhaseSource::new("grid", bus, v_ll, f, 0.0, rs, ls).unwrap());
    for (k, &n) in bus.iter().enumerate() {
        b.add(SeriesRl::new(format!("load{k}"), n, GROUND, rl, ll).unwrap());
    }
    let dt = 20e-6;
    let mut net = b.build(dt).unwrap();
    let w = TAU * f;
    let (zr, zx) = (rs + rl, w * (ls + ll));
    let peak = v_ll * (2.0f64 / 3.0).sqrt() / (zr * zr + zx * zx).sqrt();
    let lag = zx.atan2(zr);
    let steps_per_cycle = (1.0 / f / dt).round() as usize;
    for _ in 0..10 * steps_per_cycle {
        net.step().unwrap();
    }
    let mut worst: f64 = 0.0;
    for _ in 0..steps_per_cycle {
        net.step().unwrap();
        let t = net.time_s();
        let exact = peak * (w * t - lag).cos();
        worst = worst.max((net.get(src).currents()[0] - exact).abs());
    }
    assert!(worst < 1e-3 * peak, "max error {worst} A of {peak} A peak");
    // Balanced: the three currents sum to zero.
    let sum: f64 = net.get(src).currents().iter().sum();
    assert!(sum.abs() < 1e-9 * peak);
}

/// A three-phase fault at a load bus: the fault current against the phasor solution, and one
/// factorization per switch state however often the fault is applied and cleared.
#[test]
fn faults_switch_cached_factorizations_and_match_the_phasor_fault_current() {
    let (v_ll, f) = (690.0, 60.0);
    let (rs, ls, rf) = (0.01, 0.5e-3, 0.05);
    let mut b = NetworkBuilder::new();
    let grid = b.bus3("grid");
    let load = b.bus3("load");
    let src = b.add(ThreePhaseSource::new("grid", grid, v_ll, f, 0.3, rs, ls).unwrap());
    let breaker_sw = b.switch("line_breaker", true);
    b.add(Breaker::new("line_breaker", (0..3).map(|k| (grid[k], load[k])).collect(), breaker_sw, 1e-6, 1e6).unwrap());
    for (k, &n) in load.iter().enumerate() {
        b.add(Resistor::new(format!("load{k}"), n, GROUND, 2.0).unwrap());
    }
    let fault_sw = ["a", "b", "c"].map(|p| b.switch(format!("fault.{p}"), false));
    b.add(Fault::new("fault", load, FaultKind::ThreePhase, rf, &fault_sw).unwrap());
    let dt = 50e-6;
    let mut net = b.build(dt).unwrap();
    assert_eq!(net.factorizations(), 1);
    let w = TAU * f;
    // During the fault the load (2 ohm) is in parallel with the 0.05 ohm fault resistance.
    let rp = 1.0 / (1.0 / 2.0 + 1.0 / rf);
    let (zr, zx) = (rs + rp, w * ls);
    let fault_peak = v_ll * (2.0f64 / 3.0).sqrt() / (zr * zr + zx * zx).sqrt();
    for cycle in 0..3 {
        fault_sw.iter().for_each(|&s| net.set_switch(s, true));
        for _ in 0..2000 {
            net.step().unwrap();
        }
        let mut peak: f64 = 0.0;
        for _ in 0..300 {
            net.step().unwrap();
            peak = peak.max(net.get(src).currents()[0].abs());
        }
        assert!((peak - fault_peak).abs() < 2e-3 * fault_peak, "cycle {cycle}: {peak} vs {fault_peak}");
        fault_sw.iter().for_each(|&s| net.set_switch(s, false));
        for _ in 0..1000 {
            net.step().unwrap();
        }
    }
    assert_eq!(net.factorizations(), 2, "one factorization per switch state");
    // A single-line-to-ground fault is a third state.
    let mut b2 = NetworkBuilder::new();
    let bus = b2.bus3("bus");
    b2.add(ThreePhaseSource::new("grid", bus, v_ll, f, 0.0, rs, ls).unwrap());
    let sw = b2.switch("slg", true);
    b2.add(Fault::new("slg", bus, FaultKind::LineToGround(1), rf, &[sw]).unwrap());
    let mut net2 = b2.build(dt).unwrap();
    for _ in 0..2000 {
        net2.step().unwrap();
    }
    let mut peak: f64 = 0.0;
    for _ in 0..300 {
        net2.step().unwrap();
        peak = peak.max(net2.voltage(bus[1]).abs());
    }
    // Phase b divides between the source impedance and the fault resistance.
    let exact = v_ll * (2.0f64 / 3.0).sqrt() * rf / ((rs + rf).powi(2) + (w * ls).powi(2)).sqrt();
    assert!((peak - exact).abs() < 2e-3 * exact, "faulted phase b: {peak} V vs {exact} V");
    assert!(net2.voltage(bus[0]).abs() <= v_ll, "healthy phases keep their voltage");
}

#[test]
fn bad_networks_name_the_problem() {
    let mut b = NetworkBuilder::new();
    let n1 = b.node("n1");
    let floating = b.node("floating");
    b.add(VoltageSource::dc("src", n1, GROUND, 1.0, 1.0).unwrap());
    let _ = floating;
    let e = b.build(50e-6).err().unwrap();
    assert!(e.to_string().contains("singular at node 1"), "{e}");
    let e = SeriesRl::new("line", n1, GROUND, 1.0, -1e-3).unwrap_err();
    assert_eq!(e.to_string(), "component `line`: l_h = -0.001 is invalid; expected a positive inductance [H]");
    let e = NetworkBuilder::new().build(-1.0).err().unwrap();
    assert!(e.to_string().contains("dt_s"), "{e}");
}

/// A component whose injection blows up at t = 1 ms: the run stops with the time and the node.
struct Diverging {
    node: t2grid::plant::network::NodeId,
}

impl t2grid::plant::network::Component for Diverging {
    fn name(&self) -> &str {
        "diverging"
    }
    fn stamp_rhs(&mut self, rhs: &mut t2grid::plant::network::Rhs<'_>, ctx: &t2grid::plant::network::StepContext) {
        let i = if ctx.t_s > 1e-3 { f64::INFINITY } else { 1.0 };
        rhs.current(GROUND, self.node, i);
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }
}

#[test]
fn a_diverging_run_stops_with_the_time_and_the_variable() {
    let mut b = NetworkBuilder::new();
    let n1 = b.node("bus7");
    b.add(Resistor::new("r", n1, GROUND, 1.0).unwrap());
    b.add(Diverging { node: n1 });
    let mut net = b.build(50e-6).unwrap();
    let err = (0..100).find_map(|_| net.step().err()).expect("the run must stop");
    let text = err.to_string();
    assert!(text.contains("voltage of node bus7") && text.contains("at t = 0.00100"), "{text}");
}

/// A network with 200 switches (a microgrid's feeder, units and faults need more than 64): a
/// 100 V DC source behind 1 ohm feeding 200 breakers, each to its own 200 ohm to ground. The
/// bus voltage is the divider's, `100 R_p / (1 + R_p)` with `R_p = 200 / k` for `k` closed
/// breakers, whichever words of the switch state their switches sit in.
#[test]
fn switch_states_hold_more_than_64_switches() {
    let mut b = NetworkBuilder::new();
    let bus = b.node("bus");
    b.add(VoltageSource::dc("src", bus, GROUND, 100.0, 1.0).unwrap());
    let mut switches = Vec::new();
    for k in 0..200 {
        let sw = b.switch(format!("brk{k}"), k % 2 == 0);
        let load = b.node(format!("load{k}"));
        b.add(Breaker::new(format!("brk{k}"), vec![(bus, load)], sw, 1e-6, 1e9).unwrap());
        b.add(Resistor::new(format!("r{k}"), load, GROUND, 200.0).unwrap());
        switches.push(sw);
    }
    let mut net = b.build(50e-6).unwrap();
    let divider = |closed: f64| {
        let r_p = 200.0 / closed;
        100.0 * r_p / (1.0 + r_p)
    };
    let check = |net: &mut t2grid::plant::network::Network, closed: f64| {
        net.step().unwrap();
        let v = net.voltage(bus);
        assert!((v - divider(closed)).abs() < 1e-3, "{closed} closed: {v} V, expected {}", divider(closed));
    };
    check(&mut net, 100.0);
    for &k in &[199, 131, 65, 63, 1] {
        net.set_switch(switches[k], true);
    }
    check(&mut net, 105.0);
    for k in (0..200).step_by(2) {
        net.set_switch(switches[k], false);
    }
    check(&mut net, 5.0);
    assert_eq!(net.switch_id("brk199").unwrap(), switches[199]);
    let mut too_many = NetworkBuilder::new();
    let n = too_many.node("n");
    too_many.add(Resistor::new("r", n, GROUND, 1.0).unwrap());
    for k in 0..300 {
        too_many.switch(format!("s{k}"), true);
    }
    let Err(err) = too_many.build(50e-6) else { panic!("300 switches were accepted") };
    let err = err.to_string();
    assert!(err.contains("too many switches: 300 (at most 256)"), "{err}");
}
