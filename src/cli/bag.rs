//! `t2grid bag info | export | recover`: bags read back (src/bag/reader.rs).

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use t2grid::bag::{cdr, reader};

#[derive(Debug, Subcommand)]
pub enum BagCommand {
    /// Topics, types, counts and duration of a bag (like `ros2 bag info`).
    Info(DirArg),
    /// One CSV per topic, fields flattened (`header.stamp.sec`, `names.0` ...).
    Export(ExportArgs),
    /// Republish a bag on its topics with the recorded spacing (over DDS, on ROS_DOMAIN_ID).
    Replay(ReplayArgs),
    /// Rebuild a bag whose recorder was killed: summary, indexes and metadata.yaml, from what
    /// its MCAP holds up to the last complete chunk.
    Recover(DirArg),
}

#[derive(Debug, Args)]
pub struct DirArg {
    /// The bag directory.
    dir: PathBuf,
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
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The bag directory.
    dir: PathBuf,
    /// Directory for the CSV files (created).
    #[arg(long)]
    csv: PathBuf,
}

pub fn run(c: BagCommand) -> Result<()> {
    match c {
        BagCommand::Info(a) => info(&a.dir),
        BagCommand::Export(a) => export(&a.dir, &a.csv),
        BagCommand::Replay(a) => {
            anyhow::ensure!(a.rate.is_finite() && a.rate > 0.0, "--rate {}: expected a positive factor", a.rate);
            anyhow::ensure!(a.discovery_s >= 0.0, "--discovery-s {}: expected seconds >= 0", a.discovery_s);
            let contents = reader::read(&a.dir).with_context(|| format!("reading {}", a.dir.display()))?;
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
            let r = reader::recover(&a.dir).with_context(|| format!("recovering {}", a.dir.display()))?;
            match &r.truncated {
                Some(why) => println!("{}: the recording ended early ({why})", a.dir.display()),
                None => println!("{}: the MCAP file was whole", a.dir.display()),
            }
            println!(
                "rebuilt with {} messages on {} topics; metadata.yaml rewritten",
                r.messages,
                r.metadata.topics.len()
            );
            Ok(())
        }
    }
}

fn seconds(ns: u64) -> String {
    format!("{:.6} s", ns as f64 * 1e-9)
}

fn info(dir: &Path) -> Result<()> {
    let c = reader::read(dir).with_context(|| format!("reading {}", dir.display()))?;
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
    Ok(())
}

fn export(dir: &Path, out: &Path) -> Result<()> {
    let c = reader::read(dir).with_context(|| format!("reading {}", dir.display()))?;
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
