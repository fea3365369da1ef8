"""Two namespaced robots walk side by side in one ROS domain without crosstalk.

Six processes (a simulator, gait planner and controller in /r1 and in /r2, lockstep), each
started with ``-r __ns:=/rN`` and the project's own parameter files (their ``/**/<node>``
keys apply in any namespace). /r1 is told to walk forward, /r2 backward at another speed
limit (set through its parameter file): each walks as told, and no robot topic exists
outside the two namespaces.
"""

from __future__ import annotations

import math

import pytest
from ros_helpers import executable, spin_until, start, stop
import yaml

rclpy = pytest.importorskip("rclpy")
from nav_msgs.msg import Odometry  # noqa: E402
from rcl_interfaces.srv import GetParameters  # noqa: E402

from hexapod_msgs.msg import WalkCommand  # noqa: E402

pytestmark = pytest.mark.ros

WALK_TIME = 3.0         # s of simulated time each robot walks
R2_MAX_SPEED = 0.15     # m/s, /r2's planner limit from its parameter file
#: Normal scheduling (after the parameter files, which set the real-time default): two
#: robots' SCHED_FIFO loops fill both cores of this machine, and a simulator stepping under
#: its watchdog starved the other nodes' start-up for 50 s (README, "Real-time scheduling").
NORMAL = ["-p", "sched_priority:=0"]


@pytest.fixture
def two_robots(tmp_path, repo_root):
    config = repo_root / "config"
    planner_r2 = yaml.safe_load((config / "gait_planner.yaml").read_text())
    planner_r2["/**/gait_planner"]["ros__parameters"]["max_speed"] = R2_MAX_SPEED
    planner_r2["/**/gait_planner"]["ros__parameters"]["command_timeout"] = 60.0
    (tmp_path / "planner_r2.yaml").write_text(yaml.safe_dump(planner_r2))
    planner_r1 = yaml.safe_load((config / "gait_planner.yaml").read_text())
    planner_r1["/**/gait_planner"]["ros__parameters"]["command_timeout"] = 60.0
    (tmp_path / "planner_r1.yaml").write_text(yaml.safe_dump(planner_r1))
    procs = []
    try:        # the nodes started are stopped also when a later one cannot start
        for ns in ("r1", "r2"):
            ros = ["--ros-args", "-r", f"__ns:=/{ns}"]
            procs.append(start([executable("gait_planner"), *ros, "--params-file",
                                str(tmp_path / f"planner_{ns}.yaml"), *NORMAL],
                               tmp_path / f"planner_{ns}.log"))
            procs.append(start([executable("controller"), *ros, "--params-file",
                                str(config / "controller.yaml"), *NORMAL],
                               tmp_path / f"controller_{ns}.log"))
            procs.append(start([executable("simulator"), *ros, "--params-file",
                                str(config / "simulator.yaml"), "-p", "state_source:=truth",
                                "-p", "watchdog_timeout:=60.0",
                                # relative names: this robot's controller, planner and the
                                # test
                                "-p", 'start_subscribers:=["joint_states:2", "odom:2", '
                                      '"hexapod/foot_contacts:1"]', *NORMAL],
                               tmp_path / f"simulator_{ns}.log"))
        yield tmp_path
    finally:
        for p in procs:
            stop(p)


def get_param(node, fqn: str, name: str):
    client = node.create_client(GetParameters, f"{fqn}/get_parameters")
    assert client.wait_for_service(timeout_sec=60), fqn
    future = client.call_async(GetParameters.Request(names=[name]))
    assert spin_until(node, future.done, 60), f"{fqn}/get_parameters did not answer"
    node.destroy_client(client)
    return future.result().values[0]


def test_two_namespaced_robots_walk_side_by_side(two_robots, ros_node):
    odom = {"r1": [], "r2": []}
    subs = [ros_node.create_subscription(Odometry, f"/{ns}/odom",
                                         lambda m, ns=ns: odom[ns].append(m), 100)
            for ns in odom]
    pubs = {ns: ros_node.create_publisher(WalkCommand, f"/{ns}/hexapod/walk_command", 10)
            for ns in odom}
    commands = {"r1": WalkCommand(speed=0.3, heading=0.0),
                "r2": WalkCommand(speed=0.3, heading=math.pi)}

    def sim_time(ns):
        if not odom[ns]:
            return -1.0
        s = odom[ns][-1].header.stamp
        return s.sec + s.nanosec * 1e-9

    last = [-1.0]

    def walked():
        now = min(sim_time("r1"), sim_time("r2"))
        if now - last[0] >= 0.1 or last[0] < 0:
            for ns, pub in pubs.items():
                pub.publish(commands[ns])
            last[0] = max(now, 0.0)
        return now >= 1.0 + WALK_TIME

    assert spin_until(ros_node, walked, 900), (two_robots / "simulator_r1.log").read_text()[-2000:]
    # Asked once the robots walk: a planner answers its parameter service only once it
    # spins, after loading (on a fresh clone: compiling) its kernels.
    assert get_param(ros_node, "/r2/gait_planner", "max_speed").double_value == R2_MAX_SPEED
    assert get_param(ros_node, "/r1/gait_planner", "max_speed").double_value == 0.8

    def travel(ns):
        # From t = 1 s to 1 + WALK_TIME s of simulated time (one robot's loop may run
        # ahead of the other's); and the height at the end.
        def at(t):
            return next(m for m in odom[ns]
                        if m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 >= t - 1e-6)
        a, b = at(1.0).pose.pose.position, at(1.0 + WALK_TIME).pose.pose.position
        return b.x - a.x, b.y - a.y, b.z

    dx1, dy1, z1 = travel("r1")
    dx2, dy2, z2 = travel("r2")
    # /r1 forward near 0.3 m/s, /r2 backward at its own (file-set) limit of 0.15 m/s.
    assert dx1 >= 0.5 * 0.3 * WALK_TIME and abs(dy1) <= 0.2 * dx1, (dx1, dy1)
    assert -1.3 * R2_MAX_SPEED * WALK_TIME <= dx2 <= -0.5 * R2_MAX_SPEED * WALK_TIME, dx2
    assert 0.12 <= z1 <= 0.18 and 0.12 <= z2 <= 0.18
    # Every robot topic is in a namespace: nothing was published on the contract's
    # root names, and both namespaces have the whole set.
    names = {name for name, _ in ros_node.get_topic_names_and_types()}
    for topic in ("/joint_states", "/odom", "/hexapod/joint_torques", "/hexapod/gait_command",
                  "/tf", "/robot_description"):
        assert topic not in names, topic
        for ns in ("r1", "r2"):
            assert f"/{ns}{topic}" in names, (ns, topic)
    for s in subs:
        ros_node.destroy_subscription(s)
