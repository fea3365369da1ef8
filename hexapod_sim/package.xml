<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hexapod_sim</name>
  <version>0.1.0</version>
  <description>MuJoCo simulation of the MIT Leg Lab hexapod (Torres 1996) and its ROS 2 simulator node: joint state, odometry, foot contacts and /clock out, joint torques in, lockstep or real-time pacing.</description>
  <maintainer email="dev@hexapod-vmc.org">hexapod VMC developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <exec_depend>hexapod_common</exec_depend>
  <exec_depend>hexapod_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- MuJoCo has no rosdep key on every platform: pip install mujoco (see README). -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
