"""Core plans <-> GaitCommand messages (the planner's and controller's adapters)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rclpy")
from builtin_interfaces.msg import Time  # noqa: E402

from hexapod_vmc.core.gait_planner import GaitPlanner, Measurement  # noqa: E402
from hexapod_vmc.core.robot_config import RobotConfig  # noqa: E402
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
        assert back.v_xy == plan.v_xy and back.yaw_rate == plan.yaw_rate
