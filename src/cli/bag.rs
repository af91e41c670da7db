//! `t2grid bag info | export | replay | recover`: bags read back (src/bag/reader.rs), every CRC
//! verified.

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use t2grid::bag::scan::Mode;
use t2grid::bag::{cdr, reader};
use t2grid::params::short;

#[derive(Debug, Subcommand)]
pub enum BagCommand {
    /// Topics, types, counts and duration of a bag (like `ros2 bag info`); every CRC is checked.
    Info(InfoArgs),
    /// One CSV per topic, fields flattened (`header.stamp.sec`, `names.0` ...).
    Export(ExportArgs),
    /// Republish a bag on its topics with the recorded spacing (over DDS, on ROS_DOMAIN_ID).
    Replay(ReplayArgs),
    /// Rebuild a bag whose recorder was killed, or whose file is damaged, from its intact
    /// chunks: summary, indexes and metadata.yaml; the original is kept beside it (.orig).
    Recover(DirArg),
}

#[derive(Debug, Args)]
pub struct DirArg {
    /// The bag directory.
    dir: PathBuf,
}

/// Read past damaged chunks instead of stopping at the first, saying what was skipped.
#[derive(Debug, Args)]
pub struct Damaged {
    /// Skip damaged chunks (CRC or structure) and read on from the next intact one; what was
    /// skipped is printed. By default a damaged chunk stops the command.
    #[arg(long)]
    skip_damaged: bool,
}

impl Damaged {
    fn read(&self, dir: &Path) -> Result<reader::Contents> {
        let mode = if self.skip_damaged { Mode::SkipDamaged } else { Mode::Strict };
        let c = reader::read_with(dir, mode).with_context(|| format!("reading {}", dir.display()))?;
        for d in &c.damage {
            eprintln!("t2grid: warning: skipped damaged data: {d}");
        }
        Ok(c)
    }
}

#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The bag directory.
    dir: PathBuf,
    /// Also say what was verified (chunk, data-section and summary CRCs), as a doctor would.
    #[arg(long)]
    check: bool,
    #[command(flatten)]
    damaged: Damaged,
}

#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The bag directory.
    dir: PathBuf,
    /// Speed factor (2 = twice as fast as recorded).
    #[arg(long, default_value_t = 1.0)]
    rate: f64,
    /// Publish /clock from the bag's log times (instead of the recorded /clock).
    #[arg(long)]
    clock: bool,
    /// Only these topics (default: all).
    #[arg(long, num_args = 1..)]
    topics: Vec<String>,
    /// Seconds to wait for subscribers to discover the replay before the first message.
    #[arg(long, default_value_t = 1.5)]
    discovery_s: f64,
    #[command(flatten)]
    damaged: Damaged,
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The bag directory.
    dir: PathBuf,
    /// Directory for the CSV files (created).
    #[arg(long)]
    csv: PathBuf,
    #[command(flatten)]
    damaged: Damaged,
}

pub fn run(c: BagCommand) -> Result<()> {
    match c {
        BagCommand::Info(a) => info(&a),
        BagCommand::Export(a) => export(&a.dir, &a.csv, &a.damaged),
        BagCommand::Replay(a) => {
            let (lo, hi) = t2grid::ros::replay::RATE_RANGE;
            anyhow::ensure!(
                (lo..=hi).contains(&a.rate),
                "--rate {}: expected a speed factor in [{lo}, {hi}]",
                short(a.rate)
            );
            anyhow::ensure!(
                (0.0..=MAX_DISCOVERY_S).contains(&a.discovery_s),
                "--discovery-s {}: expected seconds in [0, {MAX_DISCOVERY_S}]",
                short(a.discovery_s)
            );
            let contents = a.damaged.read(&a.dir)?;
            for t in &a.topics {
                anyhow::ensure!(
                    contents.topics.iter().any(|(x, _)| x == t),
                    "--topics {t}: not in the bag; it has {}",
                    contents.topics.iter().map(|(x, _)| x.as_str()).collect::<Vec<_>>().join(", ")
                );
            }
            let ctx = super::ros_context()?;
            let discovery = std::time::Duration::from_secs_f64(a.discovery_s);
            let stop = super::stop_flag()?;
            let r = t2grid::ros::replay::replay(&ctx, &contents, a.rate, a.clock, &a.topics, discovery, stop)?;
            println!(
                "replayed {} messages: {:.3} s of bag in {:.3} s on domain {} (at most {:.1} ms behind the recorded spacing)",
                r.messages,
                r.bag_s,
                r.wall_s,
                t2grid::ros::domain_id_from_env(),
                r.max_late_s * 1e3
            );
            Ok(())
        }
        BagCommand::Recover(a) => {
            let Some(r) = reader::recover(&a.dir).with_context(|| format!("recovering {}", a.dir.display()))? else {
                println!("{}: the bag is whole and every CRC holds; nothing to recover", a.dir.display());
                return Ok(());
            };
            if let Some(why) = &r.truncated {
                println!("{}: the recording ended early: {why}", a.dir.display());
            }
            for d in &r.damage {
                println!("{}: left out, damaged: {d}", a.dir.display());
            }
            println!(
                "rebuilt with {} messages on {} topics; metadata.yaml rewritten; the original kept as {}",
                r.messages,
                r.metadata.topics.len(),
                r.original.display()
            );
            Ok(())
        }
    }
}

fn seconds(ns: u64) -> String {
    format!("{:.6} s", ns as f64 * 1e-9)
}

/// The longest wait for a replay's subscribers [s].
const MAX_DISCOVERY_S: f64 = 600.0;

fn info(a: &InfoArgs) -> Result<()> {
    let dir = a.dir.as_path();
    let c = a.damaged.read(dir)?;
    let size = std::fs::metadata(&c.file).map(|m| m.len()).unwrap_or(0);
    let (start, end) = c.messages.iter().fold((u64::MAX, 0), |(a, b), m| (a.min(m.log_time_ns), b.max(m.log_time_ns)));
    let start = if c.messages.is_empty() { 0 } else { start };
    println!("Files:             {}", c.file.file_name().map_or(String::new(), |f| f.to_string_lossy().into_owned()));
    println!("Bag size:          {:.1} MiB", size as f64 / (1024.0 * 1024.0));
    println!("Storage id:        mcap");
    println!("Duration:          {}", seconds(end - start));
    println!("Start:             {} (simulation time)", seconds(start));
    println!("End:               {}", seconds(end));
    println!("Messages:          {}", c.messages.len());
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for m in &c.messages {
        *counts.entry(m.topic.as_str()).or_default() += 1;
    }
    for (i, (topic, ty)) in c.topics.iter().enumerate() {
        let head = if i == 0 { "Topic information: " } else { "                   " };
        println!(
            "{head}Topic: {topic} | Type: {ty} | Count: {} | Serialization Format: cdr",
            counts.get(topic.as_str()).copied().unwrap_or(0)
        );
    }
    if let Some(why) = &c.truncated {
        println!("Warning: the bag is not closed ({why}); `t2grid bag recover {}` rebuilds it", dir.display());
    }
    if a.check {
        let (data, summary) = c.crcs_verified;
        let said = |checked: bool| if checked { "verified" } else { "not set by the writer" };
        println!(
            "Check:             {} intact chunks, every chunk CRC verified; data section CRC {}; summary CRC {}",
            c.chunks.len(),
            said(data),
            said(summary)
        );
        if !c.damage.is_empty() {
            println!("                   {} damaged parts skipped (above)", c.damage.len());
            anyhow::bail!(
                "{}: damaged; `t2grid bag recover {}` rebuilds it from its intact chunks",
                dir.display(),
                dir.display()
            );
        }
    }
    Ok(())
}

fn export(dir: &Path, out: &Path, damaged: &Damaged) -> Result<()> {
    let c = damaged.read(dir)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    for (topic, ty) in &c.topics {
        let mut rows = Vec::new();
        let mut columns: Vec<String> = Vec::new();
        for m in c.messages.iter().filter(|m| m.topic == *topic) {
            let fields =
                cdr::decode(ty, &m.data).map_err(|e| anyhow::anyhow!("{topic} at {}: {e}", seconds(m.log_time_ns)))?;
            for (k, _) in &fields {
                if !columns.contains(k) {
                    columns.push(k.clone());
                }
            }
            rows.push((m.log_time_ns, fields));
        }
        let name = topic.trim_start_matches('/').replace('/', "__");
        let path = out.join(format!("{name}.csv"));
        let mut w = std::io::BufWriter::new(
            std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?,
        );
        writeln!(w, "log_time_s,{}", columns.join(","))?;
        for (t, fields) in rows {
            let map: BTreeMap<&str, String> =
                fields.iter().map(|(k, v)| (k.as_str(), csv_field(&v.to_string()))).collect();
            let line: Vec<String> = columns.iter().map(|c| map.get(c.as_str()).cloned().unwrap_or_default()).collect();
            writeln!(w, "{},{}", t as f64 * 1e-9, line.join(","))?;
        }
        w.flush().with_context(|| format!("writing {}", path.display()))?;
    }
    println!("wrote {} CSV files into {}", c.topics.len(), out.display());
    Ok(())
}

/// Quote a CSV field when it needs it.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
