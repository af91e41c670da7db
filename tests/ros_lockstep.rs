//! A lockstep run over DDS (two ros2-client participants on loopback: the plant here, the
//! controller node on its own thread) gives the same trace, bit for bit, as the in-process run
//! of the same scenario: the DFIG's loop, the PV's and the battery's.

use ros2_client::qos::{Durability, History, QosProfile, WhenFull};
use ros2_client::{MessageTypeName, Name, NodeName, NodeOptions};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use t2grid::control::DqController;
use t2grid::params::ParamFile;
use t2grid::ros::lockstep::{serve, LockstepLink};
use t2grid::ros::msgs::{type_names, ErrorSignals, VoltageCommand};
use t2grid::scenario::Scenario;
use t2grid::sim::{self, System};

const DOMAIN: u16 = 92;
const BOARD_DOMAIN: u16 = 90;
const PV_DOMAIN: u16 = 87;
const BATTERY_DOMAIN: u16 = 86;

const DFIG_FAULT: &str = "name: t\nsystem: smib\nduration_s: 0.3\nevents:\n  - {at_s: 0.1, fault: fault_3ph, on: true}\n  - {at_s: 0.18, fault: fault_3ph, on: false}\n";

fn controller(file: &str) -> DqController {
    let (_, map) = ParamFile::load(Path::new(file)).unwrap().only_node().unwrap();
    DqController::from_params(map).unwrap()
}

fn qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

#[test]
fn lockstep_over_dds_equals_the_in_process_run() {
    let system = System::load_named("smib", Path::new(".")).unwrap();
    lockstep_equals_in_process(&system, DOMAIN, DFIG_FAULT, "params/controllers/ch3_rt_it2flc.yaml");
}

/// The PV's loop `pv/inverter` through a fault at its terminals, with its type-2 controller.
#[test]
fn the_pv_loop_over_dds_equals_the_in_process_run() {
    let system = System::load_named("pv_smib", Path::new(".")).unwrap();
    let text = "name: t\nsystem: pv_smib\nduration_s: 0.3\nevents:\n  - {at_s: 0.1, fault: fault_3ph, on: true}\n  - {at_s: 0.15, fault: fault_3ph, on: false}\n";
    lockstep_equals_in_process(&system, PV_DOMAIN, text, "params/controllers/ch5_pv_it2flc.yaml");
}

/// The battery's loop `battery/inverter` through islanding: its power loop, then its voltage loop.
#[test]
fn the_battery_loop_over_dds_equals_the_in_process_run() {
    let system = System::load_named("battery_island", Path::new(".")).unwrap();
    let text =
        "name: t\nsystem: battery_island\nduration_s: 0.3\nevents:\n  - {at_s: 0.1, breaker: utility, closed: false}\n";
    lockstep_equals_in_process(&system, BATTERY_DOMAIN, text, "params/controllers/battery_pi.yaml");
}

/// The thesis's rig in chapters 4 and 5: the plant at 55 us, the board at 50 us on its own
/// clock (src/sim/sampling.rs); in process and over DDS alike.
#[test]
fn a_board_off_the_plant_steps_gives_the_same_trace_over_dds() {
    let mut system = System::load_named("smib", Path::new(".")).unwrap();
    system.config.step_s = 55e-6;
    system.config.control_period_s = 50e-6;
    system.config.record_period_s = 550e-6;
    lockstep_equals_in_process(&system, BOARD_DOMAIN, DFIG_FAULT, "params/controllers/ch3_rt_it2flc.yaml");
}

fn lockstep_equals_in_process(system: &System, domain: u16, text: &str, controller_file: &'static str) {
    let system = system.clone();
    let scenario = Scenario::from_yaml_str(text, Path::new("t.yaml")).unwrap();
    let spec = system.single_loop().unwrap();
    let namespace = format!("/{}", spec.name);
    let error_topic = Name::new(&namespace, "error").unwrap();
    let command_topic = Name::new(&namespace, "command").unwrap();
    let (ep, et) = type_names::ERROR_SIGNALS;
    let (cp, ct) = type_names::VOLTAGE_COMMAND;

    // The controller node.
    let stop = Arc::new(AtomicBool::new(false));
    let stop_c = stop.clone();
    let dt = system.config.control_period_s;
    let (et2, ct2, error_topic2, command_topic2) = (et, ct, error_topic.clone(), command_topic.clone());
    let node_thread = std::thread::spawn(move || {
        let ctx = t2grid::ros::context(domain, true).unwrap();
        let mut node = ctx.new_node(NodeName::new("/", spec.node).unwrap(), NodeOptions::new()).unwrap();
        let t_err = node.create_topic(&error_topic2, MessageTypeName::new(ep, et2), &qos()).unwrap();
        let t_cmd = node.create_topic(&command_topic2, MessageTypeName::new(cp, ct2), &qos()).unwrap();
        let mut errors = node.create_subscription::<ErrorSignals>(&t_err, None).unwrap();
        let commands = node.create_publisher::<VoltageCommand>(&t_cmd, None).unwrap();
        let c = std::sync::Mutex::new(controller(controller_file));
        serve(&c, &mut errors, &commands, dt, &stop_c)
    });

    // The plant.
    let ctx = t2grid::ros::context(domain, true).unwrap();
    let mut node = ctx.new_node(NodeName::new("/", "plant").unwrap(), NodeOptions::new()).unwrap();
    let t_err = node.create_topic(&error_topic, MessageTypeName::new(ep, et), &qos()).unwrap();
    let t_cmd = node.create_topic(&command_topic, MessageTypeName::new(cp, ct), &qos()).unwrap();
    let errors = node.create_publisher::<ErrorSignals>(&t_err, None).unwrap();
    let commands = node.create_subscription::<VoltageCommand>(&t_cmd, None).unwrap();
    let mut link = LockstepLink::new(errors, commands);
    let started = std::time::Instant::now();
    let over_dds = sim::run_with(&system, &scenario, &mut [&mut link], |_| {}).unwrap();
    let wall = started.elapsed().as_secs_f64();
    stop.store(true, Ordering::Relaxed);
    node_thread.join().unwrap().unwrap();

    let mut c = controller(controller_file);
    let in_process = sim::run(&system, &scenario, &mut c, |_| {}).unwrap();
    assert_eq!(over_dds.len(), in_process.len());
    if over_dds != in_process {
        let bits = |r: &[f64]| r.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let first = (0..over_dds.len()).find(|&i| bits(over_dds.row(i)) != bits(in_process.row(i)));
        panic!(
            "the DDS lockstep trace differs from the in-process one: first at row {first:?}: {:?} against {:?}",
            over_dds.row(first.unwrap_or(0)),
            in_process.row(first.unwrap_or(0))
        );
    }
    let samples = (scenario.duration_s / system.config.control_period_s).round();
    eprintln!("lockstep over DDS: {samples} samples in {wall:.2} s ({:.1} us per round trip)", wall / samples * 1e6);
}
