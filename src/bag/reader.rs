//! Reading bags back: every message in file order, leniently for a bag whose recorder was
//! killed (it reads up to the last complete chunk), and [`recover`], which rewrites such a bag
//! whole: summary, statistics, indexes and metadata.yaml.

use super::{BagError, BagWriter, Metadata};
use std::path::{Path, PathBuf};

/// One recorded message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recorded {
    /// Topic name.
    pub topic: String,
    /// `pkg/msg/Type` (the channel's schema name).
    pub type_name: String,
    /// Log time [ns].
    pub log_time_ns: u64,
    /// CDR bytes, encapsulation header included.
    pub data: Vec<u8>,
}

/// A bag's messages, and whether the file ended early.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Contents {
    /// The MCAP file read.
    pub file: PathBuf,
    /// Every topic with its type, in channel order (topics without messages included).
    pub topics: Vec<(String, String)>,
    /// The messages in file order.
    pub messages: Vec<Recorded>,
    /// `Some(reason)` when the file is truncated or damaged after the last message read.
    pub truncated: Option<String>,
}

/// The MCAP file of bag directory `dir`.
pub fn mcap_file(dir: &Path) -> Result<PathBuf, BagError> {
    let not_a_bag = |message: String| BagError::NotABag { path: dir.to_path_buf(), message };
    let entries = std::fs::read_dir(dir).map_err(|e| BagError::io(dir, e))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    files.sort();
    match files.len() {
        1 => Ok(files.remove(0)),
        0 => Err(not_a_bag("no .mcap file: expected a rosbag2 directory (metadata.yaml + one .mcap)".into())),
        n => Err(not_a_bag(format!("{n} .mcap files; t2grid reads single-file bags"))),
    }
}

/// Read every message of bag directory `dir` (or of an `.mcap` file).
pub fn read(dir: &Path) -> Result<Contents, BagError> {
    let file = if dir.is_dir() { mcap_file(dir)? } else { dir.to_path_buf() };
    let bytes = std::fs::read(&file).map_err(|e| BagError::io(&file, e))?;
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(BagError::NotABag { path: file, message: "not an MCAP file (no magic bytes)".into() });
    }
    let mut topics = Vec::new();
    let mut messages = Vec::new();
    let mut truncated = None;
    let stream = mcap::MessageStream::new_with_options(&bytes, mcap::read::Options::IgnoreEndMagic.into())
        .map_err(|e| BagError::mcap(&file, e))?;
    for m in stream {
        match m {
            Ok(m) => {
                let type_name = m.channel.schema.as_ref().map_or(String::new(), |s| s.name.clone());
                if !topics.iter().any(|(t, _)| *t == m.channel.topic) {
                    topics.push((m.channel.topic.clone(), type_name.clone()));
                }
                messages.push(Recorded {
                    topic: m.channel.topic.clone(),
                    type_name,
                    log_time_ns: m.log_time,
                    data: m.data.into_owned(),
                });
            }
            Err(e) => {
                truncated = Some(e.to_string());
                break;
            }
        }
    }
    // Channels without messages only show in the summary (absent when truncated).
    if let Ok(Some(summary)) = mcap::Summary::read(&bytes) {
        for c in summary.channels.values() {
            if !topics.iter().any(|(t, _)| *t == c.topic) {
                let ty = c.schema.as_ref().map_or(String::new(), |s| s.name.clone());
                topics.push((c.topic.clone(), ty));
            }
        }
    } else if truncated.is_none() {
        truncated = Some("no summary section (the recorder did not close the bag)".into());
    }
    Ok(Contents { file, topics, messages, truncated })
}

/// What [`recover`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recovery {
    /// Messages kept.
    pub messages: u64,
    /// Why the original file ended (None: it was whole).
    pub truncated: Option<String>,
    /// The rebuilt metadata.
    pub metadata: Metadata,
}

/// Rebuild bag `dir` from what its MCAP file holds up to its last complete chunk: a new MCAP
/// with summary and indexes replaces it, and metadata.yaml is rewritten.
pub fn recover(dir: &Path) -> Result<Recovery, BagError> {
    let contents = read(dir)?;
    let name = contents.file.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    let tmp = dir.join(".recovering");
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(|e| BagError::io(&tmp, e))?;
    }
    let mut w = BagWriter::create(&tmp)?;
    let mut ids = Vec::new();
    for (topic, ty) in &contents.topics {
        ids.push((topic.clone(), w.add_topic(topic, ty)?));
    }
    for m in &contents.messages {
        let id = ids.iter().find(|(t, _)| *t == m.topic).map(|(_, id)| *id).ok_or(BagError::UnknownTopic)?;
        w.write_cdr(id, m.log_time_ns, &m.data)?;
    }
    let mut metadata = w.finish()?;
    let rebuilt = super::reader::mcap_file(&tmp)?;
    std::fs::rename(&rebuilt, &contents.file).map_err(|e| BagError::io(&contents.file, e))?;
    std::fs::remove_dir_all(&tmp).map_err(|e| BagError::io(&tmp, e))?;
    let file_name = name.to_string_lossy().into_owned();
    for f in &mut metadata.files {
        f.0 = file_name.clone();
    }
    metadata.write(dir)?;
    Ok(Recovery { messages: contents.messages.len() as u64, truncated: contents.truncated, metadata })
}
