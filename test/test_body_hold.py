"""The heading hold and path spring (core.body_hold), tick by tick against hand-worked values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexapod_vmc.core.body_hold import BodyHold, HoldGains, hold_kernel

DT = 0.002


def run(hold: BodyHold, ticks: int, pose=(0.0, 0.0, 0.0), v_des=(0.0, 0.0), w_des=0.0,
        t0: float = 0.0, along_x: bool = True) -> np.ndarray:
    """Tick the kernel with the body fixed at pose (x, y, yaw); the last (f_x, f_y, n_z)."""
    out = np.empty(3)
    for k in range(ticks):
        hold_kernel(*hold.terms(), hold.memory, t0 + k * DT, pose[0], pose[1], pose[2],
                    v_des[0], v_des[1], w_des, along_x, out)
    return out


def test_the_set_points_integrate_the_commanded_motion():
    # A body held still while 0.1 m/s and 0.05 rad/s are commanded for 0.2 s (101 ticks,
    # 100 intervals): the set points are 0.02 m and 0.01 rad ahead.
    out = run(BodyHold(), 101, v_des=(0.1, 0.0), w_des=0.05)
    assert out == pytest.approx([300.0 * 0.02, 0.0, 20.0 * 0.01], abs=1e-9)


def test_the_springs_act_in_the_heading_frame():
    # Body facing +y: a set point 0.02 m ahead along its heading is a force along {H} x.
    out = run(BodyHold(), 101, pose=(1.0, 2.0, math.pi / 2), v_des=(0.0, 0.1))
    assert out == pytest.approx([0.0, 300.0 * 0.02, 0.0], abs=1e-9)


def test_no_wind_up_the_set_points_stay_within_their_limits():
    # 1 s of 0.1 m/s and 0.5 rad/s against a body that does not move: 0.1 m and 0.5 rad
    # asked for, 0.04 m and 0.25 rad kept.
    hold = BodyHold()
    out = run(hold, 501, v_des=(0.0, -0.1), w_des=-0.5)
    assert out == pytest.approx([0.0, -300.0 * 0.04, -20.0 * 0.25], abs=1e-9)
    # Commanding nothing more, the springs stay where the limits left them.
    assert run(hold, 10, t0=1.002) == pytest.approx(out, abs=1e-9)


def test_the_heading_error_is_wrapped():
    # Body at yaw pi - 0.01 with its set point 0.02 rad further on (across +-pi).
    hold = BodyHold()
    run(hold, 1, pose=(0.0, 0.0, math.pi - 0.01))
    out = run(hold, 100, pose=(0.0, 0.0, math.pi - 0.01), w_des=0.1, t0=DT)
    assert out[2] == pytest.approx(20.0 * 0.02, abs=1e-9)
    out = run(hold, 1, pose=(0.0, 0.0, -math.pi + 0.01), t0=102 * DT)
    assert out[2] == pytest.approx(0.0, abs=1e-9)


def test_the_clock_going_back_or_a_reset_starts_afresh():
    hold = BodyHold()
    assert np.abs(run(hold, 101, v_des=(0.1, 0.0), t0=5.0)).max() > 1.0
    assert run(hold, 1, pose=(3.0, 0.0, 0.5), t0=0.0) == pytest.approx([0, 0, 0], abs=1e-12)
    run(hold, 101, v_des=(0.1, 0.0), t0=0.0)
    hold.reset()
    assert run(hold, 1, pose=(7.0, 1.0, 0.0), t0=9.0) == pytest.approx([0, 0, 0], abs=1e-12)


def test_under_balancing_the_path_spring_acts_along_y_only():
    # Eq. 6.1 sets the x force: the set point stays level with the body along {H} x, so
    # 1 s of (0.1, 0.02) m/s asked for gives no x force and the whole y spring (0.02 m).
    hold = BodyHold()
    out = run(hold, 501, pose=(0.0, 0.0, math.pi / 2), v_des=(0.1, 0.02), along_x=False)
    assert out[:2] == pytest.approx([0.0, 300.0 * 0.02], abs=1e-9)


def test_zero_gains_are_the_thesis():
    out = run(BodyHold(HoldGains(k_heading=0.0, k_path=0.0)), 101, v_des=(0.3, 0.1),
              w_des=0.4)
    assert out == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)


def test_bad_gains_are_refused_with_their_name():
    with pytest.raises(ValueError, match="k_path"):
        BodyHold(HoldGains(k_path=-1.0))
    with pytest.raises(ValueError, match="max_heading_error"):
        BodyHold(HoldGains(max_heading_error=float("nan")))
