//! Every topic in one place: its name, ROS type and QoS (DESIGN.md §3), so that none of them
//! can be chosen apart from the others.

use super::msgs::{
    type_names, BatteryState, BreakerState, BusVoltages, Clock, DfigState, ErrorSignals, Float64, PvState, StringMsg,
    VoltageCommand,
};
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

/// Telemetry QoS: reliable, volatile, keep-last 100 (a recorder keeps up with 1 kHz bursts).
pub fn telemetry_qos() -> QosProfile {
    control_qos().history(History::KeepLast { depth: 100 })
}

/// Breaker-state QoS: reliable, transient-local, keep-last 1 (a late joiner gets the state).
pub fn latched_qos() -> QosProfile {
    control_qos().durability(Durability::TransientLocal).history(History::KeepLast { depth: 1 })
}

/// Service QoS (rmw's services default): reliable, volatile, keep-last 10.
pub fn service_qos() -> QosProfile {
    control_qos()
}

/// A topic `namespace/base` of type `(package, type)` on `node`, where the process's
/// `--ros-args` put it ([`super::naming`]).
pub fn topic(
    node: &mut Node,
    namespace: &str,
    base: &str,
    ty: (&str, &str),
    qos: &QosProfile,
) -> Result<Topic, String> {
    let (namespace, base) = &super::naming::topic(namespace, base);
    let name = Name::new(namespace, base).map_err(|e| format!("topic {namespace}/{base}: {e:?}"))?;
    node.create_topic(&name, MessageTypeName::new(ty.0, ty.1), qos)
        .map_err(|e| format!("topic {namespace}/{base}: {e:?}"))
}

/// Wait up to `timeout` for the (transient-local) std_msgs/String on `namespace/base`; `None`
/// when none came.
pub fn wait_for_latched_string(
    node: &mut Node,
    (namespace, base): (&str, &str),
    timeout: std::time::Duration,
) -> Result<Option<String>, String> {
    let t = topic(node, namespace, base, type_names::STRING, &latched_qos())?;
    let sub: Subscription<StringMsg> =
        node.create_subscription(&t, None).map_err(|e| format!("subscribing to {namespace}/{base}: {e:?}"))?;
    let start = std::time::Instant::now();
    while start.elapsed() <= timeout {
        if let Some((m, _)) = sub.take().map_err(|e| format!("{namespace}/{base}: {e:?}"))? {
            return Ok(Some(m.data));
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    Ok(None)
}

fn publisher<M: serde::Serialize>(
    node: &mut Node,
    namespace: &str,
    base: &str,
    ty: (&str, &str),
    qos: QosProfile,
) -> Result<Publisher<M>, String> {
    let t = topic(node, namespace, base, ty, &qos)?;
    node.create_publisher(&t, Some(qos)).map_err(|e| format!("publisher {namespace}/{base}: {e:?}"))
}

/// The plant's outputs besides the control loops.
pub struct PlantTopics {
    /// `/clock` (rosgraph_msgs/Clock).
    pub clock: Publisher<Clock>,
    /// `/dfig/state`.
    pub dfig_state: Publisher<DfigState>,
    /// `/pv/state`, when the plant has a PV unit.
    pub pv_state: Option<Publisher<PvState>>,
    /// `/battery/state`, when the plant has a battery.
    pub battery_state: Option<Publisher<BatteryState>>,
    /// `/plant/breakers` (transient-local).
    pub breakers: Publisher<BreakerState>,
    /// `/grid/buses` (published when the grid is a feeder; always offered, so that every run
    /// has the same graph).
    pub grid_buses: Publisher<BusVoltages>,
    /// `/dfig/wind_speed` (std_msgs/Float64, m/s), an input a user may publish by hand.
    pub wind_speed: Subscription<Float64>,
    /// `/pv/irradiance` (std_msgs/Float64, W/m2), when the plant has a PV unit.
    pub irradiance: Option<Subscription<Float64>>,
    /// `/parameter_events`: every node's parameter changes, written into the run's events.
    pub parameter_events: Subscription<ros2_client::parameters::raw::ParameterEvent>,
}

impl PlantTopics {
    /// Create them on the plant's node, for a plant of `units` (`dfig`, `pv`).
    pub fn new(node: &mut Node, units: &[&str]) -> Result<Self, String> {
        let wind = topic(node, "/dfig", "wind_speed", type_names::FLOAT64, &control_qos())?;
        let has_pv = units.contains(&"pv");
        let pv_state =
            has_pv.then(|| publisher(node, "/pv", "state", type_names::PV_STATE, telemetry_qos())).transpose()?;
        let battery_state = units
            .contains(&"battery")
            .then(|| publisher(node, "/battery", "state", type_names::BATTERY_STATE, telemetry_qos()))
            .transpose()?;
        let irradiance = match has_pv {
            true => {
                let t = topic(node, "/pv", "irradiance", type_names::FLOAT64, &control_qos())?;
                Some(node.create_subscription(&t, None).map_err(|e| format!("subscription /pv/irradiance: {e:?}"))?)
            }
            false => None,
        };
        Ok(Self {
            clock: publisher(node, "/", "clock", type_names::CLOCK, control_qos())?,
            dfig_state: publisher(node, "/dfig", "state", type_names::DFIG_STATE, telemetry_qos())?,
            pv_state,
            battery_state,
            irradiance,
            breakers: publisher(node, "/plant", "breakers", type_names::BREAKER_STATE, latched_qos())?,
            grid_buses: publisher(node, "/grid", "buses", type_names::BUS_VOLTAGES, telemetry_qos())?,
            wind_speed: node
                .create_subscription(&wind, None)
                .map_err(|e| format!("subscription /dfig/wind_speed: {e:?}"))?,
            parameter_events: {
                let qos = telemetry_qos().history(History::KeepLast { depth: 1000 });
                let t = topic(node, "/", "parameter_events", type_names::PARAMETER_EVENT, &qos)?;
                node.create_subscription(&t, Some(qos)).map_err(|e| format!("subscription /parameter_events: {e:?}"))?
            },
        })
    }
}

/// A control loop's pair of topics, e.g. loop `dfig/rsc`: `/dfig/rsc/error` (ErrorSignals, plant
/// to controller) and `/dfig/rsc/command` (VoltageCommand, controller to plant).
#[derive(Debug, Clone)]
pub struct ControlLoop {
    namespace: String,
}

impl ControlLoop {
    /// Loop `name` (DESIGN.md §3: `dfig/rsc`, `pv/inverter`): its topics under `/NAME`.
    pub fn new(name: &str) -> Self {
        Self { namespace: format!("/{name}") }
    }

    /// The rotor-side current loop of the DFIG.
    pub fn dfig_rsc() -> Self {
        Self::new("dfig/rsc")
    }

    /// The loop's topic namespace (`/dfig/rsc`).
    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    /// The error and command topics on `node`.
    fn topics(&self, node: &mut Node) -> Result<(Topic, Topic), String> {
        let e = topic(node, &self.namespace, "error", type_names::ERROR_SIGNALS, &control_qos())?;
        let c = topic(node, &self.namespace, "command", type_names::VOLTAGE_COMMAND, &control_qos())?;
        Ok((e, c))
    }

    /// `LOOP/loop_delay` (std_msgs/Float64): each measured loop delay of a realtime run [s].
    pub fn loop_delay_publisher(&self, node: &mut Node) -> Result<Publisher<Float64>, String> {
        publisher(node, &self.namespace, "loop_delay", type_names::FLOAT64, telemetry_qos())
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
