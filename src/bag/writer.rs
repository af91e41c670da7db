//! The one writer of rosbag2 bag directories: `metadata.yaml` (version 8) beside one MCAP file
//! (profile `ros2`, `ros2msg` schemas with their dependencies, `cdr` channels, 768 KiB chunks,
//! statistics and message indexes - rosbag2's defaults; ../ROS2.md). The chunk in progress is
//! flushed to disk about every second (the clock is read every 64 messages), so a killed
//! recorder leaves a bag readable up to its last written chunk (`t2grid bag recover` then rebuilds the summary and metadata.yaml).

use super::metadata::{Metadata, TopicMetadata};
use super::schemas::schema_text;
use super::BagError;
use byteorder::LittleEndian;
use ros2_client::dds::rustdds::cdr_encoding;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// rosbag2's default chunk size.
pub const CHUNK_BYTES: u64 = 768 * 1024;

/// A topic of a bag being written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopicId(u16);

#[derive(Debug)]
struct Topic {
    name: String,
    type_name: String,
    channel: u16,
    count: u64,
}

/// A bag being written. Dropping it without [`BagWriter::finish`] leaves a recoverable bag.
pub struct BagWriter {
    dir: PathBuf,
    file_name: String,
    mcap: Option<mcap::Writer<BufWriter<File>>>,
    schemas: BTreeMap<String, u16>,
    topics: Vec<Topic>,
    bounds_ns: Option<(u64, u64)>,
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
    cdr_encoding::to_writer::<_, LittleEndian, _>(&mut *out, msg).map_err(|e| {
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
        let options = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("t2grid ", env!("CARGO_PKG_VERSION")))
            .compression(None)
            .chunk_size(Some(CHUNK_BYTES));
        let mcap = options.create(BufWriter::new(file)).map_err(|e| BagError::mcap(&path, e))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            file_name,
            mcap: Some(mcap),
            schemas: BTreeMap::new(),
            topics: Vec::new(),
            bounds_ns: None,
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

    fn mcap(&mut self) -> &mut mcap::Writer<BufWriter<File>> {
        self.mcap.as_mut().expect("the MCAP writer lives until finish")
    }

    /// Add (or find) topic `name` of type `pkg/msg/Type`.
    pub fn add_topic(&mut self, name: &str, type_name: &str) -> Result<TopicId, BagError> {
        if let Some(t) = self.topics.iter().find(|t| t.name == name) {
            if t.type_name != type_name {
                return Err(BagError::TypeMismatch {
                    topic: name.into(),
                    recorded: t.type_name.clone(),
                    new: type_name.into(),
                });
            }
            return Ok(TopicId(t.channel));
        }
        let path = self.path();
        let schema = match self.schemas.get(type_name) {
            Some(id) => *id,
            None => {
                let text = schema_text(type_name).ok_or_else(|| BagError::UnknownType(type_name.into()))?;
                let id = self
                    .mcap()
                    .add_schema(type_name, "ros2msg", text.as_bytes())
                    .map_err(|e| BagError::mcap(&path, e))?;
                self.schemas.insert(type_name.into(), id);
                id
            }
        };
        let metadata = BTreeMap::from([
            ("offered_qos_profiles".to_string(), String::new()),
            ("topic_type_hash".to_string(), String::new()),
        ]);
        let channel = self.mcap().add_channel(schema, name, "cdr", &metadata).map_err(|e| BagError::mcap(&path, e))?;
        self.topics.push(Topic { name: name.into(), type_name: type_name.into(), channel, count: 0 });
        Ok(TopicId(channel))
    }

    /// Write one CDR message (encapsulation header included) logged at `log_time_ns`.
    pub fn write_cdr(&mut self, topic: TopicId, log_time_ns: u64, cdr: &[u8]) -> Result<(), BagError> {
        let t = self.topics.iter_mut().find(|t| t.channel == topic.0).ok_or(BagError::UnknownTopic)?;
        t.count += 1;
        let header = mcap::records::MessageHeader {
            channel_id: topic.0,
            sequence: t.count as u32,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        self.bounds_ns = Some(match self.bounds_ns {
            None => (log_time_ns, log_time_ns),
            Some((a, b)) => (a.min(log_time_ns), b.max(log_time_ns)),
        });
        let Self { mcap, dir, file_name, .. } = self;
        let mcap = mcap.as_mut().expect("the MCAP writer lives until finish");
        let failed = |e| BagError::mcap(&dir.join(&*file_name), e);
        mcap.write_to_known_channel(&header, cdr).map_err(failed)?;
        // Reading the clock costs as much as writing a small message: look every 64 messages.
        self.written += 1;
        if self.written.is_multiple_of(64) && self.last_flush.elapsed() > Duration::from_secs(1) {
            mcap.flush().map_err(failed)?;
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
        self.topics.iter().map(|t| t.count).sum()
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
        let (start, end) = self.bounds_ns.unwrap_or((0, 0));
        let metadata = Metadata {
            files: vec![(self.file_name.clone(), start, end - start, self.message_count())],
            starting_time_ns: start,
            duration_ns: end - start,
            topics: self
                .topics
                .iter()
                .map(|t| TopicMetadata { name: t.name.clone(), type_name: t.type_name.clone(), count: t.count })
                .collect(),
        };
        // rosbag2 keeps a copy of metadata.yaml inside the MCAP too.
        let record = mcap::records::Metadata {
            name: "rosbag2".into(),
            metadata: BTreeMap::from([("serialized_metadata".to_string(), metadata.to_yaml())]),
        };
        mcap.write_metadata(&record).map_err(|e| BagError::mcap(&path, e))?;
        mcap.finish().map_err(|e| BagError::mcap(&path, e))?;
        drop(mcap);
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
