//! The phasor power flow of the IEEE 34-bus feeder (Mod2, published taps held) against the
//! OpenDSS solution in data/ieee34/golden: every bus phase, and the substation's power.

use std::collections::HashMap;
use std::path::Path;
use t2grid::plant::feeder::{bus_phasors, powerflow, FeederCircuit, FeederData};

/// `(bus, node) -> (v_pu, angle_deg, kv_base_ln)` from a golden voltages file.
fn golden() -> HashMap<(String, u8), (f64, f64, f64)> {
    let text = std::fs::read_to_string("data/ieee34/golden/opendss_ieee34Mod2_forced_taps_voltages.csv").unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            let f = |i: usize| c[i].parse::<f64>().unwrap();
            ((c[0].to_string(), c[1].parse().unwrap()), (f(2), f(3), f(5)))
        })
        .collect()
}

#[test]
fn power_flow_matches_opendss() {
    let data = FeederData::load(Path::new("data/ieee34/opendss_34bus/Run_IEEE34Mod2.dss")).unwrap();
    let circuit = FeederCircuit::new(&data, 60.0).unwrap();
    let pf = powerflow::solve(&circuit, 1e-10, 100).unwrap();
    let golden = golden();
    let mut worst = (0.0f64, 0.0f64, String::new());
    let rows = bus_phasors(&circuit, &pf.v);
    assert_eq!(rows.len(), golden.len(), "node count");
    for r in &rows {
        let (v, a, base) = golden[&(r.bus.clone(), r.node)];
        // The golden angles are OpenDSS's (source at 30 degrees); ours are relative to 800.1.
        let a = a - golden[&("800".to_string(), 1)].1;
        let da = ((r.angle_deg - a + 540.0) % 360.0 - 180.0).abs();
        assert!((r.kv_base_ln - base).abs() < 1e-3 * base, "{}.{} base {} vs {base}", r.bus, r.node, r.kv_base_ln);
        if (r.v_pu - v).abs() > worst.0 {
            worst.0 = (r.v_pu - v).abs();
            worst.2 = format!("{}.{}: {:.5} vs {v:.5}", r.bus, r.node, r.v_pu);
        }
        worst.1 = worst.1.max(da);
    }
    eprintln!(
        "worst |dv| {:.2e} pu ({}), worst |da| {:.4} deg, {} iterations",
        worst.0, worst.2, worst.1, pf.iterations
    );
    assert!(worst.0 < 5e-5, "{worst:?}");
    assert!(worst.1 < 0.005, "{worst:?}");
    let s = pf.source_power_va / 1e3;
    assert!((s.re - 2042.74).abs() < 0.002 * 2042.74, "P {s}");
    assert!((s.im - 290.71).abs() < 0.005 * 290.71, "Q {s}");
}
