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


def test_the_gains_move_to_the_fast_ones_with_the_desired_speed():
    """The gains blend from the thesis' ones to the fast_* ones with the desired speed.

    Up to careful_landing_start the thesis' k_leg, b_leg and the walking landing dampers;
    from careful_landing_end the fast_* ones and the inertia shaping; linear between;
    faded out across the heading between sideways_landing_start and _end.
    """
    g = SwingGains()
    ctl = SwingController(g)
    stiffness, damping, _ = ctl.linear_terms
    ctl.set_speed(0.2)
    assert stiffness.tolist() == [g.k_leg] * 3 and damping.tolist() == [g.b_leg] * 3
    assert ctl.landing_damping.tolist() == [g.b_land_xy, g.b_land_xy, g.b_land]
    assert ctl.shaping[0] == 0.0
    ctl.set_speed(0.8)
    assert stiffness.tolist() == [g.fast_k_leg] * 3 and damping.tolist() == [g.fast_b_leg] * 3
    assert ctl.landing_damping.tolist() == [g.fast_b_land_xy, g.fast_b_land_xy, g.fast_b_land]
    assert ctl.shaping.tolist() == [1.0, 1.0 / g.reference_mass, g.damper_min_time]
    mid = 0.5 * (g.careful_landing_start + g.careful_landing_end)
    ctl.set_speed(mid)
    assert stiffness[0] == pytest.approx(0.5 * (g.k_leg + g.fast_k_leg))
    assert ctl.shaping[0] == pytest.approx(0.5)
    # Sideways there is no fast swing: the thesis' gains, and b_land_xy faded to b_land by
    # careful_landing_end.
    ctl.set_speed(0.0, 0.6)
    assert stiffness.tolist() == [g.k_leg] * 3 and ctl.shaping[0] == 0.0
    assert ctl.landing_damping.tolist() == [g.b_land] * 3
    ctl.set_speed(0.6, 0.225)
    assert ctl.shaping[0] == pytest.approx(0.5)
    off = SwingController(SwingGains(reference_mass=0.0))
    off.set_speed(0.8)
    assert off.shaping[:2].tolist() == [0.0, 0.0]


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
