"""Fall detection: whether the body is down, from what the robot itself senses.

Not in the thesis, whose robot is never said to fall. A robot that has fallen must not be
driven on as if it walked: the gait planner holds the user's walking commands while it is
down (GaitPlanner), the plan says so (GaitPlan.fallen, GaitCommand.fallen) and the
controller reports it (VmcState.fallen, /diagnostics at ERROR).

The body has fallen when it is tilted more than ``max_tilt`` from upright (the angle
between its z axis and the vertical, from the attitude estimate R_WB) or is lower than
``min_height`` above the feet in contact (from the legs' kinematics: the mean height of
those feet below the body, in the odometry frame's vertical). Both are the scenario
metrics' fall criteria (hexapod_bringup's metrics: 0.6 rad, 0.08 m), measured onboard
instead of against the simulator's ground. It has stood up again once it has been upright
(tilt under half of ``max_tilt``) and at least ``stand_height`` above its feet in contact
for ``recover_time``: after a reset, or (later) a stand-up behaviour.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from hexapod_common.jit import kernel
from hexapod_common.params import param, validate


@kernel
def tilt_and_height_kernel(R_WB, feet_B, contact):  # pragma: no cover - compiled
    """Return the body's tilt from upright [rad] and its height above its feet in contact [m].

    The tilt is the angle between the body's z axis and the vertical (the third row of
    R_WB (3, 3)); the height, the mean height of the feet in contact (feet_B (n, 3) in {B},
    contact (n,)) below the body along the vertical, NaN with none in contact. (Feet past
    the shorter of the two are left out, as zip() would.)
    """
    r0, r1, r2 = R_WB[2, 0], R_WB[2, 1], R_WB[2, 2]
    c = r2 if r2 < 1.0 else 1.0         # min(1, max(-1, r2)) as Python orders it
    c = c if c > -1.0 else -1.0
    tilt = math.acos(c)
    depth, n = 0.0, 0
    for i in range(min(feet_B.shape[0], contact.shape[0])):
        if contact[i]:
            depth -= r0 * feet_B[i, 0] + r1 * feet_B[i, 1] + r2 * feet_B[i, 2]
            n += 1
    height = depth / n if n > 0 else math.nan
    return tilt, height


@dataclass(frozen=True)
class FallParams:
    """Fall detection thresholds (the gait planner node's ``fall.*`` parameters)."""

    max_tilt: float = param(0.6, "rad", 0.05, 1.5,
                            doc="a body tilted further from upright (its z axis from the "
                                "vertical) has fallen")
    min_height: float = param(0.08, "m", 0.0, 1.0,
                              doc="a body lower than this above its feet in contact has "
                                  "fallen")
    stand_height: float = param(0.12, "m", 0.0, 1.0,
                                doc="a fallen body stands again once upright and at least "
                                    "this high above its feet in contact for recover_time")
    recover_time: float = param(1.0, "s", 0.0, 60.0,
                                doc="how long a fallen body stands upright and high "
                                    "(stand_height) before walking commands are executed "
                                    "again")


class FallDetector:
    """Latched fall state from one tick's attitude, joint-derived feet and foot switches."""

    def __init__(self, params: FallParams | None = None) -> None:
        self.params = params or FallParams()
        validate(self.params)
        self.reset()

    def reset(self) -> None:
        self.fallen = False
        self.falls = 0                  # falls detected since start-up (or the last reset)
        self.why = ""                   # what the last fall read
        self._upright_since: float | None = None

    def update(self, time: float, R_WB, feet_B, contact) -> bool:
        """Return whether the robot is down at ``time`` [s].

        Args:
            R_WB: (3, 3) body orientation in the odometry frame.
            feet_B: (n, 3) foot positions in {B} [m] (forward kinematics of the joints).
            contact: (n,) foot switches.
        """
        p = self.params
        tilt, height = tilt_and_height_kernel(np.asarray(R_WB, dtype=float),
                                              np.asarray(feet_B, dtype=float),
                                              np.asarray(contact, dtype=np.bool_))
        if not self.fallen:
            if tilt > p.max_tilt or height < p.min_height:
                self.fallen = True
                self.falls += 1
                self.why = (f"tilted {tilt:.2f} rad from upright" if tilt > p.max_tilt
                            else f"body {height:.3f} m above its feet in contact")
                self._upright_since = None
            return self.fallen
        upright = tilt < 0.5 * p.max_tilt and height >= p.stand_height
        if not upright:
            self._upright_since = None
        elif self._upright_since is None:
            self._upright_since = time
        elif time - self._upright_since >= p.recover_time:
            self.fallen = False
        return self.fallen
