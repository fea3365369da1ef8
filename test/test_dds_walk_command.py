"""A WalkCommand published by one process arrives, field for field, in another (real DDS)."""

from __future__ import annotations

import json
import textwrap

import pytest
from ros_helpers import python_script, start, stop, wait_for_file

pytestmark = pytest.mark.ros

SENT = {"speed": 0.4, "heading": -1.25, "turn_rate": 0.3, "frame_id": "base_link",
        "sec": 12, "nanosec": 345678}

SUBSCRIBER = textwrap.dedent("""
    import json, sys, rclpy
    from hexapod_msgs.msg import WalkCommand
    out = sys.argv[1]
    rclpy.init()
    node = rclpy.create_node("walk_command_listener")
    got = []
    def on_msg(msg):
        got.append(dict(speed=msg.speed, heading=msg.heading, turn_rate=msg.turn_rate,
                        frame_id=msg.header.frame_id, sec=msg.header.stamp.sec,
                        nanosec=msg.header.stamp.nanosec))
    node.create_subscription(WalkCommand, "/hexapod/walk_command", on_msg, 10)
    open(out + ".ready", "w").close()
    try:
        while rclpy.ok() and not got:
            rclpy.spin_once(node, timeout_sec=0.1)
        json.dump(got[0], open(out, "w"))
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
""")

PUBLISHER = textwrap.dedent("""
    import json, sys, os, rclpy
    from hexapod_msgs.msg import WalkCommand
    sent = json.loads(sys.argv[1]); done = sys.argv[2]
    rclpy.init()
    node = rclpy.create_node("walk_command_talker")
    pub = node.create_publisher(WalkCommand, "/hexapod/walk_command", 10)
    msg = WalkCommand(speed=sent["speed"], heading=sent["heading"], turn_rate=sent["turn_rate"])
    msg.header.frame_id = sent["frame_id"]
    msg.header.stamp.sec = sent["sec"]; msg.header.stamp.nanosec = sent["nanosec"]
    try:
        # Publish until the listener has written its result (discovery takes a moment).
        while rclpy.ok() and not os.path.exists(done):
            pub.publish(msg)
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
""")


def test_walk_command_crosses_processes(tmp_path):
    out = tmp_path / "received.json"
    sub = start(python_script(SUBSCRIBER) + [str(out)], tmp_path / "sub.log")
    pub = None
    try:
        assert wait_for_file(tmp_path / "received.json.ready", 60, sub), \
            (tmp_path / "sub.log").read_text()
        pub = start(python_script(PUBLISHER) + [json.dumps(SENT), str(out)], tmp_path / "pub.log")
        assert wait_for_file(out, 120, sub), (tmp_path / "sub.log").read_text()
        sub.wait(timeout=30)
    finally:
        stop(sub)
        if pub is not None:
            stop(pub)
    received = json.loads(out.read_text())
    assert received == SENT


def test_walk_command_tool_publishes(tmp_path):
    """The walk_command console script (for machines without the ros2 CLI)."""
    from ros_helpers import executable

    out = tmp_path / "received.json"
    sub = start(python_script(SUBSCRIBER) + [str(out)], tmp_path / "sub.log")
    tool = None
    try:
        assert wait_for_file(tmp_path / "received.json.ready", 60, sub)
        tool = start([executable("walk_command"), "--speed", "0.35", "--heading", "1.5",
                      "--turn-rate", "-0.2", "--duration", "30"], tmp_path / "tool.log")
        assert wait_for_file(out, 60, sub), (tmp_path / "tool.log").read_text()
        sub.wait(timeout=30)
    finally:
        stop(sub)
        if tool is not None:
            stop(tool)
    got = json.loads(out.read_text())
    assert (got["speed"], got["heading"], got["turn_rate"]) == (0.35, 1.5, -0.2)
