"""Swing controller (thesis §3.1, eq. 5.2, eq. 4.1): foot spring-dampers through J_v^T.

Swing controller (thesis §3.1, eq. 5.2, eq. 4.1): a virtual spring-damper from each swing foot to
its desired position, mapped to joint torques by the swing Jacobian transpose, tau = J_v^T f.
Positions and velocities are of the foot relative to the body, in the body frame {B}.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexapod_common.jit import kernel
from hexapod_common.params import param, validate

from .virtual_components import foot_components


def careful_landing(speed: float, start: float, end: float) -> float:
    """Share of the careful landing at a speed [m/s]: 1 up to start, 0 from end, linear between.

    The gait planner's swing path and careful landing and this module's landing damper
    fade with it.
    """
    if speed <= start:
        return 1.0
    if speed >= end:
        return 0.0
    return (end - speed) / (end - start)


@dataclass(frozen=True)
class SwingGains:
    """Foot virtual components of eq. 5.2."""

    k_leg: float = param(300.0, "N/m", 0.0, 1e5, doc="swing foot spring k_leg")
    b_leg: float = param(6.0, "N*s/m", 0.0, 1e4, doc="swing foot damper b_leg")
    b_land: float = param(2.0, "N*s/m", 0.0, 1e4,
                          doc="damper of a landing swing foot, on its velocity over the ground")
    b_land_xy: float = param(10.0, "N*s/m", 0.0, 1e4,
                             doc="the same damper along x and y when walking at most "
                                 "careful_landing_start; it fades to b_land at "
                                 "careful_landing_end")
    careful_landing_start: float = param(0.5, "m/s", 0.0, 3.0,
                                         doc="desired body speed above which b_land_xy fades "
                                             "(as the gait planner's parameter)")
    careful_landing_end: float = param(0.6, "m/s", 0.0, 3.0,
                                       doc="desired body speed from which b_land holds "
                                           "along x and y too")


@kernel
def swing_foot_force_kernel(j_v, qd, p_BF, p_des_B, stiffness, damping, bias, leg, ground,
                            landing_damping, v_B, w_B, f_out):  # pragma: no cover - compiled
    """Evaluate eq. 5.2 at one swing foot.

    Eq. 5.2 at foot ``leg``: the foot component (stiffness, damping, bias per axis, desired rate 0)
    at the foot velocity pdot = J_v qd, into f_out (3,) [N] in {B}. With ``ground`` (a landing
    foot) the damper is ``landing_damping`` (3,) and acts on the foot's velocity relative to the
    ground instead, pdot + v_B + w_B x p (body twist v_B, w_B in {B}), so the foot comes to rest
    over it.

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
        f_out[i] = stiffness[i] * (p_des_B[leg, i] - p_BF[leg, i]) - b * pdot + bias[i]


class SwingController:
    """The swing feet's virtual components of eq. 5.2.

    In the form the control tick evaluates (swing_foot_force_kernel).
    """

    def __init__(self, gains: SwingGains | None = None) -> None:
        self.set_gains(gains or SwingGains())

    def set_gains(self, gains: SwingGains) -> None:
        validate(gains)
        self.gains = gains
        self.component = foot_components(gains.k_leg, gains.b_leg)
        #: (stiffness, damping, bias), each (3,), of the eq. 5.2 component.
        self.linear_terms = self.component.linear_terms()
        #: (3,) damping of a landing foot (on its velocity over the ground), set for the
        #: tick's desired body speed by set_landing_speed; the control tick reads it.
        self.landing_damping = np.full(3, float(gains.b_land))
        self.set_landing_speed(0.0)

    def set_landing_speed(self, speed: float) -> None:
        """Set the landing damper for a desired body speed [m/s], in place.

        x and y: b_land_xy up to careful_landing_start, b_land from careful_landing_end,
        linear between; z: b_land.
        """
        g = self.gains
        share = careful_landing(speed, g.careful_landing_start, g.careful_landing_end)
        self.landing_damping[:2] = g.b_land + share * (g.b_land_xy - g.b_land)
