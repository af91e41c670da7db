//! The in-process simulator: the HIL analog-link emulation and the command delay.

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
    let last = trace.rows.last().unwrap();
    assert!((last.stator_voltage_pu - 1.0).abs() < 0.02 && (last.dc_link_pu - 1.0).abs() < 0.03, "{last:?}");

    // Without the link the errors are not on the grid.
    let system = System::load_named("smib", Path::new(".")).unwrap();
    let mut plain = recording();
    sim::run(&system, &scenario(), &mut plain, |_| {}).unwrap();
    assert!(plain.seen.iter().any(|e| ((e.d / step) - (e.d / step).round()).abs() > 1e-3));
}
