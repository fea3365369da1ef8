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
import math

import numpy as np

from hexapod_common.jit import kernel
from hexapod_common.params import param, validate

GRAVITY = 9.81


@dataclass(frozen=True)
class BalanceParams:
    """Pendulum balancing (mirrored in config/controller.yaml under balance.*)."""

    enabled: bool = param(False, "-", doc="balance a pendulum on the back (eq. 6.1)")
    pendulum_length: float = param(0.30, "m", 0.01, 2.0, doc="pendulum length L (thesis 30 cm)")
    pendulum_mass: float = param(0.18, "kg", 0.001, 5.0, doc="pendulum mass m (thesis 0.18 kg)")
    robot_mass: float = param(3.8, "kg", 0.1, 1000.0,
                              doc="mass M pushed by F_x: the thesis hexapod's, scaled with the "
                                  "robot's total mass (core/gain_scaling.py)")
    q_position: float = param(20.0, "1/m^2", 0.0, 1e6, doc="LQR weight on e_x")
    q_velocity: float = param(5.0, "s^2/m^2", 0.0, 1e6, doc="LQR weight on e_v")
    q_offset: float = param(2000.0, "1/m^2", 0.0, 1e8, doc="LQR weight on x_pend")
    q_offset_rate: float = param(20.0, "s^2/m^2", 0.0, 1e6, doc="LQR weight on xdot_pend")
    r_force: float = param(0.02, "1/N^2", 1e-8, 1e3,
                           doc="LQR weight on F_x (over the square of the robot's mass ratio)")
    max_position_error: float = param(0.15, "m", 0.0, 10.0,
                                      doc="x_d is pulled along so |x - x_d| stays below this")
    max_force: float = param(30.0, "N", 0.0, 1e4,
                             doc="limit of the balancing F_x (scaled with the robot's mass)")


def linear_model(p: BalanceParams) -> tuple[np.ndarray, np.ndarray]:
    """Return (A, B) of the linearised robot + pendulum, state [e_x, e_v, x_pend, xdot_pend]."""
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


@kernel
def balance_force_kernel(K, length, max_position_error, max_force, memory, time, p_x, p_y,
                         yaw, v_x_H, v_y_H, v_x_des, v_y_des, pitch, pitch_rate, theta,
                         theta_rate, state_out):  # pragma: no cover - compiled
    """Eq. 6.1: F_x [N] in the heading frame; the LQR state s is written to state_out (4,).

    memory (4,): the moving set point x_d in the world (x, y) [m], the time it was last
    moved [s], and 1 once it is set (0 after a reset: the first call puts it at the body).
    Inputs: time [s]; body position p_x, p_y in the world [m] and yaw [rad]; body velocity
    (v_x_H, v_y_H) and desired velocity (v_x_des, v_y_des) in the heading frame [m/s]; body
    pitch [rad] and pitch rate [rad/s]; pendulum angle theta about body y [rad] and its rate
    [rad/s]. x_d moves with the desired velocity and is pulled along so that |x - x_d|
    stays within max_position_error (no wind-up); F_x is clipped to +-max_force.
    """
    c, s = math.cos(yaw), math.sin(yaw)
    if memory[3] == 0.0:
        memory[0], memory[1] = p_x, p_y
        memory[3] = 1.0
    else:
        dt = max(0.0, time - memory[2])
        memory[0] = memory[0] + (c * v_x_des - s * v_y_des) * dt
        memory[1] = memory[1] + (s * v_x_des + c * v_y_des) * dt
    memory[2] = time
    err_x, err_y = p_x - memory[0], p_y - memory[1]
    n = math.hypot(err_x, err_y)
    if n > max_position_error:
        memory[0] = p_x - err_x * (max_position_error / n)
        memory[1] = p_y - err_y * (max_position_error / n)
        err_x, err_y = p_x - memory[0], p_y - memory[1]
    ang = theta + pitch
    state_out[0] = c * err_x + s * err_y
    state_out[1] = v_x_H - v_x_des
    state_out[2] = length * math.sin(ang)
    state_out[3] = length * math.cos(ang) * (theta_rate + pitch_rate)
    f = 0.0
    for i in range(4):
        f -= K[i] * state_out[i]
    return max(-max_force, min(max_force, f))


class PendulumBalancer:
    """Eq. 6.1 with LQR gains (balance_force_kernel) and its moving set point."""

    def __init__(self, params: BalanceParams) -> None:
        validate(params)
        self.params = params
        self.K = lqr_gains(params)
        #: balance_force_kernel's memory: set point (x, y) [m], last time [s], set flag.
        self.memory = np.zeros(4)

    def reset(self) -> None:
        self.memory[:] = 0.0
