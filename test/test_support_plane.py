"""The support plane (hexapod_vmc.core.support_plane) and the planner's ground following.

Expected values come from the geometry: feet placed on a known plane under a known body
pose, and numpy's least squares on the same feet in the heading frame.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hexapod_common.conversions import quat_xyzw_from_rotation
from hexapod_common.robot_config import RobotConfig
from hexapod_vmc.core.gait_planner import GaitParams, GaitPlanner
from hexapod_vmc.core.measurement import measurement_from_state
from hexapod_vmc.core.support_plane import SupportPlane, plane_fit_kernel

RNG = np.random.default_rng(7)
R_FOOT = 0.005


def rotation_from_rpy(roll, pitch, yaw):
    """R_WB = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(yaw), math.sin(yaw))
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def feet_on_plane(R_WB, body_W, slope_x, slope_y, level, yaw, n=6):
    """Feet (n, 3) in {B} whose centres lie R_FOOT above z = level + sx x_H + sy y_H."""
    cy, sy = math.cos(yaw), math.sin(yaw)
    out = []
    for _ in range(n):
        xh, yh = RNG.uniform(-0.25, 0.25), RNG.uniform(-0.2, 0.2)
        z = level + slope_x * xh + slope_y * yh + R_FOOT
        w = np.array((body_W[0] + cy * xh - sy * yh, body_W[1] + sy * xh + cy * yh, z))
        out.append(R_WB.T @ (w - body_W))
    return np.array(out)


@pytest.mark.parametrize("rpy", [(0, 0, 0), (0.1, -0.2, 0.7), (-0.3, 0.25, -2.5)])
def test_the_fit_is_numpy_least_squares_in_the_heading_frame(rpy):
    R = rotation_from_rpy(*rpy)
    yaw = rpy[2]
    feet = RNG.normal(scale=0.1, size=(6, 3)) + [0, 0, -0.15]
    support = np.array([True, True, False, True, True, True])
    out = np.zeros(3)
    assert plane_fit_kernel(feet, R, support, out)
    Rz = rotation_from_rpy(0, 0, yaw)
    h = (Rz.T @ R @ feet[support].T).T
    ref, *_ = np.linalg.lstsq(np.c_[np.ones(len(h)), h[:, :2]], h[:, 2], rcond=None)
    np.testing.assert_allclose(out, ref, atol=1e-12)


def test_fewer_than_three_feet_or_feet_in_a_line_give_no_fit():
    out = np.full(3, 7.0)
    feet = np.array([[0.2, 0.1, -0.15], [0.0, 0.1, -0.15], [-0.2, 0.1, -0.15]] * 2)
    R = np.eye(3)
    assert not plane_fit_kernel(feet, R, np.array([1, 1, 0, 0, 0, 0], bool), out)
    assert not plane_fit_kernel(feet, R, np.array([1, 1, 1, 0, 0, 0], bool), out)  # a line
    assert (out == 7.0).all()


@pytest.mark.parametrize("slope, yaw", [((0.0, 0.0), 0.0), ((0.27, 0.0), 0.0),
                                        ((0.0, -0.18), 1.2), ((0.2, 0.1), -2.0)])
def test_level_and_slope_of_feet_on_a_plane(slope, yaw):
    body = np.array((1.0, -0.5, 0.42))
    R = rotation_from_rpy(0.05, -0.1, yaw)
    feet = feet_on_plane(R, body, *slope, level=0.27, yaw=yaw)
    sp = SupportPlane(filter_time=0.2, foot_radius=R_FOOT, max_slope=0.5)
    level, sx, sy = sp.update(0.0, body[:2], body[2], R, feet, np.ones(6, bool))
    assert level == pytest.approx(0.27, abs=1e-12)      # the first fit is taken whole
    assert (sx, sy) == pytest.approx(slope, abs=1e-12)


def test_along_a_steady_slope_the_level_under_the_body_has_no_lag():
    """Walking up a 15 deg slope with a slow filter: the level is read under the body."""
    g = math.tan(math.radians(15))
    sp = SupportPlane(filter_time=5.0, foot_radius=R_FOOT, max_slope=0.5)
    R = np.eye(3)
    for k in range(200):
        t, x = 0.002 * k, 0.3 * 0.002 * k
        body = np.array((x, 0.0, g * x + 0.15))
        feet = feet_on_plane(R, body, g, 0.0, level=g * x, yaw=0.0)
        level, sx, _ = sp.update(t, body[:2], body[2], R, feet, np.ones(6, bool))
        assert level == pytest.approx(g * x, abs=1e-9)
        assert sx == pytest.approx(g, abs=1e-9)


def test_a_new_level_is_taken_with_the_filter_time_and_held_without_feet():
    sp = SupportPlane(filter_time=0.2, foot_radius=R_FOOT, max_slope=0.5)
    R, body = np.eye(3), np.array((0.0, 0.0, 0.15))
    flat = feet_on_plane(R, body, 0.0, 0.0, level=0.0, yaw=0.0)
    sp.update(0.0, body[:2], body[2], R, flat, np.ones(6, bool))
    up = flat + [0.0, 0.0, 0.04]                        # the feet found ground 4 cm up
    level, _, _ = sp.update(0.01, body[:2], body[2], R, up, np.ones(6, bool))
    assert level == pytest.approx(0.04 * 0.01 / 0.21, abs=1e-12)
    held, _, _ = sp.update(0.02, body[:2], body[2], R, up, np.zeros(6, bool))
    assert held == level


def test_the_slope_is_limited():
    sp = SupportPlane(filter_time=0.0, foot_radius=R_FOOT, max_slope=0.3)
    R, body = np.eye(3), np.array((0.0, 0.0, 0.15))
    feet = feet_on_plane(R, body, 1.5, -1.5, level=0.0, yaw=0.0)
    _, sx, sy = sp.update(0.0, body[:2], body[2], R, feet, np.ones(6, bool))
    assert (sx, sy) == pytest.approx((math.tan(0.3), -math.tan(0.3)), abs=1e-12)


def plan_on(slope_x, slope_y, params):
    """One planner tick standing on a plane through the nominal feet."""
    robot = RobotConfig()
    planner = GaitPlanner(robot, params)
    feet = np.array(robot.nominal_foot_positions, dtype=float)
    feet[:, 2] += slope_x * feet[:, 0] + slope_y * feet[:, 1]
    q = planner.kin.inverse(feet)
    meas = measurement_from_state(0.0, q.reshape(-1), np.zeros(18), 0.35,
                                  quat_xyzw_from_rotation(np.eye(3)), np.zeros(3), np.zeros(3),
                                  np.ones(6, bool), (2.0, 1.0))
    return planner.update(meas)


def test_the_planner_follows_the_support_plane():
    p = dataclasses.replace(GaitParams(), ground_following=True)
    band = p.slope_deadband
    plan = plan_on(0.1, -0.05, p)
    assert plan.pitch == pytest.approx(-(math.atan(0.1) - band), abs=1e-9)  # rising ahead
    assert plan.roll == pytest.approx(-(math.atan(0.05) - band), abs=1e-9)
    # The feet's plane passes 0.15 below a body at z = 0.35: the ground is at 0.2 less the
    # foot radius.
    foot = RobotConfig().foot_radius
    assert plan.height == pytest.approx(0.35 - 0.15 - foot + p.body_height, abs=1e-9)
    half = plan_on(0.1, -0.05, dataclasses.replace(p, slope_following=0.5))
    assert half.pitch == pytest.approx(-0.5 * (math.atan(0.1) - band), abs=1e-9)
    level = plan_on(0.8 * band, -0.8 * band, p)             # within the dead band: level
    assert (level.pitch, level.roll) == (0.0, 0.0)


def test_without_ground_following_the_plan_is_the_thesis_level_body():
    from hexapod_vmc.core.gait_planner import gait_profile

    thesis = gait_profile("thesis")
    assert GaitParams().ground_following and not thesis.ground_following   # its profile
    plan = plan_on(0.1, -0.05, thesis)
    assert (plan.height, plan.roll, plan.pitch) == (thesis.body_height, 0.0, 0.0)
