//! `t2grid tune CONFIG`: the genetic algorithm of THESIS.md §3.6 over a controller's parameters.

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use t2grid::plot::{time_series, Panel};
use t2grid::tune::{tune, TuneConfig};

#[derive(Debug, Args)]
pub struct TuneArgs {
    /// Tuning config (YAML: controller, scenario, window_s, genes, ga; see params/tune/).
    config: PathBuf,
    /// Output directory (default out/tune-CONFIG): tuned.yaml, convergence.csv and .png.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Generations, instead of the config's.
    #[arg(long)]
    generations: Option<usize>,
    /// Seed, instead of the config's.
    #[arg(long)]
    seed: Option<u64>,
    #[command(flatten)]
    jobs: super::JobsArg,
}

pub fn run_tune(a: TuneArgs) -> Result<()> {
    let mut config = TuneConfig::load(&a.config)?;
    if let Some(g) = a.generations {
        config.ga.generations = g;
    }
    if let Some(s) = a.seed {
        config.ga.seed = s;
    }
    let stem = a.config.file_stem().map_or("tune".into(), |s| s.to_string_lossy().into_owned());
    let out = a.out.unwrap_or_else(|| PathBuf::from(format!("out/tune-{stem}")));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let started = std::time::Instant::now();
    let Some(before) = config.ise(&config.start()) else {
        bail!("{}: the starting controller's run of {} fails", config.controller.display(), config.scenario.name);
    };
    let g = &config.ga;
    let what = match config.fitness {
        t2grid::tune::Fitness::Scenario => format!("{} (ISE over {:?} s)", config.scenario.name, config.window_s),
        t2grid::tune::Fitness::Linear { step_pu, duration_s } => {
            format!("the linearized rotor current loop (ISE of a {step_pu} pu step over {duration_s} s)")
        }
    };
    println!(
        "tuning {} on {what}: {} genes, population {} in {} subpopulations, {} generations ({} evaluations), seed {}",
        config.controller.display(),
        config.genes.len(),
        g.population,
        g.subpopulations,
        g.generations,
        g.population * (g.generations + 1),
        g.seed
    );
    println!("  starting file: ISE {before:.6}");
    let bar = ProgressBar::new(g.generations as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] generation {pos}/{len} ({elapsed} elapsed, {eta} left)")
            .unwrap_or(ProgressStyle::default_bar()),
    );
    let jobs = a.jobs.pool()?;
    let result = jobs.install(|| {
        tune(&config, |st| {
            bar.set_position(st.generation as u64);
            bar.set_message(format!("best ISE {:.6}", st.best));
        })
    })?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let tuned = config.params_with(&result.best).map_err(anyhow::Error::msg)?;
    let header = format!(
        "# Tuned by `t2grid tune {}` from {} on {what}: {before:.6} -> {:.6}.\n# Genes: {}\n",
        a.config.display(),
        config.controller.display(),
        result.best_fitness,
        config
            .genes
            .iter()
            .zip(&result.best)
            .map(|(g, v)| format!("{} = {v:.6}", g.name))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let file = out.join("tuned.yaml");
    std::fs::write(&file, header + &tuned.to_yaml(&config.node))
        .with_context(|| format!("writing {}", file.display()))?;
    let mut csv = String::from("generation,evaluations,best_ise,mean_ise\n");
    for h in &result.history {
        csv.push_str(&format!("{},{},{},{}\n", h.generation, h.evaluations, h.best, h.mean));
    }
    std::fs::write(out.join("convergence.csv"), csv)?;
    let best: Vec<(f64, f64)> = result.history.iter().map(|h| (h.generation as f64, h.best)).collect();
    let mean: Vec<(f64, f64)> =
        result.history.iter().filter(|h| h.mean.is_finite()).map(|h| (h.generation as f64, h.mean)).collect();
    time_series(
        &out.join("convergence.png"),
        &[Panel { title: "GA convergence", y_label: "ISE [pu^2 s]", series: vec![("best", best), ("mean", mean)] }],
    )?;
    println!(
        "  tuned: ISE {:.6} ({:+.1} %) in {wall:.1} s wall",
        result.best_fitness,
        (result.best_fitness / before - 1.0) * 100.0
    );
    for (gene, v) in config.genes.iter().zip(&result.best) {
        println!("    {} = {v:.6}", gene.name);
    }
    println!("wrote {}, convergence.csv and convergence.png", file.display());
    Ok(())
}
