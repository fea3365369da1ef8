"""The state estimator (hexapod_vmc.core.state_estimator): IMU, encoders and foot switches.

Hand-built cases (a still, tilted body; feet at rest under a moving body, their joint rates
from the rigid-body relation) and every thesis walk with the estimator beside the loop
(scenario_runs: the loop is driven by the true state, the estimator sees only encoders,
foot switches and an ideal IMU), scored against the issue's figures for Fig. 6-2; then
the estimator in the loop (the planner and controller driven from it, noisy IMU):
test_walking and test_pendulum assert every thesis scenario's criteria on those runs,
this module the estimate's figures and that the loop really uses it.
"""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from scenario_runs import SCENARIOS, fetch, need, prefetch, run
from scipy.spatial.transform import Rotation

from hexapod_bringup.scenario.inprocess import run_inprocess
from hexapod_bringup.scenario.spec import load_scenario
from hexapod_common.kinematics import LegKinematics
from hexapod_common.robot_config import RobotConfig
from hexapod_sim.sensors import Imu, ImuParams, RobotSensors, imu_reading
from hexapod_sim.simulator import HexapodSim, SimConfig
from hexapod_vmc.core.state_estimator import (
    Estimate,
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
need(*THESIS_WALKS, "tracking_circle_pendulum", sources=("estimator",))


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


class ReferenceEstimator:
    """The estimator in numpy (rotations by scipy): what the compiled tick is checked against."""

    def __init__(self, robot: RobotConfig, params: EstimatorParams | None = None) -> None:
        self.kinematics = LegKinematics.from_config(robot)
        self.foot_radius = robot.foot_radius
        self.params = params or EstimatorParams()
        self.reset()

    def reset(self, R_WB: np.ndarray | None = None, height: float | None = None,
              p_xy=(0.0, 0.0)) -> None:
        """Start afresh: level (or ``R_WB``), at rest, at ``p_xy``; the height from the feet."""
        self.R_WB = np.eye(3) if R_WB is None else np.array(R_WB, dtype=float)
        self.v_B = np.zeros(3)
        self.height = height
        self.p_xy = np.array(p_xy, dtype=float)
        self.time: float | None = None
        self.started = False        # the first stance tick takes the kinematic velocity
        self.body_accel_B = np.zeros(3)  # the body's acceleration in {B} (dv_B/dt + w_B x v_B)
        self.gyro_B: np.ndarray | None = None   # the last gyro reading
        self.f_B: np.ndarray | None = None      # the last accelerometer reading

    def update(self, time: float, q, qd, contact, gyro_B, accel_B) -> Estimate:
        """Advance the estimate to ``time`` with one tick's sensor readings (module docstring)."""
        p = self.params
        q = np.asarray(q, dtype=float).reshape(-1, 3)
        qd = np.asarray(qd, dtype=float).reshape(-1, 3)
        stance = np.asarray(contact, dtype=bool)
        w_B = np.asarray(gyro_B, dtype=float)
        f_B = np.asarray(accel_B, dtype=float)
        dt = 0.0 if self.time is None else float(time) - self.time
        if dt < 0.0:
            raise ValueError(f"time went back from {self.time} to {time} s; reset() first")
        self.time = float(time)
        up_B = self.R_WB.T[:, 2]                    # world z seen in {B}
        # Attitude: gyro, with roll and pitch pulled toward the measured gravity direction:
        # the specific force less the body's own acceleration over the same tick (the last
        # two velocity estimates, the tick before this one: so the last reading), which
        # leaves g along world up.
        # Over the tick the body turned at about the mean of the last two gyro readings.
        w = 0.5 * (w_B + self.gyro_B) if self.gyro_B is not None else w_B.copy()
        self.gyro_B = w_B.copy()
        g_B = (self.f_B if self.f_B is not None else f_B) - self.body_accel_B
        self.f_B = f_B.copy()
        g_norm = math.sqrt(float(g_B @ g_B))
        if p.attitude_gain > 0.0 and g_norm > 1e-6:
            w += p.attitude_gain * np.cross(g_B / g_norm, up_B)
        self.R_WB = self.R_WB @ Rotation.from_rotvec(w * dt).as_matrix()
        up_B = self.R_WB.T[:, 2]
        # Velocity: the IMU's prediction, pulled toward the stance feet's kinematics.
        v_before, was_started = self.v_B, self.started
        self.v_B = self.v_B + dt * (f_B - G * up_B - np.cross(w_B, self.v_B))
        p_BF, j_v = self.kinematics.foot_positions_and_swing_jacobians(q)
        v_kin = kinematic_velocity(p_BF, j_v, qd, w_B, stance)
        if v_kin is not None:
            gain = min(1.0, p.velocity_gain * dt) if self.started else 1.0
            self.v_B = self.v_B + gain * (v_kin - self.v_B)
            self.started = True
        if dt > 0.0 and was_started:       # (not the jump to the first feet's velocity)
            self.body_accel_B = (self.v_B - v_before) / dt + np.cross(w_B, self.v_B)
        v_W = self.R_WB @ self.v_B
        # Height above the stance feet's ground, else the vertical velocity integrated.
        if stance.any():
            depth = -(p_BF[stance] @ self.R_WB.T)[:, 2]
            self.height = float(depth.mean()) + self.foot_radius
        elif self.height is not None:
            self.height += dt * float(v_W[2])
        self.p_xy = self.p_xy + dt * v_W[:2]
        return Estimate(time=self.time, R_WB=self.R_WB.copy(), v_B=self.v_B.copy(),
                        w_B=w_B.copy(), height=float("nan") if self.height is None
                        else self.height, p_xy=self.p_xy.copy())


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


def test_the_compiled_tick_matches_the_numpy_reference():
    """2 s of a 0.3 m/s walk with a noisy IMU: the kernel's estimate equals numpy's."""
    from hexapod_common.conversions import quat_wxyz_to_xyzw
    from hexapod_vmc.core.gait_planner import GaitPlanner
    from hexapod_vmc.core.measurement import measurement_from_state
    from hexapod_vmc.core.walking_controller import WalkingController

    robot = RobotConfig()
    sim = HexapodSim(robot, SimConfig())
    planner, ctl = GaitPlanner(robot), WalkingController(robot)
    planner.set_command(0.3, 0.0, 0.0, 0.0)
    est, ref, imu, previous = StateEstimator(robot), ReferenceEstimator(robot), Imu(), None
    for _ in range(1000):
        s = sim.state()
        gyro, accel = imu.read(previous, s)
        previous = s
        a = est.update(s.time, s.q, s.qd, s.contact, gyro, accel)
        b = ref.update(s.time, s.q, s.qd, s.contact, gyro, accel)
        np.testing.assert_allclose(a.R_WB, b.R_WB, atol=1e-9)
        np.testing.assert_allclose(a.v_B, b.v_B, atol=1e-9)
        np.testing.assert_allclose(a.p_xy, b.p_xy, atol=1e-9)
        assert (math.isnan(a.height) and math.isnan(b.height)) or abs(a.height - b.height) < 1e-9
        meas = measurement_from_state(s.time, s.q, s.qd, s.p_WB[2], quat_wxyz_to_xyzw(s.quat_WB),
                                      s.v_B, s.w_B, s.contact)
        sim.step(ctl.update(meas, planner.update(meas)).torques)
    assert a.p_xy[0] > 0.2                              # it walked


def test_warm_up_loads_the_estimator_kernels_so_the_first_estimate_compiles_nothing():
    """After warm_up_estimator (the node's start-up) a walk's first estimate loads nothing.

    In a new process, warm_up_estimator leaves a compiled signature on each kernel the estimate
    calls, and the first estimate of a real robot's readings (the simulator's, a different
    robot pose) then compiles or loads no kernel: before, the node's first estimate took the
    ~0.5-3 s of numba's set-up inside the control loop.
    """
    code = textwrap.dedent("""
        from numba.core.dispatcher import Dispatcher
        from hexapod_common import kinematics
        from hexapod_common.robot_config import RobotConfig
        from hexapod_sim.simulator import HexapodSim
        from hexapod_sim.sensors import RobotSensors
        from hexapod_vmc.core import state_estimator
        robot = RobotConfig()
        state_estimator.warm_up_estimator(robot)
        print("estimator_kernel", len(state_estimator.estimator_kernel.signatures))
        print("foot_kinematics_kernel", len(kinematics.foot_kinematics_kernel.signatures))
        sim = HexapodSim(robot)
        sensors = RobotSensors(sim.config.control_period)
        for _ in range(20):
            sim.step([0.0] * 18)
        s = sim.state()
        r = sensors.read(s)
        compiled = []
        original = Dispatcher._compile_for_args
        def counting(self, *args, **kwargs):
            compiled.append(self.py_func.__name__)
            return original(self, *args, **kwargs)
        Dispatcher._compile_for_args = counting
        e = state_estimator.StateEstimator(robot).update(s.time, r.q, r.qd, r.contact, r.gyro,
                                                         r.accel)
        print("compiled_in_first_estimate", len(compiled))
        print("height_finite", int(e.height == e.height))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=300).stdout
    counts = dict(line.split() for line in out.splitlines())
    assert int(counts["estimator_kernel"]) >= 1, counts
    assert int(counts["foot_kinematics_kernel"]) >= 1, counts
    assert counts["compiled_in_first_estimate"] == "0", counts
    assert counts["height_finite"] == "1", counts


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

    These are the run's metrics["estimation"] (metrics.json): a run from the truth scores
    this estimator beside the loop (run_inprocess; the ros backend the same, from the
    recorded sensors, test_ros_walking). Measured 0.0054 rad, 0.0035 m/s, 0.7 % (seeds
    1-3: 0.0041-0.0158 rad; the accelerometer's bias tilts the estimate by about bias / g).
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
    """Every thesis walk: attitude RMS <= 0.015 rad, velocity RMS <= 0.04 m/s, height 5 mm.

    (Measured: at most 0.0009 rad and 0.0088 m/s up to 0.5 m/s; 0.012 rad and 0.028 m/s at
    top speed, 0.8 m/s. Before the accelerometer was aligned with the body acceleration of
    its own tick: 0.0071 rad and 0.0089 m/s; 0.020 rad and 0.039 m/s; bounds 0.03, 0.06.)
    """
    f = run(name)["estimation"]
    assert f["attitude_rms"] <= 0.015, f
    assert f["velocity_rms"] <= 0.04, f
    assert f["height_rms"] <= 0.005, f


def test_with_the_estimator_in_the_loop_fig6_2_meets_the_issue_figures():
    """Fig. 6-2 driven from the estimator (noisy IMU, seed 0): its estimate, scored.

    Attitude RMS <= 0.01 rad, velocity RMS <= 0.03 m/s, drift <= 5 % of the distance;
    and the walk itself as from the truth (test_walking asserts its criteria).
    """
    r = run("fig6_2_straight_steps", "estimator")
    f = r["estimation_noisy"]
    assert f["distance"] > 3.0, f
    assert f["attitude_rms"] <= 0.01, f
    assert f["velocity_rms"] <= 0.03, f
    assert f["drift_per_distance"] <= 0.05, f
    assert f["height_rms"] <= 0.005, f
    truth = run("fig6_2_straight_steps")["metrics"]
    assert r["metrics"]["speed_mean"] == pytest.approx(truth["speed_mean"], rel=0.02)


@pytest.mark.parametrize("name", THESIS_WALKS + ["tracking_circle_pendulum"])
def test_with_the_estimator_in_the_loop_every_thesis_walk_estimates_well(name):
    """Every thesis walk driven from the estimator: attitude 0.015 rad, velocity 0.045 m/s RMS.

    (Measured: top speed, 0.8 m/s, 0.0077 rad and 0.031 m/s; every other walk within 0.0095
    rad and 0.009 m/s. Before the accelerometer alignment top speed read 0.023 rad and
    0.067 m/s, and the bounds were 0.03 and 0.08.)
    """
    r = run(name, "estimator")
    f = r["estimation_noisy"]
    assert not r["metrics"]["fell"], r["metrics"]["fell_at"]
    assert f["attitude_rms"] <= 0.015, f
    assert f["velocity_rms"] <= 0.045, f
    assert f["height_rms"] <= 0.005, f


def test_the_loop_runs_from_the_estimate_it_is_given():
    """The truth passed as the estimate walks as the truth; a height 1 cm high lowers the body.

    The truth as the estimate: x and z as the truth run's to 1e-9 m; y and the yaw, which
    in this mirror-symmetric walk only rounding sets (the orientation goes through a
    quaternion, as on /odom: 1e-18 apart), drift as far the other way (0.27 mm and 0.0026
    rad each; asserted: 1 mm and 0.01 rad apart at most). The body height's spring acts
    on the estimate, so an estimate that reads 1 cm high walks the body 1 cm lower
    (within 2 mm).
    """
    sc = load_scenario(SCENARIOS / "fig6_1_backward.yaml")
    _, base = run_inprocess(sc)

    def truth(s, dz=0.0):
        return Estimate(s.time, s.R_WB, s.v_B, s.w_B, float(s.p_WB[2]) + dz, s.p_WB[:2].copy())
    _, same = run_inprocess(sc, estimate=truth)
    for key in ("x", "z"):
        np.testing.assert_allclose(same[key], base[key], atol=1e-9, err_msg=key)
    assert np.abs(same["y"] - base["y"]).max() <= 0.001
    assert np.abs(same["qz"] - base["qz"]).max() <= 0.005      # sin(yaw / 2)
    m, high = run_inprocess(sc, estimate=lambda s: truth(s, 0.01))
    t = high["t"]
    assert not m["fell"]
    lowered = np.mean(base["z"][t > 2.0]) - np.mean(high["z"][t > 2.0])
    assert lowered == pytest.approx(0.01, abs=0.002), lowered
    assert m["speed_mean"] == pytest.approx(0.2, rel=0.05)


def test_the_quaternion_of_a_rotation_is_scipys_and_round_trips():
    """quat_xyzw_from_rotation (the estimator node's /odom orientation) against scipy.

    2000 random rotations and the four branches' edge cases (half turns about each axis):
    the quaternion equals scipy's (sign chosen with w >= 0) to 1e-12, and
    rotation_from_quat_xyzw of it gives the matrix back to 1e-12.
    """
    from hexapod_common.conversions import quat_xyzw_from_rotation, rotation_from_quat_xyzw

    rs = list(Rotation.random(2000, random_state=3).as_matrix())
    rs += [Rotation.from_rotvec(np.pi * np.eye(3)[i]).as_matrix() for i in range(3)]
    rs += [np.eye(3)]
    for R in rs:
        q = np.array(quat_xyzw_from_rotation(R))
        ref = Rotation.from_matrix(R).as_quat()
        if q[3] < 1e-12:        # w = 0: q and -q are both valid; compare up to the sign
            ref = ref if np.dot(ref, q) >= 0 else -ref
        else:
            ref = ref if ref[3] >= 0 else -ref
        np.testing.assert_allclose(q, ref, atol=1e-12)
        np.testing.assert_allclose(rotation_from_quat_xyzw(*q), R, atol=1e-12)


def test_encoders_quantise_the_angles_and_difference_them_through_a_low_pass():
    """Encoders: angles to whole counts; rates the differences, filtered first-order.

    Checked against the formulas on a joint swept at 1 rad/s for 0.1 s: the read angle is
    a whole number of 2 pi / 4096 and within half a count of the truth; the rate follows
    1 - exp(-t / tau) of the sweep rate within the quantisation's share.
    """
    from hexapod_sim.sensors import EncoderParams, Encoders

    sim = HexapodSim(RobotConfig(), SimConfig())
    s = sim.state()
    enc = Encoders(EncoderParams(counts_per_rev=4096, velocity_time_constant=0.004))
    step = 2 * math.pi / 4096
    q0 = s.q.copy()
    for k in range(51):
        t = 0.002 * k
        state = type(s)(**{**s.__dict__, "time": t, "q": q0 + 1.0 * t})
        q, qd = enc.read(state)
        np.testing.assert_allclose(q / step, np.round(q / step), atol=1e-9)
        assert np.abs(q - state.q).max() <= step / 2 + 1e-12
        if k == 0:
            assert not qd.any()                         # the first reading: at rest
    expected = 1.0 - math.exp(-0.1 / 0.004)             # of the 1 rad/s sweep after 0.1 s
    assert np.abs(qd - expected).max() <= step / 0.002 * 0.5 + 1e-9
    exact = Encoders(EncoderParams(counts_per_rev=0, velocity_time_constant=0.0))
    exact.read(s)
    moved = type(s)(**{**s.__dict__, "time": 0.002, "q": s.q + 0.001})
    q, qd = exact.read(moved)
    np.testing.assert_array_equal(q, moved.q)
    np.testing.assert_allclose(qd, 0.5, rtol=1e-9)
    with pytest.raises(ValueError, match="counts_per_rev"):
        EncoderParams(counts_per_rev=-1)


def test_a_walk_from_the_estimator_with_encoders_walks():
    """Fig. 6-1 backward (0.2 m/s) from the estimator fed the default Encoders and IMU.

    The planner and the controller get the encoders' angles and rates too (run_inprocess
    takes them from the estimate). At top speed the same readings make the walk fall
    (README), so options.estimator uses exact angles and rates.
    """
    from hexapod_bringup.scenario.estimation import EstimatorBeside
    from hexapod_sim.sensors import EncoderParams

    sc = load_scenario(SCENARIOS / "fig6_1_backward.yaml")
    est = EstimatorBeside(sensors=RobotSensors(sc.simulator.control_period, ImuParams(),
                                               EncoderParams(enabled=True)))
    m, _ = run_inprocess(sc, estimate=est)
    assert not m["fell"], m["fell_at"]
    assert m["speed_mean"] == pytest.approx(0.2, rel=0.15)
    f = est.figures(sc.settle_time)
    assert f["attitude_rms"] <= 0.01 and f["velocity_rms"] <= 0.03, f


def _fast_walk_from_seed(job: tuple[str, int]) -> tuple[tuple[str, int], dict]:
    from hexapod_bringup.scenario.estimation import EstimatorBeside

    name, seed = job
    sc = load_scenario(SCENARIOS / f"{name}.yaml")
    beside = EstimatorBeside(sensors=RobotSensors(sc.simulator.control_period,
                                                  ImuParams(seed=seed)))
    metrics, _ = run_inprocess(sc, estimate=beside)
    return job, {"fell": metrics["fell"], "fell_at": metrics["fell_at"],
                 "speed_mean": metrics["speed_mean"], **beside.figures(sc.settle_time)}


# 0.8 m/s on the thesis' floor and on friction 0.6, from the estimator, IMU seeds 0-3; in
# the session's background pool with the scenario runs.
prefetch("fast_walks_from_seeds", _fast_walk_from_seed,
         {(name, seed): (name, seed) for name in ("top_speed", "mu06_top_speed")
          for seed in range(4)},
         seconds=lambda job: load_scenario(SCENARIOS / f"{job[0]}.yaml").duration)


@pytest.fixture(scope="module")
def fast_walks_from_seeds():
    return {job: r for job, r in fetch("fast_walks_from_seeds").values()}


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("name", ["top_speed", "mu06_top_speed"])
def test_the_fast_walks_from_the_estimator_stand_on_every_imu_seed(fast_walks_from_seeds,
                                                                   name, seed):
    """0.8 m/s from the estimator, IMU seeds 0-3: no fall, 0.8 m/s +-5 %, a good estimate.

    Before the accelerometer was aligned with the body acceleration of its own tick
    (state_estimator's module docstring), top speed fell on seed 2 and friction 0.6 on
    every seed (./dev bench estimator_seeds).
    """
    r = fast_walks_from_seeds[(name, seed)]
    assert not r["fell"], r["fell_at"]
    assert r["speed_mean"] == pytest.approx(0.8, rel=0.05)
    assert r["attitude_rms"] <= 0.03, r
    assert r["velocity_rms"] <= 0.05, r
