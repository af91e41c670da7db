//! Every chapter-3 and chapter-4 scenario with every controller gives the trace it gave when
//! tests/reference_traces.txt was written, bit for bit: a digest of every recorded value's bits
//! and of every event. A change of the plant's or the simulator's structure must leave these
//! alone; a change of the models that moves the numbers on purpose rewrites the file with
//! `T2GRID_WRITE_REFERENCE_TRACES=1 cargo test --release --test reference_traces -- --test-threads=1`
//! and says why in its commit.

use std::path::Path;
use t2grid::control::DqController;
use t2grid::params::ParamFile;
use t2grid::scenario::Scenario;
use t2grid::sim::{self, Jobs, System, Trace, TraceRow};

const REFERENCE: &str = "tests/reference_traces.txt";

/// FNV-1a over 64-bit words: the bits of every value of every row, then every event.
fn digest(trace: &Trace) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |word: u64| {
        for b in word.to_le_bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    };
    for r in &trace.dfig_rows().expect("a DFIG run") {
        // The values' bits in the order the digests were first taken: the crowbar last.
        let c = r.columns();
        for (_, x) in c.iter().enumerate().filter(|(i, _)| *i != TraceRow::CROWBAR) {
            eat(x.to_bits());
        }
        eat(c[TraceRow::CROWBAR] as u64);
    }
    for e in &trace.events {
        eat(e.t_s.to_bits());
        for b in e.what.bytes() {
            eat(u64::from(b));
        }
    }
    h
}

/// `scenario controller rows digest` for every run of the chapter, in order.
fn lines_of(chapter: &str) -> Vec<String> {
    let root = Path::new(".");
    let runs: Vec<(String, &str)> = t2grid::scenario::known_scenarios(root)
        .into_iter()
        .filter(|s| s.starts_with(chapter))
        .flat_map(|s| ["pi", "t1", "it2"].map(|c| (s.clone(), c)))
        .collect();
    assert!(runs.len() >= 9, "{chapter}: {runs:?}");
    Jobs::new(None).unwrap().map(&runs, |(name, kind)| {
        let (scenario, _) = Scenario::load(name, root).unwrap();
        let system = System::of_scenario(&scenario, root).unwrap();
        let (_, map) = ParamFile::load(&scenario.controllers.file(kind).unwrap()).unwrap().only_node().unwrap();
        let mut controller = DqController::from_params(map).unwrap();
        let trace = sim::run(&system, &scenario, &mut controller, |_| {}).unwrap();
        format!("{name} {kind} {} {:016x}", trace.len(), digest(&trace))
    })
}

fn check(chapter: &str) {
    let ours = lines_of(chapter);
    let text = std::fs::read_to_string(REFERENCE).unwrap_or_default();
    if std::env::var_os("T2GRID_WRITE_REFERENCE_TRACES").is_some() {
        let mut all: Vec<String> =
            text.lines().filter(|l| !l.starts_with(chapter) && !l.is_empty()).map(String::from).collect();
        all.extend(ours.iter().cloned());
        all.sort();
        std::fs::write(REFERENCE, all.join("\n") + "\n").unwrap();
        return;
    }
    let mut ours = ours;
    ours.sort();
    let reference: Vec<&str> = text.lines().filter(|l| l.starts_with(chapter)).collect();
    let moved: Vec<String> = reference
        .iter()
        .zip(&ours)
        .filter(|(want, got)| *want != got)
        .map(|(want, got)| format!("  {REFERENCE}: {want}\n  now: {got}"))
        .collect();
    assert_eq!(reference.len(), ours.len(), "{chapter}: runs in {REFERENCE} and now");
    assert!(moved.is_empty(), "{chapter}: traces moved:\n{}", moved.join("\n"));
}

#[test]
fn chapter_3_traces_are_the_reference_ones_bit_for_bit() {
    check("ch3_");
}

#[test]
fn chapter_4_traces_are_the_reference_ones_bit_for_bit() {
    check("ch4_");
}
