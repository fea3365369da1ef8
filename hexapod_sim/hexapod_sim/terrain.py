"""Terrain courses for the simulator: steps, stairs, an obstacle strip, slopes, rough ground.

``SimConfig.terrain`` picks one course ahead of the robot (which starts at the origin
facing +x); its numbers are the ``terrain_*`` parameters. Every solid is a box at least
``MIN_THICKNESS`` deep, reaching below the floor, so a fast foot meets a face or a top of
some thickness and cannot pass through a thin shell; rough ground is a MuJoCo height field
(solid below its surface). All courses are ``terrain_width`` wide, centred on y = 0.

- ``flat``: nothing but the floor (and any ``terrain_boxes``);
- ``step_up``: from x = ``terrain_start`` the ground is ``terrain_height`` higher, for
  ``terrain_length``;
- ``step_down``: the robot starts on a platform ``terrain_height`` high that ends at
  ``terrain_start`` (the initial pose is raised onto it);
- ``stairs``: ``terrain_steps`` steps up, each ``terrain_height`` high and
  ``terrain_length`` deep, from ``terrain_start``; the top goes on for 2 m;
- ``obstacle``: a strip ``terrain_height`` high and ``terrain_length`` deep across the
  path at ``terrain_start``;
- ``slope``: a ramp up at ``terrain_angle`` from ``terrain_start``, ``terrain_length``
  long (along the ramp), a 1 m plateau, and the same ramp down;
- ``cross_slope``: ground tilted across the path by ``terrain_angle``, rising to the left
  (+y), from x = -1 m to ``terrain_start`` + ``terrain_length``; its low edge (y =
  -``terrain_width`` / 2) meets the floor, and the robot starts on it (the initial pose
  is raised to the ground at y = 0 and rolled parallel to it);
- ``rough``: from ``terrain_start``, ``terrain_length`` of random ground: Gaussian-filtered
  white noise (``scipy.ndimage.gaussian_filter``, sigma ``terrain_correlation``), seeded
  by ``terrain_seed``, scaled to +-``terrain_height`` about a mean level
  ``terrain_height`` above the floor (so it never dips below it), faded in and out over
  ``RAMP`` at its ends.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

TERRAINS = ("flat", "step_up", "step_down", "stairs", "obstacle", "slope", "cross_slope",
            "rough")
MIN_THICKNESS = 0.1     # [m] every box reaches this far below its top, or below the floor
RAMP = 0.2              # [m] rough ground fades in and out over this length
CELL = 0.01             # [m] rough ground's grid


CROSS_SLOPE_BACK = 1.0    # [m] a cross slope begins this far behind the start (x = 0)


def cross_slope_level(config) -> float:
    """Height of a cross slope's ground at y = 0 [m] (its low edge is on the floor)."""
    return config.terrain_width / 2 * math.tan(config.terrain_angle)


def start_height(config) -> float:
    """Ground height at the robot's start [m] (step_down and cross_slope start on them)."""
    if config.terrain == "step_down":
        return config.terrain_height
    if config.terrain == "cross_slope":
        return cross_slope_level(config)
    return 0.0


def start_attitude(config) -> tuple[float, float, float, float]:
    """Return the robot's initial attitude (w, x, y, z): parallel to a cross slope, else level."""
    if config.terrain == "cross_slope":
        a = config.terrain_angle
        return (math.cos(a / 2), math.sin(a / 2), 0.0, 0.0)
    return (1.0, 0.0, 0.0, 0.0)


def boxes(config) -> list[tuple[tuple, tuple, tuple]]:
    """Return the course's boxes: (centre (x, y, z), half sizes, quaternion w x y z) in {W}."""
    kind, x0, h, length = (config.terrain, config.terrain_start, config.terrain_height,
                           config.terrain_length)
    hw = config.terrain_width / 2
    level = (1.0, 0.0, 0.0, 0.0)

    def slab(x_from, x_to, top):
        depth = top + MIN_THICKNESS
        return (((x_from + x_to) / 2, 0.0, top - depth / 2), ((x_to - x_from) / 2, hw, depth / 2),
                level)

    if kind == "step_up":
        return [slab(x0, x0 + length, h)]
    if kind == "step_down":
        return [slab(-2.0, x0, h)]
    if kind == "stairs":
        top = x0 + config.terrain_steps * length + 2.0
        return [slab(x0 + i * length, top, (i + 1) * h) for i in range(config.terrain_steps)]
    if kind == "obstacle":
        return [slab(x0, x0 + length, h)]
    if kind == "slope":
        a = config.terrain_angle
        run, rise = length * math.cos(a), length * math.sin(a)
        out = [slab(x0 + run, x0 + run + 1.0, rise)]
        for sign, edge in ((1.0, x0), (-1.0, x0 + 2 * run + 1.0)):
            # The ramp's top face runs from (edge, 0) up to the plateau; the box hangs below
            # it by MIN_THICKNESS (and further below the floor at its low end).
            pitch = -sign * a               # about y: nose up for the way up
            nx, nz = math.sin(pitch), math.cos(pitch)       # top face normal (x, z)
            cx = edge + sign * run / 2 - nx * MIN_THICKNESS / 2
            cz = rise / 2 - nz * MIN_THICKNESS / 2
            q = (math.cos(pitch / 2), 0.0, math.sin(pitch / 2), 0.0)
            out.append(((cx, 0.0, cz), (length / 2, hw, MIN_THICKNESS / 2), q))
        return out
    if kind == "cross_slope":
        a = config.terrain_angle
        x_from, x_to = -CROSS_SLOPE_BACK, x0 + length
        # Rolled about x by a: the top face z = level + y tan(a), the box below it.
        nz, ny = math.cos(a), -math.sin(a)                  # top face normal (y, z)
        centre = ((x_from + x_to) / 2, -ny * MIN_THICKNESS / 2,
                  cross_slope_level(config) - nz * MIN_THICKNESS / 2)
        half = ((x_to - x_from) / 2, hw / math.cos(a), MIN_THICKNESS / 2)
        return [(centre, half, start_attitude(config))]     # the robot starts parallel
    return []


def rough_heights(config) -> np.ndarray:
    """(rows along y, cols along x) heights [m] of the rough ground above the floor."""
    from scipy.ndimage import gaussian_filter

    nx = max(2, int(round(config.terrain_length / CELL)) + 1)
    ny = max(2, int(round(config.terrain_width / CELL)) + 1)
    noise = np.random.default_rng(config.terrain_seed).standard_normal((ny, nx))
    field = gaussian_filter(noise, sigma=max(config.terrain_correlation / CELL, 1e-6),
                            mode="reflect")
    field /= max(np.abs(field).max(), 1e-12)
    x = np.linspace(0.0, config.terrain_length, nx)
    fade = np.clip(np.minimum(x, config.terrain_length - x) / RAMP, 0.0, 1.0)
    return config.terrain_height * (1.0 + field) * fade[None, :]


def add_terrain(spec: mujoco.MjSpec, config, friction) -> None:
    """Add the course of ``config`` (a SimConfig) to the model being built."""
    rgba = [0.5, 0.45, 0.4, 1]
    for i, (pos, size, quat) in enumerate(boxes(config)):
        spec.worldbody.add_geom(name=f"course_{i}", type=mujoco.mjtGeom.mjGEOM_BOX, pos=pos,
                                size=size, quat=quat, contype=1, conaffinity=1,
                                friction=friction, rgba=rgba)
    if config.terrain == "rough" and config.terrain_height > 0:
        heights = rough_heights(config)
        top = float(heights.max())
        hf = spec.add_hfield(name="rough", nrow=heights.shape[0], ncol=heights.shape[1],
                             size=[config.terrain_length / 2, config.terrain_width / 2,
                                   max(top, 1e-6), MIN_THICKNESS],
                             userdata=list((heights / max(top, 1e-6)).reshape(-1)))
        spec.worldbody.add_geom(name="rough", type=mujoco.mjtGeom.mjGEOM_HFIELD,
                                hfieldname=hf.name,
                                pos=[config.terrain_start + config.terrain_length / 2, 0.0, 0.0],
                                contype=1, conaffinity=1, friction=friction, rgba=rgba)
