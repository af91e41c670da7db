//! The battery unit ([`unit`]) and its pack's model ([`cell`]).

pub mod cell;
pub mod unit;
