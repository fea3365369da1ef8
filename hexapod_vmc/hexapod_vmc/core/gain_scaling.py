"""The body's gains follow the robot's weight: one set of gains for any body (not in the thesis).

The thesis tuned eq. 5.1's springs and dampers for its robot (§5.2). On a heavier body the
same springs sag further under its weight, f_weight holds a smaller share of it, and the
dampers act slower. So the stance gains (and the body hold's, core/body_hold.py) are
given for the reference body, the thesis hexapod (RobotConfig's built-in description,
config/robot.yaml), and every spring, damper and f_weight is multiplied by the robot's
total mass over the reference's. Each spring then deflects as far under the weight it
carries, each spring-damper keeps its time constant b / k, each velocity damper its
m / b, and f_weight holds the same share of the weight; the height spring keeps its
natural frequency and damping ratio.

The rotational gains scale with the mass too, not with the body's inertia: the moments a
walk meets (the weight over a shifting support, the ground) grow with the weight, not with
the inertia. Scaled by the inertia instead (each mode's natural frequency kept), the round
hexapod's limits fell on 7 of 9 disturbances (the strip from 0.064 to 0.025 m) and the
octopod's moved both ways (``./dev bench limits --robot ...``, 2026-12-25). On the thesis
hexapod the ratio is exactly 1: its gains are the thesis'. The swing gains are not scaled:
the fast swing already follows each leg's own inertia (swing.reference_mass), and every
robot shipped has the thesis' legs.

The pendulum balance (eq. 6.1, core/pendulum_balance.py) models the robot as the mass M
that its force F_x pushes: M (balance.robot_mass, the thesis hexapod's 3.8 kg) and the force
limit scale with the mass, and the LQR weight on the force with its inverse square
(scaled_balance).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from hexapod_common.params import param
from hexapod_common.robot_config import RobotConfig


@dataclass(frozen=True)
class GainScaling:
    """Whether the body's gains scale with the robot (read at start-up)."""

    enabled: bool = param(True, "-",
                          doc="the stance and body hold gains are the thesis hexapod's and "
                              "scale with this robot's total mass (core/gain_scaling.py); "
                              "false: as given, for this robot")


def mass_ratio(robot: RobotConfig, reference: RobotConfig | None = None) -> float:
    """Return the total mass of ``robot`` over ``reference``'s (None: the thesis hexapod)."""
    return robot.total_mass / (reference or RobotConfig()).total_mass


def scaled_stance(gains, ratio: float):
    """Return StanceGains ``gains`` with every spring, damper and f_weight times ``ratio``.

    min_foot_force, a bound, as given.
    """
    return replace(gains, **{name: getattr(gains, name) * ratio for name in (
        "b_x", "b_y", "k_z", "b_z", "f_weight", "k_roll", "b_roll", "k_pitch", "b_pitch",
        "b_yaw")})


def scaled_hold(gains, ratio: float):
    """Return HoldGains ``gains`` with both springs times ``ratio`` (the bounds as given)."""
    return replace(gains, k_path=gains.k_path * ratio, k_heading=gains.k_heading * ratio)


def scaled_balance(params, ratio: float):
    """Return BalanceParams ``params`` for a robot of ``ratio`` times the reference's mass.

    Eq. 6.1's model mass M (robot_mass) and its force limit (max_force) times ``ratio``,
    the LQR weight on the force (r_force) over ``ratio`` squared: the same weight on the
    acceleration F / M, so the balancing force per unit of state grows with the mass. The
    pendulum (its mass and length) and the state weights as given.
    """
    return replace(params, robot_mass=params.robot_mass * ratio,
                   max_force=params.max_force * ratio, r_force=params.r_force / ratio ** 2)
