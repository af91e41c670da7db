//! A battery pack by the modified Shepherd model of Tremblay and Dessaint ("Experimental
//! validation of a battery dynamic model for EV applications", World Electric Vehicle Journal 3,
//! 2009), the model of MATLAB/Simscape's Battery block, for a lithium-ion cell:
//! - discharge (`i* > 0`): `V = E0 - K Q/(Q - it) i* - K Q/(Q - it) it + A exp(-B it) - R i`;
//! - charge (`i* < 0`): `V = E0 - K Q/(it + 0.1 Q) i* - K Q/(Q - it) it + A exp(-B it) - R i`;
//!
//! with `it` the charge drawn [Ah], `i*` the current through a first-order filter (the cell's
//! response time), `i` the current [A], discharge positive. State of charge `1 - it / Q`.
//!
//! The pack is `series` x `parallel` identical cells; it refuses current beyond its charge and
//! discharge limits and below (above) its lowest (highest) state of charge.

use crate::plant::error::{check, PlantError};

/// One cell's Shepherd parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShepherdCell {
    /// Constant voltage [V].
    pub e0_v: f64,
    /// Internal resistance [ohm].
    pub r_ohm: f64,
    /// Polarization constant [V/Ah].
    pub k_v_per_ah: f64,
    /// Exponential zone amplitude [V].
    pub a_v: f64,
    /// Exponential zone time constant inverse [1/Ah].
    pub b_per_ah: f64,
    /// Capacity [Ah].
    pub q_ah: f64,
    /// Nominal voltage [V] (what the pack's energy rating is counted at).
    pub nominal_v: f64,
    /// Response time of the filtered current `i*` [s] (30, Simscape's default).
    pub response_s: f64,
}

impl ShepherdCell {
    /// Tremblay and Dessaint's 3.3 V, 2.3 Ah lithium-ion (LiFePO4) cell, the A123 ANR26650M1
    /// (their Table 2).
    pub const LIFEPO4_2_3AH: Self = Self {
        e0_v: 3.366,
        r_ohm: 0.01,
        k_v_per_ah: 0.0076,
        a_v: 0.26422,
        b_per_ah: 26.5487,
        q_ah: 2.3,
        nominal_v: 3.3,
        response_s: 30.0,
    };

    /// The cell's voltage without its resistive drop, at charge drawn `it_ah` and filtered
    /// current `i_star_a` [V].
    fn emf_v(&self, it_ah: f64, i_star_a: f64) -> f64 {
        let Self { e0_v, k_v_per_ah: k, a_v, b_per_ah: b, q_ah: q, .. } = *self;
        let polarization = if i_star_a >= 0.0 { k * q / (q - it_ah) } else { k * q / (it_ah + 0.1 * q) };
        e0_v - polarization * i_star_a - k * q / (q - it_ah) * it_ah + a_v * (-b * it_ah).exp()
    }
}

/// A pack of identical cells and its limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatteryPack {
    /// The cell.
    pub cell: ShepherdCell,
    /// Cells in series.
    pub series: u32,
    /// Strings in parallel.
    pub parallel: u32,
    /// Lowest state of charge the pack discharges to (0.1).
    pub soc_min: f64,
    /// Highest state of charge the pack charges to (0.95).
    pub soc_max: f64,
    /// Largest discharge current, in C (multiples of the capacity per hour) (1).
    pub max_discharge_c: f64,
    /// Largest charge current, in C (1).
    pub max_charge_c: f64,
}

impl BatteryPack {
    /// The chapter-5 pack: 1 MWh of [`ShepherdCell::LIFEPO4_2_3AH`], 240 in series (792 V
    /// nominal) and 549 strings, SOC 0.1-0.95, 1 C either way.
    pub const ONE_MWH: Self = Self {
        cell: ShepherdCell::LIFEPO4_2_3AH,
        series: 240,
        parallel: 549,
        soc_min: 0.1,
        soc_max: 0.95,
        max_discharge_c: 1.0,
        max_charge_c: 1.0,
    };

    /// Check every parameter.
    pub fn validate(&self) -> Result<(), PlantError> {
        let c = |ok, name, v, expected| check(ok, "battery", name, v, expected);
        let cell = &self.cell;
        c(cell.e0_v > 0.0, "cell.e0_v", cell.e0_v, "a positive voltage [V]")?;
        c(cell.r_ohm >= 0.0, "cell.r_ohm", cell.r_ohm, "a resistance >= 0 [ohm]")?;
        c(cell.k_v_per_ah >= 0.0, "cell.k_v_per_ah", cell.k_v_per_ah, "a constant >= 0 [V/Ah]")?;
        c(cell.q_ah > 0.0, "cell.q_ah", cell.q_ah, "a positive capacity [Ah]")?;
        c(cell.nominal_v > 0.0, "cell.nominal_v", cell.nominal_v, "a positive voltage [V]")?;
        c(cell.response_s > 0.0, "cell.response_s", cell.response_s, "a positive time [s]")?;
        c(self.series > 0, "series", f64::from(self.series), "at least one cell in series")?;
        c(self.parallel > 0, "parallel", f64::from(self.parallel), "at least one string")?;
        c(self.soc_min >= 0.0 && self.soc_min < self.soc_max, "soc_min", self.soc_min, "a fraction below soc_max")?;
        c(self.soc_max <= 1.0, "soc_max", self.soc_max, "a fraction up to 1")?;
        c(self.max_discharge_c > 0.0, "max_discharge_c", self.max_discharge_c, "a positive C-rate")?;
        c(self.max_charge_c > 0.0, "max_charge_c", self.max_charge_c, "a positive C-rate")
    }

    /// Capacity [Ah].
    pub fn capacity_ah(&self) -> f64 {
        self.cell.q_ah * f64::from(self.parallel)
    }

    /// Energy rating at the nominal voltage [Wh].
    pub fn energy_wh(&self) -> f64 {
        self.capacity_ah() * self.cell.nominal_v * f64::from(self.series)
    }
}

/// A pack in operation: its charge drawn and filtered current (per cell).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Battery {
    pack: BatteryPack,
    /// Charge drawn from each cell [Ah].
    it_ah: f64,
    /// Filtered cell current [A].
    i_star_a: f64,
}

impl Battery {
    /// The pack at rest at state of charge `soc`.
    pub fn new(pack: BatteryPack, soc: f64) -> Result<Self, PlantError> {
        pack.validate()?;
        check((0.0..=1.0).contains(&soc), "battery", "soc", soc, "a state of charge in [0, 1]")?;
        Ok(Self { pack, it_ah: (1.0 - soc) * pack.cell.q_ah, i_star_a: 0.0 })
    }

    /// The pack's parameters.
    pub fn pack(&self) -> &BatteryPack {
        &self.pack
    }

    /// State of charge [0-1].
    pub fn soc(&self) -> f64 {
        1.0 - self.it_ah / self.pack.cell.q_ah
    }

    /// The current range the pack accepts now [A], discharge positive: the C-rate limits, and
    /// none in a direction that would pass a state-of-charge limit.
    pub fn current_limits_a(&self) -> (f64, f64) {
        let p = &self.pack;
        let soc = self.soc();
        let charge = if soc >= p.soc_max { 0.0 } else { p.max_charge_c * p.capacity_ah() };
        let discharge = if soc <= p.soc_min { 0.0 } else { p.max_discharge_c * p.capacity_ah() };
        (-charge, discharge)
    }

    /// The pack's voltage behind its resistance [V].
    pub fn emf_v(&self) -> f64 {
        self.pack.cell.emf_v(self.it_ah, self.i_star_a) * f64::from(self.pack.series)
    }

    /// The pack's resistance [ohm].
    pub fn resistance_ohm(&self) -> f64 {
        self.pack.cell.r_ohm * f64::from(self.pack.series) / f64::from(self.pack.parallel)
    }

    /// The terminal voltage at pack current `i_a` [V].
    pub fn voltage_v(&self, i_a: f64) -> f64 {
        self.emf_v() - self.resistance_ohm() * i_a
    }

    /// The current that delivers `p_w` at the terminals (`V i = p`, `V = E - R i`: the root of
    /// `R i^2 - E i + p = 0` nearer zero), within the current limits; the largest the pack can
    /// give where `p` is beyond what its resistance allows.
    pub fn current_for_power_a(&self, p_w: f64) -> f64 {
        let (e, r) = (self.emf_v(), self.resistance_ohm());
        let i = if r == 0.0 {
            p_w / e
        } else {
            let disc = (e * e - 4.0 * r * p_w).max(0.0);
            // The root nearer zero, without the cancellation of (e - sqrt(disc)) / 2r.
            2.0 * p_w / (e + disc.sqrt())
        };
        let (lo, hi) = self.current_limits_a();
        i.clamp(lo, hi)
    }

    /// Carry pack current `i_a` (discharge positive) for `dt_s`.
    pub fn step(&mut self, i_a: f64, dt_s: f64) {
        let cell = &self.pack.cell;
        let i_cell = i_a / f64::from(self.pack.parallel);
        self.it_ah = (self.it_ah + i_cell * dt_s / 3600.0).clamp(0.0, cell.q_ah * (1.0 - 1e-9));
        self.i_star_a += (i_cell - self.i_star_a) * (dt_s / cell.response_s).min(1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PACK: BatteryPack = BatteryPack::ONE_MWH;

    #[test]
    fn the_pack_holds_one_megawatt_hour() {
        assert!((PACK.energy_wh() - 1.0e6).abs() < 100.0, "{} Wh", PACK.energy_wh());
        let b = Battery::new(PACK, 0.5).unwrap();
        // At rest half charged: E0 less the polarization of half the capacity drawn.
        let cell_v = b.emf_v() / 240.0;
        assert!((cell_v - (3.366 - 0.0076 * 2.0 * 1.15)).abs() < 1e-6, "{cell_v} V per cell");
    }

    #[test]
    fn state_of_charge_is_the_charge_integral_over_a_full_discharge() {
        let mut b = Battery::new(PACK, PACK.soc_max).unwrap();
        let (dt, p_w) = (1.0, 0.8e6);
        let (mut charge_as, mut energy_j, mut t) = (0.0, 0.0, 0.0);
        while b.current_limits_a().1 > 0.0 {
            let i = b.current_for_power_a(p_w);
            let v = b.voltage_v(i);
            assert!((v * i - p_w).abs() < 1e-6 * p_w, "power {} at {t} s", v * i);
            b.step(i, dt);
            charge_as += p_w / v * dt;
            energy_j += p_w * dt;
            t += dt;
            assert!(t < 2.0 * 3600.0, "still discharging after {t} s");
        }
        let soc_drop = PACK.soc_max - b.soc();
        let from_power = charge_as / 3600.0 / PACK.capacity_ah();
        assert!((soc_drop - from_power).abs() < 1e-3 * soc_drop, "SOC drop {soc_drop} against {from_power}");
        // 0.85 of the capacity at 0.8 MW: about 0.85 MWh (the voltage sags below nominal late).
        let mwh = energy_j / 3.6e9;
        assert!((mwh - 0.85).abs() < 0.05 * 0.85, "{mwh} MWh");
        // The lowest state of charge holds: no discharge current, charge still accepted.
        assert!(b.soc() <= PACK.soc_min + 1e-3 && b.current_for_power_a(p_w) == 0.0);
        assert!(b.current_for_power_a(-p_w) < 0.0);
    }

    #[test]
    fn current_limits_hold() {
        let mut b = Battery::new(PACK, 0.5).unwrap();
        let one_c = PACK.capacity_ah();
        assert_eq!(b.current_for_power_a(5.0e6), one_c, "discharge clamped at 1 C");
        assert_eq!(b.current_for_power_a(-5.0e6), -one_c, "charge clamped at 1 C");
        let mut full = Battery::new(PACK, 0.95).unwrap();
        assert_eq!(full.current_for_power_a(-1.0e5), 0.0, "no charge above soc_max");
        full.step(10.0, 1.0);
        assert!(full.soc() < 0.95);
        // Charging raises the voltage above the rest voltage (the filtered current's term).
        let rest = b.emf_v();
        for _ in 0..100 {
            b.step(-one_c, 1.0);
        }
        assert!(b.voltage_v(-one_c) > rest);
        assert!(Battery::new(PACK, 1.5).is_err());
        assert!(Battery::new(BatteryPack { soc_min: 0.99, ..PACK }, 0.5).is_err());
    }
}
