"""The swing controller's fast swing (swing_controller): the leg's inertia, the gains' blend.

The leg inertia the controller computes from robot.yaml (thigh and shank as uniform rods,
the joints' armature) is compared with MuJoCo's mass matrix of the simulated leg
(mj_fullM, mj_jacSite) at random joint angles: the operational-space inertia of the foot,
and the foot acceleration a shaped force gives (parallel to the eq. 5.2 force, as if the
foot were a point of reference_mass).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hexapod_common.kinematics import LegKinematics
from hexapod_common.robot_config import RobotConfig
from hexapod_sim.simulator import HexapodSim, SimConfig
from hexapod_vmc.core.gait_planner import GaitParams, GaitPlanner, swing_shares
from hexapod_vmc.core.swing_controller import (
    SwingController,
    SwingGains,
    foot_inertia_kernel,
    shape_by_inertia_kernel,
    swing_force_kernel,
)

CFG = RobotConfig()


def mujoco_leg(sim: HexapodSim, leg: int, q_leg: np.ndarray):
    """MuJoCo's foot Jacobian (3, 3) and joint-space inertia block (3, 3) of one leg.

    The body stands at the origin, level, so {W} is {B}; only this leg's joints move.
    """
    m, d = sim.model, sim.data
    d.qpos[:] = m.qpos0
    dofs = sim.qvel_adr[3 * leg:3 * leg + 3]
    for j, dof in enumerate(dofs):
        d.qpos[m.jnt_qposadr[np.flatnonzero(m.jnt_dofadr == dof)[0]]] = q_leg[j]
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    jac = np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jac, None, int(sim.foot_sites[leg]))
    return jac[:, dofs], full[np.ix_(dofs, dofs)]


@pytest.fixture(scope="module")
def sim():
    return HexapodSim(CFG, SimConfig())


def random_angles(rng, n):
    lo = np.array([CFG.hip_z_limits[0], CFG.hip_x_limits[0], CFG.knee_limits[0]])
    hi = np.array([CFG.hip_z_limits[1], CFG.hip_x_limits[1], CFG.knee_limits[1]])
    # Away from the stretched knee (k = 0), where J_v is singular.
    return rng.uniform(lo * 0.8, np.minimum(hi * 0.8, [hi[0], hi[1], -0.3]), size=(n, 3))


def controller_inertia(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the controller's J_v (6, 3, 3) and Lambda (6, 3, 3), every leg at angles q."""
    kin = LegKinematics.from_config(CFG)
    qs = np.tile(q, (6, 1))
    _, jac = kin.foot_positions_and_swing_jacobians(qs)
    lam = np.empty((6, 3, 3))
    for leg in range(6):
        foot_inertia_kernel(q[1], q[2], jac, leg, CFG.thigh_length, CFG.shank_length,
                            CFG.thigh_mass, CFG.shank_mass, CFG.joint_armature, lam[leg])
    return jac, lam


def test_foot_inertia_matches_mujocos_leg(sim):
    """Lambda = (J M^-1 J^T)^-1 within 2 % of MuJoCo's (its links are capsules, not rods)."""
    rng = np.random.default_rng(0)
    for q in random_angles(rng, 20):
        jac, lam = controller_inertia(q)
        for leg in range(6):
            jac_mj, m_mj = mujoco_leg(sim, leg, q)
            np.testing.assert_allclose(jac[leg], jac_mj, atol=1e-9)
            lam_mj = np.linalg.inv(jac_mj @ np.linalg.solve(m_mj, jac_mj.T))
            scale = np.abs(lam_mj).max()
            assert np.abs(lam[leg] - lam_mj).max() <= 0.02 * scale, (q, leg, lam[leg], lam_mj)


def test_a_shaped_force_accelerates_the_foot_along_it(sim):
    """In full, the shaped force moves MuJoCo's foot as a point of reference_mass: a = f / m.

    Without the shaping a vertical 1 N force accelerates the foot sideways too (the leg's
    inertia couples the directions); with it, the acceleration (J M^-1 J^T f', joint rates
    zero, gravity left out) is f / reference_mass within 3 % of |f| / m.
    """
    rng = np.random.default_rng(1)
    m_ref = SwingGains().reference_mass
    shaping = np.array([1.0, 1.0 / m_ref])
    inertia = np.array([CFG.thigh_mass, CFG.shank_mass, CFG.joint_armature])
    coupled = 0.0
    for q in random_angles(rng, 10):
        qs = np.tile(q, (6, 1))
        _, jac = LegKinematics.from_config(CFG).foot_positions_and_swing_jacobians(qs)
        for leg in range(6):
            jac_mj, m_mj = mujoco_leg(sim, leg, q)
            mobility = jac_mj @ np.linalg.solve(m_mj, jac_mj.T)
            for f in (np.array([0.0, 0.0, 1.0]), rng.normal(size=3)):
                plain = mobility @ f
                coupled = max(coupled, np.linalg.norm(np.cross(plain, f))
                              / (np.linalg.norm(plain) * np.linalg.norm(f)))
                shaped = f.copy()
                shape_by_inertia_kernel(qs, jac, leg, CFG.thigh_length, CFG.shank_length,
                                        inertia, shaping, shaped)
                a = mobility @ shaped
                err = np.linalg.norm(a - f / m_ref) / (np.linalg.norm(f) / m_ref)
                assert err <= 0.03, (q, leg, f, a, f / m_ref)
    assert coupled > 0.3        # sin of the angle between the plain acceleration and f


def test_the_gains_move_to_the_fast_ones_with_the_plans_shares():
    """The gains blend from the thesis' ones to the fast_* ones by the plan's fast share.

    Fast share 0: the thesis' k_leg, b_leg; the landing damper along x, y b_land_xy at a
    careful share of 1, b_land at 0. Fast share 1: the fast_* ones and the inertia shaping;
    linear between.
    """
    g = SwingGains()
    ctl = SwingController(g)
    stiffness, damping, _ = ctl.linear_terms
    ctl.set_shares(0.0, 1.0)
    assert stiffness.tolist() == [g.k_leg] * 3 and damping.tolist() == [g.b_leg] * 3
    assert ctl.landing_damping.tolist() == [g.b_land_xy, g.b_land_xy, g.b_land]
    assert ctl.shaping[0] == 0.0
    ctl.set_shares(1.0, 0.0)
    assert stiffness.tolist() == [g.fast_k_leg] * 3 and damping.tolist() == [g.fast_b_leg] * 3
    assert ctl.landing_damping.tolist() == [g.fast_b_land_xy, g.fast_b_land_xy, g.fast_b_land]
    assert ctl.shaping.tolist() == [1.0, 1.0 / g.reference_mass, g.damper_min_time]
    ctl.set_shares(0.5, 0.5)
    assert stiffness[0] == pytest.approx(0.5 * (g.k_leg + g.fast_k_leg))
    assert ctl.landing_damping[0] == pytest.approx(
        0.5 * (g.b_land + 0.5 * (g.b_land_xy - g.b_land)) + 0.5 * g.fast_b_land_xy)
    assert ctl.shaping[0] == pytest.approx(0.5)
    ctl.set_shares(0.0, 0.0)        # sideways: no fast swing, b_land along x and y too
    assert stiffness.tolist() == [g.k_leg] * 3 and ctl.shaping[0] == 0.0
    assert ctl.landing_damping.tolist() == [g.b_land] * 3
    off = SwingController(SwingGains(reference_mass=0.0))
    off.set_shares(1.0, 0.0)
    assert off.shaping[:2].tolist() == [0.0, 0.0]


@pytest.mark.parametrize("v_xy, fast, careful", [
    ((0.2, 0.0), 0.0, 1.0),         # up to careful_landing_start (0.5 m/s): careful
    ((0.8, 0.0), 1.0, 0.0),         # from careful_landing_end (0.6 m/s): fast
    ((0.55, 0.0), 0.5, 0.5),        # linear between
    ((0.0, 0.6), 0.0, 0.0),         # sideways from sideways_landing_end (0.25): no fast swing
    ((0.6, 0.225), 0.5, 0.0),       # across: half-way from sideways_landing_start
])
def test_the_planner_gives_each_plan_the_shares_of_its_own_fades(v_xy, fast, careful):
    """swing_shares at the planner's defaults, by the fades' definitions (docs/design.md)."""
    got = swing_shares(v_xy, GaitParams())
    assert got == (pytest.approx(fast), pytest.approx(careful))
    moved = GaitParams(careful_landing_start=0.1, careful_landing_end=0.3)
    assert swing_shares((0.2, 0.0), moved) == (pytest.approx(0.5), pytest.approx(0.5))


def test_a_plan_carries_its_shares_through_the_gait_command():
    """The planner's plan at 0.55 m/s: fast 0.5, careful 0.5, through GaitCommand."""
    pytest.importorskip("rclpy")
    from builtin_interfaces.msg import Time

    from hexapod_vmc.core.measurement import measurement_from_state
    from hexapod_vmc.msg_conversions import msg_to_plan, plan_to_msg

    robot = RobotConfig()
    planner = GaitPlanner(robot, GaitParams(accel_limit=50.0))
    q = LegKinematics.from_config(robot).inverse(np.array(robot.nominal_foot_positions))
    planner.set_command(0.55, 0.0, 0.0, 0.0)
    for k in range(50):
        plan = planner.update(measurement_from_state(
            k * 0.002, q.reshape(-1), np.zeros(q.size), robot.nominal_height,
            (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), [True] * 6, (0.0, 0.0)))
    assert plan.v_xy[0] == pytest.approx(0.55)
    assert (plan.fast_share, plan.careful_share) == (pytest.approx(0.5), pytest.approx(0.5))
    back = msg_to_plan(plan_to_msg(plan, Time(), robot.leg_names, planner.command))
    assert (back.fast_share, back.careful_share) == (plan.fast_share, plan.careful_share)


def delayed_damper_growth(mobility: np.ndarray, gain: np.ndarray, delay: int,
                          period: float = 0.002, ticks: int = 400) -> float:
    """Foot speed after ``ticks`` over the first, a damper acting ``delay`` periods late.

    The foot's velocity v (3,) under the damper's force f = gain @ v of ``delay`` periods
    before: v <- v + period * mobility @ f (mobility = J M^-1 J^T, MuJoCo's; the spring and
    gravity left out).
    """
    history = [np.array([1.0, 1.0, 1.0])] * (delay + 1)
    for _ in range(ticks):
        history.append(history[-1] + period * mobility @ (gain @ history[-delay - 1]))
    return float(np.linalg.norm(history[-1]) / np.linalg.norm(history[0]))


def test_the_limited_swing_damper_is_stable_with_4_ms_of_actuator_delay(sim):
    """On MuJoCo's leg, the limited damper decays with 3 periods of delay where b alone grows.

    A damper of 8 N*s/m (beyond fast_b_leg) on the foot, its force 3 control periods late
    (the tick and a 4 ms actuator delay at 500 Hz): alone it grows at some of 20 random
    postures; limited by damper_min_time (swing_force_kernel, its force for unit
    velocities) it decays at all of them, also with the fast swing's shaping in full.
    """
    rng = np.random.default_rng(2)
    g = SwingGains()
    inertia = np.array([CFG.thigh_mass, CFG.shank_mass, CFG.joint_armature])
    grew = 0
    for q in random_angles(rng, 20):
        qs = np.tile(q, (6, 1))
        _, jac = LegKinematics.from_config(CFG).foot_positions_and_swing_jacobians(qs)
        jac_mj, m_mj = mujoco_leg(sim, 0, q)
        mobility = jac_mj @ np.linalg.solve(m_mj, jac_mj.T)
        grew += delayed_damper_growth(mobility, -8.0 * np.eye(3), 3) > 1.0
        for s in (0.0, 1.0):
            gain = np.empty((3, 3))
            for axis in range(3):
                f, damp = np.zeros(3), -8.0 * np.eye(3)[axis]
                swing_force_kernel(qs, jac, 0, CFG.thigh_length, CFG.shank_length, inertia,
                                   np.array([s, 1.0 / g.reference_mass, g.damper_min_time]),
                                   f, damp, np.full(3, 8.0))
                gain[:, axis] = f
            assert delayed_damper_growth(mobility, gain, 3) < 0.5, (q, s)
    assert grew > 0


def test_the_controllers_copies_of_the_fades_are_gone_and_an_old_file_is_told_so():
    """swing.careful_landing_* and sideways_landing_* went; the planner's stay its own."""
    import dataclasses

    from hexapod_common.params import from_mapping, retired

    names = ("careful_landing_start", "careful_landing_end", "sideways_landing_start",
             "sideways_landing_end")
    fields = {f.name for f in dataclasses.fields(SwingGains)}
    for name in names:
        assert name not in fields
        assert "careful_landing_share" in retired(f"swing.{name}")
        assert retired(name) is None                # the gait planner's own
    assert from_mapping(GaitParams, {"careful_landing_start": 0.4}).careful_landing_start == 0.4


@pytest.mark.parametrize("k_leg, b_leg", [(300.0, 6.0), (600.0, 6.0), (150.0, 9.0)])
def test_a_moving_target_is_led_by_the_controller_s_own_damper_over_spring(k_leg, b_leg):
    """led_targets: p_des + (b / k) v_des, so eq. 5.2 is k (p_des - p) + b (v_des - v).

    With any swing gains (the planner, which cannot see them, sends the velocity; until
    2026-12-25 it led the target by its own copy of 6 / 300 s), at the thesis' swing and at
    the fast swing's gains (fast share 1), whose ratio is fast_b_leg / fast_k_leg.
    """
    from hexapod_vmc.core.swing_controller import SwingController, SwingGains

    rng = np.random.default_rng(5)
    p_des, v_des, p, v = (rng.uniform(-0.2, 0.2, (6, 3)) for _ in range(4))
    ctl = SwingController(SwingGains(k_leg=k_leg, b_leg=b_leg))
    for fast, (k, b) in ((0.0, (k_leg, b_leg)),
                         (1.0, (ctl.gains.fast_k_leg, ctl.gains.fast_b_leg))):
        ctl.set_shares(fast, 1.0)
        led = ctl.led_targets(p_des, v_des)
        np.testing.assert_allclose(led, p_des + (b / k) * v_des, rtol=0, atol=1e-15)
        np.testing.assert_allclose(k * (led - p) - b * v, k * (p_des - p) + b * (v_des - v),
                                   rtol=0, atol=1e-12)
    assert ctl.led_targets(p_des, None) is p_des
    still = SwingController(SwingGains(k_leg=0.0))
    np.testing.assert_array_equal(still.led_targets(p_des, v_des), p_des)
