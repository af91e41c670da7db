//! System files: the `/plant` node's ROS 2 parameters (`params/systems/NAME.yaml`).

use crate::params::{ParamError, ParamErrorKind, ParamMap, ParamReader, ParamValue};
use crate::plant::battery::cell::{BatteryPack, ShepherdCell};
use crate::plant::battery::unit::BatteryParams;
use crate::plant::components::DfigPu;
use crate::plant::dfig::DfigParams;
use crate::plant::feeder::emt::TapSettings;
use crate::plant::feeder_plant::FeederPlantParams;
use crate::plant::grid::{FeederParams, FeederSite, GridParams, Ieee34Connection, IslandParams, StiffGrid};
use crate::plant::inverter::LclParams;
use crate::plant::pv::array::{PvArray, PvModule};
use crate::plant::pv::unit::PvParams;
use crate::plant::{PlantSpec, UnitParams};
use std::path::Path;

/// Stepping settings (DESIGN.md §4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Network step [s] (50 us, as the RTDS).
    pub step_s: f64,
    /// Controller sample [s] (100 us): a whole number of steps, or the period of a board with
    /// its own clock (at least half a step; src/sim/sampling.rs).
    pub control_period_s: f64,
    /// Control periods between a sample and the application of its command (1).
    pub command_delay_periods: usize,
    /// Trace recording period [s] (0.5 ms), a whole number of steps.
    pub record_period_s: f64,
    /// The thesis's analog link (GTAO / GTAI cards), when emulated: errors and commands pass
    /// through it both ways.
    pub hil: Option<AnalogChannel>,
}

/// An analog channel of the HIL rig: +-10 V through a `bits`-bit converter, `full_scale_pu` of
/// the signal mapped to 10 V (THESIS.md §3.7.3: 16-bit GTAO out, GTAI in, +-10 V).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalogChannel {
    /// Signal value at +10 V [pu].
    pub full_scale_pu: f64,
    /// Converter resolution [bits].
    pub bits: u32,
}

impl AnalogChannel {
    /// The signal as the other side reads it: clipped to the full scale and rounded to the
    /// converter's step `2 full_scale / 2^bits`.
    pub fn pass(&self, x: f64) -> f64 {
        let step = 2.0 * self.full_scale_pu / (1u64 << self.bits) as f64;
        (x.clamp(-self.full_scale_pu, self.full_scale_pu) / step).round() * step
    }
}

impl SimConfig {
    /// Steps per recorded row.
    pub fn record_steps(&self) -> usize {
        (self.record_period_s / self.step_s).round() as usize
    }
}

/// What the plant does when its controller stops answering in lockstep (DESIGN.md §10).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fallback {
    /// Keep applying the last command received.
    Hold,
    /// Apply a zero command (before decoupling) from then on.
    Zero,
    /// Stop the run (the turbine trips); what was recorded is kept.
    Trip,
}

impl Fallback {
    /// Every fallback, by parameter name.
    pub const ALL: [(&'static str, Fallback); 3] = [("hold", Self::Hold), ("zero", Self::Zero), ("trip", Self::Trip)];

    /// Parse a parameter value.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.iter().find(|(n, _)| *n == s).map(|(_, f)| *f)
    }

    /// The parameter value.
    pub fn name(self) -> &'static str {
        Self::ALL.iter().find(|(_, f)| *f == self).map(|(n, _)| *n).unwrap_or("hold")
    }
}

/// Settings of the `/plant` node that only matter over ROS 2 (DESIGN.md §3-4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeSettings {
    /// Rate of `/clock` and the telemetry topics, in simulated time [Hz] (1000).
    pub telemetry_rate_hz: f64,
    /// Lockstep: how long to wait for a command before the fallback [s] (1).
    pub timeout_s: f64,
    /// Lockstep: what to do then (hold).
    pub fallback: Fallback,
    /// Realtime: the share of control deadlines a run may miss before it warns and marks its
    /// metrics unreliable (0.01).
    pub max_missed_share: f64,
}

/// The plant of a system.
#[derive(Debug, Clone, PartialEq)]
pub enum PlantParams {
    /// Units on a grid (`smib`, `windfarm_25kv`, `ieee34_dfig`).
    Units(Box<PlantSpec>),
    /// A distribution feeder alone (`ieee34`).
    Feeder(FeederPlantParams),
}

/// A system: which plant, its parameters and the stepping settings.
#[derive(Debug, Clone, PartialEq)]
pub struct System {
    /// System name.
    pub name: String,
    /// Stepping.
    pub config: SimConfig,
    /// ROS 2 node settings.
    pub node: NodeSettings,
    /// Plant parameters.
    pub plant: PlantParams,
    /// Every parameter of the `/plant` node, defaults filled in (what the node declares).
    pub params: ParamMap,
}

fn multiple(r: &ParamReader<'_>, key: &str, period: f64, step: f64) -> Result<(), ParamError> {
    let n = period / step;
    r.ensure(
        n >= 1.0 - 1e-9 && (n - n.round()).abs() < 1e-6,
        key,
        period,
        &format!("a whole multiple of step_s ({step} s), at least one step"),
    )
}

impl System {
    /// The plant of units; an error for a feeder alone.
    pub fn units(&self) -> Result<&PlantSpec, super::SimError> {
        match &self.plant {
            PlantParams::Units(p) => Ok(p),
            PlantParams::Feeder(_) => Err(super::SimError::WrongPlant {
                system: self.name.clone(),
                message: "is a feeder without units: it has no control loop, run it with `t2grid sim` alone".into(),
            }),
        }
    }

    /// The system's control loops (none for a feeder alone).
    pub fn loops(&self) -> Vec<crate::plant::unit::LoopSpec> {
        match &self.plant {
            PlantParams::Units(p) => p.loops(),
            PlantParams::Feeder(_) => Vec::new(),
        }
    }

    /// The names of its units (`dfig`, `pv`; none for a feeder alone).
    pub fn unit_names(&self) -> Vec<&'static str> {
        match &self.plant {
            PlantParams::Units(p) => p.unit_names(),
            PlantParams::Feeder(_) => Vec::new(),
        }
    }

    /// The system's one control loop: an error naming its loops when it has none or several
    /// (the commands that run one controller).
    pub fn single_loop(&self) -> Result<crate::plant::unit::LoopSpec, super::SimError> {
        match self.loops().as_slice() {
            [one] => Ok(*one),
            loops => Err(super::SimError::WrongPlant {
                system: self.name.clone(),
                message: format!(
                    "has {} control loops ({}); this command runs one",
                    loops.len(),
                    loops.iter().map(|l| l.name).collect::<Vec<_>>().join(", ")
                ),
            }),
        }
    }

    /// The DFIG's parameters; an error for a system without one.
    pub fn dfig(&self) -> Result<&DfigParams, super::SimError> {
        self.units()?
            .dfig()
            .ok_or_else(|| super::SimError::WrongPlant { system: self.name.clone(), message: "has no DFIG".into() })
    }

    /// Read a system from the `plant` node of its parameter file.
    pub fn load(path: &Path) -> Result<Self, ParamError> {
        Self::from_params(&ParamMap::load(path, "plant")?)
    }

    /// Load `params/systems/NAME.yaml` under `root`.
    pub fn load_named(name: &str, root: &Path) -> Result<Self, ParamError> {
        Self::load(&root.join("params/systems").join(format!("{name}.yaml")))
    }

    /// The system of a scenario: its file with the scenario's `system_params` over it.
    pub fn of_scenario(scenario: &crate::scenario::Scenario, root: &Path) -> Result<Self, ParamError> {
        let path = root.join("params/systems").join(format!("{}.yaml", scenario.system));
        let mut map = ParamMap::load(&path, "plant")?;
        if let Some(over) = &scenario.system_params {
            map.apply_yaml(over)?;
        }
        Self::from_params(&map)
    }

    /// Validate the `plant` node's parameters.
    pub fn from_params(map: &ParamMap) -> Result<Self, ParamError> {
        let r = ParamReader::new(map);
        let name = r
            .choice(
                "system",
                None,
                &["smib", "windfarm_25kv", "ieee34", "ieee34_dfig", "pv_smib", "battery_island", "ieee34_microgrid"],
            )?
            .to_string();
        let step_s = r.f64_in("step_s", Some(50e-6), 1e-6, 1e-3)?;
        let control_period_s = r.f64_in("control_period_s", Some(100e-6), 1e-6, 0.1)?;
        // A board with its own clock may sample off the plant's steps (src/sim/sampling.rs), up to
        // twice a step: the thesis's 50 us board on its 55 us plant.
        r.ensure(
            control_period_s >= 0.5 * step_s - 1e-12,
            "control_period_s",
            control_period_s,
            &format!("at least half of step_s ({step_s} s)"),
        )?;
        let record_period_s = r.f64_in("record_period_s", Some(5e-4), 1e-6, 1.0)?;
        multiple(&r, "record_period_s", record_period_s, step_s)?;
        let command_delay_periods = r.usize_in("command_delay_periods", 1, 0, 100)?;
        let hil_on = r.bool_or("hil.enabled", false)?;
        let hil_channel = AnalogChannel {
            full_scale_pu: r.f64_in("hil.full_scale_pu", Some(10.0), 1e-3, 1e6)?,
            bits: r.usize_in("hil.bits", 16, 2, 32)? as u32,
        };
        let hil = hil_on.then_some(hil_channel);
        let node = NodeSettings {
            telemetry_rate_hz: r.f64_in("telemetry_rate_hz", Some(1000.0), 1.0, 1e6)?,
            timeout_s: r.f64_in("lockstep.timeout_s", Some(1.0), 1e-3, 3600.0)?,
            fallback: Fallback::from_name(r.choice("lockstep.fallback", Some("hold"), &["hold", "zero", "trip"])?)
                .unwrap_or(Fallback::Hold),
            max_missed_share: r.f64_in("realtime.max_missed_share", Some(0.01), 0.0, 1.0)?,
        };
        let plant = match name.as_str() {
            "ieee34" => PlantParams::Feeder(feeder_params(&r)?),
            "pv_smib" => PlantParams::Units(Box::new(pv_system(&r)?)),
            "battery_island" => PlantParams::Units(Box::new(battery_system(&r)?)),
            "ieee34_microgrid" => PlantParams::Units(Box::new(microgrid_system(&r)?)),
            _ => PlantParams::Units(Box::new(dfig_system(&r, &name)?)),
        };
        let params = r.with_defaults();
        r.finish()?;
        Ok(Self {
            name,
            config: SimConfig { step_s, control_period_s, command_delay_periods, record_period_s, hil },
            node,
            plant,
            params,
        })
    }
}

/// The plant of a DFIG system `name`: the DFIG and its grid.
fn dfig_system(r: &ParamReader<'_>, name: &str) -> Result<PlantSpec, ParamError> {
    let f = |key: &str, default: f64, min: f64, max: f64| r.f64_in(key, Some(default), min, max);
    let feeder = if name == "windfarm_25kv" {
        Some(FeederParams {
            v_rms_ll_v: f("feeder.v_rms_ll_v", 25e3, 1e3, 1e6)?,
            length_km: f("feeder.length_km", 30.0, 0.01, 1e3)?,
            line_r_ohm_per_km: f("feeder.r_ohm_per_km", 0.1153, 0.0, 10.0)?,
            line_l_h_per_km: f("feeder.l_h_per_km", 1.05e-3, 1e-6, 1.0)?,
            line_c_f_per_km: f("feeder.c_f_per_km", 0.0, 0.0, 1e-3)?,
            load_p_w: f("feeder.load_p_w", 2.0e6, 0.0, 1e9)?,
            load_q_var: f("feeder.load_q_var", 0.5e6, 0.0, 1e9)?,
            hv_transformer_x_pu: f("feeder.grid_transformer_x_pu", 0.08, 1e-4, 1.0)?,
            hv_transformer_r_pu: f("feeder.grid_transformer_r_pu", 0.008, 0.0, 1.0)?,
        })
    } else {
        None
    };
    if let Some(fd) = &feeder {
        r.ensure(fd.load_p_w > 0.0, "feeder.load_p_w", fd.load_p_w, "a positive load [W]")?;
    }
    let ieee34 = if name == "ieee34_dfig" {
        Some(Ieee34Connection {
            feeder: feeder_params(r)?,
            sites: vec![feeder_site(r, "dfig_bus", "transformer.hv_v_rms_ll_v", "848", 24.9e3)?],
            utility_breaker: false,
        })
    } else {
        None
    };
    let stiff = stiff_grid(r)?;
    let grid = match (feeder, ieee34) {
        (_, Some(c)) => GridParams::Ieee34(c),
        (Some(f), None) => GridParams::Feeder25kV(stiff, f),
        (None, None) => GridParams::Stiff(stiff),
    };
    let fault_r_ohm = f("fault_r_ohm", 1e-3, 1e-6, 1e6)?;
    Ok(PlantSpec { grid, fault_r_ohm, units: vec![UnitParams::Dfig(Box::new(dfig_params(r, "")?))] })
}

/// Where a unit joins the IEEE feeder: its bus (parameter `bus_key`) and its transformer's
/// high-side voltage (`hv_key`).
fn feeder_site(
    r: &ParamReader<'_>,
    bus_key: &str,
    hv_key: &str,
    bus: &str,
    hv_v_rms_ll_v: f64,
) -> Result<FeederSite, ParamError> {
    let bus = r.opt_string(bus_key)?.unwrap_or(bus).to_ascii_lowercase();
    r.defaulted(bus_key, ParamValue::String(bus.clone()));
    Ok(FeederSite { bus, hv_v_rms_ll_v: r.f64_in(hv_key, Some(hv_v_rms_ll_v), 1.0, 1e6)? })
}

/// The DFIG's parameters, each key under `prefix` (`""` in the DFIG's own systems, `dfig.` in
/// the microgrid's).
fn dfig_params(r: &ParamReader<'_>, prefix: &str) -> Result<DfigParams, ParamError> {
    let d = DfigParams::default();
    let key = |k: &str| format!("{prefix}{k}");
    let f = |k: &str, default: f64, min: f64, max: f64| r.f64_in(&key(k), Some(default), min, max);
    let m = d.machine_pu;
    let machine_pu = DfigPu {
        rs: f("machine.rs_pu", m.rs, 0.0, 1.0)?,
        lls: f("machine.lls_pu", m.lls, 1e-4, 10.0)?,
        lm: f("machine.lm_pu", m.lm, 1e-3, 100.0)?,
        rr: f("machine.rr_pu", m.rr, 1e-6, 1.0)?,
        llr: f("machine.llr_pu", m.llr, 1e-4, 10.0)?,
        pole_pairs: f("machine.pole_pairs", m.pole_pairs, 1.0, 50.0)?,
    };
    let dt = d.drive_train;
    let drive_train = crate::plant::drive_train::DriveTrainParams {
        h_turbine_s: f("drive_train.h_turbine_s", dt.h_turbine_s, 1e-3, 100.0)?,
        h_generator_s: f("drive_train.h_generator_s", dt.h_generator_s, 1e-3, 100.0)?,
        stiffness_pu_per_rad: f("drive_train.stiffness_pu_per_rad", dt.stiffness_pu_per_rad, 1e-3, 1e3)?,
        damping_pu: f("drive_train.damping_pu", dt.damping_pu, 0.0, 100.0)?,
        base_rad_s: dt.base_rad_s,
    };
    let pair = |k: &str, default: [f64; 2]| -> Result<[f64; 2], ParamError> {
        let k = key(k);
        let v = r.opt_f64_array(&k, Some(2))?.unwrap_or(default.to_vec());
        r.ensure(v.iter().all(|x| *x >= 0.0), &k, format!("{v:?}"), "two gains >= 0 [kp, ki]")?;
        Ok([v[0], v[1]])
    };
    // The transformer's leakage is given on its own rating; the plant works on the machine's.
    let rating_va = f("rating_va", d.rating_va, 1e3, 1e9)?;
    let transformer_base = rating_va / f("transformer.rating_va", rating_va, 1e3, 1e9)?;
    let plant = DfigParams {
        power_at_base_wind_pu: f("turbine.power_at_base_wind_pu", d.power_at_base_wind_pu, 0.05, 2.0)?,
        rating_va,
        v_rms_ll_v: f("v_rms_ll_v", d.v_rms_ll_v, 1.0, 1e6)?,
        frequency_hz: r.f64_in("frequency_hz", Some(d.frequency_hz), 1.0, 1000.0)?,
        machine_pu,
        transformer_x_pu: f("transformer.x_pu", d.transformer_x_pu, 1e-4, 1.0)? * transformer_base,
        transformer_r_pu: f("transformer.r_pu", d.transformer_r_pu, 0.0, 1.0)? * transformer_base,
        converter_fraction: f("converter.rating_fraction", d.converter_fraction, 0.05, 1.0)?,
        turns_ratio: f("converter.turns_ratio", d.turns_ratio, 0.01, 10.0)?,
        dc_link_v: f("dc_link.v_v", d.dc_link_v, 1.0, 1e5)?,
        dc_link_c_f: f("dc_link.c_f", d.dc_link_c_f, 1e-6, 10.0)?,
        max_modulation: f("converter.max_modulation", d.max_modulation, 0.1, 1.2)?,
        gsc_choke_l_pu: f("gsc.choke_l_pu", d.gsc_choke_l_pu, 1e-3, 5.0)?,
        gsc_choke_r_pu: f("gsc.choke_r_pu", d.gsc_choke_r_pu, 0.0, 1.0)?,
        gsc_current_pi: pair("gsc.current_pi", d.gsc_current_pi)?,
        gsc_dc_pi: pair("gsc.dc_voltage_pi", d.gsc_dc_pi)?,
        q_ref_pu: f("q_ref_pu", d.q_ref_pu, -1.0, 1.0)?,
        rated_speed_pu: f("rated_speed_pu", d.rated_speed_pu, 0.8, 1.5)?,
        crowbar_r_pu: f("crowbar.r_pu", d.crowbar_r_pu, 1e-3, 10.0)?,
        crowbar_trigger_current_pu: f("crowbar.trigger_current_pu", d.crowbar_trigger_current_pu, 0.5, 20.0)?,
        crowbar_trigger_dc_pu: f("crowbar.trigger_dc_pu", d.crowbar_trigger_dc_pu, 1.0, 3.0)?,
        crowbar_release_current_pu: f("crowbar.release_current_pu", d.crowbar_release_current_pu, 0.1, 20.0)?,
        crowbar_min_on_s: f("crowbar.min_on_s", d.crowbar_min_on_s, 0.0, 10.0)?,
        chopper_on_pu: f("chopper.on_pu", d.chopper_on_pu, 1.0, 3.0)?,
        chopper_off_pu: f("chopper.off_pu", d.chopper_off_pu, 1.0, 3.0)?,
        chopper_r_ohm: f("chopper.r_ohm", d.chopper_r_ohm, 1e-3, 1e6)?,
        drive_train,
        wind_m_s: f("wind_m_s", d.wind_m_s, 3.0, 30.0)?,
    };
    if plant.chopper_off_pu >= plant.chopper_on_pu {
        return Err(r.error(&key("chopper.off_pu"), ParamErrorKind::Invalid("must be below chopper.on_pu".into())));
    }
    Ok(plant)
}

/// The plant of system `ieee34_microgrid` (THESIS.md chapter 5): the IEEE feeder of `ieee34`
/// with the DFIG, the PV and the battery, each at its bus through its transformer, and the
/// utility breaker between the utility and the substation.
fn microgrid_system(r: &ParamReader<'_>) -> Result<PlantSpec, ParamError> {
    let sites = vec![
        feeder_site(r, "dfig.bus", "dfig.transformer.hv_v_rms_ll_v", "848", 24.9e3)?,
        feeder_site(r, "pv.bus", "pv.transformer.hv_v_rms_ll_v", "832", 24.9e3)?,
        feeder_site(r, "battery.bus", "battery.transformer.hv_v_rms_ll_v", "890", 4.16e3)?,
    ];
    let grid = GridParams::Ieee34(Ieee34Connection { feeder: feeder_params(r)?, sites, utility_breaker: true });
    let units = vec![
        UnitParams::Dfig(Box::new(dfig_params(r, "dfig.")?)),
        UnitParams::Pv(Box::new(pv_params(r)?)),
        UnitParams::Battery(Box::new(battery_params(r)?)),
    ];
    Ok(PlantSpec { grid, fault_r_ohm: r.f64_in("fault_r_ohm", Some(1e-3), 1e-6, 1e6)?, units })
}

/// A stiff grid's parameters (`grid.*`).
fn stiff_grid(r: &ParamReader<'_>) -> Result<StiffGrid, ParamError> {
    Ok(StiffGrid {
        short_circuit_ratio: r.f64_in("grid.short_circuit_ratio", Some(20.0), 1.01, 1e6)?,
        x_over_r: r.f64_in("grid.x_over_r", Some(10.0), 0.1, 1e3)?,
    })
}

/// The plant of system `pv_smib`: the PV unit through its transformer to a stiff grid.
fn pv_system(r: &ParamReader<'_>) -> Result<PlantSpec, ParamError> {
    let grid = GridParams::Stiff(stiff_grid(r)?);
    let fault_r_ohm = r.f64_in("fault_r_ohm", Some(1e-3), 1e-6, 1e6)?;
    Ok(PlantSpec { grid, fault_r_ohm, units: vec![UnitParams::Pv(Box::new(pv_params(r)?))] })
}

/// The PV unit's parameters (`pv.*`): its module from `pv.module_file`.
fn pv_params(r: &ParamReader<'_>) -> Result<PvParams, ParamError> {
    let d = PvParams::default();
    let f = |key: &str, default: f64, min: f64, max: f64| r.f64_in(key, Some(default), min, max);
    let module_file = r.opt_string("pv.module_file")?.unwrap_or("params/pv_modules/kyocera_kd240gx_lfb.yaml");
    r.defaulted("pv.module_file", ParamValue::String(module_file.to_string()));
    let (_, module) = load_pv_module(&crate::share::resolve(Path::new(module_file)))?;
    let array = PvArray {
        module,
        series: r.usize_in("pv.series", d.array.series as usize, 1, 10_000)? as u32,
        strings: r.usize_in("pv.strings", d.array.strings as usize, 1, 1_000_000)? as u32,
    };
    let rating_va = f("pv.rating_va", d.rating_va, 1e3, 1e9)?;
    let transformer_base = rating_va / f("pv.transformer.rating_va", rating_va, 1e3, 1e9)?;
    Ok(PvParams {
        array,
        rating_va,
        v_rms_ll_v: f("pv.v_rms_ll_v", d.v_rms_ll_v, 1.0, 1e6)?,
        frequency_hz: f("frequency_hz", d.frequency_hz, 1.0, 1000.0)?,
        transformer_x_pu: f("pv.transformer.x_pu", d.transformer_x_pu, 1e-4, 1.0)? * transformer_base,
        transformer_r_pu: f("pv.transformer.r_pu", d.transformer_r_pu, 0.0, 1.0)? * transformer_base,
        filter: lcl_params(r, "pv")?,
        dc_link_c_f: f("pv.dc_link_c_f", d.dc_link_c_f, 1e-5, 10.0)?,
        current_limit_pu: f("pv.current_limit_pu", d.current_limit_pu, 0.1, 2.0)?,
        p_set_pu: f("pv.p_set_pu", d.p_set_pu, 0.0, 1.2)?,
        mppt: r.bool_or("pv.mppt", d.mppt)?,
        q_ref_pu: f("pv.q_ref_pu", d.q_ref_pu, -1.0, 1.0)?,
        irradiance_w_m2: f("pv.irradiance_w_m2", d.irradiance_w_m2, 0.0, 1500.0)?,
        temperature_c: f("pv.temperature_c", d.temperature_c, -40.0, 100.0)?,
    })
}

/// The plant of system `battery_island`: the battery through its transformer to a point of
/// common coupling with a load, a load step behind an open breaker, and the utility breaker.
fn battery_system(r: &ParamReader<'_>) -> Result<PlantSpec, ParamError> {
    let f = |key: &str, default: f64, min: f64, max: f64| r.f64_in(key, Some(default), min, max);
    let island = IslandParams {
        load_p_w: f("island.load_p_w", 0.5e6, 0.0, 1e9)?,
        load_q_var: f("island.load_q_var", 0.2e6, -1e9, 1e9)?,
        step_load_p_w: f("island.step_load_p_w", 0.2e6, 0.0, 1e9)?,
        step_load_q_var: f("island.step_load_q_var", 0.1e6, -1e9, 1e9)?,
    };
    let grid = GridParams::Island(stiff_grid(r)?, island);
    let fault_r_ohm = f("fault_r_ohm", 1e-3, 1e-6, 1e6)?;
    Ok(PlantSpec { grid, fault_r_ohm, units: vec![UnitParams::Battery(Box::new(battery_params(r)?))] })
}

/// The battery unit's parameters (`battery.*`); its state of charge at start inside its limits.
fn battery_params(r: &ParamReader<'_>) -> Result<BatteryParams, ParamError> {
    let f = |key: &str, default: f64, min: f64, max: f64| r.f64_in(key, Some(default), min, max);
    let d = BatteryParams::default();
    let rating_va = f("battery.rating_va", d.rating_va, 1e3, 1e9)?;
    let transformer_base = rating_va / f("battery.transformer.rating_va", rating_va, 1e3, 1e9)?;
    let cell = d.pack.cell;
    let pack = BatteryPack {
        cell: ShepherdCell {
            e0_v: f("battery.cell.e0_v", cell.e0_v, 0.1, 10.0)?,
            r_ohm: f("battery.cell.r_ohm", cell.r_ohm, 0.0, 10.0)?,
            k_v_per_ah: f("battery.cell.k_v_per_ah", cell.k_v_per_ah, 0.0, 10.0)?,
            a_v: f("battery.cell.a_v", cell.a_v, 0.0, 10.0)?,
            b_per_ah: f("battery.cell.b_per_ah", cell.b_per_ah, 0.0, 1e4)?,
            q_ah: f("battery.cell.q_ah", cell.q_ah, 1e-3, 1e5)?,
            nominal_v: f("battery.cell.nominal_v", cell.nominal_v, 0.1, 10.0)?,
            response_s: f("battery.cell.response_s", cell.response_s, 1e-3, 1e4)?,
        },
        series: r.usize_in("battery.series", d.pack.series as usize, 1, 100_000)? as u32,
        parallel: r.usize_in("battery.parallel", d.pack.parallel as usize, 1, 10_000_000)? as u32,
        soc_min: f("battery.soc_min", d.pack.soc_min, 0.0, 1.0)?,
        soc_max: f("battery.soc_max", d.pack.soc_max, 0.0, 1.0)?,
        max_discharge_c: f("battery.max_discharge_c", d.pack.max_discharge_c, 1e-3, 100.0)?,
        max_charge_c: f("battery.max_charge_c", d.pack.max_charge_c, 1e-3, 100.0)?,
    };
    let battery = BatteryParams {
        pack,
        soc: f("battery.soc", d.soc, 0.0, 1.0)?,
        rating_va,
        v_rms_ll_v: f("battery.v_rms_ll_v", d.v_rms_ll_v, 1.0, 1e6)?,
        frequency_hz: f("frequency_hz", d.frequency_hz, 1.0, 1000.0)?,
        transformer_x_pu: f("battery.transformer.x_pu", d.transformer_x_pu, 1e-4, 1.0)? * transformer_base,
        transformer_r_pu: f("battery.transformer.r_pu", d.transformer_r_pu, 0.0, 1.0)? * transformer_base,
        filter: lcl_params(r, "battery")?,
        current_limit_pu: f("battery.current_limit_pu", d.current_limit_pu, 0.1, 2.0)?,
        p_ref_pu: f("battery.p_ref_pu", d.p_ref_pu, -1.0, 1.0)?,
        q_ref_pu: f("battery.q_ref_pu", d.q_ref_pu, -1.0, 1.0)?,
        droop_f_pu: f("battery.droop.f_pu_per_pu", d.droop_f_pu, 0.0, 0.2)?,
        droop_v_pu: f("battery.droop.v_pu_per_pu", d.droop_v_pu, 0.0, 0.5)?,
        power_filter_s: f("battery.droop.power_filter_s", d.power_filter_s, 1e-4, 10.0)?,
    };
    let (lo, hi) = (battery.pack.soc_min, battery.pack.soc_max);
    r.ensure(lo < hi, "battery.soc_max", hi, &format!("above battery.soc_min ({lo})"))?;
    r.ensure(
        (lo..=hi).contains(&battery.soc),
        "battery.soc",
        battery.soc,
        &format!("a state of charge inside its limits battery.soc_min..battery.soc_max ({lo}..{hi})"),
    )?;
    Ok(battery)
}

/// An inverter's LCL filter and current loop (`UNIT.filter.*`, `UNIT.max_modulation`,
/// `UNIT.current_loop_hz`).
fn lcl_params(r: &ParamReader<'_>, unit: &str) -> Result<LclParams, ParamError> {
    let d = LclParams::default();
    let f = |key: &str, default: f64, min: f64, max: f64| r.f64_in(&format!("{unit}.{key}"), Some(default), min, max);
    Ok(LclParams {
        l1_x_pu: f("filter.l1_x_pu", d.l1_x_pu, 1e-3, 1.0)?,
        l1_r_pu: f("filter.l1_r_pu", d.l1_r_pu, 0.0, 1.0)?,
        l2_x_pu: f("filter.l2_x_pu", d.l2_x_pu, 1e-3, 1.0)?,
        l2_r_pu: f("filter.l2_r_pu", d.l2_r_pu, 0.0, 1.0)?,
        cf_b_pu: f("filter.cf_b_pu", d.cf_b_pu, 1e-3, 1.0)?,
        cf_damping_r_pu: f("filter.cf_damping_r_pu", d.cf_damping_r_pu, 1e-4, 10.0)?,
        max_modulation: f("max_modulation", d.max_modulation, 0.1, 1.2)?,
        current_loop_hz: f("current_loop_hz", d.current_loop_hz, 1.0, 2000.0)?,
        pll_hz: f("pll_hz", d.pll_hz, 0.1, 200.0)?,
    })
}

/// The feeder plant's parameters (system `ieee34`).
fn feeder_params(r: &ParamReader<'_>) -> Result<FeederPlantParams, ParamError> {
    let script = r.opt_string("feeder.script")?.unwrap_or("data/ieee34/opendss_34bus/Run_IEEE34Mod2.dss");
    r.defaulted("feeder.script", ParamValue::String(script.to_string()));
    let hold = r.bool_or("feeder.hold_taps", false)?;
    let settle = r.bool_or("feeder.settle_taps", false)?;
    let d = TapSettings::default();
    let fault_bus = r.opt_string("fault_bus")?.unwrap_or("890").to_ascii_lowercase();
    r.defaulted("fault_bus", ParamValue::String(fault_bus.clone()));
    Ok(FeederPlantParams {
        script: crate::share::resolve(Path::new(script)),
        frequency_hz: r.f64_in("frequency_hz", Some(60.0), 1.0, 1000.0)?,
        taps: TapSettings {
            hold,
            settle,
            tap_delay_s: r.f64_in("feeder.tap_delay_s", Some(d.tap_delay_s), 0.0, 3600.0)?,
            step_pu: r.f64_in("feeder.tap_step_pu", Some(d.step_pu), 1e-4, 0.1)?,
            max_tap: r.usize_in("feeder.max_tap", d.max_tap as usize, 1, 64)? as i32,
        },
        load_scale: r.f64_in("feeder.load_scale", Some(1.0), 0.0, 10.0)?,
        fault_bus,
        fault_r_ohm: r.f64_in("fault_r_ohm", Some(1e-3), 1e-6, 1e6)?,
    })
}

/// A PV module's parameter file (`params/pv_modules/NAME.yaml`, node `pv_module`): its
/// single-diode parameters at reference conditions, each checked against its range.
pub fn load_pv_module(path: &Path) -> Result<(String, PvModule), ParamError> {
    let map = ParamMap::load(path, "pv_module")?;
    let r = ParamReader::new(&map);
    let f = |key: &str, min: f64, max: f64| r.f64_in(key, None, min, max);
    let d = PvModule::KYOCERA_KD240GX_LFB;
    let name = r.opt_string("name")?.unwrap_or("unnamed").to_string();
    let module = PvModule {
        i_l_ref_a: f("i_l_ref_a", 1e-6, 1e4)?,
        i_o_ref_a: f("i_o_ref_a", 1e-30, 1.0)?,
        r_s_ohm: f("r_s_ohm", 0.0, 1e3)?,
        r_sh_ref_ohm: f("r_sh_ref_ohm", 1e-3, 1e9)?,
        a_ref_v: f("a_ref_v", 1e-3, 1e3)?,
        alpha_sc_a_per_c: f("alpha_sc_a_per_c", -1.0, 1.0)?,
        t_ref_c: r.f64_in("t_ref_c", Some(d.t_ref_c), -50.0, 100.0)?,
        g_ref_w_m2: r.f64_in("g_ref_w_m2", Some(d.g_ref_w_m2), 1.0, 2000.0)?,
        eg_ref_ev: r.f64_in("eg_ref_ev", Some(d.eg_ref_ev), 0.1, 5.0)?,
        d_eg_dt_per_k: r.f64_in("d_eg_dt_per_k", Some(d.d_eg_dt_per_k), -0.01, 0.01)?,
    };
    r.finish()?;
    module.validate().map_err(|e| ParamError::new(map.origin.clone(), "", ParamErrorKind::Invalid(e.to_string())))?;
    Ok((name, module))
}
