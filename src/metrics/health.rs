//! Whether a run stayed inside its physical envelope. A run whose converter lost its DC link,
//! whose protection stayed on, or whose controller sat at its output limit still gives numbers;
//! these warnings go into its summary and metrics.json so that such numbers are never taken for
//! a controller's performance.

use crate::sim::Trace;

/// A DC link below this share of its nominal value counts as collapsed.
const DC_LINK_COLLAPSED: f64 = 0.5;
/// The share of the run a DC link may spend collapsed (a fault's dip is far shorter).
const DC_LINK_MAX_SHARE: f64 = 0.1;
/// The share of the run a crowbar may stay on (a fault's firing is far shorter).
const CROWBAR_MAX_SHARE: f64 = 0.2;
/// The share of the run a command may sit at its largest or smallest value.
const PINNED_MAX_SHARE: f64 = 0.5;

/// What went wrong physically in `trace`, one sentence each; empty when nothing did.
pub fn warnings(trace: &Trace) -> Vec<String> {
    let n = trace.len();
    if n < 10 {
        return Vec::new();
    }
    let mut out = Vec::new();
    for c in trace.columns() {
        let name = c.name.as_str();
        let Some(values) = trace.column(name) else { continue };
        let v: Vec<f64> = values.collect();
        let share = |hit: &dyn Fn(f64) -> bool| v.iter().filter(|x| hit(**x)).count() as f64 / n as f64;
        let percent = |s: f64| format!("{:.0} %", 100.0 * s);
        if name.ends_with("dc_link_pu") || name.ends_with("dc_link_v") {
            // Per unit its nominal is 1; in volts its initial value.
            let nominal = if name.ends_with("_pu") { 1.0 } else { v[0] };
            let low = share(&|x| x.is_nan() || x < DC_LINK_COLLAPSED * nominal);
            if nominal > 0.0 && low > DC_LINK_MAX_SHARE {
                out.push(format!(
                    "the DC link ({name}) was below half its nominal {nominal:.3} for {} of the run: the converter could not be controlled (check its dc_link parameters)",
                    percent(low)
                ));
            }
        } else if c.flag && name.ends_with("crowbar") {
            let on = share(&|x| x > 0.5);
            if on > CROWBAR_MAX_SHARE {
                out.push(format!(
                    "the crowbar ({name}) was on for {} of the run: the rotor-side converter was blocked, its controller's metrics do not measure it",
                    percent(on)
                ));
            }
        } else if name.ends_with("command_d_pu") || name.ends_with("command_q_pu") {
            let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| (lo.min(x), hi.max(x)));
            let at_limit = share(&|x| x == lo || x == hi);
            if hi - lo > 1e-6 && at_limit > PINNED_MAX_SHARE {
                out.push(format!(
                    "the command {name} sat at its extremes ({lo:.3} or {hi:.3}) for {} of the run: the controller saturates (its gains?)",
                    percent(at_limit)
                ));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::TraceColumn;

    fn trace(columns: &[(&str, bool)], row: impl Fn(usize) -> Vec<f64>) -> Trace {
        let mut t =
            Trace::new(columns.iter().map(|(n, flag)| TraceColumn { name: n.to_string(), flag: *flag }).collect(), 100);
        for k in 0..100 {
            t.push_with(|v| v.extend(row(k)));
        }
        t
    }

    #[test]
    fn a_collapsed_link_a_held_crowbar_and_a_saturated_command_are_named() {
        let columns = [("t_s", false), ("dc_link_pu", false), ("crowbar", true), ("command_d_pu", false)];
        let healthy = trace(&columns, |k| {
            vec![k as f64, 1.0 + 0.01 * (k as f64).sin(), (k == 50) as u8 as f64, 0.1 + 1e-3 * (k as f64).cos()]
        });
        assert!(warnings(&healthy).is_empty(), "{:?}", warnings(&healthy));
        let sick = trace(&columns, |k| {
            vec![k as f64, if k == 0 { 1.0 } else { 0.01 }, (k > 10) as u8 as f64, if k % 2 == 0 { 1.0 } else { -1.0 }]
        });
        let w = warnings(&sick);
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(w[0].contains("DC link (dc_link_pu)") && w[0].contains("99 %"), "{}", w[0]);
        assert!(w[1].contains("crowbar") && w[1].contains("89 %"), "{}", w[1]);
        assert!(w[2].contains("command_d_pu sat at its extremes"), "{}", w[2]);
    }
}
