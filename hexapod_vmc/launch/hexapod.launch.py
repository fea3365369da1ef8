"""Launch the three nodes with the project's configuration (full ROS 2 Jazzy installs).

    ros2 launch hexapod_vmc hexapod.launch.py [pacing:=realtime] [use_rviz:=false]

Starts hexapod_sim/simulator (config/simulator.yaml), hexapod_vmc/gait_planner
(config/gait_planner.yaml) and hexapod_vmc/controller (config/controller.yaml, gains under
stance.* and swing.*). Then publish a hexapod_msgs/WalkCommand on /hexapod/walk_command or
a Twist on /cmd_vel.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    config = os.path.join(get_package_share_directory("hexapod_vmc"), "config")
    pacing = LaunchConfiguration("pacing")
    return LaunchDescription([
        DeclareLaunchArgument("pacing", default_value="realtime",
                              description="simulator pacing: lockstep or realtime"),
        Node(package="hexapod_sim", executable="simulator", name="simulator", output="screen",
             parameters=[os.path.join(config, "simulator.yaml"), {"pacing": pacing}]),
        Node(package="hexapod_vmc", executable="gait_planner", name="gait_planner",
             output="screen", parameters=[os.path.join(config, "gait_planner.yaml")]),
        Node(package="hexapod_vmc", executable="controller", name="controller",
             output="screen", parameters=[os.path.join(config, "controller.yaml")]),
    ])
