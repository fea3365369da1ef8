"""Parallel virtual models (App. A.5) and the hexapod's tripod distribution.

Parallel virtual models (App. A.5): full, partitioned and pseudo-inverse solutions, the hexapod
tripod instance (eq. 4.7-4.9), double support, the millipede, admissibility.
"""

from __future__ import annotations

import numpy as np
import pytest

from hexapod_common.robot_config import RobotConfig
from hexapod_vmc.core.force_distribution import (
    DesignConstraints,
    ParallelModel,
    solve_full,
    solve_partitioned,
    solve_pseudo_inverse,
)
from hexapod_vmc.core.multi_leg import millipede_model
from hexapod_vmc.core.stance_distribution import (
    HexapodForceDistribution,
    TripodDistributor,
    point_foot_constraints,
    tripod_design_constraints,
    tripod_model,
)

CFG = RobotConfig()
NOMINAL = np.array(CFG.nominal_foot_positions)
SIDES = np.array(CFG.sides)
TRIPODS = {"A": CFG.tripod_indices("A"), "B": CFG.tripod_indices("B")}
# The leg alone on its side in each tripod (thesis' leg 1 of eq. 4.8): the middle leg.
LONE = {"A": CFG.leg_index("RM"), "B": CFG.leg_index("LM")}


def random_feet(rng, legs) -> np.ndarray:
    """Nominal feet of ``legs`` moved by up to 4 cm (a stepping stance)."""
    return NOMINAL[list(legs)] + rng.uniform(-0.04, 0.04, size=(len(legs), 3))


def random_wrench(rng) -> np.ndarray:
    """Draw a body wrench of walking size: forces of some N, f_z of the weight, moments ~1 N*m."""
    return np.array([*rng.normal(0, 5, 2), rng.uniform(20, 45), *rng.normal(0, 1.0, 3)])


def order_for(tripod: str) -> list[int]:
    """Legs of a tripod in (lone, front-or-rear, front-or-rear) order, as the test sees it."""
    legs = list(TRIPODS[tripod])
    lone = LONE[tripod]
    return [lone] + [leg for leg in legs if leg != lone]


@pytest.mark.parametrize("tripod", ["A", "B"])
@pytest.mark.parametrize("seed", range(10))
def test_methods_agree_and_forces_satisfy_all_constraints(tripod, seed):
    rng = np.random.default_rng(seed)
    legs = order_for(tripod)
    p = random_feet(rng, legs)
    wrench = random_wrench(rng)
    model = tripod_model(p)
    full = solve_full(model, wrench)
    part = solve_partitioned(model, wrench)
    pinv = solve_pseudo_inverse(model, wrench)
    fast = TripodDistributor(SIDES[legs]).distribute(p, wrench)
    for result in (full, part, pinv, fast):
        assert result.admissible and not result.fallback
        np.testing.assert_allclose(result.forces, full.forces, atol=1e-9, rtol=0)
    forces = part.forces
    # Per-leg forces sum to the commanded wrench (A.9).
    np.testing.assert_allclose(forces.sum(axis=0), wrench, atol=1e-9)
    # Point feet: no moment about the foot point, n_i = p_i x f_i.
    np.testing.assert_allclose(forces[:, 3:], np.cross(p, forces[:, :3]), atol=1e-9)
    # Design constraints of eq. 4.8: f_x3 = f_x2, f_y3 = f_y2, f_y1 = 2 f_y2.
    f1, f2, f3 = forces[:, :3]
    assert f3[0] == pytest.approx(f2[0], abs=1e-9)
    assert f3[1] == pytest.approx(f2[1], abs=1e-9)
    assert f1[1] == pytest.approx(2 * f2[1], abs=1e-9)


def test_standing_tripod_load_split_from_statics():
    """Tripod A standing carries its weight as statics say.

    Symmetric tripod A at the nominal stance carrying only its weight W: moment balance about x
    (0.125 (f_LF + f_LR) = 0.125 f_RM) and about y (0.19 f_LF = 0.19 f_LR) give f_RM = W/2 and f_LF
    = f_LR = W/4, with no horizontal force.
    """
    weight = CFG.total_mass * 9.81
    dist = HexapodForceDistribution(SIDES, TRIPODS["A"], TRIPODS["B"])
    out = dist.distribute(NOMINAL, np.array([0, 0, weight, 0, 0, 0.0]), share_a=1.0)
    fz = out.forces[:, 2]
    assert fz[CFG.leg_index("RM")] == pytest.approx(weight / 2, abs=1e-9)
    assert fz[CFG.leg_index("LF")] == pytest.approx(weight / 4, abs=1e-9)
    assert fz[CFG.leg_index("LR")] == pytest.approx(weight / 4, abs=1e-9)
    np.testing.assert_allclose(out.forces[:, :2], 0.0, atol=1e-9)
    np.testing.assert_allclose(out.forces[list(TRIPODS["B"])], 0.0, atol=0)
    assert out.admissible and not out.pulling.any()


@pytest.mark.parametrize("share_a", [0.0, 0.25, 0.5, 0.8, 1.0])
def test_double_support_load_share(share_a):
    rng = np.random.default_rng(11)
    p = NOMINAL + rng.uniform(-0.03, 0.03, size=(6, 3))
    wrench = random_wrench(rng)
    dist = HexapodForceDistribution(SIDES, TRIPODS["A"], TRIPODS["B"])
    out = dist.distribute(p, wrench, share_a)
    np.testing.assert_allclose(out.forces.sum(axis=0), wrench, atol=1e-9)
    np.testing.assert_allclose(out.forces[list(TRIPODS["A"])].sum(axis=0), share_a * wrench,
                               atol=1e-9)
    np.testing.assert_allclose(out.forces[:, 3:], np.cross(p, out.forces[:, :3]), atol=1e-9)
    with pytest.raises(ValueError, match="share_a must lie in"):
        dist.distribute(p, wrench, 1.5)


@pytest.mark.parametrize("seed", range(3))
def test_millipede_partitioned_agrees_with_full(seed):
    """App. A.5.1: p = 100, l = 4, d = 2, r = 194 (design constraints: multi_leg docs)."""
    model = millipede_model(100, seed=seed)
    assert (model.p, model.l, model.d, model.r) == (100, 4, 2, 194)
    assert model.design.rfs.size == 194
    rng = np.random.default_rng(seed)
    wrench = random_wrench(rng) * 5
    full = solve_full(model, wrench)
    part = solve_partitioned(model, wrench)
    assert full.admissible and part.admissible and not part.fallback
    np.testing.assert_allclose(part.forces, full.forces, atol=1e-9, rtol=0)
    np.testing.assert_allclose(part.forces.sum(axis=0), wrench, atol=1e-9)
    # Each leg pushes only in its plane (u . f = 0) and with no moment about its foot.
    nat = np.einsum("pln,pn->pl", model.natural, part.forces)
    np.testing.assert_allclose(nat, 0.0, atol=1e-9)


def test_pseudo_inverse_with_fewer_design_constraints():
    """Fewer design constraints than r: the pseudo-inverse's minimum-norm solution.

    S = 1 < r = 3: only f_y1 = 2 f_y2 is imposed; the other redundant components are chosen by the
    minimum-norm solution (A.22). Sum, foot moments and the imposed constraint hold, and the free
    part has the least norm of all solutions.
    """
    rng = np.random.default_rng(5)
    legs = order_for("A")
    p = random_feet(rng, legs)
    wrench = random_wrench(rng)
    full_design = tripod_design_constraints()
    mfs = full_design.mfs
    rfs = np.array([1])                    # f_y1 (leg 1, component y)
    r1 = np.array([12, 13])                # f_x3, f_y3 left free
    b = np.zeros((1, 8))
    b[0, 3] = -2.0                         # f_y1 = 2 f_y2 (f_y2 is mfs[3])
    design = DesignConstraints(mfs=mfs, rfs=rfs, B=b, c=np.zeros(1), r1=r1)
    model = ParallelModel(point_foot_constraints(p), np.tile([3, 4, 5], (3, 1)), design)
    res = solve_pseudo_inverse(model, wrench)
    assert res.admissible and not res.fallback
    f = res.forces
    np.testing.assert_allclose(f.sum(axis=0), wrench, atol=1e-9)
    np.testing.assert_allclose(f[:, 3:], np.cross(p, f[:, :3]), atol=1e-9)
    assert f[0, 1] == pytest.approx(2 * f[1, 1], abs=1e-9)
    # Minimum norm of y = [f^m; f^r1] among solutions: moving along the null space of
    # the reduced system (found numerically) does not decrease the norm.
    free = np.concatenate([mfs, r1])
    y = f.reshape(-1)[free]
    rows = []
    for j in range(free.size):
        e = np.zeros(free.size)
        e[j] = 1.0
        forces = np.zeros(18)
        forces[free] = e
        forces[1] = 2 * forces[7]
        ff = forces.reshape(3, 6)
        ff[:, 3:] = np.cross(p, ff[:, :3])
        rows.append(ff.sum(axis=0))
    a = np.array(rows).T                       # (6, 8): wrench per unit of y
    null = np.linalg.svd(a)[2][6:]             # 2-D null space
    np.testing.assert_allclose(null @ y, 0.0, atol=1e-9)


def test_colinear_feet_fall_back_flagged_and_finite():
    """Colinear feet fall back, flagged and finite.

    Feet on one line cannot make a moment about that line: the 6 x 6 system is singular; the result
    is flagged, finite, and the unproduced moment is reported.
    """
    p = np.array([[0.0, -0.125, -0.15], [0.19, -0.125, -0.15], [-0.19, -0.125, -0.15]])
    sides = np.array([-1, 1, 1])
    wrench = np.array([0.0, 0.0, 30.0, 2.0, 0.0, 0.0])   # n_x about a line along x
    for result in (TripodDistributor(sides).distribute(p, wrench),
                   solve_partitioned(tripod_model(p), wrench),
                   solve_full(tripod_model(p), wrench)):
        assert result.fallback and not result.admissible
        assert np.all(np.isfinite(result.forces))
        # Every foot lies on the line y = -0.125, z = -0.15 (parallel to x), so the legs
        # give n_x = sum(y f_z - z f_y) = -0.125 * 30 + 0.15 * sum(f_y) = -3.75 N*m
        # whenever f_z sums to 30 N and f_y to 0: the commanded 2 N*m cannot be made
        # together with the forces, and some residual must remain.
        assert np.linalg.norm(result.residual) > 1e-3


@pytest.mark.parametrize("call, match", [
    (lambda m: solve_partitioned(m, np.zeros(5)), r"wrench must have shape \(6,\)"),
    (lambda m: solve_full(m, np.full(6, np.nan)), "wrench holds non-finite"),
    (lambda m: solve_pseudo_inverse(m, np.array([0, 0, np.inf, 0, 0, 0])),
     "wrench holds non-finite"),
])
def test_bad_wrench_raises_naming_argument(call, match):
    model = tripod_model(NOMINAL[order_for("A")])
    with pytest.raises(ValueError, match=match):
        call(model)


def test_bad_model_inputs_raise_naming_argument():
    with pytest.raises(ValueError, match=r"B must have shape \(3, 6\)"):
        DesignConstraints(mfs=range(6), rfs=[6, 7, 8], B=np.zeros((2, 6)), c=np.zeros(3))
    with pytest.raises(ValueError, match="cfs must have shape"):
        ParallelModel(point_foot_constraints(NOMINAL[:3]), np.zeros((3, 2), int),
                      tripod_design_constraints())
    with pytest.raises(ValueError, match="natural constraint matrices hold non-finite"):
        ParallelModel(np.full((3, 3, 6), np.nan), np.tile([3, 4, 5], (3, 1)),
                      tripod_design_constraints())
    with pytest.raises(ValueError, match="p_BF must be"):
        TripodDistributor(np.array([1, -1, 1])).distribute(np.full((3, 3), np.nan), np.zeros(6))
    with pytest.raises(ValueError, match="one leg alone on its side"):
        TripodDistributor(np.array([1, 1, 1]))
