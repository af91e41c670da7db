//! `t2grid sweep CONFIG [--shard I/N]` and `t2grid sweep-merge PART.csv ... --out DIR`:
//! robustness sweeps (src/tune/sweep.rs), their CSV and plots.

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use t2grid::plot::{time_series, Panel};
use t2grid::tune::sweep::{merge, Sweep};

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Sweep config (YAML: scenario, window_s, controllers, samples, perturb, fou_widths; see
    /// params/sweeps/).
    config: PathBuf,
    /// Run only shard I of N (runs whose index % N == I), e.g. `--shard 0/4` in a job array;
    /// `t2grid sweep-merge` joins the shards' CSVs.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Output directory (default out/sweep-CONFIG).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    jobs: super::JobsArg,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shards' CSV files.
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    /// Output directory: sweep.csv and the plots.
    #[arg(long)]
    out: PathBuf,
}

fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let parsed = s.split_once('/').and_then(|(i, n)| Some((i.trim().parse().ok()?, n.trim().parse().ok()?)));
    match parsed {
        Some((i, n)) if n > 0 && i < n => Ok((i, n)),
        _ => bail!("--shard {s}: expected I/N with 0 <= I < N, e.g. 0/4"),
    }
}

pub fn run_sweep(a: SweepArgs) -> Result<()> {
    let sweep = Sweep::load(&a.config)?;
    let shard = a.shard.as_deref().map(parse_shard).transpose()?.unwrap_or((0, 1));
    let stem = a.config.file_stem().map_or("sweep".into(), |s| s.to_string_lossy().into_owned());
    let out = a.out.unwrap_or_else(|| PathBuf::from(format!("out/sweep-{stem}")));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let mine = sweep.runs.iter().filter(|r| r.index % shard.1 == shard.0).count();
    println!("sweep {}: {} runs in all, {mine} in shard {}/{}", a.config.display(), sweep.runs.len(), shard.0, shard.1);
    let bar = ProgressBar::new(mine as u64);
    bar.set_style(
        ProgressStyle::with_template("[{bar:40}] {pos}/{len} runs ({elapsed}, {eta} left)")
            .unwrap_or(ProgressStyle::default_bar()),
    );
    let started = std::time::Instant::now();
    let jobs = a.jobs.pool()?;
    let results = jobs.install(|| sweep.run(shard, || bar.inc(1)));
    bar.finish_and_clear();
    let name =
        if shard.1 == 1 { "sweep.csv".to_string() } else { format!("sweep_shard_{}_of_{}.csv", shard.0, shard.1) };
    let path = out.join(&name);
    let mut buf = Vec::new();
    sweep.write_csv(&results, &mut buf)?;
    std::fs::write(&path, &buf).with_context(|| format!("writing {}", path.display()))?;
    let failed = results.iter().filter(|r| !r.failure.is_empty()).count();
    println!("  {} runs in {:.1} s wall, {failed} failed", results.len(), started.elapsed().as_secs_f64());
    if shard.1 == 1 {
        report(&String::from_utf8_lossy(&buf), &out)?;
    } else {
        println!(
            "  join the shards with `t2grid sweep-merge {}/sweep_shard_*_of_{}.csv --out DIR`",
            out.display(),
            shard.1
        );
    }
    println!("wrote {}", path.display());
    Ok(())
}

pub fn run_merge(a: MergeArgs) -> Result<()> {
    let csv = merge(&a.parts)?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    std::fs::write(a.out.join("sweep.csv"), &csv)?;
    report(&csv, &a.out)?;
    println!("wrote {}", a.out.join("sweep.csv").display());
    Ok(())
}

/// Summary per controller and the plots: metric distributions (as cumulative distributions)
/// and ISE against FOU width.
fn report(csv: &str, out: &Path) -> Result<()> {
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name);
    let (Some(c_ctrl), Some(c_fou), Some(c_ise), Some(c_dc)) =
        (col("controller"), col("fou_width"), col("ise"), col("dc_link_peak_pu"))
    else {
        bail!("sweep CSV without the controller, fou_width, ise and dc_link_peak_pu columns");
    };
    let mut by: BTreeMap<String, (Vec<f64>, Vec<f64>)> = BTreeMap::new();
    let mut fou: Vec<(f64, f64)> = Vec::new();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let num = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).filter(|x| x.is_finite());
        let (Some(ise), dc) = (num(c_ise), num(c_dc)) else { continue };
        let ctrl = f.get(c_ctrl).copied().unwrap_or("");
        if ctrl == "it2_fou" {
            if let Some(w) = num(c_fou) {
                fou.push((w, ise));
            }
        } else {
            let e = by.entry(ctrl.to_string()).or_default();
            e.0.push(ise);
            e.1.extend(dc);
        }
    }
    let cdf = |v: &[f64]| -> Vec<(f64, f64)> {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        let n = s.len() as f64;
        s.iter().enumerate().map(|(i, x)| (*x, (i + 1) as f64 / n)).collect()
    };
    for (c, (ise, dc)) in &by {
        let mut s = ise.clone();
        s.sort_by(f64::total_cmp);
        let pct = |p: f64| s[((s.len() - 1) as f64 * p).round() as usize];
        println!(
            "  {c:<4} {} runs: ISE median {:.6}, 90th percentile {:.6}, worst {:.6}; DC link peak worst {:.3} pu",
            s.len(),
            pct(0.5),
            pct(0.9),
            s[s.len() - 1],
            dc.iter().copied().fold(f64::NAN, f64::max)
        );
    }
    if !by.is_empty() {
        time_series(
            &out.join("distributions.png"),
            &[
                Panel {
                    title: "ISE over the sweep (cumulative share of runs)",
                    y_label: "share",
                    series: by.iter().map(|(c, v)| (c.as_str(), cdf(&v.0))).collect(),
                },
                Panel {
                    title: "DC link peak over the sweep (cumulative share of runs)",
                    y_label: "share",
                    series: by.iter().map(|(c, v)| (c.as_str(), cdf(&v.1))).collect(),
                },
            ],
        )?;
    }
    if !fou.is_empty() {
        fou.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (w, ise) in &fou {
            println!("  FOU half-width {w:.3}: ISE {ise:.6}");
        }
        time_series(
            &out.join("fou_width.png"),
            &[Panel {
                title: "type-2 FLC: ISE against FOU half-width (0 = type-1 sets)",
                y_label: "ISE [pu^2 s]",
                series: vec![("it2", fou)],
            }],
        )?;
    }
    Ok(())
}
