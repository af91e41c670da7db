//! The EMT network solver: nodal analysis `G v(t) = i(t)` in abc phase quantities.
//!
//! Every component is a companion model (trapezoidal rule): a conductance stamped into `G` and a
//! current injection computed each step from its history. `G` changes only when a switch changes
//! state, so it is factorized once per [`SwitchState`] and the factors are cached; a breaker
//! operation or a fault selects another cached factorization, never another code path.
//!
//! One step ([`Network::step`]), in order:
//! 1. every component stamps its right-hand side (history currents, sources) for `t + dt`;
//! 2. the factorization of the current switch state solves for the node voltages;
//! 3. every component updates its history from the solution ([`Component::post_step`]).
//!
//! ```
//! use t2grid::plant::network::{NetworkBuilder, GROUND};
//! use t2grid::plant::components::{Resistor, VoltageSource};
//! let mut b = NetworkBuilder::new();
//! let n1 = b.node("n1");
//! b.add(VoltageSource::dc("src", n1, GROUND, 10.0, 1.0).unwrap());
//! b.add(Resistor::new("load", n1, GROUND, 4.0).unwrap());
//! let mut net = b.build(50e-6).unwrap();
//! net.step().unwrap();
//! assert!((net.voltage(n1) - 8.0).abs() < 1e-12); // 10 V behind 1 ohm into 4 ohm
//! ```

mod block;
mod lu;

pub use block::BlockLu;
pub use lu::{DenseInverse, DenseLu, Factors, LinearSolver, INVERSE_MAX_NODES};

use super::error::{PlantError, PlantErrorKind};
use std::any::Any;
use std::marker::PhantomData;

/// A network node (a phase conductor at a bus, or an internal node).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(usize);

/// The reference node. Its conductance stamps are dropped ([`Stamper`]); a step's right-hand
/// side and solution carry one slot past the last node for it (an injection there is dropped,
/// its voltage is 0), so that [`Rhs::current`] and [`Solution::v`] take any node without a
/// branch.
pub const GROUND: NodeId = NodeId(usize::MAX);

impl NodeId {
    /// Matrix index, `None` for ground.
    pub fn index(self) -> Option<usize> {
        (self != GROUND).then_some(self.0)
    }
}

/// Words of a [`SwitchState`], 64 switches each.
const SWITCH_WORDS: usize = 4;
/// The most switches a network may have (a microgrid's feeder with its units has about 60).
pub const MAX_SWITCHES: usize = 64 * SWITCH_WORDS;

/// A switch (breaker pole group or fault switch): one bit of the [`SwitchState`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SwitchId(u8);

impl SwitchId {
    /// The word of a [`SwitchState`] that holds this switch, and its bit there: a component
    /// with one switch tests it with one AND ([`SwitchState::word`]).
    pub fn word_bit(self) -> (usize, u64) {
        (usize::from(self.0 >> 6), 1 << (self.0 & 63))
    }
}

/// Open/closed state of every switch, one bit each (1 = closed).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct SwitchState([u64; SWITCH_WORDS]);

impl SwitchState {
    /// Is switch `s` closed?
    pub fn closed(self, s: SwitchId) -> bool {
        let (w, b) = s.word_bit();
        self.0[w] & b != 0
    }

    /// This state with switch `s` set.
    pub fn with(mut self, s: SwitchId, closed: bool) -> Self {
        let (w, b) = s.word_bit();
        if closed {
            self.0[w] |= b;
        } else {
            self.0[w] &= !b;
        }
        self
    }

    /// Word `w` of the state (see [`SwitchId::word_bit`]).
    #[inline]
    pub fn word(&self, w: usize) -> u64 {
        self.0[w]
    }

    /// Is any switch of `set` closed?
    #[inline]
    pub fn any_closed(&self, set: &SwitchSet) -> bool {
        self.0.iter().zip(&set.0).any(|(s, m)| s & m != 0)
    }
}

impl std::fmt::LowerHex for SwitchState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if f.alternate() {
            write!(f, "0x")?;
        }
        let top = self.0.iter().rposition(|w| *w != 0).unwrap_or(0);
        write!(f, "{:x}", self.0[top])?;
        for w in self.0[..top].iter().rev() {
            write!(f, "{w:016x}")?;
        }
        Ok(())
    }
}

/// A set of switches, as their bits in a [`SwitchState`] (a component's switches).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct SwitchSet([u64; SWITCH_WORDS]);

impl FromIterator<SwitchId> for SwitchSet {
    fn from_iter<I: IntoIterator<Item = SwitchId>>(ids: I) -> Self {
        let mut set = Self::default();
        for id in ids {
            let (w, b) = id.word_bit();
            set.0[w] |= b;
        }
        set
    }
}

/// Time of the step being solved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepContext {
    /// Time at the end of the step [s] (the instant the solution is for).
    pub t_s: f64,
    /// Step [s].
    pub dt_s: f64,
    /// Switch state during the step.
    pub switches: SwitchState,
}

/// What components need to build their companion models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitContext {
    /// Step [s].
    pub dt_s: f64,
    /// When set to `alpha`, every inductive branch gets a parallel resistor `alpha 2L / dt`
    /// (Dommel's damped trapezoidal rule): it damps the step-to-step voltage oscillation that
    /// the plain trapezoidal rule leaves at nodes joined only by inductances after a
    /// discontinuity, at an error of `w dt / (2 alpha)` of the branch admittance at `w`.
    pub inductor_damping: Option<f64>,
}

impl InitContext {
    /// The damping conductance [S] across an inductance `l_h` (0 without damping).
    pub fn damping_conductance(&self, l_h: f64) -> f64 {
        match self.inductor_damping {
            Some(alpha) if l_h > 0.0 => self.dt_s / (2.0 * alpha * l_h),
            _ => 0.0,
        }
    }
}

/// Writes conductances into the nodal matrix. Stamps touching [`GROUND`] are dropped here.
pub struct Stamper<'a> {
    n: usize,
    g: &'a mut [f64],
}

impl Stamper<'_> {
    /// A conductance `g_siemens` between nodes `a` and `b`.
    pub fn conductance(&mut self, a: NodeId, b: NodeId, g_siemens: f64) {
        let (ia, ib) = (a.index(), b.index());
        if let Some(i) = ia {
            self.g[i * self.n + i] += g_siemens;
        }
        if let Some(j) = ib {
            self.g[j * self.n + j] += g_siemens;
        }
        if let (Some(i), Some(j)) = (ia, ib) {
            self.g[i * self.n + j] -= g_siemens;
            self.g[j * self.n + i] -= g_siemens;
        }
    }

    /// A general entry `G[a][b] += g` (coupled branches, controlled sources).
    pub fn entry(&mut self, a: NodeId, b: NodeId, g_siemens: f64) {
        if let (Some(i), Some(j)) = (a.index(), b.index()) {
            self.g[i * self.n + j] += g_siemens;
        }
    }
}

/// The right-hand side: current injections into nodes.
pub struct Rhs<'a> {
    i: &'a mut [f64],
}

impl Rhs<'_> {
    /// A current of `i_a` amperes drawn from the node of matrix index `index` to ground: what
    /// `current(node, GROUND, i_a)` does, for a caller that keeps the index (a bank's terminals).
    #[inline]
    pub fn to_ground(&mut self, index: usize, i_a: f64) {
        self.i[index] -= i_a;
    }

    /// A current of `i_a` amperes drawn from the node of matrix index `a` into that of `b`: what
    /// `current(from, to, i_a)` does between two nodes, for a caller that keeps the indices.
    #[inline]
    pub fn between(&mut self, a: usize, b: usize, i_a: f64) {
        self.i[a] -= i_a;
        self.i[b] += i_a;
    }

    /// Currents `i_a[p]` drawn from the nodes of matrix index `first + p` to ground, `p < 3`
    /// (three phases of a bus on consecutive nodes).
    #[inline]
    pub fn bus_to_ground(&mut self, first: usize, i_a: &[f64; 4]) {
        let i = &mut self.i[first..first + 3];
        for p in 0..3 {
            i[p] -= i_a[p];
        }
    }

    /// Currents `i_a[p]` injected from ground into the nodes of matrix index `first + p`, `p < 3`.
    #[inline]
    pub fn bus_from_ground(&mut self, first: usize, i_a: &[f64; 4]) {
        let i = &mut self.i[first..first + 3];
        for p in 0..3 {
            i[p] += i_a[p];
        }
    }

    /// A current source of `i_a` amperes flowing from node `from` through the source into `to`.
    #[inline]
    pub fn current(&mut self, from: NodeId, to: NodeId, i_a: f64) {
        // Ground (usize::MAX) lands in the last slot, which the solve does not read.
        let ground = self.i.len() - 1;
        self.i[from.0.min(ground)] -= i_a;
        self.i[to.0.min(ground)] += i_a;
    }
}

/// The node voltages of the last solved step.
pub struct Solution<'a> {
    v: &'a [f64],
}

impl<'a> Solution<'a> {
    /// The node voltages `v` [V] by matrix index, then the ground's 0 (what a step hands the
    /// components).
    pub fn new(v: &'a [f64]) -> Self {
        debug_assert_eq!(v.last(), Some(&0.0), "the ground's voltage closes a solution");
        Self { v }
    }

    /// Voltage of the node of matrix index `index` [V] ([`NodeId::index`]).
    #[inline]
    pub fn at(&self, index: usize) -> f64 {
        self.v[index]
    }

    /// Voltages of the nodes of matrix index `first`, `first + 1`, `first + 2` [V], and a zero.
    #[inline]
    pub fn bus(&self, first: usize) -> [f64; 4] {
        crate::plant::lanes::of_bus(&self.v[first..first + 3])
    }

    /// Voltage of `n` to ground [V] (0 for ground).
    #[inline]
    pub fn v(&self, n: NodeId) -> f64 {
        // Ground (usize::MAX) reads the last slot, the ground's 0.
        self.v[n.0.min(self.v.len() - 1)]
    }
}

/// The solver contract of a network component (DPsim's MNA interface, reduced to nodal analysis).
pub trait Component: Any + Send {
    /// Name, for errors and look-ups.
    fn name(&self) -> &str;
    /// Compute companion conductances for the step `ctx.dt_s`.
    fn init(&mut self, ctx: &InitContext) -> Result<(), PlantError> {
        let _ = ctx;
        Ok(())
    }
    /// Stamp conductances for the given switch state; called only when a factorization is built.
    fn stamp_matrix(&self, stamper: &mut Stamper<'_>, switches: SwitchState) {
        let _ = (stamper, switches);
    }
    /// Stamp the current injections for the step ending at `ctx.t_s`; every step.
    fn stamp_rhs(&mut self, rhs: &mut Rhs<'_>, ctx: &StepContext);
    /// Update history terms from the solution; every step.
    fn post_step(&mut self, solution: &Solution<'_>, ctx: &StepContext) {
        let _ = (solution, ctx);
    }
    /// Upcast for typed look-ups ([`Network::get`]).
    fn as_any(&self) -> &dyn Any;
    /// Upcast for typed look-ups ([`Network::get_mut`]).
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

/// A typed handle to a component of a network.
#[derive(Debug)]
pub struct Handle<C> {
    index: usize,
    _type: PhantomData<fn() -> C>,
}

impl<C> Handle<C> {
    /// Position of the component in its network.
    pub fn index(&self) -> usize {
        self.index
    }
}

impl<C> Clone for Handle<C> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<C> Copy for Handle<C> {}

/// Assembles a [`Network`].
#[derive(Default)]
pub struct NetworkBuilder {
    inductor_damping: Option<f64>,
    nodes: Vec<String>,
    switches: Vec<(String, bool)>,
    components: Vec<Box<dyn Component>>,
}

impl NetworkBuilder {
    /// An empty network.
    pub fn new() -> Self {
        Self::default()
    }

    /// Damp every inductive branch with a parallel resistor `alpha 2L/dt` (see
    /// [`InitContext::inductor_damping`]); `alpha` about 10 keeps the error below 0.1 % at 60 Hz
    /// and 50 us.
    pub fn damp_inductors(&mut self, alpha: f64) -> &mut Self {
        self.inductor_damping = Some(alpha);
        self
    }

    /// A new node.
    pub fn node(&mut self, name: impl Into<String>) -> NodeId {
        self.nodes.push(name.into());
        NodeId(self.nodes.len() - 1)
    }

    /// Three new nodes `name.a`, `name.b`, `name.c` (a three-phase bus).
    pub fn bus3(&mut self, name: &str) -> [NodeId; 3] {
        ["a", "b", "c"].map(|p| self.node(format!("{name}.{p}")))
    }

    /// A new switch, initially `closed` or open.
    pub fn switch(&mut self, name: impl Into<String>, closed: bool) -> SwitchId {
        self.switches.push((name.into(), closed));
        SwitchId((self.switches.len() - 1).min(255) as u8)
    }

    /// Add a component.
    pub fn add<C: Component>(&mut self, c: C) -> Handle<C> {
        self.components.push(Box::new(c));
        Handle { index: self.components.len() - 1, _type: PhantomData }
    }

    /// Initialize every component for step `dt_s` and factorize the initial switch state.
    pub fn build(self, dt_s: f64) -> Result<Network, PlantError> {
        super::error::check(dt_s > 0.0, "network", "dt_s", dt_s, "a positive time step [s]")?;
        if self.switches.len() > MAX_SWITCHES {
            return Err(PlantError::new(PlantErrorKind::TooManySwitches(self.switches.len())));
        }
        if let Some(alpha) = self.inductor_damping {
            super::error::check(alpha >= 1.0, "network", "inductor_damping", alpha, "a damping factor >= 1")?;
        }
        let ctx = InitContext { dt_s, inductor_damping: self.inductor_damping };
        let mut components = self.components;
        for c in &mut components {
            c.init(&ctx)?;
        }
        let n = self.nodes.len();
        let state = (0..self.switches.len())
            .filter(|&i| self.switches[i].1)
            .fold(SwitchState::default(), |s, i| s.with(SwitchId(i as u8), true));
        let mut net = Network {
            node_names: self.nodes,
            switch_names: self.switches.into_iter().map(|s| s.0).collect(),
            components,
            state,
            dt_s,
            t_s: 0.0,
            cache: Vec::new(),
            current: 0,
            rhs: vec![0.0; n + 1],
            v: vec![0.0; n + 1],
            factorizations: 0,
        };
        net.factors()?;
        Ok(net)
    }
}

/// A network ready to step.
pub struct Network {
    node_names: Vec<String>,
    switch_names: Vec<String>,
    components: Vec<Box<dyn Component>>,
    state: SwitchState,
    dt_s: f64,
    t_s: f64,
    /// One factorization per switch state seen, and the one in use.
    cache: Vec<(SwitchState, Factors)>,
    current: usize,
    /// The right-hand side and the solution, by matrix index, with ground's slot last.
    rhs: Vec<f64>,
    v: Vec<f64>,
    factorizations: usize,
}

impl Network {
    /// Select the factors of the current switch state, building them on first use (a step
    /// calls this only when the state is not the one in use).
    fn factors(&mut self) -> Result<(), PlantError> {
        let key = self.state;
        if let Some(i) = self.cache.iter().position(|(k, _)| *k == key) {
            self.current = i;
            return Ok(());
        }
        let (n, g) = (self.node_names.len(), self.conductance_matrix());
        let lu = Factors::factorize(n, &g)
            .map_err(|node| PlantError::new(PlantErrorKind::Singular { switch_state: key, node }).at(self.t_s))?;
        self.cache.push((key, lu));
        self.current = self.cache.len() - 1;
        self.factorizations += 1;
        Ok(())
    }

    /// Advance one step: stamp, solve, post-step (see the module docs). Allocates nothing once
    /// the current switch state has been factorized.
    pub fn step(&mut self) -> Result<(), PlantError> {
        let ctx = StepContext { t_s: self.t_s + self.dt_s, dt_s: self.dt_s, switches: self.state };
        crate::timed!(crate::profiling::Stage::Stamp, {
            self.rhs.fill(0.0);
            let mut rhs = Rhs { i: &mut self.rhs };
            for c in &mut self.components {
                c.stamp_rhs(&mut rhs, &ctx);
            }
        });
        if self.cache.get(self.current).is_none_or(|(k, _)| *k != self.state) {
            self.factors()?;
        }
        let n = self.node_names.len();
        crate::timed!(
            crate::profiling::Stage::Solve,
            self.cache[self.current].1.solve(&self.rhs[..n], &mut self.v[..n])
        );
        // One pass without a branch a node (a vectorized fold), the node found only on failure.
        if !self.v.iter().fold(true, |ok, x| ok & x.is_finite()) {
            let i = self.v.iter().position(|x| !x.is_finite()).unwrap_or(0);
            let kind = PlantErrorKind::Diverged {
                variable: format!("voltage of node {}", self.node_names[i]),
                value: self.v[i],
            };
            return Err(PlantError::new(kind).at(ctx.t_s));
        }
        let sol = Solution { v: &self.v };
        crate::timed!(crate::profiling::Stage::PostStep, {
            for c in &mut self.components {
                c.post_step(&sol, &ctx);
            }
        });
        self.t_s = ctx.t_s;
        Ok(())
    }

    /// The nodal conductance matrix of the current switch state [S], dense, row-major, one row
    /// and column per node: what each switch state's factors are computed from.
    pub fn conductance_matrix(&self) -> Vec<f64> {
        let n = self.node_names.len();
        let mut g = vec![0.0; n * n];
        let mut st = Stamper { n, g: &mut g };
        for c in &self.components {
            c.stamp_matrix(&mut st, self.state);
        }
        g
    }

    /// Drop every cached factorization: a component changed its matrix stamp (a regulator's tap),
    /// so the next step factorizes again.
    pub fn invalidate_factors(&mut self) {
        self.cache.clear();
        self.current = 0;
    }

    /// Open or close a switch; takes effect at the next step.
    pub fn set_switch(&mut self, s: SwitchId, closed: bool) {
        self.state = self.state.with(s, closed);
    }

    /// Look a switch up by name.
    pub fn switch_id(&self, name: &str) -> Result<SwitchId, PlantError> {
        self.switch_names
            .iter()
            .position(|n| n == name)
            .map(|i| SwitchId(i as u8))
            .ok_or_else(|| PlantError::new(PlantErrorKind::UnknownName { what: "switch", name: name.into() }))
    }

    /// Names of the switches, in id order.
    pub fn switch_names(&self) -> &[String] {
        &self.switch_names
    }

    /// The switch state.
    pub fn switches(&self) -> SwitchState {
        self.state
    }

    /// Every node's voltage after the last step [V], by node index.
    pub fn voltages(&self) -> &[f64] {
        &self.v[..self.node_names.len()]
    }

    /// Voltage of node `n` after the last step [V].
    pub fn voltage(&self, n: NodeId) -> f64 {
        n.index().map_or(0.0, |i| self.v[i])
    }

    /// Simulation time [s].
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// Step [s].
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Number of factorizations computed so far (one per switch state seen).
    pub fn factorizations(&self) -> usize {
        self.factorizations
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.node_names.len()
    }

    /// A component by handle.
    ///
    /// # Panics
    /// If the handle belongs to another network (a caller contract violation).
    pub fn get<C: Component>(&self, h: Handle<C>) -> &C {
        self.components[h.index].as_any().downcast_ref().expect("handle of another network")
    }

    /// A component by handle, mutably (to change a source or a set point between steps).
    ///
    /// # Panics
    /// If the handle belongs to another network (a caller contract violation).
    pub fn get_mut<C: Component>(&mut self, h: Handle<C>) -> &mut C {
        self.components[h.index].as_any_mut().downcast_mut().expect("handle of another network")
    }
}
