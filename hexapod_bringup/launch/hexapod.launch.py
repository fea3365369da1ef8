"""Launch the three nodes with the project's configuration (full ROS 2 Jazzy installs).

    ros2 launch hexapod_bringup hexapod.launch.py [pacing:=realtime]

Starts hexapod_sim/simulator (share/hexapod_sim/config/simulator.yaml),
hexapod_vmc/gait_planner (share/hexapod_vmc/config/gait_planner.yaml) and
hexapod_vmc/controller (share/hexapod_vmc/config/controller.yaml, gains under stance.* and
swing.*). Then publish a hexapod_msgs/WalkCommand on /hexapod/walk_command or a Twist on
/cmd_vel.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    sim_config = os.path.join(get_package_share_directory("hexapod_sim"), "config")
    vmc_config = os.path.join(get_package_share_directory("hexapod_vmc"), "config")
    pacing = LaunchConfiguration("pacing")
    return LaunchDescription([
        DeclareLaunchArgument("pacing", default_value="realtime",
                              description="simulator pacing: lockstep or realtime"),
        Node(package="hexapod_sim", executable="simulator", name="simulator", output="screen",
             parameters=[os.path.join(sim_config, "simulator.yaml"), {"pacing": pacing}]),
        Node(package="hexapod_vmc", executable="gait_planner", name="gait_planner",
             output="screen", parameters=[os.path.join(vmc_config, "gait_planner.yaml")]),
        Node(package="hexapod_vmc", executable="controller", name="controller",
             output="screen", parameters=[os.path.join(vmc_config, "controller.yaml")]),
    ])
