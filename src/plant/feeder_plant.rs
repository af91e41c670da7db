//! A distribution feeder on its own (system `ieee34`): the feeder's EMT network
//! ([`FeederNetwork`]) started from its power flow, with switchable loads, running regulator
//! controls (or held taps), and a three-phase and a line-to-ground fault at one bus.

use super::components::{Fault, FaultClearing, FaultKind};
use super::error::{PlantError, PlantErrorKind};
use super::feeder::emt::{load_circuit, starting_point, FeederNetwork, TapSettings};
use super::feeder::{BusPhasor, PowerFlow};
use super::network::{Handle, Network, NetworkBuilder};
use std::path::PathBuf;

/// Parameters of a feeder plant.
#[derive(Debug, Clone, PartialEq)]
pub struct FeederPlantParams {
    /// The OpenDSS run script of the feeder (the model and its taps).
    pub script: PathBuf,
    /// Frequency [Hz] (60).
    pub frequency_hz: f64,
    /// Regulator tap control.
    pub taps: TapSettings,
    /// Every load's power over the published one (1: the feeder as published).
    pub load_scale: f64,
    /// Bus of the faults (`890`).
    pub fault_bus: String,
    /// Fault resistance [ohm].
    pub fault_r_ohm: f64,
}

/// The feeder plant.
pub struct FeederPlant {
    net: Network,
    feeder: FeederNetwork,
    fault_3ph: Handle<Fault>,
    fault_slg: Handle<Fault>,
    clearing: FaultClearing,
    power_flow: PowerFlow,
}

impl FeederPlant {
    /// Read the feeder, solve its power flow, and build its network at step `dt_s` in that
    /// steady state.
    pub fn new(p: &FeederPlantParams, dt_s: f64) -> Result<Self, PlantError> {
        let mut circuit = load_circuit(&p.script, p.frequency_hz)?;
        circuit.scale_loads(p.load_scale);
        let power_flow = starting_point(&mut circuit, &[], &p.taps)?;
        let mut b = NetworkBuilder::new();
        let feeder = FeederNetwork::add(&mut b, circuit, &power_flow, dt_s, p.taps, None)?;
        let bus = feeder.bus3(&p.fault_bus).ok_or_else(|| {
            PlantError::new(PlantErrorKind::UnknownName { what: "three-phase bus", name: p.fault_bus.clone() })
        })?;
        let s3: Vec<_> = ["a", "b", "c"].iter().map(|ph| b.switch(format!("fault_3ph.{ph}"), false)).collect();
        let fault_3ph = b.add(Fault::new("fault_3ph", bus, FaultKind::ThreePhase, p.fault_r_ohm, &s3)?);
        let s1 = b.switch("fault_slg.a", false);
        let fault_slg = b.add(Fault::new("fault_slg", bus, FaultKind::LineToGround(0), p.fault_r_ohm, &[s1])?);
        let net = b.build(dt_s)?;
        Ok(Self { net, feeder, fault_3ph, fault_slg, clearing: FaultClearing::default(), power_flow })
    }

    /// Advance one step.
    pub fn step(&mut self) -> Result<(), PlantError> {
        self.net.step()?;
        self.feeder.after_step(&mut self.net);
        self.clearing.after_step(&mut self.net);
        Ok(())
    }

    /// Simulation time [s].
    pub fn time_s(&self) -> f64 {
        self.net.time_s()
    }

    /// Operate a fault (`fault_3ph`, `fault_slg`; closed = applied, cleared at current zeros)
    /// or a load (`load.NAME`; closed = connected).
    pub fn operate(&mut self, name: &str, closed: bool) -> Result<(), PlantError> {
        match name {
            "fault_3ph" => self.clearing.set(&mut self.net, self.fault_3ph, closed),
            "fault_slg" => self.clearing.set(&mut self.net, self.fault_slg, closed),
            _ => self.feeder.set_load(&mut self.net, name, closed)?,
        }
        Ok(())
    }

    /// Every fault and load breaker with its state.
    pub fn breaker_states(&self) -> Vec<(String, bool)> {
        let faults = [("fault_3ph", self.fault_3ph), ("fault_slg", self.fault_slg)]
            .map(|(n, h)| (n.to_string(), FaultClearing::applied(&self.net, h)));
        faults.into_iter().chain(self.feeder.load_states(&self.net).map(|(n, c)| (n.to_string(), c))).collect()
    }

    /// Fundamental phasors of every bus phase over the last cycle.
    pub fn bus_phasors(&self) -> Vec<BusPhasor> {
        self.feeder.bus_phasors()
    }

    /// Power the source delivers over the last cycle [VA].
    pub fn source_power_va(&self) -> num_complex::Complex64 {
        self.feeder.source_power_va()
    }

    /// The feeder part (taps, circuit).
    pub fn feeder(&self) -> &FeederNetwork {
        &self.feeder
    }

    /// The power flow the run started from.
    pub fn power_flow(&self) -> &PowerFlow {
        &self.power_flow
    }

    /// The network.
    pub fn network(&self) -> &Network {
        &self.net
    }
}
