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
