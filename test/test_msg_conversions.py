"""Core plans <-> GaitCommand messages (the planner's and controller's adapters)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rclpy")
from builtin_interfaces.msg import Time  # noqa: E402

from hexapod_common.robot_config import RobotConfig  # noqa: E402
from hexapod_vmc.core.gait_planner import GaitPlanner
from hexapod_vmc.core.measurement import Measurement  # noqa: E402
from hexapod_vmc.msg_conversions import msg_to_plan, plan_to_msg  # noqa: E402


def plans():
    """Plans of a planner walking a robot whose feet drift backward (several states)."""
    robot = RobotConfig()
    planner = GaitPlanner(robot)
    planner.set_command(0.3, 0.2, 0.1, 0.0)
    p_nom = np.array(robot.nominal_foot_positions)
    contact = np.ones(6, bool)
    out = []
    for k in range(200):
        feet = p_nom.copy()
        feet[:, 0] -= min(0.3 * k * 0.002, 0.04)
        q = planner.kin.inverse(feet)
        plan = planner.update(Measurement(k * 0.002, q, np.zeros_like(q), 0.15, np.eye(3),
                                          np.zeros(3), np.zeros(3), contact))
        contact = np.asarray(plan.stance, bool)
        out.append(plan)
    return robot, planner, out


def test_a_refilled_gait_command_equals_a_fresh_one_and_round_trips():
    robot, planner, all_plans = plans()
    assert len({int(p.walk_state) for p in all_plans}) >= 3
    reused = None
    for k, plan in enumerate(all_plans):
        stamp = Time(sec=0, nanosec=2_000_000 * k)
        fresh = plan_to_msg(plan, stamp, robot.leg_names, planner.command)
        reused = plan_to_msg(plan, stamp, robot.leg_names, planner.command, reused)
        assert reused == fresh                       # rosidl messages compare field-wise
        back = msg_to_plan(reused)
        assert back.walk_state == plan.walk_state and back.share_a == plan.share_a
        np.testing.assert_array_equal(back.stance, plan.stance)
        np.testing.assert_array_equal(back.p_des_B, plan.p_des_B)
        np.testing.assert_array_equal(back.landing, plan.landing)
        np.testing.assert_array_equal(back.target_rate_B, plan.target_rate_B)
        assert back.v_xy == plan.v_xy and back.yaw_rate == plan.yaw_rate
    assert any(p.landing.any() for p in all_plans)       # the Down states' landing feet
    # The swing feet's path velocities (the controller leads their targets by them), zero
    # for the feet in stance.
    assert any(np.abs(p.target_rate_B).max() > 0.05 for p in all_plans)
    for p in all_plans:
        assert not np.any(p.target_rate_B[np.asarray(p.stance)])


def test_a_gait_command_s_target_rates_are_checked_and_may_be_left_out():
    """foot_target_rates: none (all 0: a sender of before 2026-12-25) or one finite per leg."""
    from geometry_msgs.msg import Vector3

    from hexapod_vmc.msg_conversions import gait_command_problem

    robot, planner, all_plans = plans()
    msg = plan_to_msg(all_plans[-1], Time(), robot.leg_names, planner.command)
    assert gait_command_problem(msg, 6) is None
    msg.foot_target_rates = []
    assert gait_command_problem(msg, 6) is None and msg_to_plan(msg).target_rate_B is None
    msg.foot_target_rates = [Vector3() for _ in range(5)]
    assert gait_command_problem(msg, 6) == ("foot_target_rates has 5 entries, the robot has 6 "
                                            "legs")
    msg.foot_target_rates = [Vector3() for _ in range(6)]
    msg.foot_target_rates[2].y = float("inf")
    assert gait_command_problem(msg, 6) == "foot_target_rates[2] = (0.0, inf, 0.0) is not finite"


def test_decoded_subscriptions_give_the_published_fields_and_survive_garbage(ros_node):
    """A CdrDecoder subscription decodes what was published, and survives garbage.

    A CdrDecoder subscription hands the callback rosbags' decoding of what was published (same
    field names and values as the rclpy message); bytes that do not decode are logged and dropped,
    and the next message still arrives.
    """
    from geometry_msgs.msg import Point
    from nav_msgs.msg import Odometry
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from ros_helpers import spin_until

    from hexapod_common.ros.typestore import CdrDecoder, type_name
    from hexapod_msgs.msg import GaitCommand

    assert type_name(Odometry) == "nav_msgs/msg/Odometry"
    assert type_name(GaitCommand) == "hexapod_msgs/msg/GaitCommand"
    qos = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                     reliability=ReliabilityPolicy.RELIABLE)
    got = {"odom": [], "gait": []}
    decoder = CdrDecoder()
    subs = [decoder.subscribe(ros_node, Odometry, "/test_decoded/odom", got["odom"].append, qos),
            decoder.subscribe(ros_node, GaitCommand, "/test_decoded/gait", got["gait"].append,
                              qos)]
    pub_odom = ros_node.create_publisher(Odometry, "/test_decoded/odom", qos)
    pub_gait = ros_node.create_publisher(GaitCommand, "/test_decoded/gait", qos)
    try:
        assert spin_until(ros_node, lambda: pub_odom.get_subscription_count() >= 1
                          and pub_gait.get_subscription_count() >= 1, 60)
        od = Odometry()
        od.header.stamp.sec, od.header.stamp.nanosec = 3, 2_000_000
        od.child_frame_id = "base_link"
        od.pose.pose.position.x, od.pose.pose.orientation.w = 1.25, 0.5
        od.twist.twist.angular.z = -0.75
        gc = GaitCommand(walk_state=5, leg_names=["LF", "RM"], stance=[True, False],
                         foot_targets=[Point(x=0.1, y=0.2, z=-0.15), Point(x=-0.1)])
        gc.command.speed = 0.3
        pub_odom.publish(b"\x00\x01\x00\x00 not an odometry")      # raw bytes: garbage
        pub_odom.publish(od)
        pub_gait.publish(gc)
        assert spin_until(ros_node, lambda: got["odom"] and got["gait"], 60)
    finally:
        for s in subs:
            ros_node.destroy_subscription(s)
        ros_node.destroy_publisher(pub_odom)
        ros_node.destroy_publisher(pub_gait)
    (o,), (g,) = got["odom"], got["gait"]
    assert (o.header.stamp.sec, o.header.stamp.nanosec, o.child_frame_id) == (3, 2_000_000,
                                                                           "base_link")
    assert (o.pose.pose.position.x, o.pose.pose.orientation.w, o.twist.twist.angular.z) == (
        1.25, 0.5, -0.75)
    assert g.walk_state == 5 and list(g.leg_names) == ["LF", "RM"]
    assert list(g.stance) == [True, False] and g.command.speed == 0.3
    assert [(p.x, p.y, p.z) for p in g.foot_targets] == [(0.1, 0.2, -0.15), (-0.1, 0.0, 0.0)]


def test_the_posture_and_the_legs_in_service_round_trip():
    import dataclasses

    robot, planner, all_plans = plans()
    plan = dataclasses.replace(all_plans[-1], posture=3,
                               in_service=np.array([True, False, True, True, True, True]))
    msg = plan_to_msg(plan, Time(), robot.leg_names, planner.command)
    assert msg.posture == 3 and list(msg.in_service) == [True, False] + [True] * 4
    back = msg_to_plan(msg)
    assert back.posture == 3 and list(back.in_service) == list(plan.in_service)
    # Every leg in service goes as an empty list, and comes back as None (all).
    allin = plan_to_msg(dataclasses.replace(plan, in_service=np.ones(6, bool)), Time(),
                        robot.leg_names, planner.command)
    assert list(allin.in_service) == [] and msg_to_plan(allin).in_service is None
