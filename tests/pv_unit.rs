//! The PV unit on a stiff grid (`pv_smib`) against closed forms: it starts in its steady state,
//! its LCL filter rings at `(1 / 2 pi) sqrt((L1 + L2) / (L1 L2 Cf))` (as the trapezoidal rule
//! warps it), its inner current loop answers a step as the first-order lag it is designed to be,
//! and the power balances from the array through the DC link to the terminals.

use std::f64::consts::{PI, TAU};
use std::path::Path;
use t2grid::frames::Dq;
use t2grid::plant::components::{AveragedConverter, Capacitor, SeriesRl};
use t2grid::plant::network::{NetworkBuilder, GROUND};
use t2grid::plant::pv::unit::PvParams;
use t2grid::plant::unit::Bases;
use t2grid::plant::Plant;
use t2grid::sim::System;

const DT: f64 = 50e-6;

fn plant() -> Plant {
    let system = System::load_named("pv_smib", Path::new(".")).unwrap();
    Plant::new(system.units().unwrap(), DT).unwrap()
}

/// Step `p` for `steps`, the loop's command held at `command`; the measurements after each step.
fn hold(p: &mut Plant, command: Dq, steps: usize) -> Vec<t2grid::plant::pv::unit::PvMeasurements> {
    p.set_command(0, command);
    (0..steps)
        .map(|_| {
            p.step().unwrap();
            p.pv_measurements().unwrap()
        })
        .collect()
}

#[test]
fn the_unit_starts_in_its_steady_state_and_the_power_balances() {
    let mut p = plant();
    let steady = p.steady_command(0);
    let pv = p.pv().unwrap().params().clone();
    assert!((steady.d - pv.p_set_pu).abs() < 1e-9 && steady.q.abs() < 1e-12, "{steady:?}");
    let run = hold(&mut p, steady, 4000);
    for m in &run {
        assert!((m.p_pu - pv.p_set_pu).abs() < 1e-3 && m.q_pu.abs() < 1e-3, "{m:?}");
        assert!((m.terminal_voltage_pu - 1.0).abs() < 1e-3, "{m:?}");
    }
    // The array's power reaches the terminals less the filter's copper and damping losses.
    let m = run.last().unwrap();
    let i2 = (m.current.d.powi(2) + m.current.q.powi(2)).sqrt();
    let i_c = m.terminal_voltage_pu * pv.filter.cf_b_pu;
    let i1 = (i2 * i2 + i_c * i_c).sqrt();
    let losses = pv.filter.l2_r_pu * i2 * i2 + pv.filter.l1_r_pu * i1 * i1 + pv.filter.cf_damping_r_pu * i_c * i_c;
    assert!(
        (m.array_p_pu - (m.p_pu + losses)).abs() < 2e-4,
        "array {} terminals {} losses {losses}",
        m.array_p_pu,
        m.p_pu
    );
}

#[test]
fn the_current_loop_answers_a_step_as_a_first_order_lag() {
    // The loop controls the converter's current through L1 (the grid current is it less the
    // capacitor's): i1 / i1* = w_c / (s + w_c).
    let mut p = plant();
    let steady = p.steady_command(0);
    let pv = p.pv().unwrap().params().clone();
    hold(&mut p, steady, 2000);
    // A step of 0.2 pu of reactive current: no DC power needed.
    let step = 0.2;
    let run_start_q = p.pv_measurements().unwrap().converter_current.q;
    let run = hold(&mut p, Dq { d: steady.d, q: steady.q + step }, 2000);
    let tau = 1.0 / (TAU * pv.filter.current_loop_hz);
    for (k, m) in run.iter().enumerate() {
        let t = (k + 1) as f64 * DT;
        // The command applies from the step after it is set; the capacitor's voltage, which the
        // loop feeds forward, moves with the reactive current: a few percent off the lag.
        let expected = step * (1.0 - (-(t - DT).max(0.0) / tau).exp());
        let got = m.converter_current.q - run_start_q;
        assert!((got - expected).abs() < 0.07 * step, "t {t:.5}: {got:.4} against {expected:.4}");
    }
    let end = run.last().unwrap();
    assert!((end.current.q - (steady.q + step)).abs() < 1e-3, "{end:?}");
    assert!((end.q_pu - step * end.terminal_voltage_pu).abs() < 0.01, "Q {}", end.q_pu);
}

/// The filter as the unit builds it, between a converter and a stiff (zero-impedance) grid,
/// without its damping resistor: an EMF step rings at the LCL's resonance. The trapezoidal rule
/// warps a frequency `f` to `atan(pi f dt) / (pi dt)`.
#[test]
fn the_lcl_filter_rings_at_its_resonance() {
    let p = PvParams::default();
    let bases = Bases::new(p.rating_va, p.v_rms_ll_v, p.frequency_hz);
    let (w, z) = (bases.w, bases.z);
    let mut b = NetworkBuilder::new();
    let filter = b.bus3("filter");
    let mut cap = Vec::new();
    for (k, node) in filter.into_iter().enumerate() {
        cap.push(b.add(Capacitor::new(format!("cf.{k}"), node, GROUND, p.filter.cf_b_pu / (w * z)).unwrap()));
        b.add(SeriesRl::new(format!("l2.{k}"), node, GROUND, 0.0, p.filter.l2_x_pu * z / w).unwrap());
    }
    let vsc = b.add(AveragedConverter::new("vsc", filter, 0.0, p.filter.l1_x_pu * z / w).unwrap());
    let mut net = b.build(DT).unwrap();
    net.get_mut(vsc).set_emf([100.0, -50.0, -50.0]);
    let v: Vec<f64> = (0..4000)
        .map(|_| {
            net.step().unwrap();
            net.get(cap[0]).voltage()
        })
        .collect();
    // Around its mean (the inductive divider's share of the step), the voltage oscillates.
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let crossings: Vec<f64> = v
        .windows(2)
        .enumerate()
        .filter(|(_, w)| (w[0] - mean) * (w[1] - mean) < 0.0)
        .map(|(k, w)| (k as f64 + (mean - w[0]) / (w[1] - w[0])) * DT)
        .collect();
    let periods = (crossings.len() - 1) as f64 / 2.0;
    let measured_hz = periods / (crossings[crossings.len() - 1] - crossings[0]);
    let f0 = p.lcl_resonance_hz();
    let warped = (PI * f0 * DT).atan() / (PI * DT);
    assert!((f0 - 1587.0).abs() < 5.0, "closed form {f0} Hz");
    assert!((measured_hz - warped).abs() < 2e-3 * warped, "measured {measured_hz} Hz, expected {warped} Hz (f0 {f0})");
}
