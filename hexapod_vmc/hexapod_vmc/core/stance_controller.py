"""Stance controller (thesis §3.2, eq. 5.1, §4.2): body virtual components -> wrench ->
force distribution over the stance legs -> joint torques tau = J_st^T F (eq. 4.5).

Frames: the body components act in the heading frame {H} (origin at the body, z up along
gravity, x along the body's heading), so the weight force and the height spring push
against gravity whatever the body's roll and pitch; the resulting wrench is rotated into
the body frame {B} for the distribution. For a level body {H} and {B} coincide, which is
the thesis' setting.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .jit import kernel
from .kinematics import LegKinematics
from .params import param, validate
from .stance_distribution import HexapodForceDistribution, StanceForces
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


@dataclass(frozen=True)
class StanceOutput:
    """One stance tick: body wrench, distributed forces and joint torques."""

    wrench_B: np.ndarray      # (6,) body wrench applied, in {B} [N, N*m]
    stance: StanceForces      # distributed per-leg forces and flags
    torques: np.ndarray       # (m, 3) joint torques [N*m]; zero for swing legs
    wrench_scale: float = 1.0  # fraction of the wrench beyond weight support applied


@kernel
def roll_pitch_yaw_kernel(R):  # pragma: no cover - compiled
    """roll_pitch_yaw() of a (3, 3) float array."""
    r20 = max(-1.0, min(1.0, R[2, 0]))
    return (math.atan2(R[2, 1], R[2, 2]), -math.asin(r20), math.atan2(R[1, 0], R[0, 0]))


def roll_pitch_yaw(R: np.ndarray) -> tuple[float, float, float]:
    """Z-Y-X Euler angles (roll about x, pitch about y, yaw about z) [rad] of R_WB."""
    return roll_pitch_yaw_kernel(np.asarray(R, dtype=float))


@kernel
def heading_frame_kernel(R_WB, v_B, w_B, R_HB, twist_H):  # pragma: no cover - compiled
    """Fills R_HB (3, 3) = R_WH(yaw)^T R_WB and twist_H (2, 3) = [v; w] in {H}; returns
    (roll, pitch, yaw) of R_WB."""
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
def body_wrench_kernel(x, twist_H, x_des, xdot_des, stiffness, damping, bias, fx_H, R_HB,
                       wrench_B):  # pragma: no cover - compiled
    """Eq. 5.1 in {H} (stiffness (x_des - x) + damping (xdot_des - xdot) + bias, with
    f_x replaced by fx_H unless it is NaN), rotated into {B}: wrench_B (6,)."""
    w = np.empty(6)
    for i in range(6):
        w[i] = (stiffness[i] * (x_des[i] - x[i])
                + damping[i] * (xdot_des[i] - twist_H[i // 3, i % 3]) + bias[i])
    if not math.isnan(fx_H):
        w[0] = fx_H
    for j in range(3):
        wrench_B[j] = w[0] * R_HB[0, j] + w[1] * R_HB[1, j] + w[2] * R_HB[2, j]
        wrench_B[3 + j] = w[3] * R_HB[0, j] + w[4] * R_HB[1, j] + w[5] * R_HB[2, j]


@kernel
def unilateral_scale_kernel(f0, f1, f_min):  # pragma: no cover - compiled
    """Largest a in [0, 1] with f0 + a f1 >= f_min for every stance foot (normal forces
    f0 of the weight-support wrench and f1 of the rest; see
    StanceController._respect_unilateral)."""
    alpha = 1.0
    for i in range(f0.shape[0]):
        a, b = f0[i], f1[i]
        if b < 0.0 and a + alpha * b < f_min:
            alpha = min(alpha, max(0.0, (f_min - a) / b))
    return alpha


class StanceController:
    """The stance tripod controller (eq. 5.1 + distribution + eq. 4.5) for all legs.

    Args:
        kinematics: kinematics of all legs (joint order).
        distribution: the hexapod force distribution (tripods, double support).
        gains: body virtual component gains.
    """

    def __init__(self, kinematics: LegKinematics, distribution: HexapodForceDistribution,
                 gains: StanceGains | None = None) -> None:
        self.kin = kinematics
        self.distribution = distribution
        self.set_gains(gains or StanceGains())

    def set_gains(self, gains: StanceGains) -> None:
        validate(gains)
        self.gains = gains
        self.components = body_components(gains.b_x, gains.b_y, gains.k_z, gains.b_z,
                                          gains.f_weight, gains.k_roll, gains.b_roll,
                                          gains.k_pitch, gains.b_pitch, gains.b_yaw)
        self._linear = self.components.linear_terms()

    @staticmethod
    def heading_frame(state: BodyState) -> tuple:
        """(roll, pitch, yaw, R_HB, twist_H): attitude, body-to-heading rotation and the
        body twist (v_H, w_H) as a (2, 3) array in the heading frame {H}."""
        R_HB = np.empty((3, 3))
        twist_H = np.empty((2, 3))
        roll, pitch, yaw = heading_frame_kernel(np.asarray(state.R_WB, dtype=float),
                                                np.asarray(state.v_B, dtype=float),
                                                np.asarray(state.w_B, dtype=float),
                                                R_HB, twist_H)
        return roll, pitch, yaw, R_HB, twist_H

    def body_wrench(self, state: BodyState, target: BodyTarget, fx_H: float | None = None,
                    frame: tuple | None = None) -> np.ndarray:
        """Eq. 5.1 in {H}, returned in {B}: (6,) [f_x, f_y, f_z, n_x, n_y, n_z].

        ``fx_H`` replaces the x damper's force (eq. 6.1, pendulum balancing); ``frame`` is
        heading_frame(state) when the caller already has it.
        """
        roll, pitch, _, R_HB, twist_H = frame or self.heading_frame(state)
        x = np.array([0.0, 0.0, state.height, roll, pitch, 0.0])
        x_des = np.array([0.0, 0.0, target.height, target.roll, target.pitch, 0.0])
        xdot_des = np.array([target.v_xy[0], target.v_xy[1], 0.0, 0.0, 0.0, target.yaw_rate])
        wrench_B = np.empty(6)
        # The components' law in {H}, then back to {B} (force and moment rows times R_HB).
        body_wrench_kernel(x, twist_H, x_des, xdot_des, *self._linear,
                           math.nan if fx_H is None else float(fx_H), R_HB, wrench_B)
        return wrench_B

    def update(self, q: np.ndarray, state: BodyState, target: BodyTarget,
               share_a: float) -> StanceOutput:
        """One control tick for the stance legs (share_a: tripod A's load share)."""
        wrench_B = self.body_wrench(state, target)
        return self.distribute(q, wrench_B, share_a)

    def distribute(self, q: np.ndarray, wrench_B: np.ndarray, share_a: float) -> StanceOutput:
        """Distribute a body wrench over the stance legs and map it to joint torques.

        For a point foot F_i = (f_i, p_i x f_i), and J_st^T F_i reduces to -J_v^T f_i.
        """
        p_BF, j_v = self.kin.foot_positions_and_swing_jacobians(q)
        return self.distribute_at(p_BF, j_v, wrench_B, share_a)

    def distribute_at(self, p_BF: np.ndarray, j_v: np.ndarray, wrench_B: np.ndarray,
                      share_a: float) -> StanceOutput:
        """distribute() for feet p_BF (m, 3) and swing Jacobians j_v (m, 3, 3) computed
        by the caller."""
        out = self.distribute_forces(p_BF, wrench_B, share_a)
        torques = -np.einsum("mij,mi->mj", j_v, out.stance.forces[:, :3])
        return StanceOutput(out.wrench_B, out.stance, torques, out.wrench_scale)

    def distribute_forces(self, p_BF: np.ndarray, wrench_B: np.ndarray, share_a: float
                          ) -> StanceOutput:
        """The distribution with the unilateral limit, without the torque map (the
        walking controller maps all legs' forces to torques in one compiled pass);
        ``torques`` is None."""
        stance = self.distribution.distribute(p_BF, wrench_B, share_a)
        scale = 1.0
        f_min = self.gains.min_foot_force
        legs = self.distribution.stance_legs(share_a)
        if min(stance.forces[legs, 2].tolist()) < f_min:
            stance, wrench_B, scale = self._respect_unilateral(p_BF, wrench_B, share_a,
                                                               stance, legs, f_min)
        return StanceOutput(wrench_B, stance, None, scale)

    def _respect_unilateral(self, p_BF, wrench_B, share_a, stance, legs, f_min):
        """Scale the part of the wrench beyond weight support so no stance foot pulls.

        Forces are linear in the wrench: with w = w0 + a (w - w0), w0 = (0, 0, f_z, 0, 0, 0),
        every stance foot's normal force is f0 + a f1; a is the largest value in [0, 1]
        keeping all of them >= f_min (0 when even w0 needs pulling: the body is outside
        the support polygon, and only w0 is applied).
        """
        base = np.zeros(6)
        base[2] = wrench_B[2]
        s0 = self.distribution.distribute(p_BF, base, share_a)
        f0 = s0.forces[legs, 2]
        f1 = stance.forces[legs, 2] - f0
        alpha = unilateral_scale_kernel(f0, f1, float(f_min))
        forces = s0.forces + alpha * (stance.forces - s0.forces)
        wrench = base + alpha * (wrench_B - base)
        residual = s0.residual + alpha * (stance.residual - s0.residual)
        scaled = StanceForces(forces, stance.admissible and s0.admissible,
                              stance.fallback or s0.fallback, residual,
                              max(stance.condition, s0.condition), forces[:, 2] < 0.0)
        return scaled, wrench, alpha
