"""Force distribution of parallel virtual models (thesis App. A.5), general in p, n, l, r.

A parallel virtual model has ``p`` serial paths (legs) acting on one action frame (the
body). Path ``i`` contributes a generalized force ``F_i`` (n,) and the contributions must
sum to the commanded ``F`` (A.9). The stacked unknown is ``x = [F_1; ...; F_p]`` (pn,);
the global index of component ``c`` of path ``i`` is ``i * n + c``.

Constraints (A.10):
- sum rows: ``sum_i F_i = F`` (n rows);
- natural constraints, ``l`` per path: ``N_i F_i = t_i^c`` (e.g. zero moment about a point
  foot; ``t^c`` are the constrained torques of limp joints or passive springs, A.11);
- design constraints, ``s`` of them (``r = p d - n`` with ``d = n - l`` are needed for a
  square K), written in the form of A.16 / A.19:
  ``x[rfs_j] = c_j - sum_k B[j, k] * x[free_k]``, where ``free`` is the Minimum Force Set
  ``mfs`` followed by the unconstrained redundant components ``r1`` (empty when s = r).

Solvers (all return a :class:`Distribution`):
- :func:`solve_full`: assemble K (pn x pn) and solve it directly: the reference;
- :func:`solve_partitioned`: extended partitioned force set method (A.11-A.18): the
  Constrained Force Set (CFS, l components per path) is eliminated with p l x l solves
  (A.12-A.15), the Redundant Force Set (RFS) with the design constraints (A.16-A.17), and
  one n x n system (A.18) gives the Minimum Force Set (MFS);
- :func:`solve_pseudo_inverse`: s <= r design constraints (A.19-A.22): the n x (n + r - s)
  system is solved with the Moore-Penrose pseudo-inverse A^T (A A^T)^-1.

Admissibility (App. A.4): a wrench the paths cannot produce is detected, not silently
applied: when the n x n system is singular or badly conditioned the solvers fall back to
a least-squares (minimum-norm) solution of the whole constraint set, set ``fallback``,
and report the part of ``F`` that is not produced (``residual``). They never return NaN.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np

from hexapod_common.jit import kernel

#: Condition number (1-norm) above which the n x n system counts as badly conditioned.
DEFAULT_MAX_CONDITION = 1e8
#: Relative residual above which a commanded wrench counts as not admissible.
DEFAULT_ADMISSIBLE_TOL = 1e-8


@dataclass(frozen=True)
class Distribution:
    """Result of a force distribution.

    Attributes:
        forces: (p, n) generalized force of each path on the action frame.
        method: "full", "partitioned", "pseudo_inverse" or "<method>+fallback".
        fallback: the primary method was singular or badly conditioned and a
            least-squares solution was used instead.
        admissible: the commanded force is produced (sum of forces equals it within
            tolerance) and all constraints hold.
        residual: (n,) commanded minus produced generalized force.
        condition: 1-norm condition number of the matrix the method inverted (inf when
            singular).
    """

    forces: np.ndarray
    method: str
    fallback: bool
    admissible: bool
    residual: np.ndarray
    condition: float


@dataclass(frozen=True)
class DesignConstraints:
    """Design constraints ``x[rfs] = c - B @ x[free]`` with ``free = mfs + r1`` (A.16, A.19).

    Attributes:
        mfs: (n,) global indices of the Minimum Force Set.
        rfs: (s,) global indices of the constrained redundant components (f^r, or f^r2).
        B: (s, n + r - s) design constraint matrix acting on [x[mfs]; x[r1]].
        c: (s,) constants or control variables.
        r1: (r - s,) global indices of redundant components left free (pseudo-inverse
            variant only; empty for the partitioned form).
    """

    mfs: np.ndarray
    rfs: np.ndarray
    B: np.ndarray
    c: np.ndarray
    r1: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    def __post_init__(self) -> None:
        for name in ("mfs", "rfs", "r1"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=int).reshape(-1))
        object.__setattr__(self, "B", np.asarray(self.B, dtype=float))
        object.__setattr__(self, "c", np.asarray(self.c, dtype=float).reshape(-1))
        s, nfree = self.rfs.size, self.mfs.size + self.r1.size
        if self.B.shape != (s, nfree):
            raise ValueError(f"B must have shape ({s}, {nfree}) (rfs x [mfs; r1]), "
                             f"got {self.B.shape}")
        if self.c.shape != (s,):
            raise ValueError(f"c must have {s} entries (one per rfs component), "
                             f"got {self.c.shape[0]}")
        if not (np.all(np.isfinite(self.B)) and np.all(np.isfinite(self.c))):
            raise ValueError("design constraints B and c must be finite")
        allidx = np.concatenate([self.mfs, self.rfs, self.r1])
        if np.unique(allidx).size != allidx.size:
            raise ValueError("mfs, rfs and r1 must not share components")

    def matrix(self, num_unknowns: int) -> np.ndarray:
        """Return the design constraint rows D (s, pn) of K in general form: D x = c."""
        d = np.zeros((self.rfs.size, num_unknowns))
        d[np.arange(self.rfs.size), self.rfs] = 1.0
        free = np.concatenate([self.mfs, self.r1])
        d[:, free] += self.B
        return d


class ParallelModel:
    """Constraint structure of a parallel virtual model with p paths (App. A.5).

    Args:
        natural: (p, l, n) natural constraint matrices N_i (rows of N_i F_i = t_i^c).
        cfs: (p, l) components of each path forming its Constrained Force Set; the
            l x l block N_i[:, cfs_i] (J^ib) must be invertible.
        design: the design constraints.
        constrained_torques: (p, l) t^c, zero by default (limp joints: 0; a passive
            spring: k theta).
    """

    def __init__(self, natural: np.ndarray, cfs: np.ndarray, design: DesignConstraints,
                 constrained_torques: np.ndarray | None = None) -> None:
        natural = np.asarray(natural, dtype=float)
        if natural.ndim != 3:
            raise ValueError(f"natural must have shape (p, l, n), got {natural.shape}")
        if not np.all(np.isfinite(natural)):
            raise ValueError("natural constraint matrices hold non-finite values")
        self.p, self.l, self.n = natural.shape
        self.d = self.n - self.l
        self.r = self.p * self.d - self.n
        if self.d <= 0:
            raise ValueError(f"l = {self.l} natural constraints leave no force per path "
                             f"(n = {self.n})")
        cfs = np.asarray(cfs, dtype=int)
        if cfs.shape != (self.p, self.l):
            raise ValueError(f"cfs must have shape ({self.p}, {self.l}), got {cfs.shape}")
        if np.any(cfs < 0) or np.any(cfs >= self.n):
            raise ValueError(f"cfs components must lie in [0, {self.n}), got {cfs.tolist()}")
        tc = (np.zeros((self.p, self.l)) if constrained_torques is None
              else np.asarray(constrained_torques, dtype=float))
        if tc.shape != (self.p, self.l):
            raise ValueError(f"constrained_torques must have shape ({self.p}, {self.l}), "
                             f"got {tc.shape}")
        if not np.all(np.isfinite(tc)):
            raise ValueError("constrained_torques hold non-finite values")
        self.natural = natural
        self.cfs = cfs
        self.constrained_torques = tc
        # The complement of the CFS in each path: the components of f^ia, in index order.
        mask = np.ones((self.p, self.n), dtype=bool)
        mask[np.arange(self.p)[:, None], cfs] = False
        if np.any(mask.sum(axis=1) != self.d):
            raise ValueError("cfs rows must name l distinct components per path")
        self.a_comp = np.nonzero(mask)[1].reshape(self.p, self.d)
        self.a_global = (np.arange(self.p)[:, None] * self.n + self.a_comp).reshape(-1)
        self.b_global = (np.arange(self.p)[:, None] * self.n + cfs).reshape(-1)
        # Position of each global a-component in the stacked f^a vector.
        self._a_pos = np.full(self.p * self.n, -1)
        self._a_pos[self.a_global] = np.arange(self.a_global.size)
        self.design = design
        for name in ("mfs", "rfs", "r1"):
            idx = getattr(design, name)
            if np.any(idx < 0) or np.any(idx >= self.p * self.n) or np.any(self._a_pos[idx] < 0):
                raise ValueError(f"design.{name} must name components outside the CFS, "
                                 f"got {idx.tolist()}")
        if design.mfs.size != self.n:
            raise ValueError(f"the Minimum Force Set must have n = {self.n} components, "
                             f"got {design.mfs.size}")
        covered = design.mfs.size + design.rfs.size + design.r1.size
        if covered != self.p * self.d:
            raise ValueError(f"mfs + rfs + r1 must cover all {self.p * self.d} non-CFS "
                             f"components, got {covered}")

    # Shared pieces ------------------------------------------------------------------
    def eliminate_cfs(self):
        """A.12-A.15: Q_i (p, l, d) and w_i = (J^ib)^-1 t^c (p, l), so f^ib = Q f^ia + w."""
        rows = np.arange(self.p)[:, None, None]
        lrows = np.arange(self.l)[None, :, None]
        jb = self.natural[rows, lrows, self.cfs[:, None, :]]
        ja = self.natural[rows, lrows, self.a_comp[:, None, :]]
        rhs = np.concatenate([-ja, self.constrained_torques[:, :, None]], axis=2)
        sol = np.linalg.solve(jb, rhs)
        return sol[:, :, :self.d], sol[:, :, self.d]

    def reduced_matrix(self, q: np.ndarray, w: np.ndarray):
        """G (n, p d): contribution of each a-component to the sum; u = sum E_b w (n,)."""
        g = np.zeros((self.p, self.n, self.d))
        pidx = np.arange(self.p)[:, None]
        g[pidx, self.a_comp, np.arange(self.d)[None, :]] = 1.0
        g[pidx, self.cfs, :] += q if q.size else 0.0
        u = np.zeros(self.n)
        np.add.at(u, self.cfs.reshape(-1), w.reshape(-1))
        return g.transpose(1, 0, 2).reshape(self.n, self.p * self.d), u

    def assemble(self, f_a: np.ndarray, q: np.ndarray, w: np.ndarray) -> np.ndarray:
        """Assemble the forces (p, n) from the stacked f^a (p d,): f^ib = Q f^ia + w (A.12)."""
        fa = f_a.reshape(self.p, self.d)
        fb = np.einsum("pld,pd->pl", q, fa) + w
        forces = np.zeros((self.p, self.n))
        pidx = np.arange(self.p)[:, None]
        forces[pidx, self.a_comp] = fa
        forces[pidx, self.cfs] = fb
        return forces

    def constraint_matrix(self) -> tuple[np.ndarray, np.ndarray]:
        """K (rows, pn) and the fixed part of the right-hand side (A.10)."""
        pn = self.p * self.n
        sum_rows = np.tile(np.eye(self.n), (1, self.p))
        nat = np.zeros((self.p * self.l, pn))
        for i in range(self.p):
            nat[i * self.l:(i + 1) * self.l, i * self.n:(i + 1) * self.n] = self.natural[i]
        k = np.vstack([sum_rows, nat, self.design.matrix(pn)])
        rhs_fixed = np.concatenate([self.constrained_torques.reshape(-1), self.design.c])
        return k, rhs_fixed

    def residual(self, forces: np.ndarray, wrench: np.ndarray) -> np.ndarray:
        return wrench - forces.sum(axis=0)

    def constraint_violation(self, forces: np.ndarray) -> float:
        """Largest violation of the natural and design constraints by ``forces``."""
        nat = np.einsum("pln,pn->pl", self.natural, forces) - self.constrained_torques
        x = forces.reshape(-1)
        des = self.design.matrix(x.size) @ x - self.design.c
        return float(max(np.max(np.abs(nat), initial=0.0), np.max(np.abs(des), initial=0.0)))


def _check_wrench(wrench: np.ndarray, n: int) -> np.ndarray:
    f = np.asarray(wrench, dtype=float)
    if f.shape != (n,):
        raise ValueError(f"wrench must have shape ({n},), got {f.shape}")
    if not np.all(np.isfinite(f)):
        raise ValueError(f"wrench holds non-finite values: {f.tolist()}")
    return f


@kernel
def invert_kernel(m, out):  # pragma: no cover - compiled
    """Invert a square matrix by Gauss-Jordan elimination with partial pivoting.

    Gauss-Jordan inverse with partial pivoting of the square matrix m into out; returns False when
    a pivot is zero or not finite (singular matrix).
    """
    n = m.shape[0]
    a = m.copy()
    for i in range(n):
        for j in range(n):
            out[i, j] = 1.0 if i == j else 0.0
    for col in range(n):
        piv, best = col, abs(a[col, col])
        for r in range(col + 1, n):
            if abs(a[r, col]) > best:
                piv, best = r, abs(a[r, col])
        if not (best > 0.0) or not math.isfinite(best):
            return False
        if piv != col:
            for j in range(n):
                a[col, j], a[piv, j] = a[piv, j], a[col, j]
                out[col, j], out[piv, j] = out[piv, j], out[col, j]
        d = 1.0 / a[col, col]
        for j in range(n):
            a[col, j] *= d
            out[col, j] *= d
        for r in range(n):
            if r != col:
                fac = a[r, col]
                if fac != 0.0:
                    for j in range(n):
                        a[r, j] -= fac * a[col, j]
                        out[r, j] -= fac * out[col, j]
    return True


@kernel
def cond1_kernel(m, inv):  # pragma: no cover - compiled
    """1-norm condition number ||m||_1 ||m^-1||_1 (largest absolute column sums)."""
    n = m.shape[0]
    nm, ni = 0.0, 0.0
    for j in range(n):
        sm, si = 0.0, 0.0
        for i in range(n):
            sm += abs(m[i, j])
            si += abs(inv[i, j])
        nm, ni = max(nm, sm), max(ni, si)
    return nm * ni


def checked_inverse(matrix: np.ndarray, max_condition: float
                    ) -> tuple[np.ndarray | None, float]:
    """Return (inverse, 1-norm condition) of a square matrix.

    (inverse, 1-norm condition) of a square matrix; the inverse is None when the matrix is singular
    (condition inf) or its condition exceeds ``max_condition`` (the caller then falls back).
    """
    m = np.ascontiguousarray(matrix, dtype=float)
    inverse = np.empty_like(m)
    if not invert_kernel(m, inverse):
        return None, float("inf")
    condition = cond1_kernel(m, inverse)
    if not np.isfinite(condition) or condition > max_condition:
        return None, condition
    return inverse, condition


def _finish(model: ParallelModel, forces: np.ndarray, wrench: np.ndarray, method: str,
            condition: float, tol: float) -> Distribution:
    residual = model.residual(forces, wrench)
    scale = max(1.0, float(np.abs(wrench).max()))
    violation = model.constraint_violation(forces)
    admissible = bool(np.abs(residual).max() <= tol * scale and violation <= tol * scale)
    return Distribution(forces, method, False, admissible, residual, condition)


def solve_least_squares(model: ParallelModel, wrench: np.ndarray, method: str,
                        tol: float = DEFAULT_ADMISSIBLE_TOL) -> Distribution:
    """Fallback: minimum-norm least-squares solution of the whole constraint set (A.10).

    Used when the primary method's matrix is singular or badly conditioned; always
    finite. ``residual`` then holds the part of the wrench the paths cannot produce.
    """
    f = _check_wrench(wrench, model.n)
    k, rhs_fixed = model.constraint_matrix()
    rhs = np.concatenate([f, rhs_fixed])
    scale = np.abs(k).max(axis=1, keepdims=True)
    scale[scale == 0] = 1.0
    x, *_ = np.linalg.lstsq(k / scale, rhs / scale[:, 0], rcond=1e-10)
    if not np.all(np.isfinite(x)):
        x = np.zeros_like(x)
    forces = x.reshape(model.p, model.n)
    result = _finish(model, forces, f, f"{method}+fallback", float("inf"), tol)
    return Distribution(result.forces, result.method, True, result.admissible,
                        result.residual, result.condition)


def solve_full(model: ParallelModel, wrench: np.ndarray,
               max_condition: float = DEFAULT_MAX_CONDITION,
               tol: float = DEFAULT_ADMISSIBLE_TOL) -> Distribution:
    """Solve K (A.10) directly, the reference (needs s = r design constraints)."""
    f = _check_wrench(wrench, model.n)
    k, rhs_fixed = model.constraint_matrix()
    if k.shape[0] != k.shape[1]:
        raise ValueError(f"K is {k.shape[0]} x {k.shape[1]}: the full solve needs "
                         f"r = {model.r} design constraints, got {model.design.rfs.size}")
    k_inv, condition = checked_inverse(k, max_condition)
    if k_inv is None:
        return solve_least_squares(model, f, "full", tol)
    x = k_inv @ np.concatenate([f, rhs_fixed])
    return _finish(model, x.reshape(model.p, model.n), f, "full", condition, tol)


def _reduced_system(model: ParallelModel):
    """Compute the common part of A.14-A.21: Q, w, G, u and the column blocks of G."""
    try:
        q, w = model.eliminate_cfs()
    except np.linalg.LinAlgError:
        return None
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(w))):
        return None
    g, u = model.reduced_matrix(q, w)
    pos = model._a_pos
    dc = model.design
    return q, w, g, u, g[:, pos[dc.mfs]], g[:, pos[dc.r1]], g[:, pos[dc.rfs]]


def solve_partitioned(model: ParallelModel, wrench: np.ndarray,
                      max_condition: float = DEFAULT_MAX_CONDITION,
                      tol: float = DEFAULT_ADMISSIBLE_TOL) -> Distribution:
    """Solve by the extended partitioned force set method (A.11-A.18).

    p l x l solves eliminate the CFS, then one n x n system gives the MFS.
    """
    f = _check_wrench(wrench, model.n)
    dc = model.design
    if dc.r1.size:
        raise ValueError(f"the partitioned method needs r = {model.r} design constraints "
                         f"(got {dc.rfs.size}); use solve_pseudo_inverse")
    reduced = _reduced_system(model)
    if reduced is None:
        return solve_least_squares(model, f, "partitioned", tol)
    q, w, g, u, a_m, _, a_r = reduced
    m = a_m - a_r @ dc.B                                 # A.18: [A^m - A^r B]
    m_inv, condition = checked_inverse(m, max_condition)
    if m_inv is None:
        return solve_least_squares(model, f, "partitioned", tol)
    f_m = m_inv @ (f - u - a_r @ dc.c)                   # A.18
    f_r = dc.c - dc.B @ f_m                              # A.16
    f_a = np.empty(model.p * model.d)
    f_a[model._a_pos[dc.mfs]] = f_m
    f_a[model._a_pos[dc.rfs]] = f_r
    return _finish(model, model.assemble(f_a, q, w), f, "partitioned", condition, tol)


def solve_pseudo_inverse(model: ParallelModel, wrench: np.ndarray,
                         max_condition: float = DEFAULT_MAX_CONDITION,
                         tol: float = DEFAULT_ADMISSIBLE_TOL) -> Distribution:
    """Pseudo-inverse variant (A.19-A.22) for s <= r design constraints.

    Solves A [f^m; f^r1] = f - u - A^r2 c with A = [A^m - A^r2 B1, A^r1 - A^r2 B2]
    (n x (n + r - s)) by A^+ = A^T (A A^T)^-1, then f^r2 = c - B [f^m; f^r1] (A.19).
    """
    f = _check_wrench(wrench, model.n)
    dc = model.design
    reduced = _reduced_system(model)
    if reduced is None:
        return solve_least_squares(model, f, "pseudo_inverse", tol)
    q, w, g, u, a_m, a_r1, a_r2 = reduced
    a = np.hstack([a_m, a_r1]) - a_r2 @ dc.B             # A.21
    aat = a @ a.T
    aat_inv, condition = checked_inverse(aat, max_condition**2)  # cond(A A^T) = cond(A)^2
    if aat_inv is None:
        return solve_least_squares(model, f, "pseudo_inverse", tol)
    y = a.T @ (aat_inv @ (f - u - a_r2 @ dc.c))          # A.22
    f_r2 = dc.c - dc.B @ y                                # A.19
    free = np.concatenate([dc.mfs, dc.r1])
    f_a = np.empty(model.p * model.d)
    f_a[model._a_pos[free]] = y
    f_a[model._a_pos[dc.rfs]] = f_r2
    return _finish(model, model.assemble(f_a, q, w), f, "pseudo_inverse",
                   float(np.sqrt(condition)), tol)
