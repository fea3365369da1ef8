"""Force distribution over every foot in contact, within what the ground can take (a QP).

The thesis distributes the body wrench tripod by tripod in closed form (eq. 4.7-4.13,
``stance_distribution``), each tripod taking its load share. Nothing in it keeps a foot
from pulling on the ground or from pushing outside its friction cone. This module keeps
that solution wherever it is admissible and otherwise finds the admissible forces
closest to it, over all the feet in contact together (3 to 6 here; any number of feet):

    minimise    sum_k w_k |f_k - f_ref,k|^2                    (w_k = 1 / max(s_k, 0.02))
    subject to  sum_k f_k = F,   sum_k p_k x f_k = M           (the commanded wrench)
                s_k f_min <= n . f_k <= s_k f_max             (feet push, not too hard)
                |t1 . f_k| + |t2 . f_k| <= mu' n . f_k         (friction pyramid)

f_k is foot k's force on the body in {B} (the ground's reaction on the foot, carried
through a massless leg); f_ref the thesis' solution; s_k the foot's load share (its
tripod's share; feet without share carry nothing); n the ground normal and t1, t2 two
tangents, in {B}; mu' = (1 - friction_margin) mu. The pyramid has its corners on the
tangents, as MuJoCo's pyramidal cone, so it lies inside the round cone of mu'.
The load share enters the bounds and the weights, so a foot's force goes to zero
continuously as its share does (lift-off, touchdown, double support).

When the constraints leave no way to produce the whole wrench, its least important parts
are given up first, each scaled down along itself as little as the limits allow
(``PRIORITY``): the x and y forces and the yaw moment (scale alpha) before the roll and
pitch moments (scale beta); the vertical force is kept. (The thesis-era unilateral limit
scales the whole wrench beyond weight support with the tripod solution alone.) Only when
even the vertical force alone cannot be produced (the body centre outside the support)
does the wrench become a weighted least-squares goal, the vertical force, roll and pitch
moments given up last. The result is always finite and within the bounds and the
cone.

The QP is solved by DAQP (``daqp``), a dual active-set solver for small dense problems:
bench/bench_force_distribution.py compares it with quadprog; the issue's note has the
other solvers measured.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import daqp
import numpy as np

from hexapod_common.jit import kernel
from hexapod_common.params import param, validate

#: When the whole wrench cannot be produced: the costs of scaling down the x, y forces and
#: yaw moment (alpha: a 1 % cut costs as much as a 10 N deviation from the thesis'
#: forces) and the roll and pitch moments (beta: 1000 times more); then, should even that
#: fail, the weights of the wrench components' errors [f_x, f_y, f_z, n_x, n_y, n_z]
#: (moments per (0.15 m)^2, the lever of a foot: z, roll and pitch 100 times x, y, yaw).
PRIORITY = np.array([1e6, 1e9, 1e3, 1e3, 1e5, 1e5 / 0.0225, 1e5 / 0.0225, 1e3 / 0.0225])
#: Problem modes of qp_problem_kernel.
EXACT, SCALED, SOFT = 0, 1, 2
#: Least load share used as a weight (a foot with a tiny share costs 50 times more).
MIN_WEIGHT_SHARE = 0.02
#: daqp's "no bound".
_INF = 1e30
#: Equality and inequality row types of daqp (``sense``).
_EQUALITY, _INEQUALITY = 5, 0
#: Constraint rows per foot: the normal force bounds and the four faces of the pyramid.
ROWS_PER_FOOT = 5
METHODS = ("qp", "thesis")


@dataclass(frozen=True)
class DistributionParams:
    """How the stance legs' forces are chosen (mirrored in config/controller.yaml)."""

    method: str = param("qp", "-",
                        doc="qp: the thesis' tripod solution where it is admissible, else "
                            "the closest admissible forces over all feet in contact; "
                            "thesis: the tripod solution with the unilateral scale")
    friction_coefficient: float = param(1.0, "-", 0.01, 5.0,
                                        doc="friction coefficient mu of the feet on the "
                                            "ground (default: the simulator's; the "
                                            "scenarios pass theirs)")
    friction_margin: float = param(0.2, "-", 0.0, 0.95,
                                   doc="feet are asked for at most (1 - margin) mu")
    max_foot_force: float = param(80.0, "N", 1.0, 1e4,
                                  doc="largest normal force asked of a foot at full share")

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"parameter 'method' = {self.method!r} must be one of "
                             f"{', '.join(METHODS)}")

    @property
    def mu(self) -> float:
        """The friction coefficient the forces are kept within, (1 - margin) mu."""
        return (1.0 - self.friction_margin) * self.friction_coefficient


@kernel
def ground_frame_kernel(R_WB, frame):  # pragma: no cover - compiled
    """Fill frame (3, 3) with the ground normal n and tangents t1, t2 in {B} (rows).

    Flat ground: n = R_WB^T e_z; t1 is the body x axis made tangent, t2 = n x t1.
    """
    for j in range(3):
        frame[0, j] = R_WB[2, j]
    nx = frame[0, 0]
    t = np.empty(3)
    t[0], t[1], t[2] = 1.0 - nx * frame[0, 0], -nx * frame[0, 1], -nx * frame[0, 2]
    norm = math.sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2])
    if norm < 1e-9:                 # body x along the normal: take body y instead
        ny = frame[0, 1]
        t[0], t[1], t[2] = -ny * frame[0, 0], 1.0 - ny * frame[0, 1], -ny * frame[0, 2]
        norm = math.sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2])
    for j in range(3):
        frame[1, j] = t[j] / norm
    n0, n1, n2 = frame[0, 0], frame[0, 1], frame[0, 2]
    a0, a1, a2 = frame[1, 0], frame[1, 1], frame[1, 2]
    frame[2, 0], frame[2, 1], frame[2, 2] = n1 * a2 - n2 * a1, n2 * a0 - n0 * a2, n0 * a1 - n1 * a0


@kernel
def foot_limits_kernel(f, frame, share, f_min, f_max, mu, tol):  # pragma: no cover - compiled
    """Return (inside, friction use) of one foot force f (3,) in {B}.

    inside: share f_min - tol <= n.f <= share f_max + tol and |t1.f| + |t2.f| <= mu n.f + tol;
    friction use: (|t1.f| + |t2.f|) / (mu n.f) (0 for no force, inf when n.f <= 0).
    """
    fn = frame[0, 0] * f[0] + frame[0, 1] * f[1] + frame[0, 2] * f[2]
    ft = (abs(frame[1, 0] * f[0] + frame[1, 1] * f[1] + frame[1, 2] * f[2])
          + abs(frame[2, 0] * f[0] + frame[2, 1] * f[1] + frame[2, 2] * f[2]))
    inside = (fn >= share * f_min - tol and fn <= share * f_max + tol
              and ft <= mu * fn + tol)
    if fn > 0.0:
        use = ft / (mu * fn)
    elif ft == 0.0 and fn == 0.0:
        use = 0.0
    else:
        use = math.inf
    return inside, use


@kernel
def reference_admissible_kernel(forces, legs, n, share, frame, f_min, f_max, mu,
                                tol):  # pragma: no cover - compiled
    """Whether the forces (m, >=3) of the feet legs[:n] are all within their limits."""
    for k in range(n):
        leg = legs[k]
        inside, _ = foot_limits_kernel(forces[leg], frame, share[leg], f_min, f_max, mu, tol)
        if not inside:
            return False
    return True


@kernel
def wrench_rows_kernel(p_BF, legs, n):  # pragma: no cover - compiled
    """Return A (6, 3n): the wrench of the stacked forces of feet legs[:n] is A x.

    Rows: sum f = F, sum p x f = M.
    """
    A = np.zeros((6, 3 * n))
    for k in range(n):
        px, py, pz = p_BF[legs[k], 0], p_BF[legs[k], 1], p_BF[legs[k], 2]
        c = 3 * k
        A[0, c], A[1, c + 1], A[2, c + 2] = 1.0, 1.0, 1.0
        A[3, c + 1], A[3, c + 2] = -pz, py
        A[4, c], A[4, c + 2] = pz, -px
        A[5, c], A[5, c + 1] = -py, px
    return A


@kernel
def equality_solution_kernel(p_BF, legs, n, share, f_ref, wrench,
                             forces):  # pragma: no cover - compiled
    """Write the QP's optimum without its inequalities into forces (m, 6); False if singular.

    minimise sum_k w_k |f_k - f_ref,k|^2 subject to the wrench rows alone (the module
    docstring's cost and equalities): f = f_ref + W^-1 A' lambda with (A W^-1 A') lambda =
    wrench - A f_ref. Where these forces are within every foot's limits they are the QP's
    solution (no inequality is active), so a caller that checks them can skip the solve.
    Rows of feet not in legs[:n] are zeroed; columns 3-5 are p x f.
    """
    A = wrench_rows_kernel(p_BF, legs, n)
    inv_w = np.empty(3 * n)
    r = np.empty(3 * n)
    for k in range(n):
        for i in range(3):
            inv_w[3 * k + i] = max(share[legs[k]], MIN_WEIGHT_SHARE)
            r[3 * k + i] = f_ref[legs[k], i]
    M = np.zeros((6, 6))
    rhs = np.empty(6)
    for a in range(6):
        acc = 0.0
        for j in range(3 * n):
            acc += A[a, j] * r[j]
        rhs[a] = wrench[a] - acc
        for b in range(6):
            acc = 0.0
            for j in range(3 * n):
                acc += A[a, j] * inv_w[j] * A[b, j]
            M[a, b] = acc
    if abs(np.linalg.det(M)) < 1e-12:
        return False
    lam = np.linalg.solve(M, rhs)
    forces[:, :] = 0.0
    for k in range(n):
        leg = legs[k]
        f = forces[leg]
        for i in range(3):
            acc = 0.0
            for a in range(6):
                acc += A[a, 3 * k + i] * lam[a]
            f[i] = r[3 * k + i] + inv_w[3 * k + i] * acc
        px, py, pz = p_BF[leg, 0], p_BF[leg, 1], p_BF[leg, 2]
        f[3], f[4], f[5] = py * f[2] - pz * f[1], pz * f[0] - px * f[2], px * f[1] - py * f[0]
    for i in range(6):
        for k in range(n):
            if not math.isfinite(forces[legs[k], i]):
                return False
    return True


@kernel
def qp_problem_kernel(p_BF, legs, n, share, f_ref, wrench, frame, f_min, f_max, mu, mode,
                      priority, H, g, A, bu, bl, sense):  # pragma: no cover - compiled
    """Fill the DAQP problem of the module docstring for the feet legs[:n].

    H, g: cost 0.5 x'Hx + g'x over x = the stacked forces (3n,), plus in mode SCALED the
    scales (alpha, beta). Rows of A with bounds bl <= A x <= bu and their sense:
    - mode EXACT: the 6 wrench equalities, then per foot its normal force bounds and the
      four faces of its pyramid (6 + 5n rows);
    - mode SCALED: the wrench equalities with the vertical force exact, the x, y forces and
      yaw moment scaled by alpha and the roll and pitch moments by beta, both in [0, 1]
      and costing ``priority[0]`` (1 - alpha)^2 / 2 and ``priority[1]`` (1 - beta)^2 / 2;
      then the foot rows and the scales' bounds (6 + 5n + 2 rows);
    - mode SOFT: no wrench row; the wrench error costs ``priority[2:8]`` per component
      (a weighted least squares), then the foot rows (5n rows).
    """
    H[:, :] = 0.0
    A[:, :] = 0.0
    g[:] = 0.0
    for k in range(n):
        leg = legs[k]
        w = 1.0 / max(share[leg], MIN_WEIGHT_SHARE)
        for i in range(3):
            H[3 * k + i, 3 * k + i] = w
            g[3 * k + i] = -w * f_ref[leg, i]
    # Wrench rows: sum f = F, sum p x f = M.
    W = wrench_rows_kernel(p_BF, legs, n)
    row = 0
    if mode == SOFT:
        for i in range(3 * n):
            for j in range(3 * n):
                acc = 0.0
                for r in range(6):
                    acc += W[r, i] * priority[2 + r] * W[r, j]
                H[i, j] += acc
            acc = 0.0
            for r in range(6):
                acc += W[r, i] * priority[2 + r] * wrench[r]
            g[i] -= acc
    else:
        for r in range(6):
            for j in range(3 * n):
                A[r, j] = W[r, j]
            bu[r], bl[r], sense[r] = wrench[r], wrench[r], _EQUALITY
        if mode == SCALED:
            a, b = 3 * n, 3 * n + 1
            for r in (0, 1, 5):
                A[r, a] = -wrench[r]
                bu[r], bl[r] = 0.0, 0.0
            for r in (3, 4):
                A[r, b] = -wrench[r]
                bu[r], bl[r] = 0.0, 0.0
            H[a, a], g[a] = priority[0], -priority[0]
            H[b, b], g[b] = priority[1], -priority[1]
        row = 6
    for k in range(n):
        s = share[legs[k]]
        c = 3 * k
        for j in range(3):
            A[row, c + j] = frame[0, j]
        bl[row], bu[row], sense[row] = s * f_min, s * f_max, _INEQUALITY
        row += 1
        for s1 in (1.0, -1.0):
            for s2 in (1.0, -1.0):
                for j in range(3):
                    A[row, c + j] = s1 * frame[1, j] + s2 * frame[2, j] - mu * frame[0, j]
                bl[row], bu[row], sense[row] = -_INF, 0.0, _INEQUALITY
                row += 1
    if mode == SCALED:
        for j in range(2):
            A[row, 3 * n + j] = 1.0
            bl[row], bu[row], sense[row] = 0.0, 1.0, _INEQUALITY
            row += 1


@kernel
def apply_solution_kernel(x, legs, n, p_BF, frame, share, wrench, f_min, f_max, mu, tol,
                          forces, residual, friction_use):  # pragma: no cover - compiled
    """Write the QP's forces x (3n,) into forces (m, 6) and report on them.

    Rows of feet not in legs[:n] are zeroed. residual (6,): commanded minus produced wrench;
    friction_use (m,): each foot's (|f_t| / mu' f_n), 0 without force. Returns whether every
    foot force is within its limits (within tol) and finite.
    """
    forces[:, :] = 0.0
    friction_use[:] = 0.0
    for i in range(6):
        residual[i] = wrench[i]
    ok = True
    for k in range(n):
        leg = legs[k]
        f = forces[leg]
        for i in range(3):
            f[i] = x[3 * k + i]
        px, py, pz = p_BF[leg, 0], p_BF[leg, 1], p_BF[leg, 2]
        f[3], f[4], f[5] = py * f[2] - pz * f[1], pz * f[0] - px * f[2], px * f[1] - py * f[0]
        for i in range(6):
            residual[i] -= f[i]
            ok = ok and math.isfinite(f[i])
        inside, use = foot_limits_kernel(f, frame, share[leg], f_min, f_max, mu, tol)
        friction_use[leg] = use
        ok = ok and inside
    return ok


@kernel
def friction_use_kernel(forces, legs, n, frame, mu, friction_use):  # pragma: no cover
    """friction_use (m,) of the feet legs[:n] (0 for the others)."""
    friction_use[:] = 0.0
    for k in range(n):
        _, use = foot_limits_kernel(forces[legs[k]], frame, 1.0, -math.inf, math.inf, mu, 0.0)
        friction_use[legs[k]] = use


class QPWorkspace:
    """Arrays of the DAQP problems for 1..max_feet feet, allocated once (none per tick)."""

    def __init__(self, max_feet: int = 6) -> None:
        self.problems = {}
        for n in range(1, max_feet + 1):
            for mode, variables, rows in ((EXACT, 3 * n, 6 + ROWS_PER_FOOT * n),
                                          (SCALED, 3 * n + 2, 8 + ROWS_PER_FOOT * n),
                                          (SOFT, 3 * n, ROWS_PER_FOOT * n)):
                self.problems[n, mode] = (
                    np.zeros((variables, variables)), np.zeros(variables),
                    np.zeros((rows, variables)), np.zeros(rows), np.zeros(rows),
                    np.zeros(rows, dtype=np.int32))


def solve_qp(ws: QPWorkspace, p_BF, legs, n, share, f_ref, wrench, frame, f_min, f_max,
             mu) -> tuple[np.ndarray, int]:
    """Solve the distribution QP for the feet legs[:n]; returns (x (3n,), mode).

    Mode EXACT: the wrench is produced. SCALED: its x, y, yaw part and then its roll and
    pitch part were scaled down as little as the limits allow, the vertical force kept.
    SOFT: even the vertical force alone was
    impossible (the body is outside the support); the wrench was a weighted
    least-squares goal. x is NaN when every solve
    failed (never seen); the caller then keeps its fallback.
    """
    for mode in (EXACT, SCALED, SOFT):
        H, g, A, bu, bl, sense = ws.problems[n, mode]
        qp_problem_kernel(p_BF, legs, n, share, f_ref, wrench, frame, f_min, f_max, mu, mode,
                          PRIORITY, H, g, A, bu, bl, sense)
        x, _, flag, _ = daqp.solve(H, g, A, bu, bl, sense)
        if flag > 0:
            return np.ascontiguousarray(np.asarray(x)[:3 * n]), mode
    return np.full(3 * n, np.nan), -1


@dataclass(frozen=True)
class AdmissibleForces:
    """Result of :meth:`AdmissibleDistribution.distribute`.

    Attributes:
        forces: (m, 6) wrench each foot applies to the body in {B} (zero rows for feet
            without share).
        exact: the commanded wrench is produced (within 1e-9 relative).
        residual: (6,) commanded minus produced wrench.
        used_qp: the reference was not admissible, so the QP chose the forces.
        friction_use: (m,) |f_t| / (mu' f_n) per foot (<= 1 inside the pyramid).
    """

    forces: np.ndarray
    exact: bool
    residual: np.ndarray
    used_qp: bool
    friction_use: np.ndarray


class AdmissibleDistribution:
    """The QP of the module docstring for any number of feet (App. A.5 allows any p).

    Args:
        params: friction coefficient and margin, largest foot force.
        min_foot_force: least normal force of a foot at full share [N] (negative counts
            as 0: a foot inside its friction cone must push).
    """

    def __init__(self, params: DistributionParams | None = None,
                 min_foot_force: float = 1.0, max_feet: int = 6) -> None:
        self.params = params or DistributionParams()
        validate(self.params)
        self.f_min = max(0.0, float(min_foot_force))
        self.workspace = QPWorkspace(max_feet)

    def distribute(self, p_BF: np.ndarray, wrench: np.ndarray, share: np.ndarray,
                   f_ref: np.ndarray, R_WB: np.ndarray | None = None) -> AdmissibleForces:
        """Distribute a wrench over feet p_BF (m, 3) [m] with load shares (m,), near f_ref (m, 3).

        wrench (6,) in {B} about the body origin; R_WB the body attitude (level when None).
        Feet with share 0 carry nothing.
        """
        p = np.asarray(p_BF, dtype=float)
        w = np.asarray(wrench, dtype=float)
        s = np.asarray(share, dtype=float)
        ref = np.asarray(f_ref, dtype=float)
        m = p.shape[0]
        if (p.ndim != 2 or p.shape[1] != 3 or s.shape != (m,) or ref.shape[0] != m
                or ref.shape[1] < 3 or w.shape != (6,)):
            raise ValueError(f"expected p_BF (m, 3), share (m,), f_ref (m, 3), wrench (6,); got "
                             f"{p.shape}, {s.shape}, {ref.shape}, {w.shape}")
        for name, v in (("p_BF", p), ("wrench", w), ("share", s), ("f_ref", ref)):
            if not np.all(np.isfinite(v)):
                raise ValueError(f"{name} must be finite, got {v.tolist()}")
        if np.any(s < 0) or np.any(s > 1):
            raise ValueError(f"share must lie in [0, 1], got {s.tolist()}")
        frame = np.empty((3, 3))
        ground_frame_kernel(np.eye(3) if R_WB is None else np.asarray(R_WB, dtype=float), frame)
        legs = np.flatnonzero(s > 0.0).astype(np.int64)
        n = legs.size
        pr = self.params
        forces, residual, use = np.zeros((m, 6)), np.zeros(6), np.zeros(m)
        full = np.zeros((m, 6))
        full[:, :3] = ref[:, :3]
        made = np.concatenate([ref[:, :3].sum(0), np.cross(p, ref[:, :3]).sum(0)])
        if n and np.all(np.abs(made - w) <= 1e-9 * max(1.0, np.max(np.abs(w)))) and (
                reference_admissible_kernel(full, legs, n, s, frame, self.f_min,
                                            pr.max_foot_force, pr.mu, 1e-9)):
            x = ref[legs, :3].reshape(-1)
            used = False
        elif n:
            x, _ = solve_qp(self.workspace, p, legs, n, s, ref, w, frame, self.f_min,
                            pr.max_foot_force, pr.mu)
            used = True
        else:
            x, used = np.zeros(0), False
        apply_solution_kernel(np.ascontiguousarray(x), legs, n, p, frame, s, w, self.f_min,
                              pr.max_foot_force, pr.mu, 1e-6, forces, residual, use)
        exact = bool(np.max(np.abs(residual)) <= 1e-9 * max(1.0, np.max(np.abs(w))))
        return AdmissibleForces(forces, exact, residual, used, use)
