"""Stance force distribution of the hexapod (thesis §4.2.2, eq. 4.7-4.13).

One stance tripod is a parallel virtual model with n = 6 (force and moment on the body),
p = 3 legs, l = 3 natural constraints per leg (a point foot transmits no moment about
the foot point), d = 3 and r = 3 design constraints (eq. 4.7).

Per leg the generalized force on the body is ``F_i = (f_i, n_i)`` in {B}, about the body
origin. Natural constraints (zero moment about the foot point p_i):
``n_i - p_i x f_i = 0``, i.e. ``N_i = [-[p_i]x, I]``; the Constrained Force Set is the
three moments (J^ib = I, so Q_i = [p_i]x and f^ib = Q_i f^ia, eq. A.12 with t^c = 0).
The thesis writes the same subspace with foot Euler angles (eq. 4.10) and notes that the
angles do not matter (§4.2.2); this is that subspace in its simplest coordinates.

Design constraints (eq. 4.8), with leg 1 the tripod's leg that stands alone on its side
(the middle leg) and legs 2 and 3 its front and rear legs on the other side:

    f_x3 = f_x2,   f_y3 = f_y2,   f_y1 = 2 f_y2     (c = 0)

    MFS = {f_x1, f_z1, f_x2, f_y2, f_z2, f_z3},  RFS = {f_x3, f_y3, f_y1},
    CFS = {n_x1, n_y1, n_z1, n_x2, n_y2, n_z2, n_x3, n_y3, n_z3}

so ``F = M f^m`` with the 6 x 6 matrix of eq. 4.13, whose columns are the contributions
``G(i, c) = [e_c; p_i x e_c]`` of the MFS components (plus those of the RFS components
tied to them).

Six legs down (double support): the body wrench is split between the tripods by a load
share, ``F_A = share_A F`` and ``F_B = (1 - share_A) F``, and each part is distributed over
its tripod (thesis §5.3: the load is transferred between the tripods in double support).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .force_distribution import (DEFAULT_ADMISSIBLE_TOL, DEFAULT_MAX_CONDITION,
                                 DesignConstraints, Distribution, ParallelModel,
                                 checked_inverse, solve_least_squares)
from .kinematics import skew

FX, FY, FZ, NX, NY, NZ = range(6)


def point_foot_constraints(p_BF: np.ndarray) -> np.ndarray:
    """Natural constraints N_i = [-[p_i]x, I] (m, 3, 6): zero moment about each foot."""
    p = np.asarray(p_BF, dtype=float)
    out = np.zeros((p.shape[0], 3, 6))
    out[:, :, :3] = -skew(p)
    out[:, :, 3:] = np.eye(3)
    return out


def tripod_design_constraints() -> DesignConstraints:
    """Eq. 4.8 in the form of A.16, legs ordered (lone leg, leg 2, leg 3)."""
    g = lambda leg, comp: 6 * leg + comp  # noqa: E731 - global index of a component
    mfs = [g(0, FX), g(0, FZ), g(1, FX), g(1, FY), g(1, FZ), g(2, FZ)]
    rfs = [g(2, FX), g(2, FY), g(0, FY)]
    b = np.zeros((3, 6))
    b[0, 2] = -1.0   # f_x3 = f_x2
    b[1, 3] = -1.0   # f_y3 = f_y2
    b[2, 3] = -2.0   # f_y1 = 2 f_y2
    return DesignConstraints(mfs=mfs, rfs=rfs, B=b, c=np.zeros(3))


def tripod_order(sides: np.ndarray) -> np.ndarray:
    """Order (lone leg, leg 2, leg 3) of a tripod from its legs' sides (+1 / -1)."""
    sides = np.asarray(sides)
    lone = [i for i in range(3) if np.sum(sides == sides[i]) == 1]
    if len(lone) != 1:
        raise ValueError(f"a tripod needs one leg alone on its side, got sides {sides.tolist()}")
    others = [i for i in range(3) if i != lone[0]]
    return np.array([lone[0], *others])


def tripod_model(p_BF: np.ndarray) -> ParallelModel:
    """The general ParallelModel of one tripod, legs in (lone, 2, 3) order (reference)."""
    return ParallelModel(point_foot_constraints(p_BF), np.tile([NX, NY, NZ], (3, 1)),
                         tripod_design_constraints())


@dataclass(frozen=True)
class StanceForces:
    """Distributed forces of the stance legs.

    Attributes:
        forces: (m, 6) wrench [N, N*m] each leg applies to the body, in {B}, about the
            body origin (rows of legs not in stance are zero).
        admissible: every tripod's share of the wrench was produced exactly.
        fallback: a singular or badly conditioned tripod used the least-squares fallback.
        residual: (6,) commanded minus produced body wrench.
        condition: largest condition number among the tripods' 6 x 6 systems.
        pulling: (m,) the leg would have to pull on the ground (f_z < 0).
    """

    forces: np.ndarray
    admissible: bool
    fallback: bool
    residual: np.ndarray
    condition: float
    pulling: np.ndarray


class TripodDistributor:
    """Fast eq. 4.13 solve for one tripod; agrees with the general partitioned method.

    Args:
        sides: (3,) sides of the tripod's legs in the caller's order (+1 left, -1 right).
    """

    def __init__(self, sides: np.ndarray, max_condition: float = DEFAULT_MAX_CONDITION,
                 tol: float = DEFAULT_ADMISSIBLE_TOL) -> None:
        self.order = tripod_order(sides)
        self.max_condition = max_condition
        self.tol = tol

    def distribute(self, p_BF: np.ndarray, wrench: np.ndarray) -> Distribution:
        """Forces (3, 6) on the body for feet at p_BF (3, 3) [m] and body wrench (6,).

        Rows are in the caller's leg order. Never returns NaN: a singular or badly
        conditioned geometry (e.g. colinear feet) uses the least-squares fallback and is
        flagged, with the unproduced part of the wrench in ``residual``.
        """
        p = np.asarray(p_BF, dtype=float)[self.order]
        f = np.asarray(wrench, dtype=float)
        if f.shape != (6,) or p.shape != (3, 3) or not math.isfinite(f.sum() + p.sum()):
            # NaN and inf propagate through the sums: one check for all 15 values.
            if f.shape != (6,) or not np.all(np.isfinite(f)):
                raise ValueError(f"wrench must be 6 finite values, got {f!r}")
            raise ValueError(f"p_BF must be (3, 3) finite foot positions, got {p_BF!r}")
        (x1, y1, z1), (x2, y2, z2), (x3, y3, z3) = p.tolist()
        # Columns: f_x1, f_z1, f_x2 (+f_x3), f_y2 (+f_y3 + 2 f_y1), f_z2, f_z3.
        m = np.array([
            [1.0, 0.0, 2.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 4.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0, 1.0, 1.0],
            [0.0, y1, 0.0, -(z2 + z3 + 2 * z1), y2, y3],
            [z1, -x1, z2 + z3, 0.0, -x2, -x3],
            [-y1, 0.0, -(y2 + y3), x2 + x3 + 2 * x1, 0.0, 0.0],
        ])
        m_inv, condition = checked_inverse(m, self.max_condition)
        if m_inv is None:
            result = solve_least_squares(tripod_model(p), f, "tripod", self.tol)
            forces = np.empty_like(result.forces)
            forces[self.order] = result.forces
            return Distribution(forces, result.method, True, result.admissible,
                                result.residual, condition)
        fx1, fz1, fx2, fy2, fz2, fz3 = (m_inv @ f).tolist()
        fy1 = 2.0 * fy2
        # Rows (f, p x f) per leg; scalar arithmetic (np.cross costs ~15 us here).
        rows = [[fx1, fy1, fz1, y1 * fz1 - z1 * fy1, z1 * fx1 - x1 * fz1, x1 * fy1 - y1 * fx1],
                [fx2, fy2, fz2, y2 * fz2 - z2 * fy2, z2 * fx2 - x2 * fz2, x2 * fy2 - y2 * fx2],
                [fx2, fy2, fz3, y3 * fz3 - z3 * fy2, z3 * fx2 - x3 * fz3, x3 * fy2 - y3 * fx2]]
        forces = np.empty((3, 6))
        forces[self.order] = rows
        residual = f - forces.sum(axis=0)
        scale = max(1.0, max(abs(v) for v in f.tolist()))
        admissible = max(abs(v) for v in residual.tolist()) <= self.tol * scale
        return Distribution(forces, "tripod", False, admissible, residual, condition)


class HexapodForceDistribution:
    """Distribution of a body wrench over one tripod (single support) or both (double).

    Args:
        sides: (6,) sides of all legs (+1 left, -1 right), in joint order.
        tripod_a, tripod_b: leg indices of the two tripods.
    """

    def __init__(self, sides: np.ndarray, tripod_a: tuple[int, ...],
                 tripod_b: tuple[int, ...], max_condition: float = DEFAULT_MAX_CONDITION
                 ) -> None:
        sides = np.asarray(sides)
        self.num_legs = sides.shape[0]
        self.tripods = {"A": np.array(tripod_a), "B": np.array(tripod_b)}
        self.distributors = {k: TripodDistributor(sides[v], max_condition)
                             for k, v in self.tripods.items()}

    def stance_legs(self, share_a: float) -> np.ndarray:
        """Indices of the legs that carry load for tripod A's share ``share_a``."""
        if share_a >= 1.0:
            return self.tripods["A"]
        if share_a <= 0.0:
            return self.tripods["B"]
        return np.concatenate([self.tripods["A"], self.tripods["B"]])

    def distribute(self, p_BF: np.ndarray, wrench: np.ndarray, share_a: float) -> StanceForces:
        """Forces (6, 6) for feet p_BF (6, 3) [m], body wrench (6,), tripod A's share.

        share_a = 1: tripod A alone supports the body (B swings); 0: B alone; in between:
        double support with that fraction of the wrench on tripod A.
        """
        if not (0.0 <= share_a <= 1.0):
            raise ValueError(f"share_a must lie in [0, 1], got {share_a!r}")
        p = np.asarray(p_BF, dtype=float)
        f = np.asarray(wrench, dtype=float)
        if share_a in (0.0, 1.0):
            # Single support, the common case in walking: one tripod, no accumulation.
            name = "A" if share_a == 1.0 else "B"
            idx = self.tripods[name]
            result = self.distributors[name].distribute(p[idx], f)
            forces = np.zeros((self.num_legs, 6))
            forces[idx] = result.forces
            return StanceForces(forces, result.admissible, result.fallback, result.residual,
                                result.condition, forces[:, FZ] < 0.0)
        forces = np.zeros((self.num_legs, 6))
        residual = np.zeros(6)
        admissible, fallback, condition = True, False, 0.0
        for name, share in (("A", share_a), ("B", 1.0 - share_a)):
            if share <= 0.0:
                continue
            idx = self.tripods[name]
            result = self.distributors[name].distribute(p[idx], share * f)
            forces[idx] = result.forces
            residual += result.residual
            admissible &= result.admissible
            fallback |= result.fallback
            condition = max(condition, result.condition)
        return StanceForces(forces, admissible, fallback, residual, condition,
                            forces[:, FZ] < 0.0)
