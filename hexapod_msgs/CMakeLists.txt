cmake_minimum_required(VERSION 3.16)
project(hexapod_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

set(msg_files
  "msg/WalkCommand.msg"
  "msg/JointTorques.msg"
  "msg/FootContacts.msg"
  "msg/BodyPush.msg"
  "msg/BodyPose.msg"
  "msg/GaitCommand.msg"
  "msg/VmcState.msg"
)

set(srv_files
  "srv/SetLegService.srv"
)

rosidl_generate_interfaces(${PROJECT_NAME}
  ${msg_files}
  ${srv_files}
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

# The ROS 2 wheels on PyPI export include directories of the machine they were built on
# (/opt/python/cp3XX-cp3XX/...). On a full ROS install this is a no-op.
include(cmake/fix_wheel_include_dirs.cmake)
hexapod_fix_wheel_include_dirs()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
