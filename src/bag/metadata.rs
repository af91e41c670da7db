//! `metadata.yaml` of a rosbag2 bag, version 8 (Humble cannot read version 9's list form of
//! `offered_qos_profiles`; Jazzy rejects a file missing any of these keys - ../ROS2.md).

use super::BagError;
use std::fmt::Write as _;
use std::path::Path;

/// One topic's line in the metadata.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicMetadata {
    /// Topic name.
    pub name: String,
    /// `pkg/msg/Type`.
    pub type_name: String,
    /// Messages recorded.
    pub count: u64,
}

/// What metadata.yaml says about a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Metadata {
    /// `(relative path, start ns, duration ns, messages)` per file.
    pub files: Vec<(String, u64, u64, u64)>,
    /// First log time [ns].
    pub starting_time_ns: u64,
    /// Last minus first log time [ns].
    pub duration_ns: u64,
    /// Every topic.
    pub topics: Vec<TopicMetadata>,
}

impl Metadata {
    /// Messages in the bag.
    pub fn message_count(&self) -> u64 {
        self.topics.iter().map(|t| t.count).sum()
    }

    /// The YAML text.
    pub fn to_yaml(&self) -> String {
        let mut y = String::new();
        let w = &mut y;
        let _ = writeln!(w, "rosbag2_bagfile_information:");
        let _ = writeln!(w, "  version: 8");
        let _ = writeln!(w, "  storage_identifier: mcap");
        let _ = writeln!(w, "  duration:\n    nanoseconds: {}", self.duration_ns);
        let _ = writeln!(w, "  starting_time:\n    nanoseconds_since_epoch: {}", self.starting_time_ns);
        let _ = writeln!(w, "  message_count: {}", self.message_count());
        let _ = writeln!(w, "  topics_with_message_count:");
        for t in &self.topics {
            let _ = writeln!(w, "    - topic_metadata:");
            let _ = writeln!(w, "        name: {}", t.name);
            let _ = writeln!(w, "        type: {}", t.type_name);
            let _ = writeln!(w, "        serialization_format: cdr");
            let _ = writeln!(w, "        offered_qos_profiles: \"\"");
            let _ = writeln!(w, "        type_description_hash: \"\"");
            let _ = writeln!(w, "      message_count: {}", t.count);
        }
        let _ = writeln!(w, "  compression_format: \"\"");
        let _ = writeln!(w, "  compression_mode: \"\"");
        let _ = writeln!(w, "  relative_file_paths:");
        for (path, ..) in &self.files {
            let _ = writeln!(w, "    - {path}");
        }
        let _ = writeln!(w, "  files:");
        for (path, start, duration, count) in &self.files {
            let _ = writeln!(w, "    - path: {path}");
            let _ = writeln!(w, "      starting_time:\n        nanoseconds_since_epoch: {start}");
            let _ = writeln!(w, "      duration:\n        nanoseconds: {duration}");
            let _ = writeln!(w, "      message_count: {count}");
        }
        let _ = writeln!(w, "  custom_data: ~");
        let _ = writeln!(w, "  ros_distro: kilted");
        y
    }

    /// Write `dir/metadata.yaml`.
    pub fn write(&self, dir: &Path) -> Result<(), BagError> {
        let path = dir.join("metadata.yaml");
        std::fs::write(&path, self.to_yaml()).map_err(|e| BagError::io(&path, e))
    }
}
