//! The converter controls every converter-interfaced unit shares (DFIG grid-side converter, PV
//! and battery inverters): a DC link capacitor by its energy balance, the DC chopper, and the
//! grid-side control - a DC-voltage PI making the d-axis current reference, a dq current PI
//! with the choke's decoupling term, the output limited by the DC link (THESIS.md Fig 3.7's
//! grid-side loops; gains in REFERENCES.md §3). Per unit in the PLL frame.

use crate::plant::components::Cplx;

/// A DC link capacitor: its voltage from the energy it holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DcLink {
    /// Voltage [V].
    pub v_v: f64,
    c_f: f64,
    /// `2 / C` [1/F]: a step multiplies where the equation divides.
    two_per_c: f64,
}

impl DcLink {
    /// A link of capacitance `c_f` charged to `v_v`.
    pub fn new(c_f: f64, v_v: f64) -> Self {
        Self { v_v, c_f, two_per_c: 2.0 / c_f }
    }

    /// Take `p_out_w` out of the link for `dt_s`: `C v^2 / 2` falls by `p dt` (never below 0).
    pub fn step(&mut self, p_out_w: f64, dt_s: f64) {
        let energy = 0.5 * self.c_f * self.v_v * self.v_v - p_out_w * dt_s;
        self.v_v = (energy.max(0.0) * self.two_per_c).sqrt();
    }
}

/// A DC chopper: a resistor across the link, on above `on_pu` of the rated voltage, off again
/// below `off_pu`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chopper {
    /// On above this DC voltage [pu].
    pub on_pu: f64,
    /// Off below this DC voltage [pu].
    pub off_pu: f64,
    /// Resistance [ohm].
    pub r_ohm: f64,
    /// Conducting.
    pub on: bool,
}

impl Chopper {
    /// Power the chopper takes from a link at `v_v` [W].
    pub fn power_w(&self, v_v: f64) -> f64 {
        if self.on {
            v_v * v_v / self.r_ohm
        } else {
            0.0
        }
    }

    /// Switch at DC voltage `v_pu` (hysteresis between `off_pu` and `on_pu`).
    pub fn update(&mut self, v_pu: f64) {
        if v_pu > self.on_pu {
            self.on = true;
        } else if v_pu < self.off_pu {
            self.on = false;
        }
    }
}

/// The grid-side control: DC voltage PI -> d-axis current reference (q: the reactive current
/// reference, 0), current PI with the choke's decoupling `j x i` and the bus voltage fed
/// forward, limited to what the DC link allows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSideControl {
    /// Current PI gains `[kp, ki]` [pu].
    pub current_pi: [f64; 2],
    /// DC voltage PI gains `[kp, ki]` [pu].
    pub dc_pi: [f64; 2],
    /// Largest d-axis current reference [pu].
    pub current_limit_pu: f64,
    /// The choke's reactance [pu].
    pub x_choke_pu: f64,
    current_integral: Cplx,
    dc_integral: f64,
}

impl GridSideControl {
    /// The control in the steady state of converter current `i_g` with EMF `e_g` on bus voltage
    /// `v_bus` (the integrators hold what the steady state needs).
    pub fn steady(
        current_pi: [f64; 2],
        dc_pi: [f64; 2],
        current_limit_pu: f64,
        x_choke_pu: f64,
        (v_bus, e_g, i_g): (Cplx, Cplx, Cplx),
    ) -> Self {
        Self { current_pi, dc_pi, current_limit_pu, x_choke_pu, current_integral: e_g - v_bus, dc_integral: -i_g.re }
    }

    /// The converter's EMF for the DC voltage's excess `e_dc = v / v_rated - 1`, bus voltage
    /// `v_bus` and converter current `i_g`, at most `limit` in magnitude [pu].
    pub fn emf(&mut self, e_dc: f64, v_bus: Cplx, i_g: Cplx, limit: f64, dt_s: f64) -> Cplx {
        let [kp_dc, ki_dc] = self.dc_pi;
        self.dc_integral += ki_dc * e_dc * dt_s;
        let i_limit = self.current_limit_pu;
        let i_gd_ref = (kp_dc * e_dc + self.dc_integral).clamp(-i_limit, i_limit);
        let i_ref = Cplx::new(i_gd_ref, 0.0);
        let [kp_i, ki_i] = self.current_pi;
        let err = i_ref - i_g;
        self.current_integral += err * (ki_i * dt_s);
        let e_g = v_bus + err * kp_i + self.current_integral + Cplx::new(0.0, self.x_choke_pu) * i_g;
        limit_magnitude(e_g, limit)
    }
}

/// `x` scaled down to magnitude `limit` when it is larger (a converter's modulation limit).
pub fn limit_magnitude(x: Cplx, limit: f64) -> Cplx {
    let norm = x.norm_sqr().sqrt();
    if norm > limit {
        x * (limit / norm)
    } else {
        x
    }
}
