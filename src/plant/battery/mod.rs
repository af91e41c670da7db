//! The battery unit's models: the pack ([`cell`]).

pub mod cell;
