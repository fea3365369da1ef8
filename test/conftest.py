"""Shared test set-up.

DDS isolation: every pytest run gets its own ROS_DOMAIN_ID (derived from the process id)
and discovery limited to localhost, so parallel runs on one machine never cross-talk.
The variables are set before any rclpy import, and child processes inherit them.
"""

from __future__ import annotations

import os
from pathlib import Path
import sys

import pytest

from hexapod_common.ros.transport import default_dds_transport

REPO_ROOT = Path(__file__).resolve().parent.parent
# Domain ids 1..100 are valid for every DDS port mapping; 0 (the default) is left to users.
os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 100)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
# The transport of the project's processes (hexapod_common.ros.transport), for the test
# process's own nodes too.
default_dds_transport()
os.environ.setdefault("MUJOCO_GL", "egl")

sys.path.insert(0, str(REPO_ROOT / "test"))


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO_ROOT


@pytest.fixture(scope="session")
def venv_prefix() -> Path:
    """Prefix of the project environment that runs the tests (``.venv``)."""
    return Path(sys.prefix)


@pytest.fixture(scope="module")
def ros_node():
    """Give the test module an rclpy node of the test process.

    An rclpy node of the test process, for tests that talk to node processes over DDS (one context
    per test module).
    """
    import rclpy

    rclpy.init()
    node = rclpy.create_node("test_probe")
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def _uses_scenario_runs(item) -> bool:
    """Whether the item's module imported scenario_runs or its ``run``."""
    import scenario_runs

    module = getattr(item, "module", None)
    return module is not None and any(v is scenario_runs or v is scenario_runs.run
                                      for v in vars(module).values())


def _fetches(item) -> bool:
    """Whether the item is a ``walk`` test of a module that fetches prefetched runs."""
    import scenario_runs

    module = getattr(item, "module", None)
    return (module is not None and item.get_closest_marker("walk") is not None
            and any(v is scenario_runs.fetch for v in vars(module).values()))


def pytest_collection_modifyitems(session, config, items):
    """Order the tests on the shared scenario runs last (scenario_runs), each module in place.

    They are marked ``walk`` (pytest.ini) as well; so are the tests on a module's
    prefetched runs (scenario_runs.fetch) already. Before them come the tests through the
    nodes whose runs the pool makes (marker ``prefetched``), so that the pool has had the
    rest of the suite to make them. (The builds first, while the pool makes its runs through
    the nodes, made colcon's build take 102 s instead of 39-65 s: fresh-clone CI,
    2026-12-24.)
    """
    shared = [i for i in items if _uses_scenario_runs(i) or _fetches(i)]
    for item in shared:
        item.add_marker(pytest.mark.walk)
    ids = {id(i) for i in shared}
    prefetched = [i for i in items if id(i) not in ids
                  and i.get_closest_marker("prefetched") is not None]
    ids |= {id(i) for i in prefetched}
    items[:] = [i for i in items if id(i) not in ids] + prefetched + shared


def _colcon_build_module(session):
    """Return the module of test_colcon_build_install_tree when it is selected, else None."""
    return next((i.module for i in session.items
                 if i.name == "test_colcon_build_install_tree"), None)


def pytest_collection_finish(session):
    """Start the declared scenario runs and colcon's build in the background.

    The runs: scenario_runs.start. The build: test_workspace_build.start_build, when its
    test is selected.
    """
    if session.config.option.collectonly:
        return
    import scenario_runs

    build = _colcon_build_module(session)
    if build is not None:
        build.start_build()

    # Only the runs of the modules with selected in-process tests on them (a -m / -k
    # selection, one file; none: no pool), and those of the selected tests through the
    # nodes that read the pool's runs (``prefetched``); the other tests through the nodes
    # (ros) assert on runs of their own.
    scenario_runs.start({i.module.__name__ for i in session.items
                         if i.get_closest_marker("ros") is None
                         and (_uses_scenario_runs(i) or _fetches(i))},
                        {i.module.__name__ for i in session.items
                         if i.get_closest_marker("prefetched") is not None})


def pytest_sessionfinish(session, exitstatus):
    import scenario_runs

    scenario_runs.stop()
    build = _colcon_build_module(session)
    if build is not None:
        build.stop_build()
