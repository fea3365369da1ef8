"""The launch file for full ROS 2 installs loads and starts the three nodes."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

LAUNCH = (Path(__file__).resolve().parent.parent / "hexapod_bringup" / "launch"
          / "hexapod.launch.py")


def test_launch_file_is_valid_python_naming_the_three_nodes():
    source = LAUNCH.read_text()
    compile(source, str(LAUNCH), "exec")
    for exe in ('executable="simulator"', 'executable="gait_planner"', 'executable="controller"'):
        assert exe in source


@pytest.mark.skipif(importlib.util.find_spec("launch_ros") is None,
                    reason="launch_ros is not installed here (PyPI Jazzy wheels have no launch); "
                           "runs on a full ROS 2 Jazzy install")
def test_launch_description_loads():
    from launch.launch_description_sources import PythonLaunchDescriptionSource

    description = PythonLaunchDescriptionSource(str(LAUNCH)).get_launch_description(None)
    nodes = [e for e in description.entities if type(e).__name__ == "Node"]
    assert len(nodes) == 3
