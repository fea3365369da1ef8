"""The one place where ROS and MuJoCo/numpy conventions meet (ROS-free functions).

MuJoCo quaternions are (w, x, y, z); ROS geometry_msgs/Quaternion is (x, y, z, w).
"""

from __future__ import annotations

import math

import numpy as np


def quat_wxyz_to_xyzw(q_wxyz) -> tuple[float, float, float, float]:
    """MuJoCo (w, x, y, z) -> ROS (x, y, z, w)."""
    w, x, y, z = (float(v) for v in q_wxyz)
    return x, y, z, w


def rotation_from_quat_xyzw(x: float, y: float, z: float, w: float) -> np.ndarray:
    """R (3, 3) from a ROS quaternion (normalised here); raises ValueError if degenerate."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(n) or n < 1e-9:
        raise ValueError(f"quaternion ({x}, {y}, {z}, {w}) is not a rotation")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def stamp_to_ns(stamp) -> int:
    """builtin_interfaces/Time -> integer nanoseconds (exact, for stamp matching)."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int, stamp) -> None:
    """Write integer nanoseconds into a builtin_interfaces/Time."""
    stamp.sec, stamp.nanosec = divmod(int(ns), 1_000_000_000)


def measurement_from_state(time: float, q, qd, height: float, quat_xyzw, v_B, w_B, contact,
                           p_xy=(0.0, 0.0), pendulum=(float("nan"), float("nan")),
                           target_xy=(float("nan"), float("nan"))):
    """The planner's and controller's Measurement from plain state values.

    Both harnesses (the ROS nodes from messages, the in-process loop from the simulator)
    build their inputs here, through the same quaternion conversion, so they compute on
    identical numbers.
    """
    from .core.gait_planner import Measurement

    return Measurement(
        time=float(time),
        q=np.asarray(q, dtype=float).reshape(-1, 3),
        qd=np.asarray(qd, dtype=float).reshape(-1, 3),
        height=float(height),
        R_WB=rotation_from_quat_xyzw(*quat_xyzw),
        v_B=np.asarray(v_B, dtype=float),
        w_B=np.asarray(w_B, dtype=float),
        contact=np.asarray(contact, dtype=bool),
        p_xy=(float(p_xy[0]), float(p_xy[1])),
        pendulum=(float(pendulum[0]), float(pendulum[1])),
        target_xy=(float(target_xy[0]), float(target_xy[1])))
