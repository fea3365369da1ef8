"""Heading hold and path spring: set points that integrate the commanded body motion.

Not in the thesis. Eq. 5.1 has only dampers on the body's x, y and yaw velocities, so a
steady drag (the swing legs' reactions, feet creeping) leaves the body 2-6 % slower than
commanded, and a push that turns the body leaves it on a new heading for good. Two
virtual springs in the heading frame {H} remove both, in the spirit of eq. 5.1:

- a yaw spring ``n_z = k_heading * (yaw_d - yaw)`` whose set point yaw_d integrates the
  desired yaw rate (a heading hold: after a push the body turns back to its line, and the
  steady turn rate equals the command);
- a horizontal spring ``f_xy = k_path * (p_d - p)`` whose set point p_d moves in the world
  with the desired velocity (a slow integrator on the velocity error: the steady speed
  equals the command).

Each set point is pulled along so that it stays within ``max_heading_error`` /
``max_path_error`` of the body (no wind-up: after a large push the springs pull back with
at most ``k * max_error``). The set points start at the body on the first tick and after
the clock goes back (a reset). Under pendulum balancing eq. 6.1 replaces the x force, so
the path spring acts along y only there (its set point kept level with the body along x).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from hexapod_common.jit import kernel
from hexapod_common.params import param, validate


@dataclass(frozen=True)
class HoldGains:
    """Heading hold and path spring gains (mirrored in config/controller.yaml, hold.*)."""

    k_heading: float = param(20.0, "N*m/rad", 0.0, 1e4,
                             doc="yaw spring toward the integrated heading set point "
                                 "(0: none, the thesis)")
    max_heading_error: float = param(0.25, "rad", 0.0, 3.0,
                                     doc="the heading set point stays this close to the "
                                         "body's yaw")
    k_path: float = param(300.0, "N/m", 0.0, 1e5,
                          doc="horizontal spring toward the set point moving with the "
                              "desired velocity (0: none, the thesis)")
    max_path_error: float = param(0.04, "m", 0.0, 1.0,
                                  doc="the path set point stays this close to the body")


@kernel
def hold_kernel(k_heading, max_heading_error, k_path, max_path_error, memory, time, p_x, p_y,
                yaw, v_x_des, v_y_des, yaw_rate_des, along_x, out):  # pragma: no cover
    """Evaluate the module docstring's springs: out (3,) = (f_x, f_y, n_z) in {H} [N, N*m].

    memory (5,): the path set point (x, y) in the world [m], the heading set point [rad],
    the time they were last moved [s], and 1 once they are set (0: the next call puts them
    at the body). Inputs: time [s]; body position p_x, p_y in the world [m] and yaw [rad];
    desired velocity (v_x_des, v_y_des) in {H} [m/s] and yaw rate [rad/s]. With
    ``along_x`` false (eq. 6.1 sets the x force) the path set point is kept level with the
    body along {H} x, and f_x is 0.
    """
    c, s = math.cos(yaw), math.sin(yaw)
    if memory[4] == 0.0 or time < memory[3]:
        memory[0], memory[1], memory[2] = p_x, p_y, yaw
        memory[4] = 1.0
    else:
        dt = time - memory[3]
        memory[0] += (c * v_x_des - s * v_y_des) * dt
        memory[1] += (s * v_x_des + c * v_y_des) * dt
        memory[2] += yaw_rate_des * dt
    memory[3] = time
    # The set point's offset from the body in {H}, limited, and the set point kept there.
    hx = c * (memory[0] - p_x) + s * (memory[1] - p_y)
    hy = -s * (memory[0] - p_x) + c * (memory[1] - p_y)
    if not along_x:
        hx = 0.0
    n = math.hypot(hx, hy)
    if n > max_path_error:
        hx, hy = hx * (max_path_error / n), hy * (max_path_error / n)
    memory[0], memory[1] = p_x + c * hx - s * hy, p_y + s * hx + c * hy
    d = memory[2] - yaw
    eyaw = math.atan2(math.sin(d), math.cos(d))      # wrapped into (-pi, pi]
    if abs(eyaw) > max_heading_error:
        eyaw = math.copysign(max_heading_error, eyaw)
    memory[2] = yaw + eyaw              # kept next to the body's yaw (no wrap-around)
    out[0] = k_path * hx
    out[1] = k_path * hy
    out[2] = k_heading * eyaw


class BodyHold:
    """The heading hold and path spring (hold_kernel) with their set points."""

    def __init__(self, gains: HoldGains | None = None) -> None:
        self.set_gains(gains or HoldGains())
        #: hold_kernel's memory: path set point (x, y) [m], heading set point [rad], last
        #: time [s], set flag.
        self.memory = np.zeros(5)

    def set_gains(self, gains: HoldGains) -> None:
        validate(gains)
        self.gains = gains

    def reset(self) -> None:
        self.memory[:] = 0.0

    def terms(self) -> tuple[float, float, float, float]:
        g = self.gains
        return (float(g.k_heading), float(g.max_heading_error), float(g.k_path),
                float(g.max_path_error))
