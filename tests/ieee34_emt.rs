//! The EMT network of the IEEE 34-bus feeder (Mod2, published taps held) in its steady state
//! against the OpenDSS power flow in data/ieee34/golden, and its regulators and loads in
//! motion.

use std::collections::HashMap;
use std::path::PathBuf;
use t2grid::plant::feeder::emt::TapSettings;
use t2grid::plant::feeder_plant::{FeederPlant, FeederPlantParams};

fn params(hold: bool) -> FeederPlantParams {
    FeederPlantParams {
        script: PathBuf::from("data/ieee34/opendss_34bus/Run_IEEE34Mod2.dss"),
        frequency_hz: 60.0,
        taps: TapSettings { hold, ..TapSettings::default() },
        fault_bus: "890".into(),
        fault_r_ohm: 0.01,
    }
}

fn golden() -> HashMap<(String, u8), (f64, f64)> {
    let text = std::fs::read_to_string("data/ieee34/golden/opendss_ieee34Mod2_forced_taps_voltages.csv").unwrap();
    let rows: Vec<Vec<String>> = text.lines().skip(1).map(|l| l.split(',').map(String::from).collect()).collect();
    let a800: f64 = rows.iter().find(|r| r[0] == "800" && r[1] == "1").unwrap()[3].parse().unwrap();
    rows.iter()
        .map(|r| ((r[0].clone(), r[1].parse().unwrap()), (r[2].parse().unwrap(), r[3].parse::<f64>().unwrap() - a800)))
        .collect()
}

#[test]
fn emt_steady_state_matches_opendss() {
    let mut plant = FeederPlant::new(&params(true), 50e-6).unwrap();
    for _ in 0..(0.25 / 50e-6) as usize {
        plant.step().unwrap();
    }
    let golden = golden();
    let (mut dv, mut da) = ((0.0f64, String::new()), 0.0f64);
    for r in plant.bus_phasors() {
        let (v, a) = golden[&(r.bus.clone(), r.node)];
        if (r.v_pu - v).abs() > dv.0 {
            dv = ((r.v_pu - v).abs(), format!("{}.{} {:.5} vs {v:.5}", r.bus, r.node, r.v_pu));
        }
        da = da.max(((r.angle_deg - a + 540.0) % 360.0 - 180.0).abs());
    }
    let s = plant.source_power_va() / 1e3;
    eprintln!("EMT vs OpenDSS: worst |dv| {:.2e} pu ({}), worst |da| {da:.4} deg, source {s:.2} kVA", dv.0, dv.1);
    assert!(dv.0 < 2e-3, "{dv:?}");
    assert!(da < 0.2, "{da}");
    assert!((s.re - 2042.74).abs() < 0.01 * 2042.74, "P {s}");
    assert!((s.im - 290.71).abs() < 0.01 * 290.71, "Q {s}");
}
