//! The feeder as circuit elements between numbered nodes, one node per bus and phase. The phasor
//! power flow ([`super::powerflow`]) and the EMT network ([`crate::plant::feeder_plant`]) are
//! both built from this one description, so their steady states are those of the same circuit.
//!
//! Every series element (a line's series impedance, a transformer's leakage) is a *multiport*:
//! port voltages `u = A v` (each port a weighted sum of node voltages), `u = R i + L di/dt`
//! with coupled `R`, `L` matrices, and node injections `-A^T i`. A line's port is `v_from - v_to`
//! per phase; a transformer's is `v_hv / n - v_lv` per winding pair, with the ideal ratio `n`
//! and the leakage referred to the low-voltage winding (docs/models/ieee34.md).

use super::model::{Connection, FeederData, FeederError, LoadModel, Terminal};
use num_complex::Complex64 as Cplx;
use std::collections::HashMap;
use std::f64::consts::TAU;

/// Index of a node (a bus phase) of the circuit; ground is `None` where a node is optional.
pub type NodeIx = usize;

/// One port's voltage as `sum coefficient * node voltage`.
pub type PortTerms = Vec<(NodeIx, f64)>;

/// A series multiport: `u = A v`, `u = R i + L di/dt` (row-major `k x k` matrices).
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    /// Element name (`line.l1`, `transformer.xfm1`).
    pub name: String,
    /// The ports.
    pub ports: Vec<PortTerms>,
    /// Resistance matrix [ohm].
    pub r_ohm: Vec<f64>,
    /// Inductance matrix [H].
    pub l_h: Vec<f64>,
}

/// Shunt capacitance from nodes to ground (a Maxwell matrix, row-major).
#[derive(Debug, Clone, PartialEq)]
pub struct Shunt {
    /// Element name.
    pub name: String,
    /// The nodes.
    pub nodes: Vec<NodeIx>,
    /// Capacitance matrix [F].
    pub c_f: Vec<f64>,
}

/// How a load element's admittance scales with its voltage: the load draws
/// `scale(v) * Y_eq * V`, `v = |V| / V_base` (OpenDSS Load models 1, 2 and 5 with their
/// low- and high-voltage regions, Load.pas `DoConstantPQLoad` / `DoConstantILoad`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VoltageLaw {
    /// Constant PQ, I or Z.
    pub model: LoadModel,
    /// Below this [pu]: constant impedance at the rated admittance.
    pub vlow_pu: f64,
    /// From `vlow_pu` to this [pu]: the current interpolated linearly in `|V|`.
    pub vmin_pu: f64,
    /// Above this [pu]: constant impedance at the admittance of `vmax_pu`.
    pub vmax_pu: f64,
}

impl VoltageLaw {
    /// The admittance scale at `|V|^2 = v2_pu` [pu^2]: [`VoltageLaw::scale`] at its square root,
    /// without taking the root where the law does not need it (constant Z; constant PQ above
    /// `vmin_pu`, where the scale is `1 / |V|^2`): a load element's per-step estimate.
    pub fn scale_of_square(&self, v2_pu: f64) -> f64 {
        self.scale_of_square_as(self.model, v2_pu)
    }

    /// [`VoltageLaw::scale_of_square`] with the model given: a caller that steps a run of one
    /// model passes it as a constant, and the match folds away.
    #[inline(always)]
    pub fn scale_of_square_as(&self, model: LoadModel, v2_pu: f64) -> f64 {
        match model {
            LoadModel::ConstantZ => 1.0,
            LoadModel::ConstantPq if v2_pu > self.vmin_pu * self.vmin_pu => {
                1.0 / v2_pu.min(self.vmax_pu * self.vmax_pu)
            }
            _ => self.scale(v2_pu.sqrt()),
        }
    }

    /// The admittance scale at voltage `v_pu`.
    pub fn scale(&self, v_pu: f64) -> f64 {
        // The current magnitude [pu of the rated current] the model draws at the lower limit.
        let (i_min, exponent) = match self.model {
            LoadModel::ConstantZ => return 1.0,
            LoadModel::ConstantPq => (1.0 / self.vmin_pu, 2),
            LoadModel::ConstantI => (1.0, 1),
        };
        if v_pu <= self.vlow_pu {
            1.0
        } else if v_pu <= self.vmin_pu {
            let i = self.vlow_pu + (i_min - self.vlow_pu) * (v_pu - self.vlow_pu) / (self.vmin_pu - self.vlow_pu);
            i / v_pu
        } else {
            // `powi` with a run-time exponent is a libm call; these are the same products.
            let v = v_pu.min(self.vmax_pu);
            1.0 / if exponent == 2 { v * v } else { v }
        }
    }
}

/// One phase element of a load: between node `a` and node `b` (ground when `None`).
#[derive(Debug, Clone, PartialEq)]
pub struct LoadPhase {
    /// The load's name (`s890`), shared by its phases.
    pub load: String,
    /// First node.
    pub a: NodeIx,
    /// Second node; `None` for ground.
    pub b: Option<NodeIx>,
    /// Admittance drawing the rated power at the rated voltage, `S* / V_base^2` [S].
    pub y_eq_s: Cplx,
    /// Rated voltage of the element [V rms].
    pub v_base_v: f64,
    /// Voltage dependence.
    pub law: VoltageLaw,
}

/// The Thevenin source: EMF behind a series R-L in each phase.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    /// Its three nodes (phases 1, 2, 3 of the source bus).
    pub nodes: [NodeIx; 3],
    /// Phase-1 EMF, line to neutral [V rms phasor]; phases 2 and 3 lag by 120 and 240 degrees.
    pub emf_v: Cplx,
    /// Series resistance [ohm].
    pub r_ohm: f64,
    /// Series inductance [H].
    pub l_h: f64,
}

/// A transformer's windings, kept so that a tap change can rebuild its ports.
#[derive(Debug, Clone, PartialEq)]
pub struct TransformerPorts {
    /// Name (`reg1a`).
    pub name: String,
    /// Its series element in [`FeederCircuit::branches`].
    pub branch: usize,
    /// High-voltage (winding 1) side of every port, unit coefficients.
    pub hv: Vec<PortTerms>,
    /// Low-voltage (winding 2) side of every port.
    pub lv: Vec<PortTerms>,
    /// Rated winding voltages [V rms across one winding].
    pub winding_v: [f64; 2],
    /// Taps [pu] of windings 1 and 2.
    pub taps: [f64; 2],
}

impl TransformerPorts {
    /// The ideal ratio `n = (V_1 tap_1) / (V_2 tap_2)`.
    pub fn ratio(&self) -> f64 {
        self.winding_v[0] * self.taps[0] / (self.winding_v[1] * self.taps[1])
    }

    /// Winding 2's tap at `position` steps of `step_pu` (a regulator's tap).
    pub fn set_tap(&mut self, position: i32, step_pu: f64) {
        self.taps[1] = 1.0 + step_pu * position as f64;
    }

    /// The ports for the present taps: `u = v_hv / n - v_lv`.
    pub fn ports(&self) -> Vec<PortTerms> {
        let n = self.ratio();
        self.hv
            .iter()
            .zip(&self.lv)
            .map(|(hv, lv)| hv.iter().map(|&(i, c)| (i, c / n)).chain(lv.iter().map(|&(i, c)| (i, -c))).collect())
            .collect()
    }
}

/// A regulator control (OpenDSS RegControl on winding 2) and the transformer it taps.
#[derive(Debug, Clone, PartialEq)]
pub struct RegulatorControl {
    /// Control name (`creg1a`).
    pub name: String,
    /// Index into [`FeederCircuit::transformers`].
    pub transformer: usize,
    /// The controlled node (winding 2, line to ground).
    pub node: NodeIx,
    /// Band centre and width [V on the PT secondary], PT ratio, CT primary [A], line-drop
    /// compensator R and X [V], time delay [s].
    pub settings: super::model::Regulator,
}

impl RegulatorControl {
    /// OpenDSS RegControl's compensated voltage [V on the PT secondary]: the controlled node's
    /// voltage over the PT ratio minus the line-drop compensator's `(R + jX) I / CT`, from the
    /// node voltage and the regulator's output current (phasors).
    pub fn compensated_v(&self, v_node: Cplx, i_out: Cplx) -> f64 {
        let c = &self.settings;
        (v_node / c.pt_ratio - Cplx::new(c.r_v, c.x_v) * (i_out / c.ct_primary_a)).norm()
    }

    /// Which way the tap must move for a compensated voltage: 1 up, -1 down, 0 in the band.
    pub fn direction(&self, v_compensated_v: f64) -> i32 {
        let c = &self.settings;
        if v_compensated_v < c.vreg_v - c.band_v / 2.0 {
            1
        } else if v_compensated_v > c.vreg_v + c.band_v / 2.0 {
            -1
        } else {
            0
        }
    }
}

/// A bus phase.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct NodeName {
    /// Bus, lowercase.
    pub bus: String,
    /// Phase, 1..3.
    pub phase: u8,
}

/// The feeder as circuit elements.
#[derive(Debug, Clone, PartialEq)]
pub struct FeederCircuit {
    /// Frequency [Hz].
    pub frequency_hz: f64,
    /// Node names, by index.
    pub nodes: Vec<NodeName>,
    /// Line-to-neutral voltage base of each node [V rms].
    pub v_base_ln_v: Vec<f64>,
    /// The source.
    pub source: Source,
    /// Series elements (lines and transformers).
    pub branches: Vec<Branch>,
    /// Shunt capacitances (line charging, capacitor banks).
    pub shunts: Vec<Shunt>,
    /// Load phases.
    pub loads: Vec<LoadPhase>,
    /// Transformers (their series elements are in `branches`).
    pub transformers: Vec<TransformerPorts>,
    /// Regulator controls.
    pub regulators: Vec<RegulatorControl>,
    /// The node angles are reported against: phase 1 of the bus the source's transformer feeds
    /// (bus 800 of the IEEE feeder), or of the source bus.
    pub reference_node: NodeIx,
}

fn circuit_error(class: &str, name: &str, message: String) -> FeederError {
    FeederError::Bad { file: Default::default(), line: 0, class: class.into(), name: name.into(), message }
}

impl FeederCircuit {
    /// Scale every load's power by `k` at its own power factor and voltage law.
    pub fn scale_loads(&mut self, k: f64) {
        for l in &mut self.loads {
            l.y_eq_s *= k;
        }
    }

    /// The circuit of a feeder at `frequency_hz`.
    pub fn new(data: &FeederData, frequency_hz: f64) -> Result<Self, FeederError> {
        let w = TAU * frequency_hz;
        let mut nodes: Vec<NodeName> = Vec::new();
        let mut index: HashMap<NodeName, NodeIx> = HashMap::new();
        let mut node = |bus: &str, phase: u8| -> NodeIx {
            let key = NodeName { bus: bus.to_string(), phase };
            *index.entry(key.clone()).or_insert_with(|| {
                nodes.push(key);
                nodes.len() - 1
            })
        };
        let (kv, pu, angle_deg, mva_sc) = data.source;
        let source_nodes = [node("sourcebus", 1), node("sourcebus", 2), node("sourcebus", 3)];
        // OpenDSS Vsource: Z1 = kV^2 / MVAsc3 with X1/R1 = 4 (its default); the zero sequence
        // does not matter behind the substation's delta winding.
        let z1 = kv * kv / mva_sc;
        let r1 = z1 / 17f64.sqrt();
        let source = Source {
            nodes: source_nodes,
            emf_v: Cplx::from_polar(kv * 1e3 / 3f64.sqrt() * pu, angle_deg.to_radians()),
            r_ohm: r1,
            l_h: 4.0 * r1 / w,
        };
        let mut terminal_nodes = |t: &Terminal| -> Vec<NodeIx> { t.phases.iter().map(|&p| node(&t.bus, p)).collect() };

        let mut branches = Vec::new();
        let mut shunts = Vec::new();
        for l in &data.lines {
            let (from, to) = (terminal_nodes(&l.from), terminal_nodes(&l.to));
            let k = l.r_ohm_per_m.len();
            if from.len() != k || to.len() != k {
                return Err(circuit_error(
                    "line",
                    &l.name,
                    format!("{} phases at its buses but {k}x{k} impedance matrices", from.len().min(to.len())),
                ));
            }
            let flat = |m: &Vec<Vec<f64>>, scale: f64| -> Vec<f64> { m.iter().flatten().map(|v| v * scale).collect() };
            branches.push(Branch {
                name: format!("line.{}", l.name),
                ports: (0..k).map(|p| vec![(from[p], 1.0), (to[p], -1.0)]).collect(),
                r_ohm: flat(&l.r_ohm_per_m, l.length_m),
                l_h: flat(&l.x_ohm_per_m, l.length_m / w),
            });
            let half_c = flat(&l.c_f_per_m, l.length_m / 2.0);
            if half_c.iter().any(|c| *c != 0.0) {
                for (end, nodes) in [("from", from), ("to", to)] {
                    shunts.push(Shunt { name: format!("line.{}.{end}", l.name), nodes, c_f: half_c.clone() });
                }
            }
        }
        // One shunt per node set: the charging of every line end at a bus (and its capacitor
        // bank) is a single coupled capacitance there, one companion instead of several.
        let mut merged: Vec<Shunt> = Vec::new();
        for sh in shunts.drain(..) {
            match merged.iter_mut().find(|m| m.nodes == sh.nodes) {
                Some(m) => m.c_f.iter_mut().zip(&sh.c_f).for_each(|(a, b)| *a += b),
                None => merged.push(Shunt { name: format!("shunt.{}", sh.name), ..sh }),
            }
        }
        let mut shunts = merged;
        for c in &data.capacitors {
            let nodes = terminal_nodes(&c.terminal);
            // kvar at rated kV across the bank: per phase C = Q / (w V_LL^2) for a wye bank.
            let c_phase = c.kvar * 1e3 / (w * (c.kv * 1e3).powi(2));
            let k = nodes.len();
            let c_f = (0..k * k).map(|i| if i % (k + 1) == 0 { c_phase } else { 0.0 }).collect();
            shunts.push(Shunt { name: format!("capacitor.{}", c.name), nodes, c_f });
        }
        let mut transformers = Vec::new();
        for t in &data.transformers {
            let sides: Vec<(Vec<PortTerms>, f64)> = t
                .windings
                .iter()
                .map(|(term, conn, kv, _)| {
                    let n = terminal_nodes(term);
                    let k = t.phases as usize;
                    if n.len() < k {
                        return Err(circuit_error(
                            "transformer",
                            &t.name,
                            format!("bus {} has {} phases, expected {k}", term.bus, n.len()),
                        ));
                    }
                    Ok(match (conn, k) {
                        // OpenDSS's delta lags: winding k from phase k to phase k-1, so a
                        // delta-wye bank's low side lags its high side by 30 degrees.
                        (Connection::Delta, 3) => {
                            ((0..3).map(|p| vec![(n[p], 1.0), (n[(p + 2) % 3], -1.0)]).collect(), kv * 1e3)
                        }
                        (Connection::Wye, 3) => ((0..3).map(|p| vec![(n[p], 1.0)]).collect(), kv * 1e3 / 3f64.sqrt()),
                        (Connection::Delta, _) if n.len() >= 2 => (vec![vec![(n[0], 1.0), (n[1], -1.0)]], kv * 1e3),
                        _ => (vec![vec![(n[0], 1.0)]], kv * 1e3),
                    })
                })
                .collect::<Result<_, _>>()?;
            let [(hv, v1), (lv, v2)]: [(Vec<PortTerms>, f64); 2] =
                sides.try_into().map_err(|_| circuit_error("transformer", &t.name, "expected two windings".into()))?;
            let k = hv.len();
            let z_base = v2 * v2 / (t.kva * 1e3 / k as f64);
            let r = (t.r_pct[0] + t.r_pct[1]) / 100.0 * z_base;
            let l = t.x_pct / 100.0 * z_base / w;
            let diag = |x: f64| (0..k * k).map(|i| if i % (k + 1) == 0 { x } else { 0.0 }).collect::<Vec<_>>();
            let ports = TransformerPorts {
                name: t.name.clone(),
                branch: branches.len(),
                hv,
                lv,
                winding_v: [v1, v2],
                taps: [t.windings[0].3, t.windings[1].3],
            };
            branches.push(Branch {
                name: format!("transformer.{}", t.name),
                ports: ports.ports(),
                r_ohm: diag(r),
                l_h: diag(l),
            });
            transformers.push(ports);
        }
        let mut loads = Vec::new();
        for l in &data.loads {
            let n = terminal_nodes(&l.terminal);
            let phases = l.phases as usize;
            let law = VoltageLaw { model: l.model, vlow_pu: l.vlow_pu, vmin_pu: l.vmin_pu, vmax_pu: l.vmax_pu };
            let s_phase = Cplx::new(l.kw, l.kvar) * (1e3 / phases as f64);
            // OpenDSS Load.UpdateVoltageBases: delta elements and single-phase loads at kV,
            // wye elements of 2- and 3-phase loads at kV / sqrt 3.
            let v_base = match (l.connection, phases) {
                (Connection::Wye, 2 | 3) => l.kv * 1e3 / 3f64.sqrt(),
                _ => l.kv * 1e3,
            };
            let elements: Vec<(NodeIx, Option<NodeIx>)> = match (l.connection, phases) {
                (Connection::Wye, _) => n.iter().take(phases).map(|&a| (a, None)).collect(),
                (Connection::Delta, 1) if n.len() >= 2 => vec![(n[0], Some(n[1]))],
                (Connection::Delta, 3) if n.len() == 3 => (0..3).map(|p| (n[p], Some(n[(p + 1) % 3]))).collect(),
                _ => {
                    return Err(circuit_error(
                        "load",
                        &l.name,
                        format!("a {phases}-phase delta load needs 2 or 3 nodes, bus has {}", n.len()),
                    ))
                }
            };
            for (a, b) in elements {
                loads.push(LoadPhase {
                    load: l.name.clone(),
                    a,
                    b,
                    y_eq_s: s_phase.conj() / (v_base * v_base),
                    v_base_v: v_base,
                    law,
                });
            }
        }
        let regulators =
            data.regulators
                .iter()
                .map(|r| {
                    let t = transformers.iter().position(|t: &TransformerPorts| t.name == r.transformer).ok_or_else(
                        || circuit_error("regcontrol", &r.name, format!("no transformer {}", r.transformer)),
                    )?;
                    let node = transformers[t].lv[0][0].0;
                    Ok(RegulatorControl { name: r.name.clone(), transformer: t, node, settings: r.clone() })
                })
                .collect::<Result<Vec<_>, FeederError>>()?;

        let v_base_ln_v = voltage_bases(&nodes, &source_nodes, kv * 1e3, &branches, &transformers);
        if let Some(i) = v_base_ln_v.iter().position(|v| !v.is_finite()) {
            return Err(circuit_error(
                "bus",
                &nodes[i].bus,
                "not connected to the source by lines or transformers".into(),
            ));
        }
        let reference_node = transformers
            .iter()
            .find(|t| t.hv.iter().flatten().any(|(n, _)| source_nodes.contains(n)))
            .map_or(source_nodes[0], |t| t.lv[0][0].0);
        Ok(Self {
            frequency_hz,
            nodes,
            v_base_ln_v,
            source,
            branches,
            shunts,
            loads,
            transformers,
            regulators,
            reference_node,
        })
    }

    /// The node of a bus phase.
    pub fn node(&self, bus: &str, phase: u8) -> Option<NodeIx> {
        self.nodes.iter().position(|n| n.bus == bus && n.phase == phase)
    }

    /// Buses in order of first appearance.
    pub fn buses(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for n in &self.nodes {
            if !out.contains(&n.bus.as_str()) {
                out.push(&n.bus);
            }
        }
        out
    }
}

/// Every node's line-to-neutral base: the source's kV, carried along lines and across
/// transformers by their rated ratio (what OpenDSS's CalcVoltageBases picks from its list).
fn voltage_bases(
    nodes: &[NodeName],
    source: &[NodeIx; 3],
    source_kv_ll_v: f64,
    branches: &[Branch],
    transformers: &[TransformerPorts],
) -> Vec<f64> {
    let mut base = vec![f64::NAN; nodes.len()];
    let bus_of = |i: NodeIx| nodes[i].bus.as_str();
    let set_bus = |base: &mut Vec<f64>, bus: &str, v: f64| {
        for (i, n) in nodes.iter().enumerate() {
            if n.bus == bus {
                base[i] = v;
            }
        }
    };
    set_bus(&mut base, bus_of(source[0]), source_kv_ll_v / 3f64.sqrt());
    let tx_branch: Vec<usize> = transformers.iter().map(|t| t.branch).collect();
    loop {
        let mut changed = false;
        for (bi, b) in branches.iter().enumerate() {
            let (ends, ratio) = match transformers.iter().find(|t| t.branch == bi) {
                Some(t) => {
                    // Per-winding ratio; a delta winding's volts are line to line.
                    let hv_ll = t.hv[0].len() == 2;
                    let lv_ll = t.lv[0].len() == 2;
                    let to_ln = |v: f64, ll: bool| if ll { v / 3f64.sqrt() } else { v };
                    ((t.hv[0][0].0, t.lv[0][0].0), to_ln(t.winding_v[0], hv_ll) / to_ln(t.winding_v[1], lv_ll))
                }
                None if !tx_branch.contains(&bi) => ((b.ports[0][0].0, b.ports[0][1].0), 1.0),
                None => continue,
            };
            let (a, c) = ends;
            if base[a].is_finite() && !base[c].is_finite() {
                let v = base[a] / ratio;
                set_bus(&mut base, bus_of(c), v);
                changed = true;
            } else if base[c].is_finite() && !base[a].is_finite() {
                let v = base[c] * ratio;
                set_bus(&mut base, bus_of(a), v);
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    base
}

/// The steady-state phasor of one bus phase, as the golden OpenDSS files list it.
#[derive(Debug, Clone, PartialEq)]
pub struct BusPhasor {
    /// Bus.
    pub bus: String,
    /// Phase (1..3).
    pub node: u8,
    /// Magnitude [pu of `kv_base_ln`].
    pub v_pu: f64,
    /// Angle [deg], relative to the circuit's reference node.
    pub angle_deg: f64,
    /// Magnitude [V rms, line to neutral].
    pub v_volts_ln: f64,
    /// Base [kV, line to neutral].
    pub kv_base_ln: f64,
}

impl BusPhasor {
    /// The CSV header of [`BusPhasor::csv_row`], the golden files' columns.
    pub const CSV_HEADER: &'static str = "bus,node,v_pu,angle_deg,v_volts_LN,kv_base_LN";

    /// One CSV row.
    pub fn csv_row(&self) -> String {
        format!(
            "{},{},{:.6},{:.4},{:.3},{:.6}",
            self.bus, self.node, self.v_pu, self.angle_deg, self.v_volts_ln, self.kv_base_ln
        )
    }
}

/// The table of every node's phasor from node voltages [V rms phasors].
pub fn bus_phasors(circuit: &FeederCircuit, v: &[Cplx]) -> Vec<BusPhasor> {
    let reference = v[circuit.reference_node].arg();
    circuit
        .nodes
        .iter()
        .zip(v)
        .zip(&circuit.v_base_ln_v)
        .map(|((n, v), base)| {
            let mut angle = (v.arg() - reference).to_degrees();
            if angle > 180.0 {
                angle -= 360.0;
            } else if angle <= -180.0 {
                angle += 360.0;
            }
            BusPhasor {
                bus: n.bus.clone(),
                node: n.phase,
                v_pu: v.norm() / base,
                angle_deg: angle,
                v_volts_ln: v.norm(),
                kv_base_ln: base / 1e3,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The scale from `|V|^2` is the scale at `|V|`, in every region of every model.
    #[test]
    fn scale_of_the_square_is_the_scale_of_the_magnitude() {
        for model in [LoadModel::ConstantPq, LoadModel::ConstantI, LoadModel::ConstantZ] {
            let law = VoltageLaw { model, vlow_pu: 0.5, vmin_pu: 0.95, vmax_pu: 1.05 };
            for k in 0..=300 {
                let v = 0.005 * k as f64;
                let (a, b) = (law.scale(v), law.scale_of_square(v * v));
                assert!((a - b).abs() <= 1e-14 * a.abs().max(1.0), "{model:?} at {v} pu: {a} vs {b}");
            }
        }
    }
}
