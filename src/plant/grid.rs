//! The grid a unit connects to, and the unit's transformer to it: a stiff grid (Thevenin
//! equivalent), the MATLAB study's 25 kV feeder with its load in front of one, or the IEEE
//! 34-bus feeder. Each is built in the steady state of the unit's injection, so a run starts
//! where it would have settled.

use super::components::{dq_to_abc, Breaker, Capacitor, CoupledRl, Cplx, SeriesRl, ThreePhaseSource};
use super::error::{check, PlantError, PlantErrorKind};
use super::feeder::emt::{load_circuit, starting_point, FeederNetwork};
use super::feeder::powerflow::{self, Injection};
use super::feeder::FeederCircuit;
use super::feeder_plant::FeederPlantParams;
use super::network::{Handle, NetworkBuilder, NodeId, SwitchId, GROUND};
use super::unit::Bases;

/// Which grid, and its data.
#[derive(Debug, Clone, PartialEq)]
pub enum GridParams {
    /// A stiff grid behind the unit's transformer (`smib`).
    Stiff(StiffGrid),
    /// The 25 kV feeder with its load, then a stiff grid (`windfarm_25kv`).
    Feeder25kV(StiffGrid, FeederParams),
    /// The IEEE 34-bus feeder, its source in place of the stiff grid (`ieee34_dfig`).
    Ieee34(Ieee34Connection),
    /// A local load at the point of common coupling, and a utility breaker to a stiff grid
    /// (`battery_island`).
    Island(StiffGrid, IslandParams),
}

/// The point of common coupling of an island: its loads, and the breaker to the utility.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IslandParams {
    /// The local load at 1 pu voltage (constant impedance), behind `load_breaker` [W].
    pub load_p_w: f64,
    /// Its reactive power [var].
    pub load_q_var: f64,
    /// A second load behind `step_load_breaker`, open at the start (a load step) [W].
    pub step_load_p_w: f64,
    /// Its reactive power [var].
    pub step_load_q_var: f64,
}

/// The breaker between an island and its utility: the islanding command.
pub const UTILITY_BREAKER: &str = "utility";

/// A Thevenin equivalent grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StiffGrid {
    /// Short-circuit power over the unit's rating (a 230 kV grid: 20).
    pub short_circuit_ratio: f64,
    /// X/R (10).
    pub x_over_r: f64,
}

/// A medium-voltage feeder (pi-section line), a constant-impedance load at its wind-farm end
/// behind a breaker (`load_breaker`), and the transformer to the grid at its other end.
#[derive(Debug, Clone, PartialEq)]
pub struct FeederParams {
    /// Feeder voltage [V rms line-to-line] (25 kV).
    pub v_rms_ll_v: f64,
    /// Length [km] (30).
    pub length_km: f64,
    /// Positive-sequence resistance [ohm/km].
    pub line_r_ohm_per_km: f64,
    /// Positive-sequence inductance [H/km].
    pub line_l_h_per_km: f64,
    /// Positive-sequence capacitance [F/km]; 0 for a short-line model (series impedance only).
    pub line_c_f_per_km: f64,
    /// Load active power at 1 pu voltage [W].
    pub load_p_w: f64,
    /// Load reactive power at 1 pu voltage [var].
    pub load_q_var: f64,
    /// Grid transformer (feeder to the HV grid) reactance [pu of the rating].
    pub hv_transformer_x_pu: f64,
    /// Grid transformer resistance [pu of the rating].
    pub hv_transformer_r_pu: f64,
}

/// The IEEE 34-bus feeder and where its units join it.
#[derive(Debug, Clone, PartialEq)]
pub struct Ieee34Connection {
    /// The feeder (its data, taps, fault bus and resistance).
    pub feeder: FeederPlantParams,
    /// Each unit's bus, in the order of the plant's units.
    pub sites: Vec<FeederSite>,
    /// A utility breaker ([`UTILITY_BREAKER`]) between the utility's source and the substation
    /// (the microgrid's point of common coupling).
    pub utility_breaker: bool,
}

/// Where a unit's transformer joins a feeder.
#[derive(Debug, Clone, PartialEq)]
pub struct FeederSite {
    /// The bus its high side joins (`848`).
    pub bus: String,
    /// High-side rated voltage of the unit's transformer [V rms line to line] (24.9 kV): both
    /// windings grounded wye, so the feeder sees no phase shift.
    pub hv_v_rms_ll_v: f64,
}

/// What the feeder around the unit shows, fundamental over the last cycle (IEEE feeder only).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FeederMeasurements {
    /// Mean phase voltage of the substation bus (800) [pu].
    pub substation_v_pu: f64,
    /// Active power the grid delivers into the feeder [MW] (negative: the feeder exports).
    pub substation_p_mw: f64,
    /// Reactive power the grid delivers [Mvar].
    pub substation_q_mvar: f64,
    /// Mean phase voltage of the fault bus (890) [pu].
    pub fault_bus_v_pu: f64,
    /// Mean phase voltage of each unit's bus, in the order of the units, when the feeder has
    /// several (the microgrid: 848, 832, 890) [pu].
    pub site_v_pu: [f64; MAX_SITES],
}

/// The most units a feeder takes: one of each kind.
pub const MAX_SITES: usize = 3;

/// A unit's steady state as its connection sees it, in the unit's per unit and its PLL frame
/// (terminal voltage on the d axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Connection {
    /// The unit's per-unit bases.
    pub bases: Bases,
    /// Rated line-to-line voltage of the unit's terminals [V rms].
    pub v_rms_ll_v: f64,
    /// Frequency [Hz].
    pub frequency_hz: f64,
    /// The transformer's leakage impedance [pu].
    pub z_transformer: Cplx,
    /// Current from the terminals towards the grid [pu].
    pub i_out: Cplx,
    /// Voltage behind the transformer's leakage (its grid side, referred) [pu].
    pub v_hv: Cplx,
}

impl GridParams {
    /// Check the grid's own parameters.
    pub fn validate(&self) -> Result<(), PlantError> {
        match self {
            Self::Island(_, i) if i.load_p_w < 0.0 || i.step_load_p_w < 0.0 => {
                check(false, "grid", "load_p_w", i.load_p_w.min(i.step_load_p_w), "loads >= 0 [W]")
            }
            Self::Stiff(g) | Self::Feeder25kV(g, _) | Self::Island(g, _) => check(
                g.short_circuit_ratio > 1.0,
                "grid",
                "short_circuit_ratio",
                g.short_circuit_ratio,
                "a ratio above 1",
            ),
            Self::Ieee34(_) => Ok(()),
        }
    }
}

/// The IEEE feeder's circuit and power flow with every unit's injection at its bus, when the
/// grid is that feeder: each unit's terminal voltage magnitude is iterated until the power flow
/// gives the voltage its steady state assumed behind its transformer (`op(u, v)`: unit `u`'s
/// steady state at terminal voltage `v`). Returns the states, each unit's rotation from its PLL
/// frame to the feeder's angle, the circuit and the power flow.
pub fn feeder_operating_point<T>(
    c: &Ieee34Connection,
    frequency_hz: f64,
    ratings_va: &[f64],
    op: impl Fn(usize, f64) -> Result<(T, Connection), PlantError>,
) -> Result<(Vec<T>, Vec<Cplx>, FeederCircuit, powerflow::PowerFlow), PlantError> {
    let mut circuit = load_circuit(&c.feeder.script, frequency_hz)?;
    circuit.scale_loads(c.feeder.load_scale);
    let mut sites = Vec::with_capacity(c.sites.len());
    for site in &c.sites {
        let nodes: Vec<usize> =
            (1..=3).map(|ph| circuit.node(&site.bus, ph)).collect::<Option<_>>().ok_or_else(|| {
                PlantError::new(PlantErrorKind::UnknownName { what: "three-phase feeder bus", name: site.bus.clone() })
            })?;
        sites.push(nodes);
    }
    let mut v_mag = vec![1.0; sites.len()];
    for _ in 0..50 {
        let mut states = Vec::with_capacity(sites.len());
        let mut injections: Vec<Injection> = Vec::new();
        for (u, nodes) in sites.iter().enumerate() {
            let (state, o) = op(u, v_mag[u])?;
            // Power delivered into the feeder bus, per phase [VA].
            let s_phase = o.v_hv * o.i_out.conj() * (ratings_va[u] / 3.0);
            injections.extend(nodes.iter().map(|&node| Injection { node, s_va: s_phase }));
            states.push((state, o));
        }
        let pf = starting_point(&mut circuit, &injections, &c.feeder.taps)?;
        let v_bus_pu: Vec<f64> =
            sites.iter().map(|nodes| pf.v[nodes[0]].norm() / circuit.v_base_ln_v[nodes[0]]).collect();
        let settled = states.iter().zip(&v_bus_pu).all(|((_, o), v)| (v - o.v_hv.norm()).abs() < 1e-9);
        if settled {
            let rotations = sites
                .iter()
                .zip(&states)
                .map(|(nodes, (_, o))| Cplx::from_polar(1.0, pf.v[nodes[0]].arg() - o.v_hv.arg()))
                .collect();
            return Ok((states.into_iter().map(|(s, _)| s).collect(), rotations, circuit, pf));
        }
        for ((v, (_, o)), v_bus) in v_mag.iter_mut().zip(&states).zip(&v_bus_pu) {
            *v *= v_bus / o.v_hv.norm();
        }
    }
    let buses: Vec<&str> = c.sites.iter().map(|s| s.bus.as_str()).collect();
    let message =
        format!("no joint steady state for the units at buses {}: their voltages did not settle", buses.join(", "));
    Err(PlantError::new(PlantErrorKind::Feeder(message)))
}

/// A unit at its place in the network: its terminal bus, its steady state as the grid sees it,
/// and the rotation from its frame to the network's angle.
#[derive(Debug, Clone, Copy)]
pub struct UnitAt {
    /// The terminal bus.
    pub terminal: [NodeId; 3],
    /// Its steady state at the connection.
    pub connection: Connection,
    /// `e^{j angle}` from its frame to the network's.
    pub rotation: Cplx,
}

/// The IEEE feeder in its power flow's steady state, each unit's transformer from its terminals
/// to its site's bus (grounded wye both sides: an ideal ratio and the leakage referred to the
/// unit's side, `u = v_hv / n - v_terminal`, its current into the terminals `-i_out`).
fn add_ieee34(
    b: &mut NetworkBuilder,
    ieee: &Ieee34Connection,
    units: &[UnitAt],
    circuit: FeederCircuit,
    pf: &powerflow::PowerFlow,
    dt_s: f64,
) -> Result<GridSide, PlantError> {
    let utility = ieee.utility_breaker.then_some(UTILITY_BREAKER);
    let feeder = FeederNetwork::add(b, circuit, pf, dt_s, ieee.feeder.taps, utility)?;
    let unknown =
        |what: &'static str, name: &str| PlantError::new(PlantErrorKind::UnknownName { what, name: name.into() });
    let fault_bus =
        feeder.bus3(&ieee.feeder.fault_bus).ok_or_else(|| unknown("three-phase feeder bus", &ieee.feeder.fault_bus))?;
    if units.len() != ieee.sites.len() {
        let message = format!("{} units and {} feeder sites", units.len(), ieee.sites.len());
        return Err(PlantError::new(PlantErrorKind::Structure(message)));
    }
    for (unit, site) in units.iter().zip(&ieee.sites) {
        let UnitAt { terminal, connection: c, rotation } = *unit;
        let Connection { bases, z_transformer: z_t, i_out: i_gen, .. } = c;
        let to_abc = |x: Cplx, base: f64| dq_to_abc(x * rotation * base, 0.0);
        let hv = feeder.bus3(&site.bus).ok_or_else(|| unknown("three-phase feeder bus", &site.bus))?;
        let n = site.hv_v_rms_ll_v / c.v_rms_ll_v;
        let ports = (0..3).map(|k| vec![(hv[k], 1.0 / n), (terminal[k], -1.0)]).collect();
        let diag = |x: f64| [x, 0.0, 0.0, 0.0, x, 0.0, 0.0, 0.0, x];
        let (u0, i0) = (to_abc(-z_t * i_gen, bases.v), to_abc(-i_gen, bases.i));
        let name = if units.len() == 1 { "transformer".to_string() } else { format!("transformer_{}", site.bus) };
        b.add(
            CoupledRl::new(name, ports, &diag(z_t.re * bases.z), &diag(z_t.im * bases.z / bases.w))?
                .damped()
                .with_initial(&u0, &i0),
        );
    }
    let mut breakers: Vec<(String, SwitchId)> = feeder.load_switches().map(|(n, s)| (n.to_string(), s)).collect();
    let utility = feeder.utility();
    breakers.extend(utility.map(|sw| (UTILITY_BREAKER.to_string(), sw)));
    Ok(GridSide { source: feeder.source(), ieee34: Some(feeder), fault_bus, breakers, utility })
}

/// The grid as built: its source, the IEEE feeder when it is the grid, where the faults go,
/// and the breakers it brings.
pub struct GridSide {
    /// The source (the Thevenin EMF, or the feeder's substation source).
    pub source: Handle<ThreePhaseSource>,
    /// The IEEE 34-bus feeder, when it is the grid.
    pub ieee34: Option<FeederNetwork>,
    /// The bus of the faults: the unit's terminals, or the feeder's fault bus.
    pub fault_bus: [NodeId; 3],
    /// The breakers of the grid, by name.
    pub breakers: Vec<(String, SwitchId)>,
    /// The breaker whose opening islands the units ([`UTILITY_BREAKER`]), when the grid has one.
    pub utility: Option<SwitchId>,
}

/// Add the unit's transformer from `terminal` and the grid behind it, in the steady state of
/// connection `c`; `rotation` turns the unit's PLL frame to the network's angle and
/// `feeder_start` is the IEEE feeder's circuit and power flow when it is the grid.
pub fn add_grid(
    b: &mut NetworkBuilder,
    grid: &GridParams,
    units: &[UnitAt],
    feeder_start: Option<(FeederCircuit, powerflow::PowerFlow)>,
    dt_s: f64,
) -> Result<GridSide, PlantError> {
    if let (GridParams::Ieee34(ieee), Some((circuit, pf))) = (grid, feeder_start) {
        return add_ieee34(b, ieee, units, circuit, &pf, dt_s);
    }
    let [UnitAt { terminal, connection: ref c, rotation }] = *units else {
        let message = format!("{} units on a grid that takes one (only the IEEE feeder takes several)", units.len());
        return Err(PlantError::new(PlantErrorKind::Structure(message)));
    };
    let Connection { bases, z_transformer: z_t, i_out: i_gen, v_hv: v_b, .. } = *c;
    let w = bases.w;
    let to_abc = |x: Cplx, base: f64| dq_to_abc(x * rotation * base, 0.0);
    let series =
        |b: &mut NetworkBuilder, name: &str, from, to, z, i| add_series(b, (bases, rotation), name, (from, to), z, i);
    let stiff = match grid {
        GridParams::Stiff(g) => (g, None),
        GridParams::Feeder25kV(g, f) => (g, Some(f)),
        GridParams::Island(g, island) => return add_island(b, g, island, terminal, c, rotation),
        GridParams::Ieee34(_) => {
            let message = "the IEEE feeder's power flow was not solved before its network was built".into();
            return Err(PlantError::new(PlantErrorKind::Feeder(message)));
        }
    };
    let (g, feeder) = stiff;
    let bus_b = b.bus3("transformer_hv");
    series(b, "transformer", terminal, bus_b, z_t, i_gen)?;
    let mut breakers = Vec::new();
    let (grid_bus, i_out, v_grid) = match feeder {
        None => (bus_b, i_gen, v_b),
        Some(f) => {
            let z_base_mv = f.v_rms_ll_v * f.v_rms_ll_v / bases.s;
            let z_line = Cplx::new(f.line_r_ohm_per_km, w * f.line_l_h_per_km) * (f.length_km / z_base_mv);
            let half_b = w * f.line_c_f_per_km * f.length_km * z_base_mv / 2.0;
            let s_load = Cplx::new(f.load_p_w, f.load_q_var) / bases.s;
            // Constant impedance drawing s_load at 1 pu: Z = |V|^2 / S*.
            let z_load = Cplx::new(1.0, 0.0) / s_load.conj();
            let i_load = v_b / z_load;
            let i_cb = v_b * Cplx::new(0.0, half_b);
            let i_line = i_gen - i_load - i_cb;
            let bus_a = b.bus3("feeder_grid_end");
            series(b, "feeder", bus_b, bus_a, z_line, i_line)?;
            let v_a = v_b - z_line * i_line;
            let i_ca = v_a * Cplx::new(0.0, half_b);
            let c_f = half_b / (w * bases.z);
            let shunts = if c_f > 0.0 {
                [(bus_b, v_b, i_cb, "wind_farm"), (bus_a, v_a, i_ca, "grid")].to_vec()
            } else {
                Vec::new()
            };
            for (bus, v, i, end) in shunts {
                let (v0, i0) = (to_abc(v, bases.v), to_abc(i, bases.i));
                for k in 0..3 {
                    b.add(
                        Capacitor::new(format!("feeder_c_{end}.{k}"), bus[k], GROUND, c_f)?.with_initial(v0[k], i0[k]),
                    );
                }
            }
            let load_bus = b.bus3("load");
            let sw = b.switch("load_breaker", true);
            b.add(Breaker::new(
                "load_breaker",
                (0..3).map(|k| (bus_b[k], load_bus[k])).collect(),
                sw,
                1e-6 * bases.z,
                1e6 * bases.z,
            )?);
            series(b, "load", load_bus, [GROUND; 3], z_load, i_load)?;
            breakers.push(("load_breaker".to_string(), sw));
            let i_hv = i_line - i_ca;
            let z_hv = Cplx::new(f.hv_transformer_r_pu, f.hv_transformer_x_pu);
            let grid_bus = b.bus3("grid");
            series(b, "transformer_grid", bus_a, grid_bus, z_hv, i_hv)?;
            (grid_bus, i_hv, v_a - z_hv * i_hv)
        }
    };
    let source = add_stiff_source(b, g, c, grid_bus, (v_grid, i_out), rotation)?;
    Ok(GridSide { source, ieee34: None, fault_bus: terminal, breakers, utility: None })
}

/// Three series R-L branches `NAME.0` .. `NAME.2` from `from` to `to` of impedance `z` [pu]
/// carrying `i` [pu] in the steady state, `rotation` turning the unit's frame to the network's.
fn add_series(
    b: &mut NetworkBuilder,
    (bases, rotation): (Bases, Cplx),
    name: &str,
    (from, to): ([NodeId; 3], [NodeId; 3]),
    z: Cplx,
    i: Cplx,
) -> Result<(), PlantError> {
    let to_abc = |x: Cplx, base: f64| dq_to_abc(x * rotation * base, 0.0);
    let (i0, u0) = (to_abc(i, bases.i), to_abc(z * i, bases.v));
    for k in 0..3 {
        let rl = SeriesRl::new(format!("{name}.{k}"), from[k], to[k], z.re * bases.z, z.im * bases.z / bases.w)?;
        b.add(rl.with_initial(i0[k], u0[k]));
    }
    Ok(())
}

/// A stiff grid behind `z_grid_pu` delivering `i_out` into `grid_bus` at voltage `v_grid`, in the
/// steady state (the Thevenin EMF found from them).
fn add_stiff_source(
    b: &mut NetworkBuilder,
    g: &StiffGrid,
    c: &Connection,
    grid_bus: [NodeId; 3],
    (v_grid, i_out): (Cplx, Cplx),
    rotation: Cplx,
) -> Result<Handle<ThreePhaseSource>, PlantError> {
    let bases = c.bases;
    let to_abc = |x: Cplx, base: f64| dq_to_abc(x * rotation * base, 0.0);
    let z_grid = 1.0 / g.short_circuit_ratio;
    let r_grid = z_grid / (1.0 + g.x_over_r * g.x_over_r).sqrt();
    let z_grid_pu = Cplx::new(r_grid, r_grid * g.x_over_r);
    let emf = v_grid - z_grid_pu * i_out;
    let mut source = ThreePhaseSource::new(
        "grid",
        grid_bus,
        c.v_rms_ll_v * emf.norm(),
        c.frequency_hz,
        emf.arg(),
        r_grid * bases.z,
        r_grid * g.x_over_r * bases.z / bases.w,
    )?;
    source.set_initial(to_abc(-i_out, bases.i), to_abc(-z_grid_pu * i_out, bases.v));
    Ok(b.add(source))
}

/// The island: the unit's transformer to the point of common coupling, its two loads behind
/// their breakers (constant impedance), the utility breaker to a stiff grid. Faults at the point
/// of common coupling.
fn add_island(
    b: &mut NetworkBuilder,
    g: &StiffGrid,
    island: &IslandParams,
    terminal: [NodeId; 3],
    c: &Connection,
    rotation: Cplx,
) -> Result<GridSide, PlantError> {
    let Connection { bases, z_transformer: z_t, i_out: i_gen, v_hv: v_pcc, .. } = *c;
    let series =
        |b: &mut NetworkBuilder, name: &str, from, to, z, i| add_series(b, (bases, rotation), name, (from, to), z, i);
    let pcc = b.bus3("pcc");
    series(b, "transformer", terminal, pcc, z_t, i_gen)?;
    let mut breakers = Vec::new();
    let mut i_loads = Cplx::default();
    for (name, p_w, q_var, closed) in [
        ("load", island.load_p_w, island.load_q_var, true),
        ("step_load", island.step_load_p_w, island.step_load_q_var, false),
    ] {
        if p_w <= 0.0 && q_var <= 0.0 {
            continue;
        }
        // Constant impedance drawing S at 1 pu: Z = |V|^2 / S*.
        let z_load = Cplx::new(1.0, 0.0) / (Cplx::new(p_w, q_var) / bases.s).conj();
        let i_load = if closed { v_pcc / z_load } else { Cplx::default() };
        let bus = b.bus3(name);
        let breaker = format!("{name}_breaker");
        let sw = b.switch(&breaker, closed);
        let poles = (0..3).map(|k| (pcc[k], bus[k])).collect();
        b.add(Breaker::new(&breaker, poles, sw, 1e-6 * bases.z, 1e6 * bases.z)?);
        series(b, name, bus, [GROUND; 3], z_load, i_load)?;
        breakers.push((breaker, sw));
        i_loads += i_load;
    }
    let grid_bus = b.bus3("grid");
    let utility = b.switch(UTILITY_BREAKER, true);
    let poles = (0..3).map(|k| (pcc[k], grid_bus[k])).collect();
    b.add(Breaker::new(UTILITY_BREAKER, poles, utility, 1e-6 * bases.z, 1e6 * bases.z)?);
    breakers.push((UTILITY_BREAKER.to_string(), utility));
    let source = add_stiff_source(b, g, c, grid_bus, (v_pcc, i_gen - i_loads), rotation)?;
    Ok(GridSide { source, ieee34: None, fault_bus: pcc, breakers, utility: Some(utility) })
}
