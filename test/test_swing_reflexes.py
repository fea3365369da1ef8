"""The swing reflexes for terrain (core/swing_reflexes.py), tick by tick, from hand-made feet.

Each test sets up the feet, their velocities over the ground and the swing path by hand
and checks the targets the reflexes give against the rule in the module's docstring,
computed here from the parameters.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hexapod_common.robot_config import RobotConfig
from hexapod_vmc.core.gait_planner import GaitParams
from hexapod_vmc.core.swing_reflexes import SwingReflexes

P = dataclasses.replace(GaitParams(), terrain_reflexes=True)
P_NOM = np.array(RobotConfig().nominal_foot_positions, dtype=float)
LEGS = np.array([0, 4, 2])                    # tripod A
STEP = 0.045                                  # step height [m]
GROUND = np.tile([-0.3, 0.0], (6, 1))         # the ground moves backward at 0.3 m/s


def lifted(feet=None):
    """Reflexes with tripod A just lifted from the nominal feet."""
    r = SwingReflexes(P, P_NOM)
    feet = P_NOM.copy() if feet is None else feet
    r.lift(LEGS, feet)
    return r, feet


def path_state(feet, ahead=0.0):
    path = feet.copy()
    path[:, 0] += ahead
    return path, np.zeros((6, 2)), np.zeros((6, 2))


def swing(r, t, elapsed, feet, feet_vel, path, rate, accel, rise=STEP):
    """One Swing tick; the planner's targets are 6 cm ahead and ``rise`` up."""
    p_des = P_NOM.copy()
    p_des[:, 0] += 0.06
    p_des[:, 2] += rise
    down = p_des.copy()
    r.swing(LEGS, t, elapsed, p_des, down, feet, feet_vel, GROUND, STEP, path, rate, accel)
    return p_des, down


def test_a_lifting_foot_is_held_over_the_ground_until_it_has_risen():
    r, feet = lifted()
    dt = 0.002
    for _ in range(10):
        r.carry(LEGS, GROUND, dt)
    held = P_NOM[LEGS, :2] + GROUND[LEGS] * 10 * dt      # carried back with the ground
    assert np.allclose(r.anchor_xy[LEGS], held, atol=1e-15)
    # In Swing, not risen yet: the target is the held point, the path restarts at the foot
    # moving with the ground, and the swing may not end.
    risen = feet.copy()
    risen[LEGS, 2] += 0.99 * P.lift_clearance * STEP
    path, rate, accel = path_state(feet, ahead=0.05)
    p_des, _ = swing(r, 0.02, 0.0, risen, np.zeros((6, 3)), path, rate, accel)
    assert np.allclose(p_des[LEGS, :2], held, atol=1e-15)
    assert np.array_equal(path[LEGS, :2], risen[LEGS, :2])
    assert np.array_equal(rate[LEGS], GROUND[LEGS]) and not accel[LEGS].any()
    assert r.holding(LEGS)
    # Risen by lift_clearance of the step height: released, the planner's target stands.
    risen[LEGS, 2] = feet[LEGS, 2] + P.lift_clearance * STEP
    p_des, _ = swing(r, 0.022, 0.002, risen, np.zeros((6, 3)), *path_state(risen))
    assert np.allclose(p_des[LEGS, 0], P_NOM[LEGS, 0] + 0.06, atol=1e-15)
    assert not r.holding(LEGS)


def test_a_foot_that_does_not_rise_is_released_after_the_hold_time():
    r, feet = lifted()
    swing(r, 0.1, P.lift_hold_time - 1e-6, feet, np.zeros((6, 3)), *path_state(feet))
    assert r.holding(LEGS)
    swing(r, 0.2, P.lift_hold_time, feet, np.zeros((6, 3)), *path_state(feet))
    assert not r.holding(LEGS)


def released(feet):
    r, _ = lifted(feet)
    r.mode[:] = 0                               # past lift-first
    return r


def test_a_stuck_foot_behind_its_path_is_stubbed_after_the_delay_and_steps_back_and_up():
    feet = P_NOM.copy()
    r = released(feet)
    ahead = P.stub_error + 0.01
    stuck = np.zeros((6, 3))                    # at rest over the ground (against a face)
    t0 = 1.0
    p_des, _ = swing(r, t0, 0.1, feet, stuck, *path_state(feet, ahead))
    assert r.stubs == 0 and not r.holding(LEGS)
    swing(r, t0 + 0.99 * P.stub_delay, 0.1, feet, stuck, *path_state(feet, ahead))
    assert r.stubs == 0
    path, rate, accel = path_state(feet, ahead)
    low = 0.01                                  # the planner's target, coming down
    p_des, down = swing(r, t0 + P.stub_delay, 0.1, feet, stuck, path, rate, accel, low)
    assert r.stubs == 3 and r.holding(LEGS)
    # Back from the foot, away from its path point (along +x), and up by stub_lift.
    assert np.allclose(p_des[LEGS, 0], feet[LEGS, 0] - P.stub_retract, atol=1e-15)
    assert np.allclose(p_des[LEGS, 1], feet[LEGS, 1], atol=1e-15)
    assert np.allclose(p_des[LEGS, 2], feet[LEGS, 2] + P.stub_lift, atol=1e-15)
    assert np.array_equal(down[LEGS, 2], p_des[LEGS, 2])   # Down descends from there
    assert np.array_equal(path[LEGS, :2], feet[LEGS, :2])  # the path goes on from the foot
    # After stub_time the path's target stands again, still at the raised height.
    p_des, _ = swing(r, t0 + P.stub_delay + P.stub_time, 0.15, feet, stuck,
                     *path_state(feet, 0.0), low)
    assert not r.holding(LEGS)
    assert np.allclose(p_des[LEGS, 0], P_NOM[LEGS, 0] + 0.06, atol=1e-15)
    assert np.allclose(p_des[LEGS, 2], feet[LEGS, 2] + P.stub_lift, atol=1e-15)


def test_a_stub_raises_the_target_at_most_max_swing_rise_above_the_nominal_foot():
    feet = P_NOM.copy()
    feet[LEGS, 2] += 0.07                        # already high
    r = released(feet)
    for t in (1.0, 1.0 + P.stub_delay):
        p_des, _ = swing(r, t, 0.1, feet, np.zeros((6, 3)), *path_state(feet, 0.1), 0.0)
    assert np.allclose(p_des[LEGS, 2], P_NOM[LEGS, 2] + P.max_swing_rise, atol=1e-15)


@pytest.mark.parametrize("ahead, speed", [
    (P.stub_error - 0.001, 0.0),                 # close enough to its path point
    (P.stub_error + 0.05, P.stub_speed + 0.01),  # far, but catching up
])
def test_a_foot_near_its_path_or_catching_up_is_not_stubbed(ahead, speed):
    feet = P_NOM.copy()
    r = released(feet)
    vel = np.zeros((6, 3))
    vel[:, 0] = speed                            # toward the path point (+x)
    for k in range(30):
        swing(r, 1.0 + 0.002 * k, 0.1, feet, vel, *path_state(feet, ahead))
    assert r.stubs == 0 and not r.holding(LEGS)


def test_early_touchdown_needs_every_swing_foot_down_past_half_the_swing():
    r, _ = lifted()
    down = np.ones(6, dtype=bool)
    assert not r.early_touchdown(LEGS, down, 0.49)
    one_up = down.copy()
    one_up[LEGS[1]] = False
    assert not r.early_touchdown(LEGS, one_up, 0.9)
    assert r.early_touchdown(LEGS, down, 0.5)
    assert r.early == 1


def test_a_foot_that_reaches_its_down_target_in_the_air_searches_downward():
    r, _ = lifted()
    target_z = P_NOM[:, 2] - P.down_depth
    feet = P_NOM.copy()
    feet[:, 2] = target_z + P.search_margin + 0.001      # above the margin: no search
    air = np.zeros(6, dtype=bool)
    p_des = P_NOM.copy()
    p_des[:, 2] = target_z
    r.down(LEGS, 1.0, p_des, feet, air)
    assert np.array_equal(p_des[:, 2], target_z)
    feet[:, 2] = target_z + P.search_margin              # within it: the search starts
    for t, extra in ((1.0, 0.0), (1.1, 0.1 * P.search_speed), (5.0, P.search_depth)):
        p_des[:, 2] = target_z
        r.down(LEGS, t, p_des, feet, air)
        assert np.allclose(p_des[LEGS, 2], target_z[LEGS] - extra, atol=1e-15), t
        others = np.setdiff1d(np.arange(6), LEGS)
        assert np.array_equal(p_des[others, 2], target_z[others])
    touching = np.ones(6, dtype=bool)                    # a foot on the ground: as planned
    p_des[:, 2] = target_z
    r.down(LEGS, 6.0, p_des, feet, touching)
    assert np.array_equal(p_des[:, 2], target_z)
