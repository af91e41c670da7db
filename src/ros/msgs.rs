//! Rust mirrors of `msg/*.msg`, field for field in `.msg` order (the CDR layout follows the field
//! order), with the ROS type names they travel under.

use ros2_client::Message;
use serde::{Deserialize, Serialize};

/// builtin_interfaces/msg/Time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}

impl Time {
    /// From seconds (simulation time).
    pub fn from_secs(t_s: f64) -> Self {
        let sec = t_s.floor();
        Self { sec: sec as i32, nanosec: ((t_s - sec) * 1e9).round().min(999_999_999.0) as u32 }
    }
}

/// std_msgs/msg/Header.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    /// Stamp (simulation time).
    pub stamp: Time,
    /// Frame id.
    pub frame_id: String,
}

/// t2grid_msgs/msg/ErrorSignals: plant to controller, every control period.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ErrorSignals {
    /// Stamp = simulation time of the sample.
    pub header: Header,
    /// Sample number k.
    pub seq: u64,
    /// d-axis error [pu].
    pub d: f64,
    /// q-axis error [pu].
    pub q: f64,
}
impl Message for ErrorSignals {}

/// t2grid_msgs/msg/VoltageCommand: controller to plant, answering ErrorSignals `seq`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct VoltageCommand {
    /// Stamp of the answered sample.
    pub header: Header,
    /// The answered sample number.
    pub seq: u64,
    /// d-axis command [pu].
    pub d: f64,
    /// q-axis command [pu].
    pub q: f64,
}
impl Message for VoltageCommand {}

/// The (package, type) names of the messages, as DDS type names are built from them.
pub mod type_names {
    /// ErrorSignals.
    pub const ERROR_SIGNALS: (&str, &str) = ("t2grid_msgs", "ErrorSignals");
    /// VoltageCommand.
    pub const VOLTAGE_COMMAND: (&str, &str) = ("t2grid_msgs", "VoltageCommand");
}
