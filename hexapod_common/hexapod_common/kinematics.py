"""Leg kinematics of the thesis hexapod (Fig. 4-1, eq. 4.1-4.6), vectorised over legs.

Per leg ``i`` with side ``s`` (+1 left, -1 right), hip at ``p_BH = (Px, Py, 0)`` and joint
angles ``q = (a, b, k)`` = (hip_z, hip_x, knee), link lengths L1 (thigh) and L2 (shank):

    rho = L1 cos(b) + L2 cos(b + k)        horizontal reach of the foot from the hip
    h   = L1 sin(b) + L2 sin(b + k)        height of the foot relative to the hip
    p_BF = (Px - rho sin(a),  Py + s rho cos(a),  h)

Joint axes in {B}: hip_z ``(0, 0, s)``; hip_x and knee ``(s cos a, sin a, 0)``.

A leg mounted at a yaw ``psi`` (hips on a circle, legs radiating: the description's
``hip_yaws``, 0 for the thesis robot) is that leg turned about the vertical through its
hip: p_BF = p_BH + Rz(psi) (p_BF - p_BH), and its Jacobians and joint axes turned alike.
With psi = 0 every number is the one above, bit for bit.

Jacobians (all in the body frame {B}):
- swing Jacobian ``J_v = d p_BF / d q`` (3x3): the foot relative to the body; a foot force
  ``f_B`` (force the leg applies at the foot) needs joint torques ``tau = J_v^T f_B``
  (eq. 4.1);
- stance Jacobian ``J_st`` (6x3): the twist of the body (velocity of the body origin and
  angular velocity, both in {B}) caused by joint rates while the foot is fixed:
  ``J_st = [-J_v - [p_BF]x J_w ; -J_w]`` with ``J_w`` the joint axes. A wrench ``F`` on the
  body (force and moment about the body origin, in {B}) from this leg needs
  ``tau = J_st^T F`` (eq. 4.5).

The thesis' printed matrices (eq. 4.2, 4.6) contain sign and index slips; these are the
matrices of the text's intent, checked in the tests against finite differences of the
forward kinematics and of rotation-matrix composition, and against MuJoCo.
"""

from __future__ import annotations

import math

import numpy as np

from .jit import kernel


class UnreachableError(ValueError):
    """A requested foot position lies outside a leg's workspace.

    Attributes:
        leg: the index of the (first) leg whose target is out of reach.
    """

    def __init__(self, message: str, leg: int) -> None:
        super().__init__(message)
        self.leg = leg


def skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrices [v]x for v of shape (..., 3); result (..., 3, 3)."""
    v = np.asarray(v, dtype=float)
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


@kernel
def foot_kinematics_kernel(p_BH, sides, yaw_cs, L1, L2, q, p_out,
                           jac_out):  # pragma: no cover - compiled
    """Compute p_BF (m, 3) and J_v (m, 3, 3) of the module docstring, compiled.

    Compiled p_BF (m, 3) and J_v (m, 3, 3) of the module docstring, into p_out and jac_out;
    yaw_cs (m, 2): cos and sin of each leg's mount yaw. Returns False (outputs untouched
    past the first bad leg) when q holds a non-finite angle.
    """
    for i in range(q.shape[0]):
        a, b, k = q[i, 0], q[i, 1], q[i, 2]
        if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(k)):
            return False
        sa, ca = math.sin(a), math.cos(a)
        sb, cb = math.sin(b), math.cos(b)
        sbk, cbk = math.sin(b + k), math.cos(b + k)
        rho = L1 * cb + L2 * cbk
        h = L1 * sb + L2 * sbk
        s = sides[i]
        c, r = yaw_cs[i, 0], yaw_cs[i, 1]
        drho_db, drho_dk = -h, -L2 * sbk
        # The leg in its own frame (hip at the origin), then turned by its mount yaw.
        lx, ly = -rho * sa, s * rho * ca
        p_out[i, 0] = p_BH[i, 0] + (c * lx - r * ly)
        p_out[i, 1] = p_BH[i, 1] + (r * lx + c * ly)
        p_out[i, 2] = p_BH[i, 2] + h
        jx = (-rho * ca, -sa * drho_db, -sa * drho_dk)
        jy = (-s * rho * sa, s * ca * drho_db, s * ca * drho_dk)
        for j in range(3):
            jac_out[i, 0, j] = c * jx[j] - r * jy[j]
            jac_out[i, 1, j] = r * jx[j] + c * jy[j]
        jac_out[i, 2, 0] = 0.0
        jac_out[i, 2, 1] = rho
        jac_out[i, 2, 2] = L2 * cbk
    return True


def _as_joint_array(q: np.ndarray, m: int, name: str = "q") -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.shape != (m, 3):
        raise ValueError(f"{name} must have shape ({m}, 3) (legs x [hip_z, hip_x, knee]), "
                         f"got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"{name} holds non-finite values: {q.tolist()}")
    return q


class LegKinematics:
    """Kinematics of ``m`` legs of the thesis' structure (arrays of shape (m, ...)).

    Args:
        hip_positions: (m, 3) hip positions p_BH in the body frame [m].
        sides: (m,) +1 for a left leg, -1 for a right leg.
        thigh_length: L1 [m].
        shank_length: L2 [m].
        hip_yaws: (m,) each leg's mount yaw [rad] (module docstring); None: all 0.
    """

    def __init__(self, hip_positions: np.ndarray, sides: np.ndarray, thigh_length: float,
                 shank_length: float, hip_yaws: np.ndarray | None = None) -> None:
        self.p_BH = np.asarray(hip_positions, dtype=float).reshape(-1, 3)
        self.sides = np.asarray(sides, dtype=float).reshape(-1)
        yaws = (np.zeros(self.p_BH.shape[0]) if hip_yaws is None
                else np.asarray(hip_yaws, dtype=float).reshape(-1))
        if yaws.shape[0] != self.p_BH.shape[0]:
            raise ValueError(f"hip_yaws has {yaws.shape[0]} entries, hip_positions "
                             f"{self.p_BH.shape[0]}")
        self.hip_yaws = yaws
        #: (m, 2) cos and sin of the mount yaws (exactly 1 and 0 for a yaw of 0).
        self.yaw_cs = np.stack([np.cos(yaws), np.sin(yaws)], axis=1)
        if self.sides.shape[0] != self.p_BH.shape[0]:
            raise ValueError(f"sides has {self.sides.shape[0]} entries, hip_positions "
                             f"{self.p_BH.shape[0]}")
        if not np.all(np.isin(self.sides, (-1.0, 1.0))):
            raise ValueError(f"sides must be +1 or -1, got {self.sides.tolist()}")
        for name, value in (("thigh_length", thigh_length), ("shank_length", shank_length)):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be positive and finite, got {value!r}")
        self.L1 = float(thigh_length)
        self.L2 = float(shank_length)
        self.m = self.p_BH.shape[0]

    @classmethod
    def from_config(cls, config, legs: tuple[int, ...] | None = None) -> LegKinematics:
        """Return the kinematics of a robot description's legs (all, or those of ``legs``).

        ``config``: a hexapod_common.robot_config.RobotConfig (not imported here: the
        description checks itself with this module).
        """
        idx = list(range(config.num_legs)) if legs is None else list(legs)
        return cls(np.asarray(config.hip_positions)[idx], np.asarray(config.sides)[idx],
                   config.thigh_length, config.shank_length,
                   np.asarray(config.leg_yaws, dtype=float)[idx])

    def subset(self, legs: tuple[int, ...] | list[int]) -> LegKinematics:
        idx = list(legs)
        return LegKinematics(self.p_BH[idx], self.sides[idx], self.L1, self.L2,
                             self.hip_yaws[idx])

    def _turned(self, v: np.ndarray, sense: float = 1.0) -> np.ndarray:
        """Turn (m, 3, ...) vectors (axis 1: x, y, z) by each leg's mount yaw.

        ``sense`` -1: turned back, from {B} into each leg's own frame.
        """
        if not self.hip_yaws.any():
            return v
        c, s = self.yaw_cs[:, 0], sense * self.yaw_cs[:, 1]
        c = c.reshape((-1,) + (1,) * (v.ndim - 2))
        s = s.reshape((-1,) + (1,) * (v.ndim - 2))
        out = v.copy()
        out[:, 0] = c * v[:, 0] - s * v[:, 1]
        out[:, 1] = s * v[:, 0] + c * v[:, 1]
        return out

    # Forward kinematics --------------------------------------------------------------
    def foot_positions(self, q: np.ndarray) -> np.ndarray:
        """Foot positions p_BF [m] in the body frame, (m, 3), for joint angles q (m, 3)."""
        return self.foot_positions_and_swing_jacobians(q)[0]

    def joint_axes(self, q: np.ndarray) -> np.ndarray:
        """Return the unit joint axes in {B}, (m, 3, 3): column j is the axis of joint j."""
        q = _as_joint_array(q, self.m)
        a = q[:, 0]
        axes = np.zeros((self.m, 3, 3))
        axes[:, 2, 0] = self.sides
        axes[:, 0, 1] = self.sides * np.cos(a)
        axes[:, 1, 1] = np.sin(a)
        axes[:, :, 2] = axes[:, :, 1]
        return self._turned(axes)

    def foot_rotations(self, q: np.ndarray) -> np.ndarray:
        """R_BA: orientation of the shank (foot frame {A}) in {B}, (m, 3, 3)."""
        q = _as_joint_array(q, self.m)
        yaw = self.sides * q[:, 0]
        roll = self.sides * (q[:, 1] + q[:, 2])
        cy, sy, cr, sr = np.cos(yaw), np.sin(yaw), np.cos(roll), np.sin(roll)
        rz = np.zeros((self.m, 3, 3))
        rz[:, 0, 0], rz[:, 0, 1], rz[:, 1, 0], rz[:, 1, 1], rz[:, 2, 2] = cy, -sy, sy, cy, 1.0
        rx = np.zeros((self.m, 3, 3))
        rx[:, 0, 0], rx[:, 1, 1], rx[:, 1, 2], rx[:, 2, 1], rx[:, 2, 2] = 1.0, cr, -sr, sr, cr
        return self._turned(rz @ rx)

    # Jacobians -----------------------------------------------------------------------
    def swing_jacobians(self, q: np.ndarray) -> np.ndarray:
        """J_v = d p_BF / d q [m/rad], (m, 3, 3); columns hip_z, hip_x, knee (eq. 4.1)."""
        return self.foot_positions_and_swing_jacobians(q)[1]

    def foot_positions_and_swing_jacobians(self, q: np.ndarray
                                           ) -> tuple[np.ndarray, np.ndarray]:
        """p_BF (m, 3) and J_v (m, 3, 3) from one evaluation of the trigonometry."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.m, 3):
            _as_joint_array(q, self.m)          # raises, naming the shape
        p = np.empty((self.m, 3))
        jac = np.empty((self.m, 3, 3))
        if not foot_kinematics_kernel(self.p_BH, self.sides, self.yaw_cs, self.L1, self.L2, q,
                                      p, jac):
            _as_joint_array(q, self.m)          # raises, naming the values
        return p, jac

    def stance_jacobians(self, q: np.ndarray) -> np.ndarray:
        """J_st, (m, 6, 3): body twist [v_B; w_B] in {B} per joint rate, foot fixed (eq. 4.6)."""
        q = _as_joint_array(q, self.m)
        jv = self.swing_jacobians(q)
        jw = self.joint_axes(q)
        p = self.foot_positions(q)
        out = np.empty((self.m, 6, 3))
        out[:, :3, :] = -jv - skew(p) @ jw
        out[:, 3:, :] = -jw
        return out

    # Torque maps ---------------------------------------------------------------------
    def swing_torques(self, q: np.ndarray, f_foot_B: np.ndarray) -> np.ndarray:
        """Map foot forces to torques, tau = J_v^T f (eq. 4.1); f_foot_B (m, 3) [N] at the feet."""
        jv = self.swing_jacobians(q)
        f = np.asarray(f_foot_B, dtype=float)
        if f.shape != (self.m, 3):
            raise ValueError(f"f_foot_B must have shape ({self.m}, 3), got {f.shape}")
        return np.einsum("mij,mi->mj", jv, f)

    def stance_torques(self, q: np.ndarray, wrench_B: np.ndarray) -> np.ndarray:
        """Map leg wrenches to torques, tau = J_st^T F (eq. 4.5); wrench_B (m, 6) on the body."""
        js = self.stance_jacobians(q)
        w = np.asarray(wrench_B, dtype=float)
        if w.shape != (self.m, 6):
            raise ValueError(f"wrench_B must have shape ({self.m}, 6), got {w.shape}")
        return np.einsum("mij,mi->mj", js, w)

    # Inverse kinematics --------------------------------------------------------------
    def inverse(self, p_BF: np.ndarray) -> np.ndarray:
        """Joint angles (m, 3) that put each foot at p_BF (m, 3) [m], knee-down branch.

        The branch has knee <= 0 (the shank folds down from the thigh), the stance
        posture of config/robot.yaml. Raises UnreachableError naming the leg and target
        when a target is farther than L1 + L2 or nearer than |L1 - L2| from the hip, or
        lies on the hip_z axis.
        """
        p = np.asarray(p_BF, dtype=float)
        if p.shape != (self.m, 3):
            raise ValueError(f"p_BF must have shape ({self.m}, 3), got {p.shape}")
        if not np.all(np.isfinite(p)):
            raise ValueError(f"p_BF holds non-finite values: {p.tolist()}")
        d = self._turned(p - self.p_BH, -1.0)       # in each leg's own frame
        rho = np.hypot(d[:, 0], d[:, 1])
        h = d[:, 2]
        dist2 = rho**2 + h**2
        cos_k = (dist2 - self.L1**2 - self.L2**2) / (2 * self.L1 * self.L2)
        bad = (np.abs(cos_k) > 1.0 + 1e-12) | (rho < 1e-9)
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise UnreachableError(
                f"foot target {p[i].tolist()} of leg {i} is outside the workspace "
                f"(distance {np.sqrt(dist2[i]):.4f} m from the hip, reach "
                f"[{abs(self.L1 - self.L2):.4f}, {self.L1 + self.L2:.4f}] m)", leg=i)
        k = -np.arccos(np.clip(cos_k, -1.0, 1.0))
        b = np.arctan2(h, rho) - np.arctan2(self.L2 * np.sin(k), self.L1 + self.L2 * np.cos(k))
        a = np.arctan2(-d[:, 0], self.sides * d[:, 1])
        return np.stack([a, b, k], axis=1)
