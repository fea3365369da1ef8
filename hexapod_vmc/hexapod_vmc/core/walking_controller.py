"""The overall control scheme (thesis §3.3, Fig. 3-4): one control tick.

The stance controller on the legs the plan puts in stance, the swing controller on the
others, torque limits.

A tick is one compiled call, ``control_tick_kernel``, for plain walking and for pendulum
balancing alike. It chains the kernels of the modules that own each equation: leg
kinematics (``hexapod_common.kinematics``), the heading frame and eq. 5.1
(``stance_controller``), eq. 6.1 (``pendulum_balance``, entering as the x force), the
tripod distribution of eq. 4.13 with its flagged least-squares fallback
(``stance_distribution``), the check of its forces against the ground's limits
(``admissible_distribution``; the thesis method: the unilateral limit of
``stance_controller``), eq. 5.2 (``swing_controller``), and the joint torque maps of eq.
4.1 and 4.5 with the limit. When the tripod forces are not admissible, the tick takes two
more calls: the QP (``admissible_distribution.solve_qp``, DAQP) and
``finish_tick_kernel``. The gains and the geometry are packed once into a
:class:`TickConstants`.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import NamedTuple

import numpy as np

from hexapod_common.jit import kernel
from hexapod_common.kinematics import LegKinematics, foot_kinematics_kernel
from hexapod_common.params import validate
from hexapod_common.robot_config import RobotConfig

from .admissible_distribution import (
    EXACT,
    AdmissibleDistribution,
    DistributionParams,
    apply_solution_kernel,
    equality_solution_kernel,
    friction_use_kernel,
    ground_frame_kernel,
    reference_admissible_kernel,
    solve_qp,
)
from .body_hold import BodyHold, HoldGains, hold_kernel
from .force_distribution import DEFAULT_ADMISSIBLE_TOL, DEFAULT_MAX_CONDITION
from .gain_scaling import GainScaling, mass_ratio, scaled_balance, scaled_hold, scaled_stance
from .gait_planner import GaitPlan
from .measurement import Measurement
from .pendulum_balance import BalanceParams, PendulumBalancer, balance_force_kernel
from .posture import Posture
from .stance_controller import (
    StanceController,
    StanceGains,
    body_wrench_kernel,
    heading_frame_kernel,
    stance_forces_kernel,
)
from .stance_distribution import HexapodForceDistribution, stance_kernel
from .swing_controller import (
    SwingController,
    SwingGains,
    swing_foot_force_kernel,
    swing_force_kernel,
)


class TickConstants(NamedTuple):
    """What a control tick needs besides the state and the plan.

    Packed at start-up and on a gain change.

    Attributes:
        p_BH: (m, 3) hip positions in {B} [m]. sides: (m,) +1 left, -1 right. yaw_cs:
            (m, 2) cos and sin of each leg's mount yaw (hexapod_common.kinematics).
        thigh_length, shank_length: link lengths [m].
        body_stiffness, body_damping, body_bias: (6,) eq. 5.1 components in {H}.
        foot_stiffness, foot_damping, foot_bias: (3,) eq. 5.2 component; landing_damping
            (3,) its damper for a landing foot; leg_inertia (3,) thigh and shank masses
            [kg] and joint armature [kg*m^2]; inertia_shaping (3,) the fast swing's share
            and 1 / reference mass (swing_controller; set per tick, in place).
        tripod_rows: (2, 3) legs of tripods A and B in (lone leg, leg 2, leg 3) order.
        max_condition: condition number beyond which a tripod takes the least-squares
            fallback. admissible_tol: relative residual of an admissible wrench.
        min_foot_force: least normal force of a stance foot [N] (unilateral limit).
        torque_limit: joint torque limit [N*m].
        qp: the admissible distribution (admissible_distribution) is on; else the thesis'
            tripod solution with the unilateral scale. mu: (1 - margin) friction
            coefficient; max_foot_force [N]: the QP's bounds at full load share.
        balance: eq. 6.1 is on. balance_gains: (4,) LQR gains K.
        pendulum_length [m], max_position_error [m], max_balance_force [N]: eq. 6.1.
        k_heading [N*m/rad], max_heading_error [rad], k_path [N/m], max_path_error [m]: the
            heading hold and path spring (body_hold).
    """

    p_BH: np.ndarray
    sides: np.ndarray
    yaw_cs: np.ndarray
    thigh_length: float
    shank_length: float
    body_stiffness: np.ndarray
    body_damping: np.ndarray
    body_bias: np.ndarray
    foot_stiffness: np.ndarray
    foot_damping: np.ndarray
    foot_bias: np.ndarray
    landing_damping: np.ndarray
    leg_inertia: np.ndarray
    inertia_shaping: np.ndarray
    tripod_rows: np.ndarray
    max_condition: float
    admissible_tol: float
    min_foot_force: float
    torque_limit: float
    qp: bool
    mu: float
    max_foot_force: float
    balance: bool
    balance_gains: np.ndarray
    pendulum_length: float
    max_position_error: float
    max_balance_force: float
    k_heading: float
    max_heading_error: float
    k_path: float
    max_path_error: float


@dataclass(frozen=True)
class ControlOutput:
    """One control tick.

    Attributes:
        torques: (18,) commanded joint torques after the limit [N*m], joint order.
        wrench_B: (6,) body wrench the stance legs' forces produce in {B} [N, N*m].
        wrench_error: (6,) the eq. 5.1 wrench minus the produced one (zero when the whole
            wrench was produced).
        leg_forces_B: (6, 3) distributed force of each stance leg on the body, or the
            swing controller's foot force for a swing leg, in {B} [N].
        saturated: (18,) the joint's torque was clipped to the limit.
        admissible: the eq. 5.1 wrench was produced by the stance legs (qp method: within
            every foot's limits).
        fallback: a tripod's distribution used its least-squares fallback (singular or
            badly conditioned feet).
        pulling: (6,) a stance foot would have to pull on the ground.
        wrench_scale: thesis method: fraction of the wrench beyond weight support that
            was applied (below 1 when the full wrench would have needed a foot to pull);
            qp method: 1.
        friction_use: (6,) |f_t| / (mu' f_n) of each loaded foot (0 for the others).
        qp_solved: the thesis' forces were not admissible and the QP chose them.
        balance_state: (4,) the eq. 6.1 state [e_x, e_v, x_pend, xdot_pend] (NaN when
            not balancing).
    """

    torques: np.ndarray
    wrench_B: np.ndarray
    wrench_error: np.ndarray
    leg_forces_B: np.ndarray
    saturated: np.ndarray
    admissible: bool
    fallback: bool
    pulling: np.ndarray
    wrench_scale: float
    friction_use: np.ndarray
    qp_solved: bool
    balance_state: np.ndarray


@kernel
def joint_torques_kernel(j_v, stance, stance_forces, p_BF, q, qd, p_des_B, ground_rate_B,
                         v_B, w_B, foot_stiffness, foot_damping, foot_bias, landing_damping,
                         L1, L2, leg_inertia, inertia_shaping, limit, tau_out, leg_forces_out,
                         saturated_out):  # pragma: no cover - compiled
    """Joint torques of all legs, clipped to +-limit (joint order, 3 per leg).

    Stance leg: tau = J_st^T F = -J_v^T f (f = stance_forces[leg, :3], the leg's force on
    the body, eq. 4.5 for a point foot). Swing leg: tau = J_v^T f with f the eq. 5.2 foot
    force (eq. 4.1; its damper on the velocity relative to the ground where ground_rate_B, with
    the body twist v_B, w_B), shaped by the leg's inertia by the fast swing's share
    (swing_controller.shape_by_inertia_kernel). leg_forces_out (m, 3) receives the force used
    for each leg.
    """
    damp, gains = np.empty(3), np.empty(3)      # a swing foot's damper force and gains
    for leg in range(j_v.shape[0]):
        f = leg_forces_out[leg]
        if stance[leg]:
            for i in range(3):
                f[i] = stance_forces[leg, i]
            sign = -1.0
        else:
            swing_foot_force_kernel(j_v, qd, p_BF, p_des_B, foot_stiffness, foot_damping,
                                    foot_bias, leg, ground_rate_B[leg], landing_damping, v_B,
                                    w_B, f, damp, gains)
            swing_force_kernel(q, j_v, leg, L1, L2, leg_inertia, inertia_shaping, f, damp,
                               gains)
            sign = 1.0
        for j in range(3):
            t = sign * (j_v[leg, 0, j] * f[0] + j_v[leg, 1, j] * f[1] + j_v[leg, 2, j] * f[2])
            k = 3 * leg + j
            saturated_out[k] = abs(t) > limit
            tau_out[k] = max(-limit, min(limit, t))


@kernel
def tick_torques_kernel(c, j_v, stance, forces, p_BF, q, qd, p_des_B, ground_rate_B, v_B, w_B,
                        tau, leg_forces, saturated):  # pragma: no cover - compiled
    """Call joint_torques_kernel with the gains and the limit of the tick (c: TickConstants)."""
    joint_torques_kernel(j_v, stance, forces, p_BF, q, qd, p_des_B, ground_rate_B, v_B, w_B,
                         c.foot_stiffness, c.foot_damping, c.foot_bias, c.landing_damping,
                         c.thigh_length, c.shank_length, c.leg_inertia, c.inertia_shaping,
                         c.torque_limit, tau, leg_forces, saturated)


@kernel
def control_tick_kernel(c, q, qd, R_WB, v_B, w_B, height, p_x, p_y, time, theta, theta_rate,
                        v_x, v_y, yaw_rate, height_des, roll_des, pitch_des, stance, share_a,
                        share_in, p_des_B, ground_rate_B, balance_memory, hold_memory, p_BF, j_v,
                        wrench_B, forces,
                        residual, tau, leg_forces, saturated, balance_state, share, frame,
                        legs, friction_use):  # pragma: no cover - compiled
    """Run one walking-controller tick (module docstring).

    Returns (status, admissible, fallback, wrench_scale, n): status 0 when the joint angles
    are outside the legs' kinematics or the wrench is not finite (no torque is written); 1
    when the tick is done; 2 when the thesis' forces are not admissible under the qp
    method: then the caller solves the QP for the n feet legs[:n] (reference forces in
    ``forces``) and finishes with finish_tick_kernel.

    c: TickConstants. State: q, qd (m, 3) joint angles [rad] and rates [rad/s]; R_WB (3, 3);
    v_B, w_B (3,) body twist in {B}; height [m]; body position p_x, p_y in the world [m];
    time [s]; pendulum angle theta [rad] and rate [rad/s] (NaN without one). Plan: desired
    velocity v_x, v_y [m/s] and yaw_rate [rad/s] in {H}, height_des [m], roll_des and
    pitch_des [rad], stance (m,) roles, tripod A's load share (NaN: a gait other than the
    tripod, whose feet's shares are share_in (m,); their forces are the QP's from the
    reference ``share_k / sum(share) F``: its optimum without the inequalities when that is
    within every foot's limits, equality_solution_kernel, else status 2), p_des_B (m, 3) swing foot
    targets in {B}, ground_rate_B (m,) swing feet whose damper acts on their velocity
    relative to the ground (landing). balance_memory (4,): the eq. 6.1 set point
    (balance_force_kernel); hold_memory (5,): the heading hold's and path spring's set points
    (body_hold.hold_kernel). Outputs are written into the remaining arrays: wrench_B the
    eq. 5.1 wrench; share (m,) each foot's load share; frame (3, 3) ground normal and
    tangents in {B}; friction_use (m,).
    """
    balance_state[:] = math.nan
    friction_use[:] = 0.0
    if not foot_kinematics_kernel(c.p_BH, c.sides, c.yaw_cs, c.thigh_length, c.shank_length,
                                  q, p_BF, j_v):
        return 0, False, False, 1.0, 0
    R_HB = np.empty((3, 3))
    twist_H = np.empty((2, 3))
    roll, pitch, yaw = heading_frame_kernel(R_WB, v_B, w_B, R_HB, twist_H)
    fx_H = math.nan
    if c.balance and math.isfinite(theta) and math.isfinite(theta_rate):
        fx_H = balance_force_kernel(c.balance_gains, c.pendulum_length, c.max_position_error,
                                    c.max_balance_force, balance_memory, time, p_x, p_y, yaw,
                                    twist_H[0, 0], twist_H[0, 1], v_x, v_y, pitch,
                                    twist_H[1, 1], theta, theta_rate, balance_state)
    hold = np.empty(3)
    hold_kernel(c.k_heading, c.max_heading_error, c.k_path, c.max_path_error, hold_memory, time,
                p_x, p_y, yaw, v_x, v_y, yaw_rate, math.isnan(fx_H), hold)
    body_wrench_kernel(height, roll, pitch, twist_H, height_des, roll_des, pitch_des, v_x, v_y,
                       yaw_rate, c.body_stiffness, c.body_damping, c.body_bias, hold, fx_H, R_HB,
                       wrench_B)
    for i in range(6):
        if not math.isfinite(wrench_B[i]):
            return 0, False, False, 1.0, 0
    ground_frame_kernel(R_WB, frame)
    n = 0
    consistent = True
    if math.isnan(share_a):
        # Any gait: each foot's own share; the reference forces share the wrench's force
        # by the shares (the QP adds the moments).
        forces[:] = 0.0
        residual[:] = 0.0
        total = 0.0
        for leg in range(stance.shape[0]):
            share[leg] = share_in[leg] if stance[leg] else 0.0
            if share[leg] > 0.0:
                legs[n] = leg
                n += 1
                total += share[leg]
        for k in range(n):
            for i in range(3):
                forces[legs[k], i] = share[legs[k]] / total * wrench_B[i]
        if n == 0:
            tick_torques_kernel(c, j_v, stance, forces, p_BF, q, qd, p_des_B, ground_rate_B,
                                v_B, w_B, tau, leg_forces, saturated)
            return 1, False, False, 1.0, 0
        if not c.qp:            # the last resort after a failed QP solve (never seen)
            friction_use_kernel(forces, legs, n, frame, c.mu, friction_use)
            tick_torques_kernel(c, j_v, stance, forces, p_BF, q, qd, p_des_B, ground_rate_B,
                                v_B, w_B, tau, leg_forces, saturated)
            return 1, False, True, 1.0, n
        # The QP's optimum where no foot limit is active (most ticks): no solve needed.
        solved = np.empty_like(forces)
        if equality_solution_kernel(p_BF, legs, n, share, forces, wrench_B, solved) and (
                reference_admissible_kernel(solved, legs, n, share, frame,
                                            max(c.min_foot_force, 0.0), c.max_foot_force,
                                            c.mu, 1e-9)):
            forces[:, :] = solved
            for i in range(6):
                residual[i] = wrench_B[i]
                for k in range(n):
                    residual[i] -= forces[legs[k], i]
            friction_use_kernel(forces, legs, n, frame, c.mu, friction_use)
            tick_torques_kernel(c, j_v, stance, forces, p_BF, q, qd, p_des_B, ground_rate_B,
                                v_B, w_B, tau, leg_forces, saturated)
            return 1, True, False, 1.0, n
        return 2, False, False, 1.0, n
    for t in range(2):
        s = share_a if t == 0 else 1.0 - share_a
        for k in range(3):
            leg = c.tripod_rows[t, k]
            share[leg] = s if stance[leg] else 0.0
            consistent = consistent and (stance[leg] or s <= 0.0)
            if share[leg] > 0.0:
                legs[n] = leg
                n += 1
    if not c.qp:
        commanded = wrench_B.copy()
        admissible, fallback, scale = stance_forces_kernel(
            p_BF, c.tripod_rows, wrench_B, share_a, c.max_condition, c.admissible_tol,
            c.min_foot_force, forces, residual)
        wrench_B[:] = commanded
        friction_use_kernel(forces, legs, n, frame, c.mu, friction_use)
        tick_torques_kernel(c, j_v, stance, forces, p_BF, q, qd, p_des_B, ground_rate_B, v_B,
                            w_B, tau, leg_forces, saturated)
        return 1, admissible, fallback, scale, n
    forces[:] = 0.0
    residual[:] = 0.0
    _, admissible, fallback = stance_kernel(p_BF, c.tripod_rows, wrench_B, share_a,
                                            c.max_condition, c.admissible_tol, forces, residual)
    if n == 0:                  # no foot carries load: nothing to distribute
        forces[:] = 0.0
        tick_torques_kernel(c, j_v, stance, forces, p_BF, q, qd, p_des_B, ground_rate_B, v_B,
                            w_B, tau, leg_forces, saturated)
        return 1, False, fallback, 1.0, 0
    if not (consistent and admissible and not fallback and reference_admissible_kernel(
            forces, legs, n, share, frame, max(c.min_foot_force, 0.0), c.max_foot_force, c.mu,
            1e-9)):
        return 2, False, fallback, 1.0, n
    friction_use_kernel(forces, legs, n, frame, c.mu, friction_use)
    tick_torques_kernel(c, j_v, stance, forces, p_BF, q, qd, p_des_B, ground_rate_B, v_B, w_B,
                        tau, leg_forces, saturated)
    return 1, True, False, 1.0, n


@kernel
def finish_tick_kernel(c, x, legs, n, p_BF, frame, share, wrench_B, stance, j_v, q, qd, p_des_B,
                       ground_rate_B, v_B, w_B, forces, residual, friction_use, tau, leg_forces,
                       saturated):  # pragma: no cover - compiled
    """Finish a tick whose forces came from the QP (x (3n,) the stacked foot forces).

    Returns whether the forces are finite and within every foot's limits (apply_solution_kernel);
    when not, nothing else is written.
    """
    if not apply_solution_kernel(x, legs, n, p_BF, frame, share, wrench_B,
                                 max(c.min_foot_force, 0.0), c.max_foot_force, c.mu, 1e-6,
                                 forces, residual, friction_use):
        return False
    tick_torques_kernel(c, j_v, stance, forces, p_BF, q, qd, p_des_B, ground_rate_B, v_B, w_B,
                        tau, leg_forces, saturated)
    return True


@kernel
def produced_wrench_kernel(forces, legs, n, wrench, produced, error):  # pragma: no cover
    """Sum the wrench of the feet legs[:n] (rows of forces) into produced; error = wrench - it."""
    for i in range(6):
        acc = 0.0
        for k in range(n):
            acc += forces[legs[k], i]
        produced[i] = acc
        error[i] = wrench[i] - acc


class WalkingController:
    """Stance and swing controllers per the gait plan, one compiled call a tick.

    Under the qp method a tick whose thesis forces are not admissible takes two more
    calls: the DAQP solve and finish_tick_kernel.

    Args:
        robot: the robot description.
        stance_gains, swing_gains: eq. 5.1 and eq. 5.2 gains (defaults when None).
        balance: pendulum balancing (eq. 6.1) when given and enabled.
        distribution: how the stance forces are chosen (defaults when None).
        hold: heading hold and path spring gains (body_hold; defaults when None).
    """

    def __init__(self, robot: RobotConfig, stance_gains: StanceGains | None = None,
                 swing_gains: SwingGains | None = None,
                 balance: BalanceParams | None = None,
                 distribution: DistributionParams | None = None,
                 hold: HoldGains | None = None,
                 scaling: GainScaling | None = None) -> None:
        self.robot = robot
        #: The robot's total mass over the thesis hexapod's, by which the stance and hold
        #: gains scale (core/gain_scaling.py); 1 when scaling is off.
        self.mass_ratio = mass_ratio(robot) if (scaling or GainScaling()).enabled else 1.0
        self.kin = LegKinematics.from_config(robot)
        #: The thesis' tripod distribution (eq. 4.13) where the robot has its tripods;
        #: otherwise (None) the two leg groups' shares go to the general distribution.
        self.distribution = (HexapodForceDistribution(robot.sides, robot.tripod_indices("A"),
                                                      robot.tripod_indices("B"))
                             if robot.thesis_tripods else None)
        balancing = balance is not None and balance.enabled
        try:
            self.stance = StanceController(scaled_stance(stance_gains or StanceGains(),
                                                         self.mass_ratio))
            self.hold = BodyHold(scaled_hold(hold or HoldGains(), self.mass_ratio))
            if balancing:
                balance = scaled_balance(balance, self.mass_ratio)
                validate(balance)
        except ValueError as err:
            if self.mass_ratio == 1.0:
                raise
            raise ValueError(f"{err}: the gain as given times this robot's mass over the "
                             f"thesis hexapod's, {self.mass_ratio:.4g} (scaling.enabled "
                             "false takes the gains as given)") from None
        self.swing = SwingController(swing_gains)
        self.balancer = PendulumBalancer(balance) if balancing else None
        self.admissible = AdmissibleDistribution(distribution,
                                                 self.stance.gains.min_foot_force,
                                                 self.kin.m)
        m = self.kin.m
        self._share, self._frame = np.zeros(m), np.zeros((3, 3))
        self._legs, self._use = np.zeros(m, dtype=np.int64), np.zeros(m)
        self._pack()

    def set_gains(self, stance_gains: StanceGains, swing_gains: SwingGains,
                  hold: HoldGains | None = None) -> None:
        """Take new gains, given as at construction (the stance and hold ones scaled here)."""
        self.stance.set_gains(scaled_stance(stance_gains, self.mass_ratio))
        self.swing.set_gains(swing_gains)
        if hold is not None:
            self.hold.set_gains(scaled_hold(hold, self.mass_ratio))
        self.admissible.f_min = max(0.0, float(stance_gains.min_foot_force))
        self._pack()

    def reset(self) -> None:
        """Forget the state kept between ticks (the set points of eq. 6.1 and body_hold)."""
        self.hold.reset()
        if self.balancer is not None:
            self.balancer.reset()

    def _pack(self) -> None:
        b = self.balancer
        bp = b.params if b is not None else BalanceParams()
        dp = self.admissible.params
        self.constants = TickConstants(
            self.kin.p_BH, self.kin.sides, self.kin.yaw_cs, float(self.kin.L1),
            float(self.kin.L2),
            *self.stance.linear_terms, *self.swing.linear_terms, self.swing.landing_damping,
            np.array([self.robot.thigh_mass, self.robot.shank_mass, self.robot.joint_armature],
                     dtype=float), self.swing.shaping,
            *self._tripod_terms(), float(self.stance.gains.min_foot_force),
            float(self.robot.torque_limit), dp.method == "qp", float(dp.mu),
            float(dp.max_foot_force), b is not None,
            b.K if b is not None else np.zeros(4), float(bp.pendulum_length),
            float(bp.max_position_error), float(bp.max_force), *self.hold.terms())
        #: The same with the thesis method: the last resort when a QP solve fails.
        self._thesis_constants = self.constants._replace(qp=False)
        self._memory = b.memory if b is not None else np.zeros(4)

    def _tripod_terms(self) -> tuple:
        """(tripod_rows, max_condition, tol) of the tripod distribution (inert without)."""
        d = self.distribution
        if d is None:
            return (np.zeros((2, 3), dtype=np.int64), DEFAULT_MAX_CONDITION,
                    DEFAULT_ADMISSIBLE_TOL)
        return d.tripod_rows, float(d.max_condition), float(d.tol)

    def _share_in(self, plan: GaitPlan) -> np.ndarray:
        """Return the plan's per-foot load shares.

        A plan without them (an old GaitCommand) has the tripods' share_a: zeros for the
        thesis' tripods (the kernel uses share_a), else share_a and 1 - share_a per group.
        """
        if plan.share is None:
            share = np.zeros(self.kin.m)
            if self.distribution is None and math.isfinite(plan.share_a):
                share[list(self.robot.tripod_indices("A"))] = plan.share_a
                share[list(self.robot.tripod_indices("B"))] = 1.0 - plan.share_a
            return share
        return np.asarray(plan.share, dtype=float)

    def update(self, meas: Measurement, plan: GaitPlan) -> ControlOutput:
        """One control tick.

        Joint angles the legs cannot have, or a non-finite wrench, give NaN torques (the node sends
        none; the simulator's watchdog takes over). A plan of a sitting robot (core/posture.py)
        relaxes the legs: zero torques, and the heading hold and path spring start afresh
        when it stands.
        """
        m = self.kin.m
        if plan.posture == Posture.SITTING:
            self.hold.reset()
            zeros = np.zeros(m)
            return ControlOutput(np.zeros(3 * m), np.zeros(6), np.zeros(6), np.zeros((m, 3)),
                                 np.zeros(3 * m, bool), True, False, np.zeros(m, bool), 1.0,
                                 zeros, False, np.full(4, np.nan))
        p_BF, j_v = np.empty((m, 3)), np.empty((m, 3, 3))
        wrench, forces, residual = np.empty(6), np.empty((m, 6)), np.empty(6)
        tau, leg_forces, saturated = np.empty(3 * m), np.empty((m, 3)), np.empty(3 * m, bool)
        balance_state = np.empty(4)
        stance = np.asarray(plan.stance, dtype=bool)
        ground = (np.zeros(m, bool) if plan.landing is None
                  else np.asarray(plan.landing, dtype=bool) & ~stance)
        # The swing gains for the desired speed (in the constants, in place).
        self.swing.set_shares(plan.fast_share, plan.careful_share)
        theta, theta_rate = meas.pendulum
        args = (np.asarray(meas.q, dtype=float).reshape(-1, 3),
                np.asarray(meas.qd, dtype=float).reshape(-1, 3),
                np.asarray(meas.R_WB, dtype=float), np.asarray(meas.v_B, dtype=float),
                np.asarray(meas.w_B, dtype=float), float(meas.height), float(meas.p_xy[0]),
                float(meas.p_xy[1]), float(meas.time), float(theta), float(theta_rate),
                float(plan.v_xy[0]), float(plan.v_xy[1]), float(plan.yaw_rate),
                float(plan.height), float(plan.roll), float(plan.pitch), stance,
                float(plan.share_a) if self.distribution is not None else math.nan,
                self._share_in(plan),
                self.swing.led_targets(np.asarray(plan.p_des_B, dtype=float),
                                       plan.target_rate_B), ground,
                self._memory, self.hold.memory, p_BF, j_v, wrench, forces, residual, tau,
                leg_forces, saturated, balance_state, self._share, self._frame, self._legs,
                self._use)
        status, admissible, fallback, scale, n = control_tick_kernel(self.constants, *args)
        solved = False
        if status == 2:
            d = self.admissible
            x, mode = solve_qp(d.workspace, p_BF, self._legs, n, self._share, forces, wrench,
                                self._frame, d.f_min, d.params.max_foot_force, d.params.mu)
            solved = finish_tick_kernel(self.constants, x, self._legs, n, p_BF, self._frame,
                                        self._share, wrench, stance, j_v, args[0], args[1],
                                        args[20], ground, args[3], args[4], forces, residual,
                                        self._use, tau, leg_forces, saturated)
            admissible = mode == EXACT and solved
            if not solved:          # never seen: the thesis' forces with the unilateral scale
                status, admissible, fallback, scale, n = control_tick_kernel(
                    self._thesis_constants, *args)
        if status == 0:
            nan = np.full(3 * m, np.nan)
            return ControlOutput(nan, np.full(6, np.nan), np.full(6, np.nan),
                                 np.full((m, 3), np.nan), np.zeros(3 * m, bool), False, False,
                                 np.zeros(m, bool), 0.0, np.zeros(m), False, balance_state)
        produced, error = np.empty(6), np.empty(6)
        produced_wrench_kernel(forces, self._legs, n, wrench, produced, error)
        return ControlOutput(tau, produced, error, leg_forces, saturated,
                             admissible, fallback, (forces[:, 2] < 0.0) & stance, scale,
                             self._use.copy(), solved, balance_state)


_kernels_warm: set[str] = set()     # the parts warm_up_kernels has loaded in this process


def warm_up_kernels(robot: RobotConfig, seconds: float = 0.4, period: float = 0.002,
                    controller: bool = True) -> None:
    """Load the compiled kernels before the first real state arrives.

    numba reads a kernel from its cache on the first call, and the first call in a
    process also sets up numba itself (about 0.5 s in all): without this it happens in
    the first control tick. Throwaway planners (the tripod, then ripple: the gait engine)
    and a controller run ``seconds`` each of a robot whose stance feet drift backward as in
    walking, with the foot switches following the plan, so double support, lift and swing
    (stance and swing paths, the QP, per-foot shares) are all called, then one tick of the
    thesis method; the one compiled tick serves pendulum balancing too
    (same argument types). Nothing of it is kept. With ``controller`` False only the
    planners run (the gait planner node: it never calls the controller, whose kernels then
    stay unloaded). Later calls in the same process return at once for what is loaded.
    """
    want = {"planner", "controller"} if controller else {"planner"}
    if want <= _kernels_warm:
        return
    from .gait_planner import GaitParams, GaitPlanner

    if tuple(robot.leg_names) != RobotConfig().leg_names:
        # The kernels are compiled per argument type, not per robot: a robot whose legs
        # the shipped gaits do not name warms them up on the thesis robot.
        robot = RobotConfig()
    ctl = WalkingController(robot) if controller else None
    kin = LegKinematics.from_config(robot)
    p_nom = np.array(robot.nominal_foot_positions, dtype=float)
    eye, zero = np.eye(3), np.zeros(3)
    # The tripod (the state machine), then a gait of the gait engine (its kernels and the
    # controller's per-foot shares).
    for planner in (GaitPlanner(robot), GaitPlanner(robot, GaitParams(gait="ripple"))):
        planner.set_command(0.3, 0.0, 0.0, 0.0)
        contact = np.ones(len(p_nom), dtype=bool)
        for k in range(int(round(seconds / period))):
            feet = p_nom.copy()
            feet[:, 0] -= min(0.3 * k * period, 0.04)
            q = kin.inverse(feet)
            meas = Measurement(time=k * period, q=q, qd=np.zeros_like(q),
                               height=robot.nominal_height, R_WB=eye, v_B=zero, w_B=zero,
                               contact=contact)
            plan = planner.update(meas)
            if ctl is not None:
                ctl.update(meas, plan)
            contact = np.asarray(plan.stance, dtype=bool)
    planner.machine.share_a(0.0)        # a switch from the tripod calls it (gait_planner)
    if ctl is not None:
        ctl.constants = ctl._thesis_constants       # the thesis method's path of the tick
        ctl.update(meas, plan)
    _kernels_warm.update(want)
