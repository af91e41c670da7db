//! The DFIG on the IEEE 34-bus feeder (system `ieee34_dfig`, THESIS.md chapter 4): it starts in
//! the joint steady state of the machine and the feeder's power flow, and rides through the
//! chapter's fault at bus 890 with each controller.

use std::path::Path;
use t2grid::control::DqController;
use t2grid::params::ParamFile;
use t2grid::scenario::Scenario;
use t2grid::sim::{InProcess, Simulation, System};

fn controller(file: &str) -> DqController {
    let (_, map) = ParamFile::load(format!("params/controllers/{file}").as_ref()).unwrap().only_node().unwrap();
    DqController::from_params(map).unwrap()
}

fn scenario(text: &str) -> Scenario {
    Scenario::from_yaml_str(text, Path::new("test")).unwrap()
}

#[test]
fn starts_in_the_joint_steady_state_at_its_references() {
    let system = System::load_named("ieee34_dfig", Path::new(".")).unwrap();
    let s = scenario("name: s\nsystem: ieee34_dfig\nduration_s: 0.5\n");
    let mut c = controller("ch4_it2flc.yaml");
    let mut link = InProcess(&mut c);
    let mut sim = Simulation::new(&system, &s, &mut [&mut link]).unwrap();
    while !sim.done() {
        sim.step(&mut [&mut link]).unwrap();
    }
    let trace = sim.trace().clone();
    // P 1.5 MW (0.9 pu of 1.667 MVA, less the machine's losses), Q 0.3 Mvar = 0.18 pu, the
    // DC link at 1.5 kV: every row within 3 % of the start (the unbalanced feeder leaves a
    // 120 Hz ripple in the dq quantities).
    let rows = trace.dfig_rows().unwrap();
    let first = rows[0];
    for r in &rows {
        assert!((r.total_p_pu - first.total_p_pu).abs() < 0.03, "{r:?}");
        assert!((r.dc_link_pu - 1.0).abs() < 0.01, "{r:?}");
        assert!((r.stator_q_pu - 0.18).abs() < 0.03, "{r:?}");
    }
    assert!((first.total_p_pu - 0.88).abs() < 0.02, "{first:?}");
    // The feeder around it: bus 800 at the source's 1.05 pu.
    let v800 = sim.plant_mut().feeder_mut().unwrap().bus_voltage_pu("800").unwrap();
    assert!(v800.iter().all(|v| (v - 1.05).abs() < 2e-3), "{v800:?}");
}

#[test]
fn rides_through_the_fault_at_890_with_every_controller() {
    let system = System::load_named("ieee34_dfig", Path::new(".")).unwrap();
    let s = scenario(
        "name: f\nsystem: ieee34_dfig\nduration_s: 2.0\nevents:\n  - {at_s: 0.5, fault: fault_3ph, on: true}\n  - {at_s: 0.58, fault: fault_3ph, on: false}\n",
    );
    for file in ["ch4_pi.yaml", "ch4_t1flc.yaml", "ch4_it2flc.yaml"] {
        let mut c = controller(file);
        let mut link = InProcess(&mut c);
        let mut sim = Simulation::new(&system, &s, &mut [&mut link]).unwrap();
        let (mut v890_fault, mut v800_fault) = (f64::NAN, f64::NAN);
        while !sim.done() {
            sim.step(&mut [&mut link]).unwrap();
            if (sim.time_s() - 0.57).abs() < 1e-9 {
                let f = sim.plant_mut().feeder_mut().unwrap();
                v890_fault = f.bus_voltage_pu("890").unwrap()[0];
                v800_fault = f.bus_voltage_pu("800").unwrap()[0];
            }
        }
        let trace = sim.trace();
        let rows = trace.dfig_rows().unwrap();
        let peak = rows.iter().map(|r| r.dc_link_pu).fold(0.0, f64::max);
        let end = rows.last().unwrap();
        eprintln!("{file}: 890 {v890_fault:.3} pu and 800 {v800_fault:.4} pu in the fault; DC link peak {peak:.3} pu; P at the end {:.3} pu", end.total_p_pu);
        // A bolted fault: 890 collapses, the stiff substation bus holds (THESIS.md: 800 stays at 1.05 pu).
        assert!(v890_fault < 0.05, "{v890_fault}");
        assert!((v800_fault - 1.05).abs() < 0.01, "{v800_fault}");
        assert!(peak > 1.005 && peak < 1.3, "{peak}");
        assert!((end.total_p_pu - rows[0].total_p_pu).abs() < 0.03, "{end:?}");
    }
}
