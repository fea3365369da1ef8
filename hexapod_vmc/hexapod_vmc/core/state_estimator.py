"""Body state from what a robot senses: an IMU, joint encoders and foot switches (ROS-free).

Not in the thesis (its robot was simulated with the body state known). A complementary
filter, in the body frame {B} and the world frame {W} (z up):

- **Attitude** R_WB: the gyro's angular rate w_B (the mean of the tick's two readings)
  integrated on SO(3), with the roll and pitch pulled toward the gravity direction at
  ``attitude_gain`` [1/s] (Mahony's filter without its integral term): g_B = f_B - a_B,
  the accelerometer's specific force less the body's own acceleration over the same tick:
  the previous tick's reading (the mean over the tick before this one, as the
  simulator's accelerometer reads) less a_B from the last two velocity estimates (a_B =
  dv_B/dt + w_B x v_B, that tick's too), e = g_B/|g_B| x R_WB^T e_z, w = w_B +
  attitude_gain * e. (Subtracting last tick's a_B from this tick's reading, as before,
  misaligns the two by a tick: the feet's impacts then tilt the estimate, and 0.8 m/s on
  friction 0.6 fell on every IMU seed tried.) The yaw is the gyro's alone (no compass).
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

from hexapod_common.jit import kernel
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

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True)
class Estimate:
    """One tick's estimate: R_WB (3, 3), v_B and w_B (3,) in {B}, height [m], p_xy (2,) [m].

    q, qd: (m, 3) the joint angles [rad] and rates [rad/s] it was made from (as read), or
    None.
    """

    time: float
    R_WB: np.ndarray
    v_B: np.ndarray
    w_B: np.ndarray
    height: float
    p_xy: np.ndarray
    q: np.ndarray | None = None
    qd: np.ndarray | None = None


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


@kernel
def estimator_kernel(R, v, gyro_prev, accel_prev, body_accel, flags, height, p_xy, p_BF, j_v,
                     qd, stance, gyro, f, dt, attitude_gain, velocity_gain, foot_radius,
                     gravity):  # pragma: no cover - compiled
    """One tick of the module docstring's filter, in place (StateEstimator.update).

    R (3, 3), v (3,), gyro_prev and accel_prev (3,) (the last readings), body_accel (3,),
    p_xy (2,): the estimate; flags (3,): last readings valid, velocity started, height valid;
    height (1,). p_BF (m, 3), j_v (m, 3, 3), qd (m, 3), stance (m,) bool; gyro, f (3,) the
    IMU's readings; dt [s].
    """
    ux, uy, uz = R[2, 0], R[2, 1], R[2, 2]             # world up seen in {B}
    if flags[0] > 0.0:
        wx = 0.5 * (gyro[0] + gyro_prev[0])
        wy = 0.5 * (gyro[1] + gyro_prev[1])
        wz = 0.5 * (gyro[2] + gyro_prev[2])
        # The specific force of the tick body_accel is of: the previous reading.
        gx = accel_prev[0] - body_accel[0]
        gy = accel_prev[1] - body_accel[1]
        gz = accel_prev[2] - body_accel[2]
    else:
        wx, wy, wz = gyro[0], gyro[1], gyro[2]
        gx, gy, gz = f[0] - body_accel[0], f[1] - body_accel[1], f[2] - body_accel[2]
    gyro_prev[0], gyro_prev[1], gyro_prev[2] = gyro[0], gyro[1], gyro[2]
    accel_prev[0], accel_prev[1], accel_prev[2] = f[0], f[1], f[2]
    flags[0] = 1.0
    gn = math.sqrt(gx * gx + gy * gy + gz * gz)
    if attitude_gain > 0.0 and gn > 1e-6:
        gx, gy, gz = gx / gn, gy / gn, gz / gn
        wx += attitude_gain * (gy * uz - gz * uy)
        wy += attitude_gain * (gz * ux - gx * uz)
        wz += attitude_gain * (gx * uy - gy * ux)
    # R <- R exp([w] dt) (Rodrigues), then re-orthonormalised (Gram-Schmidt on columns).
    px, py, pz = wx * dt, wy * dt, wz * dt
    angle = math.sqrt(px * px + py * py + pz * pz)
    e = np.eye(3)
    if angle > 1e-12:
        kx, ky, kz = px / angle, py / angle, pz / angle
        sa, ca = math.sin(angle), 1.0 - math.cos(angle)
        e[0, 0] = 1.0 - ca * (ky * ky + kz * kz)
        e[1, 1] = 1.0 - ca * (kx * kx + kz * kz)
        e[2, 2] = 1.0 - ca * (kx * kx + ky * ky)
        e[0, 1] = -sa * kz + ca * kx * ky
        e[1, 0] = sa * kz + ca * kx * ky
        e[0, 2] = sa * ky + ca * kx * kz
        e[2, 0] = -sa * ky + ca * kx * kz
        e[1, 2] = -sa * kx + ca * ky * kz
        e[2, 1] = sa * kx + ca * ky * kz
    r = R @ e
    n0 = math.sqrt(r[0, 0] ** 2 + r[1, 0] ** 2 + r[2, 0] ** 2)
    for i in range(3):
        r[i, 0] /= n0
    d = r[0, 0] * r[0, 1] + r[1, 0] * r[1, 1] + r[2, 0] * r[2, 1]
    for i in range(3):
        r[i, 1] -= d * r[i, 0]
    n1 = math.sqrt(r[0, 1] ** 2 + r[1, 1] ** 2 + r[2, 1] ** 2)
    for i in range(3):
        r[i, 1] /= n1
    r[0, 2] = r[1, 0] * r[2, 1] - r[2, 0] * r[1, 1]
    r[1, 2] = r[2, 0] * r[0, 1] - r[0, 0] * r[2, 1]
    r[2, 2] = r[0, 0] * r[1, 1] - r[1, 0] * r[0, 1]
    for i in range(3):
        for j in range(3):
            R[i, j] = r[i, j]
    ux, uy, uz = R[2, 0], R[2, 1], R[2, 2]
    # Velocity: the IMU's prediction, pulled toward the stance feet's kinematics.
    ox, oy, oz = gyro[0], gyro[1], gyro[2]
    vbx, vby, vbz = v[0], v[1], v[2]
    was_started = flags[1] > 0.0
    v[0] = vbx + dt * (f[0] - gravity * ux - (oy * vbz - oz * vby))
    v[1] = vby + dt * (f[1] - gravity * uy - (oz * vbx - ox * vbz))
    v[2] = vbz + dt * (f[2] - gravity * uz - (ox * vby - oy * vbx))
    n = 0
    kx = ky = kz = 0.0
    depth = 0.0
    for leg in range(stance.shape[0]):
        if not stance[leg]:
            continue
        n += 1
        fr = np.zeros(3)
        for i in range(3):
            for j in range(3):
                fr[i] += j_v[leg, i, j] * qd[leg, j]
        x, y, z = p_BF[leg, 0], p_BF[leg, 1], p_BF[leg, 2]
        kx -= fr[0] + (oy * z - oz * y)
        ky -= fr[1] + (oz * x - ox * z)
        kz -= fr[2] + (ox * y - oy * x)
    if n > 0:
        gain = min(1.0, velocity_gain * dt) if was_started else 1.0
        v[0] += gain * (kx / n - v[0])
        v[1] += gain * (ky / n - v[1])
        v[2] += gain * (kz / n - v[2])
        flags[1] = 1.0
    if dt > 0.0 and was_started:       # (not the jump to the first feet's velocity)
        body_accel[0] = (v[0] - vbx) / dt + (oy * v[2] - oz * v[1])
        body_accel[1] = (v[1] - vby) / dt + (oz * v[0] - ox * v[2])
        body_accel[2] = (v[2] - vbz) / dt + (ox * v[1] - oy * v[0])
    vwx = R[0, 0] * v[0] + R[0, 1] * v[1] + R[0, 2] * v[2]
    vwy = R[1, 0] * v[0] + R[1, 1] * v[1] + R[1, 2] * v[2]
    vwz = R[2, 0] * v[0] + R[2, 1] * v[1] + R[2, 2] * v[2]
    # Height above the stance feet's ground, else the vertical velocity integrated.
    if n > 0:
        for leg in range(stance.shape[0]):
            if stance[leg]:
                depth -= R[2, 0] * p_BF[leg, 0] + R[2, 1] * p_BF[leg, 1] + R[2, 2] * p_BF[leg, 2]
        height[0] = depth / n + foot_radius
        flags[2] = 1.0
    elif flags[2] > 0.0:
        height[0] += dt * vwz
    p_xy[0] += dt * vwx
    p_xy[1] += dt * vwy


class StateEstimator:
    """The module docstring's filter for one robot; ``update`` once per control tick."""

    def __init__(self, robot: RobotConfig, params: EstimatorParams | None = None) -> None:
        self.robot = robot
        self.kinematics = LegKinematics.from_config(robot)
        self.params = params or EstimatorParams()
        self.reset()

    def reset(self, R_WB: np.ndarray | None = None, height: float | None = None,
              p_xy=(0.0, 0.0)) -> None:
        """Start afresh: level (or ``R_WB``), at rest, at ``p_xy``; the height from the feet."""
        self.R_WB = np.eye(3) if R_WB is None else np.array(R_WB, dtype=float)
        self.v_B = np.zeros(3)
        self.p_xy = np.array(p_xy, dtype=float)
        self.time: float | None = None
        self.gyro_prev = np.zeros(3)        # the last gyro reading
        self.accel_prev = np.zeros(3)       # the last accelerometer reading
        self.body_accel_B = np.zeros(3)     # the body's acceleration (dv_B/dt + w_B x v_B)
        # gyro_prev valid, velocity started (the first stance tick takes the kinematic
        # velocity), height valid
        self.flags = np.array([0.0, 0.0, 0.0 if height is None else 1.0])
        self.height = np.array([0.0 if height is None else float(height)])

    def update(self, time: float, q, qd, contact, gyro_B, accel_B) -> Estimate:
        """Advance the estimate to ``time`` with one tick's sensor readings (module docstring).

        gyro_B: the gyro's angular rate [rad/s]; accel_B: the accelerometer's specific
        force [m/s^2]; both (3,) in {B}.
        """
        p = self.params
        q = np.asarray(q, dtype=float).reshape(-1, 3)
        qd = np.ascontiguousarray(qd, dtype=float).reshape(-1, 3)
        stance = np.ascontiguousarray(contact, dtype=np.bool_)
        w_B = np.ascontiguousarray(gyro_B, dtype=float)
        dt = 0.0 if self.time is None else float(time) - self.time
        if dt < 0.0:
            raise ValueError(f"time went back from {self.time} to {time} s; reset() first")
        self.time = float(time)
        p_BF, j_v = self.kinematics.foot_positions_and_swing_jacobians(q)
        estimator_kernel(self.R_WB, self.v_B, self.gyro_prev, self.accel_prev,
                         self.body_accel_B, self.flags,
                         self.height, self.p_xy, p_BF, j_v, qd, stance, w_B,
                         np.ascontiguousarray(accel_B, dtype=float), dt, p.attitude_gain,
                         p.velocity_gain, self.robot.foot_radius, GRAVITY)
        return Estimate(time=self.time, R_WB=self.R_WB.copy(), v_B=self.v_B.copy(),
                        w_B=w_B.copy(),
                        height=float(self.height[0]) if self.flags[2] else float("nan"),
                        p_xy=self.p_xy.copy(), q=q.copy(), qd=qd.copy())


def warm_up_estimator(robot: RobotConfig) -> None:
    """Load the estimator's compiled kernels before the first real reading arrives.

    numba reads a kernel from its cache on the first call (with numba's own set-up, about
    0.5 s in a fresh process): without this it happens in the first estimate, inside the
    control loop. A throwaway estimator takes a few readings of the robot standing still
    on all feet; nothing of it is kept.
    """
    estimator = StateEstimator(robot)
    q = LegKinematics.from_config(robot).inverse(
        np.array(robot.nominal_foot_positions, dtype=float))
    contact = np.ones(len(robot.leg_names), dtype=bool)
    for k in range(3):
        estimator.update(k * 0.002, q, np.zeros_like(q), contact, np.zeros(3),
                         np.array([0.0, 0.0, GRAVITY]))
