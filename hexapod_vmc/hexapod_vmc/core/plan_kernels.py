"""The gait planner's compiled per-tick geometry (numba kernels; gait_planner, gait_engine).

The feet's velocities over the ground, the support polygon's margin, the tripods' lags
and virtual pods (the lag rule of gait_planner's module docstring), the swing targets
(thesis eq. 5.2's mirror place), the minimum-jerk swing path and the capture step's
offset. Frames: the body frame {B} [m], velocities [m/s].
"""

from __future__ import annotations

import math

import numpy as np

from hexapod_common.jit import kernel


@kernel
def ground_velocity_kernel(jac, qd, v_B, w_B, feet_B, out):  # pragma: no cover - compiled
    """Write the feet's velocities over the ground in {B} [m/s] into ``out`` (m, 3).

    Each foot's velocity relative to the body (its leg's swing Jacobian ``jac`` (m, 3, 3)
    times its joint rates ``qd`` (m, 3)) plus the body's twist carrying it: v_B + w_B x p.
    """
    for m in range(feet_B.shape[0]):
        px, py, pz = feet_B[m, 0], feet_B[m, 1], feet_B[m, 2]
        carried = (w_B[1] * pz - w_B[2] * py, w_B[2] * px - w_B[0] * pz,
                   w_B[0] * py - w_B[1] * px)
        for i in range(3):
            rel = jac[m, i, 0] * qd[m, 0] + jac[m, i, 1] * qd[m, 1] + jac[m, i, 2] * qd[m, 2]
            out[m, i] = rel + (v_B[i] + carried[i])


@kernel
def support_margin_kernel(feet, legs):  # pragma: no cover - compiled
    """Return how far the body centre lies inside the support polygon [m].

    Signed distance [m] of the origin (the body centre) inside the triangle of the feet
    feet[legs] (rows of an (m, >=2) array), in the horizontal plane: positive inside,
    negative outside, -inf for a degenerate triangle. More than three legs (a robot's leg
    group of four, say): the same of their convex hull (support_hull_margin_kernel).
    """
    if legs.shape[0] != 3:
        return support_hull_margin_kernel(feet, legs)
    x1, y1 = feet[legs[0], 0], feet[legs[0], 1]
    x2, y2 = feet[legs[1], 0], feet[legs[1], 1]
    x3, y3 = feet[legs[2], 0], feet[legs[2], 1]
    area2 = (x2 - x1) * (y3 - y1) - (x3 - x1) * (y2 - y1)
    if abs(area2) < 1e-12:
        return -math.inf
    sign = 1.0 if area2 > 0 else -1.0
    margin = math.inf
    for ax, ay, bx, by in ((x1, y1, x2, y2), (x2, y2, x3, y3), (x3, y3, x1, y1)):
        ex, ey = bx - ax, by - ay
        # Distance of the origin from edge a-b, positive on the triangle's side.
        d = sign * (ex * (0.0 - ay) - ey * (0.0 - ax)) / math.hypot(ex, ey)
        margin = min(margin, d)
    return margin


@kernel
def support_hull_margin_kernel(feet, legs):  # pragma: no cover - compiled
    """Return the signed distance [m] of the origin inside the convex hull of feet[legs].

    In the horizontal plane (x, y of each row): positive inside, negative outside, -inf
    when the hull has no area (fewer than three feet not on one line). The hull by the
    monotone chain over the feet sorted by x, then y.
    """
    n = legs.shape[0]
    if n < 3:
        return -math.inf
    xs, ys = np.empty(n), np.empty(n)
    for k in range(n):
        xs[k], ys[k] = feet[legs[k], 0], feet[legs[k], 1]
    order = np.argsort(xs * 1e6 + ys, kind="mergesort")
    hull = np.empty(2 * n, dtype=np.int64)
    h = 0
    for sweep in range(2):                  # lower hull, then upper
        start = h
        for j in range(n):
            k = order[j] if sweep == 0 else order[n - 1 - j]
            while h >= start + 2:
                a, b = hull[h - 2], hull[h - 1]
                cross = ((xs[b] - xs[a]) * (ys[k] - ys[a])
                         - (ys[b] - ys[a]) * (xs[k] - xs[a]))
                if cross > 1e-15:
                    break
                h -= 1
            hull[h] = k
            h += 1
        h -= 1                              # the last point starts the other chain
    if h < 3:
        return -math.inf
    margin = math.inf
    for e in range(h):                      # counter-clockwise: inside is to the left
        a, b = hull[e], hull[(e + 1) % h]
        ex, ey = xs[b] - xs[a], ys[b] - ys[a]
        length = math.hypot(ex, ey)
        if length < 1e-12:
            continue
        margin = min(margin, (ex * (0.0 - ys[a]) - ey * (0.0 - xs[a])) / length)
    return margin


@kernel
def lag_kernel(feet_B, p_nom, vx, vy, w, tripods, foot_vel, dirs, lags,
               pods):  # pragma: no cover - compiled
    """Apply the module docstring's lag rule to the tripods (rows of tripods (2, 3)).

    Fills foot_vel (m, 2), the expected velocity of each stance foot relative to the
    body, -(v + w x p_nom); dirs (m, 2), its direction (zero for a tripod at rest); lags
    (2,); and pods (2, 3), the tripods' virtual pod legs (centroids of their feet).
    Returns the largest of the tripods' mean foot speeds.
    """
    mean_speed = 0.0
    for t in range(tripods.shape[0]):
        s = 0.0
        for leg in tripods[t]:
            fx = -(vx - w * p_nom[leg, 1])
            fy = -(vy + w * p_nom[leg, 0])
            foot_vel[leg, 0], foot_vel[leg, 1] = fx, fy
            s += math.hypot(fx, fy)
        s /= tripods.shape[1]
        mean_speed = max(mean_speed, s)
        lag = 0.0
        for c in range(3):
            pods[t, c] = 0.0
        for leg in tripods[t]:
            if s > 1e-9:
                dirs[leg, 0], dirs[leg, 1] = foot_vel[leg, 0] / s, foot_vel[leg, 1] / s
            else:
                dirs[leg, 0], dirs[leg, 1] = 0.0, 0.0
            lag += ((feet_B[leg, 0] - p_nom[leg, 0]) * dirs[leg, 0]
                    + (feet_B[leg, 1] - p_nom[leg, 1]) * dirs[leg, 1])
            for c in range(3):
                pods[t, c] += feet_B[leg, c] / tripods.shape[1]
        lags[t] = lag / tripods.shape[1]
    return mean_speed


@kernel
def swing_path_kernel(legs, target, rate, accel, goal, goal_rate, dt, remaining
                      ):  # pragma: no cover - compiled
    """Advance the swing feet's path points by ``dt`` toward ``goal`` (x and y, in {B}).

    For each leg, the minimum-jerk (quintic) segment from its path point ``target`` (m, 3)
    [m], moving at ``rate`` (m, 2) [m/s] with ``accel`` (m, 2) [m/s^2], to ``goal`` (m, 3)
    moving at ``goal_rate`` (m, 2) with no acceleration, ``remaining`` [s] from now, is
    evaluated at ``dt`` [s]; target, rate and accel are updated in place. Re-planned every
    tick, the path reaches the goal at its rate when the time runs out; with
    ``remaining <= dt`` it is there at once.
    """
    T = remaining
    for leg in legs:
        for c in range(2):
            p0, v0, a0 = target[leg, c], rate[leg, c], accel[leg, c]
            p1, v1 = goal[leg, c], goal_rate[leg, c]
            if T <= dt:
                target[leg, c], rate[leg, c], accel[leg, c] = p1, v1, 0.0
                continue
            d = p1 - p0
            c3 = (20.0 * d - (8.0 * v1 + 12.0 * v0) * T - 3.0 * a0 * T * T) / (2.0 * T ** 3)
            c4 = (-30.0 * d + (14.0 * v1 + 16.0 * v0) * T + 3.0 * a0 * T * T) / (2.0 * T ** 4)
            c5 = (12.0 * d - 6.0 * (v1 + v0) * T - a0 * T * T) / (2.0 * T ** 5)
            t = dt
            target[leg, c] = (p0 + v0 * t + 0.5 * a0 * t * t + c3 * t ** 3 + c4 * t ** 4
                              + c5 * t ** 5)
            rate[leg, c] = v0 + a0 * t + 3.0 * c3 * t * t + 4.0 * c4 * t ** 3 + 5.0 * c5 * t ** 4
            accel[leg, c] = a0 + 6.0 * c3 * t + 12.0 * c4 * t * t + 20.0 * c5 * t ** 3


@kernel
def capture_offset_kernel(R_WB, v_B, vx_d, vy_d, gain):  # pragma: no cover - compiled
    """Return ``gain`` times the body's velocity error over the ground in the heading frame.

    The body's velocity v_B (3,) [m/s] turned into the odometry frame by R_WB (3, 3), then
    into the heading frame, less the desired (vx_d, vy_d) [m/s]; times gain [s]: the
    capture step's offset before its limit (GaitPlanner._capture_offset).
    """
    vx = R_WB[0, 0] * v_B[0] + R_WB[0, 1] * v_B[1] + R_WB[0, 2] * v_B[2]
    vy = R_WB[1, 0] * v_B[0] + R_WB[1, 1] * v_B[1] + R_WB[1, 2] * v_B[2]
    yaw = math.atan2(R_WB[1, 0], R_WB[0, 0])
    c, s = math.cos(yaw), math.sin(yaw)
    ex = c * vx + s * vy - vx_d
    ey = -s * vx + c * vy - vy_d
    return gain * ex, gain * ey


@kernel
def swing_path_step_kernel(legs, p_nom, dirs, distance, max_offset, height, target, rate,
                           accel, goal, goal_rate, dt, remaining,
                           p_des):  # pragma: no cover - compiled
    """One tick of the swing path (GaitPlanner._swing_path) for the swing ``legs``.

    The path's goal is the mirror place at ``distance`` (swing_targets_kernel, into the
    scratch ``goal`` (m, 3)); the path points advance toward it (swing_path_kernel), and
    the targets' x, y in ``p_des`` become the path points' (at every speed).
    """
    swing_targets_kernel(legs, p_nom, dirs, distance, max_offset, height, goal)
    swing_path_kernel(legs, target, rate, accel, goal, goal_rate, dt, remaining)
    for leg in legs:
        for c in range(2):
            p_des[leg, c] = target[leg, c]


@kernel
def add_scaled_xy_kernel(legs, points, k, rates):  # pragma: no cover - compiled
    """Add ``k`` times ``rates`` (m, 2) to the x, y of the rows ``legs`` of ``points`` (m, 3)."""
    for leg in legs:
        points[leg, 0] += k * rates[leg, 0]
        points[leg, 1] += k * rates[leg, 1]


@kernel
def shift_xy_kernel(legs, points, dx, dy):  # pragma: no cover - compiled
    """Add (dx, dy) [m] to the x, y of the rows ``legs`` of ``points`` (m, 3), in place."""
    for leg in legs:
        points[leg, 0] += dx
        points[leg, 1] += dy


@kernel
def swing_targets_kernel(legs, p_nom, dirs, distance, max_offset, height,
                         p_des):  # pragma: no cover - compiled
    """Compute the swing-phase foot targets.

    Swing-phase foot targets: p_nom moved by ``-dirs * distance`` (at most max_offset) in x-y, at
    p_nom's z + height.
    """
    for leg in legs:
        ox, oy = -dirs[leg, 0] * distance, -dirs[leg, 1] * distance
        scale = min(1.0, max_offset / max(math.hypot(ox, oy), 1e-12))
        p_des[leg, 0] = p_nom[leg, 0] + ox * scale
        p_des[leg, 1] = p_nom[leg, 1] + oy * scale
        p_des[leg, 2] = p_nom[leg, 2] + height
