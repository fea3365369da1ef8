"""Frames, quaternions and stamps: where ROS and MuJoCo/numpy conventions meet.

These are the only such conversions, as ROS-free functions.

MuJoCo quaternions are (w, x, y, z); ROS geometry_msgs/Quaternion is (x, y, z, w). Body
attitude is given as Z-Y-X Euler angles (roll about x, pitch about y, yaw about z) of
R_WB, extracted by :func:`roll_pitch_yaw` only.
"""

from __future__ import annotations

import math

import numpy as np

from .jit import kernel


@kernel
def roll_pitch_yaw_kernel(R):  # pragma: no cover - compiled
    """roll_pitch_yaw() of a (3, 3) float array."""
    r20 = max(-1.0, min(1.0, R[2, 0]))
    return (math.atan2(R[2, 1], R[2, 2]), -math.asin(r20), math.atan2(R[1, 0], R[0, 0]))


def roll_pitch_yaw(R_WB: np.ndarray) -> tuple[float, float, float]:
    """Z-Y-X Euler angles (roll about x, pitch about y, yaw about z) [rad] of R_WB (3, 3)."""
    return roll_pitch_yaw_kernel(np.asarray(R_WB, dtype=float))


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


def quat_xyzw_from_rotation(R: np.ndarray) -> tuple[float, float, float, float]:
    """ROS quaternion (x, y, z, w), w >= 0, of a rotation matrix R (3, 3) (Shepperd's method).

    The inverse of rotation_from_quat_xyzw (to rounding) for a proper rotation.
    """
    R = np.asarray(R, dtype=float)
    m00, m11, m22 = float(R[0, 0]), float(R[1, 1]), float(R[2, 2])
    trace = m00 + m11 + m22
    if trace >= max(m00, m11, m22):
        w = 0.5 * math.sqrt(max(0.0, 1.0 + trace))
        f = 0.25 / w
        x, y, z = (R[2, 1] - R[1, 2]) * f, (R[0, 2] - R[2, 0]) * f, (R[1, 0] - R[0, 1]) * f
    elif m00 >= m11 and m00 >= m22:
        x = 0.5 * math.sqrt(max(0.0, 1.0 + m00 - m11 - m22))
        f = 0.25 / x
        w, y, z = (R[2, 1] - R[1, 2]) * f, (R[0, 1] + R[1, 0]) * f, (R[0, 2] + R[2, 0]) * f
    elif m11 >= m22:
        y = 0.5 * math.sqrt(max(0.0, 1.0 - m00 + m11 - m22))
        f = 0.25 / y
        w, x, z = (R[0, 2] - R[2, 0]) * f, (R[0, 1] + R[1, 0]) * f, (R[1, 2] + R[2, 1]) * f
    else:
        z = 0.5 * math.sqrt(max(0.0, 1.0 - m00 - m11 + m22))
        f = 0.25 / z
        w, x, y = (R[1, 0] - R[0, 1]) * f, (R[0, 2] + R[2, 0]) * f, (R[1, 2] + R[2, 1]) * f
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    return float(x), float(y), float(z), float(w)


def stamp_to_ns(stamp) -> int:
    """builtin_interfaces/Time -> integer nanoseconds (exact, for stamp matching)."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int, stamp) -> None:
    """Write integer nanoseconds into a builtin_interfaces/Time."""
    stamp.sec, stamp.nanosec = divmod(int(ns), 1_000_000_000)
