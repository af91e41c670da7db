//! Metrics of a run (DESIGN.md §9) and the comparison table of THESIS.md Table 3.4.
//!
//! Definitions (also in the README):
//! - *voltage during the fault*: mean stator voltage magnitude from 10 ms after the fault to its
//!   clearing;
//! - *DC link peak*: largest DC voltage from the disturbance to the end [pu];
//! - *settling time* of a quantity after clearing: the last time it is outside a band of
//!   +-5 % of its final value (at least +-0.02 pu) around the final value (the mean over the
//!   last 10 % of the run), measured from clearing; `None` when it never settles;
//! - *rotor current peak*: largest rotor current magnitude after the disturbance [pu];
//! - *ISE*: integral of `e_d^2 + e_q^2` of the rotor-current errors from the disturbance on [pu^2 s].

use crate::sim::{Trace, TraceRow};
use serde::Serialize;

/// The metrics of one run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunMetrics {
    /// Mean stator voltage during the fault [pu] (`None` without a fault window).
    pub voltage_during_fault_pu: Option<f64>,
    /// DC link peak [pu].
    pub dc_link_peak_pu: f64,
    /// Stator current settling time after clearing [s].
    pub stator_current_settling_s: Option<f64>,
    /// Rotor current settling time after clearing [s].
    pub rotor_current_settling_s: Option<f64>,
    /// Rotor current peak [pu].
    pub rotor_current_peak_pu: f64,
    /// Active power settling time after clearing [s].
    pub power_settling_s: Option<f64>,
    /// Integral square error of the rotor-current errors [pu^2 s].
    pub ise: f64,
}

/// Settling time of `value(row)` after `t_clear_s` (see the module docs).
pub fn settling_time(rows: &[TraceRow], t_clear_s: f64, value: impl Fn(&TraceRow) -> f64) -> Option<f64> {
    let n = rows.len();
    if n < 10 {
        return None;
    }
    let tail = &rows[n - n / 10..];
    let final_value = tail.iter().map(&value).sum::<f64>() / tail.len() as f64;
    let band = (0.05 * final_value.abs()).max(0.02);
    let outside = rows.iter().filter(|r| r.t_s >= t_clear_s).rev().find(|r| (value(r) - final_value).abs() > band);
    match outside {
        None => Some(0.0),
        Some(r) if r.t_s >= rows[n - n / 10].t_s => None,
        Some(r) => Some(r.t_s - t_clear_s),
    }
}

impl RunMetrics {
    /// Metrics of `trace` for a disturbance from `on_s` to `off_s` (equal for a step).
    pub fn of(trace: &Trace, on_s: f64, off_s: f64) -> Self {
        let rows = &trace.rows;
        let after: Vec<&TraceRow> = rows.iter().filter(|r| r.t_s >= on_s).collect();
        let during: Vec<f64> =
            rows.iter().filter(|r| r.t_s >= on_s + 0.01 && r.t_s <= off_s).map(|r| r.stator_voltage_pu).collect();
        let dt = if rows.len() > 1 { rows[1].t_s - rows[0].t_s } else { 0.0 };
        Self {
            voltage_during_fault_pu: (!during.is_empty()).then(|| during.iter().sum::<f64>() / during.len() as f64),
            dc_link_peak_pu: after.iter().map(|r| r.dc_link_pu).fold(f64::NAN, f64::max),
            stator_current_settling_s: settling_time(rows, off_s, |r| r.stator_current_pu),
            rotor_current_settling_s: settling_time(rows, off_s, |r| r.rotor_current_pu),
            rotor_current_peak_pu: after.iter().map(|r| r.rotor_current_pu).fold(f64::NAN, f64::max),
            power_settling_s: settling_time(rows, off_s, |r| r.total_p_pu),
            ise: after.iter().map(|r| (r.error_d * r.error_d + r.error_q * r.error_q) * dt).sum(),
        }
    }
}

/// What the thesis reports for a scenario and controller (`pi`, `t1`, `it2`), in the order of
/// the comparison table: voltage during the fault, DC link peak, stator and rotor current
/// settling times. Table 3.4 for the three-phase fault, §3.5.1 for the remote sag; `None` where
/// the thesis gives no number.
pub fn thesis_values(scenario: &str, controller: &str) -> [Option<f64>; 4] {
    match (scenario, controller) {
        ("ch3_three_phase_fault", "pi") => [Some(0.10), Some(1.342), Some(0.66), Some(0.76)],
        ("ch3_three_phase_fault", "t1") => [Some(0.13), Some(1.341), Some(0.36), Some(0.46)],
        ("ch3_three_phase_fault", "it2") => [Some(0.15), Some(1.340), Some(0.18), Some(0.26)],
        ("ch3_remote_sag", "t1") => [Some(0.85), None, None, None],
        ("ch3_remote_sag", "it2") => [Some(0.86), None, None, None],
        ("ch3_slg_fault", "pi") => [None, Some(1.09), None, None],
        ("ch3_slg_fault", "it2") => [None, Some(1.035), None, None],
        _ => [None; 4],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t_s: f64, v: f64) -> TraceRow {
        TraceRow {
            t_s,
            stator_voltage_pu: v,
            stator_p_pu: 0.0,
            stator_q_pu: 0.0,
            total_p_pu: v,
            dc_link_pu: 1.0,
            rotor_current_pu: v,
            stator_current_pu: v,
            speed_pu: 1.0,
            wind_m_s: 12.0,
            error_d: 0.0,
            error_q: 0.0,
            command_d: 0.0,
            command_q: 0.0,
            crowbar: false,
        }
    }

    #[test]
    fn settling_time_of_a_decaying_oscillation() {
        // 1 + 0.5 e^(-t/0.1) cos(20 t) after t = 1: enters the +-5 % band for good when the
        // envelope 0.5 e^(-(t-1)/0.1) drops to 0.05, i.e. at most 0.23 s after clearing.
        let rows: Vec<TraceRow> = (0..4000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let v = if t < 1.0 { 1.0 } else { 1.0 + 0.5 * (-(t - 1.0) / 0.1).exp() * (20.0 * (t - 1.0)).cos() };
                row(t, v)
            })
            .collect();
        let s = settling_time(&rows, 1.0, |r| r.stator_voltage_pu).unwrap();
        assert!(s > 0.15 && s <= 0.231, "{s}");
        let m = RunMetrics::of(&Trace { rows }, 1.0, 1.0);
        assert!(m.voltage_during_fault_pu.is_none());
    }
}
