//! Distribution feeders described in data files: the IEEE 34-bus test feeder (THESIS.md
//! chapter 4) read from its OpenDSS model, which the repository carries in data/ieee34/ with
//! its licence. The stages, each its own module:
//! [`dss`] reads the script language, [`model`] types the elements, [`circuit`] makes them
//! circuit elements between numbered nodes, [`powerflow`] solves their phasor steady state, and
//! [`emt`] puts them into the EMT network started from it (docs/models/ieee34.md).

pub mod circuit;
pub mod dss;
pub mod emt;
pub mod model;
pub mod powerflow;

pub use circuit::{bus_phasors, BusPhasor, FeederCircuit};
pub use model::{
    Capacitor, Connection, FeederData, FeederError, Line, Load, LoadModel, Regulator, Terminal, Transformer,
};
pub use powerflow::PowerFlow;
