# The standard tf2_msgs/msg/TFMessage (ROS 2 geometry2), built into the project environment
# by tools/setup_env.py only where no tf2_msgs is installed (the PyPI Jazzy wheels have none).
# Same definition, so the same type hash: RViz, Foxglove and tf2 tools read what the
# simulator publishes. Only the message: the FrameGraph service and LookupTransform action
# of the full package are not needed here.
cmake_minimum_required(VERSION 3.16)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

include(${CMAKE_CURRENT_SOURCE_DIR}/../../../hexapod_msgs/cmake/fix_wheel_include_dirs.cmake)
hexapod_fix_wheel_include_dirs()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
