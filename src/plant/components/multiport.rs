//! Coupled multiport elements: a series R-L multiport (a line's coupled phase impedance, a
//! transformer's leakage behind its ideal ratio) and a coupled shunt capacitance to ground (a
//! line's charging). Up to three ports; matrices row-major.
//!
//! Series: port voltages `u = A v` (each port a weighted sum of node voltages), `u = R i + L di/dt`.
//! Trapezoidal: `i_n = G u_n + h_n`, `G = (R + 2L/dt)^-1`, `h_{n+1} = G (u_n + (2L/dt - R) i_n)`,
//! the matrix form of docs/models/emt_network.md eq. 3; the nodes see `A^T G A` and `-A^T h`.
//! The history is computed as `G u_n + (G (2L/dt - R)) i_n`, reusing the step's `G u_n`: two
//! 3x3 products a step instead of three.
//! Shunt: `i = C dv/dt`, `i_n = G v_n + h_n`, `G = 2C/dt`, `h_{n+1} = -(G v_n + i_n)`, one
//! product `G v_n` a step.

// Small dense matrices read clearer with indices.
#![allow(clippy::needless_range_loop)]

use super::any_component;
use crate::plant::error::{check, PlantError};
use crate::plant::network::{
    Component, DenseInverse, InitContext, LinearSolver, NodeId, Rhs, Solution, Stamper, StepContext, SwitchState,
};

/// Most ports of one element (three phases).
pub const MAX_PORTS: usize = 3;

type Mat = [f64; MAX_PORTS * MAX_PORTS];

/// Invert the leading `k x k` block of `m`; `None` if singular.
fn invert(k: usize, m: &Mat) -> Option<Mat> {
    let inv = DenseInverse::factorize(k, &m[..k * k]).ok()?;
    let mut out = [0.0; MAX_PORTS * MAX_PORTS];
    out[..k * k].copy_from_slice(inv.matrix());
    Some(out)
}

fn to_mat(k: usize, v: &[f64], name: &str, what: &str) -> Result<Mat, PlantError> {
    check((1..=MAX_PORTS).contains(&k) && v.len() == k * k, name, what, v.len() as f64, "a 1x1 to 3x3 matrix")?;
    let mut m = [0.0; MAX_PORTS * MAX_PORTS];
    m[..k * k].copy_from_slice(v);
    Ok(m)
}

#[inline(always)]
fn mat_vec(k: usize, m: &Mat, x: &[f64; MAX_PORTS]) -> [f64; MAX_PORTS] {
    // The two sizes of every feeder element, unrolled: this runs for every branch every step.
    match k {
        1 => [m[0] * x[0], 0.0, 0.0],
        3 => [
            m[0] * x[0] + m[1] * x[1] + m[2] * x[2],
            m[3] * x[0] + m[4] * x[1] + m[5] * x[2],
            m[6] * x[0] + m[7] * x[1] + m[8] * x[2],
        ],
        _ => {
            let mut y = [0.0; MAX_PORTS];
            for (r, yr) in y.iter_mut().enumerate().take(k) {
                *yr = (0..k).map(|c| m[r * k + c] * x[c]).sum();
            }
            y
        }
    }
}

fn flat_terms(ports: &[Vec<(NodeId, f64)>]) -> Vec<(usize, NodeId, f64)> {
    let mut terms = Vec::new();
    for (p, port) in ports.iter().enumerate() {
        terms.extend(port.iter().filter(|(n, _)| n.index().is_some()).map(|&(n, c)| (p, n, c)));
    }
    terms
}

/// A coupled series R-L multiport (see the module docs).
#[derive(Debug, Clone)]
pub struct CoupledRl {
    name: String,
    k: usize,
    ports: Vec<Vec<(NodeId, f64)>>,
    /// The ports' terms flattened for the step: (port, node, coefficient), ground left out.
    terms: Vec<(usize, NodeId, f64)>,
    r_ohm: Mat,
    l_h: Mat,
    g: Mat,
    /// `G (2L/dt - R)`: the history's factor on the current.
    g_k: Mat,
    /// Opted into the network's inductor damping ([`CoupledRl::damped`]).
    damped: bool,
    /// The damping conductance matrix `(dt / 2 alpha) L^-1` across the ports (0 without).
    g_damping: Mat,
    u: [f64; MAX_PORTS],
    i: [f64; MAX_PORTS],
    h: [f64; MAX_PORTS],
}

impl CoupledRl {
    /// Ports `ports` (each `sum c v`), resistance and inductance matrices (`k x k`, row-major),
    /// initially without current.
    pub fn new(
        name: impl Into<String>,
        ports: Vec<Vec<(NodeId, f64)>>,
        r_ohm: &[f64],
        l_h: &[f64],
    ) -> Result<Self, PlantError> {
        let name = name.into();
        let k = ports.len();
        let r_ohm = to_mat(k, r_ohm, &name, "r_ohm")?;
        let l_h = to_mat(k, l_h, &name, "l_h")?;
        check((0..k).all(|p| l_h[p * k + p] > 0.0), &name, "l_h", l_h[0], "positive self inductances [H]")?;
        let zero = [0.0; MAX_PORTS];
        Ok(Self {
            name,
            k,
            terms: flat_terms(&ports),
            ports,
            r_ohm,
            l_h,
            g: [0.0; 9],
            g_k: [0.0; 9],
            damped: false,
            g_damping: [0.0; 9],
            u: zero,
            i: zero,
            h: zero,
        })
    }

    /// Take the network's inductor damping (Dommel's parallel resistor, here the matrix
    /// `(dt / 2 alpha) L^-1` across the ports) when the network asks for it: for a branch at a
    /// node joined only by inductances (a machine's terminals). Lines in a feeder, whose nodes
    /// carry charging capacitance, stay undamped and exact.
    pub fn damped(mut self) -> Self {
        self.damped = true;
        self
    }

    /// Start at `t = 0` with port voltages `u_v` and port currents `i_a`.
    pub fn with_initial(mut self, u_v: &[f64], i_a: &[f64]) -> Self {
        self.u[..self.k].copy_from_slice(&u_v[..self.k]);
        self.i[..self.k].copy_from_slice(&i_a[..self.k]);
        self
    }

    /// Port currents after the last step [A] (from the positive-coefficient nodes of a port to
    /// its negative ones: for a transformer, into its low-voltage terminal).
    pub fn currents(&self) -> &[f64] {
        &self.i[..self.k]
    }

    /// New port coefficients (a tap change); the caller refactorizes the network. The history
    /// is kept: the tap change is a discontinuity of the circuit as it is of the device.
    pub fn set_ports(&mut self, ports: Vec<Vec<(NodeId, f64)>>) {
        debug_assert_eq!(ports.len(), self.k);
        self.terms = flat_terms(&ports);
        self.ports = ports;
    }

    /// The next step's history from this step's `G u` and current.
    fn history(&mut self, gu: &[f64; MAX_PORTS]) {
        let gki = mat_vec(self.k, &self.g_k, &self.i);
        for p in 0..self.k {
            self.h[p] = gu[p] + gki[p];
        }
    }
}

impl Component for CoupledRl {
    fn name(&self) -> &str {
        &self.name
    }
    fn init(&mut self, ctx: &InitContext) -> Result<(), PlantError> {
        let k = self.k;
        let (mut z, mut k_minus_r) = ([0.0; 9], [0.0; 9]);
        for e in 0..k * k {
            z[e] = self.r_ohm[e] + 2.0 * self.l_h[e] / ctx.dt_s;
            k_minus_r[e] = 2.0 * self.l_h[e] / ctx.dt_s - self.r_ohm[e];
        }
        if let (true, Some(alpha)) = (self.damped, ctx.inductor_damping) {
            let l_inv = invert(k, &self.l_h).ok_or_else(|| {
                crate::plant::error::check(false, &self.name, "l_h", self.l_h[0], "an invertible matrix").unwrap_err()
            })?;
            for e in 0..k * k {
                self.g_damping[e] = ctx.dt_s / (2.0 * alpha) * l_inv[e];
            }
        }
        self.g = invert(k, &z).ok_or_else(|| {
            crate::plant::error::check(false, &self.name, "r_ohm + 2 l_h / dt", z[0], "an invertible matrix")
                .unwrap_err()
        })?;
        for r in 0..k {
            for c in 0..k {
                self.g_k[r * k + c] = (0..k).map(|j| self.g[r * k + j] * k_minus_r[j * k + c]).sum();
            }
        }
        self.history(&mat_vec(k, &self.g, &self.u));
        Ok(())
    }
    fn stamp_matrix(&self, st: &mut Stamper<'_>, _: SwitchState) {
        let k = self.k;
        for (p, port_p) in self.ports.iter().enumerate() {
            for (q, port_q) in self.ports.iter().enumerate() {
                let g = self.g[p * k + q] + self.g_damping[p * k + q];
                for &(a, ca) in port_p {
                    for &(b, cb) in port_q {
                        st.entry(a, b, ca * g * cb);
                    }
                }
            }
        }
    }
    fn stamp_rhs(&mut self, rhs: &mut Rhs<'_>, _: &StepContext) {
        for &(p, node, c) in &self.terms {
            rhs.current(node, crate::plant::network::GROUND, c * self.h[p]);
        }
    }
    fn post_step(&mut self, sol: &Solution<'_>, _: &StepContext) {
        self.u = [0.0; MAX_PORTS];
        for &(p, node, c) in &self.terms {
            self.u[p] += c * sol.v(node);
        }
        let gu = mat_vec(self.k, &self.g, &self.u);
        for p in 0..self.k {
            self.i[p] = gu[p] + self.h[p];
        }
        self.history(&gu);
    }
    any_component!();
}

/// Coupled shunt capacitance from up to three nodes to ground.
#[derive(Debug, Clone)]
pub struct CoupledShunt {
    name: String,
    k: usize,
    nodes: [NodeId; MAX_PORTS],
    c_f: Mat,
    g: Mat,
    v: [f64; MAX_PORTS],
    i: [f64; MAX_PORTS],
    h: [f64; MAX_PORTS],
}

impl CoupledShunt {
    /// Capacitance matrix `c_f` (`k x k`, row-major) from `nodes` to ground, uncharged.
    pub fn new(name: impl Into<String>, nodes: &[NodeId], c_f: &[f64]) -> Result<Self, PlantError> {
        let name = name.into();
        let k = nodes.len();
        let c_f = to_mat(k, c_f, &name, "c_f")?;
        check((0..k).all(|p| c_f[p * k + p] > 0.0), &name, "c_f", c_f[0], "positive self capacitances [F]")?;
        let mut n = [crate::plant::network::GROUND; MAX_PORTS];
        n[..k].copy_from_slice(nodes);
        let zero = [0.0; MAX_PORTS];
        Ok(Self { name, k, nodes: n, c_f, g: [0.0; 9], v: zero, i: zero, h: zero })
    }

    /// Start at `t = 0` with node voltages `v_v` and currents `i_a` into the capacitance.
    pub fn with_initial(mut self, v_v: &[f64], i_a: &[f64]) -> Self {
        self.v[..self.k].copy_from_slice(&v_v[..self.k]);
        self.i[..self.k].copy_from_slice(&i_a[..self.k]);
        self
    }

    /// The next step's history from this step's `G v` and current.
    fn history(&mut self, gv: &[f64; MAX_PORTS]) {
        for p in 0..self.k {
            self.h[p] = -(gv[p] + self.i[p]);
        }
    }
}

impl Component for CoupledShunt {
    fn name(&self) -> &str {
        &self.name
    }
    fn init(&mut self, ctx: &InitContext) -> Result<(), PlantError> {
        for e in 0..self.k * self.k {
            self.g[e] = 2.0 * self.c_f[e] / ctx.dt_s;
        }
        self.history(&mat_vec(self.k, &self.g, &self.v));
        Ok(())
    }
    fn stamp_matrix(&self, st: &mut Stamper<'_>, _: SwitchState) {
        let k = self.k;
        for p in 0..k {
            for q in 0..k {
                st.entry(self.nodes[p], self.nodes[q], self.g[p * k + q]);
            }
        }
    }
    fn stamp_rhs(&mut self, rhs: &mut Rhs<'_>, _: &StepContext) {
        for p in 0..self.k {
            rhs.current(self.nodes[p], crate::plant::network::GROUND, self.h[p]);
        }
    }
    fn post_step(&mut self, sol: &Solution<'_>, _: &StepContext) {
        for p in 0..self.k {
            self.v[p] = sol.v(self.nodes[p]);
        }
        let gv = mat_vec(self.k, &self.g, &self.v);
        for p in 0..self.k {
            self.i[p] = gv[p] + self.h[p];
        }
        self.history(&gv);
    }
    any_component!();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::components::{Capacitor, SeriesRl, VoltageSource, Waveform};
    use crate::plant::network::{NetworkBuilder, GROUND};

    /// A one-port CoupledRl and CoupledShunt behave exactly as SeriesRl and Capacitor.
    #[test]
    fn one_port_matches_the_scalar_components() {
        let run = |coupled: bool| {
            let mut b = NetworkBuilder::new();
            let (n1, n2) = (b.node("1"), b.node("2"));
            let emf = Waveform::Cosine { amplitude_v: 100.0, frequency_hz: 60.0, phase_rad: 0.3 };
            b.add(VoltageSource::new("src", n1, GROUND, emf, 0.5, 1e-3).unwrap());
            if coupled {
                b.add(CoupledRl::new("rl", vec![vec![(n1, 1.0), (n2, -1.0)]], &[2.0], &[5e-3]).unwrap());
                b.add(CoupledShunt::new("c", &[n2], &[20e-6]).unwrap());
            } else {
                b.add(SeriesRl::new("rl", n1, n2, 2.0, 5e-3).unwrap());
                b.add(Capacitor::new("c", n2, GROUND, 20e-6).unwrap());
            }
            let mut net = b.build(50e-6).unwrap();
            (0..2000).map(|_| net.step().map(|_| net.voltage(n2)).unwrap()).collect::<Vec<_>>()
        };
        let (a, c) = (run(false), run(true));
        for (x, y) in a.iter().zip(&c) {
            assert!((x - y).abs() < 1e-9, "{x} vs {y}");
        }
    }

    #[test]
    fn inverts_a_coupled_matrix() {
        let m = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0];
        let inv = invert(3, &m).unwrap();
        for r in 0..3 {
            for c in 0..3 {
                let x: f64 = (0..3).map(|j| m[r * 3 + j] * inv[j * 3 + c]).sum();
                assert!((x - if r == c { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
    }
}
