//! The plant: an electromagnetic-transient (EMT) engine and its component models.
//!
//! - [`network`]: nodal analysis in abc phase quantities with trapezoidal companion models; the
//!   conductance matrix is factorized once per switch state and cached. It knows nothing of what
//!   a component is, only the [`network::Component`] contract (stamp the matrix, stamp the
//!   right-hand side, post-step).
//! - [`components`]: passive and coupled branches, loads, sources, breakers and faults.
//! - [`feeder`]: distribution feeders from their OpenDSS data (the IEEE 34-bus feeder): circuit,
//!   power flow, EMT part; [`phasor`]: fundamentals over the last cycle; [`trig`]: an inlined
//!   `sin_cos` for the rotations of a step; [`lanes`]: the four-lane values of the vectorized
//!   kernels (a bus's phases, 3x3 blocks as columns).
//! - the chapter-5 sources' own models: [`pv`] (the array's single-diode model) and
//!   [`battery`] (the pack's Shepherd model, state of charge and limits).
//! - the plants: [`dfig_plant`] (a DFIG on a Thevenin grid, the 25 kV feeder or the IEEE feeder)
//!   and [`feeder_plant`] (a feeder alone).
//!
//! Derivations: `docs/models/emt_network.md`.

pub mod battery;
pub mod components;
pub mod converter_control;
pub mod dfig_plant;
pub mod drive_train;
pub mod feeder;
pub mod feeder_plant;
pub mod lanes;
pub mod network;
pub mod phasor;
pub mod pll;
pub mod pv;
pub mod turbine;

mod error;
pub use error::{PlantError, PlantErrorKind};
