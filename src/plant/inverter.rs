//! The grid inverter the PV and battery units share (THESIS.md eqs 5.7-5.13): an averaged
//! three-phase VSC behind an LCL filter (L1, Cf with its damping resistor, L2), its PLL, and its
//! current loop on the converter's current through L1 with the capacitor's voltage and current
//! fed forward - an internal-model PI (`kp = w_c L1`, `ki = w_c R1`) whose closed loop is the
//! first-order lag `w_c / (s + w_c)`. The EMF is limited by the DC link (space-vector
//! modulation, `m_max v_dc / 2`). Per unit of the inverter's rating, in its control frame: the
//! PLL's (grid-following), or a frame of its own (grid-forming, [`LclInverter::form`]).

use super::components::{abc_of, alpha_beta, dq_to_abc, expj, AveragedConverter, Capacitor, Cplx, Resistor, SeriesRl};
use super::converter_control::limit_magnitude;
use super::error::{check, PlantError};
use super::network::{Handle, Network, NetworkBuilder, NodeId, GROUND};
use super::pll::Pll;
use super::unit::Bases;

/// An LCL filter and its current loop [pu of the inverter's rating].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LclParams {
    /// Converter-side inductor: reactance and resistance [pu] (0.10, 0.005).
    pub l1_x_pu: f64,
    /// Converter-side resistance [pu].
    pub l1_r_pu: f64,
    /// Grid-side inductor [pu] (0.04, 0.005).
    pub l2_x_pu: f64,
    /// Grid-side resistance [pu].
    pub l2_r_pu: f64,
    /// Capacitor susceptance [pu] (0.05: 5 % reactive power at rated voltage).
    pub cf_b_pu: f64,
    /// Damping resistor in series with the capacitor [pu] (0.25: a third of the capacitor's
    /// reactance at the resonance).
    pub cf_damping_r_pu: f64,
    /// Largest modulation index (1.15: space-vector modulation).
    pub max_modulation: f64,
    /// Current loop bandwidth [Hz] (200).
    pub current_loop_hz: f64,
    /// PLL bandwidth [Hz] (20; a weak grid wants less).
    pub pll_hz: f64,
}

impl Default for LclParams {
    fn default() -> Self {
        Self {
            l1_x_pu: 0.10,
            l1_r_pu: 0.005,
            l2_x_pu: 0.04,
            l2_r_pu: 0.005,
            cf_b_pu: 0.05,
            cf_damping_r_pu: 0.25,
            max_modulation: 1.15,
            current_loop_hz: 200.0,
            pll_hz: crate::plant::pll::Pll::BANDWIDTH_HZ,
        }
    }
}

impl LclParams {
    /// Check the filter's parameters (`unit` names the unit in the message).
    pub fn validate(&self, unit: &str) -> Result<(), PlantError> {
        let c = |ok, name, v, expected| check(ok, unit, name, v, expected);
        c(self.l1_x_pu > 0.0, "filter.l1_x_pu", self.l1_x_pu, "a positive reactance [pu]")?;
        c(self.l2_x_pu > 0.0, "filter.l2_x_pu", self.l2_x_pu, "a positive reactance [pu]")?;
        c(self.cf_b_pu > 0.0, "filter.cf_b_pu", self.cf_b_pu, "a positive susceptance [pu]")?;
        c(self.current_loop_hz > 0.0, "current_loop_hz", self.current_loop_hz, "a positive bandwidth [Hz]")?;
        c(self.pll_hz > 0.0, "pll_hz", self.pll_hz, "a positive bandwidth [Hz]")
    }

    /// The filter's resonance at grid frequency `f_hz` [Hz]:
    /// `f = (1 / 2 pi) sqrt((L1 + L2) / (L1 L2 Cf))` (the damping resistor aside).
    pub fn resonance_hz(&self, f_hz: f64) -> f64 {
        f_hz * ((self.l1_x_pu + self.l2_x_pu) / (self.l1_x_pu * self.l2_x_pu * self.cf_b_pu)).sqrt()
    }

    /// The capacitor branch's impedance `R_d + 1 / (j b)` [pu].
    fn z_c(&self) -> Cplx {
        Cplx::new(self.cf_damping_r_pu, -1.0 / self.cf_b_pu)
    }

    /// The filter's steady state at terminal voltage `v_t` delivering `i2` towards the grid.
    pub fn steady(&self, v_t: Cplx, i2: Cplx) -> InverterSteady {
        let v_cf = v_t + Cplx::new(self.l2_r_pu, self.l2_x_pu) * i2;
        let i_c = v_cf / self.z_c();
        let i1 = i2 + i_c;
        let e = v_cf + Cplx::new(self.l1_r_pu, self.l1_x_pu) * i1;
        InverterSteady { v_t, i2, v_cf, i_c, i1, e }
    }
}

/// An inverter's steady state in its control frame [pu].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InverterSteady {
    /// Terminal voltage.
    pub v_t: Cplx,
    /// Grid current, towards the terminals.
    pub i2: Cplx,
    /// The filter capacitor's voltage.
    pub v_cf: Cplx,
    /// The capacitor branch's current.
    pub i_c: Cplx,
    /// The converter's current through L1.
    pub i1: Cplx,
    /// The converter's EMF.
    pub e: Cplx,
}

impl InverterSteady {
    /// Power the converter takes from its DC side [pu].
    pub fn dc_power_pu(&self) -> f64 {
        (self.e * self.i1.conj()).re
    }
}

/// The frame the inverter controls in.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Frame {
    /// The PLL's, locked to the terminal voltage (grid-following).
    Pll,
    /// Its own, turning at the frequency it is given (grid-forming).
    Own { angle_rad: f64, rotation: Cplx },
}

/// Where an inverter joins the network: its name (`pv`, `battery`: its components' prefix), its
/// terminal bus, and the rotation from its frame to the network's angle.
#[derive(Debug, Clone, Copy)]
pub struct InverterSite<'a> {
    /// The name.
    pub name: &'a str,
    /// The terminal bus.
    pub terminal: [NodeId; 3],
    /// `e^{j angle}` of the network's angle at the start.
    pub rotation: Cplx,
}

/// An LCL inverter in operation.
pub struct LclInverter {
    lcl: LclParams,
    bases: Bases,
    terminal: [NodeId; 3],
    vsc: Handle<AveragedConverter>,
    l2: [Handle<SeriesRl>; 3],
    pll: Pll,
    frame: Frame,
    /// Terminal phase voltages after the last step [V] (the steady state's before the first).
    terminal_v: [f64; 3],
    kp: f64,
    ki: f64,
    current_integral: Cplx,
    z_c: Cplx,
    per_v: f64,
    per_i: f64,
}

impl LclInverter {
    /// Add the filter and the converter at `site`, in steady state `s`.
    pub fn add(
        b: &mut NetworkBuilder,
        site: InverterSite<'_>,
        lcl: LclParams,
        (bases, frequency_hz): (Bases, f64),
        s: &InverterSteady,
    ) -> Result<Self, PlantError> {
        let InverterSite { name, terminal, rotation } = site;
        let w = bases.w;
        let to_abc = |x: Cplx, base: f64| dq_to_abc(x * rotation * base, 0.0);
        let filter_bus = b.bus3(&format!("{name}_filter"));
        let damping_bus = b.bus3(&format!("{name}_filter_damping"));
        let c_f = lcl.cf_b_pu / (w * bases.z);
        let z2 = Cplx::new(lcl.l2_r_pu, lcl.l2_x_pu);
        let (i2, u2) = (to_abc(s.i2, bases.i), to_abc(z2 * s.i2, bases.v));
        let (i_c, v_x) = (to_abc(s.i_c, bases.i), to_abc(s.v_cf - s.i_c * lcl.cf_damping_r_pu, bases.v));
        let mut grid_side = [None; 3];
        for k in 0..3 {
            let (r2, l2) = (lcl.l2_r_pu * bases.z, lcl.l2_x_pu * bases.z / w);
            let l2 = SeriesRl::new(format!("{name}_l2.{k}"), filter_bus[k], terminal[k], r2, l2)?;
            grid_side[k] = Some(b.add(l2.with_initial(i2[k], u2[k])));
            let r_d = lcl.cf_damping_r_pu * bases.z;
            b.add(Resistor::new(format!("{name}_rd.{k}"), filter_bus[k], damping_bus[k], r_d)?);
            let cap = Capacitor::new(format!("{name}_cf.{k}"), damping_bus[k], GROUND, c_f)?;
            b.add(cap.with_initial(v_x[k], i_c[k]));
        }
        let (r1, l1) = (lcl.l1_r_pu * bases.z, lcl.l1_x_pu * bases.z / w);
        let mut conv = AveragedConverter::new(format!("{name}_vsc"), filter_bus, r1, l1)?;
        conv.set_initial(to_abc(s.v_cf, bases.v), to_abc(s.e, bases.v), to_abc(s.i1, bases.i));
        let vsc = b.add(conv);
        let w_c = std::f64::consts::TAU * lcl.current_loop_hz;
        Ok(Self {
            lcl,
            bases,
            terminal,
            vsc,
            l2: grid_side.map(|h| h.expect("three phases added")),
            pll: Pll::with_bandwidth(frequency_hz, rotation.arg(), lcl.pll_hz),
            frame: Frame::Pll,
            terminal_v: to_abc(s.v_t, bases.v),
            kp: w_c * lcl.l1_x_pu / w,
            ki: w_c * lcl.l1_r_pu,
            // The integrator holds what the steady state needs beyond the feed-forward terms.
            current_integral: s.e - s.v_cf - Cplx::new(0.0, lcl.l1_x_pu) * s.i1,
            z_c: lcl.z_c(),
            per_v: 1.0 / bases.v,
            per_i: 1.0 / bases.i,
        })
    }

    /// `e^{j angle}` of the control frame.
    fn rotation(&self) -> Cplx {
        match self.frame {
            Frame::Pll => self.pll.rotation,
            Frame::Own { rotation, .. } => rotation,
        }
    }

    /// The grid current (towards the terminals) and the terminal voltage in the control frame [pu].
    pub fn terminal(&self, net: &Network) -> (Cplx, Cplx) {
        let i = self.l2.map(|h| net.get(h).current());
        let rot = self.rotation().conj();
        (alpha_beta(i) * rot * self.per_i, alpha_beta(self.terminal_v) * rot * self.per_v)
    }

    /// The filter capacitor's voltage and the converter's current in the control frame [pu].
    pub fn converter(&self, net: &Network) -> (Cplx, Cplx) {
        let vsc = net.get(self.vsc);
        let rot = self.rotation().conj();
        (alpha_beta(vsc.bus_voltages()) * rot * self.per_v, alpha_beta(vsc.currents()) * rot * self.per_i)
    }

    /// The frequency of the terminal voltage the PLL measures [rad/s].
    pub fn pll_frequency_rad_s(&self) -> f64 {
        self.pll.mean_frequency_rad_s()
    }

    /// Control in a frame of its own from now on, starting where the PLL is (grid-forming);
    /// `false`: back to the PLL's.
    pub fn form(&mut self, own: bool) {
        self.frame = match own {
            true => Frame::Own { angle_rad: self.pll.angle_rad, rotation: self.pll.rotation },
            false => Frame::Pll,
        };
    }

    /// Drive the converter for the next step towards grid current `i2_ref` (control frame, its q
    /// minus the reactive current), the DC link at `dc_v` [V]; the own frame (when forming)
    /// advances at `own_rad_s`.
    pub fn drive(&mut self, net: &mut Network, i2_ref: Cplx, dc_v: f64, own_rad_s: f64) {
        let dt = net.dt_s();
        // The last step's currents and voltages in the frame of that step; the EMF for the next
        // step in the frame it advances to.
        let (v_cf, i1) = self.converter(net);
        self.pll.step(self.terminal_v, dt);
        if let Frame::Own { angle_rad, .. } = &mut self.frame {
            let angle = (*angle_rad + own_rad_s * dt).rem_euclid(std::f64::consts::TAU);
            self.frame = Frame::Own { angle_rad: angle, rotation: expj(angle) };
        }
        let i1_ref = i2_ref + v_cf / self.z_c;
        let err = i1_ref - i1;
        self.current_integral += err * (self.ki * dt);
        let e = v_cf + err * self.kp + self.current_integral + Cplx::new(0.0, self.lcl.l1_x_pu) * i1;
        let e = limit_magnitude(e, dc_v * self.lcl.max_modulation / 2.0 * self.per_v);
        net.get_mut(self.vsc).set_emf(abc_of(e * self.bases.v * self.rotation()));
    }

    /// After a network step: the terminal voltages for the next.
    pub fn after_step(&mut self, net: &Network) {
        self.terminal_v = self.terminal.map(|n| net.voltage(n));
    }

    /// Power the converter's EMF delivers to the filter, what its DC side gives [W].
    pub fn dc_power_w(&self, net: &Network) -> f64 {
        net.get(self.vsc).emf_power_w()
    }
}
