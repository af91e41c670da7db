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
//! - a plant of units ([`model`]): the network, its [`unit`]s and one registry of named
//!   [`switches`]. A unit is a converter-interfaced source with its own controls and loops:
//!   [`dfig`] (the wind turbine); the controls units share are in [`converter_control`] and
//!   [`pll`]; the chapter-5 sources' own models in [`pv`] (the array's single-diode model) and
//!   [`battery`] (the pack's Shepherd model). [`grid`]: what a unit connects to (a stiff grid, the
//!   25 kV feeder, the IEEE 34-bus feeder).
//! - [`feeder_plant`]: a feeder alone.
//!
//! Derivations: `docs/models/emt_network.md`.

pub mod battery;
pub mod components;
pub mod converter_control;
pub mod dfig;
pub mod drive_train;
pub mod feeder;
pub mod feeder_plant;
pub mod grid;
pub mod inverter;
pub mod lanes;
pub mod model;
pub mod network;
pub mod phasor;
pub mod pll;
pub mod pv;
pub mod switches;
pub mod turbine;
pub mod unit;

mod error;
pub use error::{PlantError, PlantErrorKind};
pub use model::{Plant, PlantLoop, PlantSpec, UnitParams};
