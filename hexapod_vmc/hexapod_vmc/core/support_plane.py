"""The ground under the robot, from its support feet (not in the thesis): the support plane.

The thesis walks on flat ground, and eq. 5.1's height spring holds the body at z_d above
z = 0. On a slope, a step or stairs that spring runs the legs out of reach (on a plateau
4 cm up, the body would sink to 11 cm above it). With ``ground_following`` the gait planner
instead holds the body ``body_height`` above the support plane, and turns it to the plane's
slope by ``slope_following`` (0: level, as the thesis; 1: parallel to the ground).

The plane: a least-squares fit ``z = a + b x + c y`` through the centres of the feet that
are in stance and touch the ground (at least three), in the heading frame {H} at the body
(origin at the body, z up along gravity, x along the heading). It is kept in the odometry
frame as a level at a point and a gradient, and read under the body's present position
along the gradient (beyond ``slope_deadband``), so walking along a steady slope adds no
lag; each new fit corrects it with the time constant ``ground_filter_time`` (first order),
which smooths the jumps of a fit whose feet change from tick to tick. With fewer than
three support feet it holds its last value.

Lengths in metres, angles in radians; the level is of the ground (the feet's centres less
``foot_radius``) in the odometry frame, the same frame as the measured body height. (The
dead band on the reading: with an attitude estimate off by 0.02 rad, a level carried along
the body's path by the whole fitted slope crept up 5 mm at 0.8 m/s and the estimator's
top-speed walk fell. Filtering the body's clearance above the plane instead, with the
level following the measured height, softened the height spring: the body sank to 0.105
m at top speed.)
"""

from __future__ import annotations

import math

import numpy as np

from hexapod_common.jit import kernel


@kernel
def plane_fit_kernel(feet_B, R_WB, support, out):  # pragma: no cover - compiled
    """Fit ``z = a + b x + c y`` through the support feet, in the heading frame {H}.

    feet_B (m, 3) foot centres in {B} [m], R_WB (3, 3) body attitude, support (m,) feet to
    use. Writes (a, b, c) to out (3,) and returns True; returns False (out untouched) with
    fewer than three feet or feet in a line.
    """
    yaw = math.atan2(R_WB[1, 0], R_WB[0, 0])
    cy, sy = math.cos(yaw), math.sin(yaw)
    # Normal equations of the fit: sums of 1, x, y, x^2, xy, y^2 and of z, xz, yz.
    n = sx = sy_ = sxx = sxy = syy = sz = sxz = syz = 0.0
    for leg in range(feet_B.shape[0]):
        if not support[leg]:
            continue
        fx, fy, fz = feet_B[leg, 0], feet_B[leg, 1], feet_B[leg, 2]
        wx = R_WB[0, 0] * fx + R_WB[0, 1] * fy + R_WB[0, 2] * fz
        wy = R_WB[1, 0] * fx + R_WB[1, 1] * fy + R_WB[1, 2] * fz
        z = R_WB[2, 0] * fx + R_WB[2, 1] * fy + R_WB[2, 2] * fz
        x = cy * wx + sy * wy
        y = -sy * wx + cy * wy
        n += 1.0
        sx += x
        sy_ += y
        sxx += x * x
        sxy += x * y
        syy += y * y
        sz += z
        sxz += x * z
        syz += y * z
    if n < 3.0:
        return False
    # Centred sums: the slope from the 2 x 2 system, then the level at the centroid.
    mx, my, mz = sx / n, sy_ / n, sz / n
    cxx, cxy, cyy = sxx - n * mx * mx, sxy - n * mx * my, syy - n * my * my
    cxz, cyz = sxz - n * mx * mz, syz - n * my * mz
    det = cxx * cyy - cxy * cxy
    if det <= 1e-12 * max(cxx * cyy, 1e-30):
        return False
    b = (cxz * cyy - cyz * cxy) / det
    c = (cyz * cxx - cxz * cxy) / det
    out[0] = mz - b * mx - c * my
    out[1] = b
    out[2] = c
    return True


@kernel
def dead_band(value, band):  # pragma: no cover - compiled
    """Return ``value`` moved toward zero by ``band``, and zero within it.

    Compiled: support_plane_kernel calls it too (max(0, x) written out as Python orders it).
    """
    m = abs(value) - band
    return math.copysign(m if m > 0.0 else 0.0, value)


# SupportPlane's state vector (support_plane_kernel).
LEVEL, POINT_X, POINT_Y, HAS_POINT, GRAD_X, GRAD_Y, TIME, HAS_TIME, FITTED = range(9)


@kernel
def support_plane_kernel(state, time, px, py, height, R_WB, feet_B, support, filter_time,
                         foot_radius, max_gradient, deadband, fit):  # pragma: no cover
    """SupportPlane.update on its state vector (the indices above); returns its 3 values.

    ``fit`` (3,) is scratch for plane_fit_kernel. Plain scalar arithmetic in the order of
    the module docstring's rule, as Python would evaluate it.
    """
    if state[HAS_TIME] == 0.0:
        dt = 0.0
    else:
        d = time - state[TIME]
        dt = d if d > 0.0 else 0.0
    state[TIME], state[HAS_TIME] = time, 1.0
    gx, gy = state[GRAD_X], state[GRAD_Y]
    if state[HAS_POINT] != 0.0:          # read the plane under the body
        band = math.tan(deadband)
        state[LEVEL] += (dead_band(gx, band) * (px - state[POINT_X])
                         + dead_band(gy, band) * (py - state[POINT_Y]))
    state[POINT_X], state[POINT_Y], state[HAS_POINT] = px, py, 1.0
    yaw = math.atan2(R_WB[1, 0], R_WB[0, 0])
    cy, sy = math.cos(yaw), math.sin(yaw)
    if plane_fit_kernel(feet_B, R_WB, support, fit):
        a, b, c = fit[0], fit[1], fit[2]
        g = max_gradient
        b = b if b > -g else -g
        b = b if b < g else g
        c = c if c > -g else -g
        c = c if c < g else g
        level = height + a - foot_radius
        # The first fit is taken whole (a robot may start on a platform).
        k = dt / (filter_time + dt) if state[FITTED] != 0.0 and filter_time > 0 else 1.0
        state[FITTED] = 1.0
        state[LEVEL] += k * (level - state[LEVEL])
        gx += k * (cy * b - sy * c - gx)
        gy += k * (sy * b + cy * c - gy)
        state[GRAD_X], state[GRAD_Y] = gx, gy
    return state[LEVEL], cy * gx + sy * gy, -sy * gx + cy * gy


class SupportPlane:
    """The module docstring's filtered support plane for one robot.

    Args:
        filter_time: time constant of the correction toward each new fit [s].
        foot_radius: the feet's centres are this far above the ground [m].
        max_slope: the plane's slope angle is limited to this, along each axis [rad].
        deadband: slopes below this angle [rad] count as level when the plane is read under
            the body's new position (and larger ones less by it).
    """

    def __init__(self, filter_time: float, foot_radius: float, max_slope: float,
                 deadband: float = 0.0) -> None:
        self.filter_time = float(filter_time)
        self.foot_radius = float(foot_radius)
        self.max_gradient = math.tan(float(max_slope))
        self.deadband = float(deadband)
        self._fit = np.zeros(3)
        self.reset()

    def reset(self) -> None:
        """Forget the ground: flat at z = 0 (the thesis' ground) until feet are found."""
        self._state = np.zeros(9)           # support_plane_kernel's state vector

    @property
    def level(self) -> float:
        """Ground height under ``point`` [m] (odometry z)."""
        return float(self._state[LEVEL])

    @property
    def point(self) -> tuple[float, float] | None:
        """(x, y) [m] where ``level`` holds; None before the first update."""
        st = self._state
        return (float(st[POINT_X]), float(st[POINT_Y])) if st[HAS_POINT] else None

    @property
    def gradient_W(self) -> tuple[float, float]:
        """dz/dx, dz/dy of the plane in the odometry frame [-]."""
        return float(self._state[GRAD_X]), float(self._state[GRAD_Y])

    @property
    def fitted(self) -> bool:
        """Whether a fit has been taken."""
        return bool(self._state[FITTED])

    def update(self, time: float, p_xy, height: float, R_WB: np.ndarray,
               feet_B: np.ndarray, support: np.ndarray) -> tuple[float, float, float]:
        """Take one tick's measurement; returns (ground level [m], slope x, slope y in {H}).

        ``p_xy`` and ``height``: the body's position in the odometry frame [m]; ``feet_B``
        (m, 3) foot centres in {B}; ``support`` (m,) the feet in stance touching the ground.
        The slopes are dz/dx and dz/dy of the ground along the heading and to its left.
        (Scalar arithmetic, no numpy dot products: the same rounding in every process, so
        the ROS nodes and the in-process loop agree to the bit.)
        """
        return support_plane_kernel(
            self._state, float(time), float(p_xy[0]), float(p_xy[1]), float(height),
            np.asarray(R_WB, dtype=float), np.asarray(feet_B, dtype=float),
            np.asarray(support, dtype=np.bool_), self.filter_time, self.foot_radius,
            self.max_gradient, self.deadband, self._fit)
