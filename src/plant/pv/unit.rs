//! The PV unit (THESIS.md ch 5.2): the array on a DC link capacitor, a single-stage three-phase
//! voltage-source converter (averaged) with an LCL filter (eqs 5.7-5.13), its PLL, its current
//! control and its reference calculator.
//!
//! Loop `pv/inverter` is the power loop: the unit forms the errors `P_ref - P` (d) and
//! `Q_ref - Q` (q) at its terminals [pu of its rating], the controller (PI, type-1, type-2: the
//! thesis's controllers take power errors) answers with the grid current reference - active
//! current on d, reactive current (positive: generated) on q [pu] - and the unit's inner current
//! loop drives the converter to it. The DC link is not regulated: it settles where the array
//! gives what the converter draws, on the array's stable side of its maximum power point, and
//! a DC guard lowers the active current when the DC voltage falls below it. The inverter
//! (filter, PLL, current loop) is the one the battery shares (src/plant/inverter.rs).

use super::array::{ArrayDiode, PvArray};
use crate::frames::Dq;
use crate::plant::components::Cplx;
use crate::plant::converter_control::{limit_magnitude, DcLink};
use crate::plant::error::{check, PlantError, PlantErrorKind};
use crate::plant::grid::Connection;
use crate::plant::inverter::{InverterSite, InverterSteady, LclInverter, LclParams};
use crate::plant::network::{Network, NetworkBuilder, NodeId};
use crate::plant::unit::{Bases, InputSpec, LoopSpec, Unit};

/// Parameters of a PV unit (defaults: the chapter-5 PV of 1.2 MW; THESIS.md is silent on all
/// but the model and its rating: docs/choices.md says why each).
#[derive(Debug, Clone, PartialEq)]
pub struct PvParams {
    /// The array.
    pub array: PvArray,
    /// Inverter rating [VA] (1.2 MVA).
    pub rating_va: f64,
    /// Terminal line-to-line voltage [V rms] (480).
    pub v_rms_ll_v: f64,
    /// Frequency [Hz] (60).
    pub frequency_hz: f64,
    /// Transformer leakage reactance and resistance [pu of the rating] (0.06, 0.006).
    pub transformer_x_pu: f64,
    /// Transformer resistance [pu].
    pub transformer_r_pu: f64,
    /// The LCL filter and its current loop.
    pub filter: LclParams,
    /// DC link capacitance [F] (20 mF).
    pub dc_link_c_f: f64,
    /// Largest current reference [pu] (1.1).
    pub current_limit_pu: f64,
    /// Power set point [pu of the rating] in constant-power mode (0.8333: 1 MW).
    pub p_set_pu: f64,
    /// Track the array's maximum power point instead of the set point.
    pub mppt: bool,
    /// Reactive power reference, generated [pu] (0).
    pub q_ref_pu: f64,
    /// Irradiance [W/m2] (1000) and cell temperature [degC] (25) at the start.
    pub irradiance_w_m2: f64,
    /// Cell temperature [degC].
    pub temperature_c: f64,
}

impl Default for PvParams {
    fn default() -> Self {
        Self {
            array: PvArray { module: super::array::PvModule::KYOCERA_KD240GX_LFB, series: 28, strings: 179 },
            rating_va: 1.2e6,
            v_rms_ll_v: 480.0,
            frequency_hz: 60.0,
            transformer_x_pu: 0.06,
            transformer_r_pu: 0.006,
            filter: LclParams::default(),
            dc_link_c_f: 20e-3,
            current_limit_pu: 1.1,
            p_set_pu: 1.0 / 1.2,
            mppt: false,
            q_ref_pu: 0.0,
            irradiance_w_m2: 1000.0,
            temperature_c: 25.0,
        }
    }
}

impl PvParams {
    /// The LCL filter's resonance [Hz] ([`LclParams::resonance_hz`]).
    pub fn lcl_resonance_hz(&self) -> f64 {
        self.filter.resonance_hz(self.frequency_hz)
    }
}

/// The DC guard: below the array's maximum-power-point voltage the active current the converter
/// may draw falls, to none at this share below it. The power loop is slow (its controller is the
/// thesis's), the DC link fast: without the guard a sudden loss of irradiance would pull the
/// link past the maximum power point onto the array's unstable side and collapse it.
const DC_GUARD_SPAN: f64 = 0.05;

/// The PV's loop.
pub const LOOPS: [LoopSpec; 1] =
    [LoopSpec { name: "pv/inverter", node: "pv_controller", error_is: "active and reactive power [pu]" }];
const INPUTS: [InputSpec; 5] = [
    InputSpec { name: "irradiance_w_m2", range: (0.0, 1500.0), what: "irradiance [W/m2]" },
    InputSpec { name: "temperature_c", range: (-40.0, 100.0), what: "cell temperature [degC]" },
    InputSpec { name: "p_set_pu", range: (0.0, 1.2), what: "power set point [pu]" },
    InputSpec { name: "q_ref_pu", range: (-1.0, 1.0), what: "reactive power reference, generated [pu]" },
    InputSpec { name: "in_service", range: (0.0, 1.0), what: "in service (1) or tripped (0)" },
];
const TRACE_COLUMNS: [(&str, bool); 12] = [
    ("p_pu", false),
    ("q_pu", false),
    ("terminal_voltage_pu", false),
    ("dc_link_v", false),
    ("array_p_pu", false),
    ("p_ref_pu", false),
    ("current_d_pu", false),
    ("current_q_pu", false),
    ("error_d_pu", false),
    ("error_q_pu", false),
    ("irradiance_w_m2", false),
    ("temperature_c", false),
];

/// The PV unit's measurements for telemetry and metrics, per unit of its rating unless named.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PvMeasurements {
    /// Active power delivered at the terminals [pu].
    pub p_pu: f64,
    /// Reactive power delivered [pu].
    pub q_pu: f64,
    /// Terminal voltage magnitude [pu].
    pub terminal_voltage_pu: f64,
    /// Grid current in the PLL frame: active (d) and reactive, generated (q) [pu].
    pub current: Dq,
    /// The converter's current through L1, as `current` [pu].
    pub converter_current: Dq,
    /// DC link voltage [V].
    pub dc_link_v: f64,
    /// Power from the array [pu].
    pub array_p_pu: f64,
    /// Array current [A].
    pub array_current_a: f64,
    /// The power reference the errors were formed with [pu].
    pub p_ref_pu: f64,
    /// The loop's errors [pu].
    pub error: Dq,
    /// Irradiance [W/m2].
    pub irradiance_w_m2: f64,
    /// Cell temperature [degC].
    pub temperature_c: f64,
}

/// A PV unit before its network exists.
pub struct PvStart {
    p: PvParams,
    bases: Bases,
    diode: ArrayDiode,
}

/// The PV's steady state for the grid.
#[derive(Debug, Clone, Copy)]
pub struct PvSteadyState {
    inverter: InverterSteady,
    dc_v: f64,
}

impl PvStart {
    /// Check the parameters.
    pub fn new(p: PvParams) -> Result<Self, PlantError> {
        p.array.validate()?;
        let c = |ok, name, v, expected| check(ok, "pv", name, v, expected);
        c(p.rating_va > 0.0, "rating_va", p.rating_va, "a positive rating [VA]")?;
        c(p.dc_link_c_f > 0.0, "dc_link_c_f", p.dc_link_c_f, "a positive capacitance [F]")?;
        p.filter.validate("pv")?;
        let bases = Bases::new(p.rating_va, p.v_rms_ll_v, p.frequency_hz);
        let diode = p.array.at(p.irradiance_w_m2, p.temperature_c);
        Ok(Self { p, bases, diode })
    }

    /// The unit's rating [VA].
    pub fn rating_va(&self) -> f64 {
        self.p.rating_va
    }

    /// The steady state at terminal voltage `v_mag` [pu]: the power reference delivered (the
    /// set point, or the maximum power point, whichever is lower), the Q reference; an error
    /// when the array cannot give what the converter needs.
    pub fn operating_point(&self, v_mag: f64) -> Result<(PvSteadyState, Connection), PlantError> {
        let p = &self.p;
        let p_ref = reference_power(p, self.diode.max_power_point(), p.p_set_pu);
        let v_t = Cplx::new(v_mag, 0.0);
        // S = v conj(i) towards the grid; q of the reactive current is generated Q.
        let i2 = Cplx::new(p_ref, -p.q_ref_pu) / v_mag;
        let inverter = p.filter.steady(v_t, i2);
        let p_dc_w = inverter.dc_power_pu() * self.bases.s;
        let dc_v = dc_voltage_for(&self.diode, p_dc_w).ok_or_else(|| {
            let (v, i) = self.diode.max_power_point();
            PlantError::new(PlantErrorKind::Structure(format!(
                "the PV array gives at most {:.0} kW at {} W/m2 and {} degC; its converter needs {:.0} kW for p_set_pu {}",
                v * i / 1e3,
                p.irradiance_w_m2,
                p.temperature_c,
                p_dc_w / 1e3,
                p.p_set_pu
            )))
        })?;
        let z_t = Cplx::new(p.transformer_r_pu, p.transformer_x_pu);
        let c = Connection {
            bases: self.bases,
            v_rms_ll_v: p.v_rms_ll_v,
            frequency_hz: p.frequency_hz,
            z_transformer: z_t,
            i_out: i2,
            v_hv: v_t - z_t * i2,
        };
        Ok((PvSteadyState { inverter, dc_v }, c))
    }

    /// Add the filter and the converter at `terminal`, in steady state `s`.
    pub fn add(
        self,
        b: &mut NetworkBuilder,
        terminal: [NodeId; 3],
        s: PvSteadyState,
        rotation: Cplx,
    ) -> Result<PvUnit, PlantError> {
        let Self { p, bases, diode } = self;
        let i = &s.inverter;
        let site = InverterSite { name: "pv", terminal, rotation };
        let inverter = LclInverter::add(b, site, p.filter, (bases, p.frequency_hz), i)?;
        Ok(PvUnit {
            inverter,
            dc_link: DcLink::new(p.dc_link_c_f, s.dc_v),
            diode,
            mpp: diode.max_power_point(),
            current_reference: Cplx::new(i.i2.re, -i.i2.im),
            irradiance_w_m2: p.irradiance_w_m2,
            temperature_c: p.temperature_c,
            p_ref_pu: reference_power(&p, diode.max_power_point(), p.p_set_pu),
            last_error: Dq::default(),
            tripped: false,
            bases,
            p,
        })
    }
}

/// The share of the array's maximum power the reference may ask for: the rest covers the
/// converter's and filter's losses, so the DC link settles on the array's stable side of its
/// maximum power point (an ideal tracker would sit on the point itself, the edge).
const MPP_HEADROOM: f64 = 0.98;

/// The power the unit is asked for before the DC guard [pu]: the set point, or what the array
/// can give (its maximum power less the headroom) when that is lower, or always in MPPT mode.
fn reference_power(p: &PvParams, (v, i): (f64, f64), p_set_pu: f64) -> f64 {
    let available = MPP_HEADROOM * v * i / p.rating_va;
    if p.mppt {
        available
    } else {
        p_set_pu.min(available)
    }
}

/// The DC voltage on the array's stable side (above its maximum power point) where it gives
/// `p_w`: bisection, the power falling from the maximum power point to 0 at open circuit.
fn dc_voltage_for(diode: &ArrayDiode, p_w: f64) -> Option<f64> {
    let (v_mp, i_mp) = diode.max_power_point();
    if p_w > v_mp * i_mp {
        return None;
    }
    let (mut lo, mut hi) = (v_mp, diode.open_circuit_v());
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid * diode.current_a(mid) > p_w {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// The PV unit.
pub struct PvUnit {
    p: PvParams,
    bases: Bases,
    inverter: LclInverter,
    dc_link: DcLink,
    diode: ArrayDiode,
    /// The array's maximum power point `(V, A)` at the present irradiance and temperature (found
    /// when they change, not every sample).
    mpp: (f64, f64),
    /// The controller's command: active and reactive (generated) current [pu].
    current_reference: Cplx,
    irradiance_w_m2: f64,
    temperature_c: f64,
    p_ref_pu: f64,
    last_error: Dq,
    /// Tripped (input `in_service` 0): the inverter is blocked, its current held at zero, and the
    /// array runs open circuit.
    tripped: bool,
}

impl PvUnit {
    /// The largest active current the DC guard lets the converter draw at DC voltage `dc_v` [pu].
    fn guarded_current_pu(&self, dc_v: f64) -> f64 {
        let v_mpp = self.mpp.0;
        let shortfall = ((v_mpp - dc_v) / (v_mpp * DC_GUARD_SPAN)).clamp(0.0, 1.0);
        self.p.current_limit_pu * (1.0 - shortfall)
    }

    /// The array at new conditions.
    fn update_array(&mut self) {
        self.diode = self.p.array.at(self.irradiance_w_m2, self.temperature_c);
        self.mpp = self.diode.max_power_point();
    }

    /// Measurements for telemetry and metrics.
    pub fn measurements(&self, net: &Network) -> PvMeasurements {
        let (i, v) = self.inverter.terminal(net);
        let (_, i1) = self.inverter.converter(net);
        let s = v * i.conj();
        let v_dc = self.dc_link.v_v;
        let i_pv = self.diode.current_a(v_dc);
        PvMeasurements {
            converter_current: Dq { d: i1.re, q: -i1.im },
            p_pu: s.re,
            q_pu: s.im,
            terminal_voltage_pu: v.norm(),
            current: Dq { d: i.re, q: -i.im },
            dc_link_v: v_dc,
            array_p_pu: v_dc * i_pv / self.bases.s,
            array_current_a: i_pv,
            p_ref_pu: self.p_ref_pu,
            error: self.last_error,
            irradiance_w_m2: self.irradiance_w_m2,
            temperature_c: self.temperature_c,
        }
    }

    /// The unit's parameters (its set points as they are now).
    pub fn params(&self) -> &PvParams {
        &self.p
    }
}

impl Unit for PvUnit {
    fn name(&self) -> &'static str {
        "pv"
    }
    fn loops(&self) -> &'static [LoopSpec] {
        &LOOPS
    }
    fn steady_command(&self, _ix: usize) -> Dq {
        Dq { d: self.current_reference.re, q: self.current_reference.im }
    }
    fn errors(&mut self, net: &Network, _ix: usize) -> Dq {
        let (i, v) = self.inverter.terminal(net);
        let s = v * i.conj();
        let (p_ref, q_ref) = match self.tripped {
            false => (reference_power(&self.p, self.mpp, self.p.p_set_pu), self.p.q_ref_pu),
            true => (0.0, 0.0),
        };
        self.p_ref_pu = p_ref;
        self.last_error = Dq { d: p_ref - s.re, q: q_ref - s.im };
        self.last_error
    }
    fn set_command(&mut self, _ix: usize, c: Dq) {
        let limit = self.p.current_limit_pu;
        self.current_reference = limit_magnitude(Cplx::new(c.d, c.q), limit);
    }
    fn before_step(&mut self, net: &mut Network) {
        // The grid current reference in the frame's convention (q of the current is minus the
        // reactive one), its active part within the DC guard.
        let i_d = self.current_reference.re.min(self.guarded_current_pu(self.dc_link.v_v));
        let i2_ref = if self.tripped { Cplx::default() } else { Cplx::new(i_d, -self.current_reference.im) };
        self.inverter.drive(net, i2_ref, self.dc_link.v_v, 0.0);
    }
    fn after_step(&mut self, net: &mut Network) -> Result<(), PlantError> {
        let dt = net.dt_s();
        self.inverter.after_step(net);
        let v_dc = self.dc_link.v_v;
        let p_array = v_dc * self.diode.current_a(v_dc);
        self.dc_link.step(self.inverter.dc_power_w(net) - p_array, dt);
        if !self.dc_link.v_v.is_finite() {
            let kind = PlantErrorKind::Diverged { variable: "pv dc link voltage".into(), value: self.dc_link.v_v };
            return Err(PlantError::new(kind).at(net.time_s()));
        }
        Ok(())
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &INPUTS
    }
    fn set_input(&mut self, name: &str, value: f64) {
        match name {
            "irradiance_w_m2" => {
                self.irradiance_w_m2 = value;
                self.update_array();
            }
            "temperature_c" => {
                self.temperature_c = value;
                self.update_array();
            }
            "p_set_pu" => self.p.p_set_pu = value,
            "q_ref_pu" => self.p.q_ref_pu = value,
            "in_service" => self.tripped = value < 0.5,
            _ => {}
        }
    }
    fn trace_columns(&self) -> &'static [(&'static str, bool)] {
        &TRACE_COLUMNS
    }
    fn push_trace(&self, net: &Network, out: &mut Vec<f64>) {
        let m = self.measurements(net);
        out.extend([
            m.p_pu,
            m.q_pu,
            m.terminal_voltage_pu,
            m.dc_link_v,
            m.array_p_pu,
            m.p_ref_pu,
            m.current.d,
            m.current.q,
            m.error.d,
            m.error.q,
            m.irradiance_w_m2,
            m.temperature_c,
        ]);
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
