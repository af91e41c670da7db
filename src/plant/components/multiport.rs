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
//!
//! Each component is a bank of elements stepped together ([`Bank`]): a feeder's
//! lines are one component, one virtual call a stage. An element that is three phases on
//! consecutive nodes (a three-phase line: port `p` from node `x + p` to node `y + p`; a bus's
//! charging) goes on the bus path: its matrices are kept as columns of four lanes (the phases
//! and a zero, [`crate::plant::lanes`]), its voltages read and its history currents written as
//! three consecutive values, with no index per terminal. The other elements (laterals of one or
//! two phases, transformers with ratio coefficients) are stored lane-major, [`LANES`] elements
//! of one port count side by side, so that their products run as straight loops over the
//! lanes; only gathering their port voltages (a port at a time, from its first two terminals)
//! and scattering their history currents (terminal by terminal) are indexed. Both paths run
//! four lanes wide on a CPU with AVX2 (detected at run time; no FMA, so the same roundings),
//! and both form an element's sums in the same order: a bank steps each element as it would
//! alone (tested), stamping the bus path's elements first, then the lanes'.

// Small dense matrices read clearer with indices.
#![allow(clippy::needless_range_loop)]

use super::any_component;
use crate::plant::error::{check, PlantError};
use crate::plant::lanes::{add, cols, mul, of_bus, sub, Cols};
use crate::plant::network::{
    Component, DenseInverse, InitContext, LinearSolver, NodeId, Rhs, Solution, Stamper, StepContext, SwitchState,
    GROUND,
};

/// Most ports of one element (three phases).
pub const MAX_PORTS: usize = 3;

/// Elements side by side in the lane-major state.
const LANES: usize = 4;

type Mat = [f64; MAX_PORTS * MAX_PORTS];

/// One entry of [`LANES`] elements.
type Lanes = [f64; LANES];

/// `y = m x` in every lane, for elements of `K` ports (the rest of `y` zero): each row summed
/// in port order, as the sum over three padded ports would be.
#[inline(always)]
fn mat_lanes<const K: usize>(m: &[Lanes; 9], x: &[Lanes; MAX_PORTS]) -> [Lanes; MAX_PORTS] {
    let mut y = [[0.0; LANES]; MAX_PORTS];
    for p in 0..K {
        for l in 0..LANES {
            y[p][l] = m[p * 3][l] * x[0][l];
            for q in 1..K {
                y[p][l] += m[p * 3 + q][l] * x[q][l];
            }
        }
    }
    y
}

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

/// The `k x k` matrix `m`, padded to 3x3 with zeros ([`padded`]), into lane `lane` of `out`.
fn set_lane(out: &mut [Lanes; 9], lane: usize, k: usize, m: &Mat) {
    for (entry, x) in out.iter_mut().zip(padded(k, m)) {
        entry[lane] = x;
    }
}

/// Element `e`'s chunk and lane.
fn lane(e: usize) -> (usize, usize) {
    (e / LANES, e % LANES)
}

/// One terminal of a bank's element: a port's node (not ground: its matrix index) and its
/// coefficient, and the port's place in the flattened lane-major port vectors ([`slot`]).
#[derive(Debug, Clone, Copy)]
struct Terminal {
    slot: usize,
    node: usize,
    c: f64,
}

/// The place of `element`'s port `port` in a bank's port vectors (`Vec<[Lanes; 3]>`, one entry
/// a chunk) flattened.
fn slot(element: usize, port: usize) -> usize {
    let (c, l) = lane(element);
    (c * MAX_PORTS + port) * LANES + l
}

/// What a bank keeps of each of its elements besides their step state.
trait Element {
    /// Where the bus path reads and writes the element: the first node of each group of three.
    type Bus: Copy;
    /// Number of ports (1 to 3).
    fn port_count(&self) -> usize;
    /// The element's terminals as element `index` of a bank's lanes, port after port.
    fn terminals(&self, index: usize) -> Vec<Terminal>;
    /// Its nodes when the bus path can step it: three phases on consecutive nodes, unit
    /// coefficients.
    fn bus(&self) -> Option<Self::Bus>;
    /// Its initial port voltages and port currents.
    fn initial(&mut self) -> (&mut [f64; MAX_PORTS], &mut [f64; MAX_PORTS]);
}

/// The first of three consecutive matrix indices, when `nodes` are that.
fn consecutive(nodes: impl IntoIterator<Item = NodeId>) -> Option<usize> {
    let index: Vec<usize> = nodes.into_iter().map(|n| n.index()).collect::<Option<_>>()?;
    (index.len() == MAX_PORTS && index.iter().enumerate().all(|(p, &i)| i == index[0] + p)).then(|| index[0])
}

/// Where a bank steps one of its elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Place {
    /// The bus path: entry `k`, one element a vector of its three phases.
    Bus(usize),
    /// The lanes: position `k` of the lane-major state (chunk `k / LANES`, lane `k % LANES`),
    /// [`LANES`] elements a vector.
    Lanes(usize),
}

/// A bank's elements, where each is stepped, and the terminals of those in the lanes.
#[derive(Debug, Clone)]
struct Elements<E> {
    list: Vec<E>,
    place: Vec<Place>,
    terminals: Vec<Terminal>,
    /// The port count of the elements of each chunk of the lanes.
    chunk_ports: Vec<usize>,
}

impl<E: Element> Elements<E> {
    fn one(element: E) -> Self {
        Self { list: vec![element], place: Vec::new(), terminals: Vec::new(), chunk_ports: Vec::new() }
    }

    fn append(&mut self, other: Self) -> usize {
        let first = self.list.len();
        self.list.extend(other.list);
        first
    }

    /// The last element starts at `t = 0` with port voltages `u_v` and port currents `i_a`.
    fn set_initial(&mut self, u_v: &[f64], i_a: &[f64]) {
        if let Some(e) = self.list.last_mut() {
            let k = e.port_count();
            let (u, i) = e.initial();
            u[..k].copy_from_slice(&u_v[..k]);
            i[..k].copy_from_slice(&i_a[..k]);
        }
    }

    /// Place every element (on the bus path where it can go, in the lanes otherwise, chunks of
    /// one port count, fewest ports first) and trace the lanes' terminals; returns the bus
    /// path's elements and nodes, in order.
    fn arrange(&mut self) -> Vec<(usize, E::Bus)> {
        let mut bus = Vec::new();
        let mut place: Vec<Option<Place>> = self.list.iter().map(|_| None).collect();
        for (e, el) in self.list.iter().enumerate() {
            if let Some(nodes) = el.bus() {
                place[e] = Some(Place::Bus(bus.len()));
                bus.push((e, nodes));
            }
        }
        (self.terminals, self.chunk_ports) = (Vec::new(), Vec::new());
        let mut next = 0;
        for k in 1..=MAX_PORTS {
            let start = next;
            for (el, place) in self.list.iter().zip(&mut place) {
                if place.is_none() && el.port_count() == k {
                    *place = Some(Place::Lanes(next));
                    self.terminals.extend(el.terminals(next));
                    next += 1;
                }
            }
            next = next.next_multiple_of(LANES);
            self.chunk_ports.extend(std::iter::repeat_n(k, (next - start) / LANES));
        }
        self.place = place.into_iter().flatten().collect();
        bus
    }

    /// The elements in the order the bank stamps them: the bus path's, then the lanes' (after
    /// [`Elements::arrange`]; for the matrix stamp, once a switch state).
    fn in_order(&self) -> impl Iterator<Item = &E> {
        let mut order: Vec<usize> = (0..self.list.len()).collect();
        order.sort_by_key(|&e| match self.place[e] {
            Place::Bus(k) => (0, k),
            Place::Lanes(k) => (1, k),
        });
        order.into_iter().map(|e| &self.list[e])
    }

    /// Chunks of [`LANES`] elements in the lanes.
    fn chunks(&self) -> usize {
        self.chunk_ports.len()
    }
}

/// The `k x k` row-major matrix `m` padded to 3x3.
fn padded(k: usize, m: &Mat) -> Mat {
    std::array::from_fn(|x| if x / 3 < k && x % 3 < k { m[x / 3 * k + x % 3] } else { 0.0 })
}

/// A component of elements that can be gathered into one bank ([`CoupledRl`], [`CoupledShunt`]):
/// a feeder's lines are one component, stepped together.
pub trait Bank: Sized {
    /// Append the elements of `other` (before the network is built); returns the index of its
    /// first element in this bank.
    fn push(&mut self, other: Self) -> usize;

    /// All the elements of `banks`, in order, in one bank (`None` when there are none).
    fn bank(banks: impl IntoIterator<Item = Self>) -> Option<Self> {
        banks.into_iter().reduce(|mut bank, more| {
            bank.push(more);
            bank
        })
    }
}

/// One series element: its description and the matrices the step does not read.
#[derive(Debug, Clone)]
struct RlElement {
    name: String,
    k: usize,
    ports: Vec<Vec<(NodeId, f64)>>,
    r_ohm: Mat,
    l_h: Mat,
    g: Mat,
    /// `G (2L/dt - R)`: the history's factor on the current.
    g_k: Mat,
    /// Opted into the network's inductor damping ([`CoupledRl::damped`]).
    damped: bool,
    /// The damping conductance matrix `(dt / 2 alpha) L^-1` across the ports (0 without).
    g_damping: Mat,
    initial_u: [f64; MAX_PORTS],
    initial_i: [f64; MAX_PORTS],
}

/// The step state of [`LANES`] series elements (their port voltages and history currents, which
/// the terminals read and write, are kept apart in [`CoupledRl`]).
#[derive(Debug, Clone, Default)]
struct RlChunk {
    /// The port count of the chunk's elements.
    ports: usize,
    g: [Lanes; 9],
    g_k: [Lanes; 9],
    i: [Lanes; MAX_PORTS],
}

/// A series element on the bus path: port `p` from node `x + p` to node `y + p`.
#[derive(Debug, Clone)]
struct BusRl {
    x: usize,
    y: usize,
    g: Cols,
    g_k: Cols,
    i: Lanes,
    h: Lanes,
}

/// A port voltage from its first two terminals, `ca v[a] + cb v[b]` (a port with one terminal:
/// `cb = 0`, `b = a`): one store a port instead of a read-modify-write a terminal.
#[derive(Debug, Clone, Copy)]
struct PortPair {
    slot: usize,
    a: usize,
    ca: f64,
    b: usize,
    cb: f64,
}

/// The ports' first two terminals as pairs, and the terminals beyond (added after, in order:
/// the sums of adding one terminal after another).
fn port_pairs(terminals: &[Terminal]) -> (Vec<PortPair>, Vec<Terminal>) {
    let (mut pairs, mut extra) = (Vec::<PortPair>::new(), Vec::new());
    for (k, t) in terminals.iter().enumerate() {
        let first = k == 0 || terminals[k - 1].slot != t.slot;
        let second = !first && (k < 2 || terminals[k - 2].slot != t.slot);
        match pairs.last_mut() {
            _ if first => pairs.push(PortPair { slot: t.slot, a: t.node, ca: t.c, b: t.node, cb: 0.0 }),
            Some(p) if second => (p.b, p.cb) = (t.node, t.c),
            _ => extra.push(*t),
        }
    }
    (pairs, extra)
}

/// A bank of coupled series R-L multiports (see the module docs).
#[derive(Debug, Clone)]
pub struct CoupledRl {
    name: String,
    elements: Elements<RlElement>,
    bus: Vec<BusRl>,
    /// The lanes' port voltages ([`port_pairs`]), derived from their terminals by `arrange`.
    pairs: Vec<PortPair>,
    extra: Vec<Terminal>,
    chunks: Vec<RlChunk>,
    /// The lanes' port voltages and history currents, a chunk an entry.
    u: Vec<[Lanes; MAX_PORTS]>,
    h: Vec<[Lanes; MAX_PORTS]>,
}

impl Element for RlElement {
    type Bus = [usize; 2];
    fn port_count(&self) -> usize {
        self.k
    }
    fn terminals(&self, index: usize) -> Vec<Terminal> {
        let port_terms = self.ports.iter().enumerate().flat_map(|(port, terms)| {
            terms
                .iter()
                .filter_map(move |&(node, c)| Some(Terminal { slot: slot(index, port), node: node.index()?, c }))
        });
        port_terms.collect()
    }
    /// Three ports, each `v[x + p] - v[y + p]`.
    fn bus(&self) -> Option<[usize; 2]> {
        let unit = self.ports.iter().all(|p| matches!(p[..], [(_, 1.0), (_, -1.0)]));
        if !unit {
            return None;
        }
        Some([consecutive(self.ports.iter().map(|p| p[0].0))?, consecutive(self.ports.iter().map(|p| p[1].0))?])
    }
    fn initial(&mut self) -> (&mut [f64; MAX_PORTS], &mut [f64; MAX_PORTS]) {
        (&mut self.initial_u, &mut self.initial_i)
    }
}

impl CoupledRl {
    /// A bank of one element: ports `ports` (each `sum c v`), resistance and inductance matrices
    /// (`k x k`, row-major), initially without current.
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
        let element = RlElement {
            name: name.clone(),
            k,
            ports,
            r_ohm,
            l_h,
            g: [0.0; 9],
            g_k: [0.0; 9],
            damped: false,
            g_damping: [0.0; 9],
            initial_u: zero,
            initial_i: zero,
        };
        Ok(Self {
            name,
            elements: Elements::one(element),
            bus: Vec::new(),
            pairs: Vec::new(),
            extra: Vec::new(),
            chunks: Vec::new(),
            u: Vec::new(),
            h: Vec::new(),
        })
    }

    /// The last element takes the network's inductor damping (Dommel's parallel resistor, here
    /// the matrix `(dt / 2 alpha) L^-1` across the ports) when the network asks for it: for a
    /// branch at a node joined only by inductances (a machine's terminals). Lines in a feeder,
    /// whose nodes carry charging capacitance, stay undamped and exact.
    pub fn damped(mut self) -> Self {
        if let Some(e) = self.elements.list.last_mut() {
            e.damped = true;
        }
        self
    }

    /// The last element starts at `t = 0` with port voltages `u_v` and port currents `i_a`.
    pub fn with_initial(mut self, u_v: &[f64], i_a: &[f64]) -> Self {
        self.elements.set_initial(u_v, i_a);
        self
    }

    /// Port currents and history currents of `element`.
    fn state(&self, element: usize) -> ([f64; MAX_PORTS], [f64; MAX_PORTS]) {
        let h = match self.elements.place[element] {
            Place::Bus(k) => std::array::from_fn(|p| self.bus[k].h[p]),
            Place::Lanes(k) => {
                let (c, l) = lane(k);
                self.h[c].map(|port| port[l])
            }
        };
        (self.currents(element), h)
    }

    /// Place the elements ([`Elements::arrange`]) with their currents and histories `state`.
    fn lay_out(&mut self, state: &[([f64; MAX_PORTS], [f64; MAX_PORTS])]) {
        let bus = self.elements.arrange();
        (self.pairs, self.extra) = port_pairs(&self.elements.terminals);
        let n = self.elements.chunks();
        self.chunks = self.elements.chunk_ports.iter().map(|&ports| RlChunk { ports, ..Default::default() }).collect();
        (self.u, self.h) = (vec![[[0.0; LANES]; MAX_PORTS]; n], vec![[[0.0; LANES]; MAX_PORTS]; n]);
        self.bus = bus
            .iter()
            .map(|&(e, [x, y])| {
                let el = &self.elements.list[e];
                let (i, h) = &state[e];
                let (g, g_k) = (cols(&padded(3, &el.g)), cols(&padded(3, &el.g_k)));
                BusRl { x, y, g, g_k, i: of_bus(i), h: of_bus(h) }
            })
            .collect();
        for (el, (place, (i, h))) in self.elements.list.iter().zip(self.elements.place.iter().zip(state)) {
            let Place::Lanes(k) = *place else { continue };
            let (c, l) = lane(k);
            let chunk = &mut self.chunks[c];
            set_lane(&mut chunk.g, l, el.k, &el.g);
            set_lane(&mut chunk.g_k, l, el.k, &el.g_k);
            for p in 0..MAX_PORTS {
                (chunk.i[p][l], self.h[c][p][l]) = (i[p], h[p]);
            }
        }
    }

    /// Port currents of `element` after the last step [A] (from the positive-coefficient nodes
    /// of a port to its negative ones: for a transformer, into its low-voltage terminal); 0 for
    /// the ports an element does not have.
    #[inline]
    pub fn currents(&self, element: usize) -> [f64; MAX_PORTS] {
        match self.elements.place[element] {
            Place::Bus(k) => std::array::from_fn(|p| self.bus[k].i[p]),
            Place::Lanes(k) => {
                let (c, l) = lane(k);
                self.chunks[c].i.map(|port| port[l])
            }
        }
    }

    /// New port coefficients of `element` (a tap change); the caller refactorizes the network.
    /// The history is kept: the tap change is a discontinuity of the circuit as it is of the
    /// device.
    pub fn set_ports(&mut self, element: usize, ports: Vec<Vec<(NodeId, f64)>>) {
        debug_assert_eq!(ports.len(), self.elements.list[element].k);
        let state: Vec<_> = (0..self.elements.list.len()).map(|e| self.state(e)).collect();
        self.elements.list[element].ports = ports;
        self.lay_out(&state);
    }
}

impl Component for CoupledRl {
    fn name(&self) -> &str {
        &self.name
    }
    fn init(&mut self, ctx: &InitContext) -> Result<(), PlantError> {
        let mut state = Vec::with_capacity(self.elements.list.len());
        for el in &mut self.elements.list {
            let k = el.k;
            let (mut z, mut k_minus_r) = ([0.0; 9], [0.0; 9]);
            for x in 0..k * k {
                z[x] = el.r_ohm[x] + 2.0 * el.l_h[x] / ctx.dt_s;
                k_minus_r[x] = 2.0 * el.l_h[x] / ctx.dt_s - el.r_ohm[x];
            }
            if let (true, Some(alpha)) = (el.damped, ctx.inductor_damping) {
                let l_inv = invert(k, &el.l_h)
                    .ok_or_else(|| check(false, &el.name, "l_h", el.l_h[0], "an invertible matrix").unwrap_err())?;
                for x in 0..k * k {
                    el.g_damping[x] = ctx.dt_s / (2.0 * alpha) * l_inv[x];
                }
            }
            el.g = invert(k, &z).ok_or_else(|| {
                check(false, &el.name, "r_ohm + 2 l_h / dt", z[0], "an invertible matrix").unwrap_err()
            })?;
            for r in 0..k {
                for c in 0..k {
                    el.g_k[r * k + c] = (0..k).map(|j| el.g[r * k + j] * k_minus_r[j * k + c]).sum();
                }
            }
            // The history of the initial state, `G u + G_k i` as the step forms it.
            let (u, i) = (of_bus(&el.initial_u), of_bus(&el.initial_i));
            let h = add(mul(&cols(&padded(k, &el.g)), &u), mul(&cols(&padded(k, &el.g_k)), &i));
            state.push((el.initial_i, [h[0], h[1], h[2]]));
        }
        self.lay_out(&state);
        Ok(())
    }
    /// In the order of [`CoupledRl::stamp_rhs`], so that a bank stamps as its elements would
    /// one after another.
    fn stamp_matrix(&self, st: &mut Stamper<'_>, _: SwitchState) {
        for el in self.elements.in_order() {
            let k = el.k;
            for (p, port_p) in el.ports.iter().enumerate() {
                for (q, port_q) in el.ports.iter().enumerate() {
                    let g = el.g[p * k + q] + el.g_damping[p * k + q];
                    for &(a, ca) in port_p {
                        for &(b, cb) in port_q {
                            st.entry(a, b, ca * g * cb);
                        }
                    }
                }
            }
        }
    }
    /// The bus path's histories first, then the lanes' terminal by terminal.
    fn stamp_rhs(&mut self, rhs: &mut Rhs<'_>, _: &StepContext) {
        for b in &self.bus {
            rhs.bus_to_ground(b.x, &b.h);
            rhs.bus_from_ground(b.y, &b.h);
        }
        let h = self.h.as_flattened().as_flattened();
        for t in &self.elements.terminals {
            rhs.to_ground(t.node, t.c * h[t.slot]);
        }
    }
    fn post_step(&mut self, sol: &Solution<'_>, _: &StepContext) {
        let u = self.u.as_flattened_mut().as_flattened_mut();
        for p in &self.pairs {
            u[p.slot] = p.ca * sol.at(p.a) + p.cb * sol.at(p.b);
        }
        for t in &self.extra {
            u[t.slot] += t.c * sol.at(t.node);
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has just reported AVX2.
            unsafe { rl_step_avx2(&mut self.bus, sol, &mut self.chunks, &self.u, &mut self.h) };
            return;
        }
        rl_step(&mut self.bus, sol, &mut self.chunks, &self.u, &mut self.h);
    }
    any_component!();
}

impl Bank for CoupledRl {
    fn push(&mut self, other: Self) -> usize {
        self.elements.append(other.elements)
    }
}

/// Currents and next histories of every series element: on the bus path from the node
/// voltages, in the lanes from their port voltages `u`. Each element's sums are the same in
/// both (`i = G u + h`, then `h = G u + G_k i`).
#[inline(always)]
fn rl_step(
    bus: &mut [BusRl],
    sol: &Solution<'_>,
    chunks: &mut [RlChunk],
    u: &[[Lanes; MAX_PORTS]],
    h: &mut [[Lanes; MAX_PORTS]],
) {
    for b in bus {
        let gu = mul(&b.g, &sub(sol.bus(b.x), sol.bus(b.y)));
        b.i = add(gu, b.h);
        b.h = add(gu, mul(&b.g_k, &b.i));
    }
    for ((chunk, u), h) in chunks.iter_mut().zip(u).zip(h) {
        match chunk.ports {
            1 => rl_chunk::<1>(chunk, u, h),
            2 => rl_chunk::<2>(chunk, u, h),
            _ => rl_chunk::<3>(chunk, u, h),
        }
    }
}

/// [`rl_step`] for a chunk of `K`-port elements.
#[inline(always)]
fn rl_chunk<const K: usize>(chunk: &mut RlChunk, u: &[Lanes; MAX_PORTS], h: &mut [Lanes; MAX_PORTS]) {
    let gu = mat_lanes::<K>(&chunk.g, u);
    for p in 0..K {
        for l in 0..LANES {
            chunk.i[p][l] = gu[p][l] + h[p][l];
        }
    }
    let gki = mat_lanes::<K>(&chunk.g_k, &chunk.i);
    for p in 0..K {
        for l in 0..LANES {
            h[p][l] = gu[p][l] + gki[p][l];
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn rl_step_avx2(
    bus: &mut [BusRl],
    sol: &Solution<'_>,
    chunks: &mut [RlChunk],
    u: &[[Lanes; MAX_PORTS]],
    h: &mut [[Lanes; MAX_PORTS]],
) {
    rl_step(bus, sol, chunks, u, h)
}

/// One shunt element.
#[derive(Debug, Clone)]
struct ShuntElement {
    k: usize,
    nodes: [NodeId; MAX_PORTS],
    c_f: Mat,
    g: Mat,
    initial_v: [f64; MAX_PORTS],
    initial_i: [f64; MAX_PORTS],
}

/// The step state of [`LANES`] shunt elements (voltages and history currents apart, as for
/// [`RlChunk`]).
#[derive(Debug, Clone, Default)]
struct ShuntChunk {
    /// The port count of the chunk's elements.
    ports: usize,
    g: [Lanes; 9],
    i: [Lanes; MAX_PORTS],
}

/// A shunt element on the bus path: from nodes `x`, `x + 1`, `x + 2` to ground.
#[derive(Debug, Clone)]
struct BusShunt {
    x: usize,
    g: Cols,
    i: Lanes,
    h: Lanes,
}

/// A bank of coupled shunt capacitances, each from up to three nodes to ground.
#[derive(Debug, Clone)]
pub struct CoupledShunt {
    name: String,
    elements: Elements<ShuntElement>,
    bus: Vec<BusShunt>,
    chunks: Vec<ShuntChunk>,
    /// The lanes' node voltages and history currents, a chunk an entry.
    v: Vec<[Lanes; MAX_PORTS]>,
    h: Vec<[Lanes; MAX_PORTS]>,
}

impl Element for ShuntElement {
    type Bus = usize;
    fn port_count(&self) -> usize {
        self.k
    }
    /// Every node but ground, with coefficient 1.
    fn terminals(&self, index: usize) -> Vec<Terminal> {
        let nodes = self.nodes[..self.k].iter().enumerate();
        nodes
            .filter_map(|(port, node)| Some(Terminal { slot: slot(index, port), node: node.index()?, c: 1.0 }))
            .collect()
    }
    fn bus(&self) -> Option<usize> {
        consecutive(self.nodes[..self.k].iter().copied())
    }
    fn initial(&mut self) -> (&mut [f64; MAX_PORTS], &mut [f64; MAX_PORTS]) {
        (&mut self.initial_v, &mut self.initial_i)
    }
}

impl CoupledShunt {
    /// A bank of one element: capacitance matrix `c_f` (`k x k`, row-major) from `nodes` to
    /// ground, uncharged.
    pub fn new(name: impl Into<String>, nodes: &[NodeId], c_f: &[f64]) -> Result<Self, PlantError> {
        let name = name.into();
        let k = nodes.len();
        let c_f = to_mat(k, c_f, &name, "c_f")?;
        check((0..k).all(|p| c_f[p * k + p] > 0.0), &name, "c_f", c_f[0], "positive self capacitances [F]")?;
        let mut n = [GROUND; MAX_PORTS];
        n[..k].copy_from_slice(nodes);
        let zero = [0.0; MAX_PORTS];
        let element = ShuntElement { k, nodes: n, c_f, g: [0.0; 9], initial_v: zero, initial_i: zero };
        Ok(Self {
            name,
            elements: Elements::one(element),
            bus: Vec::new(),
            chunks: Vec::new(),
            v: Vec::new(),
            h: Vec::new(),
        })
    }

    /// The last element starts at `t = 0` with node voltages `v_v` and currents `i_a` into the
    /// capacitance.
    pub fn with_initial(mut self, v_v: &[f64], i_a: &[f64]) -> Self {
        self.elements.set_initial(v_v, i_a);
        self
    }
}

impl Component for CoupledShunt {
    fn name(&self) -> &str {
        &self.name
    }
    fn init(&mut self, ctx: &InitContext) -> Result<(), PlantError> {
        let bus = self.elements.arrange();
        let n = self.elements.chunks();
        self.chunks =
            self.elements.chunk_ports.iter().map(|&ports| ShuntChunk { ports, ..Default::default() }).collect();
        (self.v, self.h) = (vec![[[0.0; LANES]; MAX_PORTS]; n], vec![[[0.0; LANES]; MAX_PORTS]; n]);
        self.bus.clear();
        for (el, place) in self.elements.list.iter_mut().zip(&self.elements.place) {
            for x in 0..el.k * el.k {
                el.g[x] = 2.0 * el.c_f[x] / ctx.dt_s;
            }
            // The history of the initial state, `-(G v + i)` as the step forms it.
            let (g, i) = (cols(&padded(el.k, &el.g)), of_bus(&el.initial_i));
            let gv = mul(&g, &of_bus(&el.initial_v));
            let h = std::array::from_fn(|p| -(gv[p] + i[p]));
            match *place {
                Place::Bus(k) => {
                    debug_assert_eq!(k, self.bus.len());
                    self.bus.push(BusShunt { x: bus[k].1, g, i, h });
                }
                Place::Lanes(k) => {
                    let (c, l) = lane(k);
                    set_lane(&mut self.chunks[c].g, l, el.k, &el.g);
                    for p in 0..MAX_PORTS {
                        (self.chunks[c].i[p][l], self.h[c][p][l]) = (i[p], h[p]);
                    }
                }
            }
        }
        Ok(())
    }
    /// In the order of [`CoupledShunt::stamp_rhs`].
    fn stamp_matrix(&self, st: &mut Stamper<'_>, _: SwitchState) {
        for el in self.elements.in_order() {
            let k = el.k;
            for p in 0..k {
                for q in 0..k {
                    st.entry(el.nodes[p], el.nodes[q], el.g[p * k + q]);
                }
            }
        }
    }
    /// The bus path's histories first, then the lanes' terminal by terminal.
    fn stamp_rhs(&mut self, rhs: &mut Rhs<'_>, _: &StepContext) {
        for b in &self.bus {
            rhs.bus_to_ground(b.x, &b.h);
        }
        let h = self.h.as_flattened().as_flattened();
        for t in &self.elements.terminals {
            rhs.to_ground(t.node, h[t.slot]);
        }
    }
    fn post_step(&mut self, sol: &Solution<'_>, _: &StepContext) {
        let v = self.v.as_flattened_mut().as_flattened_mut();
        for t in &self.elements.terminals {
            v[t.slot] = sol.at(t.node);
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has just reported AVX2.
            unsafe { shunt_step_avx2(&mut self.bus, sol, &mut self.chunks, &self.v, &mut self.h) };
            return;
        }
        shunt_step(&mut self.bus, sol, &mut self.chunks, &self.v, &mut self.h);
    }
    any_component!();
}

impl Bank for CoupledShunt {
    fn push(&mut self, other: Self) -> usize {
        self.elements.append(other.elements)
    }
}

/// Currents and next histories of every shunt element (`i = G v + h`, `h = -(G v + i)`): on
/// the bus path from the node voltages, in the lanes from their voltages `v`.
#[inline(always)]
fn shunt_step(
    bus: &mut [BusShunt],
    sol: &Solution<'_>,
    chunks: &mut [ShuntChunk],
    v: &[[Lanes; MAX_PORTS]],
    h: &mut [[Lanes; MAX_PORTS]],
) {
    for b in bus {
        let gv = mul(&b.g, &sol.bus(b.x));
        b.i = add(gv, b.h);
        let next = add(gv, b.i);
        b.h = next.map(|x| -x);
    }
    for ((chunk, v), h) in chunks.iter_mut().zip(v).zip(h) {
        match chunk.ports {
            1 => shunt_chunk::<1>(chunk, v, h),
            2 => shunt_chunk::<2>(chunk, v, h),
            _ => shunt_chunk::<3>(chunk, v, h),
        }
    }
}

/// [`shunt_step`] for a chunk of `K`-port elements.
#[inline(always)]
fn shunt_chunk<const K: usize>(chunk: &mut ShuntChunk, v: &[Lanes; MAX_PORTS], h: &mut [Lanes; MAX_PORTS]) {
    let gv = mat_lanes::<K>(&chunk.g, v);
    for p in 0..K {
        for l in 0..LANES {
            chunk.i[p][l] = gv[p][l] + h[p][l];
            h[p][l] = -(gv[p][l] + chunk.i[p][l]);
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn shunt_step_avx2(
    bus: &mut [BusShunt],
    sol: &Solution<'_>,
    chunks: &mut [ShuntChunk],
    v: &[[Lanes; MAX_PORTS]],
    h: &mut [[Lanes; MAX_PORTS]],
) {
    shunt_step(bus, sol, chunks, v, h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::components::{Capacitor, SeriesRl, VoltageSource, Waveform};
    use crate::plant::network::{NetworkBuilder, GROUND};

    /// A tap change that moves a three-phase element off the bus path (its ports re-formed with
    /// split coefficients, the same port voltages) carries its currents and histories into the
    /// lanes: the run goes on as if nothing had changed, and the element leaves the bus path.
    #[test]
    fn new_ports_move_an_element_between_paths_with_its_state() {
        let run = |change: bool| {
            let mut b = NetworkBuilder::new();
            let (src, bus) = (b.bus3("src"), b.bus3("bus"));
            for (p, &n) in src.iter().enumerate() {
                let emf = Waveform::Cosine { amplitude_v: 100.0, frequency_hz: 60.0, phase_rad: -2.1 * p as f64 };
                b.add(VoltageSource::new(format!("e{p}"), n, GROUND, emf, 0.5, 1e-3).unwrap());
                b.add(crate::plant::components::Resistor::new(format!("r{p}"), bus[p], GROUND, 20.0).unwrap());
            }
            let r = [0.3, 0.1, 0.1, 0.1, 0.3, 0.1, 0.1, 0.1, 0.3];
            let l = [2e-3, 0.8e-3, 0.7e-3, 0.8e-3, 2e-3, 0.8e-3, 0.7e-3, 0.8e-3, 2e-3];
            let ports = (0..3).map(|p| vec![(src[p], 1.0), (bus[p], -1.0)]).collect();
            let line = b.add(CoupledRl::new("line", ports, &r, &l).unwrap());
            let mut net = b.build(50e-6).unwrap();
            assert_eq!(net.get(line).elements.place[0], Place::Bus(0));
            let mut out = Vec::new();
            for step in 0..600 {
                if change && step == 300 {
                    let split = (0..3).map(|p| vec![(src[p], 0.5), (src[p], 0.5), (bus[p], -1.0)]).collect();
                    net.get_mut(line).set_ports(0, split);
                    net.invalidate_factors();
                    assert_eq!(net.get(line).elements.place[0], Place::Lanes(0));
                }
                net.step().unwrap();
                out.extend(bus.iter().map(|&n| net.voltage(n)));
                out.extend(net.get(line).currents(0));
            }
            out
        };
        let (kept, changed) = (run(false), run(true));
        assert!(kept.iter().any(|v| v.abs() > 10.0));
        for (a, b) in kept.iter().zip(&changed) {
            assert!((a - b).abs() <= 1e-9 * (1.0 + a.abs()), "{a} vs {b}");
        }
    }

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

    /// Ports of one, two and three terminals: the first two of each as a pair (a lone terminal
    /// paired with a zero coefficient), the third added after.
    #[test]
    fn port_pairs_take_the_first_two_terminals_of_each_port() {
        let t = |slot: usize, node: usize, c: f64| Terminal { slot, node, c };
        let terminals = [t(0, 5, 1.0), t(0, 6, -1.0), t(0, 7, 0.5), t(4, 2, 1.0), t(8, 3, 2.0), t(8, 1, -2.0)];
        let (pairs, extra) = port_pairs(&terminals);
        let got: Vec<_> = pairs.iter().map(|p| (p.slot, p.a, p.ca, p.b, p.cb)).collect();
        assert_eq!(got, [(0, 5, 1.0, 6, -1.0), (4, 2, 1.0, 2, 0.0), (8, 3, 2.0, 1, -2.0)]);
        assert_eq!(extra.iter().map(|t| (t.slot, t.node, t.c)).collect::<Vec<_>>(), [(0, 7, 0.5)]);
    }

    /// Six elements of one, two and three ports (more than a chunk of lanes) stepped as one bank
    /// give the node voltages and currents of six separate components, bit for bit.
    #[test]
    fn a_bank_steps_each_element_as_it_would_alone() {
        let run = |banked: bool| {
            let mut b = NetworkBuilder::new();
            let src = b.bus3("src");
            let emf = |p: usize| Waveform::Cosine { amplitude_v: 100.0, frequency_hz: 60.0, phase_rad: 2.1 * p as f64 };
            for (p, &n) in src.iter().enumerate() {
                b.add(VoltageSource::new(format!("e{p}"), n, GROUND, emf(p), 0.5, 1e-3).unwrap());
            }
            let r = [0.3, 0.1, 0.1, 0.1, 0.3, 0.1, 0.1, 0.1, 0.3];
            let l = [2e-3, 0.8e-3, 0.7e-3, 0.8e-3, 2e-3, 0.8e-3, 0.7e-3, 0.8e-3, 2e-3];
            let c = [10e-6, -2e-6, -1e-6, -2e-6, 10e-6, -2e-6, -1e-6, -2e-6, 10e-6];
            let (mut lines, mut shunts, mut handles) = (Vec::new(), Vec::new(), Vec::new());
            let mut ends = Vec::new();
            for (e, k) in [3, 1, 2, 3, 1, 3].into_iter().enumerate() {
                let end: Vec<NodeId> = (0..k).map(|p| b.node(format!("{e}.{p}"))).collect();
                let ports = (0..k).map(|p| vec![(src[p], 1.0), (end[p], -1.0)]).collect();
                let sub = |m: &[f64]| (0..k * k).map(|x| m[x / k * 3 + x % k]).collect::<Vec<_>>();
                lines.push(CoupledRl::new(format!("l{e}"), ports, &sub(&r), &sub(&l)).unwrap());
                shunts.push(CoupledShunt::new(format!("c{e}"), &end, &sub(&c)).unwrap());
                for (p, &n) in end.iter().enumerate() {
                    b.add(crate::plant::components::Resistor::new(format!("r{e}.{p}"), n, GROUND, 50.0).unwrap());
                }
                ends.push(end);
            }
            if banked {
                let h = b.add(CoupledRl::bank(lines).unwrap());
                b.add(CoupledShunt::bank(shunts).unwrap());
                handles.extend((0..6).map(|e| (h, e)));
            } else {
                // In the bank's order: the lines' injections before the shunts'; in each, the
                // three-phase elements on the bus path first, then the lanes by port count.
                let order = [0, 3, 5, 1, 4, 2];
                let mut lines: Vec<_> = lines.into_iter().map(Some).collect();
                let mut added = [None; 6];
                for &e in &order {
                    added[e] = lines[e].take().map(|line| (b.add(line), 0));
                }
                handles.extend(added.into_iter().flatten());
                let mut shunts: Vec<_> = shunts.into_iter().map(Some).collect();
                for &e in &order {
                    shunts[e].take().map(|shunt| b.add(shunt));
                }
            }
            let mut net = b.build(50e-6).unwrap();
            let mut out = Vec::new();
            for _ in 0..500 {
                net.step().unwrap();
                out.extend(ends.iter().flatten().map(|&n| net.voltage(n).to_bits()));
                out.extend(handles.iter().flat_map(|&(h, e)| net.get(h).currents(e)).map(f64::to_bits));
            }
            out
        };
        assert_eq!(run(true), run(false));
    }

    /// The AVX2 kernels round as the portable ones, bit for bit: the bus path and chunks of
    /// every port count.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn vector_kernels_are_bit_identical_to_the_portable_ones() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let x = |k: usize| ((k as f64) * 0.7316).sin() * 10f64.powi((k % 7) as i32 - 3);
        let four = |o: usize| -> Lanes { std::array::from_fn(|l| if l < 3 { x(o + l) } else { 0.0 }) };
        let three = |o: usize| -> Cols { std::array::from_fn(|c| four(o + 4 * c)) };
        let lanes =
            |o: usize| std::array::from_fn::<Lanes, MAX_PORTS, _>(|p| std::array::from_fn(|l| x(o + 4 * p + l)));
        let mats = |o: usize| std::array::from_fn::<Lanes, 9, _>(|m| std::array::from_fn(|l| x(o + 4 * m + l)));
        let ports = |c: usize| c % MAX_PORTS + 1;
        let rl: Vec<RlChunk> =
            (0..6).map(|c| RlChunk { ports: ports(c), g: mats(c), g_k: mats(c + 50), i: lanes(c + 90) }).collect();
        let sh: Vec<ShuntChunk> =
            (0..6).map(|c| ShuntChunk { ports: ports(c), g: mats(c + 7), i: lanes(c + 30) }).collect();
        let bus_rl: Vec<BusRl> = (0..3)
            .map(|b| BusRl {
                x: 3 * b,
                y: 3 * b + 9,
                g: three(b + 400),
                g_k: three(b + 500),
                i: four(b),
                h: four(b + 600),
            })
            .collect();
        let bus_sh: Vec<BusShunt> =
            (0..3).map(|b| BusShunt { x: 2 * b, g: three(b + 700), i: four(b), h: four(b + 800) }).collect();
        let v: Vec<f64> = (0..20).map(|k| x(k + 900)).chain([0.0]).collect();
        let sol = Solution::new(&v);
        let u: Vec<_> = (0..6).map(|c| lanes(c + 200)).collect();
        let h: Vec<_> = (0..6).map(|c| lanes(c + 300)).collect();
        let bits =
            |c: &[[Lanes; MAX_PORTS]]| c.as_flattened().as_flattened().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        let bus_bits = |b: &[(Lanes, Lanes)]| {
            b.iter().flat_map(|(i, h)| i.iter().chain(h)).map(|v| v.to_bits()).collect::<Vec<_>>()
        };
        let (mut a, mut b, mut ha, mut hb) = (rl.clone(), rl, h.clone(), h.clone());
        let (mut bus_a, mut bus_b) = (bus_rl.clone(), bus_rl);
        rl_step(&mut bus_a, &sol, &mut a, &u, &mut ha);
        // SAFETY: AVX2 detected above.
        unsafe { rl_step_avx2(&mut bus_b, &sol, &mut b, &u, &mut hb) };
        assert_eq!(bits(&ha), bits(&hb));
        let (ia, ib): (Vec<_>, Vec<_>) = (a.iter().map(|c| c.i).collect(), b.iter().map(|c| c.i).collect());
        assert_eq!(bits(&ia), bits(&ib));
        let state = |bus: &[BusRl]| bus.iter().map(|b| (b.i, b.h)).collect::<Vec<_>>();
        assert_eq!(bus_bits(&state(&bus_a)), bus_bits(&state(&bus_b)));
        let (mut a, mut b, mut ha, mut hb) = (sh.clone(), sh, h.clone(), h);
        let (mut bus_a, mut bus_b) = (bus_sh.clone(), bus_sh);
        shunt_step(&mut bus_a, &sol, &mut a, &u, &mut ha);
        // SAFETY: AVX2 detected above.
        unsafe { shunt_step_avx2(&mut bus_b, &sol, &mut b, &u, &mut hb) };
        assert_eq!(bits(&ha), bits(&hb));
        let state = |bus: &[BusShunt]| bus.iter().map(|b| (b.i, b.h)).collect::<Vec<_>>();
        assert_eq!(bus_bits(&state(&bus_a)), bus_bits(&state(&bus_b)));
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
