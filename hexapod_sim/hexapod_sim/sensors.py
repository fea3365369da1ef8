"""What a robot's onboard sensors would read, from two consecutive simulator states (ROS-free).

An IMU at the body frame's origin. Ideal (``imu_reading``): the gyro reads the body's
angular rate in {B}; the accelerometer reads the specific force in {B},
f_B = R_WB^T (a_W + g e_z), with a_W the body origin's mean acceleration over the last
control tick (its velocity change over the tick), so at rest it reads +g along world up.
``Imu`` adds seeded constant biases and white noise (ImuParams); no delay or quantisation
yet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexapod_common.params import param, validate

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


@dataclass(frozen=True)
class ImuParams:
    """Noise and bias of a small robot's MEMS IMU, sampled once per control tick (500 Hz).

    The defaults are of the order of a hobby-grade 6-axis IMU (e.g. the MPU-6000 family's
    data sheet: gyro 0.005 deg/s/sqrt(Hz), accelerometer 400 ug/sqrt(Hz) noise density,
    over a 250 Hz bandwidth) after a start-up calibration that leaves a small bias.
    """

    gyro_noise: float = param(0.0015, "rad/s", 0.0, 1.0,
                              doc="white noise on each gyro axis (standard deviation)")
    gyro_bias: float = param(0.001, "rad/s", 0.0, 1.0,
                             doc="constant bias on each gyro axis, drawn once (standard "
                                 "deviation)")
    accel_noise: float = param(0.06, "m/s^2", 0.0, 10.0,
                               doc="white noise on each accelerometer axis (standard "
                                   "deviation)")
    accel_bias: float = param(0.05, "m/s^2", 0.0, 10.0,
                              doc="constant bias on each accelerometer axis, drawn once "
                                  "(standard deviation)")
    seed: int = param(0, "-", 0, 2**31 - 1, doc="seed of the noise and the biases")

    def __post_init__(self) -> None:
        validate(self)


class Imu:
    """An IMU at the body origin: ``imu_reading`` plus seeded biases and white noise."""

    def __init__(self, params: ImuParams | None = None) -> None:
        self.params = p = params or ImuParams()
        self.rng = np.random.default_rng(p.seed)
        self.gyro_bias_B = self.rng.normal(0.0, p.gyro_bias, 3) if p.gyro_bias else np.zeros(3)
        self.accel_bias_B = (self.rng.normal(0.0, p.accel_bias, 3) if p.accel_bias
                             else np.zeros(3))

    def read(self, previous: SimState | None, state: SimState
             ) -> tuple[np.ndarray, np.ndarray]:
        """Return the noisy (gyro [rad/s], accelerometer [m/s^2]) at ``state``, (3,) in {B}."""
        p = self.params
        gyro, accel = imu_reading(previous, state)
        gyro = gyro + self.gyro_bias_B + self.rng.normal(0.0, p.gyro_noise, 3)
        accel = accel + self.accel_bias_B + self.rng.normal(0.0, p.accel_noise, 3)
        return gyro, accel
