"""Virtual components (eq. 5.1, 5.2) and the stance / swing controllers built on them."""

from __future__ import annotations

import numpy as np
import pytest

from hexapod_vmc.core.kinematics import LegKinematics
from hexapod_vmc.core.params import from_mapping, validate
from hexapod_vmc.core.robot_config import RobotConfig
from hexapod_vmc.core.stance_controller import (BodyState, BodyTarget, StanceController,
                                                StanceGains)
from hexapod_vmc.core.stance_distribution import HexapodForceDistribution
from hexapod_vmc.core.swing_controller import SwingController, SwingGains
from hexapod_vmc.core.virtual_components import (Composite, Damper, ForceSource, Spring,
                                                 body_components, foot_components)

CFG = RobotConfig()
KIN = LegKinematics.from_config(CFG)
Q0 = KIN.inverse(np.array(CFG.nominal_foot_positions))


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


def stance_controller() -> StanceController:
    dist = HexapodForceDistribution(CFG.sides, CFG.tripod_indices("A"), CFG.tripod_indices("B"))
    return StanceController(KIN, dist, StanceGains())


def test_stance_at_target_commands_only_the_weight_force():
    gains = StanceGains()
    ctl = stance_controller()
    state = BodyState(0.15, np.eye(3), np.zeros(3), np.zeros(3))
    out = ctl.update(Q0, state, BodyTarget(height=0.15), share_a=0.5)
    np.testing.assert_allclose(out.wrench_B, [0, 0, gains.f_weight, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(out.stance.forces.sum(axis=0), out.wrench_B, atol=1e-9)
    # tau = J_st^T F for every leg (eq. 4.5).
    np.testing.assert_allclose(out.torques, KIN.stance_torques(Q0, out.stance.forces),
                               atol=1e-12)


def test_stance_wrench_is_expressed_in_the_body_frame():
    """With the body rolled by 0.1 rad and at rest at the target height, the heading-frame
    wrench is the weight force plus the roll spring; in {B} the weight force tilts."""
    gains = StanceGains()
    ctl = stance_controller()
    c, s = np.cos(0.1), np.sin(0.1)
    R_WB = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    out = ctl.body_wrench(BodyState(0.15, R_WB, np.zeros(3), np.zeros(3)), BodyTarget())
    f_h = np.array([0, 0, gains.f_weight])
    n_h = np.array([-gains.k_roll * 0.1, 0, 0])
    np.testing.assert_allclose(out[:3], R_WB.T @ f_h, atol=1e-12)
    np.testing.assert_allclose(out[3:], R_WB.T @ n_h, atol=1e-12)


def test_swing_controller_spring_damper_through_jacobian():
    ctl = SwingController(KIN, SwingGains(k_leg=300.0, b_leg=6.0))
    assert np.allclose(ctl.update(Q0, np.zeros((6, 3)), KIN.foot_positions(Q0)), 0.0)
    target = KIN.foot_positions(Q0) + np.array([0.0, 0.0, 0.03])
    qdot = np.random.default_rng(1).normal(size=(6, 3))
    tau = ctl.update(Q0, qdot, target)
    jv = KIN.swing_jacobians(Q0)
    f = 300.0 * (target - KIN.foot_positions(Q0)) - 6.0 * np.einsum("mij,mj->mi", jv, qdot)
    np.testing.assert_allclose(tau, np.einsum("mij,mi->mj", jv, f), atol=1e-12)


def test_gains_are_validated_with_names():
    with pytest.raises(ValueError, match=r"parameter 'k_z' = -1.0 is outside its range"):
        validate(StanceGains(k_z=-1.0))
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['k_zz'\]"):
        from_mapping(StanceGains, {"k_zz": 3.0})
    with pytest.raises(ValueError, match="parameter 'b_leg' = nan is not finite"):
        SwingController(KIN, SwingGains(b_leg=float("nan")))


def test_linear_terms_reproduce_every_components_force():
    """The (stiffness, damping, bias) form the compiled tick evaluates gives the same
    force as the components' own force() (the eq. 5.1 set and single components)."""
    rng = np.random.default_rng(7)
    comps = [body_components(10, 11, 1000, 20, 32, 5, 0.5, 6, 0.6, 2), Spring([3.0] * 6),
             Damper([1.0] * 6), ForceSource([1, 2, 3, 4, 5, 6])]
    for comp in comps:
        k, b, f0 = comp.linear_terms()
        for _ in range(5):
            x, xd, x_des, xd_des = rng.normal(size=(4, 6))
            np.testing.assert_allclose(k * (x_des - x) + b * (xd_des - xd) + f0,
                                       comp.force(x, xd, x_des, xd_des), atol=1e-12)


def test_body_wrench_of_a_moving_tilted_body_matches_the_components_in_the_heading_frame():
    """Yawed, pitched, rolled and moving: eq. 5.1 by Composite.force in {H} on the twist
    rotated into {H}, then rotated back into {B}, equals the controller's wrench."""
    ctl = stance_controller()
    roll, pitch, yaw = 0.04, -0.06, 0.9

    def rot(axis, a):
        c, s = np.cos(a), np.sin(a)
        return {"x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
                "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
                "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]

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
    """Mixed roles: stance legs get J_st^T F of their distributed forces, swing legs the
    eq. 5.2 foot force through J_v^T (the numpy paths), each clipped to the limit."""
    from hexapod_vmc.core.gait_planner import GaitPlan, Measurement
    from hexapod_vmc.core.gait_state_machine import WalkState
    from hexapod_vmc.core.walking_controller import WalkingController

    ctl = WalkingController(CFG)
    rng = np.random.default_rng(3)
    q = KIN.inverse(np.array(CFG.nominal_foot_positions) + rng.uniform(-0.01, 0.01, (6, 3)))
    qd = rng.normal(scale=0.5, size=(6, 3))
    stance = np.zeros(6, bool)
    stance[list(CFG.tripod_indices("A"))] = True
    p_des = KIN.foot_positions(q) + np.array([0.02, 0.0, 0.03])
    p_des[1] += [0.0, 0.0, 1.0]                      # one far target: saturates
    plan = GaitPlan(0.0, WalkState.B_SWING, stance, 1.0, (0.2, 0.0), 0.0, 0.15, 0.0, 0.0,
                    p_des, np.zeros((2, 3)), (0.0, 0.0), (0.0, 0.0), 0, 0)
    meas = Measurement(0.0, q, qd, 0.148, np.eye(3), np.array([0.1, 0, 0]), np.zeros(3),
                       stance.copy())
    out = ctl.update(meas, plan)
    forces = ctl.stance.distribution.distribute(KIN.foot_positions(q), out.wrench_B, 1.0).forces
    expected = np.where(stance[:, None], KIN.stance_torques(q, forces),
                        ctl.swing.update(q, qd, p_des))
    limit = CFG.torque_limit
    np.testing.assert_allclose(out.torques, np.clip(expected, -limit, limit).reshape(-1),
                               atol=1e-12)
    np.testing.assert_array_equal(out.saturated, np.abs(expected.reshape(-1)) > limit)
    assert out.saturated[3:6].any() and not out.saturated[list(range(0, 3))].any()


def test_compiled_tick_equals_the_step_by_step_path_bit_for_bit():
    """Along a walk with a turn and a sideways component (single and double support,
    ticks where the unilateral limit scales the wrench), the one-call compiled tick gives
    exactly what the step-by-step path gives, field for field."""
    from hexapod_sim.simulator import HexapodSim
    from hexapod_vmc.core.gait_planner import GaitPlanner
    from hexapod_vmc.core.walking_controller import WalkingController
    from hexapod_vmc.ros_conversions import measurement_from_state, quat_wxyz_to_xyzw

    sim = HexapodSim(CFG)
    planner, ctl = GaitPlanner(CFG), WalkingController(CFG)
    planner.set_command(0.4, 0.5, 0.3, 0.0)
    scaled = double = 0
    for _ in range(1500):
        s = sim.state()
        meas = measurement_from_state(s.time, s.q, s.qd, s.p_WB[2],
                                      quat_wxyz_to_xyzw(s.quat_WB), s.v_B, s.w_B, s.contact)
        plan = planner.update(meas)
        fast, ref = ctl._update_compiled(meas, plan), ctl.update_steps(meas, plan)
        assert fast is not None
        for name in ("torques", "wrench_B", "leg_forces_B", "saturated", "pulling"):
            np.testing.assert_array_equal(getattr(fast, name), getattr(ref, name), name)
        assert (fast.admissible, fast.fallback, fast.wrench_scale) == (
            ref.admissible, ref.fallback, ref.wrench_scale)
        scaled += fast.wrench_scale < 1.0
        double += 0.0 < plan.share_a < 1.0
        sim.step(fast.torques)
    assert scaled > 20 and double > 50


def test_singular_tripod_leaves_the_tick_to_the_flagged_fallback():
    """Colinear stance feet: the compiled call declines and update() gives the
    step-by-step path's flagged least-squares result, with finite torques."""
    from hexapod_vmc.core.gait_planner import GaitPlan, Measurement
    from hexapod_vmc.core.gait_state_machine import WalkState
    from hexapod_vmc.core.walking_controller import WalkingController

    ctl = WalkingController(CFG)
    feet = np.array(CFG.nominal_foot_positions, dtype=float)
    a = list(CFG.tripod_indices("A"))                       # LF, RM, LR
    feet[a] = [[0.1, 0.05, -0.12], [0.0, 0.05, -0.12], [-0.1, 0.05, -0.12]]   # one line
    q = KIN.inverse(feet)
    np.testing.assert_allclose(KIN.foot_positions(q)[a], feet[a], atol=1e-9)
    stance = np.zeros(6, bool)
    stance[a] = True
    plan = GaitPlan(0.0, WalkState.B_SWING, stance, 1.0, (0.0, 0.0), 0.0, 0.15, 0.0, 0.0,
                    feet, np.zeros((2, 3)), (0.0, 0.0), (0.0, 0.0), 0, 0)
    meas = Measurement(0.0, q, np.zeros((6, 3)), 0.15, np.eye(3), np.zeros(3), np.zeros(3),
                       stance.copy())
    assert ctl._update_compiled(meas, plan) is None
    out = ctl.update(meas, plan)
    assert out.fallback and np.all(np.isfinite(out.torques))
