//! The DFIG plant closed by the thesis's controllers: steady state on the MPPT curve, power
//! balance, a three-phase fault ridden through with the crowbar, determinism.

use t2grid::control::{Controller, DqController};
use t2grid::params::ParamFile;
use t2grid::plant::dfig::{DfigMeasurements, DfigParams};
use t2grid::plant::switches::SwitchKind;
use t2grid::plant::{Plant, PlantSpec};

const DT: f64 = 50e-6;

fn controller(file: &str) -> DqController {
    let (_, map) = ParamFile::load(format!("params/controllers/{file}").as_ref()).unwrap().only_node().unwrap();
    DqController::from_params(map).unwrap()
}

/// Run `seconds` with the controller sampled every 100 us; `event(t, plant)` runs before each step.
fn run(file: &str, seconds: f64, mut event: impl FnMut(f64, &mut Plant)) -> Vec<(f64, DfigMeasurements)> {
    let mut c = controller(file);
    let mut plant = Plant::new(&PlantSpec::dfig_on_stiff_grid(DfigParams::default()), DT).unwrap();
    c.initialize(plant.steady_command(0));
    let mut trace = Vec::new();
    for k in 0..(seconds / DT).round() as usize {
        let t = k as f64 * DT;
        if k % 2 == 0 {
            let e = plant.errors(0);
            let u = c.step(e, 2.0 * DT).unwrap();
            plant.set_command(0, u);
        }
        event(t, &mut plant);
        plant.step().unwrap();
        if k % 20 == 0 {
            trace.push((plant.time_s(), plant.dfig_measurements().unwrap()));
        }
    }
    trace
}

#[test]
fn every_controller_holds_the_mppt_steady_state() {
    for file in ["ch3_rt_pi.yaml", "ch3_rt_t1flc.yaml", "ch3_rt_it2flc.yaml"] {
        let trace = run(file, 1.0, |_, _| {});
        for (t, m) in trace.iter().filter(|(t, _)| *t > 0.5) {
            assert!((m.stator_voltage_pu - 1.0).abs() < 0.01, "{file} t {t}: V {}", m.stator_voltage_pu);
            assert!((m.dc_link_pu - 1.0).abs() < 0.01, "{file} t {t}: Vdc {}", m.dc_link_pu);
            assert!(m.stator_q_pu.abs() < 0.02, "{file} t {t}: Q {}", m.stator_q_pu);
            // MPPT at 12 m/s: 0.73 pu mechanical, about 0.72 pu out after the losses.
            assert!((m.total_p_pu - 0.72).abs() < 0.03, "{file} t {t}: P {}", m.total_p_pu);
            assert!((m.speed_pu - 1.2).abs() < 0.01, "{file} t {t}: speed {}", m.speed_pu);
        }
    }
}

#[test]
fn a_three_phase_fault_is_ridden_through_with_the_crowbar() {
    let trace = run("ch3_rt_it2flc.yaml", 2.5, |t, p| {
        if (t - 1.0).abs() < DT / 2.0 {
            p.operate("fault_3ph", true, Some(SwitchKind::Fault)).unwrap();
        }
        if (t - 1.08).abs() < DT / 2.0 {
            p.operate("fault_3ph", false, Some(SwitchKind::Fault)).unwrap();
        }
    });
    let during: Vec<_> = trace.iter().filter(|(t, _)| *t > 1.01 && *t < 1.075).collect();
    assert!(during.iter().all(|(_, m)| m.stator_voltage_pu < 0.2), "the stator voltage collapses in the fault");
    assert!(trace.iter().any(|(_, m)| m.crowbar_on), "the crowbar fires");
    let after: Vec<_> = trace.iter().filter(|(t, _)| *t > 2.0).collect();
    for (t, m) in after {
        assert!((m.stator_voltage_pu - 1.0).abs() < 0.01 && (m.dc_link_pu - 1.0).abs() < 0.02, "t {t}: {m:?}");
        assert!(!m.crowbar_on, "t {t}: crowbar still on");
    }
}

#[test]
fn runs_are_bit_identical() {
    let a = run("ch3_rt_it2flc.yaml", 0.3, |t, p| {
        if (t - 0.1).abs() < DT / 2.0 {
            p.set_input("grid.voltage_pu", 0.85).unwrap()
        }
    });
    let b = run("ch3_rt_it2flc.yaml", 0.3, |t, p| {
        if (t - 0.1).abs() < DT / 2.0 {
            p.set_input("grid.voltage_pu", 0.85).unwrap()
        }
    });
    assert_eq!(a, b);
}

#[test]
fn a_wind_step_from_12_to_10_m_s_settles_on_the_mppt_curve() {
    // REFERENCES.md §3: on the cubic curve 10 m/s gives 0.73 (10/12)^3 = 0.42 pu at 1.0 pu speed.
    // Near the optimum the turbine and MPPT curves are tangent, so the speed creeps in with a
    // time constant of about 2H / (3 P) = 8 s: after 17 s it is within 0.03 pu and still falling.
    let trace = run("ch3_rt_it2flc.yaml", 18.0, |t, p| {
        if (t - 1.0).abs() < DT / 2.0 {
            p.set_input("dfig.wind_m_s", 10.0).unwrap();
        }
    });
    let mppt = t2grid::plant::turbine::Mppt::default();
    let (_, last) = trace.last().unwrap();
    let (_, earlier) = trace.iter().rev().find(|(t, _)| *t < 16.0).unwrap();
    assert!((last.speed_pu - 1.0).abs() < 0.03 && last.speed_pu < earlier.speed_pu, "speed {}", last.speed_pu);
    // On the curve: the output tracks the MPPT power of the present speed (less the losses).
    let on_curve = mppt.power_pu(last.speed_pu);
    assert!((last.total_p_pu - on_curve).abs() < 0.03 * on_curve, "P {} vs MPPT {on_curve}", last.total_p_pu);
    assert!((last.mechanical_p_pu - 0.4225).abs() < 0.01, "mechanical power {}", last.mechanical_p_pu);
}
