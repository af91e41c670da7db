//! The in-process simulator: the HIL analog-link emulation, the command delay, the controller
//! on its own thread.

use std::path::Path;
use t2grid::control::{ControlError, Controller, ControllerKind, Dq, DqController};
use t2grid::params::{ParamError, ParamFile, ParamMap, ParamValue};
use t2grid::scenario::Scenario;
use t2grid::sim::{self, AnalogChannel, System};

/// A PI controller that also records every error it receives.
struct Recording {
    inner: DqController,
    seen: Vec<Dq>,
}

impl Controller for Recording {
    fn kind(&self) -> ControllerKind {
        self.inner.kind()
    }
    fn reset(&mut self) {
        self.inner.reset()
    }
    fn initialize(&mut self, output: Dq) {
        self.inner.initialize(output)
    }
    fn step(&mut self, error: Dq, dt_s: f64) -> Result<Dq, ControlError> {
        self.seen.push(error);
        self.inner.step(error, dt_s)
    }
    fn set_parameter(&mut self, name: &str, value: ParamValue) -> Result<(), ParamError> {
        self.inner.set_parameter(name, value)
    }
    fn parameters(&self) -> &ParamMap {
        self.inner.parameters()
    }
}

fn recording() -> Recording {
    let (_, map) = ParamFile::load(Path::new("params/controllers/ch3_rt_pi.yaml")).unwrap().only_node().unwrap();
    Recording { inner: DqController::from_params(map).unwrap(), seen: Vec::new() }
}

fn scenario() -> Scenario {
    let text = "name: t\nsystem: smib\nduration_s: 0.5\nevents:\n  - {at_s: 0.2, fault: fault_3ph, on: true}\n  - {at_s: 0.28, fault: fault_3ph, on: false}\n";
    Scenario::from_yaml_str(text, Path::new("t.yaml")).unwrap()
}

#[test]
fn analog_channel_clips_and_rounds_to_the_converter_step() {
    let ch = AnalogChannel { full_scale_pu: 10.0, bits: 16 };
    let step = 20.0 / 65536.0;
    assert_eq!(ch.pass(0.0), 0.0);
    assert_eq!(ch.pass(12.0), 10.0);
    assert_eq!(ch.pass(-12.0), -10.0);
    let v = ch.pass(0.123456);
    assert!((v - 0.123456).abs() <= step / 2.0 && ((v / step) - (v / step).round()).abs() < 1e-9);
}

#[test]
fn with_the_hil_link_the_controller_sees_quantized_errors() {
    let mut system = System::load_named("smib", Path::new(".")).unwrap();
    let ch = AnalogChannel { full_scale_pu: 10.0, bits: 16 };
    system.config.hil = Some(ch);
    let mut c = recording();
    let trace = sim::run(&system, &scenario(), &mut c, |_| {}).unwrap();
    let step = 2.0 * ch.full_scale_pu / 65536.0;
    for e in &c.seen {
        for x in [e.d, e.q] {
            assert!(((x / step) - (x / step).round()).abs() < 1e-9, "{x} is not on the 16-bit grid");
        }
    }
    assert!(c.seen.iter().any(|e| e.d.abs() > 10.0 * step), "the fault moves the errors");
    // The quantized loop still returns to the steady state.
    let last = *trace.dfig_rows().unwrap().last().unwrap();
    assert!((last.stator_voltage_pu - 1.0).abs() < 0.02 && (last.dc_link_pu - 1.0).abs() < 0.03, "{last:?}");

    // Without the link the errors are not on the grid.
    let system = System::load_named("smib", Path::new(".")).unwrap();
    let mut plain = recording();
    sim::run(&system, &scenario(), &mut plain, |_| {}).unwrap();
    assert!(plain.seen.iter().any(|e| ((e.d / step) - (e.d / step).round()).abs() > 1e-3));
}

fn it2() -> DqController {
    let (_, map) = ParamFile::load(Path::new("params/controllers/ch3_rt_it2flc.yaml")).unwrap().only_node().unwrap();
    DqController::from_params(map).unwrap()
}

#[test]
fn the_controller_on_its_own_thread_gives_the_same_trace_bit_for_bit() {
    let mut system = System::load_named("smib", Path::new(".")).unwrap();
    for delay in [1, 2, 0] {
        system.config.command_delay_periods = delay;
        let same = sim::run(&system, &scenario(), &mut it2(), |_| {}).unwrap();
        for placement in [sim::ControllerPlacement::OwnThread, sim::ControllerPlacement::Adaptive] {
            let other = sim::run_placed(&system, &scenario(), &mut it2(), placement, |_| {}).unwrap();
            assert_eq!(same.len(), other.len());
            assert!(same == other, "command delay {delay}, {placement:?}: the traces differ");
        }
    }
    // The HIL link's quantization on the way too.
    system.config.command_delay_periods = 1;
    system.config.hil = Some(AnalogChannel { full_scale_pu: 10.0, bits: 16 });
    let same = sim::run(&system, &scenario(), &mut it2(), |_| {}).unwrap();
    let own = sim::run_placed(&system, &scenario(), &mut it2(), sim::ControllerPlacement::OwnThread, |_| {}).unwrap();
    assert!(same == own, "with the analog link: the traces differ");
}

/// Fails at its 100th sample, or panics there.
struct Failing {
    inner: DqController,
    samples: u32,
    panic: bool,
}

impl Controller for Failing {
    fn kind(&self) -> ControllerKind {
        self.inner.kind()
    }
    fn reset(&mut self) {}
    fn initialize(&mut self, output: Dq) {
        self.inner.initialize(output)
    }
    fn step(&mut self, error: Dq, dt_s: f64) -> Result<Dq, ControlError> {
        self.samples += 1;
        match self.samples {
            100 if self.panic => panic!("a controller bug"),
            100 => Err(ControlError::BadStep(-1.0)),
            _ => self.inner.step(error, dt_s),
        }
    }
    fn set_parameter(&mut self, name: &str, value: ParamValue) -> Result<(), ParamError> {
        self.inner.set_parameter(name, value)
    }
    fn parameters(&self) -> &ParamMap {
        self.inner.parameters()
    }
}

#[test]
fn a_failing_or_panicking_controller_thread_ends_the_run_with_an_error() {
    let system = System::load_named("smib", Path::new(".")).unwrap();
    for panic in [false, true] {
        let mut c = Failing { inner: it2(), samples: 0, panic };
        let err = sim::run_placed(&system, &scenario(), &mut c, sim::ControllerPlacement::OwnThread, |_| {})
            .expect_err("the run must fail");
        let text = format!("{err:#}");
        // Sample 100 is taken at 9.9 ms.
        assert!(text.contains("0.0099"), "{text}");
        assert!(if panic { text.contains("panicked") } else { matches!(err, sim::SimError::Control { .. }) }, "{text}");
    }
}
