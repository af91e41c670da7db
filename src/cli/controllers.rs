//! Which controller closes each of a run's loops: `--controller KIND` picks the scenario's file
//! of that kind for every loop, `--controller-file [LOOP=]FILE` puts a file of one's own on a
//! loop.

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use std::path::PathBuf;
use t2grid::control::DqController;
use t2grid::params::{ParamFile, ParamValue};
use t2grid::plant::unit::LoopSpec;
use t2grid::scenario::Scenario;
use t2grid::sim::System;

/// A kind of controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Kind {
    /// PI (THESIS.md Tables 3.3, 5.1).
    Pi,
    /// Type-1 FLC.
    T1,
    /// Interval type-2 FLC.
    It2,
}

impl Kind {
    /// The kind of a name `pi`, `t1`, `it2` (the names a scenario's `ControllerFiles::kinds` gives).
    pub(super) fn from_name(name: &str) -> Self {
        match name {
            "pi" => Self::Pi,
            "t1" => Self::T1,
            _ => Self::It2,
        }
    }

    pub(super) fn name(self) -> &'static str {
        match self {
            Self::Pi => "pi",
            Self::T1 => "t1",
            Self::It2 => "it2",
        }
    }

    /// The kind as a report names it (`PI`, `type-1`, `type-2`).
    pub(super) fn title(self) -> &'static str {
        match self {
            Self::Pi => "PI",
            Self::T1 => "type-1",
            Self::It2 => "type-2",
        }
    }

    /// The kind a controller file declares (its `controller_type`).
    fn of_file(map: &t2grid::params::ParamMap) -> Self {
        match map.get("controller_type") {
            Some(ParamValue::String(t)) if t == "pi" => Self::Pi,
            Some(ParamValue::String(t)) if t == "t1flc" => Self::T1,
            _ => Self::It2,
        }
    }
}

/// Which controllers close the loops: a kind (its files from the scenario, or the chapter-3
/// defaults), with files of one's own on some loops.
#[derive(Debug, Args)]
pub struct ControllerChoice {
    /// The kind of controller on every loop (default it2 where the scenario has it, or the kind
    /// of a one-loop run's --controller-file).
    #[arg(long, value_enum)]
    pub(super) controller: Option<Kind>,
    /// A controller parameter file instead of the scenario's: FILE for a system with one loop,
    /// LOOP=FILE (`pv/inverter=my_pi.yaml`) for one loop of several (repeatable).
    #[arg(long, value_name = "[LOOP=]FILE")]
    pub(super) controller_file: Vec<String>,
}

/// The controllers of a run: their kind (its label) and a parameter file per loop, in the order
/// of the plant's loops.
#[derive(Debug, Clone)]
pub struct RunControllers {
    /// The kind the run is labelled with.
    pub kind: Kind,
    /// Each loop and its file.
    pub loops: Vec<(LoopSpec, PathBuf)>,
}

impl RunControllers {
    /// The scenario's files of `kind` for every loop of `system`; an error naming the loop and
    /// the kinds the scenario has when one has no file.
    pub fn of_kind(scenario: &Scenario, system: &System, kind: Kind) -> Result<Self> {
        let loops = system
            .loops()
            .into_iter()
            .map(|spec| Ok((spec, scenario_file(scenario, system, kind, spec)?)))
            .collect::<Result<_>>()?;
        Ok(Self { kind, loops })
    }

    /// What the run's summary names: the file of a one-loop run, the kind and each loop's file
    /// otherwise.
    pub fn label(&self) -> String {
        match self.loops.as_slice() {
            [(_, file)] => file.display().to_string(),
            loops => {
                let files: Vec<String> = loops.iter().map(|(l, f)| format!("{}: {}", l.name, f.display())).collect();
                format!("{} ({})", self.kind.name(), files.join(", "))
            }
        }
    }

    /// The file of loop `name`.
    pub fn file(&self, name: &str) -> Option<&PathBuf> {
        self.loops.iter().find(|(l, _)| l.name == name).map(|(_, f)| f)
    }

    /// Every loop's controller, read from its file.
    pub fn load(&self) -> Result<Vec<DqController>> {
        self.loops.iter().map(|(_, file)| load_controller(file)).collect()
    }
}

/// The controller of parameter file `file`.
pub fn load_controller(file: &std::path::Path) -> Result<DqController> {
    let (_, map) = ParamFile::load(file)?.only_node()?;
    DqController::from_params(map).with_context(|| format!("the controller of {}", file.display()))
}

/// The scenario's file of `kind` for loop `spec`.
fn scenario_file(scenario: &Scenario, system: &System, kind: Kind, spec: LoopSpec) -> Result<PathBuf> {
    scenario.controllers.loop_file(kind.name(), spec.name).with_context(|| {
        let hint = if system.loops().len() == 1 {
            "--controller-file FILE".to_string()
        } else {
            format!("--controller-file {}=FILE", spec.name)
        };
        let c = &scenario.controllers;
        let names = if c.pi.is_none() && c.t1.is_none() && c.it2.is_none() {
            "it names none, and only the DFIG's loop has a default".to_string()
        } else {
            format!("it names: {}", c.kinds().join(", "))
        };
        format!(
            "--controller {}: scenario {} has no {} controller file for loop {} ({names}); give {hint}",
            kind.name(),
            scenario.name,
            kind.name(),
            spec.name,
        )
    })
}

impl ControllerChoice {
    /// The controllers this choice names for `scenario` on `system`. A one-loop run's FILE gives
    /// the run its kind (its `controller_type`), and a `--controller` that says otherwise is
    /// refused: a run must not carry another controller's label.
    pub(super) fn resolve(&self, scenario: &Scenario, system: &System) -> Result<RunControllers> {
        let loops = system.loops();
        let names: Vec<&str> = loops.iter().map(|l| l.name).collect();
        let mut own: Vec<(LoopSpec, PathBuf)> = Vec::new();
        for arg in &self.controller_file {
            let (spec, file) = match arg.split_once('=') {
                Some((name, file)) if names.contains(&name) => {
                    (loops[names.iter().position(|n| *n == name).unwrap_or(0)], file)
                }
                Some((name, _)) if name.contains('/') && !std::path::Path::new(arg).exists() => bail!(
                    "--controller-file {arg}: system `{}` has no loop {name} (its loops: {})",
                    system.name,
                    names.join(", ")
                ),
                _ => match loops.as_slice() {
                    [one] => (*one, arg.as_str()),
                    _ => bail!(
                        "--controller-file {arg}: system `{}` has the loops {}; name the loop, e.g. --controller-file {}={arg}",
                        system.name,
                        names.join(", "),
                        names.first().copied().unwrap_or("LOOP")
                    ),
                },
            };
            if own.iter().any(|(l, _)| l.name == spec.name) {
                bail!("--controller-file {arg}: loop {} already has a file", spec.name);
            }
            own.push((spec, PathBuf::from(file)));
        }
        let kind = match (&own[..], loops.len()) {
            ([(_, file)], 1) => {
                let (_, map) = ParamFile::load(file)?.only_node()?;
                let of_file = Kind::of_file(&map);
                if let Some(kind) = self.controller.filter(|k| *k != of_file) {
                    bail!(
                        "--controller {}, but {} is a controller of kind {} (its controller_type); drop --controller or give --controller {}",
                        kind.name(),
                        file.display(),
                        of_file.name(),
                        of_file.name()
                    );
                }
                of_file
            }
            _ => self.controller.unwrap_or_else(|| {
                // The type-2 controller, or the scenario's only kind.
                let kinds = scenario.controllers.kinds();
                if kinds.contains(&"it2") || kinds.is_empty() {
                    Kind::It2
                } else {
                    Kind::from_name(kinds[0])
                }
            }),
        };
        let loops = loops
            .into_iter()
            .map(|spec| match own.iter().find(|(l, _)| l.name == spec.name) {
                Some((_, file)) => Ok((spec, file.clone())),
                None => Ok((spec, scenario_file(scenario, system, kind, spec)?)),
            })
            .collect::<Result<_>>()?;
        Ok(RunControllers { kind, loops })
    }
}
