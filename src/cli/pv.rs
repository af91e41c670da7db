//! `t2grid pv curve`: a PV module's or array's I-V and P-V curve from its parameter file.

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use std::io::Write;
use std::path::{Path, PathBuf};
use t2grid::plant::pv::array::PvArray;

#[derive(Debug, Subcommand)]
pub enum PvCommand {
    /// The I-V and P-V curve from 0 to the open-circuit voltage as CSV (v_v, i_a, p_w); the
    /// short-circuit current, open-circuit voltage and maximum power point on stderr.
    Curve(CurveArgs),
}

#[derive(Debug, Args)]
pub struct CurveArgs {
    /// Module name (params/pv_modules/NAME.yaml) or a module parameter file.
    module: String,
    /// Modules in series per string.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    series: u32,
    /// Strings in parallel.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    strings: u32,
    /// Irradiance on the cells [W/m2] (0 to 1500).
    #[arg(long, default_value_t = 1000.0, value_parser = in_range(0.0, 1500.0))]
    irradiance_w_m2: f64,
    /// Cell temperature [degC] (-40 to 100).
    #[arg(long, default_value_t = 25.0, allow_negative_numbers = true, value_parser = in_range(-40.0, 100.0))]
    temperature_c: f64,
    /// Points from 0 V to the open-circuit voltage (2 to 100000).
    #[arg(long, default_value_t = 101, value_parser = clap::value_parser!(u32).range(2..=100_000))]
    points: u32,
    /// Write the CSV to this file instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// A clap parser for a number in `[min, max]`.
fn in_range(min: f64, max: f64) -> impl Fn(&str) -> Result<f64, String> + Clone {
    move |s| match s.parse::<f64>() {
        Ok(x) if (min..=max).contains(&x) => Ok(x),
        Ok(x) => Err(format!("{x} is outside {min} to {max}")),
        Err(e) => Err(format!("not a number ({e})")),
    }
}

/// The module file of a name or path.
fn module_path(module: &str) -> Result<PathBuf> {
    let as_path = Path::new(module);
    if as_path.extension().is_some() || as_path.components().count() > 1 {
        return Ok(as_path.to_path_buf());
    }
    let dir = t2grid::share::root()?.join("params/pv_modules");
    let path = dir.join(format!("{module}.yaml"));
    if !path.exists() {
        let mut known: Vec<String> = std::fs::read_dir(&dir)
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|e| e.file_name().to_str()?.strip_suffix(".yaml").map(str::to_string))
            .collect();
        known.sort();
        anyhow::bail!("no PV module `{module}` in {}; known modules: {}", dir.display(), known.join(", "));
    }
    Ok(path)
}

pub fn run(c: PvCommand) -> Result<()> {
    let PvCommand::Curve(a) = c;
    let path = module_path(&a.module)?;
    let (name, module) = t2grid::sim::load_pv_module(&path)?;
    let array = PvArray { module, series: a.series, strings: a.strings };
    let diode = array.at(a.irradiance_w_m2, a.temperature_c);
    let voc = diode.open_circuit_v();
    let mut csv = String::from("v_v,i_a,p_w\n");
    for k in 0..a.points {
        let v = voc * f64::from(k) / f64::from(a.points - 1);
        let i = diode.current_a(v);
        csv.push_str(&format!("{v},{i},{}\n", v * i));
    }
    match &a.out {
        Some(p) => std::fs::write(p, csv).with_context(|| format!("--out {}: cannot write", p.display()))?,
        None => std::io::stdout().write_all(csv.as_bytes())?,
    }
    let (v_mp, i_mp) = diode.max_power_point();
    eprintln!(
        "{name}, {} x {} at {} W/m2, {} degC: Isc {:.4} A, Voc {:.4} V, MPP {:.4} V x {:.4} A = {:.1} W",
        a.series,
        a.strings,
        a.irradiance_w_m2,
        a.temperature_c,
        diode.short_circuit_a(),
        voc,
        v_mp,
        i_mp,
        v_mp * i_mp
    );
    Ok(())
}
