"""The force distribution over all feet in contact (admissible_distribution), open loop.

Expected values come from outside the code under test: the thesis' closed form
(stance_distribution, itself checked against the general partitioned solver), quadprog
(another QP solver, for the optimum) and the problem's definition (wrench sums, cones).
"""

from __future__ import annotations

import numpy as np
import pytest
import quadprog

from hexapod_common.robot_config import RobotConfig
from hexapod_vmc.core.admissible_distribution import (
    AdmissibleDistribution,
    DistributionParams,
)
from hexapod_vmc.core.gait_planner import GaitPlan
from hexapod_vmc.core.gait_state_machine import WalkState
from hexapod_vmc.core.measurement import Measurement
from hexapod_vmc.core.stance_distribution import HexapodForceDistribution
from hexapod_vmc.core.walking_controller import WalkingController

CFG = RobotConfig()
FEET = np.array(CFG.nominal_foot_positions, dtype=float)
A_LEGS = np.array(CFG.tripod_indices("A"))
THESIS = HexapodForceDistribution(CFG.sides, CFG.tripod_indices("A"), CFG.tripod_indices("B"))


def shares(share_a: float) -> np.ndarray:
    return np.where(np.isin(np.arange(6), A_LEGS), share_a, 1.0 - share_a)


def wrench_of(p, forces) -> np.ndarray:
    """Return the wrench (6,) that foot forces (m, 3) at p (m, 3) apply about the origin."""
    return np.concatenate([forces.sum(0), np.cross(p, forces).sum(0)])


def check_limits(out, share, params: DistributionParams, f_min: float, tol=1e-6) -> None:
    """Every foot pushes within its share's bounds and inside the pyramid of mu'."""
    f = out.forces[:, :3]
    fn = f[:, 2]
    loaded = share > 0
    assert np.all(fn[loaded] >= share[loaded] * f_min - tol), fn
    assert np.all(fn[loaded] <= share[loaded] * params.max_foot_force + tol), fn
    assert np.all(np.abs(f[:, 0]) + np.abs(f[:, 1]) <= params.mu * fn + tol), f
    assert np.all(f[~loaded] == 0.0)
    assert np.all(out.friction_use <= 1.0 + 1e-6)


def quadprog_optimum(p, share, f_ref, wrench, params, f_min) -> np.ndarray:
    """Solve the same QP with quadprog (independent solver): min sum w_k |f_k - ref_k|^2."""
    legs = np.flatnonzero(share > 0)
    n = legs.size
    w = 1.0 / np.maximum(share[legs], 0.02)
    G = np.diag(np.repeat(w, 3))
    a = np.repeat(w, 3) * f_ref[legs, :3].reshape(-1)
    rows = []
    for k in range(n):
        x, y, z = p[legs[k]]
        block = np.zeros((6, 3 * n))
        block[:3, 3 * k:3 * k + 3] = np.eye(3)
        block[3:, 3 * k:3 * k + 3] = [[0, -z, y], [z, 0, -x], [-y, x, 0]]
        rows.append(block)
    eq = np.sum(rows, axis=0)
    ineq, lo = [], []
    for k in range(n):
        e = np.zeros((6, 3 * n))
        e[0, 3 * k + 2], e[1, 3 * k + 2] = 1.0, -1.0
        lo += [share[legs[k]] * f_min, -share[legs[k]] * params.max_foot_force]
        for i, (s1, s2) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
            e[2 + i, 3 * k:3 * k + 3] = [-s1, -s2, params.mu]
            lo.append(0.0)
        ineq.append(e)
    C = np.vstack([eq, np.vstack(ineq)]).T
    x = quadprog.solve_qp(G, a, C, np.concatenate([wrench, lo]), 6)[0]
    out = np.zeros((6, 3))
    out[legs] = x.reshape(-1, 3)
    return out


def test_the_thesis_solution_is_kept_where_it_is_admissible():
    """Single support and a mild wrench: the tripod solution itself, no QP."""
    dist = AdmissibleDistribution()
    wrench = np.array([3.0, 1.0, 32.0, 0.5, -0.8, 0.2])
    ref = THESIS.distribute(FEET, wrench, 1.0)
    out = dist.distribute(FEET, wrench, shares(1.0), ref.forces)
    assert not out.used_qp and out.exact
    np.testing.assert_array_equal(out.forces, ref.forces)
    check_limits(out, shares(1.0), dist.params, dist.f_min)


@pytest.mark.parametrize("share_a", [0.5, 0.7, 0.95])
def test_double_support_produces_the_wrench_the_tripods_alone_cannot(share_a):
    """Double support, a pitch moment that makes the thesis' split pull on a foot.

    The six feet together produce the wrench to 1e-9, within every bound and cone, and the
    forces are the optimum quadprog finds for the same problem.
    """
    dist = AdmissibleDistribution()
    wrench = np.array([4.0, 1.5, 34.0, 1.0, -4.0, 0.4])
    ref = THESIS.distribute(FEET, wrench, share_a)
    s = shares(share_a)
    assert np.any(ref.forces[:, 2] < dist.f_min * s)       # the thesis' forces pull
    out = dist.distribute(FEET, wrench, s, ref.forces)
    assert out.used_qp and out.exact
    np.testing.assert_allclose(wrench_of(FEET, out.forces[:, :3]), wrench, atol=1e-9)
    np.testing.assert_allclose(out.forces[:, 3:], np.cross(FEET, out.forces[:, :3]),
                               atol=1e-12)
    check_limits(out, s, dist.params, dist.f_min)
    expected = quadprog_optimum(FEET, s, ref.forces, wrench, dist.params, dist.f_min)
    np.testing.assert_allclose(out.forces[:, :3], expected, atol=1e-6)


def test_random_feasible_wrenches_are_produced_exactly_within_the_cones():
    """200 random stances and wrenches: exact wherever quadprog finds the problem feasible."""
    rng = np.random.default_rng(7)
    dist = AdmissibleDistribution(DistributionParams(friction_coefficient=0.6))
    exact = 0
    for _ in range(200):
        p = FEET + rng.uniform(-0.03, 0.03, FEET.shape)
        share_a = float(rng.choice([1.0, 0.0, rng.uniform(0.05, 0.95)]))
        s = shares(share_a)
        wrench = np.concatenate([rng.normal(0, 4, 2), [rng.uniform(25, 45)],
                                 rng.normal(0, 1.5, 3)])
        ref = THESIS.distribute(p, wrench, share_a)
        out = dist.distribute(p, wrench, s, ref.forces)
        assert np.all(np.isfinite(out.forces))
        check_limits(out, s, dist.params, dist.f_min)
        try:
            expected = quadprog_optimum(p, s, ref.forces, wrench, dist.params, dist.f_min)
        except ValueError:                      # quadprog: infeasible
            assert not out.exact
            continue
        exact += 1
        assert out.exact
        np.testing.assert_allclose(wrench_of(p, out.forces[:, :3]), wrench, atol=1e-9)
        np.testing.assert_allclose(out.forces[:, :3], expected, atol=1e-5)
    assert exact > 100


def test_what_cannot_be_produced_is_given_up_least_important_first():
    """A horizontal push beyond friction: f_z, roll and pitch are kept; x, y, yaw scaled.

    The x, y forces and the yaw moment are scaled down together along themselves (one
    scale), as little as the cones allow: a 1 % larger scale is infeasible (quadprog).
    """
    params = DistributionParams(friction_coefficient=0.4)
    dist = AdmissibleDistribution(params)
    wrench = np.array([40.0, 5.0, 35.0, 0.3, -0.5, 1.0])
    ref = THESIS.distribute(FEET, wrench, 1.0)
    out = dist.distribute(FEET, wrench, shares(1.0), ref.forces)
    assert out.used_qp and not out.exact
    check_limits(out, shares(1.0), params, dist.f_min)
    produced = wrench_of(FEET, out.forces[:, :3])
    np.testing.assert_allclose(produced[2:5], wrench[2:5], atol=1e-6)      # z, roll, pitch
    low = [0, 1, 5]
    scale = produced[low] @ wrench[low] / (wrench[low] @ wrench[low])
    assert 0.0 < scale < 1.0
    np.testing.assert_allclose(produced[low], scale * wrench[low], atol=1e-5)
    np.testing.assert_allclose(out.residual, wrench - produced, atol=1e-12)
    more = wrench.copy()
    more[low] *= min(1.0, scale * 1.01)
    with pytest.raises(ValueError):             # quadprog: "constraints are inconsistent"
        quadprog_optimum(FEET, shares(1.0), ref.forces, more, params, dist.f_min)


def test_roll_and_pitch_are_scaled_only_when_x_y_yaw_alone_are_not_enough():
    """A pitch moment the tripod cannot make without pulling: f_z kept, roll and pitch scaled.

    Roll and pitch are scaled together, along themselves.
    """
    dist = AdmissibleDistribution()
    wrench = np.array([2.0, 0.5, 32.0, 1.0, -12.0, 0.2])
    ref = THESIS.distribute(FEET, wrench, 1.0)
    out = dist.distribute(FEET, wrench, shares(1.0), ref.forces)
    assert not out.exact
    check_limits(out, shares(1.0), dist.params, dist.f_min)
    produced = wrench_of(FEET, out.forces[:, :3])
    assert produced[2] == pytest.approx(32.0, abs=1e-6)
    beta = produced[3:5] @ wrench[3:5] / (wrench[3:5] @ wrench[3:5])
    assert 0.0 < beta < 1.0
    np.testing.assert_allclose(produced[3:5], beta * wrench[3:5], atol=1e-5)


def test_a_body_outside_the_support_gets_finite_forces_within_limits():
    """All feet on one side: not even the weight can be held level; never NaN."""
    dist = AdmissibleDistribution()
    p = FEET.copy()
    p[:, 1] = np.abs(p[:, 1]) + 0.05                   # every foot left of the body
    wrench = np.array([0.0, 0.0, 32.0, 0.0, 0.0, 0.0])
    ref = THESIS.distribute(p, wrench, 0.5)
    out = dist.distribute(p, wrench, shares(0.5), ref.forces)
    assert not out.exact and np.all(np.isfinite(out.forces))
    check_limits(out, shares(0.5), dist.params, dist.f_min)


def test_forces_go_to_zero_with_the_load_share():
    """Lift-off: as a tripod's share goes to 0, its feet's forces go to 0 continuously."""
    dist = AdmissibleDistribution()
    wrench = np.array([4.0, 1.5, 34.0, 1.0, -2.5, 0.4])
    previous = None
    for share_b in np.linspace(0.5, 0.0, 51):
        s = shares(1.0 - share_b)
        ref = THESIS.distribute(FEET, wrench, 1.0 - share_b)
        out = dist.distribute(FEET, wrench, s, ref.forces)
        b_force = np.abs(out.forces[s < 0.6, :3]).max() if share_b > 0 else 0.0
        assert b_force <= share_b * dist.params.max_foot_force * 1.5 + 1e-9
        if previous is not None:
            assert np.abs(out.forces - previous).max() < 2.0      # N per 1 % of share
        previous = out.forces


@pytest.mark.parametrize("legs", [4, 8])
def test_any_number_of_feet(legs):
    """App. A.5 allows any p: 4 and 8 feet around the body, any wrench they can produce."""
    angle = np.linspace(0, 2 * np.pi, legs, endpoint=False) + 0.3
    p = np.column_stack([0.2 * np.cos(angle), 0.15 * np.sin(angle), np.full(legs, -0.15)])
    f_ref = np.tile([0.0, 0.0, 40.0 / legs], (legs, 1))
    dist = AdmissibleDistribution(max_feet=legs)
    wrench = np.array([2.0, -1.0, 40.0, 0.8, -1.2, 0.3])
    out = dist.distribute(p, wrench, np.ones(legs), f_ref)
    assert out.exact
    np.testing.assert_allclose(wrench_of(p, out.forces[:, :3]), wrench, atol=1e-9)
    check_limits(out, np.ones(legs), dist.params, dist.f_min)


def test_bad_input_is_named():
    dist = AdmissibleDistribution()
    with pytest.raises(ValueError, match="wrench must be finite"):
        dist.distribute(FEET, [0, 0, np.nan, 0, 0, 0], shares(1.0), np.zeros((6, 3)))
    with pytest.raises(ValueError, match=r"share must lie in \[0, 1\]"):
        dist.distribute(FEET, np.zeros(6), np.full(6, 1.5), np.zeros((6, 3)))
    with pytest.raises(ValueError, match="'method' = 'lp' must be one of qp, thesis"):
        DistributionParams(method="lp")
    with pytest.raises(ValueError, match="friction_margin"):
        AdmissibleDistribution(DistributionParams(friction_margin=1.5))


def plan(stance, share_a, walk_state=WalkState.DOUBLE_SUPPORT, landing=None) -> GaitPlan:
    return GaitPlan(0.0, walk_state, np.asarray(stance, bool), share_a, (0.0, 0.0), 0.0, 0.15,
                    0.0, 0.0, FEET.copy(), np.zeros((2, 3)), (0.0, 0.0), (0.0, 0.0), 0, 0,
                    landing)


def test_the_tick_uses_the_qp_where_the_thesis_forces_pull_and_publishes_what_it_did():
    """In the control tick: a pitched body in double support, friction use reported."""
    from hexapod_common.kinematics import LegKinematics

    kin = LegKinematics.from_config(CFG)
    q = kin.inverse(FEET)
    ctl = WalkingController(CFG)
    c, s = np.cos(0.05), np.sin(0.05)
    R_WB = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])          # pitched: a big moment
    meas = Measurement(0.0, q, np.zeros((6, 3)), 0.15, R_WB, np.zeros(3), np.zeros(3),
                       np.ones(6, bool))
    out = ctl.update(meas, plan(np.ones(6), 0.7))
    assert out.qp_solved and out.admissible
    commanded = out.wrench_B + out.wrench_error
    np.testing.assert_allclose(out.wrench_error, 0.0, atol=1e-9)
    np.testing.assert_allclose(wrench_of(FEET, out.leg_forces_B), commanded, atol=1e-9)
    assert np.all(out.friction_use <= 1.0 + 1e-9) and np.all(out.friction_use > 0)
    # The thesis method scales the same tick's wrench instead (a foot would pull).
    thesis = WalkingController(CFG, distribution=DistributionParams(method="thesis"))
    t_out = thesis.update(meas, plan(np.ones(6), 0.7))
    assert t_out.wrench_scale < 1.0 and not t_out.qp_solved
    np.testing.assert_allclose(t_out.wrench_B + t_out.wrench_error, commanded, atol=1e-12)


def test_a_landed_foot_carries_nothing_until_double_support():
    """Down state: a foot already down is in stance with no load share, so no force."""
    from hexapod_common.kinematics import LegKinematics

    kin = LegKinematics.from_config(CFG)
    q = kin.inverse(FEET)
    ctl = WalkingController(CFG)
    stance = np.zeros(6, bool)
    stance[A_LEGS] = True                   # A supports, B lands
    b_legs = np.setdiff1d(np.arange(6), A_LEGS)
    stance[b_legs[0]] = True                # one B foot is down already
    landing = ~stance
    meas = Measurement(0.0, q, np.zeros((6, 3)), 0.15, np.eye(3), np.zeros(3), np.zeros(3),
                       stance)
    out = ctl.update(meas, plan(stance, 1.0, WalkState.B_DOWN, landing))
    np.testing.assert_array_equal(out.leg_forces_B[b_legs[0]], 0.0)
    np.testing.assert_array_equal(out.torques[3 * b_legs[0]:3 * b_legs[0] + 3], 0.0)
    assert np.all(out.leg_forces_B[A_LEGS, 2] > 0)
