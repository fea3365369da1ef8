"""Launch the three nodes with the project's configuration (full ROS 2 Jazzy installs).

    ros2 launch hexapod_bringup hexapod.launch.py [pacing:=realtime] [use_sim_time:=false]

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
from launch_ros.parameter_descriptions import ParameterValue


def generate_launch_description() -> LaunchDescription:
    sim_config = os.path.join(get_package_share_directory("hexapod_sim"), "config")
    vmc_config = os.path.join(get_package_share_directory("hexapod_vmc"), "config")
    pacing = LaunchConfiguration("pacing")
    sim_time = {"use_sim_time": ParameterValue(LaunchConfiguration("use_sim_time"),
                                               value_type=bool)}
    return LaunchDescription([
        DeclareLaunchArgument("pacing", default_value="realtime",
                              description="simulator pacing: lockstep or realtime"),
        DeclareLaunchArgument("use_sim_time", default_value="false",
                              description="nodes follow /clock (the simulator drives it)"),
        Node(package="hexapod_sim", executable="simulator", name="simulator", output="screen",
             parameters=[os.path.join(sim_config, "simulator.yaml"), {"pacing": pacing},
                         sim_time]),
        Node(package="hexapod_vmc", executable="gait_planner", name="gait_planner",
             output="screen", parameters=[os.path.join(vmc_config, "gait_planner.yaml"),
                                          sim_time]),
        Node(package="hexapod_vmc", executable="controller", name="controller",
             output="screen", parameters=[os.path.join(vmc_config, "controller.yaml"),
                                          sim_time]),
    ])
