//! Every topic of the control loop in one place: its name, ROS type and QoS (DESIGN.md §3), so
//! that none of them can be chosen apart from the others.

use super::msgs::{type_names, ErrorSignals, VoltageCommand};
use ros2_client::dds::rustdds::Topic;
use ros2_client::dds::{Node, Publisher, Subscription};
use ros2_client::qos::{Durability, History, QosProfile, WhenFull};
use ros2_client::{MessageTypeName, Name};

/// Control-loop QoS: reliable, volatile, keep-last 10 (what rclpy's `10` means).
pub fn control_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// A control loop's pair of topics, e.g. loop `dfig/rsc`: `/dfig/rsc/error` (ErrorSignals, plant
/// to controller) and `/dfig/rsc/command` (VoltageCommand, controller to plant).
#[derive(Debug, Clone)]
pub struct ControlLoop {
    namespace: String,
}

impl ControlLoop {
    /// The rotor-side current loop of the DFIG.
    pub fn dfig_rsc() -> Self {
        Self { namespace: "/dfig/rsc".into() }
    }

    /// The error and command topics on `node`.
    fn topics(&self, node: &mut Node) -> Result<(Topic, Topic), String> {
        let name = |base: &str| Name::new(&self.namespace, base).map_err(|e| format!("{e:?}"));
        let (ep, et) = type_names::ERROR_SIGNALS;
        let (cp, ct) = type_names::VOLTAGE_COMMAND;
        let create = |node: &mut Node, n: Name, t: MessageTypeName| {
            node.create_topic(&n, t, &control_qos()).map_err(|x| format!("{x:?}"))
        };
        let e = create(node, name("error")?, MessageTypeName::new(ep, et))?;
        let c = create(node, name("command")?, MessageTypeName::new(cp, ct))?;
        Ok((e, c))
    }

    /// The plant's end: publisher of errors, subscription to commands.
    pub fn plant_end(
        &self,
        node: &mut Node,
    ) -> Result<(Publisher<ErrorSignals>, Subscription<VoltageCommand>), String> {
        let (te, tc) = self.topics(node)?;
        Ok((
            node.create_publisher(&te, None).map_err(|x| format!("{x:?}"))?,
            node.create_subscription(&tc, None).map_err(|x| format!("{x:?}"))?,
        ))
    }

    /// The controller's end: subscription to errors, publisher of commands.
    pub fn controller_end(
        &self,
        node: &mut Node,
    ) -> Result<(Subscription<ErrorSignals>, Publisher<VoltageCommand>), String> {
        let (te, tc) = self.topics(node)?;
        Ok((
            node.create_subscription(&te, None).map_err(|x| format!("{x:?}"))?,
            node.create_publisher(&tc, None).map_err(|x| format!("{x:?}"))?,
        ))
    }
}
