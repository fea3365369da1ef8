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

from dataclasses import dataclass
import math

import numpy as np

from hexapod_common.jit import kernel
from hexapod_common.kinematics import skew

from .force_distribution import (
    DEFAULT_ADMISSIBLE_TOL,
    DEFAULT_MAX_CONDITION,
    DesignConstraints,
    Distribution,
    ParallelModel,
    cond1_kernel,
    invert_kernel,
)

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
    """Build the general ParallelModel of one tripod, legs in (lone, 2, 3) order (reference)."""
    return ParallelModel(point_foot_constraints(p_BF), np.tile([NX, NY, NZ], (3, 1)),
                         tripod_design_constraints())


@kernel
def least_squares_kernel(m, wrench, share, x):  # pragma: no cover - compiled
    """Solve |m x - share * wrench| -> min for a singular or badly conditioned m (6, 6).

    Householder QR with column pivoting; columns whose remaining norm is below 1e-10 of
    the largest are dropped (their x is 0), so the residual is orthogonal to every column
    of m to rounding precision. x (6,) is written (0 when nothing is finite).

    Scalar code, no LAPACK: the tick runs in real-time threads, where a BLAS thread pool
    that spins while it waits must not be woken.
    """
    n = m.shape[0]
    a = m.copy()
    b = np.empty(n)
    for i in range(n):
        b[i] = share * wrench[i]
    perm = np.arange(n)
    largest = 0.0
    for j in range(n):
        s = 0.0
        for i in range(n):
            s += a[i, j] * a[i, j]
        largest = max(largest, math.sqrt(s))
    rank = 0
    for k in range(n):
        best, pivot = -1.0, k
        for j in range(k, n):
            s = 0.0
            for i in range(k, n):
                s += a[i, j] * a[i, j]
            if s > best:
                best, pivot = s, j
        if not (math.sqrt(best) > 1e-10 * largest):
            break
        if pivot != k:
            for i in range(n):
                a[i, k], a[i, pivot] = a[i, pivot], a[i, k]
            perm[k], perm[pivot] = perm[pivot], perm[k]
        norm = math.sqrt(best)
        alpha = -norm if a[k, k] >= 0.0 else norm
        v = np.zeros(n)
        for i in range(k, n):
            v[i] = a[i, k]
        v[k] -= alpha
        vv = 0.0
        for i in range(k, n):
            vv += v[i] * v[i]
        if vv > 0.0:
            for j in range(k, n):
                d = 0.0
                for i in range(k, n):
                    d += v[i] * a[i, j]
                d *= 2.0 / vv
                for i in range(k, n):
                    a[i, j] -= d * v[i]
            d = 0.0
            for i in range(k, n):
                d += v[i] * b[i]
            d *= 2.0 / vv
            for i in range(k, n):
                b[i] -= d * v[i]
        rank += 1
    x[:] = 0.0
    for k in range(rank - 1, -1, -1):
        s = b[k]
        for j in range(k + 1, rank):
            s -= a[k, j] * x[perm[j]]
        x[perm[k]] = s / a[k, k]
    for i in range(n):
        if not math.isfinite(x[i]):
            x[:] = 0.0
            break


@kernel
def tripod_kernel(p_BF, legs, wrench, share, max_condition, tol, forces_out,
                  residual_out):  # pragma: no cover - compiled
    """Distribute one tripod's share of the wrench by eq. 4.13.

    Eq. 4.13 for one tripod: distribute ``share * wrench`` over the feet p_BF[legs] (legs in (lone
    leg, leg 2, leg 3) order, indices into p_BF's rows).

    Writes the rows legs of forces_out (wrench (f, p x f) of each leg on the body) and
    adds the unproduced part to residual_out. Returns (condition, admissible, fallback):
    the 1-norm condition number of the 6 x 6 matrix (inf when singular); whether the
    tripod's residual is within tol (relative to the largest wrench entry, at least 1);
    and whether the matrix was singular or worse than max_condition, so that the Minimum
    Force Set came from least_squares_kernel instead (the forces still meet every natural
    and design constraint; the wrench they miss is in the residual, App. A.4).
    """
    i1, i2, i3 = legs[0], legs[1], legs[2]
    x1, y1, z1 = p_BF[i1, 0], p_BF[i1, 1], p_BF[i1, 2]
    x2, y2, z2 = p_BF[i2, 0], p_BF[i2, 1], p_BF[i2, 2]
    x3, y3, z3 = p_BF[i3, 0], p_BF[i3, 1], p_BF[i3, 2]
    # Columns: f_x1, f_z1, f_x2 (+f_x3), f_y2 (+f_y3 + 2 f_y1), f_z2, f_z3.
    m = np.zeros((6, 6))
    m[0, 0], m[0, 2] = 1.0, 2.0
    m[1, 3] = 4.0
    m[2, 1], m[2, 4], m[2, 5] = 1.0, 1.0, 1.0
    m[3, 1], m[3, 3], m[3, 4], m[3, 5] = y1, -(z2 + z3 + 2.0 * z1), y2, y3
    m[4, 0], m[4, 1], m[4, 2], m[4, 4], m[4, 5] = z1, -x1, z2 + z3, -x2, -x3
    m[5, 0], m[5, 2], m[5, 3] = -y1, -(y2 + y3), x2 + x3 + 2.0 * x1
    inv = np.empty((6, 6))
    condition = math.inf
    if invert_kernel(m, inv):
        condition = cond1_kernel(m, inv)
        if not math.isfinite(condition):
            condition = math.inf
    x = np.zeros(6)
    fallback = not (condition <= max_condition)
    if fallback:
        least_squares_kernel(m, wrench, share, x)
    else:
        for i in range(6):
            acc = 0.0
            for j in range(6):
                acc += inv[i, j] * wrench[j]
            x[i] = share * acc
    fx1, fz1, fx2, fy2, fz2, fz3 = x[0], x[1], x[2], x[3], x[4], x[5]
    fy1 = 2.0 * fy2
    rows = ((i1, x1, y1, z1, fx1, fy1, fz1), (i2, x2, y2, z2, fx2, fy2, fz2),
            (i3, x3, y3, z3, fx2, fy2, fz3))
    for leg, px, py, pz, fx, fy, fz in rows:
        f = forces_out[leg]
        f[0], f[1], f[2] = fx, fy, fz
        f[3], f[4], f[5] = py * fz - pz * fy, pz * fx - px * fz, px * fy - py * fx
    scale, worst = 1.0, 0.0
    for c in range(6):
        w = share * wrench[c]
        r = w - forces_out[i1, c] - forces_out[i2, c] - forces_out[i3, c]
        residual_out[c] += r
        scale, worst = max(scale, abs(w)), max(worst, abs(r))
    return condition, worst <= tol * scale, fallback


@kernel
def stance_kernel(p_BF, tripods, wrench, share_a, max_condition, tol, forces_out,
                  residual_out):  # pragma: no cover - compiled
    """Distribute the wrench over both tripods by tripod A's load share.

    Both tripods (rows of tripods (2, 3), each in (lone, 2, 3) order): tripod A takes ``share_a``
    of the wrench, tripod B the rest (a tripod with no share is skipped). Returns (largest
    condition, all admissible, any fallback).
    """
    condition, admissible, fallback = 0.0, True, False
    for t in range(2):
        share = share_a if t == 0 else 1.0 - share_a
        if share <= 0.0:
            continue
        c, ok, fb = tripod_kernel(p_BF, tripods[t], wrench, share, max_condition, tol,
                                  forces_out, residual_out)
        admissible = admissible and ok
        fallback = fallback or fb
        condition = max(condition, c)
    return condition, admissible, fallback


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


def _checked_inputs(p_BF, wrench, num_legs: int) -> tuple[np.ndarray, np.ndarray]:
    """p_BF (num_legs, 3) and wrench (6,) as float arrays; ValueError naming the bad one."""
    p = np.asarray(p_BF, dtype=float)
    f = np.asarray(wrench, dtype=float)
    if f.shape != (6,) or p.shape != (num_legs, 3) or not math.isfinite(f.sum() + p.sum()):
        # NaN and inf propagate through the sums: one check for all the values.
        if f.shape != (6,) or not np.all(np.isfinite(f)):
            raise ValueError(f"wrench must be 6 finite values, got {f!r}")
        raise ValueError(f"p_BF must be ({num_legs}, 3) finite foot positions, got {p_BF!r}")
    return p, f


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
        """Return the forces (3, 6) on the body for feet p_BF (3, 3) [m] and body wrench (6,).

        Rows are in the caller's leg order. Never returns NaN: a singular or badly
        conditioned geometry (e.g. colinear feet) takes the least-squares Minimum Force
        Set and is flagged, with the unproduced part of the wrench in ``residual``.
        """
        p, f = _checked_inputs(p_BF, wrench, 3)
        forces = np.zeros((3, 6))
        residual = np.zeros(6)
        condition, admissible, fallback = tripod_kernel(p, self.order, f, 1.0,
                                                        self.max_condition, self.tol,
                                                        forces, residual)
        method = "tripod+fallback" if fallback else "tripod"
        return Distribution(forces, method, fallback, admissible, residual, condition)


class HexapodForceDistribution:
    """Distribution of a body wrench over one tripod (single support) or both (double).

    Args:
        sides: (6,) sides of all legs (+1 left, -1 right), in joint order.
        tripod_a, tripod_b: leg indices of the two tripods.
    """

    def __init__(self, sides: np.ndarray, tripod_a: tuple[int, ...],
                 tripod_b: tuple[int, ...], max_condition: float = DEFAULT_MAX_CONDITION,
                 tol: float = DEFAULT_ADMISSIBLE_TOL) -> None:
        sides = np.asarray(sides)
        self.num_legs = sides.shape[0]
        self.tripods = {"A": np.array(tripod_a), "B": np.array(tripod_b)}
        #: (2, 3) global leg indices of tripods A and B in (lone leg, leg 2, leg 3) order.
        self.tripod_rows = np.array([v[tripod_order(sides[v])] for v in self.tripods.values()])
        self.max_condition = max_condition
        self.tol = tol

    def distribute(self, p_BF: np.ndarray, wrench: np.ndarray, share_a: float) -> StanceForces:
        """Return the forces (6, 6) for feet p_BF (6, 3) [m], body wrench (6,), A's share.

        share_a = 1: tripod A alone supports the body (B swings); 0: B alone; in between:
        double support with that fraction of the wrench on tripod A.
        """
        if not (0.0 <= share_a <= 1.0):
            raise ValueError(f"share_a must lie in [0, 1], got {share_a!r}")
        p, f = _checked_inputs(p_BF, wrench, self.num_legs)
        forces = np.zeros((self.num_legs, 6))
        residual = np.zeros(6)
        condition, admissible, fallback = stance_kernel(
            p, self.tripod_rows, f, float(share_a), self.max_condition, self.tol, forces,
            residual)
        return StanceForces(forces, admissible, fallback, residual, condition,
                            forces[:, FZ] < 0.0)
