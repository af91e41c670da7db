//! The trapezoidal companion of a series R-L branch, shared by every component that has one.

/// `L di/dt + R i = u` by the trapezoidal rule: `i_n = G u_n + h_n`, `G = 1 / (R + 2L/dt)`,
/// `h_{n+1} = G (u_n + (2L/dt - R) i_n)` (docs/models/emt_network.md eq. 3). With `L = 0` it is
/// a resistor (`h = 0`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct RlCompanion {
    r_ohm: f64,
    l_h: f64,
    /// Companion conductance [S].
    pub g_siemens: f64,
    k_ohm: f64,
    /// `2L/dt - R` [ohm], what the history update multiplies the current by.
    k_minus_r_ohm: f64,
    /// History current [A].
    pub history_a: f64,
    /// Branch current after the last step [A].
    pub current_a: f64,
    voltage_v: f64,
}

impl RlCompanion {
    /// A branch of `r_ohm` and `l_h`; call [`RlCompanion::init`] before stepping.
    pub fn new(r_ohm: f64, l_h: f64) -> Self {
        Self { r_ohm, l_h, ..Self::default() }
    }

    /// Companion conductance for step `dt_s`, starting at branch voltage `u0_v` and current
    /// `i0_a` at t = 0.
    pub fn init(&mut self, dt_s: f64, u0_v: f64, i0_a: f64) {
        self.k_ohm = 2.0 * self.l_h / dt_s;
        self.k_minus_r_ohm = self.k_ohm - self.r_ohm;
        self.g_siemens = 1.0 / (self.r_ohm + self.k_ohm);
        self.current_a = i0_a;
        self.voltage_v = u0_v;
        self.history_a = if self.l_h > 0.0 { self.g_siemens * (u0_v + self.k_minus_r_ohm * i0_a) } else { 0.0 };
    }

    /// Change the resistance between steps (a crowbar switching into a machine's rotor): the
    /// conductance and the history are recomputed from the last step's voltage and current.
    pub fn set_resistance(&mut self, r_ohm: f64) {
        self.r_ohm = r_ohm;
        self.k_minus_r_ohm = self.k_ohm - r_ohm;
        self.g_siemens = 1.0 / (r_ohm + self.k_ohm);
        if self.l_h > 0.0 {
            self.history_a = self.g_siemens * (self.voltage_v + self.k_minus_r_ohm * self.current_a);
        }
    }

    /// The conductance this branch would have with resistance `r_ohm` [S].
    pub fn conductance_with(&self, r_ohm: f64) -> f64 {
        1.0 / (r_ohm + self.k_ohm)
    }

    /// The branch current for branch voltage `u_v` of this step; updates the history.
    pub fn step(&mut self, u_v: f64) -> f64 {
        self.voltage_v = u_v;
        self.current_a = self.g_siemens * u_v + self.history_a;
        self.history_a =
            if self.l_h > 0.0 { self.g_siemens * (u_v + self.k_minus_r_ohm * self.current_a) } else { 0.0 };
        self.current_a
    }
}
