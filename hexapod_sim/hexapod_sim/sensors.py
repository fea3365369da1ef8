"""What a robot's onboard sensors would read, from two consecutive simulator states (ROS-free).

An ideal IMU at the body frame's origin (no noise, bias or delay yet): the gyro reads the
body's angular rate in {B}; the accelerometer reads the specific force in {B},
f_B = R_WB^T (a_W + g e_z), with a_W the body origin's mean acceleration over the last
control tick (its velocity change over the tick), so at rest it reads +g along world up.
"""

from __future__ import annotations

import numpy as np

from .simulator import SimState

GRAVITY = 9.81  # [m/s^2], as the model's


def imu_reading(previous: SimState | None, state: SimState) -> tuple[np.ndarray, np.ndarray]:
    """Return (gyro w_B [rad/s], accelerometer f_B [m/s^2]) at ``state``, both (3,) in {B}.

    ``previous``: the state one control tick before (None at the first tick: the
    acceleration is taken as 0).
    """
    if previous is None or state.time <= previous.time:
        a_W = np.zeros(3)
    else:
        a_W = (state.v_W - previous.v_W) / (state.time - previous.time)
    f_B = state.R_WB.T @ (a_W + np.array([0.0, 0.0, GRAVITY]))
    return state.w_B.copy(), f_B
