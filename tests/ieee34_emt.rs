//! The EMT network of the IEEE 34-bus feeder (Mod2, published taps held) in its steady state
//! against the OpenDSS power flow in data/ieee34/golden, and its regulators and loads in
//! motion.

use std::collections::HashMap;
use std::path::PathBuf;
use t2grid::plant::feeder::emt::TapSettings;
use t2grid::plant::feeder_plant::{FeederPlant, FeederPlantParams};

fn params(hold: bool) -> FeederPlantParams {
    FeederPlantParams {
        load_scale: 1.0,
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

/// After a 5-cycle three-phase fault at 890 the feeder returns to the same steady state (the
/// loads' voltage laws and every companion model agree with the phasor solution, not only at
/// the initial point).
#[test]
fn returns_to_the_steady_state_after_a_fault() {
    let dt = 50e-6;
    let mut plant = FeederPlant::new(&params(true), dt).unwrap();
    let before: Vec<f64> = {
        for _ in 0..(0.05 / dt) as usize {
            plant.step().unwrap();
        }
        plant.bus_phasors().iter().map(|r| r.v_pu).collect()
    };
    plant.operate("fault_3ph", true).unwrap();
    let mut min_890 = f64::INFINITY;
    for k in 0..(0.6 / dt) as usize {
        if k == (0.0833 / dt) as usize {
            plant.operate("fault_3ph", false).unwrap();
        }
        plant.step().unwrap();
        if k == (0.06 / dt) as usize {
            min_890 = plant.bus_phasors().iter().find(|r| r.bus == "890" && r.node == 1).unwrap().v_pu;
        }
    }
    let after: Vec<f64> = plant.bus_phasors().iter().map(|r| r.v_pu).collect();
    let worst = before.iter().zip(&after).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    eprintln!("890 during the fault {min_890:.4} pu; steady state after vs before: worst {worst:.2e} pu");
    assert!(min_890 < 0.05, "{min_890}");
    assert!(worst < 2e-4, "{worst}");
}

/// Losing the 890 load raises the voltages; the regulators answer after their delays
/// (reg1 15 s, reg2 30 s) by lowering taps, one step at a time 2 s apart.
#[test]
fn regulators_lower_taps_after_their_delay_when_load_is_lost() {
    let dt = 200e-6;
    let mut plant = FeederPlant::new(&params(false), dt).unwrap();
    let taps0: Vec<(String, i32)> = plant.feeder().taps().map(|(n, t)| (n.to_string(), t)).collect();
    for k in 0..(50.0 / dt) as usize {
        if k == (1.0 / dt) as usize {
            plant.operate("load.s890", false).unwrap();
        }
        plant.step().unwrap();
    }
    let changes = plant.feeder().tap_changes().to_vec();
    for c in &changes {
        eprintln!("{:7.3} s {} -> {} ({:.2} V)", c.t_s, c.regulator, c.tap, c.v_compensated_v);
    }
    // Every change lowers a tap, from the published positions.
    let mut last: HashMap<String, (i32, f64)> = taps0.iter().map(|(n, t)| (n.clone(), (*t, f64::NAN))).collect();
    for c in &changes {
        let (tap, t_prev) = last[&c.regulator];
        assert_eq!(c.tap, tap - 1, "{c:?}");
        // Successive taps of one excursion are at least the 2 s tap delay apart.
        assert!(t_prev.is_nan() || c.t_s - t_prev >= 2.0 - 1e-3, "{c:?} after {t_prev}");
        last.insert(c.regulator.clone(), (c.tap, c.t_s));
    }
    let first = |name: &str| changes.iter().find(|c| c.regulator == name).map(|c| c.t_s).unwrap();
    // reg1b and every phase of reg2 were in band before the load went at 1 s: their first tap
    // comes one delay (15 s, 30 s) after it, within the cycle the control runs on.
    assert!((first("creg1b") - 16.0).abs() < 0.05, "{}", first("creg1b"));
    assert!((first("creg2b") - 31.0).abs() < 0.05, "{}", first("creg2b"));
    assert!(changes.len() >= 6);
}
