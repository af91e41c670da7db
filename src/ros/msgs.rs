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

    /// As seconds.
    pub fn as_secs(self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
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

/// t2grid_msgs/msg/DfigState: telemetry of a DFIG (default 1 kHz).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DfigState {
    /// Stamp = simulation time.
    pub header: Header,
    /// Stator voltage magnitude [pu].
    pub stator_voltage_pu: f64,
    /// Stator active power, generated [pu].
    pub stator_p_pu: f64,
    /// Stator reactive power, generated [pu].
    pub stator_q_pu: f64,
    /// Stator + grid-side converter active power [pu].
    pub total_p_pu: f64,
    /// DC link voltage [pu of nominal].
    pub dc_link_pu: f64,
    /// Rotor current, d axis of the PLL frame [pu].
    pub rotor_current_d_pu: f64,
    /// Rotor current, q axis [pu].
    pub rotor_current_q_pu: f64,
    /// Stator current magnitude [pu].
    pub stator_current_pu: f64,
    /// Generator speed [pu].
    pub speed_pu: f64,
    /// Electromagnetic torque, generated [pu].
    pub torque_pu: f64,
    /// Turbine mechanical power [pu].
    pub mechanical_p_pu: f64,
    /// Pitch angle [deg].
    pub pitch_deg: f64,
    /// Wind speed [m/s].
    pub wind_m_s: f64,
    /// Crowbar on.
    pub crowbar_on: bool,
    /// DC chopper conducting.
    pub chopper_on: bool,
}
impl Message for DfigState {}

/// t2grid_msgs/msg/PvState: telemetry of a PV array and its inverter.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PvState {
    /// Stamp = simulation time.
    pub header: Header,
    /// Irradiance [W/m^2].
    pub irradiance_w_m2: f64,
    /// Cell temperature [degC].
    pub temperature_c: f64,
    /// Array DC voltage [V].
    pub array_v: f64,
    /// Array DC current [A].
    pub array_a: f64,
    /// Active power to the grid [pu].
    pub p_pu: f64,
    /// Reactive power to the grid [pu].
    pub q_pu: f64,
    /// Terminal voltage magnitude [pu].
    pub voltage_pu: f64,
}
impl Message for PvState {}

/// t2grid_msgs/msg/BatteryState: telemetry of a battery and its inverter.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct BatteryState {
    /// Stamp = simulation time.
    pub header: Header,
    /// State of charge [0..1].
    pub state_of_charge: f64,
    /// DC voltage [V].
    pub dc_v: f64,
    /// DC current [A], positive discharging.
    pub dc_a: f64,
    /// Active power to the grid [pu].
    pub p_pu: f64,
    /// Reactive power to the grid [pu].
    pub q_pu: f64,
    /// Terminal voltage magnitude [pu].
    pub voltage_pu: f64,
}
impl Message for BatteryState {}

/// t2grid_msgs/msg/BusVoltages: fundamental voltage of every bus phase.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct BusVoltages {
    /// Stamp = simulation time.
    pub header: Header,
    /// Bus phases, e.g. "848.a".
    pub names: Vec<String>,
    /// RMS magnitudes [pu of the line-to-neutral base].
    pub v_pu: Vec<f64>,
    /// Angles relative to the reference bus's phase a [deg].
    pub angle_deg: Vec<f64>,
}
impl Message for BusVoltages {}

/// t2grid_msgs/msg/BreakerState: every breaker and fault switch.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct BreakerState {
    /// Stamp = simulation time of the last change.
    pub header: Header,
    /// Breaker or fault names.
    pub names: Vec<String>,
    /// True when closed (a fault: applied).
    pub closed: Vec<bool>,
}
impl Message for BreakerState {}

/// t2grid_msgs/srv/SetBreaker request.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SetBreakerRequest {
    /// Breaker or fault name.
    pub name: String,
    /// Close (a fault: apply).
    pub closed: bool,
}
impl Message for SetBreakerRequest {}

/// t2grid_msgs/srv/SetBreaker response.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SetBreakerResponse {
    /// False when the plant has no such breaker or refuses.
    pub accepted: bool,
    /// Why.
    pub message: String,
}
impl Message for SetBreakerResponse {}

/// rosgraph_msgs/msg/Clock.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Clock {
    /// Simulation time.
    pub clock: Time,
}
impl Message for Clock {}

/// std_msgs/msg/Float64 (the hand inputs `/dfig/wind_speed`, `/pv/irradiance`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Float64 {
    /// The value.
    pub data: f64,
}
impl Message for Float64 {}

/// std_msgs/msg/String (the scenario text on `/scenario/timeline`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}
impl Message for StringMsg {}

/// The (package, type) names of the messages, as DDS type names are built from them.
pub mod type_names {
    /// ErrorSignals.
    pub const ERROR_SIGNALS: (&str, &str) = ("t2grid_msgs", "ErrorSignals");
    /// VoltageCommand.
    pub const VOLTAGE_COMMAND: (&str, &str) = ("t2grid_msgs", "VoltageCommand");
    /// DfigState.
    pub const DFIG_STATE: (&str, &str) = ("t2grid_msgs", "DfigState");
    /// PvState.
    pub const PV_STATE: (&str, &str) = ("t2grid_msgs", "PvState");
    /// BatteryState.
    pub const BATTERY_STATE: (&str, &str) = ("t2grid_msgs", "BatteryState");
    /// BusVoltages.
    pub const BUS_VOLTAGES: (&str, &str) = ("t2grid_msgs", "BusVoltages");
    /// BreakerState.
    pub const BREAKER_STATE: (&str, &str) = ("t2grid_msgs", "BreakerState");
    /// The SetBreaker service.
    pub const SET_BREAKER: (&str, &str) = ("t2grid_msgs", "SetBreaker");
    /// rosgraph_msgs/Clock.
    pub const CLOCK: (&str, &str) = ("rosgraph_msgs", "Clock");
    /// std_msgs/Float64.
    pub const FLOAT64: (&str, &str) = ("std_msgs", "Float64");
    /// std_msgs/String.
    pub const STRING: (&str, &str) = ("std_msgs", "String");
    /// rcl_interfaces/msg/ParameterEvent.
    pub const PARAMETER_EVENT: (&str, &str) = ("rcl_interfaces", "ParameterEvent");
}
