"""What a robot's onboard sensors would read, from two consecutive simulator states (ROS-free).

An IMU at the body frame's origin. Ideal (``imu_reading``): the gyro reads the body's
angular rate in {B}; the accelerometer reads the specific force in {B},
f_B = R_WB^T (a_W + g e_z), with a_W the body origin's mean acceleration over the last
control tick (its velocity change over the tick), so at rest it reads +g along world up.
``Imu`` adds seeded constant biases and white noise (ImuParams); no delay or quantisation
yet. ``Encoders``: joint angles quantised to the encoders' resolution and joint rates from
their differences over each control tick, low-pass filtered (EncoderParams), as a small
servo's driver reports them.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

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


@dataclass(frozen=True)
class EncoderParams:
    """Joint encoders of a small robot's servos (e.g. a 12-bit magnetic encoder, 4096 counts)."""

    counts_per_rev: int = param(4096, "-", 0, 2**30,
                                doc="encoder resolution in counts per revolution (0: the "
                                    "exact angle)")
    velocity_time_constant: float = param(0.004, "s", 0.0, 1.0,
                                          doc="joint rates: the read angles' differences "
                                              "over each control tick, through a first-order "
                                              "low-pass of this time constant (0: the raw "
                                              "difference)")

    def __post_init__(self) -> None:
        validate(self)


class Encoders:
    """Joint angles and rates as encoders give them (EncoderParams), one reading per tick."""

    def __init__(self, params: EncoderParams | None = None) -> None:
        self.params = params or EncoderParams()
        self.reset()

    def reset(self) -> None:
        """Forget the previous reading (the next one's rates are zero)."""
        self._time: float | None = None
        self._q: np.ndarray | None = None
        self._qd: np.ndarray | None = None

    def read(self, state: SimState) -> tuple[np.ndarray, np.ndarray]:
        """Return (angles [rad], rates [rad/s]), (18,) each, at ``state``."""
        p = self.params
        if p.counts_per_rev:
            step = 2.0 * math.pi / p.counts_per_rev
            q = np.round(state.q / step) * step
        else:
            q = np.array(state.q, dtype=float)
        if self._q is None or state.time <= self._time:
            qd = np.zeros_like(q)
        else:
            dt = state.time - self._time
            raw = (q - self._q) / dt
            if p.velocity_time_constant > 0.0:
                a = -math.expm1(-dt / p.velocity_time_constant)
                qd = self._qd + a * (raw - self._qd)
            else:
                qd = raw
        self._time, self._q, self._qd = float(state.time), q, qd
        return q.copy(), qd.copy()
