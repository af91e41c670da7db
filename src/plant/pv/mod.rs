//! The PV unit's models: the array ([`array`]).

pub mod array;
