"""Scenario metrics, computed the same way for every backend from recorded samples.

A sample per control tick: time, body position, orientation (ROS quaternion x, y, z, w),
body twist in {B}, the command in force (speed, heading, turn rate), walk state, step
count and pendulum angle. Errors are measured in each segment's window, from
``settle_time`` after the segment starts to its end; overall figures use all windows.

Definitions (actual values from odometry):
- speed: horizontal body speed |v| [m/s]; direction of travel: angle of v in the heading
  frame (body yaw removed) [rad]; turn rate: world z angular velocity [rad/s];
- fell: at any time the body's height above the ground under it (``ground``: 0 on flat
  ground; in-process, the terrain's height there; the ros backend takes 0) is below
  0.08 m or above 0.25 m while the plan's posture is standing or walking (``posture``,
  GaitCommand's numbering: sitting, standing up and sitting down are low on purpose), or
  |roll| or |pitch| > 0.6 rad at any time;
- path_radius: least-squares circle through the settled x-y path [m];
- facing_error_rms: angle between the body x axis and the direction to that circle's
  centre [rad] (for "facing the centre" paths);
- bearing_error_rms: angle between the body x axis and the direction to the target
  (object tracking) [rad], after the settle time;
- target_distance_min / _mean / _max: horizontal distance from the body to the target
  [m], after the settle time (object tracking: the follow distance kept).
"""

from __future__ import annotations

import math

import numpy as np

from hexapod_common.conversions import roll_pitch_yaw, rotation_from_quat_xyzw

FIELDS = ("t", "x", "y", "z", "qx", "qy", "qz", "qw", "vx", "vy", "vz", "wx", "wy", "wz",
          "cmd_speed", "cmd_heading", "cmd_turn", "walk_state", "cycles", "pendulum",
          "target_x", "target_y", "ground", "posture")
FALL_Z = (0.08, 0.25)
FALL_ANGLE = 0.6


class Recorder:
    """Collects one row of FIELDS per tick."""

    def __init__(self) -> None:
        self.rows: list[list[float]] = []

    def add(self, t, p_WB, quat_xyzw, v_B, w_B, command, walk_state, cycles,
            pendulum=float("nan"), target_xy=(float("nan"), float("nan")),
            ground=0.0, posture=0) -> None:
        self.rows.append([t, *p_WB, *quat_xyzw, *v_B, *w_B, *command, walk_state, cycles,
                          pendulum, *target_xy, ground, posture])

    def arrays(self) -> dict[str, np.ndarray]:
        a = np.array(self.rows, dtype=float).reshape(-1, len(FIELDS))
        return {k: a[:, i] for i, k in enumerate(FIELDS)}


def wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def derived(rec: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Roll, pitch, yaw, world velocity, speed, direction of travel, turn rate."""
    n = rec["t"].size
    roll, pitch, yaw = np.zeros(n), np.zeros(n), np.zeros(n)
    v_w = np.zeros((n, 3))
    w_z = np.zeros(n)
    for i in range(n):
        R = rotation_from_quat_xyzw(rec["qx"][i], rec["qy"][i], rec["qz"][i], rec["qw"][i])
        roll[i], pitch[i], yaw[i] = roll_pitch_yaw(R)
        v_w[i] = R @ [rec["vx"][i], rec["vy"][i], rec["vz"][i]]
        w_z[i] = (R @ [rec["wx"][i], rec["wy"][i], rec["wz"][i]])[2]
    c, s = np.cos(yaw), np.sin(yaw)
    v_hx = c * v_w[:, 0] + s * v_w[:, 1]
    v_hy = -s * v_w[:, 0] + c * v_w[:, 1]
    return dict(roll=roll, pitch=pitch, yaw=yaw, speed=np.hypot(v_hx, v_hy),
                direction=np.arctan2(v_hy, v_hx), turn=w_z, vwx=v_w[:, 0], vwy=v_w[:, 1])


def _rms(x) -> float | None:
    x = np.asarray(x)
    return float(np.sqrt(np.mean(x ** 2))) if x.size else None


def _mean(x) -> float | None:
    x = np.asarray(x)
    return float(np.mean(x)) if x.size else None


def fit_circle(x, y) -> tuple[float, float, float] | None:
    """Least-squares circle (centre x, centre y, radius) through points, or None."""
    if len(x) < 10:
        return None
    a = np.column_stack([x, y, np.ones_like(x)])
    b = x ** 2 + y ** 2
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    cx, cy = sol[0] / 2, sol[1] / 2
    r2 = sol[2] + cx ** 2 + cy ** 2
    return (float(cx), float(cy), float(math.sqrt(r2))) if r2 > 0 else None


def window_metrics(rec, d, mask, body_height: float) -> dict:
    speed_cmd = rec["cmd_speed"][mask]
    moving = speed_cmd > 0.05
    out = {
        "samples": int(mask.sum()),
        "speed_mean": _mean(d["speed"][mask]),
        "speed_cmd_mean": _mean(speed_cmd),
        "speed_rmse": _rms(d["speed"][mask] - speed_cmd),
        "heading_rmse": _rms(wrap(d["direction"][mask][moving]
                                  - rec["cmd_heading"][mask][moving])) if moving.any() else None,
        "turn_rate_mean": _mean(d["turn"][mask]),
        "turn_rate_cmd_mean": _mean(rec["cmd_turn"][mask]),
        "turn_rate_rmse": _rms(d["turn"][mask] - rec["cmd_turn"][mask]),
        "z_rmse": _rms(rec["z"][mask] - body_height),
        "z_min": float(rec["z"][mask].min()) if mask.any() else None,
        "z_max": float(rec["z"][mask].max()) if mask.any() else None,
        "roll_rms": _rms(d["roll"][mask]),
        "pitch_rms": _rms(d["pitch"][mask]),
    }
    return out


def compute_metrics(rec: dict[str, np.ndarray], scenario, wall_time: float,
                    body_height: float = 0.15) -> dict:
    """metrics.json content for a recorded run of ``scenario``."""
    d = derived(rec)
    t = rec["t"]
    z = rec["z"] - rec.get("ground", 0.0)
    upright = rec["posture"] <= 1 if "posture" in rec else np.ones(t.size, dtype=bool)
    fell_mask = ((upright & ((z < FALL_Z[0]) | (z > FALL_Z[1])))
                 | (np.abs(d["roll"]) > FALL_ANGLE) | (np.abs(d["pitch"]) > FALL_ANGLE))
    segs = scenario.segments
    timeline = scenario.timeline()
    windows = np.zeros(t.size, dtype=bool)
    segments = []
    for i, seg in enumerate(segs):
        end = segs[i + 1].t if i + 1 < len(segs) else scenario.duration
        mask = (t >= seg.t + scenario.settle_time) & (t < end)
        windows |= mask
        m = window_metrics(rec, d, mask, body_height)
        m.update({"t_start": seg.t, "t_end": end, "constant": timeline.is_constant(i),
                  "command": list(timeline.command(seg.t))})
        segments.append(m)
    overall = window_metrics(rec, d, windows, body_height)
    states = sorted({int(s) for s in rec["walk_state"]})
    circle = fit_circle(rec["x"][windows], rec["y"][windows])
    facing = None
    if circle is not None:
        to_c = np.arctan2(circle[1] - rec["y"][windows], circle[0] - rec["x"][windows])
        facing = _rms(wrap(d["yaw"][windows] - to_c))
    pend = rec["pendulum"]
    bearing = None
    distance = np.empty(0)
    if np.isfinite(rec["target_x"]).any():
        to_t = np.arctan2(rec["target_y"] - rec["y"], rec["target_x"] - rec["x"])
        sel = windows & np.isfinite(rec["target_x"])
        bearing = _rms(wrap(to_t[sel] - d["yaw"][sel]))
        distance = np.hypot(rec["target_x"] - rec["x"], rec["target_y"] - rec["y"])[sel]
    metrics = {
        "scenario": scenario.name,
        "fell": bool(fell_mask.any()),
        "fell_at": float(t[fell_mask][0]) if fell_mask.any() else None,
        "sim_time": float(t[-1] - t[0]) if t.size else 0.0,
        "wall_time": float(wall_time),
        "real_time_factor": (float((t[-1] - t[0]) / wall_time) if wall_time > 0 and t.size
                             else None),
        **{k: v for k, v in overall.items() if k not in ("samples",)},
        "gait_cycles": int(rec["cycles"][-1] - rec["cycles"][0]) if t.size else 0,
        "walk_states_visited": states,
        "both_lobes": {1, 2, 3} <= set(states) and {4, 5, 6} <= set(states),
        "displacement": float(math.hypot(rec["x"][-1] - rec["x"][0], rec["y"][-1] - rec["y"][0]))
        if t.size else 0.0,
        "final_position": [float(rec["x"][-1]), float(rec["y"][-1])] if t.size else None,
        "final_yaw": float(d["yaw"][-1]) if t.size else None,
        "path_radius": circle[2] if circle else None,
        "facing_error_rms": facing,
        "pendulum_peak": float(np.nanmax(np.abs(pend))) if np.isfinite(pend).any() else None,
        "bearing_error_rms": bearing,
        "target_distance_min": float(distance.min()) if distance.size else None,
        "target_distance_mean": float(distance.mean()) if distance.size else None,
        "target_distance_max": float(distance.max()) if distance.size else None,
        "segments": segments,
    }
    return metrics
