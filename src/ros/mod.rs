//! ROS 2 side of t2grid (ros2-client over RustDDS): the message types of `msg/` and the DDS
//! participant that honours `ROS_DOMAIN_ID` and `ROS_AUTOMATIC_DISCOVERY_RANGE`.
//! The nodes are plain Rust values ([`controller_node::ControllerNode`], [`plant_node::PlantNode`],
//! [`scenario_node::ScenarioNode`]);
//! the CLI starts them, in one process or one per process.

pub mod controller_node;
pub mod lockstep;
pub mod msgs;
pub mod naming;
pub mod params;
pub mod plant_node;
pub mod record;
pub mod recorder_node;
pub mod replay;
pub mod scenario_node;
pub mod telemetry;
pub mod topics;

/// A node's background tasks.
pub mod spin {
    use ros2_client::builtin_topics::ros_discovery;
    use ros2_client::dds::rustdds::{no_key::DataWriter, CDRSerializerAdapter, TopicKind};
    use ros2_client::dds::{Context, Node};
    use ros2_client::entities_info::ParticipantEntitiesInfo;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    use std::time::{Duration, Instant};

    /// Run `node`'s spinner (parameter services, /clock for sim time, graph bookkeeping) on a
    /// thread of its own, and beside it re-announce `ctx`'s nodes on `ros_discovery_info`. The
    /// spinner ends when the node is dropped, the announcer with it.
    ///
    /// ros2-client announces a participant's nodes once, when a node is made; a peer whose
    /// reader matches during that write can miss the one sample for good (seen with rclpy's
    /// Fast DDS started before t2grid: `ros2 node list` then lacks a t2grid node for the whole
    /// run). So the announcement is repeated, every second for ten seconds, then every ten, as
    /// a peer's graph takes the latest list of each participant.
    pub fn start(ctx: &Context, node: &mut Node) -> Result<(), String> {
        let spinner = node.spinner().map_err(|e| format!("starting the spinner: {e:?}"))?;
        let announcer = Announcer::new(ctx)?;
        let done = Arc::new(AtomicBool::new(false));
        let spun = Arc::clone(&done);
        let name = node.fully_qualified_name();
        std::thread::Builder::new()
            .name(format!("spin {name}"))
            .spawn(move || {
                let _ = futures::executor::block_on(spinner.spin());
                spun.store(true, Ordering::Release);
            })
            .map_err(|e| format!("starting the spinner thread: {e}"))?;
        std::thread::Builder::new()
            .name(format!("announce {name}"))
            .spawn(move || announcer.run(&done))
            .map_err(|e| format!("starting the announcer thread: {e}"))?;
        Ok(())
    }

    /// A second writer of the participant's `ros_discovery_info`.
    struct Announcer {
        ctx: Context,
        writer: DataWriter<ParticipantEntitiesInfo, CDRSerializerAdapter<ParticipantEntitiesInfo>>,
    }

    impl Announcer {
        fn new(ctx: &Context) -> Result<Self, String> {
            let participant = ctx.domain_participant();
            let err = |e: &dyn std::fmt::Debug| format!("the ros_discovery_info announcer: {e:?}");
            let q = &ros_discovery::QOS_PUB;
            let (name, ty) = (ros_discovery::TOPIC_NAME.to_string(), ros_discovery::TYPE_NAME.to_string());
            let topic = participant.create_topic(name, ty, q, TopicKind::NoKey).map_err(|e| err(&e))?;
            let publisher = participant.create_publisher(q).map_err(|e| err(&e))?;
            let writer = publisher.create_datawriter_no_key(&topic, None).map_err(|e| err(&e))?;
            Ok(Self { ctx: ctx.clone(), writer })
        }

        /// Announce on the schedule of [`start`] until `done`.
        fn run(&self, done: &AtomicBool) {
            let started = Instant::now();
            let mut next = started + Duration::from_secs(1);
            while !done.load(Ordering::Acquire) {
                std::thread::sleep(Duration::from_millis(100));
                let now = Instant::now();
                if now >= next {
                    let _ = self.writer.write(self.ctx.participant_entities_info(), None);
                    let every = if now - started < Duration::from_secs(10) { 1 } else { 10 };
                    next = now + Duration::from_secs(every);
                }
            }
        }
    }
}

use ros2_client::dds::rustdds::{DomainParticipant, DomainParticipantBuilder};
use ros2_client::dds::Context;
use std::net::{IpAddr, Ipv4Addr};
use thiserror::Error;

/// A DDS participant or ROS 2 context could not be created.
#[derive(Debug, Error)]
#[error("cannot create the DDS participant on domain {domain_id}: {message}")]
pub struct RosError {
    /// The domain id.
    pub domain_id: u16,
    /// What the middleware reported.
    pub message: String,
}

/// The domain id from `ROS_DOMAIN_ID` (0 when unset or invalid, as ROS 2 does).
pub fn domain_id_from_env() -> u16 {
    std::env::var("ROS_DOMAIN_ID").ok().and_then(|v| v.trim().parse().ok()).filter(|d| *d <= 232).unwrap_or(0)
}

/// True when `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`: all traffic stays on loopback.
pub fn localhost_only() -> bool {
    std::env::var("ROS_AUTOMATIC_DISCOVERY_RANGE").is_ok_and(|v| v.eq_ignore_ascii_case("LOCALHOST"))
}

/// A participant on `domain_id`: loopback-only when `localhost` (discovery still works between
/// processes of the machine, by loopback unicast to the well-known ports; ../ROS2.md).
pub fn participant(domain_id: u16, localhost: bool) -> Result<DomainParticipant, RosError> {
    let mut b = DomainParticipantBuilder::new(domain_id);
    if localhost {
        b = b.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]);
    }
    b.build().map_err(|e| RosError { domain_id, message: e.to_string() })
}

/// How long a new participant announces itself before its first endpoint exists.
///
/// A peer drops the endpoint announcements (SEDP) of a participant it has not discovered yet, and
/// rustdds resends them when the peer asks. Fast DDS (rclpy) acknowledges those resent samples
/// but, in about 1 run in 5 of `t2grid run` started beside a running rclpy on a 2-core VM, never
/// matches the endpoints they describe: topics that never arrive, services never available
/// (seen in loopback captures). With this wait the participant's SPDP reaches the peers first
/// and every endpoint is announced to a peer that knows it. Measured: 6 of 30 probe runs lost
/// an endpoint without a wait, 0 of 30 with 400 ms; the rclpy live-run test then passed 8 of 8
/// runs with this 500 ms, against 4 of 7 without.
pub const ANNOUNCE_BEFORE_ENDPOINTS: std::time::Duration = std::time::Duration::from_millis(500);

/// A ROS 2 context on `domain_id` (see [`participant`]), made [`ANNOUNCE_BEFORE_ENDPOINTS`] after
/// its participant.
pub fn context(domain_id: u16, localhost: bool) -> Result<Context, RosError> {
    let dp = participant(domain_id, localhost)?;
    std::thread::sleep(ANNOUNCE_BEFORE_ENDPOINTS);
    Context::from_domain_participant(dp).map_err(|e| RosError { domain_id, message: format!("{e:?}") })
}
