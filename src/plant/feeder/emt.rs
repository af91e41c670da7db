//! The feeder in the EMT network: every element of a [`FeederCircuit`] as a companion model,
//! started in the steady state of its phasor power flow, plus what runs beside the network
//! each step: the fundamental phasors of every node over the last cycle and the regulators'
//! tap controls (OpenDSS RegControl: band, time delay, line-drop compensation, tap limits).
//!
//! [`FeederNetwork::add`] puts the feeder into a [`NetworkBuilder`], so that a plant can join
//! its own components (a DFIG at a feeder bus) to the same network.

use super::circuit::{bus_phasors, BusPhasor, FeederCircuit, NodeIx, PortTerms, RegulatorControl};
use super::powerflow::{invert, PowerFlow};
use crate::plant::components::{Bank, Breaker, CoupledRl, CoupledShunt, FeederLoad, ThreePhaseSource};
use crate::plant::error::{PlantError, PlantErrorKind};
use crate::plant::network::{Handle, Network, NetworkBuilder, NodeId, SwitchId, GROUND};
use crate::plant::phasor::CycleWindow;
use num_complex::Complex64 as Cplx;
use std::f64::consts::{SQRT_2, TAU};

/// Regulator tap settings the OpenDSS data leave to defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TapSettings {
    /// Hold every tap where it is (automatic control off).
    pub hold: bool,
    /// Before the run, move the taps from the data's until every regulator is in its band
    /// (the static control solution of the power flow the run starts from).
    pub settle: bool,
    /// Delay between successive taps once the first has moved [s] (OpenDSS TapDelay, 2 s).
    pub tap_delay_s: f64,
    /// Voltage change per tap [pu] (0.00625: 32 steps over +-10 %).
    pub step_pu: f64,
    /// Highest tap position either way (16).
    pub max_tap: i32,
}

impl Default for TapSettings {
    fn default() -> Self {
        Self { hold: false, settle: false, tap_delay_s: 2.0, step_pu: 0.00625, max_tap: 16 }
    }
}

/// Read a feeder's data into its circuit at `frequency_hz` (a plant error naming the file).
pub fn load_circuit(script: &std::path::Path, frequency_hz: f64) -> Result<FeederCircuit, PlantError> {
    let fail = |e: &dyn std::fmt::Display| PlantError::new(PlantErrorKind::Feeder(e.to_string()));
    let data = super::FeederData::load(script).map_err(|e| fail(&e))?;
    FeederCircuit::new(&data, frequency_hz).map_err(|e| fail(&e))
}

/// The steady state a run starts from: the power flow with `injections`, the regulator taps
/// first settled by their static control when `taps.settle` asks for it.
pub fn starting_point(
    circuit: &mut FeederCircuit,
    injections: &[super::powerflow::Injection],
    taps: &TapSettings,
) -> Result<PowerFlow, PlantError> {
    let pf = if taps.settle {
        super::powerflow::settle_taps(circuit, injections, taps.step_pu, taps.max_tap)
    } else {
        super::powerflow::solve_with(circuit, injections, 1e-10, 200)
    };
    pf.map_err(|e| PlantError::new(PlantErrorKind::Feeder(e.to_string())))
}

/// A tap change the regulators made.
#[derive(Debug, Clone, PartialEq)]
pub struct TapChange {
    /// When [s].
    pub t_s: f64,
    /// Regulator control name (`creg1a`).
    pub regulator: String,
    /// New tap position.
    pub tap: i32,
    /// Compensated voltage that caused it [V on the 120 V base].
    pub v_compensated_v: f64,
}

#[derive(Debug, Clone)]
struct TapControl {
    control: RegulatorControl,
    tap: i32,
    /// When the voltage left the band, or when the last tap of this excursion moved.
    timer_s: Option<f64>,
    moved: bool,
}

/// The feeder's part of a network (see the module docs).
pub struct FeederNetwork {
    circuit: FeederCircuit,
    nodes: Vec<NodeId>,
    source: Handle<ThreePhaseSource>,
    /// The utility breaker between the source and the substation, when the feeder has one.
    utility: Option<SwitchId>,
    /// Every branch, element `k` of the bank being `circuit.branches[k]`.
    branches: Handle<CoupledRl>,
    /// One switch per load of the data (all its phases), named `load.NAME`.
    load_switches: Vec<(String, SwitchId)>,
    regulators: Vec<TapControl>,
    settings: TapSettings,
    voltages: CycleWindow,
    regulator_currents: CycleWindow,
    source_currents: CycleWindow,
    steps_per_cycle: usize,
    steps: usize,
    current_phasors: Vec<Cplx>,
    tap_changes: Vec<TapChange>,
}

/// `sqrt 2 Re{X}`: the instantaneous value at t = 0 of an RMS phasor.
fn at_zero(x: Cplx) -> f64 {
    SQRT_2 * x.re
}

impl FeederNetwork {
    /// Add the feeder's nodes and elements to `b`, each started in the steady state `pf`; with
    /// `utility`, a breaker of that name (closed) between the utility's source and the
    /// substation, whose opening islands the feeder.
    pub fn add(
        b: &mut NetworkBuilder,
        circuit: FeederCircuit,
        pf: &PowerFlow,
        dt_s: f64,
        settings: TapSettings,
        utility: Option<&str>,
    ) -> Result<Self, PlantError> {
        let w = TAU * circuit.frequency_hz;
        let nodes: Vec<NodeId> = circuit.nodes.iter().map(|n| b.node(format!("{}.{}", n.bus, n.phase))).collect();
        let v = &pf.v;
        let map = |port: &PortTerms| -> Vec<(NodeId, f64)> { port.iter().map(|&(i, c)| (nodes[i], c)).collect() };
        let src = &circuit.source;
        let src_nodes = src.nodes.map(|i| nodes[i]);
        let z_src = Cplx::new(src.r_ohm, w * src.l_h);
        // The utility breaker joins the substation transformer's feeder side (bus 800) to the
        // feeder: the transformer's nodes there are replaced by nodes of the utility's side.
        let mut utility_side: Vec<(NodeIx, NodeId)> = Vec::new();
        let utility = match utility {
            Some(name) => {
                let at_source =
                    |br: &&super::circuit::Branch| br.ports.iter().flatten().any(|(i, _)| src.nodes.contains(i));
                let mut pcc: Vec<NodeIx> = circuit
                    .branches
                    .iter()
                    .filter(at_source)
                    .flat_map(|br| br.ports.iter().flatten().map(|&(i, _)| i))
                    .filter(|i| !src.nodes.contains(i))
                    .collect();
                pcc.sort_unstable();
                pcc.dedup();
                let sw = b.switch(name, true);
                let mut poles = Vec::with_capacity(pcc.len());
                for &i in &pcc {
                    let node = &circuit.nodes[i];
                    let side = b.node(format!("{name}_side.{}.{}", node.bus, node.phase));
                    utility_side.push((i, side));
                    poles.push((side, nodes[i]));
                }
                // Closed, a ten-thousandth of the source's impedance; open, 1e8 times it.
                b.add(Breaker::new(name, poles, sw, 1e-4 * z_src.norm(), 1e8 * z_src.norm())?);
                Some(sw)
            }
            None => None,
        };
        let mut source = ThreePhaseSource::new(
            "source",
            src_nodes,
            src.emf_v.norm() * 3f64.sqrt(),
            circuit.frequency_hz,
            src.emf_v.arg(),
            src.r_ohm,
            src.l_h,
        )?;
        let mut i0 = [0.0; 3];
        let mut u0 = [0.0; 3];
        for p in 0..3 {
            let e = src.emf_v * Cplx::from_polar(1.0, -(p as f64) * TAU / 3.0);
            let u = e - v[src.nodes[p]];
            (i0[p], u0[p]) = (at_zero(u / z_src), at_zero(u));
        }
        source.set_initial(i0, u0);
        let source = b.add(source);

        let source_i: Vec<Cplx> = (0..3)
            .map(|p| (src.emf_v * Cplx::from_polar(1.0, -(p as f64) * TAU / 3.0) - v[src.nodes[p]]) / z_src)
            .collect();
        let mut branch_i: Vec<Cplx> = Vec::new();
        let mut branches = Vec::new();
        for br in &circuit.branches {
            let k = br.ports.len();
            let u: Vec<Cplx> = br.ports.iter().map(|p| p.iter().map(|&(i, c)| v[i] * c).sum()).collect();
            let z: Vec<Cplx> = br.r_ohm.iter().zip(&br.l_h).map(|(r, l)| Cplx::new(*r, w * l)).collect();
            let y = invert(k, &z).ok_or_else(|| {
                PlantError::new(PlantErrorKind::UnknownName { what: "invertible branch", name: br.name.clone() })
            })?;
            let i_phasor: Vec<Cplx> = (0..k).map(|p| (0..k).map(|q| y[p * k + q] * u[q]).sum()).collect();
            branch_i.push(i_phasor[0]);
            let i: Vec<f64> = i_phasor.iter().copied().map(at_zero).collect();
            let u0: Vec<f64> = u.iter().copied().map(at_zero).collect();
            let ports = if br.ports.iter().flatten().any(|(i, _)| src.nodes.contains(i)) {
                let side = |i: NodeIx| utility_side.iter().find(|(j, _)| *j == i).map_or(nodes[i], |(_, n)| *n);
                br.ports.iter().map(|port| port.iter().map(|&(i, c)| (side(i), c)).collect()).collect()
            } else {
                br.ports.iter().map(map).collect()
            };
            branches.push(CoupledRl::new(&br.name, ports, &br.r_ohm, &br.l_h)?.with_initial(&u0, &i));
        }
        let branches = CoupledRl::bank(branches)
            .ok_or_else(|| PlantError::new(PlantErrorKind::Feeder("the circuit has no lines".into())))?;
        let branches = b.add(branches);
        let mut shunts = Vec::new();
        for s in &circuit.shunts {
            let k = s.nodes.len();
            let v0: Vec<f64> = s.nodes.iter().map(|&i| at_zero(v[i])).collect();
            let i0: Vec<f64> = (0..k)
                .map(|p| at_zero((0..k).map(|q| Cplx::new(0.0, w * s.c_f[p * k + q]) * v[s.nodes[q]]).sum()))
                .collect();
            let n: Vec<NodeId> = s.nodes.iter().map(|&i| nodes[i]).collect();
            shunts.push(CoupledShunt::new(&s.name, &n, &s.c_f)?.with_initial(&v0, &i0));
        }
        if let Some(bank) = CoupledShunt::bank(shunts) {
            b.add(bank);
        }
        let mut load_switches: Vec<(String, SwitchId)> = Vec::new();
        let mut loads = Vec::with_capacity(circuit.loads.len());
        for (k, l) in circuit.loads.iter().enumerate() {
            let breaker = format!("load.{}", l.load);
            let sw = match load_switches.iter().find(|(n, _)| *n == breaker) {
                Some((_, s)) => *s,
                None => {
                    let s = b.switch(breaker.clone(), true);
                    load_switches.push((breaker, s));
                    s
                }
            };
            let u = v[l.a] - l.b.map_or(Cplx::default(), |j| v[j]);
            loads.push(FeederLoad::new(
                format!("load.{}.{k}", l.load),
                nodes[l.a],
                l.b.map_or(GROUND, |j| nodes[j]),
                Some(sw),
                circuit.frequency_hz,
                l.y_eq_s,
                l.v_base_v,
                l.law,
                u,
            )?);
        }
        if let Some(bank) = FeederLoad::bank(loads) {
            b.add(bank);
        }
        let regulators = circuit
            .regulators
            .iter()
            .map(|r| {
                let tap = ((circuit.transformers[r.transformer].taps[1] - 1.0) / settings.step_pu).round() as i32;
                TapControl { control: r.clone(), tap, timer_s: None, moved: false }
            })
            .collect::<Vec<_>>();
        let n = nodes.len();
        // The windows start holding the steady state's last cycle.
        let mut voltages = CycleWindow::new(n, circuit.frequency_hz, dt_s);
        voltages.fill_steady(v);
        let mut regulator_currents = CycleWindow::new(regulators.len(), circuit.frequency_hz, dt_s);
        let reg_i: Vec<Cplx> =
            regulators.iter().map(|r| branch_i[circuit.transformers[r.control.transformer].branch]).collect();
        regulator_currents.fill_steady(&reg_i);
        let mut source_currents = CycleWindow::new(3, circuit.frequency_hz, dt_s);
        source_currents.fill_steady(&source_i);
        let steps_per_cycle = ((1.0 / (circuit.frequency_hz * dt_s)).round() as usize).max(1);
        let nreg = regulators.len();
        Ok(Self {
            circuit,
            nodes,
            source,
            utility,
            branches,
            load_switches,
            regulators,
            settings,
            voltages,
            regulator_currents,
            source_currents,
            steps_per_cycle,
            steps: 0,
            current_phasors: vec![Cplx::default(); nreg],
            tap_changes: Vec::new(),
        })
    }

    /// After each network step: sample the phasor windows; once a cycle, run the tap controls.
    /// A tap change re-forms the regulator's ports and refactorizes the network. True at the
    /// end of each cycle (when phasor-based measurements are worth taking).
    pub fn after_step(&mut self, net: &mut Network) -> bool {
        let t = net.time_s();
        // `add` makes the feeder's nodes in one run: they are consecutive network nodes, so a
        // step's voltages are one slice.
        let first = self.nodes.first().and_then(|n| n.index()).unwrap_or(0);
        self.voltages.push(t, net.voltages()[first..first + self.nodes.len()].iter().copied());
        let (branches, circuit) = (net.get(self.branches), &self.circuit);
        self.regulator_currents.push(
            t,
            self.regulators.iter().map(|r| branches.currents(circuit.transformers[r.control.transformer].branch)[0]),
        );
        self.source_currents.push(t, net.get(self.source).currents());
        self.steps += 1;
        let cycle = self.steps.is_multiple_of(self.steps_per_cycle);
        if cycle && !self.settings.hold && self.voltages.full() {
            self.run_tap_controls(net);
        }
        cycle
    }

    fn run_tap_controls(&mut self, net: &mut Network) {
        let t = net.time_s();
        self.regulator_currents.phasors(&mut self.current_phasors);
        let s = self.settings;
        let mut changed = false;
        for (k, r) in self.regulators.iter_mut().enumerate() {
            let v_comp = r.control.compensated_v(self.voltages.phasor(r.control.node), self.current_phasors[k]);
            let direction = r.control.direction(v_comp);
            if direction == 0 {
                r.timer_s = None;
                r.moved = false;
                continue;
            }
            let since = *r.timer_s.get_or_insert(t);
            let wait = if r.moved { s.tap_delay_s } else { r.control.settings.delay_s };
            let next = (r.tap + direction).clamp(-s.max_tap, s.max_tap);
            if t - since >= wait - 1e-9 && next != r.tap {
                r.tap = next;
                r.moved = true;
                r.timer_s = Some(t);
                let tr = &mut self.circuit.transformers[r.control.transformer];
                tr.set_tap(r.tap, s.step_pu);
                let ports = tr.ports().iter().map(|p| p.iter().map(|&(i, c)| (self.nodes[i], c)).collect()).collect();
                net.get_mut(self.branches).set_ports(tr.branch, ports);
                self.tap_changes.push(TapChange {
                    t_s: t,
                    regulator: r.control.name.clone(),
                    tap: r.tap,
                    v_compensated_v: v_comp,
                });
                changed = true;
            }
        }
        if changed {
            net.invalidate_factors();
        }
    }

    /// Connect or disconnect a load (all its phases) by its breaker's name (`load.s890`).
    pub fn set_load(&self, net: &mut Network, name: &str, connected: bool) -> Result<(), PlantError> {
        let (_, s) = self
            .load_switches
            .iter()
            .find(|(n, _)| n == name)
            .ok_or_else(|| PlantError::new(PlantErrorKind::UnknownName { what: "breaker", name: name.into() }))?;
        net.set_switch(*s, connected);
        Ok(())
    }

    /// Every load breaker (`load.s890`) and its switch.
    pub fn load_switches(&self) -> impl Iterator<Item = (&str, SwitchId)> + '_ {
        self.load_switches.iter().map(|(n, s)| (n.as_str(), *s))
    }

    /// Every load breaker (`load.s890`) with its state.
    pub fn load_states<'a>(&'a self, net: &'a Network) -> impl Iterator<Item = (&'a str, bool)> + 'a {
        let state = net.switches();
        self.load_switches.iter().map(move |(n, s)| (n.as_str(), state.closed(*s)))
    }

    /// The fundamental phasor of every bus phase over the last cycle.
    pub fn bus_phasors(&self) -> Vec<BusPhasor> {
        let mut v = vec![Cplx::default(); self.nodes.len()];
        self.voltages.phasors(&mut v);
        bus_phasors(&self.circuit, &v)
    }

    /// The fundamental voltage magnitudes of a bus's phases over the last cycle [pu of their
    /// bases], phases the bus lacks as NaN; `None` for an unknown bus.
    pub fn bus_voltage_pu(&self, bus: &str) -> Option<[f64; 3]> {
        let nodes = [1, 2, 3].map(|p| self.circuit.node(bus, p));
        if nodes.iter().all(Option::is_none) {
            return None;
        }
        Some(nodes.map(|n| n.map_or(f64::NAN, |i| self.voltages.phasor(i).norm() / self.circuit.v_base_ln_v[i])))
    }

    /// The network nodes of a bus's phases 1, 2, 3 (`None` if it lacks one).
    pub fn bus3(&self, bus: &str) -> Option<[NodeId; 3]> {
        let n = |p| self.circuit.node(bus, p).map(|i| self.nodes[i]);
        Some([n(1)?, n(2)?, n(3)?])
    }

    /// The circuit.
    pub fn circuit(&self) -> &FeederCircuit {
        &self.circuit
    }

    /// Tap positions of every regulator control.
    pub fn taps(&self) -> impl Iterator<Item = (&str, i32)> + '_ {
        self.regulators.iter().map(|r| (r.control.name.as_str(), r.tap))
    }

    /// Every tap change so far.
    pub fn tap_changes(&self) -> &[TapChange] {
        &self.tap_changes
    }

    /// The utility breaker, when the feeder has one.
    pub fn utility(&self) -> Option<SwitchId> {
        self.utility
    }

    /// The feeder's source (to scale its EMF: a remote sag).
    pub fn source(&self) -> Handle<ThreePhaseSource> {
        self.source
    }

    /// Power the source delivers into its bus over the last cycle [VA] (fundamental).
    pub fn source_power_va(&self) -> Cplx {
        let mut i = [Cplx::default(); 3];
        self.source_currents.phasors(&mut i);
        self.circuit.source.nodes.iter().zip(i).map(|(&n, i)| self.voltages.phasor(n) * i.conj()).sum()
    }

    /// The bus the angles are reported against and the source feeds (800).
    pub fn substation_bus(&self) -> &str {
        &self.circuit.nodes[self.circuit.reference_node].bus
    }
}
