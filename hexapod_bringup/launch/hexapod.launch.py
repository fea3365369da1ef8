"""Launch the nodes with the project's configuration (full ROS 2 Jazzy installs).

    ros2 launch hexapod_bringup hexapod.launch.py [pacing:=realtime] [use_sim_time:=false]
                                                  [namespace:=r1] [state_source:=estimator]
                                                  [profile:=default] [sensors:=small_robot]
                                                  [robot:=hexapod]

Starts hexapod_sim/simulator (share/hexapod_sim/config/simulator.yaml), the
state_estimator node (share/hexapod_vmc/config/state_estimator.yaml),
hexapod_vmc/gait_planner (share/hexapod_vmc/config/gait_planner.yaml) and the controller
node (share/hexapod_vmc/config/controller.yaml, gains under stance.* and swing.*). Then
publish a hexapod_msgs/WalkCommand on /hexapod/walk_command or a Twist on /cmd_vel (in the
namespace, if one is given: /r1/hexapod/walk_command).

As on a physical robot, the controller and the planner run from the state estimator's
/odom, which it makes from the simulator's /imu, joint encoders and foot switches (a small
robot's, by default). The estimator, the planner and the controller run in one process,
hexapod_vmc/onboard (the three files), as on a robot's computer: the estimator hands its
inputs and its estimate to the other two, the planner its plans to the controller, not
over DDS. ``state_source:=truth`` switches them back to the simulator's true state for
comparison (the simulator publishes /odom; hexapod_vmc/gait_planner and
hexapod_vmc/controller then run, each a process); the true state is on /ground_truth/odom
either way.

With ``profile:=thesis`` the gait planner also loads share/hexapod_vmc/config/profiles/
thesis.yaml after its defaults: the thesis' walk, without ground following, the swing
reflexes, the capture step and the 4.5 cm step of the defaults. ``terrain:=true`` still
loads gait_planner_terrain.yaml, whose values are the defaults now (kept so that existing
command lines work).

The simulator's sensors default to a small robot's joint encoders, foot switches and IMU
timing and resolution in /joint_states, /hexapod/foot_contacts and /imu (README,
"Sensors"). With ``sensors:=exact`` it also loads share/hexapod_sim/config/
simulator_exact_sensors.yaml after its defaults: the exact joint state and contact, and the
IMU at once and unquantised.

``robot`` chooses the robot, on every node (their ``robot_config``): a robot shipped
(hexapod, the default: the thesis robot of config/robot.yaml; octopod, round_hexapod:
share/hexapod_common/config/robots/) or a robot description file's path.

With ``namespace``, every topic of the robot is under it (hexapod_common.ros.topics), so
several robots run side by side in one ROS domain; each simulator's clock is then
<namespace>/clock, and the nodes' /clock is remapped to it.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


def overlay(path: str, argument: str, value: str, defaults: str) -> PythonExpression:
    """Return the parameter file ``path`` when launch argument ``argument`` is ``value``.

    Else ``defaults``, the node's defaults file, read a second time (no change): a node's
    parameter list cannot drop an entry by condition.
    """
    return PythonExpression(["'", path, "' if '", LaunchConfiguration(argument), "' == '",
                             value, "' else '", defaults, "'"])


def generate_launch_description() -> LaunchDescription:
    sim_config = os.path.join(get_package_share_directory("hexapod_sim"), "config")
    vmc_config = os.path.join(get_package_share_directory("hexapod_vmc"), "config")
    pacing = LaunchConfiguration("pacing")
    state_source = LaunchConfiguration("state_source")
    estimator = IfCondition(PythonExpression(["'", state_source, "' == 'estimator'"]))
    truth = IfCondition(PythonExpression(["'", state_source, "' != 'estimator'"]))
    namespace = LaunchConfiguration("namespace")
    robot = {"robot_config": LaunchConfiguration("robot")}
    planner_defaults = os.path.join(vmc_config, "gait_planner.yaml")
    # With terrain:=true the terrain file follows the defaults and overrides them, and with
    # profile:=thesis the thesis profile follows them (and the terrain file).
    planner_terrain = overlay(os.path.join(vmc_config, "gait_planner_terrain.yaml"),
                              "terrain", "true", planner_defaults)
    planner_profile = overlay(os.path.join(vmc_config, "profiles", "thesis.yaml"),
                              "profile", "thesis", planner_defaults)
    sim_defaults = os.path.join(sim_config, "simulator.yaml")
    sim_sensors = overlay(os.path.join(sim_config, "simulator_exact_sensors.yaml"),
                          "sensors", "exact", sim_defaults)
    # Each simulator's clock is relative (<namespace>/clock): sim-time nodes follow it.
    clock = [("/clock", "clock")]
    sim_time = {"use_sim_time": ParameterValue(LaunchConfiguration("use_sim_time"),
                                               value_type=bool)}
    return LaunchDescription([
        # choices: launch refuses any other value, with the valid ones, before it starts
        # anything (a misspelt value would otherwise silently mean the default).
        DeclareLaunchArgument("pacing", default_value="realtime",
                              choices=["lockstep", "realtime"],
                              description="simulator pacing: lockstep or realtime"),
        DeclareLaunchArgument("use_sim_time", default_value="false",
                              description="nodes follow /clock (the simulator drives it)"),
        DeclareLaunchArgument("state_source", default_value="estimator",
                              choices=["truth", "estimator"],
                              description="the body state the controller and planner run "
                                          "from: truth (the simulator's) or estimator (the "
                                          "state_estimator node's, from the sensors)"),
        DeclareLaunchArgument("terrain", default_value="false", choices=["false", "true"],
                              description="the gait planner loads gait_planner_terrain.yaml "
                                          "after its defaults (its values are the "
                                          "defaults now)"),
        DeclareLaunchArgument("profile", default_value="default",
                              choices=["default", "thesis"],
                              description="default (ground following, swing reflexes, "
                                          "capture step) or thesis (the gait planner loads "
                                          "profiles/thesis.yaml after its defaults: the "
                                          "thesis' walk)"),
        DeclareLaunchArgument("sensors", default_value="small_robot",
                              choices=["small_robot", "exact"],
                              description="small_robot (the simulator's defaults: a small "
                                          "robot's encoders, foot switches and IMU timing) "
                                          "or exact (it loads simulator_exact_sensors.yaml "
                                          "after its defaults)"),
        DeclareLaunchArgument("robot", default_value="hexapod",
                              description="the robot, on every node (robot_config): hexapod, "
                                          "octopod, round_hexapod or a robot description "
                                          "file's path"),
        DeclareLaunchArgument("namespace", default_value="",
                              description="the robot's namespace (empty: topics as in "
                                          "the contract, /joint_states ...)"),
        Node(package="hexapod_sim", executable="simulator", name="simulator", output="screen",
             namespace=namespace, remappings=clock,
             parameters=[sim_defaults, sim_sensors, {"pacing": pacing},
                         {"state_source": state_source}, robot, sim_time]),
        # From the estimator: it, the planner and the controller in one process, as on a
        # robot's computer (each node keeps its name; the files are keyed
        # /**/state_estimator, /**/gait_planner and /**/controller).
        Node(package="hexapod_vmc", executable="onboard", output="screen",
             namespace=namespace, remappings=clock, condition=estimator,
             parameters=[os.path.join(vmc_config, "state_estimator.yaml"),
                         planner_defaults, planner_terrain, planner_profile,
                         os.path.join(vmc_config, "controller.yaml"), robot, sim_time]),
        Node(package="hexapod_vmc", executable="gait_planner", name="gait_planner",
             output="screen", namespace=namespace, remappings=clock, condition=truth,
             parameters=[planner_defaults, planner_terrain, planner_profile, robot,
                         sim_time]),
        Node(package="hexapod_vmc", executable="controller", name="controller",
             output="screen", namespace=namespace, remappings=clock, condition=truth,
             parameters=[os.path.join(vmc_config, "controller.yaml"), robot, sim_time]),
    ])
