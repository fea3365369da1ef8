"""The controller and the planner count on /diagnostics the messages they could not use.

Each node as a process, alone: a few malformed messages go to it, and its status on
/diagnostics turns WARN naming the kinds, with the counts among its values.
"""

from __future__ import annotations

import pytest
from ros_helpers import executable, spin_until, start, stop, wait_for_log

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import Twist  # noqa: E402

from hexapod_msgs.msg import GaitCommand  # noqa: E402

pytestmark = pytest.mark.ros


def status_of(statuses: list, name: str):
    for st in reversed(statuses):
        if st.name == name:
            return st
    return None


@pytest.mark.parametrize("node_name, ready", [("controller", "controller ready"),
                                              ("gait_planner", "gait planner ready")])
def test_skipped_messages_raise_the_level_and_are_counted(tmp_path, ros_node, node_name,
                                                          ready):
    log = tmp_path / f"{node_name}.log"
    proc = start([executable(node_name)], log)
    statuses: list = []
    sub = ros_node.create_subscription(DiagnosticArray, "/diagnostics",
                                       lambda m: statuses.extend(m.status), 50)
    try:
        wait_for_log(log, ready, proc)
        name = f"hexapod_vmc: /{node_name}"
        # Idle: level OK.
        assert spin_until(ros_node, lambda: status_of(statuses, name) is not None, 60)
        assert status_of(statuses, name).level == DiagnosticStatus.OK
        if node_name == "controller":
            pub = ros_node.create_publisher(GaitCommand, "/hexapod/gait_command", 10)
            bad = GaitCommand()                  # no per-leg entries for the six legs
            kind = "skipped gait command stance"
        else:
            pub = ros_node.create_publisher(Twist, "/cmd_vel", 10)
            bad = Twist()
            bad.linear.z = float("nan")          # a field a walking robot does not use
            kind = "skipped /cmd_vel value"
        assert spin_until(ros_node, lambda: pub.get_subscription_count() >= 1, 30)

        def counted():
            pub.publish(bad)
            st = status_of(statuses, name)
            values = {kv.key: kv.value for kv in st.values}
            return st.level == DiagnosticStatus.WARN and int(values.get(kind, 0)) >= 1
        assert spin_until(ros_node, counted, 60), [
            (s.level, s.message, [(kv.key, kv.value) for kv in s.values])
            for s in statuses[-3:]]
        st = status_of(statuses, name)
        assert "skipped in the last 5 s" in st.message and kind[len("skipped "):] in st.message
    finally:
        ros_node.destroy_subscription(sub)
        assert stop(proc) == 0
