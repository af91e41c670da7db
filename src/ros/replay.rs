//! Replay (DESIGN.md §8): a bag's messages republished on their topics as stored (the CDR
//! bytes go out untouched, so any type replays, known to t2grid or not), with the recorded
//! spacing scaled by a rate, and optionally a `/clock` that follows the bag's log times, so
//! rclpy tools and other nodes see the run again.

use super::msgs::{type_names, Clock, Time};
use super::topics::{control_qos, latched_qos, telemetry_qos};
use crate::bag::reader::Contents;
use bytes::Bytes;
use ros2_client::dds::rustdds::dds::result::WriteError;
use ros2_client::dds::rustdds::no_key::DataWriter;
use ros2_client::dds::rustdds::{self, RepresentationIdentifier, TopicKind};
use ros2_client::dds::Context;
use ros2_client::QosProfile;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use thiserror::Error;

/// How long a replay waits on subscribers that acknowledge nothing before it gives up.
const STALL: Duration = Duration::from_secs(10);

/// Why a replay stopped.
#[derive(Debug, Error)]
pub enum ReplayError {
    /// The rate is not one a replay can follow.
    #[error("rate {}: expected a speed factor in [{min}, {max}]", crate::params::short(*.0), min = RATE_RANGE.0, max = RATE_RANGE.1)]
    Rate(f64),
    /// A publisher, topic or writer could not be created.
    #[error("cannot set up the replay's {what} on domain {domain_id}: {message}")]
    Setup {
        /// The domain id.
        domain_id: u16,
        /// What was being created.
        what: String,
        /// What the middleware reported.
        message: String,
    },
    /// The middleware refused a message.
    #[error("publishing {topic} at bag time {at_s:.6} s failed: {message}")]
    Publish {
        /// The topic.
        topic: String,
        /// The message's log time from the bag's start [s].
        at_s: f64,
        /// What the middleware reported.
        message: String,
    },
    /// Reliable subscribers stopped acknowledging, so the writer's window stayed full.
    #[error(
        "the subscribers of {topic} acknowledged nothing for {} s; the replay stopped at bag time {at_s:.6} s",
        STALL.as_secs()
    )]
    Stalled {
        /// The topic.
        topic: String,
        /// The message's log time from the bag's start [s].
        at_s: f64,
    },
}

/// A message's CDR bytes as stored (encapsulation header included).
#[derive(Debug, Clone)]
pub struct RawCdr(pub Vec<u8>);

/// Writes [`RawCdr`] as it is: the stored header says little-endian CDR.
pub struct RawAdapter;

impl rustdds::no_key::SerializerAdapter<RawCdr> for RawAdapter {
    type Error = std::io::Error;

    fn output_encoding() -> RepresentationIdentifier {
        RepresentationIdentifier::CDR_LE
    }

    fn to_bytes(value: &RawCdr) -> Result<Bytes, Self::Error> {
        Ok(Bytes::copy_from_slice(value.0.get(4..).unwrap_or(&[])))
    }
}

/// What a replay did.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayStats {
    /// Messages published.
    pub messages: u64,
    /// Wall time from the first message to the last [s].
    pub wall_s: f64,
    /// Bag time covered [s].
    pub bag_s: f64,
    /// Most a message went out after its due time [s]: how far slow subscribers, holding back
    /// the reliable writers, or the machine made the replay fall behind the recorded spacing.
    pub max_late_s: f64,
}

/// Publish `data`, stamped with its send time (a subscriber's source timestamp), waiting while
/// reliable subscribers hold the writer back (the replay falls behind rather than drop a
/// message), for at most [`STALL`].
fn publish(w: &DataWriter<RawCdr, RawAdapter>, topic: &str, at_s: f64, mut data: RawCdr) -> Result<(), ReplayError> {
    let since = Instant::now();
    loop {
        match w.write(data, Some(rustdds::Timestamp::now())) {
            Ok(()) => return Ok(()),
            Err(WriteError::WouldBlock { data: back }) if since.elapsed() < STALL => data = back,
            Err(WriteError::WouldBlock { .. }) => return Err(ReplayError::Stalled { topic: topic.to_string(), at_s }),
            Err(e) => return Err(ReplayError::Publish { topic: topic.to_string(), at_s, message: e.to_string() }),
        }
    }
}

/// The QoS a topic is published with (the run's own, DESIGN.md §3): latched for the breakers and
/// the timeline, the control loops' for every loop's errors and commands, /clock and the inputs.
fn qos_of(topic: &str) -> QosProfile {
    let loop_topic = topic.ends_with("/error") || topic.ends_with("/command");
    match topic {
        "/plant/breakers" | "/scenario/timeline" => latched_qos(),
        "/clock" | "/dfig/wind_speed" | "/pv/irradiance" => control_qos(),
        _ if loop_topic => control_qos(),
        _ => telemetry_qos(),
    }
}

/// ROS 2's DDS names: `rt/TOPIC` and `pkg::msg::dds_::Type_`.
fn dds_names(topic: &str, type_name: &str) -> (String, String) {
    let pkg = type_name.split('/').next().unwrap_or("");
    let ty = type_name.rsplit('/').next().unwrap_or("");
    (format!("rt{topic}"), format!("{pkg}::msg::dds_::{ty}_"))
}

/// The speed factors a replay takes: from a thousandth of the recorded pace to a million times it.
pub const RATE_RANGE: (f64, f64) = (1e-3, 1e6);

/// Republish `contents` (only `topics`, if given) on `ctx`, `rate` times as fast as recorded;
/// with `clock`, publish `/clock` at every new log time instead of the recorded one. Waits
/// `discovery` first so that subscribers can match.
pub fn replay(
    ctx: &Context,
    contents: &Contents,
    rate: f64,
    clock: bool,
    topics: &[String],
    discovery: Duration,
    stop: &AtomicBool,
) -> Result<ReplayStats, ReplayError> {
    if !(RATE_RANGE.0..=RATE_RANGE.1).contains(&rate) {
        return Err(ReplayError::Rate(rate));
    }
    let setup = |what: String, e: &dyn std::fmt::Debug| ReplayError::Setup {
        domain_id: ctx.domain_id(),
        what,
        message: format!("{e:?}"),
    };
    let dp = ctx.domain_participant();
    let wanted = |t: &str| (topics.is_empty() || topics.iter().any(|x| x == t)) && !(clock && t == "/clock");
    // A writer of `topic` with its run QoS (/clock's is the control loop's).
    let writer = |topic: &str, type_name: &str| -> Result<DataWriter<RawCdr, RawAdapter>, ReplayError> {
        let (name, dds_type) = dds_names(topic, type_name);
        let qos: rustdds::QosPolicies = qos_of(topic).into();
        let publisher = dp.create_publisher(&qos).map_err(|e| setup(format!("publisher for {topic}"), &e))?;
        let t =
            dp.create_topic(name, dds_type, &qos, TopicKind::NoKey).map_err(|e| setup(format!("topic {topic}"), &e))?;
        publisher.create_datawriter_no_key(&t, None).map_err(|e| setup(format!("writer for {topic}"), &e))
    };
    let writers = contents
        .topics
        .iter()
        .filter(|(t, _)| wanted(t))
        .map(|(topic, ty)| Ok((topic.clone(), writer(topic, ty)?)))
        .collect::<Result<Vec<_>, ReplayError>>()?;
    let clock_type = format!("{}/msg/{}", type_names::CLOCK.0, type_names::CLOCK.1);
    let clock_writer = if clock { Some(writer("/clock", &clock_type)?) } else { None };
    std::thread::sleep(discovery);
    let mut messages: Vec<&crate::bag::reader::Recorded> =
        contents.messages.iter().filter(|m| writers.iter().any(|(t, _)| *t == m.topic)).collect();
    messages.sort_by_key(|m| m.log_time_ns);
    let Some(first) = messages.first().map(|m| m.log_time_ns) else {
        return Ok(ReplayStats { messages: 0, wall_s: 0.0, bag_s: 0.0, max_late_s: 0.0 });
    };
    let start = Instant::now();
    let mut last_clock = None;
    let mut buffer = Vec::new();
    let mut n = 0;
    let mut max_late = Duration::ZERO;
    for m in &messages {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        let at_s = (m.log_time_ns - first) as f64 * 1e-9;
        let due = start + Duration::from_secs_f64(at_s / rate);
        while Instant::now() < due {
            let left = due - Instant::now();
            std::thread::sleep(left.min(Duration::from_millis(1)));
        }
        max_late = max_late.max(Instant::now() - due);
        if let (Some(w), true) = (&clock_writer, last_clock != Some(m.log_time_ns)) {
            let t =
                Time { sec: (m.log_time_ns / 1_000_000_000) as i32, nanosec: (m.log_time_ns % 1_000_000_000) as u32 };
            crate::bag::serialize_into(&Clock { clock: t }, &mut buffer).map_err(|e| ReplayError::Publish {
                topic: "/clock".into(),
                at_s,
                message: e.to_string(),
            })?;
            publish(w, "/clock", at_s, RawCdr(buffer.clone()))?;
            last_clock = Some(m.log_time_ns);
        }
        if let Some((_, w)) = writers.iter().find(|(t, _)| *t == m.topic) {
            publish(w, &m.topic, at_s, RawCdr(m.data.clone()))?;
            n += 1;
        }
    }
    let last = messages.last().map_or(first, |m| m.log_time_ns);
    // Let reliable writers deliver before they go.
    for (_, w) in &writers {
        let _ = w.wait_for_acknowledgments(Duration::from_millis(500));
    }
    Ok(ReplayStats {
        messages: n,
        wall_s: start.elapsed().as_secs_f64(),
        bag_s: (last - first) as f64 * 1e-9,
        max_late_s: max_late.as_secs_f64(),
    })
}
