//! The unbalanced three-phase phasor power flow of a [`FeederCircuit`], solved as OpenDSS
//! solves it: the nodal admittance matrix with every load's rated admittance in it, and a
//! fixed-point iteration on the loads' compensation currents `(1 - scale(v)) Y_eq V`
//! (OpenDSS's "normal" current-injection solution). It gives the EMT network its initial
//! steady state and is checked against the OpenDSS solutions in tests/ieee34_powerflow.rs.

use super::circuit::{FeederCircuit, LoadPhase, NodeIx};
use crate::plant::network::{DenseInverse, Factors, LinearSolver};
use num_complex::Complex64 as Cplx;
use std::f64::consts::TAU;
use thiserror::Error;

/// Why the power flow has no solution.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PowerFlowError {
    /// The admittance matrix is singular.
    #[error("the feeder's admittance matrix is singular at node {0}: is every node connected to the source?")]
    Singular(String),
    /// No convergence.
    #[error("the power flow did not converge in {iterations} iterations (last change {change_pu:.3e} pu)")]
    NoConvergence {
        /// Iterations made.
        iterations: usize,
        /// Largest voltage change of the last iteration [pu].
        change_pu: f64,
    },
    /// A series element whose impedance matrix cannot be inverted.
    #[error("{0}: singular impedance matrix")]
    SingularBranch(String),
}

/// A solved power flow.
#[derive(Debug, Clone, PartialEq)]
pub struct PowerFlow {
    /// Node voltages [V rms phasors, line to ground].
    pub v: Vec<Cplx>,
    /// Iterations to converge.
    pub iterations: usize,
    /// Power the source delivers into its bus [VA].
    pub source_power_va: Cplx,
}

/// Invert a small complex matrix (row-major, `k x k`) through its real form
/// `[Re -Im; Im Re]`, whose inverse is `[A -B; B A]` with `A + jB` the complex inverse.
pub fn invert(k: usize, m: &[Cplx]) -> Option<Vec<Cplx>> {
    let n = 2 * k;
    let mut real = vec![0.0; n * n];
    for i in 0..k {
        for j in 0..k {
            let z = m[i * k + j];
            (real[i * n + j], real[i * n + k + j]) = (z.re, -z.im);
            (real[(k + i) * n + j], real[(k + i) * n + k + j]) = (z.im, z.re);
        }
    }
    let inv = DenseInverse::factorize(n, &real).ok()?;
    let r = inv.matrix();
    Some((0..k * k).map(|e| Cplx::new(r[(e / k) * n + e % k], r[(k + e / k) * n + e % k])).collect())
}

/// The load element's voltage `V_a - V_b`.
fn element_voltage(l: &LoadPhase, v: &[Cplx]) -> Cplx {
    v[l.a] - l.b.map_or(Cplx::default(), |b| v[b])
}

/// The nodal admittance matrix of every linear element and the loads' rated admittances.
struct Admittance {
    n: usize,
    y: Vec<Cplx>,
}

impl Admittance {
    fn add(&mut self, i: NodeIx, j: NodeIx, y: Cplx) {
        self.y[i * self.n + j] += y;
    }

    /// `y` between `a` and `b` (ground when `None`).
    fn between(&mut self, a: NodeIx, b: Option<NodeIx>, y: Cplx) {
        self.add(a, a, y);
        if let Some(b) = b {
            self.add(b, b, y);
            self.add(a, b, -y);
            self.add(b, a, -y);
        }
    }
}

/// Solve the power flow; `tolerance_pu` is the largest voltage change [pu] of the last iteration.
pub fn solve(circuit: &FeederCircuit, tolerance_pu: f64, max_iterations: usize) -> Result<PowerFlow, PowerFlowError> {
    solve_with(circuit, &[], tolerance_pu, max_iterations)
}

/// A constant-power injection into a node (a generator's phase) [VA, delivered into the node].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Injection {
    /// The node.
    pub node: NodeIx,
    /// Power delivered into it [VA].
    pub s_va: Cplx,
}

/// [`solve`] with constant-power injections (a DFIG's stator and converter at its bus).
pub fn solve_with(
    circuit: &FeederCircuit,
    injections: &[Injection],
    tolerance_pu: f64,
    max_iterations: usize,
) -> Result<PowerFlow, PowerFlowError> {
    let n = circuit.nodes.len();
    let w = TAU * circuit.frequency_hz;
    let mut y = Admittance { n, y: vec![Cplx::default(); n * n] };
    for b in &circuit.branches {
        let k = b.ports.len();
        let z: Vec<Cplx> = b.r_ohm.iter().zip(&b.l_h).map(|(r, l)| Cplx::new(*r, w * l)).collect();
        let yp = invert(k, &z).ok_or_else(|| PowerFlowError::SingularBranch(b.name.clone()))?;
        for (p, port_p) in b.ports.iter().enumerate() {
            for (q, port_q) in b.ports.iter().enumerate() {
                for &(i, ci) in port_p {
                    for &(j, cj) in port_q {
                        y.add(i, j, yp[p * k + q] * (ci * cj));
                    }
                }
            }
        }
    }
    for s in &circuit.shunts {
        let k = s.nodes.len();
        for (p, &i) in s.nodes.iter().enumerate() {
            for (q, &j) in s.nodes.iter().enumerate() {
                y.add(i, j, Cplx::new(0.0, w * s.c_f[p * k + q]));
            }
        }
    }
    let src = &circuit.source;
    let y_src = 1.0 / Cplx::new(src.r_ohm, w * src.l_h);
    let emf: Vec<Cplx> = (0..3).map(|p| src.emf_v * Cplx::from_polar(1.0, -(p as f64) * TAU / 3.0)).collect();
    for &i in &src.nodes {
        y.add(i, i, y_src);
    }
    for l in &circuit.loads {
        y.between(l.a, l.b, l.y_eq_s);
    }
    // Real form, node by node: unknowns (Re V_i, Im V_i) at 2i, 2i + 1, so that a bus's unknowns
    // are consecutive and mutually coupled and the network's own block LU factorizes it (a
    // radial feeder leaves no fill; dense LU where it would need pivoting between blocks).
    let m = 2 * n;
    let mut real = vec![0.0; m * m];
    for i in 0..n {
        for j in 0..n {
            let yij = y.y[i * n + j];
            real[2 * i * m + 2 * j] = yij.re;
            real[2 * i * m + 2 * j + 1] = -yij.im;
            real[(2 * i + 1) * m + 2 * j] = yij.im;
            real[(2 * i + 1) * m + 2 * j + 1] = yij.re;
        }
    }
    let lu = Factors::factorize(m, &real).map_err(|row| {
        let node = &circuit.nodes[row / 2];
        PowerFlowError::Singular(format!("{}.{}", node.bus, node.phase))
    })?;
    let mut v = vec![Cplx::default(); n];
    let (mut rhs, mut x) = (vec![0.0; m], vec![0.0; m]);
    let mut change = f64::INFINITY;
    for iteration in 1..=max_iterations {
        rhs.fill(0.0);
        for (&i, e) in src.nodes.iter().zip(&emf) {
            let inj = y_src * e;
            rhs[2 * i] += inj.re;
            rhs[2 * i + 1] += inj.im;
        }
        if iteration > 1 {
            for inj in injections {
                let i = (inj.s_va / v[inj.node]).conj();
                rhs[2 * inj.node] += i.re;
                rhs[2 * inj.node + 1] += i.im;
            }
            for l in &circuit.loads {
                let u = element_voltage(l, &v);
                let comp = l.y_eq_s * u * (1.0 - l.law.scale(u.norm() / l.v_base_v));
                rhs[2 * l.a] += comp.re;
                rhs[2 * l.a + 1] += comp.im;
                if let Some(b) = l.b {
                    rhs[2 * b] -= comp.re;
                    rhs[2 * b + 1] -= comp.im;
                }
            }
        }
        lu.solve(&rhs, &mut x);
        change = 0.0f64;
        for (i, vi) in v.iter_mut().enumerate() {
            let new = Cplx::new(x[2 * i], x[2 * i + 1]);
            change = change.max((new - *vi).norm() / circuit.v_base_ln_v[i]);
            *vi = new;
        }
        if change < tolerance_pu && iteration > 1 {
            let source_power_va =
                src.nodes.iter().zip(&emf).map(|(&i, e)| v[i] * ((e - v[i]) * y_src).conj()).sum::<Cplx>();
            return Ok(PowerFlow { v, iterations: iteration, source_power_va });
        }
    }
    Err(PowerFlowError::NoConvergence { iterations: max_iterations, change_pu: change })
}

/// The current each load phase draws from `a` to `b` at voltages `v` [A rms phasor].
pub fn load_current(l: &LoadPhase, v: &[Cplx]) -> Cplx {
    let u = element_voltage(l, v);
    l.y_eq_s * u * l.law.scale(u.norm() / l.v_base_v)
}

/// Move every regulator's tap until its compensated voltage is in its band, solving the power
/// flow after each round (OpenDSS's static control mode): the taps a feeder settles at before
/// a run. `step_pu` per tap, `max_tap` either way. Returns the last power flow.
pub fn settle_taps(
    circuit: &mut FeederCircuit,
    injections: &[Injection],
    step_pu: f64,
    max_tap: i32,
) -> Result<PowerFlow, PowerFlowError> {
    let w = TAU * circuit.frequency_hz;
    for _ in 0..100 {
        let pf = solve_with(circuit, injections, 1e-10, 200)?;
        let mut moved = false;
        for r in circuit.regulators.clone() {
            let t = &circuit.transformers[r.transformer];
            let b = &circuit.branches[t.branch];
            // The regulator's current into its output (port 0 of its leakage branch).
            let u: Cplx = b.ports[0].iter().map(|&(i, k)| pf.v[i] * k).sum();
            let z = Cplx::new(b.r_ohm[0], w * b.l_h[0]);
            let v_comp = r.compensated_v(pf.v[r.node], u / z);
            if r.direction(v_comp) == 0 {
                continue;
            }
            // Taps to the band centre, one tap being step_pu of the PT-secondary voltage.
            let tap = ((t.taps[1] - 1.0) / step_pu).round() as i32;
            let v_pt = (pf.v[r.node] / r.settings.pt_ratio).norm();
            let delta = ((r.settings.vreg_v - v_comp) / (step_pu * v_pt.max(1.0))).round() as i32;
            let new = (tap + delta.signum() * delta.abs().max(1)).clamp(-max_tap, max_tap);
            if new != tap {
                let t = &mut circuit.transformers[r.transformer];
                t.set_tap(new, step_pu);
                let ports = t.ports();
                let branch = t.branch;
                circuit.branches[branch].ports = ports;
                moved = true;
            }
        }
        if !moved {
            return Ok(pf);
        }
    }
    Err(PowerFlowError::NoConvergence { iterations: 100, change_pu: f64::NAN })
}
