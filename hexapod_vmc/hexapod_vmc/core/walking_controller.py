"""The overall control scheme (thesis §3.3, Fig. 3-4) for one tick: the stance controller
on the legs the plan puts in stance, the swing controller on the others, torque limits.

A tick runs as one compiled call (``control_tick_kernel``) that chains the same kernels
the step-by-step path uses (foot kinematics, heading frame, eq. 5.1 wrench, tripod
distribution, unilateral limit, torque map). The step-by-step path (``update_steps``)
is the reference it is tested against, bit for bit; it also serves what the compiled
call leaves to Python: pendulum balancing, and the flagged least-squares fallback of a
singular tripod.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .gait_planner import GaitPlan, Measurement
from .jit import kernel
from .kinematics import LegKinematics, foot_kinematics_kernel
from .pendulum_balance import BalanceParams, PendulumBalancer
from .robot_config import RobotConfig
from .stance_controller import (BodyState, BodyTarget, StanceController, StanceGains,
                               body_wrench_kernel, heading_frame_kernel,
                               unilateral_scale_kernel)
from .stance_distribution import HexapodForceDistribution, stance_kernel
from .swing_controller import SwingController, SwingGains


@dataclass(frozen=True)
class ControlOutput:
    """One control tick.

    Attributes:
        torques: (18,) commanded joint torques after the limit [N*m], joint order.
        wrench_B: (6,) commanded body wrench in {B} [N, N*m].
        leg_forces_B: (6, 3) distributed force of each stance leg on the body, or the
            swing controller's foot force for a swing leg, in {B} [N].
        saturated: (18,) the joint's torque was clipped to the limit.
        admissible: the body wrench was produced by the stance legs.
        fallback: the distribution used its least-squares fallback.
        pulling: (6,) a stance foot would have to pull on the ground.
        wrench_scale: fraction of the wrench beyond weight support that was applied
            (below 1 when the full wrench would have needed a foot to pull).
    """

    torques: np.ndarray
    wrench_B: np.ndarray
    leg_forces_B: np.ndarray
    saturated: np.ndarray
    admissible: bool
    fallback: bool
    pulling: np.ndarray
    wrench_scale: float


@kernel
def joint_torques_kernel(j_v, stance, stance_forces, p_BF, qd, p_des_B, stiffness, damping,
                         bias, limit, tau_out, leg_forces_out,
                         saturated_out):  # pragma: no cover - compiled
    """Joint torques of all legs, clipped to +-limit (joint order, 3 per leg).

    Stance leg: tau = J_st^T F = -J_v^T f (f = stance_forces[leg, :3], the leg's force on
    the body, eq. 4.5). Swing leg: the foot component of eq. 5.2 (stiffness, damping,
    bias per axis, desired rate 0) at the foot velocity J_v qd, then tau = J_v^T f
    (eq. 4.1). leg_forces_out (m, 3) receives the force used for each leg.
    """
    for leg in range(j_v.shape[0]):
        f = leg_forces_out[leg]
        if stance[leg]:
            for i in range(3):
                f[i] = stance_forces[leg, i]
            sign = -1.0
        else:
            for i in range(3):
                pdot = 0.0
                for j in range(3):
                    pdot += j_v[leg, i, j] * qd[leg, j]
                f[i] = (stiffness[i] * (p_des_B[leg, i] - p_BF[leg, i]) - damping[i] * pdot
                        + bias[i])
            sign = 1.0
        for j in range(3):
            t = sign * (j_v[leg, 0, j] * f[0] + j_v[leg, 1, j] * f[1] + j_v[leg, 2, j] * f[2])
            k = 3 * leg + j
            saturated_out[k] = abs(t) > limit
            tau_out[k] = max(-limit, min(limit, t))


@kernel
def control_tick_kernel(q, qd, R_WB, v_B, w_B, height, v_x, v_y, yaw_rate, height_des,
                        roll_des, pitch_des, stance, share_a, p_des_B, p_BH, sides, L1, L2,
                        body_stiffness, body_damping, body_bias, ordered_rows, legs,
                        max_condition, tol, f_min, foot_stiffness, foot_damping, foot_bias,
                        limit, p_BF, j_v, R_HB, twist_H, wrench_B, forces, residual, tau,
                        leg_forces, saturated):  # pragma: no cover - compiled
    """One walking-controller tick without pendulum balancing, in one call: returns
    (done, admissible, wrench_scale). done is False when the tick needs the Python path
    (non-finite joint angles or wrench, a tripod needing the least-squares fallback);
    the outputs are then incomplete.

    The steps are those of WalkingController.update_steps, on the same kernels: foot
    kinematics, heading frame, eq. 5.1 wrench, both tripods' distribution with tripod A's
    share (``ordered_rows``: rows in (lone, 2, 3) order), the unilateral limit on the
    stance legs ``legs`` (HexapodForceDistribution.stance_legs: the wrench beyond weight
    support scaled so no stance foot is asked for less than f_min), and the torque map
    with the limit.
    """
    if not foot_kinematics_kernel(p_BH, sides, L1, L2, q, p_BF, j_v):
        return False, False, 1.0
    roll, pitch, _ = heading_frame_kernel(R_WB, v_B, w_B, R_HB, twist_H)
    x = np.array([0.0, 0.0, height, roll, pitch, 0.0])
    x_des = np.array([0.0, 0.0, height_des, roll_des, pitch_des, 0.0])
    xdot_des = np.array([v_x, v_y, 0.0, 0.0, 0.0, yaw_rate])
    body_wrench_kernel(x, twist_H, x_des, xdot_des, body_stiffness, body_damping, body_bias,
                       math.nan, R_HB, wrench_B)
    for i in range(6):
        if not math.isfinite(wrench_B[i]):
            return False, False, 1.0
    forces[:] = 0.0
    residual[:] = 0.0
    _, admissible, failed = stance_kernel(p_BF, ordered_rows, wrench_B, share_a,
                                          max_condition, tol, forces, residual)
    if failed != 0:
        return False, False, 1.0
    n_rows = legs.shape[0]
    lowest = math.inf
    for k in range(n_rows):
        lowest = min(lowest, forces[legs[k], 2])
    scale = 1.0
    if lowest < f_min:
        base = np.zeros(6)
        base[2] = wrench_B[2]
        forces0 = np.zeros_like(forces)
        residual0 = np.zeros(6)
        _, admissible0, failed0 = stance_kernel(p_BF, ordered_rows, base, share_a,
                                                max_condition, tol, forces0, residual0)
        if failed0 != 0:
            return False, False, 1.0
        f0 = np.empty(n_rows)
        f1 = np.empty(n_rows)
        for k in range(n_rows):
            f0[k] = forces0[legs[k], 2]
            f1[k] = forces[legs[k], 2] - f0[k]
        scale = unilateral_scale_kernel(f0, f1, f_min)
        for i in range(forces.shape[0]):
            for j in range(forces.shape[1]):
                forces[i, j] = forces0[i, j] + scale * (forces[i, j] - forces0[i, j])
        for i in range(6):
            wrench_B[i] = base[i] + scale * (wrench_B[i] - base[i])
            residual[i] = residual0[i] + scale * (residual[i] - residual0[i])
        admissible = admissible and admissible0
    joint_torques_kernel(j_v, stance, forces, p_BF, qd, p_des_B, foot_stiffness,
                         foot_damping, foot_bias, limit, tau, leg_forces, saturated)
    return True, admissible, scale


class WalkingController:
    def __init__(self, robot: RobotConfig, stance_gains: StanceGains | None = None,
                 swing_gains: SwingGains | None = None,
                 balance: BalanceParams | None = None) -> None:
        self.robot = robot
        self.kin = LegKinematics.from_config(robot)
        dist = HexapodForceDistribution(robot.sides, robot.tripod_indices("A"),
                                        robot.tripod_indices("B"))
        self.stance = StanceController(self.kin, dist, stance_gains)
        self.swing = SwingController(self.kin, swing_gains)
        self.limit = robot.torque_limit
        self.balancer = (PendulumBalancer(balance) if balance is not None and balance.enabled
                         else None)
        self.balance_state = np.full(4, np.nan)

    def set_gains(self, stance_gains: StanceGains, swing_gains: SwingGains) -> None:
        self.stance.set_gains(stance_gains)
        self.swing.set_gains(swing_gains)

    def update(self, meas: Measurement, plan: GaitPlan) -> ControlOutput:
        """One control tick: the compiled call, or the step-by-step path for pendulum
        balancing and for what the compiled call leaves to Python (module docstring)."""
        if self.balancer is None:
            out = self._update_compiled(meas, plan)
            if out is not None:
                return out
        return self.update_steps(meas, plan)

    def _update_compiled(self, meas: Measurement, plan: GaitPlan) -> ControlOutput | None:
        m = self.kin.m
        stance_mask = np.asarray(plan.stance, dtype=bool)
        p_BF, j_v = np.empty((m, 3)), np.empty((m, 3, 3))
        R_HB, twist_H = np.empty((3, 3)), np.empty((2, 3))
        wrench, forces, residual = np.empty(6), np.empty((m, 6)), np.empty(6)
        tau, leg_forces, saturated = np.empty(3 * m), np.empty((m, 3)), np.empty(3 * m, bool)
        st, dist = self.stance, self.stance.distribution
        done, admissible, scale = control_tick_kernel(
            np.asarray(meas.q, dtype=float), np.asarray(meas.qd, dtype=float).reshape(-1, 3),
            np.asarray(meas.R_WB, dtype=float), np.asarray(meas.v_B, dtype=float),
            np.asarray(meas.w_B, dtype=float), float(meas.height), float(plan.v_xy[0]),
            float(plan.v_xy[1]), float(plan.yaw_rate), float(plan.height), float(plan.roll),
            float(plan.pitch), stance_mask, float(plan.share_a),
            np.asarray(plan.p_des_B, dtype=float), self.kin.p_BH, self.kin.sides,
            self.kin.L1, self.kin.L2, *st._linear, dist._ordered_rows,
            dist.stance_legs(plan.share_a),
            dist.max_condition, dist.distributors["A"].tol, st.gains.min_foot_force,
            *self.swing.linear_terms, float(self.limit), p_BF, j_v, R_HB, twist_H, wrench,
            forces, residual, tau, leg_forces, saturated)
        if not done:
            return None
        return ControlOutput(tau, wrench, leg_forces, saturated, admissible, False,
                             (forces[:, 2] < 0.0) & stance_mask, scale)

    def update_steps(self, meas: Measurement, plan: GaitPlan) -> ControlOutput:
        """The tick step by step (the reference for the compiled call; pendulum balancing
        and the least-squares fallback run here)."""
        body = BodyState(meas.height, meas.R_WB, meas.v_B, meas.w_B)
        target = BodyTarget(plan.v_xy, plan.yaw_rate, plan.height, plan.roll, plan.pitch)
        # Foot positions and Jacobians once per tick, shared by both controllers.
        p_BF, j_v = self.kin.foot_positions_and_swing_jacobians(meas.q)
        frame = self.stance.heading_frame(body)
        fx_H = None
        theta, theta_rate = meas.pendulum
        if self.balancer is not None and np.isfinite(theta) and np.isfinite(theta_rate):
            _, pitch, yaw, _, twist_H = frame
            fx_H, self.balance_state = self.balancer.force_x(
                meas.time, meas.p_xy, yaw, twist_H[0, :2], plan.v_xy, pitch, twist_H[1, 1],
                theta, theta_rate)
        wrench = self.stance.body_wrench(body, target, fx_H, frame)
        stance_out = self.stance.distribute_forces(p_BF, wrench, plan.share_a)
        n = 3 * self.kin.m
        tau, forces, saturated = np.empty(n), np.empty((self.kin.m, 3)), np.empty(n, bool)
        joint_torques_kernel(j_v, np.asarray(plan.stance, dtype=bool), stance_out.stance.forces,
                             p_BF, np.asarray(meas.qd, dtype=float).reshape(-1, 3),
                             np.asarray(plan.p_des_B, dtype=float), *self.swing.linear_terms,
                             float(self.limit), tau, forces, saturated)
        return ControlOutput(tau, stance_out.wrench_B, forces, saturated,
                             stance_out.stance.admissible, stance_out.stance.fallback,
                             stance_out.stance.pulling & plan.stance, stance_out.wrench_scale)


_kernels_warm = False       # warm_up_kernels has run in this process


def warm_up_kernels(robot: RobotConfig, seconds: float = 0.4, period: float = 0.002) -> None:
    """Load the compiled kernels before the first real state arrives.

    numba reads a kernel from its cache on the first call, and the first call in a
    process also sets up numba itself (about 0.5 s in all): without this it happens in
    the first control tick. A throwaway planner and controller run ``seconds`` of a
    robot whose stance feet drift backward as in walking, with the foot switches
    following the plan, so double support, lift and swing (stance and swing paths) are
    all called. Nothing of it is kept. Later calls in the same process return at once
    (the kernels stay loaded).
    """
    global _kernels_warm
    if _kernels_warm:
        return
    from .gait_planner import GaitPlanner

    planner, ctl = GaitPlanner(robot), WalkingController(robot)
    p_nom = np.array(robot.nominal_foot_positions, dtype=float)
    planner.set_command(0.3, 0.0, 0.0, 0.0)
    contact = np.ones(len(p_nom), dtype=bool)
    eye, zero = np.eye(3), np.zeros(3)
    for k in range(int(round(seconds / period))):
        feet = p_nom.copy()
        feet[:, 0] -= min(0.3 * k * period, 0.04)
        q = ctl.kin.inverse(feet)
        meas = Measurement(time=k * period, q=q, qd=np.zeros_like(q),
                           height=robot.nominal_height, R_WB=eye, v_B=zero, w_B=zero,
                           contact=contact)
        plan = planner.update(meas)
        ctl.update(meas, plan)
        contact = np.asarray(plan.stance, dtype=bool)
    _kernels_warm = True
