//! A grid-connected DFIG wind turbine: the network (grid Thevenin equivalent, transformer,
//! stator bus with a fault switch), the machine, the averaged rotor- and grid-side converters
//! with the DC link, the grid-side converter's own control, the PLL, the turbine and drive train,
//! and the rotor-side reference calculator with its decoupling terms.
//!
//! The rotor-side current loops are the thesis's controller loops: the plant computes their
//! errors ([`DfigPlant::rotor_current_errors`]) and takes the controller's command
//! ([`DfigPlant::set_rotor_command`]); whatever controller runs there (PI, type-1, type-2, a
//! ROS 2 node) is outside the plant. Per unit on the machine rating; the dq frame of all the
//! control is the PLL's (stator-voltage oriented).

use super::components::{
    abc_of, alpha_beta, dq_to_abc, expj, AveragedConverter, Breaker, Capacitor, CoupledRl, Cplx, Dfig, DfigParams,
    DfigPu, Fault, FaultClearing, FaultKind, SeriesRl, ThreePhaseSource,
};
use super::converter_control::{limit_magnitude, Chopper, DcLink, GridSideControl};
use super::drive_train::{DriveTrain, DriveTrainParams};
use super::error::{check, PlantError, PlantErrorKind};
use super::feeder::emt::{load_circuit, starting_point, FeederNetwork};
use super::feeder::powerflow::{self, Injection};
use super::feeder::FeederCircuit;
use super::feeder_plant::FeederPlantParams;
use super::network::{Handle, Network, NetworkBuilder, NodeId, SwitchId, GROUND};
use super::pll::Pll;
use super::turbine::{Mppt, PitchController, Turbine};
use crate::frames::Dq;
use std::f64::consts::TAU;

/// The tracking characteristic's corner speeds (REFERENCES.md §3, the MathWorks turbine): no
/// power below A = 0.7 pu, the optimal cubic from B = 0.71 pu to the rated speed C, full power
/// 0.01 pu above C (D).
const MPPT_CUT_IN_PU: f64 = 0.7;
const MPPT_CUBIC_FROM_PU: f64 = 0.71;
const MPPT_FULL_POWER_SPAN_PU: f64 = 0.01;
/// The slowest speed a run starts at: just above B, so the start is on the cubic part of the
/// tracking characteristic, where the steady state is the optimal speed for the wind.
const LOWEST_START_SPEED_PU: f64 = 0.72;
/// Pitch controller (REFERENCES.md §3, the MathWorks demo): Kp 3 deg/pu, Ki 30 deg/(pu s),
/// 45 deg at most, 2 deg/s; it acts above the tracking characteristic's D speed.
const PITCH_KP_DEG_PER_PU: f64 = 3.0;
const PITCH_KI_DEG_PER_PU_S: f64 = 30.0;
const PITCH_MAX_DEG: f64 = 45.0;
const PITCH_MAX_RATE_DEG_S: f64 = 2.0;
/// The grid-side converter's current limit over its rating: 10 % overload (a choice; the thesis
/// gives none).
const GSC_OVERLOAD: f64 = 1.1;

/// Parameters of a DFIG on a grid (defaults: the thesis's real-time `smib` case where it is
/// specific, REFERENCES.md §3 where it is silent).
#[derive(Debug, Clone, PartialEq)]
pub struct DfigPlantParams {
    /// Machine rating [VA] (2 MW, THESIS.md §3.7).
    pub rating_va: f64,
    /// Stator line-to-line voltage [V rms] (690).
    pub v_rms_ll_v: f64,
    /// Grid frequency [Hz] (60).
    pub frequency_hz: f64,
    /// Machine data in per unit of the rating (the MathWorks 1.5 MW set: the thesis gives none).
    pub machine_pu: DfigPu,
    /// Grid short-circuit power over the rating (a 230 kV grid: 20).
    pub short_circuit_ratio: f64,
    /// Grid X/R (10).
    pub grid_x_over_r: f64,
    /// Transformer leakage reactance and resistance [pu of the rating] (0.06, 0.006).
    pub transformer_x_pu: f64,
    /// Transformer winding resistance [pu].
    pub transformer_r_pu: f64,
    /// Converter rating over the machine rating (0.4, THESIS.md §3.7).
    pub converter_fraction: f64,
    /// Stator-to-rotor turns ratio (0.34, Abad et al.'s 2 MW machine).
    pub turns_ratio: f64,
    /// DC link voltage [V] (1150) and capacitance [F] (10 mF; REFERENCES.md §3).
    pub dc_link_v: f64,
    /// DC link capacitance [F].
    pub dc_link_c_f: f64,
    /// Largest modulation index (1.15: space-vector modulation).
    pub max_modulation: f64,
    /// Grid-side choke [pu of the converter rating] (L 0.3, R 0.003; REFERENCES.md §3).
    pub gsc_choke_l_pu: f64,
    /// Grid-side choke resistance [pu of the converter rating].
    pub gsc_choke_r_pu: f64,
    /// Grid-side current PI (kp 0.83, ki 5 pu) and DC voltage PI (kp 8, ki 400 pu).
    pub gsc_current_pi: [f64; 2],
    /// DC voltage PI gains.
    pub gsc_dc_pi: [f64; 2],
    /// Stator reactive power reference, generated [pu] (0).
    pub q_ref_pu: f64,
    /// Fault resistance [ohm] (0.001).
    pub fault_r_ohm: f64,
    /// Rated generator speed at base wind [pu] (1.2).
    pub rated_speed_pu: f64,
    /// Crowbar resistance [pu of the machine impedance, referred] (0.3).
    pub crowbar_r_pu: f64,
    /// Crowbar trigger: rotor current [pu] (2.0) or DC link voltage [pu] (1.1).
    pub crowbar_trigger_current_pu: f64,
    /// Crowbar trigger on the DC link voltage [pu].
    pub crowbar_trigger_dc_pu: f64,
    /// Crowbar release: rotor current below [pu] (1.2), after at least `crowbar_min_on_s` (0.06 s).
    pub crowbar_release_current_pu: f64,
    /// Shortest time the crowbar stays on [s].
    pub crowbar_min_on_s: f64,
    /// DC chopper: on above / off below [pu of the DC voltage] (1.1 / 1.05), resistance [ohm] (2).
    pub chopper_on_pu: f64,
    /// DC chopper release threshold [pu].
    pub chopper_off_pu: f64,
    /// DC chopper resistance [ohm].
    pub chopper_r_ohm: f64,
    /// The MATLAB study's 25 kV feeder with its load between the transformer and the grid
    /// (`None`: the transformer connects straight to the grid, as in `smib`).
    pub feeder: Option<FeederParams>,
    /// The IEEE 34-bus feeder as the grid (chapter 4): the DFIG's transformer at one of its
    /// buses, the feeder's source in place of the Thevenin grid.
    pub ieee34: Option<Ieee34Connection>,
    /// Mechanical power at the base wind speed on the MPPT curve [pu of the rating] (0.73).
    pub power_at_base_wind_pu: f64,
    /// Drive train.
    pub drive_train: DriveTrainParams,
    /// Initial wind speed [m/s] (12).
    pub wind_m_s: f64,
}

impl Default for DfigPlantParams {
    fn default() -> Self {
        Self {
            rating_va: 2.0e6,
            v_rms_ll_v: 690.0,
            frequency_hz: 60.0,
            machine_pu: DfigPu::MATHWORKS_1_5MW,
            short_circuit_ratio: 20.0,
            grid_x_over_r: 10.0,
            transformer_x_pu: 0.06,
            transformer_r_pu: 0.006,
            converter_fraction: 0.4,
            turns_ratio: 0.34,
            dc_link_v: 1150.0,
            dc_link_c_f: 10e-3,
            max_modulation: 1.15,
            gsc_choke_l_pu: 0.3,
            gsc_choke_r_pu: 0.003,
            gsc_current_pi: [0.83, 5.0],
            gsc_dc_pi: [8.0, 400.0],
            q_ref_pu: 0.0,
            fault_r_ohm: 1e-3,
            rated_speed_pu: 1.2,
            crowbar_r_pu: 0.3,
            crowbar_trigger_current_pu: 2.0,
            crowbar_trigger_dc_pu: 1.1,
            crowbar_release_current_pu: 1.2,
            crowbar_min_on_s: 0.06,
            chopper_on_pu: 1.1,
            chopper_off_pu: 1.05,
            chopper_r_ohm: 2.0,
            feeder: None,
            ieee34: None,
            power_at_base_wind_pu: 0.73,
            drive_train: DriveTrainParams::default(),
            wind_m_s: 12.0,
        }
    }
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

/// Where the DFIG joins the IEEE 34-bus feeder.
#[derive(Debug, Clone, PartialEq)]
pub struct Ieee34Connection {
    /// The feeder (its data, taps, fault bus and resistance).
    pub feeder: FeederPlantParams,
    /// The bus the transformer's high side joins (`848`).
    pub bus: String,
    /// High-side rated voltage of the DFIG's transformer [V rms line to line] (24.9 kV): both
    /// windings grounded wye, so the feeder sees no phase shift.
    pub hv_v_rms_ll_v: f64,
}

/// Per-unit bases of the machine (peak phase quantities: `P = v_d i_d + v_q i_q` in pu).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bases {
    /// Peak phase voltage [V].
    pub v: f64,
    /// Peak phase current [A].
    pub i: f64,
    /// Impedance [ohm].
    pub z: f64,
    /// Angular frequency [rad/s].
    pub w: f64,
    /// Power [W].
    pub s: f64,
}

/// Measurements the telemetry and metrics read, per unit unless named otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DfigMeasurements {
    /// Stator voltage magnitude [pu].
    pub stator_voltage_pu: f64,
    /// Stator active and reactive power, generated [pu].
    pub stator_p_pu: f64,
    /// Stator reactive power, generated [pu].
    pub stator_q_pu: f64,
    /// Total active power to the grid (stator + grid-side converter) [pu].
    pub total_p_pu: f64,
    /// DC link voltage [pu of nominal].
    pub dc_link_pu: f64,
    /// Rotor current in the PLL frame [pu].
    pub rotor_current: Cplx,
    /// Stator current magnitude [pu].
    pub stator_current_pu: f64,
    /// Generator speed [pu].
    pub speed_pu: f64,
    /// Electromagnetic torque, generated [pu].
    pub torque_pu: f64,
    /// Mechanical power from the turbine [pu].
    pub mechanical_p_pu: f64,
    /// Pitch [deg].
    pub pitch_deg: f64,
    /// Rotor-current errors (reference minus measurement) [pu], also while the crowbar is on.
    pub rotor_current_error: Cplx,
    /// Crowbar shorting the rotor.
    pub crowbar_on: bool,
    /// DC chopper conducting.
    pub chopper_on: bool,
}

/// What the feeder around the DFIG shows, fundamental over the last cycle (IEEE feeder only).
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
}

/// The machine's terminal quantities in the PLL frame [pu].
struct MachinePll {
    v_s: Cplx,
    i_s: Cplx,
    i_r: Cplx,
}

/// The controls' per-step constants, formed once: a step multiplies where the equations divide
/// (a division takes the time of several multiplications, and a plant step had about fifty).
#[derive(Debug, Clone, Copy)]
struct StepConstants {
    /// `1 / v_base`, `1 / i_base` [1/V, 1/A].
    per_v: f64,
    per_i: f64,
    /// Torque base per newton metre: `T_pu = T_nm * per_torque_nm` [1/(N m)].
    per_torque_nm: f64,
    /// `1 / v_dc_rated` [1/V].
    per_dc_link_v: f64,
    /// The grid- and rotor-side voltage limits per DC-link volt [pu/V]:
    /// `m_max / 2 / v_base` and `m_max / 2 * turns_ratio / v_base`.
    gsc_limit_per_dc_v: f64,
    rsc_limit_per_dc_v: f64,
    /// Decoupling (eqs 3.21-3.22): `sigma L_r` and `L_m / L_s` [pu].
    sigma_lr_pu: f64,
    lm_per_ls: f64,
}

impl StepConstants {
    fn new(p: &DfigPlantParams, bases: &Bases, pole_pairs: f64) -> Self {
        let lp = &p.machine_pu;
        let (ls, lr, lm) = (lp.lls + lp.lm, lp.llr + lp.lm, lp.lm);
        let sigma = 1.0 - lm * lm / (ls * lr);
        Self {
            per_v: 1.0 / bases.v,
            per_i: 1.0 / bases.i,
            per_torque_nm: (bases.w / pole_pairs) / bases.s,
            per_dc_link_v: 1.0 / p.dc_link_v,
            gsc_limit_per_dc_v: p.max_modulation / 2.0 / bases.v,
            rsc_limit_per_dc_v: p.max_modulation / 2.0 * p.turns_ratio / bases.v,
            sigma_lr_pu: sigma * lr,
            lm_per_ls: lm / ls,
        }
    }
}

/// The DFIG plant.
pub struct DfigPlant {
    p: DfigPlantParams,
    bases: Bases,
    machine: DfigParams,
    net: Network,
    grid: Handle<ThreePhaseSource>,
    dfig: Handle<Dfig>,
    gsc: Handle<AveragedConverter>,
    stator_bus: [NodeId; 3],
    fault_3ph: Handle<Fault>,
    fault_slg: Handle<Fault>,
    /// The feeder load's breaker, when the system has a feeder.
    load_breaker: Option<SwitchId>,
    /// The IEEE 34-bus feeder, when it is the grid.
    ieee34: Option<FeederNetwork>,
    feeder_measurements: Option<FeederMeasurements>,
    clearing: FaultClearing,
    crowbar: SwitchId,
    crowbar_since_s: Option<f64>,
    chopper: Chopper,
    pll: Pll,
    turbine: Turbine,
    mppt: Mppt,
    pitch: PitchController,
    drive: DriveTrain,
    dc_link: DcLink,
    gsc_control: GridSideControl,
    /// Rotor-side command from the controller (before decoupling) [pu, PLL frame].
    rotor_command: Cplx,
    /// Wind speed [m/s].
    pub wind_m_s: f64,
    /// Reactive power reference, generated [pu].
    pub q_ref_pu: f64,
    rotor_reference: Cplx,
    /// `e^{j w dt}`: advances the machine frame by one step.
    frame_step: Cplx,
    k: StepConstants,
}

impl DfigPlant {
    /// Build the plant at step `dt_s`, started in the steady state of its initial wind speed on
    /// the MPPT curve.
    pub fn new(p: DfigPlantParams, dt_s: f64) -> Result<Self, PlantError> {
        check(p.rating_va > 0.0, "dfig_plant", "rating_va", p.rating_va, "a positive rating [VA]")?;
        check(
            p.short_circuit_ratio > 1.0,
            "dfig_plant",
            "short_circuit_ratio",
            p.short_circuit_ratio,
            "a ratio above 1",
        )?;
        check(p.dc_link_c_f > 0.0, "dfig_plant", "dc_link_c_f", p.dc_link_c_f, "a positive capacitance [F]")?;
        check(
            p.converter_fraction > 0.0 && p.converter_fraction <= 1.0,
            "dfig_plant",
            "converter_fraction",
            p.converter_fraction,
            "a fraction in (0, 1]",
        )?;
        let v = p.v_rms_ll_v * (2.0f64 / 3.0).sqrt();
        let i = p.rating_va / (1.5 * v);
        let w = TAU * p.frequency_hz;
        let bases = Bases { v, i, z: v / i, w, s: p.rating_va };
        let machine = DfigParams::from_pu(p.rating_va, p.v_rms_ll_v, p.frequency_hz, p.machine_pu);
        let turbine = Turbine {
            base_speed_pu: p.rated_speed_pu,
            power_at_base_wind_pu: p.power_at_base_wind_pu,
            ..Turbine::default()
        };
        let mppt = Mppt {
            speeds_pu: [
                MPPT_CUT_IN_PU,
                MPPT_CUBIC_FROM_PU,
                p.rated_speed_pu,
                p.rated_speed_pu + MPPT_FULL_POWER_SPAN_PU,
            ],
            power_c_pu: turbine.power_at_base_wind_pu,
        };
        mppt.validate()?;

        // Operating point: optimal speed for the wind, MPPT power, Q reference.
        let speed =
            (p.rated_speed_pu * p.wind_m_s / turbine.base_wind_m_s).clamp(LOWEST_START_SPEED_PU, p.rated_speed_pu);
        let lp = &p.machine_pu;
        let z_t = Cplx::new(p.transformer_r_pu, p.transformer_x_pu);
        let op = |v_mag: f64| OperatingPoint::new(lp, &mppt, speed, v_mag, p.q_ref_pu, z_t);
        // On a feeder the stator voltage is the network's: find the magnitude whose injection
        // the feeder's power flow answers with the same voltage at the transformer, and the
        // angle of that voltage (the whole DFIG side is started rotated by it).
        let (o, rotation, feeder_start) = match &p.ieee34 {
            None => (op(1.0), Cplx::new(1.0, 0.0), None),
            Some(c) => {
                let (o, rotation, circuit, pf) = feeder_operating_point(c, p.frequency_hz, p.rating_va, op)?;
                (o, rotation, Some((c, circuit, pf)))
            }
        };
        let OperatingPoint { v_s, i_r, i_s, v_r, i_g, i_gen, v_b } = o;
        let z_grid = 1.0 / p.short_circuit_ratio;
        let r_grid = z_grid / (1.0 + p.grid_x_over_r * p.grid_x_over_r).sqrt();
        let z_grid_pu = Cplx::new(r_grid, r_grid * p.grid_x_over_r);
        let mut b = NetworkBuilder::new();
        b.damp_inductors(10.0);
        let stator_bus = b.bus3("stator");
        let to_abc = |x: Cplx, base: f64| dq_to_abc(x * rotation * base, 0.0);
        let series = |b: &mut NetworkBuilder, name: &str, from: [NodeId; 3], to: [NodeId; 3], z: Cplx, i: Cplx| {
            let (i0, u0) = (to_abc(i, bases.i), to_abc(z * i, bases.v));
            for k in 0..3 {
                let rl = SeriesRl::new(format!("{name}.{k}"), from[k], to[k], z.re * bases.z, z.im * bases.z / w)?;
                b.add(rl.with_initial(i0[k], u0[k]));
            }
            Ok::<(), PlantError>(())
        };
        let mut load_breaker = None;
        let (grid, ieee34, fault_bus) = if let Some((c, circuit, pf)) = feeder_start {
            let feeder = FeederNetwork::add(&mut b, circuit, &pf, dt_s, c.feeder.taps)?;
            let unknown = |what: &'static str, name: &str| {
                PlantError::new(PlantErrorKind::UnknownName { what, name: name.into() })
            };
            let hv = feeder.bus3(&c.bus).ok_or_else(|| unknown("three-phase feeder bus", &c.bus))?;
            let fault_bus = feeder
                .bus3(&c.feeder.fault_bus)
                .ok_or_else(|| unknown("three-phase feeder bus", &c.feeder.fault_bus))?;
            // Ideal ratio and leakage referred to the machine side: u = v_hv / n - v_stator,
            // its current into the stator bus (-i_gen).
            let n = c.hv_v_rms_ll_v / p.v_rms_ll_v;
            let ports = (0..3).map(|k| vec![(hv[k], 1.0 / n), (stator_bus[k], -1.0)]).collect();
            let diag = |x: f64| [x, 0.0, 0.0, 0.0, x, 0.0, 0.0, 0.0, x];
            let (u0, i0) = (to_abc(-z_t * i_gen, bases.v), to_abc(-i_gen, bases.i));
            b.add(
                CoupledRl::new("transformer", ports, &diag(z_t.re * bases.z), &diag(z_t.im * bases.z / w))?
                    .damped()
                    .with_initial(&u0, &i0),
            );
            (feeder.source(), Some(feeder), fault_bus)
        } else {
            let bus_b = b.bus3("transformer_hv");
            series(&mut b, "transformer", stator_bus, bus_b, z_t, i_gen)?;
            let (grid_bus, i_out, v_grid) = match &p.feeder {
                None => (bus_b, i_gen, v_b),
                Some(f) => {
                    let z_base_mv = f.v_rms_ll_v * f.v_rms_ll_v / p.rating_va;
                    let z_line = Cplx::new(f.line_r_ohm_per_km, w * f.line_l_h_per_km) * (f.length_km / z_base_mv);
                    let half_b = w * f.line_c_f_per_km * f.length_km * z_base_mv / 2.0;
                    let s_load = Cplx::new(f.load_p_w, f.load_q_var) / p.rating_va;
                    // Constant impedance drawing s_load at 1 pu: Z = |V|^2 / S*.
                    let z_load = Cplx::new(1.0, 0.0) / s_load.conj();
                    let i_load = v_b / z_load;
                    let i_cb = v_b * Cplx::new(0.0, half_b);
                    let i_line = i_gen - i_load - i_cb;
                    let bus_a = b.bus3("feeder_grid_end");
                    series(&mut b, "feeder", bus_b, bus_a, z_line, i_line)?;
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
                                Capacitor::new(format!("feeder_c_{end}.{k}"), bus[k], GROUND, c_f)?
                                    .with_initial(v0[k], i0[k]),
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
                    let to_ground = [GROUND; 3];
                    series(&mut b, "load", load_bus, to_ground, z_load, i_load)?;
                    load_breaker = Some(sw);
                    let i_hv = i_line - i_ca;
                    let z_hv = Cplx::new(f.hv_transformer_r_pu, f.hv_transformer_x_pu);
                    let grid_bus = b.bus3("grid");
                    series(&mut b, "transformer_grid", bus_a, grid_bus, z_hv, i_hv)?;
                    (grid_bus, i_hv, v_a - z_hv * i_hv)
                }
            };
            let emf = v_grid - z_grid_pu * i_out;
            let mut source = ThreePhaseSource::new(
                "grid",
                grid_bus,
                p.v_rms_ll_v * emf.norm(),
                p.frequency_hz,
                emf.arg(),
                r_grid * bases.z,
                r_grid * p.grid_x_over_r * bases.z / w,
            )?;
            // The source delivers -i_out into the grid bus, across its own impedance.
            source.set_initial(to_abc(-i_out, bases.i), to_abc(-z_grid_pu * i_out, bases.v));
            (b.add(source), None, stator_bus)
        };
        // The faults: at the DFIG's terminals, or at the feeder's fault bus.
        let fault_r = p.ieee34.as_ref().map_or(p.fault_r_ohm, |c| c.feeder.fault_r_ohm);
        let switches_3ph = ["a", "b", "c"].map(|ph| b.switch(format!("fault_3ph.{ph}"), false));
        let fault_3ph = b.add(Fault::new("fault_3ph", fault_bus, FaultKind::ThreePhase, fault_r, &switches_3ph)?);
        let switch_slg = b.switch("fault_slg.a", false);
        let fault_slg = b.add(Fault::new("fault_slg", fault_bus, FaultKind::LineToGround(0), fault_r, &[switch_slg])?);
        let crowbar = b.switch("crowbar", false);
        let mut m =
            Dfig::new("dfig", stator_bus, machine, speed * w)?.with_crowbar(crowbar, p.crowbar_r_pu * bases.z)?;
        m.rotor_voltage = v_r * rotation * bases.v;
        m.set_steady_state(v_s * rotation * bases.v);
        let dfig = b.add(m);
        let conv_z = bases.z / p.converter_fraction;
        let mut conv =
            AveragedConverter::new("gsc", stator_bus, p.gsc_choke_r_pu * conv_z, p.gsc_choke_l_pu * conv_z / w)?;
        let z_choke = Cplx::new(p.gsc_choke_r_pu, p.gsc_choke_l_pu) / p.converter_fraction;
        let e_g = v_s + z_choke * i_g;
        conv.set_initial(to_abc(v_s, bases.v), to_abc(e_g, bases.v), to_abc(i_g, bases.i));
        let gsc = b.add(conv);
        let net = b.build(dt_s)?;

        let t_mech = turbine.torque_pu(p.wind_m_s, speed, 0.0);
        let drive = DriveTrain::new(p.drive_train, speed, t_mech)?;
        let q_ref = p.q_ref_pu;
        let wind = p.wind_m_s;
        Ok(Self {
            bases,
            machine,
            net,
            grid,
            dfig,
            gsc,
            stator_bus,
            fault_3ph,
            fault_slg,
            clearing: FaultClearing::default(),
            load_breaker,
            ieee34,
            feeder_measurements: None,
            crowbar,
            crowbar_since_s: None,
            chopper: Chopper { on_pu: p.chopper_on_pu, off_pu: p.chopper_off_pu, r_ohm: p.chopper_r_ohm, on: false },
            pll: Pll::new(p.frequency_hz, rotation.arg()),
            turbine,
            mppt,
            pitch: PitchController::new(
                PITCH_KP_DEG_PER_PU,
                PITCH_KI_DEG_PER_PU_S,
                mppt.speeds_pu[3],
                PITCH_MAX_DEG,
                PITCH_MAX_RATE_DEG_S,
            ),
            drive,
            dc_link: DcLink::new(p.dc_link_c_f, p.dc_link_v),
            gsc_control: GridSideControl::steady(
                p.gsc_current_pi,
                p.gsc_dc_pi,
                p.converter_fraction * GSC_OVERLOAD,
                p.gsc_choke_l_pu / p.converter_fraction,
                (v_s, e_g, i_g),
            ),
            rotor_command: Cplx::default(),
            wind_m_s: wind,
            q_ref_pu: q_ref,
            rotor_reference: i_r,
            frame_step: expj(w * dt_s),
            k: StepConstants::new(&p, &bases, machine.pole_pairs),
            p,
        })
        .map(|mut plant| {
            plant.rotor_command = v_r - plant.decoupling(i_r, i_s, v_s);
            plant.feeder_measurements = plant.measure_feeder();
            plant
        })
    }

    /// Per-unit bases.
    pub fn bases(&self) -> Bases {
        self.bases
    }

    /// Simulation time [s].
    pub fn time_s(&self) -> f64 {
        self.net.time_s()
    }

    /// The electrical network (machine, converters, transformer, grid or feeder).
    pub fn network(&self) -> &Network {
        &self.net
    }

    /// The controller command that holds the initial steady state (for a bumpless start).
    pub fn steady_rotor_command(&self) -> Dq {
        Dq { d: self.rotor_command.re, q: self.rotor_command.im }
    }

    /// Decoupling terms (THESIS.md eqs 3.21-3.22 written for any dq frame):
    /// `j w_slip (sigma L_r i_r + (L_m / L_s) psi_s)`, `psi_s = (v_s - R_s i_s) / j` (pu).
    fn decoupling(&self, i_r: Cplx, i_s: Cplx, v_s: Cplx) -> Cplx {
        let e = v_s - i_s * self.p.machine_pu.rs;
        let psi_s = Cplx::new(e.im, -e.re); // e / j
        let slip_w = 1.0 - self.drive.generator_speed_pu;
        Cplx::new(0.0, slip_w) * (i_r * self.k.sigma_lr_pu + psi_s * self.k.lm_per_ls)
    }

    /// Apply a fault (`"fault_3ph"` or `"fault_slg"`) at once, or clear it: then each phase
    /// opens at its next current zero, as a circuit breaker does.
    pub fn set_fault(&mut self, name: &str, on: bool) -> Result<(), PlantError> {
        let h = match name {
            "fault_3ph" => self.fault_3ph,
            "fault_slg" => self.fault_slg,
            _ => return Err(PlantError::new(PlantErrorKind::UnknownName { what: "fault", name: name.into() })),
        };
        self.clearing.set(&mut self.net, h, on);
        Ok(())
    }

    /// Open or close a breaker of the system (`load_breaker`; on the IEEE feeder `load.NAME`).
    pub fn set_breaker(&mut self, name: &str, closed: bool) -> Result<(), PlantError> {
        match (name, self.load_breaker, &self.ieee34) {
            ("load_breaker", Some(s), _) => {
                self.net.set_switch(s, closed);
                Ok(())
            }
            (_, _, Some(feeder)) => feeder.set_load(&mut self.net, name, closed),
            _ => Err(PlantError::new(PlantErrorKind::UnknownName { what: "breaker", name: name.into() })),
        }
    }

    /// Operate a breaker or fault by name: faults (`fault_*`) as [`DfigPlant::set_fault`]
    /// (`closed` = applied), breakers as [`DfigPlant::set_breaker`].
    pub fn operate(&mut self, name: &str, closed: bool) -> Result<(), PlantError> {
        if name.starts_with("fault_") {
            self.set_fault(name, closed)
        } else {
            self.set_breaker(name, closed)
        }
    }

    /// Every breaker and fault of the system with its state (a fault is closed while any phase
    /// of it conducts).
    pub fn breaker_states(&self) -> impl Iterator<Item = (&str, bool)> + '_ {
        let state = self.net.switches();
        let fault = |h: Handle<Fault>| FaultClearing::applied(&self.net, h);
        [("fault_3ph", fault(self.fault_3ph)), ("fault_slg", fault(self.fault_slg))]
            .into_iter()
            .chain(self.load_breaker.map(|s| ("load_breaker", state.closed(s))))
            .chain(self.ieee34.iter().flat_map(|f| f.load_states(&self.net)))
    }

    /// The IEEE feeder, when it is the grid (bus phasors, taps).
    pub fn feeder_mut(&mut self) -> Option<&mut FeederNetwork> {
        self.ieee34.as_mut()
    }

    /// Scale the grid EMF (1 nominal, 0.85 for a 0.15 pu sag).
    pub fn set_grid_voltage_scale(&mut self, scale: f64) {
        self.net.get_mut(self.grid).set_scale(scale);
    }

    /// The machine's stator voltage, stator current and rotor current in the PLL frame [pu].
    fn machine_pll(&self) -> MachinePll {
        let m = self.net.get(self.dfig);
        let (frame, pll) = (m.frame_rotation(), self.pll.rotation.conj());
        let rot = frame * pll;
        MachinePll {
            v_s: m.stator_voltage() * self.k.per_v * rot,
            i_s: m.stator_current() * self.k.per_i * rot,
            // Rotated by the two factors in turn, as it always was: the same rounding.
            i_r: m.rotor_current() * self.k.per_i * frame * pll,
        }
    }

    /// The rotor-current control errors `i_r_ref - i_r` [pu] (d: active power, q: reactive)
    /// sent to the controller, with the references from MPPT and the Q set point (eq 3.16).
    /// While the crowbar blocks the rotor-side converter they are zero, so the controller holds
    /// its command and resumes from it when the converter is released (the raw errors stay in
    /// [`DfigMeasurements::rotor_current_error`]).
    pub fn rotor_current_errors(&mut self) -> Dq {
        let e = self.raw_rotor_current_errors();
        if self.crowbar_since_s.is_some() {
            Dq::default()
        } else {
            e
        }
    }

    fn raw_rotor_current_errors(&mut self) -> Dq {
        let MachinePll { v_s, i_r, .. } = self.machine_pll();
        let speed = self.drive.generator_speed_pu;
        let p_stator = self.mppt.power_pu(speed) / speed.max(0.5);
        let v = Cplx::new(v_s.re.max(0.1), 0.0);
        self.rotor_reference = rotor_reference(&self.p.machine_pu, v, p_stator, self.q_ref_pu);
        let e = self.rotor_reference - i_r;
        Dq { d: e.re, q: e.im }
    }

    /// The controller's command for the rotor-side converter [pu], before decoupling.
    pub fn set_rotor_command(&mut self, c: Dq) {
        self.rotor_command = Cplx::new(c.d, c.q);
    }

    /// Advance one network step: mechanics, grid-side control, rotor-side voltage (command +
    /// decoupling, limited by the DC link), network, DC link.
    pub fn step(&mut self) -> Result<(), PlantError> {
        crate::timed!(crate::profiling::Stage::PlantControls, self.controls_before_step());
        self.net.step()?;
        if let Some(feeder) = &mut self.ieee34 {
            if feeder.after_step(&mut self.net) {
                self.feeder_measurements = self.measure_feeder();
            }
        }
        crate::timed!(crate::profiling::Stage::PlantControls, self.controls_after_step())
    }

    /// Mechanics, PLL, grid-side control and the rotor-side voltage for the next network step.
    fn controls_before_step(&mut self) {
        let dt = self.net.dt_s();
        let w = self.bases.w;
        // Mechanics.
        let torque_e = -self.net.get(self.dfig).torque_nm() * self.k.per_torque_nm;
        let beta = self.pitch.step(self.drive.generator_speed_pu, dt);
        let t_mech = self.turbine.torque_pu(self.wind_m_s, self.drive.turbine_speed_pu, beta);
        self.drive.step(t_mech, torque_e, dt);
        let speed_pu = self.drive.generator_speed_pu;
        // PLL on the stator bus.
        let gsc = self.net.get(self.gsc);
        let (v_abc, i_abc) = (gsc.bus_voltages(), gsc.currents());
        let v_bus = self.pll.step(v_abc, dt) * self.k.per_v;
        // Grid-side converter: DC voltage and current PI loops, decoupled, in the PLL frame.
        let dc_v = self.dc_link.v_v;
        let i_g = alpha_beta(i_abc) * self.pll.rotation.conj() * self.k.per_i;
        let e_dc = dc_v * self.k.per_dc_link_v - 1.0;
        let e_g = self.gsc_control.emf(e_dc, v_bus, i_g, dc_v * self.k.gsc_limit_per_dc_v, dt);
        let rot_pll = self.pll.rotation;
        self.net.get_mut(self.gsc).set_emf(abc_of(e_g * self.bases.v * rot_pll));
        // Rotor-side converter: command + decoupling, limited by the DC link.
        let MachinePll { v_s, i_s, i_r } = self.machine_pll();
        let v_r = limit_magnitude(
            self.rotor_command + self.decoupling(i_r, i_s, v_s),
            self.dc_link.v_v * self.k.rsc_limit_per_dc_v,
        );
        let m = self.net.get_mut(self.dfig);
        m.rotor_speed_rad_s = speed_pu * w;
        // To the machine frame of the next step: e^{j(theta_pll - w (t + dt))}.
        let next_frame = m.frame_rotation() * self.frame_step;
        m.rotor_voltage = v_r * self.bases.v * rot_pll * next_frame.conj();
    }

    /// DC link, protection and fault clearing after a network step.
    fn controls_after_step(&mut self) -> Result<(), PlantError> {
        let dt = self.net.dt_s();
        let speed_pu = self.drive.generator_speed_pu;
        // DC link energy balance: what the rotor draws and the grid-side converter delivers.
        let machine = self.net.get(self.dfig);
        let (p_rotor, i_rotor_a) = (machine.rotor_power_w(), machine.rotor_current());
        let p_gsc = self.net.get(self.gsc).emf_power_w();
        let p_chopper = self.chopper.power_w(self.dc_link.v_v);
        self.dc_link.step(p_rotor + p_gsc + p_chopper, dt);
        self.protection(i_rotor_a.norm_sqr().sqrt() * self.k.per_i);
        self.clearing.after_step(&mut self.net);
        if !self.dc_link.v_v.is_finite() || !speed_pu.is_finite() {
            let kind =
                PlantErrorKind::Diverged { variable: "dc link voltage or speed".into(), value: self.dc_link.v_v };
            return Err(PlantError::new(kind).at(self.net.time_s()));
        }
        Ok(())
    }

    /// Crowbar and chopper trigger/release logic at rotor current `i_r` [pu], applied from the
    /// next step.
    fn protection(&mut self, i_r: f64) {
        let t = self.net.time_s();
        let v_dc = self.dc_link.v_v * self.k.per_dc_link_v;
        let p = &self.p;
        match self.crowbar_since_s {
            None if i_r > p.crowbar_trigger_current_pu || v_dc > p.crowbar_trigger_dc_pu => {
                self.crowbar_since_s = Some(t);
                self.net.set_switch(self.crowbar, true);
            }
            Some(since) if t - since >= p.crowbar_min_on_s && i_r < p.crowbar_release_current_pu => {
                self.crowbar_since_s = None;
                self.net.set_switch(self.crowbar, false);
            }
            _ => {}
        }
        self.chopper.update(v_dc);
    }

    /// Every feeder bus phase's phasor over the last cycle, when the grid is the IEEE feeder.
    pub fn bus_phasors(&self) -> Option<Vec<super::feeder::BusPhasor>> {
        self.ieee34.as_ref().map(FeederNetwork::bus_phasors)
    }

    /// The feeder's measurements, when the grid is the IEEE feeder: taken at the end of each
    /// cycle (they are fundamentals over a cycle), held in between.
    pub fn feeder_measurements(&self) -> Option<FeederMeasurements> {
        self.feeder_measurements
    }

    fn measure_feeder(&self) -> Option<FeederMeasurements> {
        let f = self.ieee34.as_ref()?;
        let c = self.p.ieee34.as_ref()?;
        let mean = |bus: &str| f.bus_voltage_pu(bus).map_or(f64::NAN, |v| v.iter().sum::<f64>() / 3.0);
        let s = f.source_power_va();
        Some(FeederMeasurements {
            substation_v_pu: mean(f.substation_bus()),
            substation_p_mw: s.re / 1e6,
            substation_q_mvar: s.im / 1e6,
            fault_bus_v_pu: mean(&c.feeder.fault_bus),
        })
    }

    /// Measurements for telemetry and metrics.
    pub fn measurements(&self) -> DfigMeasurements {
        let m = self.net.get(self.dfig);
        let (p_s, q_s) = m.stator_power();
        let gsc = self.net.get(self.gsc);
        let p_g: f64 = gsc.currents().iter().zip(gsc.bus_voltages()).map(|(i, v)| i * v).sum();
        let MachinePll { v_s, i_s, i_r } = self.machine_pll();
        DfigMeasurements {
            stator_voltage_pu: v_s.norm(),
            stator_p_pu: -p_s / self.bases.s,
            stator_q_pu: -q_s / self.bases.s,
            total_p_pu: (-p_s + p_g) / self.bases.s,
            dc_link_pu: self.dc_link.v_v / self.p.dc_link_v,
            rotor_current: i_r,
            stator_current_pu: i_s.norm(),
            speed_pu: self.drive.generator_speed_pu,
            torque_pu: -m.torque_nm() / (self.bases.s / (self.bases.w / self.machine.pole_pairs)),
            mechanical_p_pu: self.turbine.power_pu(self.wind_m_s, self.drive.turbine_speed_pu, self.pitch.angle_deg()),
            pitch_deg: self.pitch.angle_deg(),
            rotor_current_error: self.rotor_reference - i_r,
            crowbar_on: self.crowbar_since_s.is_some(),
            chopper_on: self.chopper.on,
        }
    }

    /// The stator bus nodes.
    pub fn stator_bus(&self) -> [NodeId; 3] {
        self.stator_bus
    }
}

/// The steady state the plant starts in, per unit in the PLL frame (stator voltage on the d
/// axis), currents towards the grid where named `i_gen`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct OperatingPoint {
    v_s: Cplx,
    i_r: Cplx,
    i_s: Cplx,
    v_r: Cplx,
    /// Grid-side converter current into the stator bus.
    i_g: Cplx,
    /// Current from the stator bus towards the grid (through the transformer).
    i_gen: Cplx,
    /// Voltage behind the transformer's leakage (its grid side, referred).
    v_b: Cplx,
}

impl OperatingPoint {
    /// MPPT power at `speed_pu`, reactive power `q_ref_pu`, stator voltage `v_mag` on the d axis.
    fn new(lp: &DfigPu, mppt: &Mppt, speed_pu: f64, v_mag: f64, q_ref_pu: f64, z_t: Cplx) -> Self {
        let p_total = mppt.power_pu(speed_pu);
        let slip = 1.0 - speed_pu;
        let (ls, lr, lm) = (lp.lls + lp.lm, lp.llr + lp.lm, lp.lm);
        let v_s = Cplx::new(v_mag, 0.0);
        let i_r = rotor_reference(lp, v_s, p_total / (1.0 - slip), q_ref_pu);
        // Stator current from v_s = R_s i_s + j psi_s, psi_s = L_s i_s + L_m i_r (pu, w = 1).
        let i_s = (v_s - Cplx::new(0.0, lm) * i_r) / Cplx::new(lp.rs, ls);
        let psi_r = i_r * lr + i_s * lm;
        let v_r = i_r * lp.rr + Cplx::new(0.0, slip) * psi_r;
        let p_rotor = (v_r * i_r.conj()).re; // into the rotor
                                             // The grid-side converter delivers what the rotor draws from the DC link (into the bus).
        let i_g = Cplx::new(-p_rotor / v_s.re, 0.0);
        let i_gen = i_g - i_s;
        Self { v_s, i_r, i_s, v_r, i_g, i_gen, v_b: v_s - z_t * i_gen }
    }
}

/// The DFIG's operating point on the IEEE feeder and the feeder's power flow with it: the
/// stator voltage magnitude is iterated until the power flow, with the DFIG's injection at its
/// bus, gives the voltage the operating point assumed there; the rotation takes the PLL frame
/// to the feeder's angle.
fn feeder_operating_point(
    c: &Ieee34Connection,
    frequency_hz: f64,
    rating_va: f64,
    op: impl Fn(f64) -> OperatingPoint,
) -> Result<(OperatingPoint, Cplx, FeederCircuit, powerflow::PowerFlow), PlantError> {
    let mut circuit = load_circuit(&c.feeder.script, frequency_hz)?;
    let nodes: Vec<usize> = (1..=3).map(|ph| circuit.node(&c.bus, ph)).collect::<Option<_>>().ok_or_else(|| {
        PlantError::new(PlantErrorKind::UnknownName { what: "three-phase feeder bus", name: c.bus.clone() })
    })?;
    let base = circuit.v_base_ln_v[nodes[0]];
    let mut v_mag = 1.0;
    for _ in 0..50 {
        let o = op(v_mag);
        // Power delivered into the feeder bus, per phase [VA].
        let s_phase = o.v_b * o.i_gen.conj() * (rating_va / 3.0);
        let injections: Vec<Injection> = nodes.iter().map(|&node| Injection { node, s_va: s_phase }).collect();
        let pf = starting_point(&mut circuit, &injections, &c.feeder.taps)?;
        let v_bus_pu = pf.v[nodes[0]].norm() / base;
        if (v_bus_pu - o.v_b.norm()).abs() < 1e-9 {
            let rotation = Cplx::from_polar(1.0, pf.v[nodes[0]].arg() - o.v_b.arg());
            return Ok((o, rotation, circuit, pf));
        }
        v_mag *= v_bus_pu / o.v_b.norm();
    }
    let message = format!("no steady state for the DFIG at bus {}: its voltage did not settle", c.bus);
    Err(PlantError::new(PlantErrorKind::Feeder(message)))
}

/// Rotor current references (eq 3.16 in per unit, stator-voltage orientation, motor-convention
/// currents): `i_rd = (L_s / (L_m v_sd)) P_gen`, `i_rq = -(L_s / (L_m v_sd)) Q_gen - v_sd / L_m`.
pub fn rotor_reference(m: &DfigPu, v_s: Cplx, p_gen_pu: f64, q_gen_pu: f64) -> Cplx {
    let ls = m.lls + m.lm;
    let k = ls / (m.lm * v_s.re);
    Cplx::new(k * p_gen_pu, -k * q_gen_pu - v_s.re / m.lm)
}
