//! Reading bags back: every message in file order, every CRC verified (src/bag/scan.rs),
//! leniently for a bag whose recorder was killed (it reads up to the last complete chunk), and
//! [`recover`], which rebuilds a damaged or unclosed bag from its intact chunks beside the
//! original: summary, statistics, indexes and metadata.yaml.

use super::scan::{self, ChunkInfo, Damage, Mode};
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
    /// `Some(reason)` when the file is truncated after the last message read.
    pub truncated: Option<String>,
    /// What was damaged and skipped (only when read with [`Mode::SkipDamaged`]).
    pub damage: Vec<Damage>,
    /// The intact chunks read.
    pub chunks: Vec<ChunkInfo>,
    /// The data section's and the summary's CRCs were set and verified.
    pub crcs_verified: (bool, bool),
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

/// Read every message of bag directory `dir` (or of an `.mcap` file), every CRC verified: a
/// damaged chunk is an error naming it (see [`read_with`] to read past it).
pub fn read(dir: &Path) -> Result<Contents, BagError> {
    read_with(dir, Mode::Strict)
}

/// [`read`], a damaged chunk an error or skipped as `mode` says.
pub fn read_with(dir: &Path, mode: Mode) -> Result<Contents, BagError> {
    let file = if dir.is_dir() { mcap_file(dir)? } else { dir.to_path_buf() };
    let bytes = std::fs::read(&file).map_err(|e| BagError::io(&file, e))?;
    let found = scan::scan(&bytes, &file, mode)?;
    let channel = |id: u16| found.channels.iter().find(|c| c.id == id);
    let topics = found.channels.iter().map(|c| (c.topic.clone(), c.schema_name.clone())).collect();
    let messages = found
        .messages
        .into_iter()
        .filter_map(|m| {
            let c = channel(m.channel)?;
            Some(Recorded {
                topic: c.topic.clone(),
                type_name: c.schema_name.clone(),
                log_time_ns: m.log_time_ns,
                data: m.data,
            })
        })
        .collect();
    Ok(Contents {
        file,
        topics,
        messages,
        truncated: found.truncated,
        damage: found.damage,
        chunks: found.chunks,
        crcs_verified: (found.data_crc_checked, found.summary_crc_checked),
    })
}

/// What [`recover`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recovery {
    /// Messages kept.
    pub messages: u64,
    /// Why the original file ended early (None: it did not).
    pub truncated: Option<String>,
    /// What was damaged and left out.
    pub damage: Vec<Damage>,
    /// Where the original MCAP file was kept.
    pub original: PathBuf,
    /// The rebuilt metadata.
    pub metadata: Metadata,
}

/// Rebuild bag `dir` from what its MCAP file holds intact: a new MCAP with summary and indexes
/// takes the original's name and metadata.yaml is rewritten; the original file is kept beside
/// it as `NAME.mcap.orig` (metadata.yaml as `metadata.yaml.orig`). Damaged chunks are left out,
/// never given fresh CRCs; the scan resumes at the next intact chunk. `Ok(None)` when the bag
/// is whole and every CRC holds: nothing is touched. On failure nothing is changed.
pub fn recover(dir: &Path) -> Result<Option<Recovery>, BagError> {
    let contents = read_with(dir, Mode::SkipDamaged)?;
    if contents.truncated.is_none() && contents.damage.is_empty() {
        return Ok(None);
    }
    let name = contents.file.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    let original = contents.file.with_file_name(format!("{}.orig", name.to_string_lossy()));
    let metadata_file = dir.join("metadata.yaml");
    let metadata_backup = dir.join("metadata.yaml.orig");
    for backup in [&original, &metadata_backup] {
        if backup.exists() {
            return Err(BagError::BackupExists(backup.clone()));
        }
    }
    let tmp = dir.join(".recovering");
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(|e| BagError::io(&tmp, e))?;
    }
    let built = (|| {
        let mut w = BagWriter::create(&tmp)?;
        let mut ids = Vec::new();
        for (topic, ty) in &contents.topics {
            ids.push((topic.clone(), w.add_topic(topic, ty)?));
        }
        for m in &contents.messages {
            let id = ids.iter().find(|(t, _)| *t == m.topic).map(|(_, id)| *id).ok_or(BagError::UnknownTopic)?;
            w.write_cdr(id, m.log_time_ns, &m.data)?;
        }
        let metadata = w.finish()?;
        Ok::<_, BagError>((metadata, super::reader::mcap_file(&tmp)?))
    })();
    let (mut metadata, rebuilt) = match built {
        Ok(b) => b,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
    };
    std::fs::rename(&contents.file, &original).map_err(|e| BagError::io(&contents.file, e))?;
    if let Err(e) = std::fs::rename(&rebuilt, &contents.file) {
        let _ = std::fs::rename(&original, &contents.file);
        let _ = std::fs::remove_dir_all(&tmp);
        return Err(BagError::io(&contents.file, e));
    }
    std::fs::remove_dir_all(&tmp).map_err(|e| BagError::io(&tmp, e))?;
    if metadata_file.exists() {
        std::fs::rename(&metadata_file, &metadata_backup).map_err(|e| BagError::io(&metadata_file, e))?;
    }
    let file_name = name.to_string_lossy().into_owned();
    for f in &mut metadata.files {
        f.0 = file_name.clone();
    }
    metadata.write(dir)?;
    Ok(Some(Recovery {
        messages: contents.messages.len() as u64,
        truncated: contents.truncated,
        damage: contents.damage,
        original,
        metadata,
    }))
}
