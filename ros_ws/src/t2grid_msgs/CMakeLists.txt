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

# The ROS 2 wheels on PyPI name the Python include directories of the machine that built them in
# their imported generator targets; point those at this interpreter's (harmless on a normal ROS 2
# install, where they are the same).
find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
get_property(imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(target ${imported})
  if(target MATCHES "__rosidl_generator_py$")
    set_target_properties(${target} PROPERTIES
      INTERFACE_INCLUDE_DIRECTORIES "${Python3_INCLUDE_DIRS};${Python3_NumPy_INCLUDE_DIRS}")
  endif()
endforeach()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
