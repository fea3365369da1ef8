"""Parallel virtual models for any number of point-footed legs (App. A.5.1).

The thesis' scaling example is a millipede: p = 100 legs with two joints each and point
feet, so per leg l = 4 natural constraints (3 of zero moment about the foot, 1 from the
under-actuation: a two-joint leg cannot push along the normal ``u_i`` of the plane its foot
moves in, ``u_i . f_i = 0``), d = 2 and r = p d - n = 194.

Design constraints chosen here (the thesis leaves them open), documented in the README:
the legs are split into three groups along the body (front, middle and rear thirds);
the first leg of each group is a *lead* leg whose two free force components (f_x, f_z)
form the Minimum Force Set (3 x 2 = 6 = n); every other leg pushes with the same f_x and
f_z as its group's lead leg (``f^r = -B f^m`` with c = 0, 97 x 2 = 194 constraints). Its
f_y then follows from ``u_i . f_i = 0`` and its moments from the point foot.
"""

from __future__ import annotations

import numpy as np

from .force_distribution import DesignConstraints, ParallelModel
from .stance_distribution import FX, FY, FZ, NX, NY, NZ, point_foot_constraints


def two_joint_leg_constraints(p_BF: np.ndarray, u_B: np.ndarray) -> np.ndarray:
    """Natural constraints (p, 4, 6) of two-joint point-foot legs.

    Args:
        p_BF: (p, 3) foot positions in {B} [m].
        u_B: (p, 3) unit normals of the legs' motion planes (the unactuated direction).
    """
    p = np.asarray(p_BF, dtype=float)
    u = np.asarray(u_B, dtype=float)
    out = np.zeros((p.shape[0], 4, 6))
    out[:, :3, :] = point_foot_constraints(p)
    out[:, 3, :3] = u
    return out


def millipede_model(num_legs: int = 100, seed: int = 0, spacing: float = 0.02,
                    half_width: float = 0.05, height: float = 0.08,
                    max_splay: float = 0.6) -> ParallelModel:
    """Build the App. A.5.1 millipede with the grouped design constraints above.

    Legs alternate left / right along the body, ``spacing`` apart [m]; feet at
    ``half_width`` outside the body line and ``height`` below it [m], with a random
    splay of each leg plane about z (|angle| <= max_splay [rad], fixed by ``seed``) so
    the legs can also push sideways.
    """
    if not isinstance(num_legs, int) or num_legs < 3:
        raise ValueError(f"num_legs must be an integer >= 3, got {num_legs!r}")
    rng = np.random.default_rng(seed)
    x = (np.arange(num_legs) - (num_legs - 1) / 2) * spacing / 2
    side = np.where(np.arange(num_legs) % 2 == 0, 1.0, -1.0)
    p_BF = np.stack([x + rng.uniform(-0.2, 0.2, num_legs) * spacing,
                     side * (half_width + rng.uniform(0, 0.02, num_legs)),
                     -height + rng.uniform(-0.01, 0.01, num_legs)], axis=1)
    splay = rng.uniform(-max_splay, max_splay, num_legs)
    # A two-joint (hip pitch, knee) leg moves its foot in a vertical plane; the plane's
    # normal, the direction the leg cannot push along, is lateral, turned by the splay.
    u_B = np.stack([-np.sin(splay), np.cos(splay), np.zeros(num_legs)], axis=1)
    natural = two_joint_leg_constraints(p_BF, u_B)
    cfs = np.tile([FY, NX, NY, NZ], (num_legs, 1))
    return ParallelModel(natural, cfs, grouped_design_constraints(num_legs))


def grouped_design_constraints(num_legs: int) -> DesignConstraints:
    """Three groups along the body; followers copy their lead leg's (f_x, f_z)."""
    groups = np.array_split(np.arange(num_legs), 3)
    leads = [int(g[0]) for g in groups]
    mfs = [6 * lead + comp for lead in leads for comp in (FX, FZ)]
    rfs, rows = [], []
    for k, group in enumerate(groups):
        for leg in group[1:]:
            for j, comp in enumerate((FX, FZ)):
                rfs.append(6 * int(leg) + comp)
                row = np.zeros(6)
                row[2 * k + j] = -1.0       # f_comp(leg) = f_comp(lead)
                rows.append(row)
    return DesignConstraints(mfs=mfs, rfs=rfs, B=np.array(rows), c=np.zeros(len(rfs)))
