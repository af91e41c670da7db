//! The one writer of rosbag2 bag directories: `metadata.yaml` (version 8) beside one MCAP file
//! (profile `ros2`, `ros2msg` schemas with their dependencies, `cdr` channels, 768 KiB chunks,
//! statistics and message indexes - rosbag2's defaults; ../ROS2.md), written by [`McapFile`].
//! The chunk in progress goes to disk about every second (the clock is read every 64 messages),
//! so a killed recorder leaves a bag readable up to its last written chunk (`t2grid bag
//! recover` then rebuilds the summary and metadata.yaml).

use super::cdr_serializer;
use super::mcap_file::McapFile;
use super::metadata::{Metadata, TopicMetadata};
use super::schemas::schema_text;
use super::BagError;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// rosbag2's default chunk size.
pub const CHUNK_BYTES: u64 = 768 * 1024;

/// A topic of a bag being written (its MCAP channel id).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopicId(u16);

#[derive(Debug)]
struct Topic {
    name: String,
    type_name: String,
}

/// A bag being written. Dropping it without [`BagWriter::finish`] leaves a recoverable bag.
pub struct BagWriter {
    dir: PathBuf,
    file_name: String,
    mcap: Option<McapFile>,
    schemas: BTreeMap<String, u16>,
    /// In channel id order (id = index + 1).
    topics: Vec<Topic>,
    buffer: Vec<u8>,
    written: u64,
    last_flush: Instant,
}

/// The CDR bytes of `msg` with the little-endian encapsulation header, into `out` (cleared).
pub fn serialize_into<M: Serialize>(msg: &M, out: &mut Vec<u8>) -> Result<(), BagError> {
    out.clear();
    append_cdr(msg, out)
}

/// The CDR bytes of `msg` with the little-endian encapsulation header, appended to `out`
/// (left as it was on an error).
pub(crate) fn append_cdr<M: Serialize>(msg: &M, out: &mut Vec<u8>) -> Result<(), BagError> {
    let start = out.len();
    out.extend_from_slice(&[0, 1, 0, 0]);
    cdr_serializer::append(msg, out, start + 4).map_err(|e| {
        out.truncate(start);
        BagError::Serialize(e.to_string())
    })
}

impl BagWriter {
    /// Create the bag directory `dir` (it must not exist: a bag is never overwritten).
    pub fn create(dir: &Path) -> Result<Self, BagError> {
        if dir.exists() {
            return Err(BagError::Exists(dir.to_path_buf()));
        }
        std::fs::create_dir_all(dir).map_err(|e| BagError::io(dir, e))?;
        let stem = dir.file_name().map_or("bag".into(), |s| s.to_string_lossy().into_owned());
        let file_name = format!("{stem}_0.mcap");
        let path = dir.join(&file_name);
        let file = File::create(&path).map_err(|e| BagError::io(&path, e))?;
        let library = concat!("t2grid ", env!("CARGO_PKG_VERSION"));
        let mcap = McapFile::create(file, "ros2", library, CHUNK_BYTES as usize).map_err(|e| BagError::io(&path, e))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            file_name,
            mcap: Some(mcap),
            schemas: BTreeMap::new(),
            topics: Vec::new(),
            buffer: Vec::with_capacity(512),
            written: 0,
            last_flush: Instant::now(),
        })
    }

    /// The bag directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn path(&self) -> PathBuf {
        self.dir.join(&self.file_name)
    }

    fn mcap(&mut self) -> &mut McapFile {
        self.mcap.as_mut().expect("the MCAP file lives until finish")
    }

    /// Add (or find) topic `name` of type `pkg/msg/Type`.
    pub fn add_topic(&mut self, name: &str, type_name: &str) -> Result<TopicId, BagError> {
        if let Some(i) = self.topics.iter().position(|t| t.name == name) {
            let t = &self.topics[i];
            if t.type_name != type_name {
                return Err(BagError::TypeMismatch {
                    topic: name.into(),
                    recorded: t.type_name.clone(),
                    new: type_name.into(),
                });
            }
            return Ok(TopicId(i as u16 + 1));
        }
        let schema = match self.schemas.get(type_name) {
            Some(id) => *id,
            None => {
                let text = schema_text(type_name).ok_or_else(|| BagError::UnknownType(type_name.into()))?;
                let id = self.mcap().add_schema(type_name, "ros2msg", text.as_bytes());
                self.schemas.insert(type_name.into(), id);
                id
            }
        };
        let metadata = [("offered_qos_profiles", ""), ("topic_type_hash", "")];
        let channel = self.mcap().add_channel(schema, name, "cdr", &metadata);
        self.topics.push(Topic { name: name.into(), type_name: type_name.into() });
        Ok(TopicId(channel))
    }

    /// Write one CDR message (encapsulation header included) logged at `log_time_ns`.
    pub fn write_cdr(&mut self, topic: TopicId, log_time_ns: u64, cdr: &[u8]) -> Result<(), BagError> {
        if topic.0 == 0 || usize::from(topic.0) > self.topics.len() {
            return Err(BagError::UnknownTopic);
        }
        let Self { mcap, dir, file_name, .. } = self;
        let mcap = mcap.as_mut().expect("the MCAP file lives until finish");
        let failed = |e| BagError::io(&dir.join(&*file_name), e);
        mcap.write_message(topic.0, log_time_ns, cdr).map_err(failed)?;
        // Reading the clock costs as much as writing a small message: look every 64 messages.
        self.written += 1;
        if self.written.is_multiple_of(64) && self.last_flush.elapsed() > Duration::from_secs(1) {
            mcap.finish_chunk().map_err(failed)?;
            self.last_flush = Instant::now();
        }
        Ok(())
    }

    /// Serialize `msg` and write it.
    pub fn write<M: Serialize>(&mut self, topic: TopicId, log_time_ns: u64, msg: &M) -> Result<(), BagError> {
        let mut buffer = std::mem::take(&mut self.buffer);
        let result = serialize_into(msg, &mut buffer).and_then(|()| self.write_cdr(topic, log_time_ns, &buffer));
        self.buffer = buffer;
        result
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.mcap.as_ref().map_or(0, |m| m.channel_counts().iter().sum())
    }

    /// Close the MCAP (summary, statistics, indexes) and write metadata.yaml.
    pub fn finish(mut self) -> Result<Metadata, BagError> {
        self.close()
    }

    fn close(&mut self) -> Result<Metadata, BagError> {
        let path = self.path();
        let Some(mut mcap) = self.mcap.take() else {
            return Err(BagError::NotABag { path, message: "closed twice".into() });
        };
        let (start, end) = mcap.bounds_ns().unwrap_or((0, 0));
        let counts = mcap.channel_counts();
        let metadata = Metadata {
            files: vec![(self.file_name.clone(), start, end - start, counts.iter().sum())],
            starting_time_ns: start,
            duration_ns: end - start,
            topics: self
                .topics
                .iter()
                .zip(counts)
                .map(|(t, &count)| TopicMetadata { name: t.name.clone(), type_name: t.type_name.clone(), count })
                .collect(),
        };
        // rosbag2 keeps a copy of metadata.yaml inside the MCAP too.
        let yaml = metadata.to_yaml();
        let failed = |e| BagError::io(&path, e);
        mcap.write_metadata("rosbag2", &[("serialized_metadata", &yaml)]).map_err(failed)?;
        mcap.finish().map_err(failed)?;
        metadata.write(&self.dir)?;
        Ok(metadata)
    }
}

impl Drop for BagWriter {
    /// A bag dropped on an error path is still closed properly.
    fn drop(&mut self) {
        if self.mcap.is_some() {
            let _ = self.close();
        }
    }
}
