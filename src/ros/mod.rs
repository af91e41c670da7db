//! ROS 2 side of t2grid (ros2-client over RustDDS): the message types of `msg/` and the DDS
//! participant that honours `ROS_DOMAIN_ID` and `ROS_AUTOMATIC_DISCOVERY_RANGE`.
//! The nodes are plain Rust values ([`controller_node::ControllerNode`], [`plant_node::PlantNode`],
//! [`scenario_node::ScenarioNode`]);
//! the CLI starts them, in one process or one per process.

pub mod controller_node;
pub mod lockstep;
pub mod msgs;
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
    use ros2_client::dds::Node;

    /// Run `node`'s spinner (parameter services, /clock for sim time, graph bookkeeping) on a
    /// thread of its own. The spinner ends when the node is dropped.
    pub fn start(node: &mut Node) -> Result<(), String> {
        let spinner = node.spinner().map_err(|e| format!("starting the spinner: {e:?}"))?;
        std::thread::Builder::new()
            .name(format!("spin {}", node.fully_qualified_name()))
            .spawn(move || {
                let _ = futures::executor::block_on(spinner.spin());
            })
            .map_err(|e| format!("starting the spinner thread: {e}"))?;
        Ok(())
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

/// A ROS 2 context on `domain_id` (see [`participant`]).
pub fn context(domain_id: u16, localhost: bool) -> Result<Context, RosError> {
    Context::from_domain_participant(participant(domain_id, localhost)?)
        .map_err(|e| RosError { domain_id, message: format!("{e:?}") })
}
