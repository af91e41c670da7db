//! t2grid parameters as ROS 2 node parameters: every parameter of a node's file is declared on
//! its ros2-client node, so `ros2 param list/get/set` (rcl_interfaces services) reach it. A set
//! runs the node's own validation; a rejected value answers `successful = false` with the reason
//! and changes nothing (ros2-client stores a value only after the set action accepted it).

use crate::params::{ParamMap, ParamValue};
use ros2_client::{NodeOptions, ParameterValue};

/// A t2grid value as a ROS 2 one.
pub fn to_ros(v: &ParamValue) -> ParameterValue {
    match v {
        ParamValue::Bool(b) => ParameterValue::Boolean(*b),
        ParamValue::Integer(i) => ParameterValue::Integer(*i),
        ParamValue::Double(d) => ParameterValue::Double(*d),
        ParamValue::String(s) => ParameterValue::String(s.clone()),
        ParamValue::BoolArray(a) => ParameterValue::BooleanArray(a.clone()),
        ParamValue::IntegerArray(a) => ParameterValue::IntegerArray(a.clone()),
        ParamValue::DoubleArray(a) => ParameterValue::DoubleArray(a.clone()),
        ParamValue::StringArray(a) => ParameterValue::StringArray(a.clone()),
    }
}

/// A ROS 2 value as a t2grid one; `Err` names the types t2grid parameters do not use.
pub fn from_ros(v: &ParameterValue) -> Result<ParamValue, String> {
    Ok(match v {
        ParameterValue::Boolean(b) => ParamValue::Bool(*b),
        ParameterValue::Integer(i) => ParamValue::Integer(*i),
        ParameterValue::Double(d) => ParamValue::Double(*d),
        ParameterValue::String(s) => ParamValue::String(s.clone()),
        ParameterValue::BooleanArray(a) => ParamValue::BoolArray(a.clone()),
        ParameterValue::IntegerArray(a) => ParamValue::IntegerArray(a.clone()),
        ParameterValue::DoubleArray(a) => ParamValue::DoubleArray(a.clone()),
        ParameterValue::StringArray(a) => ParamValue::StringArray(a.clone()),
        ParameterValue::NotSet => return Err("t2grid parameters cannot be unset (deleted)".into()),
        ParameterValue::ByteArray(_) => return Err("t2grid parameters are never byte arrays".into()),
    })
}

/// A closure that applies one parameter change to the node's model, `Err(reason)` to refuse.
pub type Apply = Box<dyn Fn(&str, ParamValue) -> Result<(), String> + Send + Sync>;

/// Node options declaring every parameter of `params` (and `use_sim_time = true`: t2grid nodes
/// run on the plant's /clock), with `apply` run on every set. The declaration itself re-applies
/// each initial value: `apply` must accept a value equal to the current one.
pub fn declare(params: &ParamMap, apply: Apply) -> NodeOptions {
    let mut options =
        NodeOptions::new().enable_rosout(true).declare_parameter("use_sim_time", ParameterValue::Boolean(true));
    for (name, value) in params.iter() {
        options = options.declare_parameter(name, to_ros(value));
    }
    options.parameter_set_action(Box::new(move |name, value| apply(name, from_ros(value)?)))
}
