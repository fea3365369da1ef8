"""The state estimator (hexapod_vmc.core.state_estimator): IMU, encoders and foot switches.

Hand-built cases (a still, tilted body; feet at rest under a moving body, their joint rates
from the rigid-body relation) and every thesis walk with the estimator beside the loop
(scenario_runs: the loop is driven by the true state, the estimator sees only encoders,
foot switches and an ideal IMU), scored against the issue's figures for Fig. 6-2.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scenario_runs import need, run

from hexapod_common.kinematics import LegKinematics
from hexapod_common.robot_config import RobotConfig
from hexapod_sim.sensors import Imu, ImuParams, imu_reading
from hexapod_sim.simulator import HexapodSim, SimConfig
from hexapod_vmc.core.state_estimator import (
    EstimatorParams,
    StateEstimator,
    kinematic_velocity,
)

G = 9.81
THESIS_WALKS = ["fig6_1_sideways", "fig6_1_backward", "fig6_1_diagonal", "fig6_1_arc",
                "fig6_1_turn_on_spot", "fig6_2_straight_steps", "fig6_3_circle_facing_centre",
                "top_speed", "fig6_5_pendulum_straight", "fig6_6_pendulum_diamond",
                "fig6_7_pendulum_complex"]
need(*THESIS_WALKS)


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def nominal_q() -> np.ndarray:
    robot = RobotConfig()
    return HexapodSim(robot, SimConfig()).nominal_joint_angles().reshape(6, 3)


def test_a_still_tilted_body_is_found_from_the_accelerometer():
    """Started level, a body held still at roll 0.1, pitch -0.05 rad converges to its tilt.

    Then feet at rest bring the velocity (the IMU's alone until then) back to 0.
    """
    R_true = rot_x(0.1) @ rot_y(-0.05)
    f_B = R_true.T @ np.array([0.0, 0.0, G])           # what an accelerometer at rest reads
    est = StateEstimator(RobotConfig(), EstimatorParams(attitude_gain=2.0))
    q, qd, no_contact = nominal_q(), np.zeros((6, 3)), np.zeros(6, dtype=bool)
    for k in range(5000):                               # 10 s at 500 Hz
        e = est.update(k * 0.002, q, qd, no_contact, np.zeros(3), f_B)
    up_err = np.linalg.norm(e.R_WB.T[:, 2] - R_true.T[:, 2])
    assert up_err < 1e-6, up_err
    # With no foot down the velocity is the IMU's alone (it drifted while the tilt was
    # wrong); standing feet at rest bring it back to 0 at velocity_gain (20 /s).
    assert np.linalg.norm(e.v_B) > 1e-3
    for k in range(5000, 5500):                         # 1 s on all six feet
        e = est.update(k * 0.002, q, qd, np.ones(6, dtype=bool), np.zeros(3), f_B)
    np.testing.assert_allclose(e.v_B, 0.0, atol=1e-6)


def test_feet_at_rest_give_the_body_velocity():
    """Each stance foot moves, seen from the body, at -(v + w x p): that gives v back."""
    kin = LegKinematics.from_config(RobotConfig())
    q = nominal_q()
    v, w = np.array([0.3, -0.1, 0.02]), np.array([0.1, 0.2, -0.3])
    p_BF, j_v = kin.foot_positions_and_swing_jacobians(q)
    qd = np.stack([np.linalg.solve(j_v[i], -(v + np.cross(w, p_BF[i]))) for i in range(6)])
    for stance in ([True] * 6, [True, False, True, False, True, False]):
        got = kinematic_velocity(p_BF, j_v, qd, w, np.array(stance))
        np.testing.assert_allclose(got, v, atol=1e-12)
    assert kinematic_velocity(p_BF, j_v, qd, w, np.zeros(6, dtype=bool)) is None


def test_bad_gains_and_time_going_back_are_refused():
    with pytest.raises(ValueError, match="attitude_gain"):
        EstimatorParams(attitude_gain=-1.0)
    with pytest.raises(ValueError, match="velocity_gain"):
        EstimatorParams(velocity_gain=float("nan"))
    est = StateEstimator(RobotConfig())
    q, zero = nominal_q(), np.zeros((6, 3))
    est.update(1.0, q, zero, np.ones(6, dtype=bool), np.zeros(3), np.array([0, 0, G]))
    with pytest.raises(ValueError, match="time went back"):
        est.update(0.5, q, zero, np.ones(6, dtype=bool), np.zeros(3), np.array([0, 0, G]))


def test_on_fig6_2_the_estimate_meets_the_issue_figures():
    """Issue 16's figures for Fig. 6-2, with an ideal IMU (no sensor noise yet).

    Attitude RMS <= 0.01 rad, velocity RMS <= 0.03 m/s, drift <= 5 % of the distance walked.
    """
    f = run("fig6_2_straight_steps")["estimation"]
    assert f["distance"] > 3.0, f                       # it did walk (0.2 / 0.4 / 0.5 m/s)
    assert f["attitude_rms"] <= 0.01, f
    assert f["velocity_rms"] <= 0.03, f
    assert f["drift_per_distance"] <= 0.05, f
    assert f["height_rms"] <= 0.005, f


def test_on_fig6_2_with_imu_noise_and_biases_the_estimate_meets_the_issue_figures():
    """The same with hexapod_sim.sensors.Imu's default noise and biases (seed 0).

    Measured 0.0095 rad, 0.0062 m/s, 1.4 % (seeds 1-3: 0.0058-0.0117 rad; the
    accelerometer's bias tilts the estimate by about bias / g).
    """
    f = run("fig6_2_straight_steps")["estimation_noisy"]
    assert f["attitude_rms"] <= 0.01, f
    assert f["velocity_rms"] <= 0.03, f
    assert f["drift_per_distance"] <= 0.05, f
    assert f["height_rms"] <= 0.005, f


def test_the_imu_noise_is_seeded_and_of_the_declared_size():
    """Same seed, same readings; the noise's spread and the biases as declared."""
    sim = HexapodSim(RobotConfig(), SimConfig())
    s = sim.state()
    a, b = Imu(ImuParams(seed=7)), Imu(ImuParams(seed=7))
    ra = np.array([np.concatenate(a.read(s, s)) for _ in range(20000)])
    rb = np.array([np.concatenate(b.read(s, s)) for _ in range(20000)])
    np.testing.assert_array_equal(ra, rb)
    p = ImuParams()
    ideal = np.concatenate(imu_reading(s, s))
    np.testing.assert_allclose(ra.std(axis=0)[:3], p.gyro_noise, rtol=0.05)
    np.testing.assert_allclose(ra.std(axis=0)[3:], p.accel_noise, rtol=0.05)
    np.testing.assert_allclose(ra.mean(axis=0) - ideal,
                               np.concatenate([a.gyro_bias_B, a.accel_bias_B]), atol=2e-3)
    with pytest.raises(ValueError, match="gyro_noise"):
        ImuParams(gyro_noise=-0.1)


@pytest.mark.parametrize("name", THESIS_WALKS)
def test_in_every_thesis_walk_the_estimate_stays_near_the_truth(name):
    """Every thesis walk: attitude RMS <= 0.03 rad, velocity RMS <= 0.06 m/s, height 5 mm.

    (Measured: at most 0.0071 rad and 0.0089 m/s up to 0.5 m/s; 0.020 rad and 0.039 m/s at
    top speed, 0.8 m/s.)
    """
    f = run(name)["estimation"]
    assert f["attitude_rms"] <= 0.03, f
    assert f["velocity_rms"] <= 0.06, f
    assert f["height_rms"] <= 0.005, f
