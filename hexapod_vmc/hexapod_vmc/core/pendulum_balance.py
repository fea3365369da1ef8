"""Balancing a pendulum on the back while walking (thesis §6.1, eq. 6.1), with LQR gains.

Eq. 6.1 replaces the x velocity damper of the stance controller by

    F_x = k_x (x_d - x) + b_x (xdot_d - xdot) + k1 (-x_pend) + k2 (-xdot_pend)
    x_pend    = L sin(theta + pitch)                       horizontal offset of the bob
    xdot_pend = L cos(theta + pitch) (thetadot + pitchdot)

in the heading frame, where theta is the pendulum angle about the body y axis (positive:
the bob leans toward +x) and x_d moves with the desired velocity.

Linearised model (a cart-pole): the robot of mass M is pushed by F_x; the pendulum is a
point mass m on a massless rod of length L pinned on the body. With s = [e_x, e_v, x_pend,
xdot_pend] (e_x = x - x_d, e_v = xdot - xdot_d) and small angles:

    M xddot          = F - m g theta
    L thetaddot      = g theta - xddot
    =>  d/dt s = A s + B F,
    A = [[0, 1, 0, 0],
         [0, 0, -m g / (M L), 0],
         [0, 0, 0, 1],
         [0, 0, g (M + m) / (M L), 0]],     B = [0, 1/M, 0, -1/M]^T

The gains K = [k_x, b_x, k1, k2] (F = -K s) minimise the integral of s^T Q s + R F^2
(continuous-time LQR; scipy.linalg.solve_continuous_are), computed at start-up from the
configured weights; the closed loop is checked to be stable.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import param, validate

GRAVITY = 9.81


@dataclass(frozen=True)
class BalanceParams:
    """Pendulum balancing (mirrored in config/controller.yaml under balance.*)."""

    enabled: bool = param(False, "-", doc="balance a pendulum on the back (eq. 6.1)")
    pendulum_length: float = param(0.30, "m", 0.01, 2.0, doc="pendulum length L (thesis 30 cm)")
    pendulum_mass: float = param(0.18, "kg", 0.001, 5.0, doc="pendulum mass m (thesis 0.18 kg)")
    robot_mass: float = param(3.8, "kg", 0.1, 100.0, doc="mass M pushed by F_x")
    q_position: float = param(20.0, "1/m^2", 0.0, 1e6, doc="LQR weight on e_x")
    q_velocity: float = param(5.0, "s^2/m^2", 0.0, 1e6, doc="LQR weight on e_v")
    q_offset: float = param(2000.0, "1/m^2", 0.0, 1e8, doc="LQR weight on x_pend")
    q_offset_rate: float = param(20.0, "s^2/m^2", 0.0, 1e6, doc="LQR weight on xdot_pend")
    r_force: float = param(0.02, "1/N^2", 1e-6, 1e3, doc="LQR weight on F_x")
    max_position_error: float = param(0.15, "m", 0.0, 10.0,
                                      doc="x_d is pulled along so |x - x_d| stays below this")
    max_force: float = param(30.0, "N", 0.0, 500.0, doc="limit of the balancing F_x")


def linear_model(p: BalanceParams) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the linearised robot + pendulum, state [e_x, e_v, x_pend, xdot_pend]."""
    M, m, L, g = p.robot_mass, p.pendulum_mass, p.pendulum_length, GRAVITY
    a = np.array([[0.0, 1.0, 0.0, 0.0],
                  [0.0, 0.0, -m * g / (M * L), 0.0],
                  [0.0, 0.0, 0.0, 1.0],
                  [0.0, 0.0, g * (M + m) / (M * L), 0.0]])
    b = np.array([[0.0], [1.0 / M], [0.0], [-1.0 / M]])
    return a, b


def lqr_gains(p: BalanceParams) -> np.ndarray:
    """K (4,) of F = -K s from the continuous Riccati equation; raises if not stabilising."""
    from scipy.linalg import solve_continuous_are

    a, b = linear_model(p)
    q = np.diag([p.q_position, p.q_velocity, p.q_offset, p.q_offset_rate])
    r = np.array([[p.r_force]])
    x = solve_continuous_are(a, b, q, r)
    k = (np.linalg.solve(r, b.T @ x)).reshape(-1)
    poles = np.linalg.eigvals(a - b @ k[None, :])
    if not np.all(poles.real < 0):
        raise ValueError(f"LQR weights give an unstable closed loop (poles {poles})")
    return k


class PendulumBalancer:
    """Eq. 6.1 with LQR gains; keeps the moving set point x_d (world frame)."""

    def __init__(self, params: BalanceParams) -> None:
        validate(params)
        self.params = params
        self.K = lqr_gains(params)
        self.p_d: np.ndarray | None = None
        self.last_time: float | None = None

    def reset(self) -> None:
        self.p_d = None
        self.last_time = None

    def force_x(self, time: float, p_xy: np.ndarray, yaw: float, v_H: np.ndarray,
                v_d_H: tuple, pitch: float, pitch_rate: float, theta: float,
                theta_rate: float) -> tuple[float, np.ndarray]:
        """F_x [N] in the heading frame, and the state s used.

        Args:
            time: [s]. p_xy: (2,) body position in the world [m]. yaw: body yaw [rad].
            v_H: (2,) body velocity in the heading frame [m/s]. v_d_H: desired (2,) [m/s].
            pitch, pitch_rate: body pitch [rad], [rad/s]. theta, theta_rate: pendulum angle
            about body y [rad] and rate [rad/s].
        """
        p = self.params
        c, s = np.cos(yaw), np.sin(yaw)
        R_WH = np.array([[c, -s], [s, c]])
        p_xy = np.asarray(p_xy, dtype=float)
        if self.p_d is None:
            self.p_d = p_xy.copy()
        else:
            dt = max(0.0, time - self.last_time)
            self.p_d = self.p_d + R_WH @ np.asarray(v_d_H, dtype=float) * dt
        self.last_time = time
        err = p_xy - self.p_d
        n = float(np.hypot(*err))
        if n > p.max_position_error:             # pull the set point along (no wind-up)
            self.p_d = p_xy - err * (p.max_position_error / n)
            err = p_xy - self.p_d
        e_x = float((R_WH.T @ err)[0])
        e_v = float(v_H[0] - v_d_H[0])
        ang = theta + pitch
        x_pend = p.pendulum_length * np.sin(ang)
        xdot_pend = p.pendulum_length * np.cos(ang) * (theta_rate + pitch_rate)
        state = np.array([e_x, e_v, x_pend, xdot_pend])
        f = float(-self.K @ state)
        return max(-p.max_force, min(p.max_force, f)), state
