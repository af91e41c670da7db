//! Metrics of a run (DESIGN.md §9) and the comparison table of THESIS.md Table 3.4.
//!
//! Definitions (also in docs/cli.md, "Metrics"):
//! - *voltage during the fault*: mean stator voltage magnitude from 10 ms after the fault to its
//!   clearing;
//! - *DC link peak*: largest DC voltage from the disturbance to the end [pu];
//! - *settling time* of a quantity after clearing: the last time it is outside a band of
//!   +-5 % of its final value (at least +-0.02 pu) around the final value (the mean over the
//!   last 10 % of the run), measured from clearing; `None` when it never settles;
//! - *rotor current peak*: largest rotor current magnitude after the disturbance [pu];
//! - *ISE*: integral of `e_d^2 + e_q^2` of the rotor-current errors from the disturbance on [pu^2 s].

pub mod health;
pub mod microgrid;

use crate::sim::{Trace, TraceRow};
use serde::Serialize;

/// The metrics of one run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunMetrics {
    /// Mean stator voltage during the fault (a PV's or battery's terminal voltage) [pu] (`None`
    /// without a fault window).
    pub voltage_during_fault_pu: Option<f64>,
    /// DC link peak [pu of its rated voltage; a PV's or battery's: of its starting voltage].
    pub dc_link_peak_pu: f64,
    /// Stator current settling time after clearing [s].
    pub stator_current_settling_s: Option<f64>,
    /// Rotor current settling time after clearing [s].
    pub rotor_current_settling_s: Option<f64>,
    /// Rotor current peak [pu].
    pub rotor_current_peak_pu: f64,
    /// Active power settling time after clearing [s].
    pub power_settling_s: Option<f64>,
    /// Integral square error of the loop's errors (the DFIG's rotor currents) [pu^2 s].
    pub ise: f64,
    /// The feeder around the DFIG, when there is one.
    pub feeder: Option<FeederMetrics>,
}

/// Metrics of the feeder around the DFIG (chapter 4): voltages at the substation bus (800) and
/// the fault bus (890) during the fault (mean, as the stator's) and at the end (mean over the
/// last 10 % of the run), and the power the grid delivers into the feeder at the end.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FeederMetrics {
    /// Substation bus voltage during the fault [pu].
    pub substation_v_during_pu: Option<f64>,
    /// Substation bus voltage at the end [pu].
    pub substation_v_end_pu: f64,
    /// Fault bus voltage during the fault [pu].
    pub fault_bus_v_during_pu: Option<f64>,
    /// Fault bus voltage at the end [pu].
    pub fault_bus_v_end_pu: f64,
    /// Active power from the grid into the feeder at the end [MW].
    pub substation_p_end_mw: f64,
    /// Reactive power from the grid at the end [Mvar].
    pub substation_q_end_mvar: f64,
}

/// Settling time of `value(row)` after `t_clear_s` (see the module docs).
pub fn settling_time(rows: &[TraceRow], t_clear_s: f64, value: impl Fn(&TraceRow) -> f64) -> Option<f64> {
    let t: Vec<f64> = rows.iter().map(|r| r.t_s).collect();
    let v: Vec<f64> = rows.iter().map(value).collect();
    settling_time_of(&t, &v, t_clear_s)
}

/// Settling time of the series `v` at times `t` after `t_clear_s`: the last time it is outside
/// +-5 % (at least +-0.02) of its mean over the last 10 % of the run; `None` when that is in
/// the last 10 % (it has not settled).
pub fn settling_time_of(t: &[f64], v: &[f64], t_clear_s: f64) -> Option<f64> {
    settling_time_within(t, v, t_clear_s, |final_value| (0.05 * final_value.abs()).max(0.02))
}

/// [`settling_time_of`] with a band of `band(final_value)` either side of the final value.
pub fn settling_time_within(t: &[f64], v: &[f64], t_clear_s: f64, band: impl Fn(f64) -> f64) -> Option<f64> {
    let n = t.len().min(v.len());
    if n < 10 {
        return None;
    }
    let tail = &v[n - n / 10..n];
    let final_value = tail.iter().sum::<f64>() / tail.len() as f64;
    let band = band(final_value);
    let outside = (0..n).rev().take_while(|&k| t[k] >= t_clear_s).find(|&k| (v[k] - final_value).abs() > band);
    match outside {
        None => Some(0.0),
        Some(k) if t[k] >= t[n - n / 10] => None,
        Some(k) => Some(t[k] - t_clear_s),
    }
}

impl RunMetrics {
    /// Metrics of a run's `trace` for a disturbance from `on_s` to `off_s` (equal for a step):
    /// a DFIG run's from its rows; another unit's (PV, battery) from its terminal voltage, its
    /// power, its DC side and its loop's errors, the rotor's fields empty.
    pub fn of(trace: &Trace, on_s: f64, off_s: f64) -> Self {
        match trace.dfig_rows() {
            Some(rows) => Self::of_rows(&rows, on_s, off_s),
            None => Self::of_unit(trace, on_s, off_s),
        }
    }

    /// Metrics of a PV or battery run: the voltage during the fault and the power's settling at
    /// its terminals, the DC link's peak over its starting value, the ISE of its loop's errors.
    fn of_unit(trace: &Trace, on_s: f64, off_s: f64) -> Self {
        let col = |name: &str| trace.column(name).map(|c| c.collect::<Vec<f64>>()).unwrap_or_default();
        let t = col("t_s");
        let (v, p, e_d, e_q) = (col("terminal_voltage_pu"), col("p_pu"), col("error_d_pu"), col("error_q_pu"));
        let dc = [col("dc_link_v"), col("dc_v")].into_iter().find(|c| !c.is_empty()).unwrap_or_default();
        let dt = if t.len() > 1 { t[1] - t[0] } else { 0.0 };
        let during: Vec<f64> =
            t.iter().zip(&v).filter(|(t, _)| **t >= on_s + 0.01 && **t <= off_s).map(|(_, v)| *v).collect();
        let after = |series: &[f64]| -> Vec<f64> {
            t.iter().zip(series).filter(|(t, _)| **t >= on_s).map(|(_, x)| *x).collect()
        };
        let dc_start = dc.first().copied().unwrap_or(f64::NAN);
        let ise = after(&e_d).iter().zip(after(&e_q)).map(|(d, q)| (d * d + q * q) * dt).sum();
        Self {
            voltage_during_fault_pu: (!during.is_empty()).then(|| during.iter().sum::<f64>() / during.len() as f64),
            dc_link_peak_pu: after(&dc).iter().fold(f64::NAN, |m, x| m.max(*x)) / dc_start,
            stator_current_settling_s: None,
            rotor_current_settling_s: None,
            rotor_current_peak_pu: f64::NAN,
            power_settling_s: settling_time_of(&t, &p, off_s),
            ise,
            feeder: None,
        }
    }

    /// Metrics of a DFIG run's rows.
    pub fn of_rows(rows: &[TraceRow], on_s: f64, off_s: f64) -> Self {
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
            feeder: FeederMetrics::of(rows, on_s, off_s),
        }
    }
}

impl FeederMetrics {
    fn of(rows: &[TraceRow], on_s: f64, off_s: f64) -> Option<Self> {
        if rows.is_empty() || rows.iter().any(|r| r.feeder.is_none()) {
            return None;
        }
        type Field = fn(&crate::plant::grid::FeederMeasurements) -> f64;
        let mean = |sel: &dyn Fn(&TraceRow) -> bool, value: Field| -> Option<f64> {
            let v: Vec<f64> = rows.iter().filter(|r| sel(r)).filter_map(|r| r.feeder.as_ref().map(value)).collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        };
        let during = |r: &TraceRow| r.t_s >= on_s + 0.01 && r.t_s <= off_s;
        let t_end = rows[rows.len() - rows.len() / 10 - 1].t_s;
        let end = |r: &TraceRow| r.t_s >= t_end;
        Some(Self {
            substation_v_during_pu: mean(&during, |r| r.substation_v_pu),
            substation_v_end_pu: mean(&end, |r| r.substation_v_pu)?,
            fault_bus_v_during_pu: mean(&during, |r| r.fault_bus_v_pu),
            fault_bus_v_end_pu: mean(&end, |r| r.fault_bus_v_pu)?,
            substation_p_end_mw: mean(&end, |r| r.substation_p_mw)?,
            substation_q_end_mvar: mean(&end, |r| r.substation_q_mvar)?,
        })
    }
}

/// The thesis's chapter-4 feeder values where it gives them: substation (800) voltage during
/// the fault, fault bus (890) voltage at the end, grid P [MW] and Q [Mvar] at the end.
pub fn thesis_feeder_values(scenario: &str) -> [Option<f64>; 4] {
    match scenario {
        "ch4_three_phase_fault" => [Some(1.05), Some(0.91), None, None],
        "ch4_load_loss" => [None, Some(0.9), Some(0.63), Some(0.1)],
        _ => [None; 4],
    }
}

/// A ride-through curve: the lowest voltage [pu] a unit must ride through against the time since
/// the disturbance began, piecewise linear (a repeated time is a step), the last value holding
/// (`params/grid_codes/*.csv`: a `t_s,v_min_pu` header, `#` comment lines).
#[derive(Debug, Clone, PartialEq)]
pub struct RideThroughCurve {
    /// Curve name (the file stem).
    pub name: String,
    points: Vec<(f64, f64)>,
}

/// The verdict of a ride-through check.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RideThrough {
    /// True when the voltage stayed at or above the curve.
    pub pass: bool,
    /// Smallest margin voltage - curve [pu] (negative when it fails).
    pub worst_margin_pu: f64,
    /// Time of the smallest margin [s].
    pub worst_at_s: f64,
}

impl RideThroughCurve {
    /// Parse a curve file's text; `name` names it in errors.
    pub fn parse(name: &str, text: &str) -> Result<Self, String> {
        let mut points = Vec::new();
        let mut header = false;
        for (n, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            if !header {
                if line != "t_s,v_min_pu" {
                    return Err(format!("{name}: line {}: expected the header `t_s,v_min_pu`, found `{line}`", n + 1));
                }
                header = true;
                continue;
            }
            let parsed: Vec<f64> = line
                .split(',')
                .map(|v| v.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|e| format!("{name}: line {}: {e} in `{line}`", n + 1))?;
            let [t, v] = parsed[..] else {
                return Err(format!("{name}: line {}: expected two numbers `t_s,v_min_pu`, found `{line}`", n + 1));
            };
            if points.last().is_some_and(|&(t0, _)| t < t0) || !(0.0..=2.0).contains(&v) || t < 0.0 {
                return Err(format!(
                    "{name}: line {}: times must not decrease and voltages must lie in [0, 2] pu (`{line}`)",
                    n + 1
                ));
            }
            points.push((t, v));
        }
        if points.is_empty() {
            return Err(format!("{name}: no curve points"));
        }
        Ok(Self { name: name.to_string(), points })
    }

    /// Load a curve file.
    pub fn load(path: &std::path::Path) -> Result<Self, String> {
        let name = path.file_stem().map_or("curve".into(), |s| s.to_string_lossy().into_owned());
        let text = crate::input::read_text(path).map_err(|e| format!("{}: {e}", path.display()))?;
        Self::parse(&name, &text)
    }

    /// The required minimum voltage `t_s` after the disturbance began (the lower value at a step).
    pub fn v_min_pu(&self, t_s: f64) -> f64 {
        let p = &self.points;
        if t_s <= p[0].0 {
            return p[0].1;
        }
        for w in p.windows(2) {
            let ((t0, v0), (t1, v1)) = (w[0], w[1]);
            if t_s <= t1 {
                return if t1 > t0 { v0 + (v1 - v0) * (t_s - t0) / (t1 - t0) } else { v0.min(v1) };
            }
        }
        p[p.len() - 1].1
    }

    /// Check the stator voltage of a DFIG run's `rows` from the disturbance at `on_s` to the end.
    pub fn check(&self, rows: &[TraceRow], on_s: f64) -> RideThrough {
        let mut worst = RideThrough { pass: true, worst_margin_pu: f64::INFINITY, worst_at_s: on_s };
        for r in rows.iter().filter(|r| r.t_s >= on_s) {
            let margin = r.stator_voltage_pu - self.v_min_pu(r.t_s - on_s);
            if margin < worst.worst_margin_pu {
                worst = RideThrough { pass: margin >= 0.0, worst_margin_pu: margin, worst_at_s: r.t_s };
            }
        }
        worst.pass = worst.worst_margin_pu >= 0.0;
        worst
    }
}

/// What the thesis reports for a scenario and controller (`pi`, `t1`, `it2`), in the order of
/// the comparison table: voltage during the fault, DC link peak, stator and rotor current
/// settling times. Table 3.4 for the three-phase fault, §3.5.1 for the remote sag; `None` where
/// the thesis gives no number.
pub fn thesis_values(scenario: &str, controller: &str) -> [Option<f64>; 5] {
    // Chapter 4 gives the DC link in kV over a 1.5 kV steady state (1.73 kV is 15.4 % above it)
    // and the power oscillations' duration; "> 23 s" is entered as 23.
    let ch4_dc = |kv: f64| Some(kv / 1.5);
    match (scenario, controller) {
        ("ch3_three_phase_fault", "pi") => [Some(0.10), Some(1.342), Some(0.66), Some(0.76), None],
        ("ch3_three_phase_fault", "t1") => [Some(0.13), Some(1.341), Some(0.36), Some(0.46), None],
        ("ch3_three_phase_fault", "it2") => [Some(0.15), Some(1.340), Some(0.18), Some(0.26), None],
        ("ch3_remote_sag", "t1") => [Some(0.85), None, None, None, None],
        ("ch3_remote_sag", "it2") => [Some(0.86), None, None, None, None],
        ("ch3_slg_fault", "pi") => [None, Some(1.09), None, None, None],
        ("ch3_slg_fault", "it2") => [None, Some(1.035), None, None, None],
        ("ch4_three_phase_fault", "t1") => [None, ch4_dc(1.73), None, None, Some(23.0)],
        ("ch4_three_phase_fault", "it2") => [None, ch4_dc(1.65), None, None, Some(17.0)],
        ("ch4_wind_step", "t1") => [None, None, None, None, Some(20.0)],
        ("ch4_wind_step", "it2") => [None, None, None, None, Some(15.0)],
        _ => [None; 5],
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
            feeder: None,
        }
    }

    #[test]
    fn ride_through_curves_step_and_slope() {
        let c = RideThroughCurve::parse("x", "# c\nt_s,v_min_pu\n0,0\n0.15,0\n0.15,0.7\n1.5,0.9\n").unwrap();
        assert_eq!(c.v_min_pu(0.1), 0.0);
        assert_eq!(c.v_min_pu(0.15), 0.0);
        assert!((c.v_min_pu(0.825) - 0.8).abs() < 1e-12);
        assert_eq!(c.v_min_pu(9.0), 0.9);
        let rows: Vec<TraceRow> = (0..3000)
            .map(|k| row(k as f64 * 1e-3, if (1.0..1.1).contains(&(k as f64 * 1e-3)) { 0.05 } else { 1.0 }))
            .collect();
        assert!(c.check(&rows, 1.0).pass, "0.05 pu for 0.1 s is inside a 150 ms zero-voltage ride-through");
        let cat2 = RideThroughCurve::parse("cat2", "t_s,v_min_pu\n0,0.3\n").unwrap();
        let v = cat2.check(&rows, 1.0);
        assert!(!v.pass && (v.worst_margin_pu + 0.25).abs() < 1e-12);
        assert!(RideThroughCurve::parse("bad", "t,v\n0,1\n").unwrap_err().contains("header"));
        assert!(RideThroughCurve::parse("bad", "t_s,v_min_pu\n1,0.5\n0.5,0.5\n")
            .unwrap_err()
            .contains("must not decrease"));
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
        let m = RunMetrics::of_rows(&rows, 1.0, 1.0);
        assert!(m.voltage_during_fault_pu.is_none());
    }
}
