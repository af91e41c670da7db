//! `t2grid flc eval | surface | plot`.

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use std::io::Write;
use std::path::{Path, PathBuf};
use t2grid::control::{ControllerConfig, ControllerKind};
use t2grid::fuzzy::{Fls, TypeReduction};
use t2grid::params::ParamFile;

#[derive(Debug, Subcommand)]
pub enum FlcCommand {
    /// Evaluate the fuzzy map at one point: prints y, yl, yr and the rules' firing intervals.
    Eval(EvalArgs),
    /// Write the control surface u = F(e, de) on a grid as CSV (columns e, de, y, yl, yr).
    Surface(SurfaceArgs),
    /// Write PNGs of the MFs (FOU shaded) and of the control surfaces, side by side.
    Plot(PlotArgs),
}

#[derive(Debug, Args)]
pub struct Source {
    /// Controller parameter file (ROS 2 format), e.g. params/controllers/ch3_rt_it2flc.yaml.
    file: PathBuf,
    /// Node section to read when the file has several.
    #[arg(long)]
    node: Option<String>,
}

#[derive(Debug, Args)]
pub struct EvalArgs {
    #[command(flatten)]
    source: Source,
    /// Error input, on the fuzzy system's universe (after Ke scaling).
    #[arg(long, allow_negative_numbers = true)]
    e: f64,
    /// Error-derivative input, on the universe (after Kd scaling).
    #[arg(long, allow_negative_numbers = true)]
    de: f64,
    /// Show every rule, also those that do not fire.
    #[arg(long)]
    all: bool,
}

#[derive(Debug, Args)]
pub struct SurfaceArgs {
    #[command(flatten)]
    source: Source,
    /// Grid points per input.
    #[arg(long, default_value_t = 41, value_parser = clap::value_parser!(u32).range(2..=2001))]
    grid: u32,
    /// Output CSV file.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Debug, Args)]
pub struct PlotArgs {
    /// One or two controller parameter files (e.g. type-1 and type-2, as THESIS.md Fig 3.23).
    #[arg(required = true, num_args = 1..=2)]
    files: Vec<PathBuf>,
    /// Grid points per input of the surfaces.
    #[arg(long, default_value_t = 31, value_parser = clap::value_parser!(u32).range(2..=401))]
    grid: u32,
    /// Output directory (created).
    #[arg(long)]
    out: PathBuf,
}

/// A fuzzy controller's file, node and system.
struct Loaded {
    label: String,
    kind: ControllerKind,
    fls: Fls,
}

fn load(file: &Path, node: Option<&str>) -> Result<Loaded> {
    let pf = ParamFile::load(file)?;
    let map = match node {
        Some(n) => pf.node(n)?,
        None => pf.only_node()?.1,
    };
    match ControllerConfig::from_params(&map)? {
        ControllerConfig::Flc { kind, fls, .. } => {
            let label = file.file_stem().map_or("flc".into(), |s| s.to_string_lossy().into_owned());
            Ok(Loaded { label, kind, fls: *fls })
        }
        ControllerConfig::Pi(_) => {
            bail!("{}: controller_type is pi; the flc commands need a t1flc or it2flc file", file.display())
        }
    }
}

fn reduction_name(r: TypeReduction) -> &'static str {
    match r {
        TypeReduction::Centroid => "centroid",
        TypeReduction::CenterOfSets => "center_of_sets",
        TypeReduction::Height => "height",
    }
}

pub fn run(cmd: FlcCommand) -> Result<()> {
    match cmd {
        FlcCommand::Eval(a) => eval(a),
        FlcCommand::Surface(a) => surface(a),
        FlcCommand::Plot(a) => plot(a),
    }
}

fn eval(a: EvalArgs) -> Result<()> {
    let c = load(&a.source.file, a.source.node.as_deref())?;
    let fls = &c.fls;
    let mut ws = fls.workspace();
    let out = fls.eval(&[a.e, a.de], &mut ws).with_context(|| format!("evaluating {}", a.source.file.display()))?;
    let mut w = std::io::stdout().lock();
    writeln!(
        w,
        "{}: {} ({} rules, {} / {}, t-norm {:?})",
        a.source.file.display(),
        c.kind.name(),
        fls.rules().len(),
        reduction_name(fls.type_reduction()),
        fls.algorithm().name(),
        fls.t_norm()
    )?;
    writeln!(w, "e = {}, de = {}", a.e, a.de)?;
    writeln!(w, "y  = {:.9}", out.y)?;
    writeln!(w, "yl = {:.9}", out.yl)?;
    writeln!(w, "yr = {:.9}", out.yr)?;
    if !out.fired {
        writeln!(w, "no rule fired: y is the centre of the output universe")?;
    }
    writeln!(w, "firing intervals:")?;
    writeln!(w, "  {:>4}  {:<6}{:<6}-> {:<6}{:>12}{:>12}", "rule", "e", "de", "u", "lower", "upper")?;
    let (inputs, output) = (fls.inputs(), fls.output());
    let mut hidden = 0;
    for (r, (rule, f)) in fls.rules().iter().zip(fls.firing(&mut ws)).enumerate() {
        if !a.all && f.hi < 1e-9 {
            hidden += 1;
            continue;
        }
        let term = |v: usize| inputs[v].terms[rule.antecedents[v]].0.as_str();
        writeln!(
            w,
            "  {:>4}  {:<6}{:<6}-> {:<6}{:>12.6}{:>12.6}",
            r,
            term(0),
            term(1),
            output.terms[rule.consequent].0,
            f.lo,
            f.hi
        )?;
    }
    if hidden > 0 {
        writeln!(w, "  ({hidden} rules with upper firing below 1e-9 not shown; --all shows them)")?;
    }
    Ok(())
}

/// The surface on an `n x n` grid over the input universes: rows of (e, de, y, yl, yr).
fn tabulate(fls: &Fls, n: usize) -> Result<Vec<[f64; 5]>> {
    let [e0, e1] = fls.inputs()[0].range;
    let [d0, d1] = fls.inputs()[1].range;
    let at = |a: f64, b: f64, i: usize| a + (b - a) * i as f64 / (n - 1) as f64;
    let mut ws = fls.workspace();
    let mut rows = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            let (e, de) = (at(e0, e1, i), at(d0, d1, j));
            let o = fls.eval(&[e, de], &mut ws)?;
            rows.push([e, de, o.y, o.yl, o.yr]);
        }
    }
    Ok(rows)
}

/// Mean absolute discrete Laplacian of the surface: lower is smoother.
fn roughness(rows: &[[f64; 5]], n: usize) -> f64 {
    let y = |i: usize, j: usize| rows[i * n + j][2];
    let mut sum = 0.0;
    for i in 1..n - 1 {
        for j in 1..n - 1 {
            sum += (y(i + 1, j) + y(i - 1, j) + y(i, j + 1) + y(i, j - 1) - 4.0 * y(i, j)).abs();
        }
    }
    sum / ((n - 2) * (n - 2)).max(1) as f64
}

fn surface(a: SurfaceArgs) -> Result<()> {
    let c = load(&a.source.file, a.source.node.as_deref())?;
    let rows = tabulate(&c.fls, a.grid as usize)?;
    let mut text = String::from("e,de,y,yl,yr\n");
    for r in &rows {
        text.push_str(&format!("{},{},{},{},{}\n", r[0], r[1], r[2], r[3], r[4]));
    }
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(&a.out, text).with_context(|| format!("writing {}", a.out.display()))?;
    println!("wrote {} ({} points)", a.out.display(), rows.len());
    Ok(())
}

fn plot(a: PlotArgs) -> Result<()> {
    let loaded = a.files.iter().map(|f| load(f, None)).collect::<Result<Vec<_>>>()?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let labels: Vec<String> = loaded.iter().map(|c| format!("{} ({})", c.label, c.kind.name())).collect();
    let systems: Vec<(&str, &Fls)> = labels.iter().map(String::as_str).zip(loaded.iter().map(|c| &c.fls)).collect();
    let mfs = a.out.join("membership_functions.png");
    t2grid::plot::membership_functions(&mfs, &systems)?;
    let surf = a.out.join("control_surfaces.png");
    t2grid::plot::control_surfaces(&surf, &systems, a.grid as usize)?;
    println!("{:<34}{:>10}{:>10}{:>14}", "controller", "u min", "u max", "roughness");
    let n = 81;
    for (label, fls) in &systems {
        let rows = tabulate(fls, n)?;
        let (lo, hi) = rows.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), r| (l.min(r[2]), h.max(r[2])));
        println!("{:<34}{:>10.4}{:>10.4}{:>14.3e}", label, lo, hi, roughness(&rows, n));
    }
    println!("roughness: mean |discrete Laplacian| of u on an {n}x{n} grid (lower is smoother)");
    println!("wrote {} and {}", mfs.display(), surf.display());
    Ok(())
}
