"""Body state from what a robot senses: an IMU, joint encoders and foot switches (ROS-free).

Not in the thesis (its robot was simulated with the body state known). A complementary
filter, in the body frame {B} and the world frame {W} (z up):

- **Attitude** R_WB: the gyro's angular rate w_B (the mean of the tick's two readings)
  integrated on SO(3), with the roll and pitch pulled toward the gravity direction at
  ``attitude_gain`` [1/s] (Mahony's filter without its integral term): g_B = f_B - a_B,
  the accelerometer's specific force less the body's own acceleration (from the last two
  velocity estimates: a_B = dv_B/dt + w_B x v_B), e = g_B/|g_B| x R_WB^T e_z, w = w_B +
  attitude_gain * e. The yaw is the gyro's alone (no compass).
- **Velocity** v_B: predicted with the IMU, dv_B/dt = f_B - g R_WB^T e_z - w_B x v_B
  (f_B the specific force, what an accelerometer reads), and pulled at ``velocity_gain``
  [1/s] toward the stance feet's kinematic velocity: a foot at rest on the ground moves,
  seen from the body, at -(v_B + w_B x p_BF), so v_B = -(J_v qd + w_B x p_BF), averaged
  over the feet whose switches read contact.
- **Height** above the ground: the stance feet's mean depth below the body along world z,
  plus the foot radius (flat ground under the feet); without a stance foot it integrates
  the vertical velocity.
- **Position** (x, y) in {W}: R_WB v_B integrated (odometry: it drifts).

Inputs per tick: time [s], joint angles q and rates qd (6, 3) [rad, rad/s], foot
switches (6,), the gyro's w_B (3,) [rad/s] and the accelerometer's f_B (3,) [m/s^2].
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from hexapod_common.kinematics import LegKinematics
from hexapod_common.params import param, validate
from hexapod_common.robot_config import RobotConfig

GRAVITY = 9.81  # [m/s^2]


@dataclass(frozen=True)
class EstimatorParams:
    """Complementary filter gains (module docstring)."""

    attitude_gain: float = param(2.0, "1/s", 0.0, 100.0,
                                 doc="pull of roll and pitch toward the accelerometer's "
                                     "gravity direction (0: gyro only)")
    velocity_gain: float = param(20.0, "1/s", 0.0, 1000.0,
                                 doc="pull of the IMU-predicted velocity toward the stance "
                                     "feet's kinematic velocity (0: IMU only)")
    foot_radius: float = param(0.005, "m", 0.0, 0.05,
                               doc="radius of the feet (the height is of the body above "
                                   "the ground they stand on)")

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True)
class Estimate:
    """One tick's estimate: R_WB (3, 3), v_B and w_B (3,) in {B}, height [m], p_xy (2,) [m]."""

    time: float
    R_WB: np.ndarray
    v_B: np.ndarray
    w_B: np.ndarray
    height: float
    p_xy: np.ndarray


def _exp_so3(w: np.ndarray) -> np.ndarray:
    """Rotation matrix of the rotation vector ``w`` [rad] (Rodrigues)."""
    angle = math.sqrt(float(w @ w))
    if angle < 1e-12:
        return np.eye(3)
    k = w / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * kx + (1.0 - math.cos(angle)) * (kx @ kx)


def _orthonormal(R: np.ndarray) -> np.ndarray:
    u, _, vt = np.linalg.svd(R)
    return u @ vt


def kinematic_velocity(p_BF: np.ndarray, j_v: np.ndarray, qd: np.ndarray, w_B: np.ndarray,
                       stance: np.ndarray) -> np.ndarray | None:
    """Body velocity in {B} [m/s] from the feet in ``stance`` at rest, or None without one.

    p_BF (6, 3) foot positions, j_v (6, 3, 3) swing Jacobians, qd (6, 3) joint rates, w_B
    (3,) body angular rate, stance (6,) bool.
    """
    idx = np.flatnonzero(stance)
    if not idx.size:
        return None
    foot_rate = np.einsum("mij,mj->mi", j_v[idx], qd[idx])        # feet relative to the body
    return -(foot_rate + np.cross(w_B, p_BF[idx])).mean(axis=0)


class StateEstimator:
    """The module docstring's filter for one robot; ``update`` once per control tick."""

    def __init__(self, robot: RobotConfig, params: EstimatorParams | None = None) -> None:
        self.kinematics = LegKinematics.from_config(robot)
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
        # the specific force less the body's own acceleration (from the last two velocity
        # estimates), which leaves g along world up.
        # Over the tick the body turned at about the mean of the last two gyro readings.
        w = 0.5 * (w_B + self.gyro_B) if self.gyro_B is not None else w_B.copy()
        self.gyro_B = w_B.copy()
        g_B = f_B - self.body_accel_B
        g_norm = math.sqrt(float(g_B @ g_B))
        if p.attitude_gain > 0.0 and g_norm > 1e-6:
            w += p.attitude_gain * np.cross(g_B / g_norm, up_B)
        self.R_WB = _orthonormal(self.R_WB @ _exp_so3(w * dt))
        up_B = self.R_WB.T[:, 2]
        # Velocity: the IMU's prediction, pulled toward the stance feet's kinematics.
        v_before, was_started = self.v_B, self.started
        self.v_B = self.v_B + dt * (f_B - GRAVITY * up_B - np.cross(w_B, self.v_B))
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
            self.height = float(depth.mean()) + p.foot_radius
        elif self.height is not None:
            self.height += dt * float(v_W[2])
        self.p_xy = self.p_xy + dt * v_W[:2]
        return Estimate(time=self.time, R_WB=self.R_WB.copy(), v_B=self.v_B.copy(),
                        w_B=w_B.copy(), height=float("nan") if self.height is None
                        else self.height, p_xy=self.p_xy.copy())
