<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hexapod_common</name>
  <version>0.1.0</version>
  <description>What every hexapod package shares: the robot description (parameters, geometry, leg kinematics, the MJCF model), frame and stamp conversions, and the ROS 2 helpers every node uses (main loop, parameter declaration, QoS, rosbags types).</description>
  <maintainer email="dev@hexapod-vmc.org">hexapod VMC developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>hexapod_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- rosbags (decoding, bag types) has no rosdep key everywhere: pip install rosbags (see README). -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
