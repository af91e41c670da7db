//! The plant's one registry of named breakers and faults: a scenario's events, the
//! `/plant/set_breaker` service and the `/plant/breakers` topic all go through it.

use super::components::{Fault, FaultClearing};
use super::error::{PlantError, PlantErrorKind};
use super::network::{Handle, Network, SwitchId};

/// What a named switch is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SwitchKind {
    /// A breaker: closed or open, at once.
    Breaker,
    /// A fault: applied at once, cleared phase by phase at current zeros.
    Fault,
}

impl SwitchKind {
    /// `breaker` or `fault`, as messages and scenario files say.
    pub fn word(self) -> &'static str {
        match self {
            Self::Breaker => "breaker",
            Self::Fault => "fault",
        }
    }
}

#[derive(Clone, Copy)]
enum Entry {
    Breaker(SwitchId),
    Fault(Handle<Fault>),
}

/// Every named breaker and fault of a plant, in the order they were registered (the order of
/// `/plant/breakers`).
#[derive(Default)]
pub struct Switches {
    entries: Vec<(String, Entry)>,
    clearing: FaultClearing,
}

impl Switches {
    /// Register a breaker.
    pub fn add_breaker(&mut self, name: impl Into<String>, switch: SwitchId) {
        self.entries.push((name.into(), Entry::Breaker(switch)));
    }

    /// Register a fault.
    pub fn add_fault(&mut self, name: impl Into<String>, fault: Handle<Fault>) {
        self.entries.push((name.into(), Entry::Fault(fault)));
    }

    /// What `name` is, if the plant has it.
    pub fn kind(&self, name: &str) -> Option<SwitchKind> {
        self.entries.iter().find(|(n, _)| n == name).map(|(_, e)| match e {
            Entry::Breaker(_) => SwitchKind::Breaker,
            Entry::Fault(_) => SwitchKind::Fault,
        })
    }

    /// Close (apply) or open (clear) `name`, which must be of kind `expected` when given.
    pub fn operate(
        &mut self,
        net: &mut Network,
        name: &str,
        closed: bool,
        expected: Option<SwitchKind>,
    ) -> Result<SwitchKind, PlantError> {
        let unknown = |what| PlantError::new(PlantErrorKind::UnknownName { what, name: name.into() });
        let entry = self.entries.iter().find(|(n, _)| n == name).map(|(_, e)| *e);
        let kind = match entry {
            Some(Entry::Breaker(s)) if expected != Some(SwitchKind::Fault) => {
                net.set_switch(s, closed);
                SwitchKind::Breaker
            }
            Some(Entry::Fault(h)) if expected != Some(SwitchKind::Breaker) => {
                self.clearing.set(net, h, closed);
                SwitchKind::Fault
            }
            _ => return Err(unknown(expected.map_or("breaker or fault", SwitchKind::word))),
        };
        Ok(kind)
    }

    /// Every switch with its state (a fault is closed while any phase of it conducts).
    pub fn states<'a>(&'a self, net: &'a Network) -> impl Iterator<Item = (&'a str, bool)> + 'a {
        let state = net.switches();
        self.entries.iter().map(move |(n, e)| {
            let closed = match e {
                Entry::Breaker(s) => state.closed(*s),
                Entry::Fault(h) => FaultClearing::applied(net, *h),
            };
            (n.as_str(), closed)
        })
    }

    /// After a network step: open the phases of cleared faults at their current zeros.
    pub fn after_step(&mut self, net: &mut Network) {
        self.clearing.after_step(net);
    }
}
