//! rosbag2 bags (DESIGN.md §8): a directory with `metadata.yaml` and an MCAP file that
//! `ros2 bag`, rosbags, the mcap readers, Foxglove and PlotJuggler open. [`BagWriter`] is the one
//! writer (the `/recorder` node and `t2grid sim` both use it, on its own thread through
//! [`BackgroundWriter`]); [`reader`] reads bags back for
//! `t2grid bag info / export / replay / recover`. No DDS here: messages arrive as CDR bytes or
//! serde values.

mod background;
pub mod cdr;
mod cdr_serializer;
mod mcap_file;
pub mod metadata;
pub mod reader;
pub mod scan;
pub mod schemas;
mod writer;

pub use background::BackgroundWriter;
pub use metadata::{Metadata, TopicMetadata};
pub use writer::{serialize_into, BagWriter, TopicId, CHUNK_BYTES};

use std::path::{Path, PathBuf};
use thiserror::Error;

/// What went wrong with a bag.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum BagError {
    /// The bag directory exists already: bags are never overwritten.
    #[error("{0} exists already; a bag is never overwritten (choose another --bag directory)")]
    Exists(PathBuf),
    /// A file could not be read or written.
    #[error("{path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error (in the message, not as a source: a chain would print it twice).
        cause: std::io::Error,
    },
    /// The MCAP layer failed.
    #[error("{path}: MCAP: {message}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// What the mcap crate said.
        message: String,
    },
    /// Not a bag directory, or a malformed one.
    #[error("{path}: {message}")]
    NotABag {
        /// The directory or file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// No definition is known for a message type.
    #[error("no message definition for type {0}; known: the t2grid_msgs, std_msgs/Header, Float64, String, rosgraph_msgs/Clock, rcl_interfaces/ParameterEvent")]
    UnknownType(String),
    /// A topic was added twice with different types.
    #[error("topic {topic} is recorded as {recorded}, not {new}")]
    TypeMismatch {
        /// Topic.
        topic: String,
        /// Its type in the bag.
        recorded: String,
        /// The other type.
        new: String,
    },
    /// A message for a topic that was never added.
    #[error("a message for a topic that was not added to the bag")]
    UnknownTopic,
    /// A message could not be serialized.
    #[error("CDR serialization: {0}")]
    Serialize(String),
    /// The bag was closed already (a second close of a shared bag).
    #[error("the bag was closed already")]
    Closed,
    /// The MCAP file failed a check, or is not one t2grid reads.
    #[error(transparent)]
    Scan(#[from] scan::ScanError),
    /// `bag recover` would overwrite a backup of an earlier recovery.
    #[error("{0} exists already: an earlier recovery's backup is never overwritten (move it away first)")]
    BackupExists(PathBuf),
}

impl BagError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io { path: path.to_path_buf(), cause: source }
    }
}
