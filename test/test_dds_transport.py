"""The project's processes leave out Fast DDS's shared memory (hexapod_common.ros.transport).

With it, a node killed with SIGKILL and restarted could stay deaf to a publisher for good
(a planner that never heard a walk command again: test_watchdog's restart, 2 of 27 runs,
with its shared-memory port's segment mapped as deleted). The environment rules are
checked on their own; then, as processes: a node maps no shared-memory port, and it
still talks both ways with a process that keeps the middleware's shared-memory default
(as ros2 topic or ros2 bag would with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST).
"""

from __future__ import annotations

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import pytest
from ros_helpers import python_script, ros_env, start, stop

from hexapod_common.ros import transport

CHOICE_VARS = ("HEXAPOD_DDS_TRANSPORT", "RMW_IMPLEMENTATION", "ROS_AUTOMATIC_DISCOVERY_RANGE",
               *transport.DDS_TRANSPORT_CHOICES)


@pytest.fixture
def clean_env(monkeypatch):
    for name in CHOICE_VARS:
        monkeypatch.delenv(name, raising=False)
    return monkeypatch


def test_localhost_becomes_the_udp_profile_of_the_same_reach(clean_env):
    clean_env.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    assert transport.default_dds_transport() == "UDPv4 localhost"
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    profile = Path(os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"])
    text = profile.read_text()
    assert "<useBuiltinTransports>false</useBuiltinTransports>" in text
    assert "<type>UDPv4</type>" in text and "127.0.0.1" in text and "SHM" not in text
    # Called again (a second run in one process), it leaves the choice made.
    assert transport.default_dds_transport() is None
    assert os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(profile)


@pytest.mark.parametrize("reach", [None, "SUBNET"])
def test_subnet_keeps_its_reach_over_udp(clean_env, reach):
    if reach:
        clean_env.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", reach)
    assert transport.default_dds_transport() == "UDPv4"
    assert os.environ["FASTDDS_BUILTIN_TRANSPORTS"] == "UDPv4"
    assert os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == reach


@pytest.mark.parametrize("name,value", [
    ("FASTDDS_BUILTIN_TRANSPORTS", "DEFAULT"), ("FASTRTPS_DEFAULT_PROFILES_FILE", "/x.xml"),
    ("FASTDDS_DEFAULT_PROFILES_FILE", "/x.xml"), ("ROS_STATIC_PEERS", "10.0.0.2"),
    ("ROS_LOCALHOST_ONLY", "1"), ("HEXAPOD_DDS_TRANSPORT", "keep"),
    ("RMW_IMPLEMENTATION", "rmw_cyclonedds_cpp")])
def test_a_users_own_choice_stands(clean_env, name, value):
    clean_env.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    clean_env.setenv(name, value)
    before = dict(os.environ)
    assert transport.default_dds_transport() is None
    assert dict(os.environ) == before


def shm_ports(pid: int) -> set[str]:
    """Return the Fast DDS shared-memory port segments process ``pid`` has mapped."""
    maps = Path(f"/proc/{pid}/maps").read_text()
    return {line.split()[-1] for line in maps.splitlines() if "fastrtps_port" in line}


PUBLISHER = """
import sys, rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("transport_pub_" + sys.argv[1])
pub = node.create_publisher(String, "/transport_check/" + sys.argv[1], 10)
node.create_timer(0.01, lambda: pub.publish(String(data=sys.argv[1])))
print("up", flush=True)
rclpy.spin(node)
"""

LISTENER = """
import sys, rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("transport_sub_" + sys.argv[1])
def got(msg):
    print("heard", msg.data, flush=True)
    raise SystemExit(0)
node.create_subscription(String, "/transport_check/" + sys.argv[2], got, 10)
print("up", flush=True)
try:
    rclpy.spin(node)
except SystemExit:
    pass
"""


def ours(tmp_path: Path, args: list[str], name: str) -> subprocess.Popen:
    """Start a process of the project: it selects the transport as the nodes do."""
    code = ("from hexapod_common.ros.transport import default_dds_transport\n"
            "default_dds_transport()\n") + (PUBLISHER if args[0] == "pub" else LISTENER)
    return start(python_script(code) + args[1:], tmp_path / f"{name}.log")


def shared_memory(tmp_path: Path, args: list[str], name: str) -> subprocess.Popen:
    """Start a process with the middleware's default on one host: shared memory and UDP."""
    env = ros_env(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    for var in ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_BUILTIN_TRANSPORTS"):
        env.pop(var, None)
    code = PUBLISHER if args[0] == "pub" else LISTENER
    log = open(tmp_path / f"{name}.log", "w")
    return subprocess.Popen(python_script(code) + args[1:], stdout=log,
                            stderr=subprocess.STDOUT, env=env, start_new_session=True)


def wait_heard(proc: subprocess.Popen, log: Path, timeout: float = 60.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if "heard" in log.read_text():
            return True
        if proc.poll() is not None:
            return "heard" in log.read_text()
        time.sleep(0.1)
    return False


@pytest.mark.ros
def test_a_node_maps_no_shared_memory_and_talks_with_one_that_does(tmp_path):
    pytest.importorskip("rclpy")
    procs = {}
    try:
        procs["our_pub"] = ours(tmp_path, ["pub", "ours"], "our_pub")
        procs["shm_pub"] = shared_memory(tmp_path, ["pub", "shm"], "shm_pub")
        procs["our_sub"] = ours(tmp_path, ["sub", "a", "shm"], "our_sub")
        procs["shm_sub"] = shared_memory(tmp_path, ["sub", "b", "ours"], "shm_sub")
        # Each way across: shared memory + UDP -> ours, ours -> shared memory + UDP.
        assert wait_heard(procs["our_sub"], tmp_path / "our_sub.log"), \
            (tmp_path / "our_sub.log").read_text()
        assert wait_heard(procs["shm_sub"], tmp_path / "shm_sub.log"), \
            (tmp_path / "shm_sub.log").read_text()
        # Ours map no shared-memory port; the middleware's default does (so the check sees
        # one where it is used).
        assert shm_ports(procs["our_pub"].pid) == set()
        assert shm_ports(procs["shm_pub"].pid) != set()
    finally:
        for proc in procs.values():
            stop(proc)


@pytest.mark.ros
def test_the_nodes_select_it_themselves(tmp_path):
    """A node started with the user's LOCALHOST (and nothing else) maps no shared memory."""
    pytest.importorskip("rclpy")
    env = {k: v for k, v in ros_env().items()
           if k not in ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_BUILTIN_TRANSPORTS")}
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    log = open(tmp_path / "planner.log", "w")
    proc = subprocess.Popen([str(Path(sys.prefix) / "bin" / "gait_planner")], stdout=log,
                            stderr=subprocess.STDOUT, env=env, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while "ready" not in (tmp_path / "planner.log").read_text():
            assert proc.poll() is None and time.monotonic() < deadline, \
                (tmp_path / "planner.log").read_text()
            time.sleep(0.1)
        assert shm_ports(proc.pid) == set()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout=30)
