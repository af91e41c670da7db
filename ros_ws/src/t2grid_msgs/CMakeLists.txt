cmake_minimum_required(VERSION 3.16)
project(t2grid_msgs)

# msg/ and srv/ are links to the repository's top-level msg/ (the one source of truth).
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ErrorSignals.msg"
  "msg/VoltageCommand.msg"
  "msg/DfigState.msg"
  "msg/PvState.msg"
  "msg/BatteryState.msg"
  "msg/BusVoltages.msg"
  "msg/BreakerState.msg"
  "srv/SetBreaker.srv"
  DEPENDENCIES std_msgs builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
