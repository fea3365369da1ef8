"""Pendulum balancing while walking (thesis §6.1, eq. 6.1) with LQR gains."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest
from scenario_runs import SOURCES, fetch, need, prefetch, ros_and_inprocess
from scenario_runs import run as scenario_run

from hexapod_vmc.core.pendulum_balance import BalanceParams, linear_model, lqr_gains

PENDULUM_WALKS = ("fig6_5_pendulum_straight", "fig6_6_pendulum_diamond",
                  "fig6_7_pendulum_complex", "tracking_circle_pendulum")
need(*PENDULUM_WALKS, sources=SOURCES)


#: Short walks through the three node processes (lockstep), compared with the in-process loop.
THROUGH_THE_NODES = {
    "balancing": textwrap.dedent("""
        name: pend_short
        duration: 3.0
        settle_time: 1.0
        timeline:
          - {t: 0.0, speed: 0.2, heading: 0.0, turn_rate: 0.0}
        simulator: {pendulum: true}
        options: {balance: true}
    """),
    "tracking": textwrap.dedent("""
        name: track_short
        duration: 3.0
        settle_time: 1.0
        timeline:
          - {t: 0.0, speed: 0.0, heading: 0.0, turn_rate: 0.0}
        simulator: {pendulum: true, target_path: circle, target_center: [1.0, 0.5],
                    target_radius: 0.5, target_speed: 0.1}
        options: {balance: true, track: true}
    """),
}


# Neither run scores the estimator.
prefetch("through_the_nodes", ros_and_inprocess,
         {name: (text, False) for name, text in THROUGH_THE_NODES.items()}, seconds=3.0,
         ros=True)


@pytest.fixture(params=SOURCES)
def source(request) -> str:
    """Return where the loop's body state came from: the truth, or the estimator."""
    return request.param


def run(name: str, source: str = "truth"):
    """Return (metrics, arrays) of the scenario's run of this session (scenario_runs)."""
    r = scenario_run(name, source)
    return r["metrics"], r["arrays"]


@pytest.mark.parametrize("name", PENDULUM_WALKS)
def test_the_fall_detector_never_fires_while_balancing(name, source):
    assert not run(name, source)[1]["fallen"].any()


def test_linear_model_and_lqr_gains():
    """The upright pendulum is unstable, and the LQR stabilises it optimally.

    The upright pendulum on the robot is unstable with the pole sqrt(g (M + m) / (M L)) (hand
    derivation: 9.81 * 3.98 / (3.8 * 0.3) -> 5.852 rad/s); the LQR closes the loop stably, and its
    gains satisfy the Riccati optimality condition.
    """
    from scipy.linalg import solve_continuous_are

    p = BalanceParams()
    a, b = linear_model(p)
    poles = np.sort(np.linalg.eigvals(a).real)
    assert poles[-1] == pytest.approx(math.sqrt(9.81 * 3.98 / (3.8 * 0.3)), rel=1e-9)
    k = lqr_gains(p)
    assert np.all(np.linalg.eigvals(a - b @ k[None, :]).real < 0)
    q = np.diag([p.q_position, p.q_velocity, p.q_offset, p.q_offset_rate])
    x = solve_continuous_are(a, b, q, np.array([[p.r_force]]))
    residual = a.T @ x + x @ a - x @ b @ b.T @ x / p.r_force + q
    assert np.abs(residual).max() <= 1e-6 * np.abs(q).max()
    # F = -K s grows with the bob's forward offset and its rate: the body is driven under
    # the bob (in eq. 6.1's printed form, F = ... + k1 (-x_pend) + k2 (-xdot_pend), this
    # means k1 = K[2] and k2 = K[3] are negative with x_pend measured toward +x).
    assert -k[2] > 0 and -k[3] > 0


def test_bad_weights_are_refused():
    with pytest.raises(ValueError, match="parameter 'r_force' = 0.0 is outside"):
        from hexapod_vmc.core.pendulum_balance import PendulumBalancer
        PendulumBalancer(BalanceParams(enabled=True, r_force=0.0))


def test_fig6_5_straight_with_pendulum(source):
    m, a = run("fig6_5_pendulum_straight", source)
    t, angle = a["t"], a["pendulum"]
    assert not m["fell"]
    assert np.abs(angle).max() < 0.3                        # never falls
    assert np.abs(angle).max() <= 0.055                     # the thesis' peak
    assert np.abs(angle[t > 3.0]).max() <= 0.02             # then small
    assert m["speed_mean"] == pytest.approx(0.2, rel=0.10)
    # Non-minimum-phase start: the robot first moves backward.
    assert a["x"][t < 0.5].min() < 0.0 < a["x"][-1]


def test_fig6_6_diamond_with_pendulum(source):
    m, a = run("fig6_6_pendulum_diamond", source)
    assert not m["fell"] and np.abs(a["pendulum"]).max() < 0.3
    # Each leg of the diamond is walked in its direction (world frame; no turning).
    t = a["t"]
    for seg in m["segments"]:
        sel = (t >= seg["t_start"] + 1.5) & (t < seg["t_end"])
        dx = a["x"][sel][-1] - a["x"][sel][0]
        dy = a["y"][sel][-1] - a["y"][sel][0]
        heading = seg["command"][1]
        assert abs(math.remainder(math.atan2(dy, dx) - heading, 2 * math.pi)) <= 0.35
    assert m["displacement"] <= 0.3                         # a closed diamond
    assert abs(m["final_yaw"]) <= 0.1


def test_fig6_7_complex_path_with_pendulum(source):
    m, a = run("fig6_7_pendulum_complex", source)
    assert not m["fell"] and np.abs(a["pendulum"]).max() < 0.3
    assert m["turn_rate_rmse"] <= 0.2                        # turn rate tracked
    loop = [s for s in m["segments"] if s["t_start"] == 0.5][0]
    assert loop["turn_rate_mean"] == pytest.approx(0.75, rel=0.15)


@pytest.mark.ros
@pytest.mark.prefetched
def test_balancing_through_the_ros_nodes_matches_inprocess():
    (ros_m, ros_a), (inp_m, inp_a) = fetch("through_the_nodes")["balancing"]
    assert ros_m["late_commands"] == 0          # every tick planned with its command
    assert not ros_m["fell"] and np.abs(ros_a["pendulum"]).max() <= 0.055
    np.testing.assert_allclose(ros_a["pendulum"], inp_a["pendulum"], atol=1e-9)
    np.testing.assert_allclose(ros_a["x"], inp_a["x"], atol=1e-9)


def test_tracking_a_target_on_a_circle_with_the_pendulum(source):
    """Target on a 0.5 m circle at 0.1 m/s; the robot faces and follows it, pendulum on."""
    m, a = run("tracking_circle_pendulum", source)
    assert not m["fell"] and np.abs(a["pendulum"]).max() < 0.3
    assert m["bearing_error_rms"] <= 0.15                   # after the 5 s settle time
    # It follows: after settling, the target stays near the follow distance (0.5 m).
    t = a["t"]
    dist = np.hypot(a["target_x"] - a["x"], a["target_y"] - a["y"])[t > 5.0]
    assert dist.max() <= 0.8


@pytest.mark.ros
@pytest.mark.prefetched
def test_tracking_through_the_ros_nodes_matches_inprocess():
    (ros_m, ros_a), (inp_m, inp_a) = fetch("through_the_nodes")["tracking"]
    assert not ros_m["fell"]
    assert abs(ros_a["cmd_turn"]).max() > 0.1              # tracking did turn the robot
    for key in ("x", "y", "pendulum", "cmd_turn", "target_x"):
        np.testing.assert_allclose(ros_a[key], inp_a[key], atol=1e-9, err_msg=key)
