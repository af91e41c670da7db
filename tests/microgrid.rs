//! The chapter-5 microgrid (system `ieee34_microgrid`): the DFIG at 848, the PV at 832 and the
//! battery at 890 on the IEEE 34-bus feeder start in their joint steady state; islanded, the
//! battery forms the island by its droops inside IEEE 1547's limits and its charge balances;
//! the PV's trip moves the grid's import by about the PV's power and leaves the DFIG as it was;
//! after the loss of the 890 load the feeder returns to a steady state. In process, each loop
//! with its chapter-5 controller.

use std::path::Path;
use t2grid::control::{Controller, DqController};
use t2grid::metrics::microgrid::MicrogridMetrics;
use t2grid::params::ParamFile;
use t2grid::plant::UnitParams;
use t2grid::scenario::Scenario;
use t2grid::sim::{self, InProcess, PlantParams, Simulation, System, Trace};

fn controller(file: &str) -> DqController {
    let (_, map) = ParamFile::load(Path::new(file)).unwrap().only_node().unwrap();
    DqController::from_params(map).unwrap()
}

/// The chapter-5 type-2 controllers (the battery's PI), in the plant's loop order.
fn controllers() -> [DqController; 3] {
    [
        controller("params/controllers/ch5_dfig_it2flc.yaml"),
        controller("params/controllers/ch5_pv_it2flc.yaml"),
        controller("params/controllers/battery_pi.yaml"),
    ]
}

fn system() -> System {
    System::load_named("ieee34_microgrid", Path::new(".")).unwrap()
}

/// Scenario `name` of params/scenarios, ending at `duration_s`.
fn scenario(name: &str, duration_s: f64) -> Scenario {
    let (mut s, _) = Scenario::load(name, Path::new(".")).unwrap();
    s.duration_s = duration_s;
    s
}

fn run(system: &System, scenario: &Scenario) -> Trace {
    let mut c = controllers();
    let mut each: Vec<&mut dyn Controller> = c.iter_mut().map(|c| c as &mut dyn Controller).collect();
    sim::run_loops(system, scenario, &mut each, |_| {}).unwrap()
}

fn column(trace: &Trace, name: &str) -> Vec<f64> {
    trace.column(name).unwrap_or_else(|| panic!("no column {name}")).collect()
}

fn metrics(system: &System, trace: &Trace, on_s: f64) -> MicrogridMetrics {
    let ratings = system.units().unwrap().ratings_va();
    MicrogridMetrics::of(trace, &ratings, on_s, on_s).expect("the microgrid's columns")
}

#[test]
fn starts_in_the_joint_steady_state_of_the_power_flow() {
    let system = system();
    let s = Scenario::from_yaml_str("name: s\nsystem: ieee34_microgrid\nduration_s: 0.5\n", Path::new("s")).unwrap();
    let mut c = controllers();
    let mut links: Vec<InProcess<'_>> = c.iter_mut().map(|c| InProcess(c as &mut dyn Controller)).collect();
    let mut links: Vec<&mut dyn sim::ControlLink> = links.iter_mut().map(|l| l as &mut dyn sim::ControlLink).collect();
    let mut sim = Simulation::new(&system, &s, &mut links).unwrap();
    let pf = sim.plant().power_flow_source_va().expect("a feeder's power flow");
    while !sim.done() {
        sim.step(&mut links).unwrap();
    }
    let trace = sim.into_trace();
    // The point of common coupling over the last 0.1 s against the power flow the run started from.
    let tail = |name: &str| {
        let v = column(&trace, name);
        let n = v.len() / 5;
        v[v.len() - n..].iter().sum::<f64>() / n as f64
    };
    let (p, q) = (tail("substation_p_mw"), tail("substation_q_mvar"));
    let (p_pf, q_pf) = (pf.re / 1e6, pf.im / 1e6);
    let s_pf = pf.norm() / 1e6;
    assert!((p - p_pf).abs() < 0.005 * s_pf, "P at the PCC {p} MW, the power flow's {p_pf} MW");
    assert!((q - q_pf).abs() < 0.005 * s_pf, "Q at the PCC {q} Mvar, the power flow's {q_pf} Mvar");
    // The thesis's operating point: PV and DFIG about 1 MW each, the grid about 0.5 MW, the
    // battery floating.
    let m = metrics(&system, &trace, 0.4);
    let before = |name: &str| m.power(name).unwrap().before_mw;
    assert!((before("grid") - 0.5).abs() < 0.1, "grid {} MW", before("grid"));
    assert!((before("pv") - 1.0).abs() < 0.02, "PV {} MW", before("pv"));
    assert!((before("dfig") - 1.0).abs() < 0.05, "DFIG {} MW", before("dfig"));
    assert!(before("battery").abs() < 0.01, "battery {} MW", before("battery"));
}

#[test]
fn islanded_the_battery_forms_the_island_inside_ieee_1547_limits() {
    let system = system();
    let trace = run(&system, &scenario("ch5_islanding", 16.0));
    let m = metrics(&system, &trace, 6.0);
    let grid = m.power("grid").unwrap();
    assert!(grid.end_mw.abs() < 0.01, "the utility delivers nothing once its breaker is open: {} MW", grid.end_mw);
    let battery = m.power("battery").unwrap();
    assert!(battery.end_mw > 0.2, "the battery takes the grid's share: {} MW", battery.end_mw);
    // IEEE 1547-2018: frequency within 58.8-61.2 Hz (continuous operation), the buses within
    // 0.88-1.10 pu (range B) once settled.
    let (f_min, f_max) = (m.frequency_min_hz.unwrap(), m.frequency_max_hz.unwrap());
    assert!(f_min > 58.8 && f_max < 61.2, "island frequency {f_min}..{f_max} Hz");
    for b in &m.buses {
        assert!((0.88..=1.10).contains(&b.end_pu), "bus {} ends at {} pu", b.bus, b.end_pu);
    }
    // The droop's steady frequency: f0 (1 - m_f P / S) at the battery's final power.
    let PlantParams::Units(spec) = &system.plant else { unreachable!() };
    let battery_params = spec
        .units
        .iter()
        .find_map(|u| match u {
            UnitParams::Battery(b) => Some(b.clone()),
            _ => None,
        })
        .unwrap();
    let p_pu = battery.end_mw * 1e6 / battery_params.rating_va;
    let f_droop = 60.0 * (1.0 - battery_params.droop_f_pu * p_pu);
    let f_end = m.frequency_end_hz.unwrap();
    assert!((f_end - f_droop).abs() < 0.01, "island frequency {f_end} Hz, the droop's {f_droop} Hz");
    // The pack's charge balance: what its state of charge lost is the integral of its current.
    let (t, soc, dc_a) = (column(&trace, "t_s"), column(&trace, "battery.soc"), column(&trace, "battery.dc_a"));
    let dt = t[1] - t[0];
    let charge_ah = dc_a.iter().sum::<f64>() * dt / 3600.0;
    let capacity_ah = battery_params.pack.capacity_ah();
    let soc_drop = soc[0] - soc[soc.len() - 1];
    assert!(
        (soc_drop * capacity_ah - charge_ah).abs() < 0.01 * charge_ah.abs(),
        "state of charge fell {soc_drop} ({} Ah), the current's integral {charge_ah} Ah",
        soc_drop * capacity_ah
    );
}

#[test]
fn the_pv_trip_moves_the_grid_import_by_its_power_and_leaves_the_dfig_alone() {
    let system = system();
    let trace = run(&system, &scenario("ch5_pv_outage", 9.0));
    let m = metrics(&system, &trace, 6.0);
    let (grid, pv, dfig) = (m.power("grid").unwrap(), m.power("pv").unwrap(), m.power("dfig").unwrap());
    assert!(pv.end_mw.abs() < 0.01, "the PV gives nothing once tripped: {} MW", pv.end_mw);
    // The loads are partly constant-impedance and the feeder's voltages fall without the PV,
    // so the grid takes a little less than the PV gave.
    let rise = grid.end_mw - grid.before_mw;
    assert!(
        rise > 0.85 * pv.before_mw && rise < 1.02 * pv.before_mw,
        "grid import +{rise} MW, PV gave {} MW",
        pv.before_mw
    );
    assert!((dfig.end_mw - dfig.before_mw).abs() < 0.02, "DFIG {} -> {} MW", dfig.before_mw, dfig.end_mw);
}

#[test]
fn after_the_loss_of_the_890_load_the_feeder_settles() {
    let system = system();
    let trace = run(&system, &scenario("ch5_load_loss_890", 10.0));
    let m = metrics(&system, &trace, 6.0);
    let grid = m.power("grid").unwrap();
    // The 890 load at 1.35 times its 450 kW goes: the grid's import falls by about 0.6 MW.
    assert!(grid.before_mw - grid.end_mw > 0.4, "grid {} -> {} MW", grid.before_mw, grid.end_mw);
    assert!(grid.settling_s.is_some_and(|s| s < 3.0), "grid power settling {:?}", grid.settling_s);
    for b in &m.buses {
        assert!(b.settling_s.is_some_and(|s| s < 3.0), "bus {} settling {:?}", b.bus, b.settling_s);
    }
    assert!(m.power("battery").unwrap().end_mw.abs() < 0.01, "the battery still floats");
}
