"""Swing controller (thesis §3.1, eq. 5.2, eq. 4.1): foot spring-dampers through J_v^T.

Swing controller (thesis §3.1, eq. 5.2, eq. 4.1): a virtual spring-damper from each swing foot to
its desired position, mapped to joint torques by the swing Jacobian transpose, tau = J_v^T f.
Positions and velocities are of the foot relative to the body, in the body frame {B}.

Fast swing (not in the thesis): by the plan's fast share s (GaitPlan.fast_share: the gait
planner's fade between its ``careful_landing_start`` and ``careful_landing_end`` of desired
body speed, walking not sideways, below ``sideways_landing_start`` across the heading and
faded out by ``sideways_landing_end``; fast_swing_share), the foot component's gains move
from the thesis' k_leg, b_leg (and the landing dampers) to ``fast_*`` ones, and the foot
force is shaped by the leg's inertia: f' = (1 - s) f + s Lambda f / reference_mass, s the
fast share and Lambda = (J_v M^-1 J_v^T)^-1 the foot's operational-space inertia in {B}
(M the leg's joint-space inertia, foot_inertia_kernel). So the spring-damper acts as it
would on a point foot of ``reference_mass`` in every direction: a vertical force does not
push the foot sideways. At top speed a swing lasts about 0.1 s, and the thesis' 300 N/m
spring on a leg of 0.03-0.17 kg of effective mass (by direction) lags it by 20-30 ms.

Damper limit (not in the thesis; ``damper_min_time``): along each principal direction of
a free swing foot's inertia the damper is held to that direction's mass over
damper_min_time, so it stays stable with the loop's delay (swing_force_kernel). The
landing damper is not limited.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from hexapod_common.jit import kernel
from hexapod_common.params import param, validate

from .virtual_components import foot_components


@kernel
def careful_landing(speed: float, start: float, end: float) -> float:  # pragma: no cover
    """Share of the careful landing at a speed [m/s]: 1 up to start, 0 from end, linear between.

    The gait planner's swing path and careful landing and this module's landing damper
    fade with it (compiled: the tripod's tick calls it too).
    """
    if speed <= start:
        return 1.0
    if speed >= end:
        return 0.0
    return (end - speed) / (end - start)


def fast_share(speed: float, start: float, end: float) -> float:
    """Share of the fast swing at a desired body speed [m/s]: 1 - careful_landing(...)."""
    return 1.0 - careful_landing(speed, start, end)


def fast_swing_share(speed: float, v_y: float, start: float, end: float,
                     sideways_start: float, sideways_end: float) -> float:
    """Return the fast swing's share for a desired speed and its part v_y across the heading.

    fast_share of the speed times careful_landing of |v_y| (the fast swing fades out
    walking sideways; [m/s]): the one rule of the gait planner and of this controller.
    """
    return (fast_share(speed, start, end)
            * careful_landing(abs(v_y), sideways_start, sideways_end))


@dataclass(frozen=True)
class SwingGains:
    """Foot virtual components of eq. 5.2 (and the fast swing's, module docstring)."""

    k_leg: float = param(300.0, "N/m", 0.0, 1e5, doc="swing foot spring k_leg")
    b_leg: float = param(6.0, "N*s/m", 0.0, 1e4, doc="swing foot damper b_leg")
    b_land: float = param(2.0, "N*s/m", 0.0, 1e4,
                          doc="damper of a landing swing foot, on its velocity over the ground")
    b_land_xy: float = param(10.0, "N*s/m", 0.0, 1e4,
                             doc="the same damper along x and y in the careful landing; it "
                                 "fades to b_land with the plan's careful share (the gait "
                                 "planner's careful_landing_*)")
    fast_k_leg: float = param(700.0, "N/m", 0.0, 1e5,
                              doc="swing foot spring in the fast swing (the plan's fast share 1)")
    fast_b_leg: float = param(7.5, "N*s/m", 0.0, 1e4,
                              doc="swing foot damper in the fast swing")
    fast_b_land: float = param(10.0, "N*s/m", 0.0, 1e4,
                               doc="landing damper along z in the fast swing")
    fast_b_land_xy: float = param(25.0, "N*s/m", 0.0, 1e4,
                                  doc="landing damper along x and y in the fast swing")
    damper_min_time: float = param(0.0064, "s", 0.0, 0.1,
                                   doc="least time constant lambda / b of a swing foot's "
                                       "damper along each principal direction of the "
                                       "foot's inertia lambda, stronger dampers limited "
                                       "to it (0.0064: the damper stable at 500 Hz with "
                                       "4 ms of actuator delay, at 0.7 of the bound); 0: "
                                       "no limit")
    reference_mass: float = param(0.08, "kg", 0.0, 10.0,
                                  doc="the fast swing's force is the leg's foot inertia times "
                                      "the eq. 5.2 force over this mass; 0: no inertia "
                                      "shaping")


@kernel
def swing_foot_force_kernel(j_v, qd, p_BF, p_des_B, stiffness, damping, bias, leg, ground,
                            landing_damping, v_B, w_B, f_out, damp_out,
                            b_out):  # pragma: no cover - compiled
    """Evaluate eq. 5.2 at one swing foot.

    Eq. 5.2 at foot ``leg``: the foot component (stiffness, damping, bias per axis, desired rate 0)
    at the foot velocity pdot = J_v qd, into f_out (3,) [N] in {B}. With ``ground`` (a landing
    foot) the damper is ``landing_damping`` (3,) and acts on the foot's velocity relative to the
    ground instead, pdot + v_B + w_B x p (body twist v_B, w_B in {B}), so the foot comes to rest
    over it. The spring and bias go to f_out, the damper's force to damp_out (3,) [N] and its
    gains per axis to b_out (3,) [N*s/m], zero for a landing foot (swing_force_kernel shapes
    the force and limits the free swing's damper).

    j_v (m, 3, 3), qd (m, 3), p_BF and p_des_B (m, 3): all legs' Jacobians, joint rates,
    foot positions and targets.
    """
    px, py, pz = p_BF[leg, 0], p_BF[leg, 1], p_BF[leg, 2]
    carried = (w_B[1] * pz - w_B[2] * py, w_B[2] * px - w_B[0] * pz, w_B[0] * py - w_B[1] * px)
    for i in range(3):
        pdot = 0.0
        for j in range(3):
            pdot += j_v[leg, i, j] * qd[leg, j]
        b = damping[i]
        if ground:
            pdot += v_B[i] + carried[i]
            b = landing_damping[i]
        f_out[i] = stiffness[i] * (p_des_B[leg, i] - p_BF[leg, i]) + bias[i]
        damp_out[i] = -b * pdot
        b_out[i] = 0.0 if ground else b


@kernel
def foot_inertia_kernel(b, k, j_v, leg, L1, L2, m1, m2, armature, lam):  # pragma: no cover
    """Write the operational-space inertia Lambda (3, 3) [kg] of foot ``leg`` in {B} to lam.

    Returns the determinant of J_v M^-1 J_v^T.

    Lambda = (J_v M^-1 J_v^T)^-1 with the leg's joint-space inertia M for hip_x angle b and
    knee angle k [rad] (fixed body): thigh and shank uniform rods of masses m1, m2 [kg] and
    lengths L1, L2 [m], and ``armature`` [kg*m^2] on every joint. The leg moves in the
    vertical plane through the hip_z axis, so M is block diagonal: hip_z's inertia about the
    vertical, and the two-link arm's 2x2 block for hip_x and the knee.
    """
    cb, cbk, ck = math.cos(b), math.cos(b + k), math.cos(k)
    c1, c2 = 0.5 * L1, 0.5 * L2
    i1, i2 = m1 * L1 * L1 / 12.0, m2 * L2 * L2 / 12.0
    yaw = (armature + m1 * (c1 * cb) ** 2 + i1 * cb * cb + m2 * (L1 * cb + c2 * cbk) ** 2
           + i2 * cbk * cbk)
    mbb = armature + i1 + m1 * c1 * c1 + i2 + m2 * (L1 * L1 + c2 * c2 + 2.0 * L1 * c2 * ck)
    mbk = i2 + m2 * (c2 * c2 + L1 * c2 * ck)
    mkk = armature + i2 + m2 * c2 * c2
    det = mbb * mkk - mbk * mbk
    minv = np.zeros((3, 3))
    minv[0, 0] = 1.0 / yaw
    minv[1, 1], minv[1, 2] = mkk / det, -mbk / det
    minv[2, 1], minv[2, 2] = -mbk / det, mbb / det
    a = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            acc = 0.0
            for i in range(3):
                for j in range(3):
                    acc += j_v[leg, r, i] * minv[i, j] * j_v[leg, c, j]
            a[r, c] = acc
    c00 = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
    c01 = a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]
    c02 = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
    det_a = a[0, 0] * c00 + a[0, 1] * c01 + a[0, 2] * c02
    lam[0, 0], lam[1, 0], lam[2, 0] = c00 / det_a, c01 / det_a, c02 / det_a
    lam[0, 1] = (a[0, 2] * a[2, 1] - a[0, 1] * a[2, 2]) / det_a
    lam[1, 1] = (a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0]) / det_a
    lam[2, 1] = (a[0, 1] * a[2, 0] - a[0, 0] * a[2, 1]) / det_a
    lam[0, 2] = (a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]) / det_a
    lam[1, 2] = (a[0, 2] * a[1, 0] - a[0, 0] * a[1, 2]) / det_a
    lam[2, 2] = (a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]) / det_a
    return det_a


@kernel
def _shape_kernel(lam, shaping, f):  # pragma: no cover - compiled
    """(1 - s) f + s Lambda f / m_ref in place (lam: Lambda (3, 3); shaping: s, 1 / m_ref)."""
    s = shaping[0]
    g0, g1, g2 = f[0], f[1], f[2]
    for i in range(3):
        shaped = (lam[i, 0] * g0 + lam[i, 1] * g1 + lam[i, 2] * g2) * shaping[1]
        f[i] = (1.0 - s) * f[i] + s * shaped


@kernel
def _leg_inertia_kernel(q, j_v, leg, L1, L2, inertia, lam):  # pragma: no cover - compiled
    """Lambda of foot ``leg`` into lam; False for a singular leg (|det| below 1e-12)."""
    det = foot_inertia_kernel(q[leg, 1], q[leg, 2], j_v, leg, L1, L2, inertia[0], inertia[1],
                              inertia[2], lam)
    return abs(det) > 1e-12 and math.isfinite(det)


@kernel
def shape_by_inertia_kernel(q, j_v, leg, L1, L2, inertia, shaping, f):  # pragma: no cover
    """Shape a swing foot force by the leg inertia in place: (1 - s) f + s Lambda f / m_ref.

    inertia (3,): thigh and shank masses [kg], joint armature [kg*m^2]; shaping: the share
    s and 1 / m_ref [1/kg] (and swing_force_kernel's min_time, unused here). A singular leg
    (|det| of J M^-1 J^T below 1e-12) keeps f.
    """
    if shaping[0] <= 0.0:
        return
    lam = np.empty((3, 3))
    if _leg_inertia_kernel(q, j_v, leg, L1, L2, inertia, lam):
        _shape_kernel(lam, shaping, f)


@kernel
def swing_force_kernel(q, j_v, leg, L1, L2, inertia, shaping, f, damp,
                       b):  # pragma: no cover - compiled
    """Write the swing foot force f + damp (3,) [N] in {B} to f: shaped, its damper limited.

    f: the eq. 5.2 spring and bias; damp: its damper's force, of gains b (3,) per axis
    (swing_foot_force_kernel; b is zero for a landing foot, whose damper is not limited).
    Both are shaped by the leg's inertia by the fast swing's share (shape_by_inertia_kernel;
    shaping (3,): the share s, 1 / m_ref [1/kg] and min_time, SwingGains.damper_min_time
    [s]). With min_time > 0, along each principal direction e_i of the foot's inertia Lambda
    (mass lambda_i [kg]) the damper's gain d_i = (sum_j b_j e_ij^2) ((1 - s) + s lambda_i /
    m_ref) is held to lambda_i / min_time: the damper's force along e_i is scaled by
    min(1, lambda_i / (min_time d_i)). A discrete damper on a mass m with d periods T of
    delay from the state to the force is stable only while b T / m < 2 sin(pi / (2 (2 d +
    1))) (1, 0.62, 0.45 for d = 1, 2, 3), so a min_time of T over a margin times that bound
    keeps that damper stable along every direction of the foot's inertia, whatever the
    speed and the gait (test_swing_controller, on MuJoCo's leg). A singular leg keeps
    f + damp unshaped and unlimited.
    """
    s, min_time = shaping[0], shaping[2]
    lam = np.empty((3, 3))
    if (s > 0.0 or min_time > 0.0) and _leg_inertia_kernel(q, j_v, leg, L1, L2, inertia, lam):
        if s > 0.0:
            _shape_kernel(lam, shaping, f)
            _shape_kernel(lam, shaping, damp)
        if min_time > 0.0:
            masses, axes = np.linalg.eigh(0.5 * (lam + lam.T))
            limited = np.zeros(3)
            for k in range(3):
                gain, along = 0.0, 0.0
                for j in range(3):
                    gain += b[j] * axes[j, k] * axes[j, k]
                    along += axes[j, k] * damp[j]
                gain *= (1.0 - s) + s * masses[k] * shaping[1]
                scale = 1.0
                if masses[k] < min_time * gain:
                    scale = masses[k] / (min_time * gain)
                for j in range(3):
                    limited[j] += scale * along * axes[j, k]
            damp[:] = limited
    for i in range(3):
        f[i] += damp[i]


class SwingController:
    """The swing feet's virtual components of eq. 5.2.

    In the form the control tick evaluates (swing_foot_force_kernel).
    """

    def __init__(self, gains: SwingGains | None = None) -> None:
        self.set_gains(gains or SwingGains())

    def set_gains(self, gains: SwingGains) -> None:
        validate(gains)
        self.gains = gains
        self._shares_of: tuple | None = None     # the shares the gains were last set for
        self.component = foot_components(gains.k_leg, gains.b_leg)
        #: (stiffness, damping, bias), each (3,), of the eq. 5.2 component; set for the
        #: tick's plan by set_shares (in place: the control tick reads them).
        self.linear_terms = self.component.linear_terms()
        #: (3,) damping of a landing foot (on its velocity over the ground).
        self.landing_damping = np.full(3, float(gains.b_land))
        #: (3,) the fast share s and 1 / reference_mass of the inertia shaping, and the
        #: damper's least time constant (damper_min_time; swing_force_kernel).
        self.shaping = np.zeros(3)
        self.shaping[2] = float(gains.damper_min_time)
        #: (3,) b / k per axis of the shares' gains [s] (0 for a spring of 0): led_targets.
        self.lead = np.zeros(3)
        self.set_shares(0.0, 1.0)

    def set_shares(self, fast: float, careful: float) -> None:
        """Set the gains for a plan's fast swing and careful landing shares, in place.

        ``fast``: the fast share s (GaitPlan.fast_share); ``careful``: the careful landing's
        (GaitPlan.careful_share). With s = 0: the thesis' k_leg, b_leg, and the landing
        damper b_land along z and, along x and y, b_land_xy faded to b_land as the careful
        share falls to 0. The fast_* gains and the inertia shaping by s.
        """
        key = (float(fast), float(careful))
        if key == self._shares_of:
            return                      # set for these shares already (walking steadily)
        self._shares_of = key
        g = self.gains
        s = float(fast)
        walking_xy = g.b_land + float(careful) * (g.b_land_xy - g.b_land)
        stiffness, damping, _ = self.linear_terms
        stiffness[:] = (1.0 - s) * g.k_leg + s * g.fast_k_leg
        damping[:] = (1.0 - s) * g.b_leg + s * g.fast_b_leg
        self.lead[:] = 0.0
        np.divide(damping, stiffness, out=self.lead, where=stiffness > 0.0)
        self.landing_damping[:2] = (1.0 - s) * walking_xy + s * g.fast_b_land_xy
        self.landing_damping[2] = (1.0 - s) * g.b_land + s * g.fast_b_land
        if g.reference_mass > 0.0:
            self.shaping[0], self.shaping[1] = s, 1.0 / g.reference_mass
        else:
            self.shaping[:2] = 0.0

    def led_targets(self, p_des_B: np.ndarray, rate_B: np.ndarray | None) -> np.ndarray:
        """Return the swing targets (m, 3) [m] in {B} led by their velocities rate_B [m/s].

        p_des + (b / k) v_des per axis (``lead``), with the foot component's spring k and
        damper b of the shares last set (set_shares, which computes it): then eq. 5.2's
        k (p_des' - p) - b v is k (p_des - p) + b (v_des - v), the spring-damper of a moving
        set point, and the foot does not lag a moving target by the damper's b v / k. It
        holds for any gains (the planner, which cannot see them, sends the velocity:
        GaitPlan.target_rate_B). With rate_B None, or a spring of 0, the targets as they
        are.
        """
        if rate_B is None:
            return p_des_B
        return p_des_B + self.lead * np.asarray(rate_B, dtype=float)
