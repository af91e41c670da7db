//! The PV unit ([`unit`]) and its array's model ([`array`]).

pub mod array;
pub mod unit;
