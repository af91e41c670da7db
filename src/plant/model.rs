//! A plant: the network, its units and one registry of named switches and faults
//! (DESIGN.md §5). A step: every unit's controls before the network step, the network, the
//! feeder's measurements, every unit's controls after it, the faults' clearing.

use super::battery::unit::{BatteryMeasurements, BatteryParams, BatteryStart, BatterySteadyState, BatteryUnit};
use super::components::{Cplx, Fault, FaultKind, ThreePhaseSource};
use super::dfig::{DfigMeasurements, DfigParams, DfigStart, DfigSteadyState, DfigUnit};
use super::error::{PlantError, PlantErrorKind};
use super::feeder::emt::FeederNetwork;
use super::feeder::BusPhasor;
use super::grid::{add_grid, feeder_operating_point, Connection, FeederMeasurements, GridParams, UnitAt};
use super::network::{Handle, Network, NetworkBuilder};
use super::pv::unit::{PvMeasurements, PvParams, PvStart, PvSteadyState, PvUnit};
use super::switches::{SwitchKind, Switches};
use super::unit::{InputSpec, LoopSpec, Unit};
use crate::frames::Dq;

/// A unit of a plant and its parameters.
#[derive(Debug, Clone, PartialEq)]
pub enum UnitParams {
    /// A DFIG wind turbine.
    Dfig(Box<DfigParams>),
    /// A PV array and its inverter.
    Pv(Box<PvParams>),
    /// A battery and its inverter.
    Battery(Box<BatteryParams>),
}

/// A unit before its network exists: its steady state for a terminal voltage, then its
/// components added to the network.
enum UnitStart {
    Dfig(DfigStart),
    Pv(PvStart),
    Battery(BatteryStart),
}

/// A unit's steady state, for its components' initial values.
enum UnitSteady {
    Dfig(DfigSteadyState),
    Pv(PvSteadyState),
    Battery(BatterySteadyState),
}

impl UnitStart {
    fn new(p: &UnitParams) -> Result<Self, PlantError> {
        Ok(match p {
            UnitParams::Dfig(d) => Self::Dfig(DfigStart::new((**d).clone())?),
            UnitParams::Pv(pv) => Self::Pv(PvStart::new((**pv).clone())?),
            UnitParams::Battery(b) => Self::Battery(BatteryStart::new((**b).clone())?),
        })
    }

    fn rating_va(&self) -> f64 {
        match self {
            Self::Dfig(d) => d.rating_va(),
            Self::Pv(p) => p.rating_va(),
            Self::Battery(b) => b.rating_va(),
        }
    }

    /// The name of the unit's terminal bus.
    fn terminal(&self) -> &'static str {
        match self {
            Self::Dfig(_) => "stator",
            Self::Pv(_) => "pv_terminal",
            Self::Battery(_) => "battery_terminal",
        }
    }

    fn operating_point(&self, v_mag: f64) -> Result<(UnitSteady, Connection), PlantError> {
        Ok(match self {
            Self::Dfig(d) => {
                let (s, c) = d.operating_point(v_mag);
                (UnitSteady::Dfig(s), c)
            }
            Self::Pv(p) => {
                let (s, c) = p.operating_point(v_mag)?;
                (UnitSteady::Pv(s), c)
            }
            Self::Battery(b) => {
                let (s, c) = b.operating_point(v_mag)?;
                (UnitSteady::Battery(s), c)
            }
        })
    }

    fn add(
        self,
        b: &mut NetworkBuilder,
        terminal: [super::network::NodeId; 3],
        steady: UnitSteady,
        rotation: Cplx,
        dt_s: f64,
    ) -> Result<Box<dyn Unit>, PlantError> {
        Ok(match (self, steady) {
            (Self::Dfig(d), UnitSteady::Dfig(s)) => Box::new(d.add(b, terminal, s, rotation, dt_s)?),
            (Self::Pv(p), UnitSteady::Pv(s)) => Box::new(p.add(b, terminal, s, rotation)?),
            (Self::Battery(u), UnitSteady::Battery(s)) => Box::new(u.add(b, terminal, s, rotation)?),
            _ => unreachable!("a unit's steady state is its own kind's"),
        })
    }
}

/// What a plant is made of.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantSpec {
    /// The grid.
    pub grid: GridParams,
    /// Fault resistance [ohm] of the faults `fault_3ph` and `fault_slg` (at the unit's terminals
    /// on a stiff grid, at the feeder's fault bus on the IEEE feeder; 0.001).
    pub fault_r_ohm: f64,
    /// The units.
    pub units: Vec<UnitParams>,
}

impl PlantSpec {
    /// The thesis's `smib` case: `dfig` through its transformer to a stiff grid (short-circuit
    /// ratio 20, X/R 10), faults of 1 mOhm at its terminals.
    pub fn dfig_on_stiff_grid(dfig: DfigParams) -> Self {
        Self {
            grid: GridParams::Stiff(super::grid::StiffGrid { short_circuit_ratio: 20.0, x_over_r: 10.0 }),
            fault_r_ohm: 1e-3,
            units: vec![UnitParams::Dfig(Box::new(dfig))],
        }
    }

    /// The DFIG's parameters, when the plant has a DFIG.
    pub fn dfig(&self) -> Option<&DfigParams> {
        self.units.iter().find_map(|u| match u {
            UnitParams::Dfig(d) => Some(d.as_ref()),
            _ => None,
        })
    }

    /// The names of its units (`dfig`, `pv`), in order.
    pub fn unit_names(&self) -> Vec<&'static str> {
        self.units
            .iter()
            .map(|u| match u {
                UnitParams::Dfig(_) => "dfig",
                UnitParams::Pv(_) => "pv",
                UnitParams::Battery(_) => "battery",
            })
            .collect()
    }

    /// Every unit's name and rating [VA], in order.
    pub fn ratings_va(&self) -> Vec<(&'static str, f64)> {
        let ratings = self.units.iter().map(|u| match u {
            UnitParams::Dfig(d) => d.rating_va,
            UnitParams::Pv(p) => p.rating_va,
            UnitParams::Battery(b) => b.rating_va,
        });
        self.unit_names().into_iter().zip(ratings).collect()
    }

    /// The plant's control loops, in the order of [`Plant::loops`] (known before it is built).
    pub fn loops(&self) -> Vec<LoopSpec> {
        self.units
            .iter()
            .flat_map(|u| match u {
                UnitParams::Dfig(_) => super::dfig::LOOPS.as_slice(),
                UnitParams::Pv(_) => super::pv::unit::LOOPS.as_slice(),
                UnitParams::Battery(_) => super::battery::unit::LOOPS.as_slice(),
            })
            .copied()
            .collect()
    }

    /// The PV's parameters, when the plant has a PV unit.
    pub fn pv(&self) -> Option<&PvParams> {
        self.units.iter().find_map(|u| match u {
            UnitParams::Pv(p) => Some(p.as_ref()),
            _ => None,
        })
    }
}

/// One control loop of the plant: its unit and its place among the unit's loops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantLoop {
    /// The loop.
    pub spec: LoopSpec,
    unit: usize,
    ix: usize,
}

/// A plant in operation.
pub struct Plant {
    net: Network,
    units: Vec<Box<dyn Unit>>,
    loops: Vec<PlantLoop>,
    switches: Switches,
    /// The grid has the utility breaker ([`super::grid::UTILITY_BREAKER`]), whose opening islands
    /// the units.
    has_utility: bool,
    source: Handle<ThreePhaseSource>,
    ieee34: Option<FeederNetwork>,
    fault_bus_name: Option<String>,
    /// The units' buses on a feeder of several units, whose voltages the trace records.
    site_buses: Vec<String>,
    /// What the utility delivers in the power flow the run starts from, on the IEEE feeder [VA].
    power_flow_source_va: Option<Cplx>,
    feeder_measurements: Option<FeederMeasurements>,
    frequency_hz: f64,
}

impl Plant {
    /// Build the plant at step `dt_s`, started in the joint steady state of its units and grid.
    pub fn new(spec: &PlantSpec, dt_s: f64) -> Result<Self, PlantError> {
        spec.grid.validate()?;
        let first = spec
            .units
            .first()
            .ok_or_else(|| PlantError::new(PlantErrorKind::Structure("a plant needs at least one unit".into())))?;
        let frequency = |u: &UnitParams| match u {
            UnitParams::Dfig(d) => d.frequency_hz,
            UnitParams::Pv(p) => p.frequency_hz,
            UnitParams::Battery(b) => b.frequency_hz,
        };
        let frequency_hz = frequency(first);
        if spec.units.iter().any(|u| frequency(u) != frequency_hz) {
            let message = "the plant's units run at different frequencies".into();
            return Err(PlantError::new(PlantErrorKind::Structure(message)));
        }
        let starts: Vec<UnitStart> = spec.units.iter().map(UnitStart::new).collect::<Result<_, _>>()?;
        let mut names: Vec<&str> = starts.iter().map(UnitStart::terminal).collect();
        names.sort_unstable();
        if names.windows(2).any(|w| w[0] == w[1]) {
            let message = "two units of one kind in a plant: each kind once".into();
            return Err(PlantError::new(PlantErrorKind::Structure(message)));
        }
        // On a feeder each unit's terminal voltage is the network's: the magnitudes whose
        // injections the feeder's power flow answers with the same voltages at the transformers,
        // and the angles of those voltages (each unit is started rotated by its own).
        let (steady, feeder_start): (Vec<(UnitSteady, Connection, Cplx)>, _) = match &spec.grid {
            GridParams::Ieee34(c) => {
                let ratings: Vec<f64> = starts.iter().map(UnitStart::rating_va).collect();
                let op = |u: usize, v: f64| starts[u].operating_point(v).map(|(s, conn)| ((s, conn), conn));
                let (states, rotations, circuit, pf) = feeder_operating_point(c, frequency_hz, &ratings, op)?;
                let steady = states.into_iter().zip(rotations).map(|((s, conn), r)| (s, conn, r)).collect();
                (steady, Some((circuit, pf)))
            }
            _ => {
                let steady = starts
                    .iter()
                    .map(|u| u.operating_point(1.0).map(|(s, conn)| (s, conn, Cplx::new(1.0, 0.0))))
                    .collect::<Result<_, _>>()?;
                (steady, None)
            }
        };
        let mut b = NetworkBuilder::new();
        b.damp_inductors(INDUCTOR_DAMPING);
        let terminals: Vec<[super::network::NodeId; 3]> = starts.iter().map(|u| b.bus3(u.terminal())).collect();
        let at: Vec<UnitAt> = terminals
            .iter()
            .zip(&steady)
            .map(|(&terminal, (_, connection, rotation))| UnitAt {
                terminal,
                connection: *connection,
                rotation: *rotation,
            })
            .collect();
        let power_flow_source_va = feeder_start.as_ref().map(|(_, pf)| pf.source_power_va);
        let grid = add_grid(&mut b, &spec.grid, &at, feeder_start, dt_s)?;
        // The faults: at the unit's terminals, or at the feeder's fault bus.
        let (fault_r, fault_bus_name) = match &spec.grid {
            GridParams::Ieee34(c) => (c.feeder.fault_r_ohm, Some(c.feeder.fault_bus.clone())),
            _ => (spec.fault_r_ohm, None),
        };
        let site_buses = match &spec.grid {
            GridParams::Ieee34(c) if c.sites.len() > 1 => c.sites.iter().map(|s| s.bus.clone()).collect(),
            _ => Vec::new(),
        };
        let switches_3ph = ["a", "b", "c"].map(|ph| b.switch(format!("fault_3ph.{ph}"), false));
        let fault_3ph = b.add(Fault::new("fault_3ph", grid.fault_bus, FaultKind::ThreePhase, fault_r, &switches_3ph)?);
        let switch_slg = b.switch("fault_slg.a", false);
        let fault_slg =
            b.add(Fault::new("fault_slg", grid.fault_bus, FaultKind::LineToGround(0), fault_r, &[switch_slg])?);
        let mut switches = Switches::default();
        switches.add_fault("fault_3ph", fault_3ph);
        switches.add_fault("fault_slg", fault_slg);
        for (name, s) in grid.breakers {
            switches.add_breaker(name, s);
        }
        let mut units: Vec<Box<dyn Unit>> = Vec::with_capacity(starts.len());
        for ((start, terminal), (state, _, rotation)) in starts.into_iter().zip(terminals).zip(steady) {
            units.push(start.add(&mut b, terminal, state, rotation, dt_s)?);
        }
        let net = b.build(dt_s)?;
        let loops = units
            .iter()
            .enumerate()
            .flat_map(|(u, unit)| {
                unit.loops().iter().enumerate().map(move |(ix, spec)| PlantLoop { spec: *spec, unit: u, ix })
            })
            .collect();
        let mut plant = Self {
            net,
            units,
            loops,
            switches,
            has_utility: grid.utility.is_some(),
            source: grid.source,
            ieee34: grid.ieee34,
            fault_bus_name,
            site_buses,
            power_flow_source_va,
            feeder_measurements: None,
            frequency_hz,
        };
        plant.feeder_measurements = plant.measure_feeder();
        Ok(plant)
    }

    /// Simulation time [s].
    pub fn time_s(&self) -> f64 {
        self.net.time_s()
    }

    /// The grid's frequency [Hz].
    pub fn frequency_hz(&self) -> f64 {
        self.frequency_hz
    }

    /// The electrical network.
    pub fn network(&self) -> &Network {
        &self.net
    }

    /// The plant's control loops, in order (a loop's index is its place here).
    pub fn loops(&self) -> &[PlantLoop] {
        &self.loops
    }

    /// Loop `l`'s command that holds the initial steady state.
    pub fn steady_command(&self, l: usize) -> Dq {
        let lp = self.loops[l];
        self.units[lp.unit].steady_command(lp.ix)
    }

    /// Loop `l`'s errors now.
    pub fn errors(&mut self, l: usize) -> Dq {
        let lp = self.loops[l];
        self.units[lp.unit].errors(&self.net, lp.ix)
    }

    /// Loop `l`'s command, applied from the next step.
    pub fn set_command(&mut self, l: usize, command: Dq) {
        let lp = self.loops[l];
        self.units[lp.unit].set_command(lp.ix, command);
    }

    /// Advance one network step.
    pub fn step(&mut self) -> Result<(), PlantError> {
        for unit in &mut self.units {
            unit.before_step(&mut self.net);
        }
        self.net.step()?;
        if let Some(feeder) = &mut self.ieee34 {
            if feeder.after_step(&mut self.net) {
                self.feeder_measurements = self.measure_feeder();
            }
        }
        for unit in &mut self.units {
            unit.after_step(&mut self.net)?;
        }
        self.switches.after_step(&mut self.net);
        Ok(())
    }

    /// Close (apply) or open (clear) a breaker or fault by name; `expected` when the caller
    /// names the kind (a scenario's `fault:` or `breaker:`).
    pub fn operate(
        &mut self,
        name: &str,
        closed: bool,
        expected: Option<SwitchKind>,
    ) -> Result<SwitchKind, PlantError> {
        let kind = self.switches.operate(&mut self.net, name, closed, expected)?;
        if self.has_utility && name == super::grid::UTILITY_BREAKER {
            for u in &mut self.units {
                u.grid_connected(closed);
            }
        }
        Ok(kind)
    }

    /// What a named switch is, if the plant has it.
    pub fn switch_kind(&self, name: &str) -> Option<SwitchKind> {
        self.switches.kind(name)
    }

    /// Every breaker and fault with its state (a fault is closed while any phase conducts).
    pub fn breaker_states(&self) -> impl Iterator<Item = (&str, bool)> + '_ {
        self.switches.states(&self.net)
    }

    /// Every input of the plant, `UNIT.NAME` (`dfig.wind_m_s`) and the grid's `grid.voltage_pu`,
    /// with its range.
    pub fn inputs(&self) -> impl Iterator<Item = (String, InputSpec)> + '_ {
        let grid = std::iter::once(("grid.voltage_pu".to_string(), GRID_VOLTAGE));
        grid.chain(
            self.units.iter().flat_map(|u| u.inputs().iter().map(move |i| (format!("{}.{}", u.name(), i.name), *i))),
        )
    }

    /// Check that the plant has input `name` and that `value` is in its range: an error naming
    /// the plant's inputs, or the range.
    pub fn check_input(&self, name: &str, value: f64) -> Result<(), PlantError> {
        let spec = self.inputs().find(|(n, _)| n == name).map(|(_, s)| s).ok_or_else(|| {
            let known: Vec<String> = self.inputs().map(|(n, _)| n).collect();
            PlantError::new(PlantErrorKind::UnknownInput { name: name.into(), known: known.join(", ") })
        })?;
        let (lo, hi) = spec.range;
        if !(value >= lo && value <= hi) {
            return Err(PlantError::new(PlantErrorKind::InvalidParameter {
                component: "plant".into(),
                parameter: name.into(),
                value,
                expected: format!("{} in [{lo}, {hi}]", spec.what),
            }));
        }
        Ok(())
    }

    /// Set input `name` (`dfig.wind_m_s`, `grid.voltage_pu`), checked as [`Plant::check_input`].
    pub fn set_input(&mut self, name: &str, value: f64) -> Result<(), PlantError> {
        self.check_input(name, value)?;
        match name.split_once('.') {
            Some(("grid", _)) => self.net.get_mut(self.source).set_scale(value),
            Some((unit, input)) => {
                if let Some(u) = self.units.iter_mut().find(|u| u.name() == unit) {
                    u.set_input(input, value);
                }
            }
            None => {}
        }
        Ok(())
    }

    /// The units' trace columns in order: `(unit name, column, flag)`.
    pub fn trace_columns(&self) -> impl Iterator<Item = (&'static str, &'static str, bool)> + '_ {
        self.units.iter().flat_map(|u| u.trace_columns().iter().map(move |(c, flag)| (u.name(), *c, *flag)))
    }

    /// Every unit's trace values now, in the order of [`Plant::trace_columns`].
    pub fn push_trace(&self, out: &mut Vec<f64>) {
        for u in &self.units {
            u.push_trace(&self.net, out);
        }
    }

    /// The units' buses whose voltages [`FeederMeasurements::site_v_pu`] holds (a feeder of
    /// several units; none otherwise).
    pub fn site_buses(&self) -> &[String] {
        &self.site_buses
    }

    /// What the utility delivers into the feeder in the power flow the run started from (the
    /// joint steady state), on the IEEE feeder [VA].
    pub fn power_flow_source_va(&self) -> Option<Cplx> {
        self.power_flow_source_va
    }

    /// How many units the plant has.
    pub fn unit_count(&self) -> usize {
        self.units.len()
    }

    /// The DFIG, when the plant has one.
    pub fn dfig(&self) -> Option<&DfigUnit> {
        self.units.iter().find_map(|u| u.as_any().downcast_ref::<DfigUnit>())
    }

    /// The DFIG's measurements, when the plant has one.
    pub fn dfig_measurements(&self) -> Option<DfigMeasurements> {
        self.dfig().map(|d| d.measurements(&self.net))
    }

    /// The PV unit, when the plant has one.
    pub fn pv(&self) -> Option<&PvUnit> {
        self.units.iter().find_map(|u| u.as_any().downcast_ref::<PvUnit>())
    }

    /// The PV unit's measurements, when the plant has one.
    pub fn pv_measurements(&self) -> Option<PvMeasurements> {
        self.pv().map(|p| p.measurements(&self.net))
    }

    /// The battery unit, when the plant has one.
    pub fn battery(&self) -> Option<&BatteryUnit> {
        self.units.iter().find_map(|u| u.as_any().downcast_ref::<BatteryUnit>())
    }

    /// The battery unit's measurements, when the plant has one.
    pub fn battery_measurements(&self) -> Option<BatteryMeasurements> {
        self.battery().map(|b| b.measurements(&self.net))
    }

    /// The IEEE feeder, when it is the grid (bus phasors, taps).
    pub fn feeder_mut(&mut self) -> Option<&mut FeederNetwork> {
        self.ieee34.as_mut()
    }

    /// Every feeder bus phase's phasor over the last cycle, when the grid is the IEEE feeder.
    pub fn bus_phasors(&self) -> Option<Vec<BusPhasor>> {
        self.ieee34.as_ref().map(FeederNetwork::bus_phasors)
    }

    /// The feeder's measurements, when the grid is the IEEE feeder: taken at the end of each
    /// cycle (they are fundamentals over a cycle), held in between.
    pub fn feeder_measurements(&self) -> Option<FeederMeasurements> {
        self.feeder_measurements
    }

    fn measure_feeder(&self) -> Option<FeederMeasurements> {
        let f = self.ieee34.as_ref()?;
        let fault_bus = self.fault_bus_name.as_deref()?;
        let mean = |bus: &str| f.bus_voltage_pu(bus).map_or(f64::NAN, |v| v.iter().sum::<f64>() / 3.0);
        let s = f.source_power_va();
        let mut site_v_pu = [f64::NAN; super::grid::MAX_SITES];
        for (v, bus) in site_v_pu.iter_mut().zip(&self.site_buses) {
            *v = mean(bus);
        }
        Some(FeederMeasurements {
            substation_v_pu: mean(f.substation_bus()),
            substation_p_mw: s.re / 1e6,
            substation_q_mvar: s.im / 1e6,
            fault_bus_v_pu: mean(fault_bus),
            site_v_pu,
        })
    }
}

/// Every inductive branch damped by a parallel resistor `alpha 2L/dt`
/// ([`NetworkBuilder::damp_inductors`]) against the trapezoidal rule's numerical oscillation when
/// a switch interrupts an inductive current; 10 keeps the error below 0.1 % at 60 Hz and 50 us.
const INDUCTOR_DAMPING: f64 = 10.0;

/// The grid's EMF scale: a remote sag (0.85 for 0.15 pu).
const GRID_VOLTAGE: InputSpec = InputSpec { name: "voltage_pu", range: (0.0, 2.0), what: "grid EMF scale [pu]" };
