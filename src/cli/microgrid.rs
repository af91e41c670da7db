//! A microgrid scenario's comparison (chapter 5): its metrics per controller beside the
//! thesis's, as a table, comparison.csv and comparison.json, and responses.png in the thesis's
//! layout (the battery's, the grid's, the PV's and the DFIG's power; the units' bus voltages;
//! the island's frequency).

use super::controllers::RunControllers;
use anyhow::Result;
use std::path::Path;
use t2grid::metrics::microgrid::{thesis_microgrid_values, MicrogridMetrics};
use t2grid::plot::{time_series, Panel};
use t2grid::scenario::Scenario;
use t2grid::sim::Trace;

/// A row of the table: its name (the thesis's key), its unit and its value in a run.
type Row = (String, &'static str, Box<dyn Fn(&MicrogridMetrics) -> Option<f64>>);

/// The table's rows for the buses and units of `m`.
fn rows(m: &MicrogridMetrics) -> Vec<Row> {
    let mut rows: Vec<Row> = Vec::new();
    for p in &m.powers {
        let name = p.name.clone();
        let (n1, n2, n3) = (name.clone(), name.clone(), name.clone());
        rows.push((
            format!("{name} P before"),
            "MW",
            Box::new(move |m: &MicrogridMetrics| finite(m.power(&n1)?.before_mw)),
        ));
        rows.push((format!("{name} P end"), "MW", Box::new(move |m: &MicrogridMetrics| finite(m.power(&n2)?.end_mw))));
        rows.push((format!("{name} P settling"), "s", Box::new(move |m| m.power(&n3)?.settling_s)));
        if name == "dfig" {
            rows.push((
                "dfig P change".into(),
                "MW",
                Box::new(|m| m.power("dfig").and_then(|p| finite(p.end_mw - p.before_mw))),
            ));
        }
    }
    for b in &m.buses {
        let bus = b.bus.clone();
        let (b1, b2, b3) = (bus.clone(), bus.clone(), bus.clone());
        rows.push((format!("bus {bus} min"), "pu", Box::new(move |m: &MicrogridMetrics| finite(m.bus(&b1)?.min_pu))));
        rows.push((format!("bus {bus} max"), "pu", Box::new(move |m: &MicrogridMetrics| finite(m.bus(&b2)?.max_pu))));
        rows.push((format!("bus {bus} settling"), "s", Box::new(move |m| m.bus(&b3)?.settling_s)));
    }
    rows.push(("island f min".into(), "Hz", Box::new(|m| m.frequency_min_hz)));
    rows.push(("island f max".into(), "Hz", Box::new(|m| m.frequency_max_hz)));
    rows.push(("island f settling".into(), "s", Box::new(|m| m.frequency_settling_s)));
    rows.push(("island f end".into(), "Hz", Box::new(|m| m.frequency_end_hz)));
    rows
}

/// `x` where it is a number.
fn finite(x: f64) -> Option<f64> {
    Some(x).filter(|x| x.is_finite())
}

fn fmt(x: Option<f64>) -> String {
    x.map_or("-".into(), |x| format!("{x:.3}"))
}

/// The comparison of `runs` (their `traces`) of `scenario` into `out`; its table, and what was
/// written. `ratings_va`: each unit's rating, by name.
pub(super) fn write(
    scenario: &Scenario,
    runs: &[&RunControllers],
    traces: &[Trace],
    ratings_va: &[(&str, f64)],
    out: &Path,
) -> Result<(String, String)> {
    let [on, off] = scenario.disturbance_s.unwrap_or([0.0, 0.0]);
    let metrics: Vec<MicrogridMetrics> = traces
        .iter()
        .map(|t| MicrogridMetrics::of(t, ratings_va, on, off))
        .collect::<Option<_>>()
        .ok_or_else(|| anyhow::anyhow!("a trace of {} lacks the microgrid's columns", scenario.name))?;
    let kinds: Vec<&str> = runs.iter().map(|r| r.kind.name()).collect();
    let mut table = format!("{} - {}\n{:<26}", scenario.name, scenario.description, "");
    for k in &kinds {
        table.push_str(&format!("{k:>12}{:10}", ""));
    }
    table.push_str(&format!("\n{:<26}", "metric [unit]"));
    for _ in &kinds {
        table.push_str(&format!("{:>12}{:<10}", "ours |", " thesis"));
    }
    table.push('\n');
    let mut csv = String::from("metric,unit,controller,ours,thesis\n");
    for (name, unit, value) in rows(&metrics[0]) {
        let values: Vec<Option<f64>> = metrics.iter().map(value).collect();
        if values.iter().all(Option::is_none) {
            continue;
        }
        table.push_str(&format!("{:<26}", format!("{name} [{unit}]")));
        for ((kind, v), _) in kinds.iter().zip(&values).zip(&metrics) {
            let thesis =
                thesis_microgrid_values(&scenario.name, kind).iter().find(|(k, _)| *k == name).map(|(_, v)| *v);
            table.push_str(&format!("{:>12}{:<10}", format!("{} |", fmt(*v)), format!(" {}", thesis.unwrap_or("-"))));
            csv.push_str(&format!("{name},{unit},{kind},{},{}\n", fmt(*v), thesis.unwrap_or("")));
        }
        table.push('\n');
    }
    super::write_bytes(&out.join("comparison.csv"), csv)?;
    let json: Vec<serde_json::Value> = kinds
        .iter()
        .zip(&metrics)
        .map(|(k, m)| {
            let thesis: serde_json::Map<String, serde_json::Value> = thesis_microgrid_values(&scenario.name, k)
                .iter()
                .map(|(name, v)| (name.to_string(), serde_json::Value::String(v.to_string())))
                .collect();
            serde_json::json!({"controller": k, "metrics": m, "thesis": thesis})
        })
        .collect();
    super::write_bytes(&out.join("comparison.json"), serde_json::to_string_pretty(&json)?)?;
    time_series(&out.join("responses.png"), &panels(&kinds, traces, ratings_va))?;
    let wrote = format!("wrote {}/comparison.csv, comparison.json, responses.png and the traces\n", out.display());
    Ok((table, wrote))
}

/// The thesis's figure layout: the battery's, the grid's, the PV's and the DFIG's power [MW],
/// each unit's bus voltage, the island's frequency.
fn panels<'a>(kinds: &[&'a str], traces: &'a [Trace], ratings_va: &[(&str, f64)]) -> Vec<Panel<'a>> {
    let series = |column: &str, scale: f64| -> Vec<(&'a str, Vec<(f64, f64)>)> {
        kinds
            .iter()
            .zip(traces)
            .map(|(k, t)| {
                let pts = match (t.column("t_s"), t.column(column)) {
                    (Some(time), Some(v)) => time.zip(v.map(|x| x * scale)).collect(),
                    _ => Vec::new(),
                };
                (*k, pts)
            })
            .collect()
    };
    let rating_mw = |unit: &str| ratings_va.iter().find(|(u, _)| *u == unit).map_or(f64::NAN, |(_, r)| r / 1e6);
    let mut panels = vec![
        Panel { title: "battery active power", y_label: "MW", series: series("battery.p_pu", rating_mw("battery")) },
        Panel { title: "power from the grid", y_label: "MW", series: series("substation_p_mw", 1.0) },
        Panel { title: "PV active power", y_label: "MW", series: series("pv.p_pu", rating_mw("pv")) },
        Panel { title: "DFIG active power", y_label: "MW", series: series("dfig.total_p_pu", rating_mw("dfig")) },
    ];
    for (title, column) in [
        ("bus 832 (PV) voltage", "bus_832_v_pu"),
        ("bus 848 (DFIG) voltage", "bus_848_v_pu"),
        ("bus 890 (battery) voltage", "bus_890_v_pu"),
    ] {
        if traces.iter().all(|t| t.column_index(column).is_some()) {
            panels.push(Panel { title, y_label: "pu", series: series(column, 1.0) });
        }
    }
    panels.push(Panel { title: "frequency (battery)", y_label: "Hz", series: series("battery.frequency_hz", 1.0) });
    panels
}
