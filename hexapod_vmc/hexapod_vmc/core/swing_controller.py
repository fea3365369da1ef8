"""Swing controller (thesis §3.1, eq. 5.2, eq. 4.1): a virtual spring-damper from each
swing foot to its desired position, mapped to joint torques by the swing Jacobian
transpose, tau = J_v^T f. Positions and velocities are of the foot relative to the body,
in the body frame {B}.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .kinematics import LegKinematics
from .params import param, validate
from .virtual_components import foot_components


@dataclass(frozen=True)
class SwingGains:
    """Foot virtual components of eq. 5.2."""

    k_leg: float = param(300.0, "N/m", 0.0, 1e5, doc="swing foot spring k_leg")
    b_leg: float = param(6.0, "N*s/m", 0.0, 1e4, doc="swing foot damper b_leg")


class SwingController:
    """Foot spring-dampers (eq. 5.2) through J_v^T (eq. 4.1), for any set of legs."""

    def __init__(self, kinematics: LegKinematics, gains: SwingGains | None = None) -> None:
        self.kin = kinematics
        self.set_gains(gains or SwingGains())

    def set_gains(self, gains: SwingGains) -> None:
        validate(gains)
        self.gains = gains
        self.component = foot_components(gains.k_leg, gains.b_leg)
        #: (stiffness, damping, bias) of the foot component, for the compiled tick.
        self.linear_terms = self.component.linear_terms()

    def foot_forces(self, q: np.ndarray, qdot: np.ndarray, p_des_B: np.ndarray) -> np.ndarray:
        """Virtual forces (m, 3) [N] at the feet for desired foot positions p_des_B (m, 3)."""
        p, j_v = self.kin.foot_positions_and_swing_jacobians(q)
        return self.forces_at(p, j_v, np.asarray(qdot, dtype=float),
                              np.asarray(p_des_B, dtype=float))

    def forces_at(self, p_BF: np.ndarray, j_v: np.ndarray, qdot: np.ndarray,
                  p_des_B: np.ndarray) -> np.ndarray:
        """foot_forces() for feet p_BF (m, 3) and Jacobians j_v (m, 3, 3) given by the caller."""
        pdot = np.einsum("mij,mj->mi", j_v, qdot)
        return self.component.force(p_BF, pdot, p_des_B, np.zeros_like(pdot))

    def update(self, q: np.ndarray, qdot: np.ndarray, p_des_B: np.ndarray) -> np.ndarray:
        """Joint torques (m, 3) [N*m] moving each foot toward p_des_B (m, 3) [m]."""
        return self.kin.swing_torques(q, self.foot_forces(q, qdot, p_des_B))
