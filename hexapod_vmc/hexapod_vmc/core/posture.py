"""Posture: sitting on the belly, standing up, standing, walking, sitting down.

Not in the thesis, whose robot starts standing. In virtual model terms:

- **standing up** (``stand``): first each leg's swing spring carries its foot from where it
  is to its nominal place, ``place_clearance`` above the ground, along a minimum-jerk path
  over ``place_time``, then straight down until it touches (at most ``place_depth`` below
  the ground; legs are in swing meanwhile). Then every foot is in stance and the height
  spring's set point rises from the body's height above its feet at ``rise_speed`` to the
  walking height, the stance controller's eq. 5.1 wrench lifting the body off its belly;
- **sitting down** (``sit``): once the robot stands still on every foot (a walk is stopped
  first: walking commands are held), the set point falls at ``rise_speed`` to
  ``rest_depth`` below the height at which the belly touches the ground (half the body's
  height, config/robot.yaml), so the belly takes the weight; ``settle_time`` later the legs
  are relaxed (no torque: the controller sends zeros).

While sitting, standing up or sitting down, walking commands are held (counted, executed
once standing), no fall is detected (a body on its belly is down on purpose), and the plan
carries the posture (GaitPlan.posture, GaitCommand.posture, VmcState.posture). A robot whose
legs start folded under a low body (each foot less than the fall detector's ``min_height``
below the body) starts sitting; otherwise standing. The posture numbering keeps 0 for
standing, so a GaitCommand that does not set it means a standing robot, as before.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from hexapod_common.params import param, validate


class Posture(IntEnum):
    """The posture mode (GaitCommand.posture, VmcState.posture)."""

    STANDING = 0
    WALKING = 1
    SITTING = 2
    STANDING_UP = 3
    SITTING_DOWN = 4


#: Postures in which the gait walks (the others are this module's).
UPRIGHT = (Posture.STANDING, Posture.WALKING)


@dataclass(frozen=True)
class PostureParams:
    """Standing up and sitting down (the gait planner node's ``posture.*`` parameters)."""

    place_time: float = param(0.8, "s", 0.05, 10.0,
                              doc="standing up: the feet move to their nominal places over "
                                  "this long")
    place_clearance: float = param(0.02, "m", 0.0, 0.1,
                                   doc="standing up: the feet move out this high above the "
                                       "ground, then down")
    place_depth: float = param(0.03, "m", 0.0, 0.1,
                               doc="standing up: a foot reaches down at most this far below "
                                   "the ground it expects; the body rises when every foot "
                                   "touched or every target is reached")
    rise_speed: float = param(0.05, "m/s", 0.005, 1.0,
                              doc="the height spring's set point rises (standing up) and "
                                  "falls (sitting down) this fast")
    rest_depth: float = param(0.01, "m", 0.0, 0.05,
                              doc="sitting down: the set point ends this far below the "
                                  "height at which the belly touches the ground")
    settle_time: float = param(0.3, "s", 0.0, 5.0,
                               doc="sitting down: the legs relax this long after the set "
                                   "point has reached its end")


def min_jerk(s: float) -> float:
    """Return the minimum-jerk blend 10 s^3 - 15 s^4 + 6 s^5 of s clipped to [0, 1]."""
    s = min(1.0, max(0.0, s))
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


class PostureMachine:
    """The posture mode and its set points (module docstring); the planner steps it."""

    def __init__(self, params: PostureParams | None, rest_height: float) -> None:
        """``rest_height``: body centre height [m] with the belly on the ground."""
        self.set_params(params or PostureParams())
        self.rest_height = rest_height
        self.reset()

    def set_params(self, params: PostureParams) -> None:
        validate(params)
        self.params = params

    def reset(self) -> None:
        self.state: Posture | None = None  # decided on the first tick (start)
        self.since = 0.0                    # time the state was entered [s]
        self.placed = False                 # standing up: the feet are down, rising
        self.start_B: np.ndarray | None = None  # feet at the start of placing [m] in {B}
        self.ground_z_B = 0.0               # the ground's height in {B} then [m]
        self.h_start = 0.0                  # set point at the start of a ramp [m]
        self.sit_requested = False
        self.refused = 0                    # stand / sit requests refused

    def start(self, feet_below_body: np.ndarray, min_height: float, t: float) -> None:
        """Decide the first posture: sitting if every foot is less than min_height below."""
        folded = bool(np.all(np.asarray(feet_below_body) < min_height))
        self.enter(Posture.SITTING if folded else Posture.STANDING, t)

    def enter(self, state: Posture, t: float) -> None:
        self.state, self.since = state, t
        self.placed = False

    @property
    def upright(self) -> bool:
        return self.state in UPRIGHT

    def stand(self, t: float) -> str:
        """Ask to stand up; returns "" or why it is refused (counted in ``refused``)."""
        if self.state is None:
            why = "no state yet (the posture is decided from the first one)"
        elif self.state in UPRIGHT and not self.sit_requested:
            why = "already standing"
        elif self.state == Posture.STANDING_UP:
            why = "already standing up"
        elif self.state == Posture.SITTING_DOWN:
            why = "sitting down: stand once it sits"
        else:
            if self.state in UPRIGHT:       # a sit asked for and not begun: cancelled
                self.sit_requested = False
                return ""
            self.enter(Posture.STANDING_UP, t)
            self.start_B = None
            return ""
        self.refused += 1
        return why

    def sit(self) -> str:
        """Ask to sit down (once standing still); returns "" or why it is refused."""
        if self.state == Posture.SITTING:
            why = "already sitting"
        elif self.state == Posture.SITTING_DOWN or self.sit_requested:
            why = "already sitting down"
        elif self.state == Posture.STANDING_UP:
            why = "standing up: sit once it stands"
        else:
            self.sit_requested = True
            return ""
        self.refused += 1
        return why

    def place_targets(self, t: float, feet_B: np.ndarray, p_nom_B: np.ndarray,
                      ground_z_B: float, out: np.ndarray) -> int:
        """Standing up: fill the feet's targets (m, 3) in {B}; returns the stage.

        0: moving out; 1: coming down; 2: down to place_depth below the ground.
        ``ground_z_B``: the ground's height in {B} under the feet [m] (below the body),
        taken on the first call, with the feet's start.
        """
        p = self.params
        if self.start_B is None:
            self.start_B = np.array(feet_B, dtype=float)
            self.ground_z_B = float(ground_z_B)
        ground_z_B = self.ground_z_B
        s = (t - self.since) / p.place_time
        goal = np.array(p_nom_B, dtype=float)
        goal[:, 2] = ground_z_B + p.place_clearance
        blend = min_jerk(s)
        out[:] = self.start_B + (goal - self.start_B) * blend
        # The feet stay at least place_clearance above the ground on the way out.
        out[:, 2] = np.maximum(out[:, 2], ground_z_B + p.place_clearance * min(1.0, 4.0 * s))
        if s < 1.0:
            return 0
        # Then straight down, at the rise speed, to at most place_depth below the ground.
        down = p.rise_speed * (t - self.since - p.place_time)
        deepest = p.place_clearance + p.place_depth
        out[:, 2] = ground_z_B + p.place_clearance - min(down, deepest)
        return 2 if down >= deepest else 1

    def ramp(self, t: float, start: float, end: float) -> float:
        """Return the height set point [m] from ``start`` toward ``end`` at rise_speed."""
        step = self.params.rise_speed * (t - self.since)
        if end >= start:
            return min(end, start + step)
        return max(end, start - step)

    def rest_target(self) -> float:
        return self.rest_height - self.params.rest_depth

    def sat(self, t: float, h: float) -> bool:
        """Sitting down: whether the set point ``h`` has ended settle_time ago."""
        end = self.rest_target()
        reached = self.since + (self.h_start - end) / self.params.rise_speed
        return h <= end + 1e-12 and t - reached >= self.params.settle_time


def feet_below_body(R_WB: np.ndarray, feet_B: np.ndarray) -> np.ndarray:
    """Return each foot's depth below the body along the vertical [m] (m,)."""
    return -(np.asarray(feet_B, dtype=float) @ np.asarray(R_WB, dtype=float)[2])

