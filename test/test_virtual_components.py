"""Virtual components (eq. 5.1, 5.2) and the stance / swing controllers built on them."""

from __future__ import annotations

import numpy as np
import pytest

from hexapod_common.kinematics import LegKinematics
from hexapod_common.params import from_mapping, validate
from hexapod_common.robot_config import RobotConfig
from hexapod_vmc.core.admissible_distribution import DistributionParams
from hexapod_vmc.core.force_distribution import solve_partitioned
from hexapod_vmc.core.gait_planner import GaitParams, GaitPlan
from hexapod_vmc.core.gait_state_machine import WalkState
from hexapod_vmc.core.measurement import Measurement
from hexapod_vmc.core.pendulum_balance import BalanceParams, lqr_gains
from hexapod_vmc.core.stance_controller import BodyState, BodyTarget, StanceController, StanceGains
from hexapod_vmc.core.stance_distribution import tripod_model, tripod_order
from hexapod_vmc.core.swing_controller import SwingController, SwingGains, foot_inertia_kernel
from hexapod_vmc.core.virtual_components import (
    Composite,
    Damper,
    ForceSource,
    Spring,
    body_components,
    foot_components,
)
from hexapod_vmc.core.walking_controller import WalkingController

CFG = RobotConfig()
#: The thesis' distribution alone (tripod solution, unilateral scale): the method the numpy
#: references below reproduce; the qp method is tested in test_admissible_distribution.py.
THESIS = DistributionParams(method="thesis")
KIN = LegKinematics.from_config(CFG)
Q0 = KIN.inverse(np.array(CFG.nominal_foot_positions))


def plan_for(stance, share_a, p_des, v_xy=(0.0, 0.0), height=0.15) -> GaitPlan:
    return GaitPlan(0.0, WalkState.DOUBLE_SUPPORT, np.asarray(stance, bool), share_a, v_xy,
                    0.0, height, 0.0, 0.0, np.asarray(p_des, float), np.zeros((2, 3)),
                    (0.0, 0.0), (0.0, 0.0), 0, 0)


def at_rest(q, height=0.15, R_WB=np.eye(3), v_B=np.zeros(3), qd=None, **kw) -> Measurement:
    return Measurement(0.0, q, np.zeros((6, 3)) if qd is None else qd, height, R_WB, v_B,
                       np.zeros(3), np.ones(6, bool), **kw)


def body_forces(q, leg_forces_B):
    """(m, 6) wrenches F_i = (f_i, p_i x f_i) of point feet at the legs' feet (eq. 4.5)."""
    p = KIN.foot_positions(q)
    return np.hstack([leg_forces_B, np.cross(p, leg_forces_B)])


def test_spring_damper_source_and_composite():
    x, xd = np.array([0.1, -0.2]), np.array([1.0, 2.0])
    x_des, xd_des = np.array([0.3, 0.0]), np.array([0.0, 1.0])
    spring, damper, source = Spring([10.0, 20.0]), Damper([2.0, 3.0]), ForceSource([1.0, -1.0])
    np.testing.assert_allclose(spring.force(x, xd, x_des, xd_des), [2.0, 4.0])
    np.testing.assert_allclose(damper.force(x, xd, x_des, xd_des), [-2.0, -3.0])
    np.testing.assert_allclose(source.force(x, xd, x_des, xd_des), [1.0, -1.0])
    both = spring + damper + source
    assert isinstance(both, Composite) and len(both.parts) == 3
    np.testing.assert_allclose(both.force(x, xd, x_des, xd_des), [1.0, 0.0])


def test_body_components_are_eq_5_1():
    g = dict(b_x=10, b_y=11, k_z=1000, b_z=20, f_weight=32, k_roll=5, b_roll=0.5,
             k_pitch=6, b_pitch=0.6, b_yaw=2)
    comp = body_components(**g)
    x = np.array([0.3, -0.1, 0.14, 0.02, -0.03, 1.0])        # x, y, z, roll, pitch, yaw
    xd = np.array([0.25, 0.05, -0.1, 0.2, -0.3, 0.4])
    x_des = np.array([0.0, 0.0, 0.15, 0.0, 0.0, 0.0])
    xd_des = np.array([0.4, 0.0, 0.0, 0.0, 0.0, 0.3])
    expected = [
        10 * (0.4 - 0.25),                            # F_x = b_x (xd_d - xd)
        11 * (0.0 - 0.05),                            # F_y = b_y (yd_d - yd)
        1000 * (0.15 - 0.14) - 20 * (-0.1) + 32,      # F_z = k_z (z_d - z) - b_z zd + f_w
        5 * (0 - 0.02) - 0.5 * 0.2,                   # T_x = k_roll (r_d - r) - b_roll rd
        6 * (0 + 0.03) - 0.6 * (-0.3),                # T_y
        2 * (0.3 - 0.4),                              # T_z = b_yaw (yawd_d - yawd)
    ]
    np.testing.assert_allclose(comp.force(x, xd, x_des, xd_des), expected, atol=1e-12)


def test_foot_components_are_eq_5_2_for_many_feet():
    comp = foot_components(k_leg=200.0, b_leg=5.0)
    p = np.array([[0.1, 0.1, -0.1], [0.0, -0.1, -0.12]])
    pd = np.array([[0.5, 0.0, 0.0], [0.0, 0.2, -0.1]])
    p_des = np.array([[0.12, 0.1, -0.08], [0.0, -0.1, -0.12]])
    f = comp.force(p, pd, p_des, np.zeros_like(pd))
    np.testing.assert_allclose(f, 200.0 * (p_des - p) - 5.0 * pd, atol=1e-12)


def test_component_input_checks():
    with pytest.raises(ValueError, match="stiffness must be >= 0"):
        Spring([-1.0])
    with pytest.raises(ValueError, match="damping holds non-finite"):
        Damper([np.nan])
    with pytest.raises(ValueError, match="share one dimension"):
        Composite((Spring([1.0]), Damper([1.0, 2.0])))


def test_stance_at_target_commands_only_the_weight_force():
    """At the target with six feet down, the legs carry f_weight alone.

    All six feet down, the body at its target: eq. 5.1 leaves f_weight alone; the legs' forces sum
    to it, and the torques are J_st^T F (eq. 4.5) of those forces.
    """
    gains = StanceGains()
    ctl = WalkingController(CFG)
    out = ctl.update(at_rest(Q0), plan_for(np.ones(6), 0.5, KIN.foot_positions(Q0)))
    np.testing.assert_allclose(out.wrench_B, [0, 0, gains.f_weight, 0, 0, 0], atol=1e-12)
    F = body_forces(Q0, out.leg_forces_B)
    np.testing.assert_allclose(F.sum(axis=0), out.wrench_B, atol=1e-9)
    np.testing.assert_allclose(out.torques, KIN.stance_torques(Q0, F).reshape(-1), atol=1e-12)
    assert out.admissible and not out.fallback and out.wrench_scale == 1.0


def test_stance_wrench_is_expressed_in_the_body_frame():
    """The heading-frame wrench of a rolled body is rotated into {B}.

    With the body rolled by 0.1 rad and at rest at the target height, the heading-frame wrench is
    the weight force plus the roll spring; in {B} the weight force tilts.
    """
    gains = StanceGains()
    ctl = StanceController(gains)
    c, s = np.cos(0.1), np.sin(0.1)
    R_WB = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    out = ctl.body_wrench(BodyState(0.15, R_WB, np.zeros(3), np.zeros(3)), BodyTarget())
    f_h = np.array([0, 0, gains.f_weight])
    n_h = np.array([-gains.k_roll * 0.1, 0, 0])
    np.testing.assert_allclose(out[:3], R_WB.T @ f_h, atol=1e-12)
    np.testing.assert_allclose(out[3:], R_WB.T @ n_h, atol=1e-12)


def damper_limited(q, jv, damp, b, min_time):
    """Return the free swing feet's damper forces damp (6, 3), limited as swing_force_kernel says.

    In numpy, without the fast swing's shaping: along each principal direction e_i of the
    foot's inertia Lambda (mass lambda_i; the controller's foot_inertia_kernel, compared
    with MuJoCo's in test_swing_controller), the damper's gain sum_j b_j e_ij^2 is held to
    lambda_i / min_time.
    """
    out = np.array(damp, dtype=float)
    for leg in range(6):
        lam = np.empty((3, 3))
        foot_inertia_kernel(q[leg, 1], q[leg, 2], jv, leg, CFG.thigh_length, CFG.shank_length,
                            CFG.thigh_mass, CFG.shank_mass, CFG.joint_armature, lam)
        masses, axes = np.linalg.eigh(lam)
        gains = (axes ** 2).T @ np.asarray(b, dtype=float)
        scale = np.minimum(1.0, masses / (min_time * gains))
        out[leg] = axes @ (scale * (axes.T @ out[leg]))
    return out


@pytest.mark.parametrize("min_time", [0.0, SwingGains().damper_min_time])
def test_swing_legs_get_the_foot_spring_damper_through_the_jacobian(min_time):
    """Every leg in swing: tau = J_v^T (k_leg (p_d - p) - b_leg J_v qd) (eq. 5.2, 4.1).

    With damper_min_time 0 the thesis' law exactly; at the default, the damper's force
    limited along the foot's principal inertia directions (damper_limited), which at the
    nominal stance it is along the lightest one (b_leg 6 over the foot's 0.027 kg).
    """
    ctl = WalkingController(CFG, swing_gains=SwingGains(k_leg=300.0, b_leg=6.0,
                                                        damper_min_time=min_time))
    swing = np.zeros(6, bool)
    p = KIN.foot_positions(Q0)
    assert np.allclose(ctl.update(at_rest(Q0), plan_for(swing, 1.0, p)).torques, 0.0)
    target = p + np.array([0.0, 0.0, 0.03])
    qdot = np.random.default_rng(1).normal(size=(6, 3))
    out = ctl.update(at_rest(Q0, qd=qdot), plan_for(swing, 1.0, target))
    jv = KIN.swing_jacobians(Q0)
    damp = -6.0 * np.einsum("mij,mj->mi", jv, qdot)
    if min_time:
        limited = damper_limited(Q0, jv, damp, [6.0] * 3, min_time)
        assert np.abs(limited - damp).max() > 0.01
        damp = limited
    f = 300.0 * (target - p) + damp
    np.testing.assert_allclose(out.leg_forces_B, f, atol=1e-12)
    np.testing.assert_allclose(out.torques, np.einsum("mij,mi->mj", jv, f).reshape(-1),
                               atol=1e-12)


def test_gains_are_validated_with_names():
    with pytest.raises(ValueError, match=r"parameter 'k_z' = -1.0 is outside its range"):
        validate(StanceGains(k_z=-1.0))
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['k_zz'\]"):
        from_mapping(StanceGains, {"k_zz": 3.0})
    with pytest.raises(ValueError, match="parameter 'b_leg' = nan is not finite"):
        SwingController(SwingGains(b_leg=float("nan")))


def test_linear_terms_reproduce_every_components_force():
    """Each component's force() applies the linear terms it states.

    The (stiffness, damping, bias) each component states is the law its force() applies, for the
    eq. 5.1 set and for single components (independent arithmetic).
    """
    rng = np.random.default_rng(7)
    comps = [body_components(10, 11, 1000, 20, 32, 5, 0.5, 6, 0.6, 2), Spring([3.0] * 6),
             Damper([1.0] * 6), ForceSource([1, 2, 3, 4, 5, 6])]
    for comp in comps:
        k, b, f0 = comp.linear_terms()
        for _ in range(5):
            x, xd, x_des, xd_des = rng.normal(size=(4, 6))
            np.testing.assert_allclose(k * (x_des - x) + b * (xd_des - xd) + f0,
                                       comp.force(x, xd, x_des, xd_des), atol=1e-12)


def rot(axis, a):
    c, s = np.cos(a), np.sin(a)
    return {"x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


def test_body_wrench_of_a_moving_tilted_body_matches_the_components_in_the_heading_frame():
    """Eq. 5.1 of a moving, tilted body equals the components' law in {H}.

    Yawed, pitched, rolled and moving: eq. 5.1 by Composite.force in {H} on the twist rotated into
    {H}, then rotated back into {B}, equals the controller's wrench.
    """
    ctl = StanceController()
    roll, pitch, yaw = 0.04, -0.06, 0.9
    R_WB = rot("z", yaw) @ rot("y", pitch) @ rot("x", roll)
    v_B, w_B = np.array([0.3, -0.1, 0.05]), np.array([0.2, -0.1, 0.4])
    target = BodyTarget(v_xy=(0.25, 0.1), yaw_rate=0.3, height=0.15)
    out = ctl.body_wrench(BodyState(0.142, R_WB, v_B, w_B), target)
    R_HB = rot("z", yaw).T @ R_WB
    twist_H = np.concatenate([R_HB @ v_B, R_HB @ w_B])
    wrench_H = ctl.components.force(np.array([0, 0, 0.142, roll, pitch, 0]), twist_H,
                                    np.array([0, 0, 0.15, 0, 0, 0]),
                                    np.array([0.25, 0.1, 0, 0, 0, 0.3]))
    np.testing.assert_allclose(out[:3], R_HB.T @ wrench_H[:3], atol=1e-12)
    np.testing.assert_allclose(out[3:], R_HB.T @ wrench_H[3:], atol=1e-12)
    # The pendulum balancer's x force replaces the x damper's.
    out_fx = ctl.body_wrench(BodyState(0.142, R_WB, v_B, w_B), target, fx_H=-2.5)
    wrench_H[0] = -2.5
    np.testing.assert_allclose(out_fx[:3], R_HB.T @ wrench_H[:3], atol=1e-12)


def test_walking_controller_torques_are_stance_and_swing_jacobian_maps_with_limits():
    """Stance and swing legs get their Jacobian maps, clipped to the limit.

    Mixed roles: stance legs get J_st^T F of their distributed forces (the general partitioned
    solver), swing legs the eq. 5.2 foot force through J_v^T, each clipped.
    """
    ctl = WalkingController(CFG, distribution=THESIS)
    rng = np.random.default_rng(3)
    q = KIN.inverse(np.array(CFG.nominal_foot_positions) + rng.uniform(-0.01, 0.01, (6, 3)))
    qd = rng.normal(scale=0.5, size=(6, 3))
    stance = np.zeros(6, bool)
    a = list(CFG.tripod_indices("A"))
    stance[a] = True
    p = KIN.foot_positions(q)
    p_des = p + np.array([0.02, 0.0, 0.03])
    p_des[1] += [0.0, 0.0, 1.0]                      # one far target: saturates
    out = ctl.update(Measurement(0.0, q, qd, 0.148, np.eye(3), np.array([0.1, 0, 0]),
                                 np.zeros(3), stance.copy()),
                     plan_for(stance, 1.0, p_des, v_xy=(0.2, 0.0)))
    order = np.array(a)[tripod_order(np.array(CFG.sides)[a])]
    ref = solve_partitioned(tripod_model(p[order]), out.wrench_B)
    F = np.zeros((6, 6))
    F[order] = ref.forces
    jv = KIN.swing_jacobians(q)
    f_swing = 300.0 * (p_des - p) + damper_limited(
        q, jv, -6.0 * np.einsum("mij,mj->mi", jv, qd), [6.0] * 3,
        ctl.swing.gains.damper_min_time)
    expected = np.where(stance[:, None], KIN.stance_torques(q, F),
                        np.einsum("mij,mi->mj", jv, f_swing))
    limit = CFG.torque_limit
    np.testing.assert_allclose(out.torques, np.clip(expected, -limit, limit).reshape(-1),
                               atol=1e-9)
    np.testing.assert_array_equal(out.saturated, np.abs(expected.reshape(-1)) > limit)
    assert out.saturated[3:6].any() and not out.saturated[list(range(0, 3))].any()


def reference_tick(ctl, meas, plan, wrench_B):
    """Compute a tick's torques with numpy references.

    Independent numpy torques for a tick whose applied wrench is ``wrench_B``: each tripod's share
    by the general partitioned solver (A.11-A.18), tau = J_st^T F for stance legs and J_v^T of eq.
    5.2 (Composite.force) for swing legs (landing feet: their landing damper on the velocity over
    the ground), clipped.
    """
    p = KIN.foot_positions(meas.q)
    F = np.zeros((6, 6))
    for name, share in (("A", plan.share_a), ("B", 1.0 - plan.share_a)):
        if share > 0:
            legs = np.array(CFG.tripod_indices(name))
            order = legs[tripod_order(np.array(CFG.sides)[legs])]
            F[order] = solve_partitioned(tripod_model(p[order]), share * wrench_B).forces
    jv = KIN.swing_jacobians(meas.q)
    pdot = np.einsum("mij,mj->mi", jv, meas.qd)
    # The free swing: the spring, and the damper limited (damper_limited; no fast swing at
    # these speeds).
    assert ctl.swing.shaping[0] == 0.0
    b = ctl.swing.linear_terms[1]
    # The target's velocity fed forward through the damper (a moving set point: k (p_des -
    # p) + b (v_des - v)), not limited: the limit holds the damper on the foot's own motion.
    v_des = (np.zeros_like(pdot) if plan.target_rate_B is None
             else np.asarray(plan.target_rate_B))
    feed_forward = b * v_des
    f_swing = (ctl.swing.component.force(p, np.zeros_like(pdot), plan.p_des_B,
                                         np.zeros_like(pdot)) + feed_forward
               + damper_limited(meas.q, jv, -b * pdot, b, ctl.swing.gains.damper_min_time))
    if plan.landing is not None:
        # Landing feet: the damper on the foot's velocity over the ground, b_land along z and
        # along x, y b_land_xy up to the planner's careful_landing_start of desired body
        # speed, b_land from careful_landing_end, linear between (the plan's careful share).
        g, pp = ctl.swing.gains, GaitParams()
        over_ground = pdot + meas.v_B + np.cross(meas.w_B, p)
        speed = np.hypot(*plan.v_xy)
        share = np.interp(speed, [pp.careful_landing_start, pp.careful_landing_end], [1.0, 0.0])
        assert plan.careful_share == pytest.approx(share, abs=1e-12)
        b = np.array([g.b_land + share * (g.b_land_xy - g.b_land)] * 2 + [g.b_land])
        landing_f = g.k_leg * (plan.p_des_B - p) + feed_forward - b * over_ground
        f_swing = np.where(np.asarray(plan.landing)[:, None], landing_f, f_swing)
    tau = np.where(np.asarray(plan.stance)[:, None], KIN.stance_torques(meas.q, F),
                   np.einsum("mij,mi->mj", jv, f_swing))
    return np.clip(tau, -CFG.torque_limit, CFG.torque_limit).reshape(-1), F


class HoldReference:
    """The heading hold and path spring (core.body_hold), from its docstring, in numpy.

    Set points start at the body; the path set point moves in the world with the desired
    velocity (given in {H}) and the heading set point with the desired yaw rate; each is
    pulled back to within its limit of the body. Returns (f_x, f_y, n_z) in {H}.
    """

    def __init__(self, gains) -> None:
        self.g, self.t = gains, None

    def __call__(self, t, p_xy, yaw, v_des_H, yaw_rate_des) -> np.ndarray:
        c, s = np.cos(yaw), np.sin(yaw)
        R_WH = np.array([[c, -s], [s, c]])
        if self.t is None:
            self.p, self.yaw = np.array(p_xy, dtype=float), yaw
        else:
            self.p = self.p + R_WH @ np.asarray(v_des_H) * (t - self.t)
            self.yaw += yaw_rate_des * (t - self.t)
        self.t = t
        e = self.p - p_xy
        if np.linalg.norm(e) > self.g.max_path_error:
            e *= self.g.max_path_error / np.linalg.norm(e)
        self.p = p_xy + e
        e_yaw = np.clip(np.angle(np.exp(1j * (self.yaw - yaw))), -self.g.max_heading_error,
                        self.g.max_heading_error)
        self.yaw = yaw + e_yaw
        return np.array([*(self.g.k_path * (R_WH.T @ e)), self.g.k_heading * e_yaw])


def test_the_tick_along_a_walk_equals_the_numpy_references():
    """Along a walk, every tick equals the numpy references.

    Along a walk with a turn and a sideways component (single and double support, ticks where the
    unilateral limit scales the wrench): the wrench is eq. 5.1 by the components in {H} plus the
    heading hold and path spring (HoldReference), scaled only as far as the unilateral limit
    needs, and the torques are those of the general solver and the Jacobians (reference_tick).
    """
    from hexapod_common.conversions import quat_wxyz_to_xyzw, roll_pitch_yaw
    from hexapod_sim.simulator import HexapodSim
    from hexapod_vmc.core.gait_planner import GaitPlanner
    from hexapod_vmc.core.measurement import measurement_from_state

    sim = HexapodSim(CFG)
    planner, ctl = GaitPlanner(CFG), WalkingController(CFG, distribution=THESIS)
    gains = ctl.stance.gains
    hold = HoldReference(ctl.hold.gains)
    planner.set_command(0.4, 0.5, 0.3, 0.0)
    scaled = double = held = 0
    for _ in range(1500):
        s = sim.state()
        meas = measurement_from_state(s.time, s.q, s.qd, s.p_WB[2],
                                      quat_wxyz_to_xyzw(s.quat_WB), s.v_B, s.w_B, s.contact,
                                      s.p_WB[:2])
        plan = planner.update(meas)
        out = ctl.update(meas, plan)
        hold_H = hold(meas.time, np.asarray(meas.p_xy), roll_pitch_yaw(meas.R_WB)[2],
                      plan.v_xy, plan.yaw_rate)
        held += np.abs(hold_H).max() > 0.1
        full = ctl.stance.body_wrench(
            BodyState(meas.height, meas.R_WB, meas.v_B, meas.w_B),
            BodyTarget(plan.v_xy, plan.yaw_rate, plan.height, plan.roll, plan.pitch),
            hold_H=hold_H)
        base = np.array([0, 0, full[2], 0, 0, 0])
        np.testing.assert_allclose(out.wrench_B, base + out.wrench_scale * (full - base),
                                   atol=1e-12)
        tau, F = reference_tick(ctl, meas, plan, out.wrench_B)
        np.testing.assert_allclose(out.torques, tau, atol=1e-9)
        loaded = [i for i in range(6) if F[i].any()]
        # No foot is pushed below min_foot_force by the part beyond weight support (a foot
        # the weight support alone loads less keeps at least that); when the wrench is
        # scaled, the scale is the largest that holds: some foot sits on its bound.
        _, F0 = reference_tick(ctl, meas, plan, base)
        bound = np.minimum(gains.min_foot_force, F0[loaded, 2])
        assert np.all(F[loaded, 2] >= bound - 1e-9)
        if 0.0 < out.wrench_scale < 1.0:
            scaled += 1
            assert np.min(np.abs(F[loaded, 2] - gains.min_foot_force)) < 1e-9
        assert out.admissible and not out.fallback
        double += 0.0 < plan.share_a < 1.0
        sim.step(out.torques)
    assert scaled > 20 and double > 50 and held > 100


def test_balancing_enters_the_tick_as_the_x_force_of_eq_6_1():
    """With balancing on, eq. 6.1 gives the tick's x force.

    Balancing on: the heading-frame x force is F_x = -K s (eq. 6.1, LQR gains), with s = [e_x, e_v,
    L sin(theta + pitch), L cos(theta + pitch)(thetadot + pitchdot)]; on the first tick the set
    point is the body (e_x = 0); the other components are eq. 5.1's.
    """
    params = BalanceParams(enabled=True)
    ctl = WalkingController(CFG, balance=params)
    K, L = lqr_gains(params), params.pendulum_length
    theta, theta_rate, v_x, pitch = 0.02, -0.1, 0.05, 0.01
    R_WB = rot("y", pitch)
    meas = at_rest(Q0, R_WB=R_WB, v_B=R_WB.T @ np.array([v_x, 0, 0]), pendulum=(theta,
                   theta_rate), p_xy=(0.3, -0.2))
    plan = plan_for(np.ones(6), 0.5, KIN.foot_positions(Q0), v_xy=(0.2, 0.0))
    out = ctl.update(meas, plan)
    s = [0.0, v_x - 0.2, L * np.sin(theta + pitch), L * np.cos(theta + pitch) * theta_rate]
    np.testing.assert_allclose(out.balance_state, s, atol=1e-12)
    fx = float(np.clip(-K @ s, -params.max_force, params.max_force))
    expected = ctl.stance.body_wrench(BodyState(0.15, R_WB, meas.v_B, np.zeros(3)),
                                      BodyTarget(v_xy=(0.2, 0.0)), fx_H=fx)
    if out.wrench_scale == 1.0:
        np.testing.assert_allclose(out.wrench_B, expected, atol=1e-12)
    assert (R_WB @ out.wrench_B[:3])[0] == pytest.approx(out.wrench_scale * fx, abs=1e-9)
    # The set point then moves with the desired velocity: after 0.1 s, e_x = x - x_d.
    later = at_rest(Q0, R_WB=R_WB, v_B=meas.v_B, pendulum=(theta, theta_rate),
                    p_xy=(0.3, -0.2))
    later = Measurement(**{**later.__dict__, "time": 0.1})
    out2 = ctl.update(later, plan)
    assert out2.balance_state[0] == pytest.approx(-0.2 * 0.1, abs=1e-12)


def test_singular_tripod_is_flagged_and_least_squares_within_the_tick():
    """Colinear stance feet take the flagged least-squares solution.

    Colinear stance feet: the tick takes the least-squares Minimum Force Set, flagged (fallback,
    not admissible), with finite torques; the forces still meet eq. 4.8 and the point-foot
    constraints, and what they miss of the wrench is as small as those constraints allow (the
    residual is orthogonal to every wrench they can produce).
    """
    ctl = WalkingController(CFG, distribution=THESIS)
    feet = np.array(CFG.nominal_foot_positions, dtype=float)
    a = list(CFG.tripod_indices("A"))                       # LF, RM, LR
    feet[a] = [[0.1, 0.05, -0.12], [0.0, 0.05, -0.12], [-0.1, 0.05, -0.12]]   # one line
    q = KIN.inverse(feet)
    np.testing.assert_allclose(KIN.foot_positions(q)[a], feet[a], atol=1e-9)
    stance = np.zeros(6, bool)
    stance[a] = True
    out = ctl.update(at_rest(q), plan_for(stance, 1.0, feet))
    assert out.fallback and not out.admissible and np.all(np.isfinite(out.torques))
    order = np.array(a)[tripod_order(np.array(CFG.sides)[a])]
    f = out.leg_forces_B[order]                 # (lone, 2, 3)
    np.testing.assert_allclose([f[2, 0] - f[1, 0], f[2, 1] - f[1, 1], f[0, 1] - 2 * f[1, 1]],
                               0.0, atol=1e-12)                         # eq. 4.8
    F = body_forces(q, out.leg_forces_B)
    np.testing.assert_allclose(out.wrench_B, F.sum(axis=0), atol=1e-12)      # produced
    full = out.wrench_B + out.wrench_error                                   # eq. 5.1
    base = np.array([0, 0, full[2], 0, 0, 0])
    residual = base + out.wrench_scale * (full - base) - F.sum(axis=0)       # of the applied
    assert np.linalg.norm(residual) > 1e-3
    # Wrenches the constrained tripod can produce: one per Minimum Force Set component
    # (f_x1, f_z1, f_x2, f_y2, f_z2, f_z3, with f_x3 = f_x2, f_y3 = f_y2, f_y1 = 2 f_y2).
    columns = []
    for fm in np.eye(6):
        fx1, fz1, fx2, fy2, fz2, fz3 = fm
        legs = np.array([[fx1, 2 * fy2, fz1], [fx2, fy2, fz2], [fx2, fy2, fz3]])
        columns.append(np.concatenate([legs.sum(0), np.cross(feet[order], legs).sum(0)]))
    np.testing.assert_allclose(np.array(columns) @ residual, 0.0, atol=1e-9)
