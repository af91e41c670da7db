//! Metrics of a microgrid run (chapter 5: the DFIG, the PV and the battery on the IEEE feeder),
//! from its trace's columns, and the thesis's numbers beside them.
//!
//! Definitions (also in docs/cli.md, "Metrics"), each after the disturbance `on_s` unless said:
//! - *power before* and *at the end*: the mean over the 0.5 s before `on_s` and over the last
//!   10 % of the run [MW]; the grid's is what the utility delivers into the feeder;
//! - *settling* of a power or voltage: [`super::settling_time_of`] from the clearing `off_s`
//!   (band +-5 % of the final value, at least 0.02 of the unit's rating or 0.02 pu), a power's
//!   on its 50 ms mean (as a meter shows it: without the island's 120 Hz ripple);
//! - a bus's *minimum* and *maximum*: its mean phase voltage's extremes after `on_s` [pu], from
//!   10 ms on (the first cycle's window straddles the event);
//! - the *island's frequency*: the battery's PLL frequency once it forms the grid: its nadir,
//!   peak and settling into +-0.1 Hz of its final value [Hz, s].

use super::{settling_time_of, settling_time_within};
use crate::sim::Trace;
use serde::Serialize;

/// A bus's voltage over a run [pu].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BusVoltage {
    /// Bus name (`832`).
    pub bus: String,
    /// Smallest after the disturbance.
    pub min_pu: f64,
    /// Largest after the disturbance.
    pub max_pu: f64,
    /// Settling after clearing [s].
    pub settling_s: Option<f64>,
    /// At the end.
    pub end_pu: f64,
}

/// One unit's (or the grid's) active power [MW].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UnitPower {
    /// `grid`, `dfig`, `pv`, `battery`.
    pub name: String,
    /// Before the disturbance.
    pub before_mw: f64,
    /// At the end.
    pub end_mw: f64,
    /// Settling after clearing [s].
    pub settling_s: Option<f64>,
}

/// The metrics of a microgrid run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MicrogridMetrics {
    /// The grid's and every unit's power.
    pub powers: Vec<UnitPower>,
    /// Every unit's bus.
    pub buses: Vec<BusVoltage>,
    /// The island's frequency nadir [Hz], once islanded.
    pub frequency_min_hz: Option<f64>,
    /// Its peak [Hz].
    pub frequency_max_hz: Option<f64>,
    /// Its settling into +-0.1 Hz [s].
    pub frequency_settling_s: Option<f64>,
    /// At the end [Hz].
    pub frequency_end_hz: Option<f64>,
}

/// The band of the island's frequency settling [Hz].
const FREQUENCY_BAND_HZ: f64 = 0.1;

/// The window of the powers' mean for their settling [s]: three cycles of 60 Hz, six of the 120 Hz
/// ripple an unbalanced island puts on every three-phase unit's instantaneous power, which a
/// power meter does not show and which would otherwise keep a power from ever settling.
const POWER_MEAN_WINDOW_S: f64 = 0.05;

/// The trailing mean of `v` over `window` samples (fewer at the start).
fn trailing_mean(v: &[f64], window: usize) -> Vec<f64> {
    let window = window.max(1);
    let mut sum = 0.0;
    (0..v.len())
        .map(|k| {
            sum += v[k];
            if k >= window {
                sum -= v[k - window];
            }
            sum / (k + 1).min(window) as f64
        })
        .collect()
}

impl MicrogridMetrics {
    /// The metrics of `trace` for a disturbance from `on_s` to `off_s`; `ratings_va` gives each
    /// unit's rating by name (its powers are per unit of it). `None` for a trace without the
    /// microgrid's columns (the units' bus voltages).
    pub fn of(trace: &Trace, ratings_va: &[(&str, f64)], on_s: f64, off_s: f64) -> Option<Self> {
        let col = |name: &str| trace.column(name).map(|c| c.collect::<Vec<f64>>());
        let t = col("t_s")?;
        let buses: Vec<String> = trace
            .columns()
            .iter()
            .filter_map(|c| c.name.strip_prefix("bus_").and_then(|b| b.strip_suffix("_v_pu")).map(str::to_string))
            .collect();
        if buses.is_empty() {
            return None;
        }
        let n = t.len();
        let mean = |v: &[f64], range: std::ops::Range<usize>| {
            let s = &v[range.start.min(n)..range.end.min(n)];
            if s.is_empty() {
                f64::NAN
            } else {
                s.iter().sum::<f64>() / s.len() as f64
            }
        };
        let before =
            t.iter().position(|&x| x >= on_s - 0.5).unwrap_or(0)..t.iter().position(|&x| x >= on_s).unwrap_or(n);
        let end = n - n / 10..n;
        let after: Vec<usize> = (0..n).filter(|&k| t[k] >= on_s + 0.01).collect();
        let extremes = |v: &[f64]| {
            after
                .iter()
                .map(|&k| v[k])
                .filter(|x| x.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)))
        };
        let dt_s = if n > 1 { t[1] - t[0] } else { 1.0 };
        let mean_window = (POWER_MEAN_WINDOW_S / dt_s).round() as usize;
        let mut powers = Vec::new();
        let grid = col("substation_p_mw")?;
        powers.push(("grid".to_string(), grid));
        for &(unit, rating_va) in ratings_va {
            let column = if unit == "dfig" { "dfig.total_p_pu".to_string() } else { format!("{unit}.p_pu") };
            if let Some(p) = col(&column) {
                powers.push((unit.to_string(), p.iter().map(|x| x * rating_va / 1e6).collect()));
            }
        }
        let powers = powers
            .into_iter()
            .map(|(name, p)| {
                let rating_mw = ratings_va.iter().find(|(u, _)| *u == name).map_or(1.0, |(_, r)| r / 1e6);
                let final_mw = mean(&p, end.clone());
                let band = (0.05 * final_mw.abs()).max(0.02 * rating_mw);
                UnitPower {
                    before_mw: mean(&p, before.clone()),
                    end_mw: final_mw,
                    settling_s: settling_time_within(&t, &trailing_mean(&p, mean_window), off_s, |_| band),
                    name,
                }
            })
            .collect();
        let buses = buses
            .into_iter()
            .filter_map(|bus| {
                let v = col(&format!("bus_{bus}_v_pu"))?;
                let (min_pu, max_pu) = extremes(&v);
                Some(BusVoltage {
                    min_pu,
                    max_pu,
                    settling_s: settling_time_of(&t, &v, off_s),
                    end_pu: mean(&v, end.clone()),
                    bus,
                })
            })
            .collect();
        // The island's frequency: the battery's, from the moment it forms the grid.
        let forming = col("battery.forming").unwrap_or_default();
        let f = col("battery.frequency_hz").unwrap_or_default();
        let islanded: Vec<usize> = (0..n.min(forming.len()).min(f.len())).filter(|&k| forming[k] > 0.5).collect();
        let (frequency_min_hz, frequency_max_hz, frequency_settling_s, frequency_end_hz) = match islanded.first() {
            Some(&k0) => {
                let (lo, hi) = islanded
                    .iter()
                    .map(|&k| f[k])
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)));
                let settling = settling_time_within(&t, &f, t[k0], |_| FREQUENCY_BAND_HZ);
                (Some(lo), Some(hi), settling, Some(mean(&f, end.clone())))
            }
            None => (None, None, None, None),
        };
        Some(Self { powers, buses, frequency_min_hz, frequency_max_hz, frequency_settling_s, frequency_end_hz })
    }

    /// The power of `name` (`grid`, `battery` ...).
    pub fn power(&self, name: &str) -> Option<&UnitPower> {
        self.powers.iter().find(|p| p.name == name)
    }

    /// The voltage of bus `bus`.
    pub fn bus(&self, bus: &str) -> Option<&BusVoltage> {
        self.buses.iter().find(|b| b.bus == bus)
    }
}

/// The thesis's numbers of chapter 5 (THESIS.md; section 5.4), by scenario and controller: each
/// `(metric, value)`, the metric by the name [`MicrogridMetrics`] reports it under in a
/// comparison (`battery P settling`, `bus 832 min` ...); "> 5 s" is entered as its bound.
pub fn thesis_microgrid_values(scenario: &str, controller: &str) -> &'static [(&'static str, &'static str)] {
    match (scenario, controller) {
        ("ch5_islanding", "pi") => &[("grid P before", "0.5"), ("battery P settling", "17"), ("bus 832 max", "1.5")],
        ("ch5_islanding", "it2") => &[("grid P before", "0.5"), ("battery P settling", "6"), ("bus 832 max", "1.1")],
        ("ch5_three_phase_fault_832", "pi") => {
            &[("bus 832 min", "0.43"), ("bus 832 settling", ">5"), ("bus 848 min", "0.46")]
        }
        ("ch5_three_phase_fault_832", "it2") => {
            &[("bus 832 min", "0.5"), ("bus 832 settling", "3"), ("bus 848 min", "0.57")]
        }
        ("ch5_load_loss_890", "pi") => &[
            ("grid P end", "0.2"),
            ("grid P settling", "1.5"),
            ("bus 890 max", "1.15"),
            ("bus 832 max", "1.08"),
            ("bus 848 max", "1.08"),
        ],
        ("ch5_load_loss_890", "it2") => &[("grid P end", "0.2"), ("grid P settling", "0.5"), ("bus 890 max", "1.05")],
        ("ch5_pv_outage", _) => &[("grid P before", "0.5"), ("grid P end", "1.7"), ("dfig P change", "0")],
        _ => &[],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A power that steps at 1 s and then carries a 120 Hz ripple of twice the settling band:
    /// on its 50 ms mean it settles within the window, on its instantaneous value never.
    #[test]
    fn the_mean_of_a_power_removes_the_unbalances_ripple() {
        let dt = 0.5e-3;
        let t: Vec<f64> = (0..8000).map(|k| k as f64 * dt).collect();
        let p: Vec<f64> = t
            .iter()
            .map(|&x| if x < 1.0 { 0.0 } else { 1.0 + 0.1 * (std::f64::consts::TAU * 120.0 * x).sin() })
            .collect();
        assert_eq!(settling_time_within(&t, &p, 1.0, |_| 0.05), None);
        let smoothed = trailing_mean(&p, (POWER_MEAN_WINDOW_S / dt).round() as usize);
        let settled = settling_time_within(&t, &smoothed, 1.0, |_| 0.05).unwrap();
        assert!(settled > 0.0 && settled <= POWER_MEAN_WINDOW_S, "{settled}");
    }
}
