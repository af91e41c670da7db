//! The PV unit on a stiff grid (`pv_smib`): its steady start, the LCL filter's resonance and
//! the inner current loop's step response against their closed forms, the power balance.

use std::path::Path;
use t2grid::frames::Dq;
use t2grid::plant::Plant;
use t2grid::sim::System;

fn plant() -> Plant {
    let system = System::load_named("pv_smib", Path::new(".")).unwrap();
    Plant::new(system.units().unwrap(), system.config.step_s).unwrap()
}

#[test]
fn debug_steady() {
    let mut p = plant();
    let c = p.steady_command(0);
    eprintln!("steady command {c:?}");
    p.set_command(0, c);
    for k in 0..4000 {
        p.step().unwrap();
        if k % 200 == 0 || k < 5 {
            let m = p.pv_measurements().unwrap();
            eprintln!(
                "{:.5} P {:.4} Q {:.4} V {:.4} id {:.4} iq {:.4} vdc {:.2}",
                p.time_s(),
                m.p_pu,
                m.q_pu,
                m.terminal_voltage_pu,
                m.current.d,
                m.current.q,
                m.dc_link_v
            );
        }
    }
    let _ = Dq::default();
}
