"""The launch file for full ROS 2 installs loads and starts the four nodes."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

LAUNCH = (Path(__file__).resolve().parent.parent / "hexapod_bringup" / "launch"
          / "hexapod.launch.py")


def test_launch_file_is_valid_python_naming_the_three_nodes():
    source = LAUNCH.read_text()
    compile(source, str(LAUNCH), "exec")
    for exe in ('executable="simulator"', 'executable="gait_planner"', 'executable="controller"',
                'executable="onboard"'):
        assert exe in source


@pytest.mark.skipif(importlib.util.find_spec("launch_ros") is None,
                    reason="launch_ros is not installed here (PyPI Jazzy wheels have no launch; "
                           "README: how a user adds it); runs where launch_ros is importable")
def test_installed_launch_description_names_the_three_nodes():
    """The installed launch file loads and describes the three nodes.

    It is the file ``ros2 launch hexapod_bringup hexapod.launch.py`` finds; loading it
    resolves the packages' share folders, where their config files are (their presence
    is test_workspace_build's).
    """
    from launch import LaunchContext
    from launch.launch_description_sources import PythonLaunchDescriptionSource
    from launch_ros.actions import Node

    from hexapod_common import share_directory

    installed = share_directory("hexapod_bringup") / "launch" / "hexapod.launch.py"
    description = PythonLaunchDescriptionSource(str(installed)).get_launch_description(
        LaunchContext())
    nodes = [e for e in description.entities if isinstance(e, Node)]
    assert sorted((n.node_package, n.node_executable) for n in nodes) == [
        ("hexapod_sim", "simulator"), ("hexapod_vmc", "controller"),
        ("hexapod_vmc", "gait_planner"), ("hexapod_vmc", "onboard")]
    # The estimator (with the planner and the controller, in the onboard process) starts
    # with state_source:=estimator, the default; the planner and the controller as processes
    # of their own with truth.
    defaults = {a.name: a.default_value[0].text for a in description.entities
                if type(a).__name__ == "DeclareLaunchArgument"}
    assert defaults["state_source"] == "estimator" and defaults["sensors"] == "small_robot"
    context = LaunchContext()
    context.launch_configurations["state_source"] = "truth"
    onboard = [n for n in nodes if n.node_executable == "onboard"][0]
    alone = [n for n in nodes if n.node_executable in ("controller", "gait_planner")]
    assert not onboard.condition.evaluate(context)
    assert all(n.condition.evaluate(context) for n in alone)
    context.launch_configurations["state_source"] = "estimator"
    assert onboard.condition.evaluate(context)
    assert not any(n.condition.evaluate(context) for n in alone)
    # terrain:=true adds gait_planner_terrain.yaml after the planner's defaults.
    # (launch_ros keeps a Node's parameters private and caches an evaluated file: one
    # fresh description per value.)
    from launch_ros.utilities import evaluate_parameters

    def parameter_files(executable: str, **arguments) -> list[str]:
        context = LaunchContext()
        context.launch_configurations.update(use_sim_time="false", pacing="realtime",
                                             state_source="truth", terrain="false",
                                             profile="default", **arguments)
        node = [e for e in PythonLaunchDescriptionSource(str(installed))
                .get_launch_description(LaunchContext()).entities
                if isinstance(e, Node) and e.node_executable == executable][0]
        return [Path(p).name for p in evaluate_parameters(
            context, node._Node__parameters) if not isinstance(p, dict)]

    assert [parameter_files("gait_planner", terrain=v) for v in ("false", "true")] == [
        ["gait_planner.yaml", "gait_planner.yaml", "gait_planner.yaml"],
        ["gait_planner.yaml", "gait_planner_terrain.yaml", "gait_planner.yaml"]]
    # profile:=thesis adds the thesis profile after them.
    assert parameter_files("gait_planner", profile="thesis") == [
        "gait_planner.yaml", "gait_planner.yaml", "thesis.yaml"]
    # The onboard process: each of its nodes' files, the planner's terrain file and
    # profile too.
    assert [parameter_files("onboard", terrain=v) for v in ("false", "true")] == [
        ["state_estimator.yaml", "gait_planner.yaml", "gait_planner.yaml", "gait_planner.yaml",
         "controller.yaml"],
        ["state_estimator.yaml", "gait_planner.yaml", "gait_planner_terrain.yaml",
         "gait_planner.yaml", "controller.yaml"]]
    assert parameter_files("onboard", profile="thesis") == [
        "state_estimator.yaml", "gait_planner.yaml", "gait_planner.yaml", "thesis.yaml",
        "controller.yaml"]
    # sensors:=exact adds simulator_exact_sensors.yaml after the simulator's defaults.
    assert [parameter_files("simulator", sensors=v) for v in ("small_robot", "exact")] == [
        ["simulator.yaml", "simulator.yaml"],
        ["simulator.yaml", "simulator_exact_sensors.yaml"]]
    # A value outside an argument's choices stops the launch, naming the valid ones (the
    # old sensors:=true once silently meant the defaults).
    arguments = {a.name: a for a in description.entities
                 if type(a).__name__ == "DeclareLaunchArgument"}
    for name, bad in (("sensors", "true"), ("state_source", "estimate"),
                      ("pacing", "fast"), ("terrain", "yes"), ("profile", "robust")):
        context = LaunchContext()
        context.launch_configurations[name] = bad
        with pytest.raises(RuntimeError, match=f'Argument "{name}" provided value "{bad}" '
                                               "is not valid. Valid options are"):
            arguments[name].execute(context)
        context.launch_configurations[name] = defaults[name]
        arguments[name].execute(context)            # the default is one of them
