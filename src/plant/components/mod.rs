//! Network components: passive branches, sources, breakers and faults (companion models,
//! `docs/models/emt_network.md`).

mod companion;
mod converter;
mod dfig;
mod load;
mod multiport;
mod passive;
mod source;
mod switch;

pub use converter::AveragedConverter;
pub use dfig::{abc_of, abc_to_dq, alpha_beta, dq_to_abc, expj, steady_state_currents, Cplx, Dfig, DfigParams, DfigPu};
pub use load::FeederLoad;
pub use multiport::{Bank, CoupledRl, CoupledShunt};
pub use passive::{Capacitor, Resistor, SeriesRl};
pub use source::{ThreePhaseSource, VoltageSource, Waveform};
pub use switch::{Breaker, Fault, FaultClearing, FaultKind};

/// The `as_any` boilerplate of [`crate::plant::network::Component`].
macro_rules! any_component {
    () => {
        fn as_any(&self) -> &dyn std::any::Any {
            self
        }
        fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
            self
        }
    };
}
pub(crate) use any_component;
