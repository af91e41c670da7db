//! A DFIG wind turbine unit: the machine, the averaged rotor- and grid-side converters with the
//! DC link, the grid-side converter's own control, crowbar and chopper, the PLL, the turbine
//! and drive train, and the rotor-side reference calculator with its decoupling terms.
//!
//! Its loop `dfig/rsc` is the thesis's rotor-side current loop: the unit forms its errors
//! (MPPT and Q references minus the rotor current, [`DfigUnit::rotor_current_errors`]) and takes
//! the controller's command (before decoupling); whatever controller runs there (PI, type-1,
//! type-2, a ROS 2 node) is outside the plant. Per unit on the machine rating; the dq frame of
//! all the control is the PLL's (stator-voltage oriented).

mod operating_point;

pub use operating_point::rotor_reference;

use super::components::{abc_of, alpha_beta, expj, AveragedConverter, Cplx, Dfig, DfigParams as MachineParams, DfigPu};
use super::converter_control::{limit_magnitude, Chopper, DcLink, GridSideControl};
use super::drive_train::{DriveTrain, DriveTrainParams};
use super::error::{check, PlantError, PlantErrorKind};
use super::grid::Connection;
use super::network::{Handle, Network, NetworkBuilder, NodeId, SwitchId};
use super::pll::Pll;
use super::turbine::{Mppt, PitchController, Turbine};
use super::unit::{Bases, InputSpec, LoopSpec, Unit};
use crate::frames::Dq;
use operating_point::OperatingPoint;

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

/// The smallest speed [pu] and stator voltage [pu] the rotor-current references divide by: a
/// stalled machine or a collapsed voltage gives bounded references, not infinite ones.
const REFERENCE_MIN_SPEED_PU: f64 = 0.5;
const REFERENCE_MIN_VOLTAGE_PU: f64 = 0.1;

/// The DFIG's loop.
pub const LOOPS: [LoopSpec; 1] =
    [LoopSpec { name: "dfig/rsc", node: "dfig_rsc_controller", error_is: "rotor current [pu]" }];
/// Its trace columns: its measurements, its raw errors and the crowbar's state.
const TRACE_COLUMNS: [(&str, bool); 12] = [
    ("stator_voltage_pu", false),
    ("stator_p_pu", false),
    ("stator_q_pu", false),
    ("total_p_pu", false),
    ("dc_link_pu", false),
    ("rotor_current_pu", false),
    ("stator_current_pu", false),
    ("speed_pu", false),
    ("wind_m_s", false),
    ("error_d_pu", false),
    ("error_q_pu", false),
    ("crowbar", true),
];
/// Its inputs.
const INPUTS: [InputSpec; 2] = [
    InputSpec { name: "wind_m_s", range: (0.0, 60.0), what: "wind speed [m/s]" },
    InputSpec { name: "q_ref_pu", range: (-1.0, 1.0), what: "stator reactive power reference, generated [pu]" },
];

/// Parameters of a DFIG unit (defaults: the thesis's real-time `smib` case where it is specific,
/// REFERENCES.md §3 where it is silent).
#[derive(Debug, Clone, PartialEq)]
pub struct DfigParams {
    /// Machine rating [VA] (2 MW, THESIS.md §3.7).
    pub rating_va: f64,
    /// Stator line-to-line voltage [V rms] (690).
    pub v_rms_ll_v: f64,
    /// Grid frequency [Hz] (60).
    pub frequency_hz: f64,
    /// Machine data in per unit of the rating (the MathWorks 1.5 MW set: the thesis gives none).
    pub machine_pu: DfigPu,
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
    /// Mechanical power at the base wind speed on the MPPT curve [pu of the rating] (0.73).
    pub power_at_base_wind_pu: f64,
    /// Drive train.
    pub drive_train: DriveTrainParams,
    /// Initial wind speed [m/s] (12).
    pub wind_m_s: f64,
}

impl Default for DfigParams {
    fn default() -> Self {
        Self {
            rating_va: 2.0e6,
            v_rms_ll_v: 690.0,
            frequency_hz: 60.0,
            machine_pu: DfigPu::MATHWORKS_1_5MW,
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
            rated_speed_pu: 1.2,
            crowbar_r_pu: 0.3,
            crowbar_trigger_current_pu: 2.0,
            crowbar_trigger_dc_pu: 1.1,
            crowbar_release_current_pu: 1.2,
            crowbar_min_on_s: 0.06,
            chopper_on_pu: 1.1,
            chopper_off_pu: 1.05,
            chopper_r_ohm: 2.0,
            power_at_base_wind_pu: 0.73,
            drive_train: DriveTrainParams::default(),
            wind_m_s: 12.0,
        }
    }
}

/// The DFIG's measurements for telemetry and metrics, per unit unless named otherwise.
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
    fn new(p: &DfigParams, bases: &Bases, pole_pairs: f64) -> Self {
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

/// The DFIG unit.
pub struct DfigUnit {
    p: DfigParams,
    bases: Bases,
    machine: MachineParams,
    dfig: Handle<Dfig>,
    gsc: Handle<AveragedConverter>,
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
    wind_m_s: f64,
    /// Reactive power reference, generated [pu].
    q_ref_pu: f64,
    rotor_reference: Cplx,
    /// `e^{j w dt}`: advances the machine frame by one step.
    frame_step: Cplx,
    k: StepConstants,
}

/// A DFIG unit before its network exists: its parameters checked, its steady state for any
/// stator voltage ([`DfigStart::operating_point`]), what its connection needs.
pub struct DfigStart {
    p: DfigParams,
    bases: Bases,
    machine: MachineParams,
    turbine: Turbine,
    mppt: Mppt,
    speed_pu: f64,
}

/// The DFIG's steady state for the grid (opaque outside the unit).
#[derive(Debug, Clone, Copy)]
pub struct DfigSteadyState(OperatingPoint);

impl DfigStart {
    /// Check the parameters; the unit at the steady state of its initial wind speed on the
    /// MPPT curve (the optimal speed for the wind).
    pub fn new(p: DfigParams) -> Result<Self, PlantError> {
        check(p.rating_va > 0.0, "dfig", "rating_va", p.rating_va, "a positive rating [VA]")?;
        check(p.dc_link_c_f > 0.0, "dfig", "dc_link_c_f", p.dc_link_c_f, "a positive capacitance [F]")?;
        check(
            p.converter_fraction > 0.0 && p.converter_fraction <= 1.0,
            "dfig",
            "converter_fraction",
            p.converter_fraction,
            "a fraction in (0, 1]",
        )?;
        let bases = Bases::new(p.rating_va, p.v_rms_ll_v, p.frequency_hz);
        let machine = MachineParams::from_pu(p.rating_va, p.v_rms_ll_v, p.frequency_hz, p.machine_pu);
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
        let speed_pu =
            (p.rated_speed_pu * p.wind_m_s / turbine.base_wind_m_s).clamp(LOWEST_START_SPEED_PU, p.rated_speed_pu);
        Ok(Self { p, bases, machine, turbine, mppt, speed_pu })
    }

    /// The steady state at stator voltage magnitude `v_mag` [pu] (MPPT power, the Q
    /// reference), and what the grid sees of it.
    pub fn operating_point(&self, v_mag: f64) -> (DfigSteadyState, Connection) {
        let p = &self.p;
        let z_t = Cplx::new(p.transformer_r_pu, p.transformer_x_pu);
        let o = OperatingPoint::new(&p.machine_pu, &self.mppt, self.speed_pu, v_mag, p.q_ref_pu, z_t);
        let c = Connection {
            bases: self.bases,
            v_rms_ll_v: p.v_rms_ll_v,
            frequency_hz: p.frequency_hz,
            z_transformer: z_t,
            i_out: o.i_gen,
            v_hv: o.v_b,
        };
        (DfigSteadyState(o), c)
    }

    /// The unit's rating [VA].
    pub fn rating_va(&self) -> f64 {
        self.p.rating_va
    }

    /// Add the machine, its crowbar and the grid-side converter on `stator_bus`, in steady state
    /// `s`, `rotation` turning the PLL frame to the network's angle.
    pub fn add(
        self,
        b: &mut NetworkBuilder,
        stator_bus: [NodeId; 3],
        s: DfigSteadyState,
        rotation: Cplx,
        dt_s: f64,
    ) -> Result<DfigUnit, PlantError> {
        let Self { p, bases, machine, turbine, mppt, speed_pu: speed } = self;
        let OperatingPoint { v_s, i_r, i_s, v_r, i_g, .. } = s.0;
        let w = bases.w;
        let to_abc = |x: Cplx, base: f64| super::components::dq_to_abc(x * rotation * base, 0.0);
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
        let t_mech = turbine.torque_pu(p.wind_m_s, speed, 0.0);
        let drive = DriveTrain::new(p.drive_train, speed, t_mech)?;
        let mut unit = DfigUnit {
            bases,
            machine,
            dfig,
            gsc,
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
            wind_m_s: p.wind_m_s,
            q_ref_pu: p.q_ref_pu,
            rotor_reference: i_r,
            frame_step: expj(w * dt_s),
            k: StepConstants::new(&p, &bases, machine.pole_pairs),
            p,
        };
        unit.rotor_command = v_r - unit.decoupling(i_r, i_s, v_s);
        Ok(unit)
    }
}

impl DfigUnit {
    /// Wind speed [m/s].
    pub fn wind_m_s(&self) -> f64 {
        self.wind_m_s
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

    /// The machine's stator voltage, stator current and rotor current in the PLL frame [pu].
    fn machine_pll(&self, net: &Network) -> MachinePll {
        let m = net.get(self.dfig);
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
    pub fn rotor_current_errors(&mut self, net: &Network) -> Dq {
        let e = self.raw_rotor_current_errors(net);
        if self.crowbar_since_s.is_some() {
            Dq::default()
        } else {
            e
        }
    }

    fn raw_rotor_current_errors(&mut self, net: &Network) -> Dq {
        let MachinePll { v_s, i_r, .. } = self.machine_pll(net);
        let speed = self.drive.generator_speed_pu;
        let p_stator = self.mppt.power_pu(speed) / speed.max(REFERENCE_MIN_SPEED_PU);
        let v = Cplx::new(v_s.re.max(REFERENCE_MIN_VOLTAGE_PU), 0.0);
        self.rotor_reference = rotor_reference(&self.p.machine_pu, v, p_stator, self.q_ref_pu);
        let e = self.rotor_reference - i_r;
        Dq { d: e.re, q: e.im }
    }

    /// Mechanics, PLL, grid-side control and the rotor-side voltage for the next network step.
    fn controls_before_step(&mut self, net: &mut Network) {
        let dt = net.dt_s();
        let w = self.bases.w;
        // Mechanics.
        let torque_e = -net.get(self.dfig).torque_nm() * self.k.per_torque_nm;
        let beta = self.pitch.step(self.drive.generator_speed_pu, dt);
        let t_mech = self.turbine.torque_pu(self.wind_m_s, self.drive.turbine_speed_pu, beta);
        self.drive.step(t_mech, torque_e, dt);
        let speed_pu = self.drive.generator_speed_pu;
        // PLL on the stator bus.
        let gsc = net.get(self.gsc);
        let (v_abc, i_abc) = (gsc.bus_voltages(), gsc.currents());
        let v_bus = self.pll.step(v_abc, dt) * self.k.per_v;
        // Grid-side converter: DC voltage and current PI loops, decoupled, in the PLL frame.
        let dc_v = self.dc_link.v_v;
        let i_g = alpha_beta(i_abc) * self.pll.rotation.conj() * self.k.per_i;
        let e_dc = dc_v * self.k.per_dc_link_v - 1.0;
        let e_g = self.gsc_control.emf(e_dc, v_bus, i_g, dc_v * self.k.gsc_limit_per_dc_v, dt);
        let rot_pll = self.pll.rotation;
        net.get_mut(self.gsc).set_emf(abc_of(e_g * self.bases.v * rot_pll));
        // Rotor-side converter: command + decoupling, limited by the DC link.
        let MachinePll { v_s, i_s, i_r } = self.machine_pll(net);
        let v_r = limit_magnitude(
            self.rotor_command + self.decoupling(i_r, i_s, v_s),
            self.dc_link.v_v * self.k.rsc_limit_per_dc_v,
        );
        let m = net.get_mut(self.dfig);
        m.rotor_speed_rad_s = speed_pu * w;
        // To the machine frame of the next step: e^{j(theta_pll - w (t + dt))}.
        let next_frame = m.frame_rotation() * self.frame_step;
        m.rotor_voltage = v_r * self.bases.v * rot_pll * next_frame.conj();
    }

    /// DC link and protection after a network step.
    fn controls_after_step(&mut self, net: &mut Network) -> Result<(), PlantError> {
        let dt = net.dt_s();
        let speed_pu = self.drive.generator_speed_pu;
        // DC link energy balance: what the rotor draws and the grid-side converter delivers.
        let machine = net.get(self.dfig);
        let (p_rotor, i_rotor_a) = (machine.rotor_power_w(), machine.rotor_current());
        let p_gsc = net.get(self.gsc).emf_power_w();
        let p_chopper = self.chopper.power_w(self.dc_link.v_v);
        self.dc_link.step(p_rotor + p_gsc + p_chopper, dt);
        self.protection(net, i_rotor_a.norm_sqr().sqrt() * self.k.per_i);
        if !self.dc_link.v_v.is_finite() || !speed_pu.is_finite() {
            let kind =
                PlantErrorKind::Diverged { variable: "dc link voltage or speed".into(), value: self.dc_link.v_v };
            return Err(PlantError::new(kind).at(net.time_s()));
        }
        Ok(())
    }

    /// Crowbar and chopper trigger/release logic at rotor current `i_r` [pu], applied from the
    /// next step.
    fn protection(&mut self, net: &mut Network, i_r: f64) {
        let t = net.time_s();
        let v_dc = self.dc_link.v_v * self.k.per_dc_link_v;
        let p = &self.p;
        match self.crowbar_since_s {
            None if i_r > p.crowbar_trigger_current_pu || v_dc > p.crowbar_trigger_dc_pu => {
                self.crowbar_since_s = Some(t);
                net.set_switch(self.crowbar, true);
            }
            Some(since) if t - since >= p.crowbar_min_on_s && i_r < p.crowbar_release_current_pu => {
                self.crowbar_since_s = None;
                net.set_switch(self.crowbar, false);
            }
            _ => {}
        }
        self.chopper.update(v_dc);
    }

    /// Measurements for telemetry and metrics.
    pub fn measurements(&self, net: &Network) -> DfigMeasurements {
        let m = net.get(self.dfig);
        let (p_s, q_s) = m.stator_power();
        let gsc = net.get(self.gsc);
        let p_g: f64 = gsc.currents().iter().zip(gsc.bus_voltages()).map(|(i, v)| i * v).sum();
        let MachinePll { v_s, i_s, i_r } = self.machine_pll(net);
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
}

impl Unit for DfigUnit {
    fn name(&self) -> &'static str {
        "dfig"
    }
    fn loops(&self) -> &'static [LoopSpec] {
        &LOOPS
    }
    fn steady_command(&self, _ix: usize) -> Dq {
        self.steady_rotor_command()
    }
    fn errors(&mut self, net: &Network, _ix: usize) -> Dq {
        self.rotor_current_errors(net)
    }
    fn set_command(&mut self, _ix: usize, c: Dq) {
        self.rotor_command = Cplx::new(c.d, c.q);
    }
    fn before_step(&mut self, net: &mut Network) {
        crate::timed!(crate::profiling::Stage::PlantControls, self.controls_before_step(net));
    }
    fn after_step(&mut self, net: &mut Network) -> Result<(), PlantError> {
        crate::timed!(crate::profiling::Stage::PlantControls, self.controls_after_step(net))
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &INPUTS
    }
    fn set_input(&mut self, name: &str, value: f64) {
        match name {
            "wind_m_s" => self.wind_m_s = value,
            "q_ref_pu" => self.q_ref_pu = value,
            _ => {}
        }
    }
    fn trace_columns(&self) -> &'static [(&'static str, bool)] {
        &TRACE_COLUMNS
    }
    fn push_trace(&self, net: &Network, out: &mut Vec<f64>) {
        let m = self.measurements(net);
        out.extend([
            m.stator_voltage_pu,
            m.stator_p_pu,
            m.stator_q_pu,
            m.total_p_pu,
            m.dc_link_pu,
            m.rotor_current.norm(),
            m.stator_current_pu,
            m.speed_pu,
            self.wind_m_s,
            m.rotor_current_error.re,
            m.rotor_current_error.im,
            f64::from(u8::from(m.crowbar_on)),
        ]);
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
