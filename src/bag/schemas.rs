//! Message definitions for the bag's `ros2msg` schemas: the `.msg` text of every type a t2grid bag
//! holds, and the schema text rosbag2 writes for a type - its definition, then each dependency
//! after a line of 80 `=` and `MSG: pkg/msg/Type` (../ROS2.md; rosbag2's
//! local_message_definition_source). Ours come from `msg/`, the standard ones from
//! `assets/ros_msgs/` (copied from ROS 2 Kilted, Apache-2.0).

/// `(pkg/msg/Type, .msg text)` of every known type.
const DEFINITIONS: &[(&str, &str)] = &[
    ("t2grid_msgs/msg/ErrorSignals", include_str!("../../msg/ErrorSignals.msg")),
    ("t2grid_msgs/msg/VoltageCommand", include_str!("../../msg/VoltageCommand.msg")),
    ("t2grid_msgs/msg/DfigState", include_str!("../../msg/DfigState.msg")),
    ("t2grid_msgs/msg/PvState", include_str!("../../msg/PvState.msg")),
    ("t2grid_msgs/msg/BatteryState", include_str!("../../msg/BatteryState.msg")),
    ("t2grid_msgs/msg/BusVoltages", include_str!("../../msg/BusVoltages.msg")),
    ("t2grid_msgs/msg/BreakerState", include_str!("../../msg/BreakerState.msg")),
    ("std_msgs/msg/Header", include_str!("../../assets/ros_msgs/std_msgs/Header.msg")),
    ("std_msgs/msg/Float64", include_str!("../../assets/ros_msgs/std_msgs/Float64.msg")),
    ("std_msgs/msg/String", include_str!("../../assets/ros_msgs/std_msgs/String.msg")),
    ("builtin_interfaces/msg/Time", include_str!("../../assets/ros_msgs/builtin_interfaces/Time.msg")),
    ("rosgraph_msgs/msg/Clock", include_str!("../../assets/ros_msgs/rosgraph_msgs/Clock.msg")),
    ("rcl_interfaces/msg/ParameterEvent", include_str!("../../assets/ros_msgs/rcl_interfaces/ParameterEvent.msg")),
    ("rcl_interfaces/msg/Parameter", include_str!("../../assets/ros_msgs/rcl_interfaces/Parameter.msg")),
    ("rcl_interfaces/msg/ParameterValue", include_str!("../../assets/ros_msgs/rcl_interfaces/ParameterValue.msg")),
];

const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "float32",
    "float64", "string", "wstring",
];

/// The `.msg` text of `type_name` (`pkg/msg/Type`).
pub fn definition(type_name: &str) -> Option<&'static str> {
    DEFINITIONS.iter().find(|(n, _)| *n == type_name).map(|(_, t)| *t)
}

/// One field of a definition: its type (`pkg/msg/Type` or a primitive), array-ness and name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    /// Primitive name or full `pkg/msg/Type`.
    pub ty: String,
    /// `T[]` / `T[N]` / `T[<=N]`: `Some(None)` unbounded or bounded, `Some(Some(n))` fixed `n`.
    pub array: Option<Option<usize>>,
    /// Field name.
    pub name: String,
}

impl Field {
    /// True for a primitive type.
    pub fn is_primitive(&self) -> bool {
        PRIMITIVES.contains(&self.ty.as_str())
    }
}

/// The fields of a definition of package `pkg` (constants and comments skipped).
pub fn fields(pkg: &str, text: &str) -> Vec<Field> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        let mut parts = line.split_whitespace();
        let (Some(ty), Some(name)) = (parts.next(), parts.next()) else { continue };
        if name.contains('=') || parts.next().is_some_and(|p| p.starts_with('=')) {
            continue; // a constant
        }
        let (base, array) = match ty.find('[') {
            Some(i) => {
                let inside = ty[i + 1..].trim_end_matches(']');
                (&ty[..i], Some(if inside.is_empty() || inside.starts_with("<=") { None } else { inside.parse().ok() }))
            }
            None => (ty, None),
        };
        let base = base.split("<=").next().unwrap_or(base); // string<=N
        let full = if PRIMITIVES.contains(&base) {
            base.to_string()
        } else if let Some((p, t)) = base.split_once('/') {
            format!("{p}/msg/{}", t.trim_start_matches("msg/"))
        } else {
            format!("{pkg}/msg/{base}")
        };
        out.push(Field { ty: full, array, name: name.to_string() });
    }
    out
}

fn package(type_name: &str) -> &str {
    type_name.split('/').next().unwrap_or("")
}

/// Every non-primitive type `type_name` depends on, depth first, each once.
pub fn dependencies(type_name: &str) -> Vec<String> {
    fn walk(t: &str, seen: &mut Vec<String>) {
        let Some(text) = definition(t) else { return };
        for f in fields(package(t), text) {
            if !f.is_primitive() && !seen.contains(&f.ty) {
                seen.push(f.ty.clone());
                walk(&f.ty, seen);
            }
        }
    }
    let mut seen = Vec::new();
    walk(type_name, &mut seen);
    seen
}

/// The `ros2msg` schema text of `type_name`, dependencies included; `None` for an unknown type.
pub fn schema_text(type_name: &str) -> Option<String> {
    let mut text = definition(type_name)?.to_string();
    for dep in dependencies(type_name) {
        let body = definition(&dep)?;
        if !text.ends_with('\n') {
            text.push('\n');
        }
        text.push_str(&"=".repeat(80));
        text.push_str(&format!("\nMSG: {dep}\n"));
        text.push_str(body);
    }
    Some(text)
}
