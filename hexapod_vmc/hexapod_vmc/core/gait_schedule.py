"""Gaits as data: which legs stand and which swing at each point of a gait cycle.

Not in the thesis, whose only gait is the tripod of its Fig. 5-3 state machine. A gait is
a cycle of phase 0-1. Each leg lifts off at its ``offset`` in the cycle and swings for
``1 - duty`` of it, then stands for ``duty`` of it (the duty factor). Gaits load from
YAML files (``config/gaits/*.yaml``), written either way:

    name: ripple
    duty_factor: 0.667                    # stance fraction of the cycle (0, 1)
    offsets: {LR: 0.0, LM: 0.333, LF: 0.667, RR: 0.5, RM: 0.833, RF: 0.167}

    name: tetrapod
    groups: [[LF, RR], [LM, RF], [LR, RM]]   # lift in this order, equally spaced;
                                             # duty_factor 1 - 1/len(groups) unless given

Every leg of the robot is named once. A gait must keep at least ``min_stance`` feet (3 by
default) on the ground at every phase, checked when it is loaded.

Switching gaits while walking (:func:`switch_phase`): a switch from gait ``a`` at phase
``phase_a`` may happen where gait ``b`` has a phase at which every foot that changes
between ground and air is at an end of its swing; that phase of ``b`` is where the walk
continues.

This module is the schedule only. The gait planner (core/gait_planner.py) walks the tripod
with the thesis' Fig. 5-3 state machine and every other gait with core/gait_engine.py,
which steps each leg by this schedule.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path

import numpy as np

#: The phase resolution at which a gait's stance sets are checked and searched [-].
PHASE_STEP = 1e-3


@dataclass(frozen=True)
class Gait:
    """A gait: per leg, the lift-off phase in the cycle; one duty factor for all legs.

    Attributes:
        name: the gait's name.
        legs: (m,) leg names, in the robot's order.
        offsets: (m,) lift-off phase of each leg [-], in [0, 1).
        duty: stance fraction of the cycle [-], in (0, 1).
    """

    name: str
    legs: tuple
    offsets: tuple
    duty: float

    def __post_init__(self) -> None:
        if len(self.offsets) != len(self.legs):
            raise ValueError(f"gait {self.name!r}: {len(self.offsets)} offsets for "
                             f"{len(self.legs)} legs")
        if not 0.0 < self.duty < 1.0:
            raise ValueError(f"gait {self.name!r}: duty_factor = {self.duty} must be in (0, 1)")
        for leg, off in zip(self.legs, self.offsets):
            if not (math.isfinite(off) and 0.0 <= off < 1.0):
                raise ValueError(f"gait {self.name!r}: offset of {leg} = {off} must be in "
                                 "[0, 1)")

    def leg_phase(self, phase) -> np.ndarray:
        """Each leg's phase since its lift-off [-], in [0, 1): swing first, then stance.

        ``phase``: a phase of the cycle, (m,) out; or an array of them, (..., m) out (so
        are in_stance and swing_progress).
        """
        return np.mod(np.asarray(phase, dtype=float)[..., None]
                      - np.asarray(self.offsets, dtype=float), 1.0)

    def in_stance(self, phase) -> np.ndarray:
        """(m,) bool: the legs on the ground at ``phase`` of the cycle."""
        return self.leg_phase(phase) >= 1.0 - self.duty

    def swing_progress(self, phase) -> np.ndarray:
        """(m,) each swinging leg's progress through its swing [-], in [0, 1); NaN in stance."""
        lp = self.leg_phase(phase)
        swing = 1.0 - self.duty
        return np.where(lp < swing, lp / swing, np.nan)

    def min_stance(self) -> int:
        """Return the fewest legs on the ground at any phase of the cycle (PHASE_STEP apart)."""
        return int(self.in_stance(np.arange(0.0, 1.0, PHASE_STEP)).sum(axis=1).min())


def gait_from_mapping(data: dict, legs, where: str = "gait", min_stance: int = 3) -> Gait:
    """Build a Gait from a file's mapping (module docstring) for the robot's ``legs``.

    Raises:
        ValueError: naming ``where`` and the key, for an unknown key, a leg not named or
            named twice, a bad number, or a gait with fewer than ``min_stance`` feet down.
    """
    legs = tuple(legs)
    if not isinstance(data, dict):
        raise ValueError(f"{where}: must be a mapping")
    unknown = sorted(set(data) - {"name", "duty_factor", "offsets", "groups"})
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}; known: duty_factor, groups, "
                         "name, offsets")
    if ("offsets" in data) == ("groups" in data):
        raise ValueError(f"{where}: give either 'offsets' or 'groups'")
    name = str(data.get("name", where))
    duty = data.get("duty_factor")
    if "groups" in data:
        groups = data["groups"]
        if not isinstance(groups, list) or not groups or not all(
                isinstance(g, list) for g in groups):
            raise ValueError(f"{where}: 'groups' must be a list of lists of leg names")
        named = [leg for g in groups for leg in g]
        offsets = {leg: k / len(groups) for k, g in enumerate(groups) for leg in g}
        if duty is None:
            duty = 1.0 - 1.0 / len(groups)
    else:
        if not isinstance(data["offsets"], dict):
            raise ValueError(f"{where}: 'offsets' must map leg names to phases")
        named = list(data["offsets"])
        offsets = data["offsets"]
        if duty is None:
            raise ValueError(f"{where}: 'duty_factor' is required with 'offsets'")
    twice = sorted({leg for leg in named if named.count(leg) > 1})
    missing = [leg for leg in legs if leg not in named]
    strange = sorted(set(named) - set(legs))
    if twice or missing or strange:
        raise ValueError(f"{where}: every leg of {list(legs)} must be named once (twice: "
                         f"{twice}, missing: {missing}, unknown: {strange})")
    for leg in legs:
        off = offsets[leg]
        if isinstance(off, bool) or not isinstance(off, (int, float)):
            raise ValueError(f"{where}: offset of {leg} = {off!r} must be a number")
    if isinstance(duty, bool) or not isinstance(duty, (int, float)):
        raise ValueError(f"{where}: duty_factor = {duty!r} must be a number")
    gait = Gait(name, legs, tuple(float(offsets[leg]) for leg in legs), float(duty))
    fewest = gait.min_stance()
    if fewest < min_stance:
        raise ValueError(f"{where}: gait {name!r} has only {fewest} feet on the ground at "
                         f"some phase; at least {min_stance} must stand")
    return gait


def load_gait(path: str | Path, legs, min_stance: int = 3) -> Gait:
    """Load a gait file (module docstring); errors name the file."""
    from hexapod_common.robot_config import load_yaml

    return gait_from_mapping(load_yaml(path), legs, where=str(path), min_stance=min_stance)


def groups_gait(robot) -> Gait:
    """Return the robot's two alternating leg groups (tripod_a, tripod_b) as a gait.

    The tripod gait for any robot (for the thesis hexapod, config/gaits/tripod.yaml's);
    ``robot``: a hexapod_common.robot_config.RobotConfig.
    """
    return gait_from_mapping({"name": "tripod",
                              "groups": [list(robot.tripod_a), list(robot.tripod_b)]},
                             robot.leg_names, where="robot description (tripod_a, tripod_b)")


#: Gaits that are also a law over the legs' layout (layout_gait): for a robot whose legs the
#: shipped file does not name (the thesis hexapod walks the files of config/gaits).
LAYOUT_GAITS = ("wave", "ripple", "tetrapod")
#: The ripple's swing as a share of its slot (1/n of the cycle for n legs a side): each foot
#: lands before the next on its side lifts (0.84: the shipped ripple's duty 0.72 at n = 3).
RIPPLE_SWING_SHARE = 0.84


def layout_gait(name: str, robot) -> Gait:
    """Return gait ``name`` (LAYOUT_GAITS) as the law over ``robot``'s legs.

    Each side's legs in order from the back (hip x ascending), left (side +1) first:
    - wave: one leg at a time, the left side back to front, then the right (duty 1 - 1/m
      for m legs: all but one foot down), as config/gaits/wave.yaml for the hexapod;
    - ripple: each side a wave back to front, its n legs 1/n of a cycle apart, the sides
      half a cycle apart; each swing RIPPLE_SWING_SHARE of its 1/n slot (duty 1 - 0.84 / n),
      as config/gaits/ripple.yaml for the hexapod (it needs n legs on each side);
    - tetrapod: n groups of two, one leg a side, in turn: each side a wave front to back,
      the right side's one slot ahead of the left's (group g: the left's leg n - 1 - g and
      the right's n - g, mod n, counted from the back; duty 1 - 1/n: all but two feet
      down), as config/gaits/tetrapod.yaml for the hexapod.

    ``robot``: a hexapod_common.robot_config.RobotConfig. ValueError for another name or a
    robot the law does not fit.
    """
    if name not in LAYOUT_GAITS:
        raise ValueError(f"no layout law for gait {name!r}; there is one for "
                         f"{', '.join(LAYOUT_GAITS)}")
    legs = robot.leg_names
    sides = {s: sorted((i for i in range(len(legs)) if robot.sides[i] == s),
                       key=lambda i: robot.hip_positions[i][0]) for s in (1, -1)}
    if name == "wave":
        order = sides[1] + sides[-1]
        return gait_from_mapping({"name": "wave", "groups": [[legs[i]] for i in order]}, legs,
                                 where="wave (the layout law)")
    n = len(sides[1])
    if n < 2 or len(sides[-1]) != n:
        raise ValueError(f"{name} (the layout law) needs as many legs on each side, two or "
                         f"more, got {len(sides[1])} left and {len(sides[-1])} right")
    if name == "tetrapod":
        groups = [[legs[sides[1][n - 1 - g]], legs[sides[-1][(n - g) % n]]]
                  for g in range(n)]
        return gait_from_mapping({"name": "tetrapod", "groups": groups}, legs,
                                 where="tetrapod (the layout law)")
    offsets = {legs[i]: k / n for k, i in enumerate(sides[1])}
    offsets.update({legs[i]: (k / n + 0.5) % 1.0 for k, i in enumerate(sides[-1])})
    return gait_from_mapping({"name": "ripple", "offsets": offsets,
                              "duty_factor": 1.0 - RIPPLE_SWING_SHARE / n}, legs,
                             where="ripple (the layout law)")


def shipped_gait(name: str, legs) -> Gait:
    """Load one of the gaits installed with hexapod_vmc (config/gaits/<name>.yaml)."""
    from hexapod_common import config_file

    return load_gait(config_file("hexapod_vmc", f"gaits/{name}.yaml"), legs)


def switch_phase(a: Gait, phase_a: float, b: Gait, margin: float = 0.05,
                 step: float = PHASE_STEP) -> float | None:
    """Return the phase of gait ``b`` to continue from ``a`` at ``phase_a``, or None (wait).

    A switch puts no foot down in mid-swing and lifts none but as a swing starts: a leg in
    the air in ``a`` that stands in ``b`` is in the last ``margin`` of its swing in ``a``
    (about to touch down), and a leg on the ground in ``a`` that is in the air in ``b`` is
    in the first ``margin`` of its swing in ``b`` (lifting off now). Of the phases of ``b``
    that allow it, the one where the legs' own phases (since lift-off) differ least from
    ``a``'s, summed over the legs. None when none allows it: the switch waits for a later
    phase of ``a``.
    """
    if a.legs != b.legs:
        raise ValueError(f"gaits {a.name!r} and {b.name!r} are for different legs")
    return switch_phase_from(a.in_stance(phase_a), a.swing_progress(phase_a), b, margin,
                             step, a.leg_phase(phase_a))


def switch_phase_from(stand, progress, b: Gait, margin: float = 0.05,
                      step: float = PHASE_STEP, leg_phase=None) -> float | None:
    """Return :func:`switch_phase`'s answer from the legs as they are.

    ``stand`` (m,) bool, the legs on the ground; ``progress`` (m,), each leg in the air's
    progress through its swing [0, 1] (NaN or anything for a standing leg). ``leg_phase``
    (m,): the legs' phases since lift-off to stay close to (None: a standing leg counts as
    at the end of its stance, a leg in the air as its progress through the swing of ``b``).
    """
    stand = np.asarray(stand, dtype=bool)
    progress = np.asarray(progress, dtype=float)
    if leg_phase is None:
        leg_phase = np.where(stand, 1.0 - 1e-9,
                             (1.0 - b.duty) * np.nan_to_num(progress, nan=0.0))
    phases = np.arange(0.0, 1.0, step)
    stand_b = b.in_stance(phases)                                           # (n, m)
    # A foot put down in mid-swing, or lifted in mid-swing, rules a phase of b out.
    early_down = ~stand & stand_b & (np.nan_to_num(progress, nan=0.0) < 1.0 - margin)
    late_lift = stand & ~stand_b & (b.swing_progress(phases) > margin)
    ok = ~np.any(early_down | late_lift, axis=1)
    if not ok.any():
        return None
    d = np.abs(b.leg_phase(phases) - np.asarray(leg_phase, dtype=float))
    cost = np.minimum(d, 1.0 - d).sum(axis=1)
    cost[~ok] = np.inf
    return float(phases[int(np.argmin(cost))])
