//! The DFIG model against its per-phase equivalent circuit, solved independently here.

use std::f64::consts::TAU;
use t2grid::plant::components::{expj, Cplx, Dfig, DfigParams, DfigPu, ThreePhaseSource};
use t2grid::plant::network::NetworkBuilder;

const S_VA: f64 = 1.5e6 / 0.9;
const V_LL: f64 = 575.0;
const F_HZ: f64 = 60.0;

/// Phasor equivalent circuit (per phase, peak phasors, stator frequency):
/// `V_s = (R_s + jX_ls) I_s + jX_m (I_s + I_r)`, `V_r / s = (R_r / s + jX_lr) I_r + jX_m (I_s + I_r)`.
fn equivalent_circuit(p: &DfigParams, v_s: (f64, f64), v_r: (f64, f64), slip: f64) -> ((f64, f64), (f64, f64)) {
    type C = (f64, f64);
    let mul = |a: C, b: C| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let div = |a: C, b: C| {
        let d = b.0 * b.0 + b.1 * b.1;
        ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
    };
    let sub = |a: C, b: C| (a.0 - b.0, a.1 - b.1);
    let w = TAU * p.frequency_hz;
    let (xls, xlr, xm) = (w * p.lls_h, w * p.llr_h, w * p.lm_h);
    // Mesh equations: [zs + jxm, jxm; jxm, zr + jxm] [I_s; I_r] = [V_s; V_r / s].
    let a11 = (p.rs_ohm, xls + xm);
    let a12 = (0.0, xm);
    let a22 = (p.rr_ohm / slip, xlr + xm);
    let vr_s = (v_r.0 / slip, v_r.1 / slip);
    let det = sub(mul(a11, a22), mul(a12, a12));
    let i_s = div(sub(mul(v_s, a22), mul(a12, vr_s)), det);
    let i_r = div(sub(mul(a11, vr_s), mul(a12, v_s)), det);
    (i_s, i_r)
}

fn machine() -> DfigParams {
    DfigParams::from_pu(S_VA, V_LL, F_HZ, DfigPu::MATHWORKS_1_5MW)
}

/// From zero flux, a machine at 1.2 pu speed with a fixed rotor voltage settles on the
/// equivalent-circuit solution: stator and rotor currents, P, Q and torque within 0.5 %, and
/// mechanical power = electrical power + copper losses within 0.5 %.
#[test]
fn steady_state_matches_the_equivalent_circuit_and_balances_power() {
    let p = machine();
    let w_s = TAU * F_HZ;
    let w_r = 1.2 * w_s;
    let slip = (w_s - w_r) / w_s;
    let v_phase_peak = V_LL * (2.0f64 / 3.0).sqrt();
    // About 1.5 MW generated at unity stator power factor (found from the same circuit).
    let v_r = Cplx::new(-0.2 * v_phase_peak, -0.0686 * v_phase_peak);
    let mut b = NetworkBuilder::new();
    let bus = b.bus3("stator");
    let z = V_LL * V_LL / S_VA;
    b.add(ThreePhaseSource::new("grid", bus, V_LL, F_HZ, 0.0, 1e-5 * z, 1e-4 * z / w_s).unwrap());
    let mut dfig = Dfig::new("dfig", bus, p, w_r).unwrap();
    dfig.rotor_voltage = v_r;
    let h = b.add(dfig);
    let mut net = b.build(50e-6).unwrap();
    for _ in 0..(6.0 / 50e-6) as usize {
        net.step().unwrap();
    }
    let m = net.get(h);
    let v_s = m.stator_voltage();
    let (i_s, i_r) = equivalent_circuit(&p, (v_s.re, v_s.im), (v_r.re, v_r.im), slip);
    let rel = |a: Cplx, b: (f64, f64)| ((a.re - b.0).hypot(a.im - b.1)) / b.0.hypot(b.1);
    assert!(rel(m.stator_current(), i_s) < 5e-3, "stator current {:?} vs {i_s:?}", m.stator_current());
    assert!(rel(m.rotor_current(), i_r) < 5e-3, "rotor current {:?} vs {i_r:?}", m.rotor_current());
    // Powers from the circuit's phasors (motor convention: into the machine).
    let ps = 1.5 * (v_s.re * i_s.0 + v_s.im * i_s.1);
    let qs = 1.5 * (v_s.im * i_s.0 - v_s.re * i_s.1);
    let pr = 1.5 * (v_r.re * i_r.0 + v_r.im * i_r.1);
    let (mps, mqs) = m.stator_power();
    assert!((mps - ps).abs() < 5e-3 * ps.abs(), "P {mps} vs {ps}");
    assert!((mqs - qs).abs() < 5e-3 * qs.abs().max(0.1 * ps.abs()), "Q {mqs} vs {qs}");
    assert!(ps < -1.4e6 && ps > -1.6e6, "the operating point should generate about 1.5 MW: P_s = {ps} W");
    eprintln!("P_s {mps:.1} W (circuit {ps:.1}), Q_s {mqs:.1} var (circuit {qs:.1}), T {:.1} N m", m.torque_nm());
    // Power balance: P_mech (into the shaft, motor convention) = P_s + P_r - copper losses.
    let losses = 1.5 * (p.rs_ohm * (i_s.0 * i_s.0 + i_s.1 * i_s.1) + p.rr_ohm * (i_r.0 * i_r.0 + i_r.1 * i_r.1));
    let p_mech = ps + pr - losses;
    let w_mech = w_r / p.pole_pairs;
    let torque = m.torque_nm();
    assert!((torque * w_mech - p_mech).abs() < 5e-3 * p_mech.abs(), "T w = {} vs {p_mech}", torque * w_mech);
}

/// Started in the steady state, the machine stays there (no start-up transient).
#[test]
fn steady_state_start_has_no_transient() {
    let p = machine();
    let w_s = TAU * F_HZ;
    let mut b = NetworkBuilder::new();
    let bus = b.bus3("stator");
    let z = V_LL * V_LL / S_VA;
    b.add(ThreePhaseSource::new("grid", bus, V_LL, F_HZ, 0.0, 1e-5 * z, 1e-4 * z / w_s).unwrap());
    let mut dfig = Dfig::new("dfig", bus, p, 0.8 * w_s).unwrap();
    let v_phase_peak = V_LL * (2.0f64 / 3.0).sqrt();
    dfig.rotor_voltage = Cplx::new(0.01 * v_phase_peak, -0.18 * v_phase_peak);
    dfig.set_steady_state(Cplx::new(v_phase_peak, 0.0));
    let start = dfig.stator_current();
    let h = b.add(dfig);
    let mut net = b.build(50e-6).unwrap();
    let mut worst: f64 = 0.0;
    for _ in 0..4000 {
        net.step().unwrap();
        worst = worst.max((net.get(h).stator_current() - start).norm() / start.norm());
    }
    assert!(worst < 2e-3, "stator current moved by {worst} (relative)");
}

/// A three-phase short at the stator terminals with the rotor short-circuited, at constant
/// speed. Reference: the linear flux equations solved in closed form here (stationary frame,
/// `dpsi_s/dt = -R_s i_s`, `dpsi_r/dt = -R_r i_r + j w_r psi_r`, by the eigenvalues of the 2x2
/// system), whose two modes are the transient-inductance solution: a DC component decaying with
/// `tau_s' = sigma L_s / R_s` and a rotor-frequency component decaying with `tau_r' = sigma L_r / R_r`,
/// current `(psi_s0 e^(-t/tau_s') - k psi_r0 e^(j w_r t - t/tau_r')) / L'`. Tolerances: waveform within
/// 1 % of the peak over 150 ms; time constants of the modes within 5 % of the transient-inductance
/// values; the transient-inductance formula within 5 % of the peak.
#[test]
fn terminal_short_circuit_matches_the_transient_solution() {
    use t2grid::plant::components::{Fault, FaultKind};
    let p = machine();
    let w_s = TAU * F_HZ;
    let w_r = 0.99 * w_s;
    let z = V_LL * V_LL / S_VA;
    let mut b = NetworkBuilder::new();
    // Damped trapezoidal rule (alpha = 10): the grid and stator inductances alone meet at the
    // stator bus, where the plain rule would keep the start-up mismatch ringing.
    b.damp_inductors(10.0);
    let bus = b.bus3("stator");
    b.add(ThreePhaseSource::new("grid", bus, V_LL, F_HZ, 0.0, 0.01 * z, 0.1 * z / w_s).unwrap());
    let fault = ["a", "b", "c"].map(|p| b.switch(format!("fault.{p}"), false));
    b.add(Fault::new("fault", bus, FaultKind::ThreePhase, 1e-6, &fault).unwrap());
    let mut dfig = Dfig::new("dfig", bus, p, w_r).unwrap();
    let v_grid = Cplx::new(V_LL * (2.0f64 / 3.0).sqrt(), 0.0);
    dfig.set_steady_state(v_grid);
    let h = b.add(dfig);
    let dt = 20e-6;
    let mut net = b.build(dt).unwrap();
    for _ in 0..25_000 {
        net.step().unwrap();
    }
    // Fault instant: the fluxes in the stationary frame.
    let t0 = net.time_s();
    let rot = expj(w_s * t0);
    let psi_s0 = net.get(h).stator_flux() * rot;
    let psi_r0 = net.get(h).rotor_flux() * rot;
    fault.iter().for_each(|&s| net.set_switch(s, true));

    // Closed-form solution of d/dt [psi_s, psi_r] = A [psi_s, psi_r].
    let (ls, lr, lm) = (p.ls_h(), p.lr_h(), p.lm_h);
    let d = ls * lr - lm * lm;
    let a11 = Cplx::new(-p.rs_ohm * lr / d, 0.0);
    let a12 = Cplx::new(p.rs_ohm * lm / d, 0.0);
    let a21 = Cplx::new(p.rr_ohm * lm / d, 0.0);
    let a22 = Cplx::new(-p.rr_ohm * ls / d, w_r);
    let tr = a11 + a22;
    let det = a11 * a22 - a12 * a21;
    let disc = (tr * tr - det * 4.0).sqrt();
    let l1 = (tr + disc) * 0.5;
    let l2 = (tr - disc) * 0.5;
    // Eigenvectors (a12, l - a11); x(t) = c1 v1 e^(l1 t) + c2 v2 e^(l2 t).
    let v1 = (a12, l1 - a11);
    let v2 = (a12, l2 - a11);
    let m_det = v1.0 * v2.1 - v2.0 * v1.1;
    let c1 = (psi_s0 * v2.1 - v2.0 * psi_r0) / m_det;
    let c2 = (v1.0 * psi_r0 - psi_s0 * v1.1) / m_det;
    let cexp = |l: Cplx, t: f64| (l * t).exp();
    let analytic_is = |t: f64| {
        let e1 = cexp(l1, t);
        let e2 = cexp(l2, t);
        let ps = c1 * v1.0 * e1 + c2 * v2.0 * e2;
        let pr = c1 * v1.1 * e1 + c2 * v2.1 * e2;
        (ps * lr - pr * lm) / d
    };
    let mut worst: f64 = 0.0;
    let (mut peak_sim, mut peak_ref): (f64, f64) = (0.0, 0.0);
    let mut trace = Vec::new();
    for _ in 0..(0.15 / dt) as usize {
        net.step().unwrap();
        let t = net.time_s() - t0;
        let sim = net.get(h).stator_current_abc()[0];
        let reference = analytic_is(t).re;
        trace.push((t, sim));
        worst = worst.max((sim - reference).abs());
        peak_sim = peak_sim.max(sim.abs());
        peak_ref = peak_ref.max(reference.abs());
    }
    assert!(worst < 0.01 * peak_ref, "max deviation {worst} A, peak {peak_ref} A");
    assert!((peak_sim - peak_ref).abs() < 0.01 * peak_ref, "peak {peak_sim} vs {peak_ref}");
    // The modes are the transient-inductance solution's.
    let sigma = p.sigma();
    let tau_s = sigma * ls / p.rs_ohm;
    let tau_r = sigma * lr / p.rr_ohm;
    let (slow_dc, rotor_mode) = if l1.im.abs() < l2.im.abs() { (l1, l2) } else { (l2, l1) };
    assert!((-1.0 / slow_dc.re - tau_s).abs() < 0.05 * tau_s, "DC decay {} s vs tau_s' {tau_s} s", -1.0 / slow_dc.re);
    assert!(
        (-1.0 / rotor_mode.re - tau_r).abs() < 0.05 * tau_r,
        "rotor mode {} s vs tau_r' {tau_r} s",
        -1.0 / rotor_mode.re
    );
    assert!((rotor_mode.im - w_r).abs() < 0.02 * w_r);
    // The transient-inductance formula itself, i_s = (psi_s0 e^(-t/tau_s') - k psi_r0
    // e^(j w_r t - t/tau_r')) / L', follows the simulation within 5 % of the peak.
    let (l_transient, k) = (sigma * ls, lm / lr);
    let mut worst_formula: f64 = 0.0;
    for &(t, sim) in &trace {
        let formula = (psi_s0 * (-t / tau_s).exp() - psi_r0 * k * cexp(Cplx::new(-1.0 / tau_r, w_r), t)) / l_transient;
        worst_formula = worst_formula.max((formula.re - sim).abs());
    }
    assert!(
        worst_formula < 0.05 * peak_ref,
        "transient-inductance formula off by {worst_formula} A (peak {peak_ref} A)"
    );
}
