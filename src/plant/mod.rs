//! The plant: an electromagnetic-transient (EMT) engine and its component models.
//!
//! - [`network`]: nodal analysis in abc phase quantities with trapezoidal companion models; the
//!   conductance matrix is factorized once per switch state and cached. It knows nothing of what
//!   a component is, only the [`network::Component`] contract (stamp the matrix, stamp the
//!   right-hand side, post-step).
//! - [`components`]: passive branches, sources, breakers and faults.
//!
//! Derivations: `docs/models/emt_network.md`.

pub mod components;
pub mod dfig_plant;
pub mod drive_train;
pub mod feeder;
pub mod feeder_plant;
pub mod network;
pub mod phasor;
pub mod pll;
pub mod turbine;

mod error;
pub use error::{PlantError, PlantErrorKind};
