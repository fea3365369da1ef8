"""Leg kinematics: Jacobians against finite differences, virtual work, inverse kinematics."""

from __future__ import annotations

import numpy as np
import pytest

from hexapod_common.kinematics import LegKinematics, UnreachableError
from hexapod_common.robot_config import RobotConfig

CFG = RobotConfig()
KIN = LegKinematics.from_config(CFG)
H = 1e-6  # finite-difference step [rad]


def random_q(rng: np.random.Generator, m: int = 6) -> np.ndarray:
    """Random joint angles inside the joint limits, knee-down branch."""
    lim = CFG.joint_limits()[:3]
    return rng.uniform(lim[:, 0] + 0.05, lim[:, 1] - 0.05, size=(m, 3))


def rot_log(R: np.ndarray) -> np.ndarray:
    """Rotation vector of a small rotation R (first order is enough for FD use)."""
    return 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])


@pytest.mark.parametrize("seed", range(5))
def test_swing_jacobian_matches_central_differences(seed):
    rng = np.random.default_rng(seed)
    q = random_q(rng)
    jac = KIN.swing_jacobians(q)
    for j in range(3):
        dq = np.zeros_like(q)
        dq[:, j] = H
        fd = (KIN.foot_positions(q + dq) - KIN.foot_positions(q - dq)) / (2 * H)
        np.testing.assert_allclose(jac[:, :, j], fd, atol=1e-7, rtol=0)


@pytest.mark.parametrize("seed", range(5))
def test_stance_jacobian_matches_body_motion_with_fixed_foot(seed):
    """J_st from differences of the body pose seen from the fixed foot frame {A}.

    T_BA = (R_BA(q), p_BF(q)) by composition of the joint rotations; the body pose in
    {A} is R_AB = R_BA^T, p_AB = -R_BA^T p_BF. The body twist in {B} is
    v_B = R_AB^T dp_AB/dt and [w_B]x = R_AB^T dR_AB/dt.
    """
    rng = np.random.default_rng(100 + seed)
    q = random_q(rng)
    jst = KIN.stance_jacobians(q)

    def body_in_foot(qq):
        r_ba = KIN.foot_rotations(qq)
        r_ab = np.transpose(r_ba, (0, 2, 1))
        p_ab = -np.einsum("mij,mj->mi", r_ab, KIN.foot_positions(qq))
        return r_ab, p_ab

    r0, _ = body_in_foot(q)
    for j in range(3):
        dq = np.zeros_like(q)
        dq[:, j] = H
        rp, pp = body_in_foot(q + dq)
        rm, pm = body_in_foot(q - dq)
        for leg in range(6):
            v_b = r0[leg].T @ (pp[leg] - pm[leg]) / (2 * H)
            w_b = rot_log(rm[leg].T @ rp[leg]) / (2 * H)
            np.testing.assert_allclose(jst[leg, :3, j], v_b, atol=1e-7, rtol=0)
            np.testing.assert_allclose(jst[leg, 3:, j], w_b, atol=1e-7, rtol=0)


def test_joint_axes_are_the_rotation_axes_of_the_chain():
    """The hip_z axis is body +-z; hip_x and knee rotate the foot frame about one axis."""
    rng = np.random.default_rng(7)
    q = random_q(rng)
    axes = KIN.joint_axes(q)
    np.testing.assert_allclose(axes[:, :, 0], np.outer(CFG.sides, [0, 0, 1]), atol=0)
    for j in (1, 2):
        dq = np.zeros_like(q)
        dq[:, j] = H
        rp, rm = KIN.foot_rotations(q + dq), KIN.foot_rotations(q - dq)
        for leg in range(6):
            w = rot_log(rp[leg] @ rm[leg].T) / (2 * H)   # spatial (body-frame) rate
            np.testing.assert_allclose(w, axes[leg, :, j], atol=1e-7)


@pytest.mark.parametrize("seed", range(3))
def test_virtual_work_identity_swing_and_stance(seed):
    """Virtual work: tau . dtheta = F . dx for tau = J^T F, dx from finite differences of FK."""
    rng = np.random.default_rng(200 + seed)
    q = random_q(rng)
    dtheta = rng.normal(size=q.shape) * 1e-6
    # Swing: force at the foot, displacement of the foot.
    f = rng.normal(size=(6, 3)) * 10
    tau = KIN.swing_torques(q, f)
    dx = (KIN.foot_positions(q + dtheta / 2) - KIN.foot_positions(q - dtheta / 2))
    np.testing.assert_allclose(np.sum(tau * dtheta, axis=1), np.sum(f * dx, axis=1),
                               atol=1e-12, rtol=1e-5)
    # Stance: wrench on the body, body displacement with the foot fixed (J_st dtheta).
    wrench = rng.normal(size=(6, 6)) * 10
    tau_st = KIN.stance_torques(q, wrench)
    twist = np.einsum("mij,mj->mi", KIN.stance_jacobians(q), dtheta)
    np.testing.assert_allclose(np.sum(tau_st * dtheta, axis=1), np.sum(wrench * twist, axis=1),
                               atol=1e-12, rtol=1e-9)


def test_point_foot_stance_torques_equal_minus_swing_transpose():
    """For F = (f, p x f) (a point foot), J_st^T F = -J_v^T f (the leg pushes the ground with -f).

    This is the identity the stance controller uses.
    """
    rng = np.random.default_rng(3)
    q = random_q(rng)
    f = rng.normal(size=(6, 3))
    p = KIN.foot_positions(q)
    wrench = np.hstack([f, np.cross(p, f)])
    np.testing.assert_allclose(KIN.stance_torques(q, wrench), -KIN.swing_torques(q, f),
                               atol=1e-12)


def test_nominal_foot_forces_from_statics():
    """A vertical foot force on a vertical shank needs no knee torque.

    Standing leg, shank vertical under the knee: a vertical foot force needs no knee torque, and
    the hip_x torque is force x horizontal reach (hand statics).
    """
    # Middle left leg: hip at (0, 0.04, 0); with hip_z = 0, hip_x = -30 deg and knee
    # = -60 deg the thigh reaches L cos30 = 0.0866 m out and the shank points straight down.
    kin = KIN.subset([1])
    q = np.array([[0.0, -np.pi / 6, -np.pi / 3]])
    p = kin.foot_positions(q)[0]
    np.testing.assert_allclose(p, [0.0, 0.04 + 0.1 * np.cos(np.pi / 6),
                                   -0.1 * np.sin(np.pi / 6) - 0.1], atol=1e-15)
    tau = kin.swing_torques(q, np.array([[0.0, 0.0, -10.0]]))[0]  # foot pushes down 10 N
    # Pushing down at reach 0.0866 m about the hip_x axis (+x for a left leg): -0.866 N*m.
    np.testing.assert_allclose(tau, [0.0, -10.0 * 0.1 * np.cos(np.pi / 6), 0.0], atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_inverse_kinematics_round_trip(seed):
    rng = np.random.default_rng(300 + seed)
    q = random_q(rng)
    q[:, 2] = rng.uniform(-2.6, -0.1, size=6)       # knee-down branch, away from straight
    # Inside the workspace: the foot's horizontal reach rho = L cos b + L cos(b + k) from
    # the hip is outward (rho > 0); redraw the legs that fold under the hip.
    for _ in range(100):
        rho = 0.1 * np.cos(q[:, 1]) + 0.1 * np.cos(q[:, 1] + q[:, 2])
        bad = rho < 0.02
        if not bad.any():
            break
        q[bad] = random_q(rng, int(bad.sum()))
        q[bad, 2] = rng.uniform(-2.6, -0.1, size=int(bad.sum()))
    p = KIN.foot_positions(q)
    q_ik = KIN.inverse(p)
    np.testing.assert_allclose(q_ik, q, atol=1e-9)
    np.testing.assert_allclose(KIN.foot_positions(q_ik), p, atol=1e-12)


def test_nominal_stance_is_reachable_and_inside_limits():
    q = KIN.inverse(np.array(CFG.nominal_foot_positions))
    lim = CFG.joint_limits().reshape(6, 3, 2)
    assert np.all(q >= lim[:, :, 0]) and np.all(q <= lim[:, :, 1])


def test_unreachable_target_is_reported():
    p = np.array(CFG.nominal_foot_positions)
    p[2] = [-0.19, 0.5, -0.15]           # 0.46 m from the hip: beyond L1 + L2 = 0.2 m
    with pytest.raises(UnreachableError, match="leg 2 is outside the workspace"):
        KIN.inverse(p)


@pytest.mark.parametrize("bad, match", [
    (np.zeros((5, 3)), r"q must have shape \(6, 3\)"),
    (np.full((6, 3), np.nan), "q holds non-finite"),
    (np.full((6, 3), np.inf), "q holds non-finite"),
])
def test_bad_joint_input_raises_naming_argument(bad, match):
    with pytest.raises(ValueError, match=match):
        KIN.foot_positions(bad)


def test_bad_force_input_raises_naming_argument():
    q = np.zeros((6, 3))
    with pytest.raises(ValueError, match="f_foot_B must have shape"):
        KIN.swing_torques(q, np.zeros((6, 2)))
    with pytest.raises(ValueError, match="wrench_B must have shape"):
        KIN.stance_torques(q, np.zeros(6))
    with pytest.raises(ValueError, match="p_BF holds non-finite"):
        KIN.inverse(np.full((6, 3), np.nan))
    with pytest.raises(ValueError, match="thigh_length must be positive"):
        LegKinematics(np.zeros((1, 3)), [1], -0.1, 0.1)
