//! Several units on one feeder: the DFIG at bus 848, the PV at 832 and the battery at 890 of
//! the IEEE 34-bus feeder start in their joint steady state (each unit's terminal voltage
//! iterated against the feeder's power flow with every injection) and hold it, each loop with
//! its own controller, in process.

use std::path::Path;
use t2grid::control::{Controller, DqController};
use t2grid::params::ParamFile;
use t2grid::plant::grid::{FeederSite, GridParams};
use t2grid::plant::UnitParams;
use t2grid::scenario::Scenario;
use t2grid::sim::{self, PlantParams, System};

fn controller(file: &str) -> DqController {
    let (_, map) = ParamFile::load(Path::new(file)).unwrap().only_node().unwrap();
    DqController::from_params(map).unwrap()
}

#[test]
fn three_units_on_the_ieee_feeder_start_and_stay_in_their_joint_steady_state() {
    let mut system = System::load_named("ieee34_dfig", Path::new(".")).unwrap();
    let PlantParams::Units(spec) = &mut system.plant else { panic!("ieee34_dfig has units") };
    let GridParams::Ieee34(feeder) = &mut spec.grid else { panic!("on the IEEE feeder") };
    feeder.sites.push(FeederSite { bus: "832".into(), hv_v_rms_ll_v: 24.9e3 });
    feeder.sites.push(FeederSite { bus: "890".into(), hv_v_rms_ll_v: 4.16e3 });
    spec.units.push(UnitParams::Pv(Box::default()));
    spec.units.push(UnitParams::Battery(Box::default()));
    let loops: Vec<&str> = spec.loops().iter().map(|l| l.name).collect();
    assert_eq!(loops, ["dfig/rsc", "pv/inverter", "battery/inverter"]);

    let text = "name: t\nsystem: ieee34_dfig\nduration_s: 1.0\n";
    let scenario = Scenario::from_yaml_str(text, Path::new("t.yaml")).unwrap();
    let (mut dfig, mut pv, mut battery) = (
        controller("params/controllers/ch4_pi.yaml"),
        controller("params/controllers/ch5_pv_pi.yaml"),
        controller("params/controllers/battery_pi.yaml"),
    );
    let mut controllers: [&mut dyn Controller; 3] = [&mut dfig, &mut pv, &mut battery];
    let trace = sim::run_loops(&system, &scenario, &mut controllers, |_| {}).unwrap();
    let column =
        |name: &str| -> Vec<f64> { trace.column(name).unwrap_or_else(|| panic!("no column {name}")).collect() };
    // Each unit's power and voltage over the run. The feeder is unbalanced: the magnitudes carry
    // a 120 Hz ripple of up to 1 % (as with the DFIG alone, `ieee34_dfig`), and the battery's PLL
    // takes its first few cycles to settle on 890's, so the run is judged from 50 ms on.
    let from = column("t_s").iter().position(|t| *t >= 0.05).unwrap();
    for (name, tolerance) in [
        ("dfig.total_p_pu", 0.01),
        ("dfig.stator_voltage_pu", 0.01),
        ("pv.p_pu", 0.01),
        ("pv.terminal_voltage_pu", 0.01),
        ("battery.p_pu", 0.01),
        ("battery.terminal_voltage_pu", 0.01),
    ] {
        let v = column(name)[from..].to_vec();
        let (first, worst) = (v[0], v.iter().map(|x| (x - v[0]).abs()).fold(0.0, f64::max));
        assert!(worst < tolerance, "{name} moves {worst} from its start {first}");
    }
    let pv_p = column("pv.p_pu");
    assert!((pv_p[pv_p.len() - 1] - 1.0 / 1.2).abs() < 0.01, "the PV delivers its 1 MW: {}", pv_p[pv_p.len() - 1]);
    assert!(column("battery.p_pu")[from..].iter().all(|p| p.abs() < 0.01), "the battery floats");
    for name in ["dfig/rsc.command_d_pu", "pv/inverter.command_d_pu", "battery/inverter.command_d_pu"] {
        assert!(trace.column_index(name).is_some(), "no {name}");
    }
}
