"""A state estimator run beside a walk, scored against the simulator's ground truth.

As an ``on_state`` observer of run_inprocess the loop keeps driving the robot from the
true state; as its ``estimate`` the planner and controller run from the estimate instead.
Either way ``EstimatorBeside`` feeds hexapod_vmc's StateEstimator what a robot
would sense (a hexapod_sim.sensors.RobotSensors' IMU, joint encoders and foot switches,
which the loop may share) and records, every tick, how far the estimate is from the truth.
"""

from __future__ import annotations

import numpy as np

from hexapod_common.robot_config import RobotConfig
from hexapod_sim.sensors import RobotSensors
from hexapod_sim.simulator import SimConfig, SimState
from hexapod_vmc.core.state_estimator import Estimate, EstimatorParams, StateEstimator


class EstimatorBeside:
    """Call with each tick's SimState; ``figures`` scores the estimate after a settle time."""

    def __init__(self, robot: RobotConfig | None = None,
                 params: EstimatorParams | None = None,
                 sensors: RobotSensors | None = None) -> None:
        """Read every sensor from ``sensors``.

        None: an ideal IMU, the exact joints and contact (at SimConfig's default control
        period).
        """
        self.robot = robot or RobotConfig()
        self.sensors = sensors or RobotSensors(SimConfig().control_period)
        self.estimator = StateEstimator(self.robot, params)
        self.started = False
        # Every tick's time, estimate (R_WB, v_B, height, p_xy) and truth (the same): the
        # errors are computed once, for all ticks, in figures (error_rows).
        self.ticks: list[tuple] = []

    def __call__(self, s: SimState) -> Estimate:
        """Estimate the body state at ``s`` from its sensor readings; record the errors."""
        if not self.started:
            self.started = True
            # Started where the robot is, at its standing height until a foot switch reads
            # contact (none does before the simulator's first step).
            self.estimator.reset(s.R_WB, self.robot.nominal_height, s.p_WB[:2])
        # The time as a message stamp carries it (the tick's), as the node sees it.
        t = s.stamp_ns * 1e-9
        r = self.sensors.read(s)
        e = self.estimator.update(t, r.q, r.qd, r.contact, r.gyro, r.accel)
        self.ticks.append((t, np.array(e.R_WB, dtype=float), np.array(e.v_B, dtype=float),
                           float(e.height), np.array(e.p_xy, dtype=float),
                           np.array(s.R_WB, dtype=float), np.array(s.v_B, dtype=float),
                           float(s.p_WB[2]), np.array(s.p_WB[:2], dtype=float)))
        return e

    def figures(self, settle_time: float) -> dict:
        """RMS errors after ``settle_time`` [s] and the position drift per metre walked.

        attitude_rms [rad] (the angle between estimated and true orientation), of it
        tilt_rms (roll and pitch: the angle between the estimated and true world up seen
        in {B}) and yaw_rms (the heading, which only the gyro gives),
        velocity_rms [m/s] (norm of the {B} velocity error), height_rms [m], and
        drift_per_distance: the final horizontal position error over the path length.
        """
        return estimation_figures(error_rows(self.ticks), settle_time)


def error_rows(ticks: list[tuple]) -> np.ndarray:
    """Every tick's errors of an estimate against the truth (estimation_figures' rows).

    ``ticks``: per tick (time [s], estimate R_WB (3, 3), v_B (3,) [m/s], height [m],
    p_xy (2,) [m], then the truth's same four). Returns (N, 12): time, attitude error [rad]
    (the angle of R_est^T R_WB), velocity error (3,) [m/s] in {B}, height error [m],
    position error (2,) [m], true position (2,) [m], tilt error [rad] (between the
    estimated and true world up seen in {B}), yaw error [rad] (wrapped to [-pi, pi)).
    """
    t, R_est, v_est, h_est, p_est, R_WB, v_B, h, p_xy = (
        np.array(col, dtype=float) for col in zip(*ticks))
    R_est, R_WB = R_est.reshape(-1, 3, 3), R_WB.reshape(-1, 3, 3)
    trace = np.einsum("nij,nij->n", R_est, R_WB)             # trace(R_est^T R_WB)
    angle = np.arccos(np.clip((trace - 1.0) / 2.0, -1.0, 1.0))
    tilt = np.arccos(np.clip(np.einsum("nj,nj->n", R_est[:, 2], R_WB[:, 2]), -1.0, 1.0))
    yaw = (np.arctan2(R_est[:, 1, 0], R_est[:, 0, 0])
           - np.arctan2(R_WB[:, 1, 0], R_WB[:, 0, 0]))
    yaw = np.remainder(yaw + np.pi, 2 * np.pi) - np.pi
    v_est, v_B = v_est.reshape(-1, 3), v_B.reshape(-1, 3)
    p_est, p_xy = p_est.reshape(-1, 2), p_xy.reshape(-1, 2)
    return np.column_stack([t, angle, v_est - v_B, h_est - h, p_est - p_xy, p_xy, tilt, yaw])


def estimation_figures(rows: np.ndarray, settle_time: float) -> dict:
    """EstimatorBeside.figures of error_rows' rows."""
    r = np.asarray(rows, dtype=float)
    sel = r[:, 0] >= settle_time
    path = float(np.sum(np.hypot(np.diff(r[:, 8]), np.diff(r[:, 9]))))
    drift = float(np.hypot(r[-1, 6], r[-1, 7]))
    return {"attitude_rms": float(np.sqrt(np.mean(r[sel, 1] ** 2))),
            "tilt_rms": float(np.sqrt(np.mean(r[sel, 10] ** 2))),
            "yaw_rms": float(np.sqrt(np.mean(r[sel, 11] ** 2))),
            "velocity_rms": float(np.sqrt(np.mean(np.sum(r[sel, 2:5] ** 2, axis=1)))),
            "height_rms": float(np.sqrt(np.mean(r[sel, 5] ** 2))),
            "drift": drift, "distance": path,
            "drift_per_distance": drift / path if path > 0 else None}
