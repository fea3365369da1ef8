"""Stance controller (thesis §3.2, eq. 5.1, §4.2): body components -> wrench -> leg forces.

Stance controller (thesis §3.2, eq. 5.1, §4.2): body virtual components -> wrench -> force
distribution over the stance legs, with the unilateral limit -> each leg's force on the body, which
the walking controller maps to joint torques tau = J_st^T F (eq. 4.5).

Frames: the body components act in the heading frame {H} (origin at the body, z up along
gravity, x along the body's heading), so the weight force and the height spring push
against gravity whatever the body's roll and pitch; the resulting wrench is rotated into
the body frame {B} for the distribution. For a level body {H} and {B} coincide, which is
the thesis' setting.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from hexapod_common.conversions import roll_pitch_yaw_kernel
from hexapod_common.jit import kernel
from hexapod_common.params import param, validate

from .stance_distribution import stance_kernel
from .virtual_components import body_components


@dataclass(frozen=True)
class StanceGains:
    """Body virtual components of eq. 5.1 (chosen by design insight and trial, §5.2)."""

    b_x: float = param(150.0, "N*s/m", 0.0, 1e4, doc="x velocity damper b_x")
    b_y: float = param(150.0, "N*s/m", 0.0, 1e4, doc="y velocity damper b_y")
    k_z: float = param(1500.0, "N/m", 0.0, 1e5, doc="height spring k_z")
    b_z: float = param(60.0, "N*s/m", 0.0, 1e4, doc="height damper b_z")
    f_weight: float = param(32.0, "N", 0.0, 1e3,
                            doc="weight compensation force f_weight (thesis: 32.0 N)")
    k_roll: float = param(40.0, "N*m/rad", 0.0, 1e4, doc="roll spring k_roll")
    b_roll: float = param(1.5, "N*m*s/rad", 0.0, 1e3, doc="roll damper b_roll")
    k_pitch: float = param(60.0, "N*m/rad", 0.0, 1e4, doc="pitch spring k_pitch")
    b_pitch: float = param(2.0, "N*m*s/rad", 0.0, 1e3, doc="pitch damper b_pitch")
    b_yaw: float = param(6.0, "N*m*s/rad", 0.0, 1e3, doc="yaw rate damper b_yaw")
    min_foot_force: float = param(1.0, "N", -1e3, 1e3,
                                  doc="least normal force a stance foot may be asked for; "
                                      "the wrench beyond weight support is scaled down to "
                                      "respect it (feet cannot pull, App. A.4)")


@dataclass(frozen=True)
class BodyState:
    """Measured body state.

    Attributes:
        height: body height above the ground z [m].
        R_WB: (3, 3) body orientation in the world frame.
        v_B: (3,) body linear velocity in {B} [m/s] (REP 105 odometry twist).
        w_B: (3,) body angular velocity in {B} [rad/s].
    """

    height: float
    R_WB: np.ndarray
    v_B: np.ndarray
    w_B: np.ndarray


@dataclass(frozen=True)
class BodyTarget:
    """Desired body motion from the gait planner, in the heading frame {H}.

    Attributes:
        v_xy: (2,) desired x, y velocity [m/s].
        yaw_rate: desired yaw rate [rad/s].
        height: desired body height z_d [m].
        roll, pitch: desired roll and pitch [rad].
    """

    v_xy: tuple = (0.0, 0.0)
    yaw_rate: float = 0.0
    height: float = 0.15
    roll: float = 0.0
    pitch: float = 0.0


@kernel
def heading_frame_kernel(R_WB, v_B, w_B, R_HB, twist_H):  # pragma: no cover - compiled
    """Express the body's attitude and twist in the heading frame {H}.

    Fills R_HB (3, 3) = R_WH(yaw)^T R_WB and twist_H (2, 3) = [v; w] in {H}; returns (roll, pitch,
    yaw) of R_WB.
    """
    roll, pitch, yaw = roll_pitch_yaw_kernel(R_WB)
    cy, sy = math.cos(yaw), math.sin(yaw)
    for j in range(3):
        R_HB[0, j] = cy * R_WB[0, j] + sy * R_WB[1, j]
        R_HB[1, j] = -sy * R_WB[0, j] + cy * R_WB[1, j]
        R_HB[2, j] = R_WB[2, j]
    for i in range(3):
        tv, tw = 0.0, 0.0
        for j in range(3):
            tv += R_HB[i, j] * v_B[j]
            tw += R_HB[i, j] * w_B[j]
        twist_H[0, i], twist_H[1, i] = tv, tw
    return roll, pitch, yaw


@kernel
def body_wrench_kernel(height, roll, pitch, twist_H, height_des, roll_des, pitch_des, v_x_des,
                       v_y_des, yaw_rate_des, stiffness, damping, bias, hold, fx_H, R_HB,
                       wrench_B):  # pragma: no cover - compiled
    """Evaluate eq. 5.1 in the heading frame {H} and rotate the wrench into {B}.

    Eq. 5.1 in {H}, ``stiffness (x_des - x) + damping (xdot_des - xdot) + bias`` with x = (0, 0,
    height, roll, pitch, 0), x_des = (0, 0, height_des, roll_des, pitch_des, 0), xdot = twist_H (2,
    3) and xdot_des = (v_x_des, v_y_des, 0, 0, 0, yaw_rate_des); plus hold (3,), the (f_x, f_y,
    n_z) of the heading hold and path spring (body_hold; zeros: the thesis); f_x is replaced by
    fx_H unless it is NaN (eq. 6.1). Rotated into {B}: wrench_B (6,).
    """
    x = (0.0, 0.0, height, roll, pitch, 0.0)
    x_des = (0.0, 0.0, height_des, roll_des, pitch_des, 0.0)
    xdot_des = (v_x_des, v_y_des, 0.0, 0.0, 0.0, yaw_rate_des)
    w = np.empty(6)
    for i in range(6):
        w[i] = (stiffness[i] * (x_des[i] - x[i])
                + damping[i] * (xdot_des[i] - twist_H[i // 3, i % 3]) + bias[i])
    w[0] += hold[0]
    w[1] += hold[1]
    w[5] += hold[2]
    if not math.isnan(fx_H):
        w[0] = fx_H
    for j in range(3):
        wrench_B[j] = w[0] * R_HB[0, j] + w[1] * R_HB[1, j] + w[2] * R_HB[2, j]
        wrench_B[3 + j] = w[3] * R_HB[0, j] + w[4] * R_HB[1, j] + w[5] * R_HB[2, j]


@kernel
def unilateral_scale_kernel(f0, f1, f_min):  # pragma: no cover - compiled
    """Return the largest a in [0, 1] with f0 + a f1 >= f_min for every stance foot.

    Largest a in [0, 1] with f0 + a f1 >= f_min for every stance foot (normal forces f0 of the
    weight-support wrench and f1 of the rest; see stance_forces_kernel).
    """
    alpha = 1.0
    for i in range(f0.shape[0]):
        a, b = f0[i], f1[i]
        if b < 0.0 and a + alpha * b < f_min:
            alpha = min(alpha, max(0.0, (f_min - a) / b))
    return alpha


@kernel
def stance_forces_kernel(p_BF, tripod_rows, wrench_B, share_a, max_condition, tol, f_min,
                         forces, residual):  # pragma: no cover - compiled
    """Distribute the body wrench over the stance legs within the unilateral limit.

    The stance legs' forces for the body wrench (stance_kernel) within the unilateral limit (feet
    cannot pull, App. A.4); returns (admissible, fallback, wrench_scale).

    Forces are linear in the wrench: with w = w0 + a (w - w0), w0 = (0, 0, f_z, 0, 0, 0),
    every stance foot's normal force is f0 + a f1. When a foot would be asked for less
    than f_min, a is the largest value in [0, 1] keeping all of them >= f_min (0 when even
    w0 needs pulling: the body is outside the support polygon, and only w0 is applied).
    wrench_B (6,) is scaled in place; forces (m, 6) and residual (6,) are overwritten.
    The stance legs are those of the tripods with a positive share.
    """
    forces[:] = 0.0
    residual[:] = 0.0
    _, admissible, fallback = stance_kernel(p_BF, tripod_rows, wrench_B, share_a,
                                            max_condition, tol, forces, residual)
    n = 0
    legs = np.empty(6, dtype=np.int64)
    for t in range(2):
        if (share_a if t == 0 else 1.0 - share_a) > 0.0:
            for k in range(3):
                legs[n] = tripod_rows[t, k]
                n += 1
    lowest = math.inf
    for k in range(n):
        lowest = min(lowest, forces[legs[k], 2])
    if not lowest < f_min:
        return admissible, fallback, 1.0
    base = np.zeros(6)
    base[2] = wrench_B[2]
    forces0 = np.zeros_like(forces)
    residual0 = np.zeros(6)
    _, admissible0, fallback0 = stance_kernel(p_BF, tripod_rows, base, share_a,
                                              max_condition, tol, forces0, residual0)
    f0 = np.empty(n)
    f1 = np.empty(n)
    for k in range(n):
        f0[k] = forces0[legs[k], 2]
        f1[k] = forces[legs[k], 2] - f0[k]
    scale = unilateral_scale_kernel(f0, f1, f_min)
    for i in range(forces.shape[0]):
        for j in range(forces.shape[1]):
            forces[i, j] = forces0[i, j] + scale * (forces[i, j] - forces0[i, j])
    for i in range(6):
        wrench_B[i] = base[i] + scale * (wrench_B[i] - base[i])
        residual[i] = residual0[i] + scale * (residual[i] - residual0[i])
    return admissible and admissible0, fallback or fallback0, scale


class StanceController:
    """The body's virtual components of eq. 5.1, in the form the control tick evaluates.

    Args:
        gains: body virtual component gains.
    """

    def __init__(self, gains: StanceGains | None = None) -> None:
        self.set_gains(gains or StanceGains())

    def set_gains(self, gains: StanceGains) -> None:
        validate(gains)
        self.gains = gains
        self.components = body_components(gains.b_x, gains.b_y, gains.k_z, gains.b_z,
                                          gains.f_weight, gains.k_roll, gains.b_roll,
                                          gains.k_pitch, gains.b_pitch, gains.b_yaw)
        #: (stiffness, damping, bias), each (6,), of the eq. 5.1 components.
        self.linear_terms = self.components.linear_terms()

    def body_wrench(self, state: BodyState, target: BodyTarget,
                    fx_H: float | None = None, hold_H=(0.0, 0.0, 0.0)) -> np.ndarray:
        """Return the eq. 5.1 wrench of a body state and target, in {B}.

        Eq. 5.1 in {H}, returned in {B}: (6,) [f_x, f_y, f_z, n_x, n_y, n_z], with the control
        tick's kernels. ``fx_H`` replaces the x damper's force (eq. 6.1); ``hold_H`` (f_x, f_y,
        n_z) in {H} is added (body_hold).
        """
        R_HB, twist_H = np.empty((3, 3)), np.empty((2, 3))
        roll, pitch, _ = heading_frame_kernel(np.asarray(state.R_WB, dtype=float),
                                              np.asarray(state.v_B, dtype=float),
                                              np.asarray(state.w_B, dtype=float),
                                              R_HB, twist_H)
        wrench_B = np.empty(6)
        body_wrench_kernel(float(state.height), roll, pitch, twist_H, float(target.height),
                           float(target.roll), float(target.pitch), float(target.v_xy[0]),
                           float(target.v_xy[1]), float(target.yaw_rate), *self.linear_terms,
                           np.asarray(hold_H, dtype=float),
                           math.nan if fx_H is None else float(fx_H), R_HB, wrench_B)
        return wrench_B
