"""A state estimator run beside a walk, scored against the simulator's ground truth.

The in-process loop keeps driving the robot from the true state; ``EstimatorBeside`` (an
``on_state`` observer of run_inprocess) feeds hexapod_vmc's StateEstimator what a robot
would sense (joint encoders, foot switches, an ideal IMU: hexapod_sim.sensors) and
records, every tick, how far the estimate is from the truth.
"""

from __future__ import annotations

import numpy as np

from hexapod_common.robot_config import RobotConfig
from hexapod_sim.sensors import Imu, imu_reading
from hexapod_sim.simulator import SimState
from hexapod_vmc.core.state_estimator import EstimatorParams, StateEstimator


class EstimatorBeside:
    """Call with each tick's SimState; ``figures`` scores the estimate after a settle time."""

    def __init__(self, robot: RobotConfig | None = None,
                 params: EstimatorParams | None = None, imu: Imu | None = None) -> None:
        self.estimator = StateEstimator(robot or RobotConfig(), params)
        self.read = imu.read if imu is not None else imu_reading   # None: an ideal IMU
        self.previous: SimState | None = None
        # time, attitude error [rad], velocity error (3,) [m/s], height error [m],
        # position error (2,) [m], true position (2,) [m], tilt error [rad], yaw error [rad]
        self.rows: list[tuple] = []

    def __call__(self, s: SimState) -> None:
        if self.previous is None:
            self.estimator.reset(s.R_WB, None, s.p_WB[:2])     # started where the robot is
        gyro, accel = self.read(self.previous, s)
        self.previous = s
        e = self.estimator.update(s.time, s.q, s.qd, s.contact, gyro, accel)
        d = e.R_WB.T @ s.R_WB
        angle = float(np.arccos(np.clip((np.trace(d) - 1.0) / 2.0, -1.0, 1.0)))
        tilt = float(np.arccos(np.clip(e.R_WB[2] @ s.R_WB[2], -1.0, 1.0)))  # world up in {B}
        yaw = float(np.arctan2(e.R_WB[1, 0], e.R_WB[0, 0])
                    - np.arctan2(s.R_WB[1, 0], s.R_WB[0, 0]))
        self.rows.append((s.time, angle, *(e.v_B - s.v_B), e.height - s.p_WB[2],
                          *(e.p_xy - s.p_WB[:2]), *s.p_WB[:2], tilt,
                          float(np.remainder(yaw + np.pi, 2 * np.pi) - np.pi)))

    def figures(self, settle_time: float) -> dict:
        """RMS errors after ``settle_time`` [s] and the position drift per metre walked.

        attitude_rms [rad] (the angle between estimated and true orientation), of it
        tilt_rms (roll and pitch: the angle between the estimated and true world up seen
        in {B}) and yaw_rms (the heading, which only the gyro gives),
        velocity_rms [m/s] (norm of the {B} velocity error), height_rms [m], and
        drift_per_distance: the final horizontal position error over the path length.
        """
        r = np.array(self.rows)
        sel = r[:, 0] >= settle_time
        path = float(np.sum(np.hypot(np.diff(r[:, 8]), np.diff(r[:, 9]))))
        drift = float(np.hypot(r[-1, 6], r[-1, 7]))
        return {"attitude_rms": float(np.sqrt(np.mean(r[sel, 1] ** 2))),
                "tilt_rms": float(np.sqrt(np.mean(r[sel, 10] ** 2))),
                "yaw_rms": float(np.sqrt(np.mean(r[sel, 11] ** 2))),
                "velocity_rms": float(np.sqrt(np.mean(np.sum(r[sel, 2:5] ** 2, axis=1)))),
                "height_rms": float(np.sqrt(np.mean(r[sel, 5] ** 2))),
                "drift": drift, "distance": path,
                "drift_per_distance": drift / path if path > 0 else float("nan")}
