"""The overall control scheme (thesis §3.3, Fig. 3-4) for one tick: the stance controller
on the legs the plan puts in stance, the swing controller on the others, torque limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .gait_planner import GaitPlan, Measurement
from .jit import kernel
from .kinematics import LegKinematics
from .pendulum_balance import BalanceParams, PendulumBalancer
from .robot_config import RobotConfig
from .stance_controller import BodyState, BodyTarget, StanceController, StanceGains
from .stance_distribution import HexapodForceDistribution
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


def warm_up_kernels(robot: RobotConfig, seconds: float = 0.4, period: float = 0.002) -> None:
    """Load the compiled kernels before the first real state arrives.

    numba reads a kernel from its cache on the first call, and the first call in a
    process also sets up numba itself (about 0.5 s in all): without this it happens in
    the first control tick. A throwaway planner and controller run ``seconds`` of a
    robot whose stance feet drift backward as in walking, with the foot switches
    following the plan, so double support, lift and swing (stance and swing paths) are
    all called. Nothing of it is kept.
    """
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
