"""The simulator's watchdog: what a motor driver does when the torque commands stop.

Joint PD control (``tau = kp (q_target - q) - kd qdot``, clipped by the actuators) to a
target that moves smoothly (a cosine ramp):

1. over ``engage_ramp`` s from the pose the commands stopped in to the nominal stance
   (config/robot.yaml: every foot under its nominal position), so swing legs come down
   and the robot stands on six legs;
2. holds that stance for ``hold_time`` s;
3. then lowers the body over ``lower_time`` s until it rests at ``sit_height``.

Before the first command ever arrives (the controller is still starting) it only holds
the stance, however long that takes. A robot that rests on its belly (lying at the start,
or sat down: ``engage(..., stay=True)``) is held in the pose it is in instead, never
stood up: a robot that sat down stays down. ROS-free; the simulator node calls it, times in
simulated seconds. Cut from 0.4 and 0.8 m/s walks (test/test_watchdog.py's loop, which
asserts 0.13-0.175 m and under 0.07 m/s) the body stayed between 0.139 and 0.167 m high
while the legs settled, and lowered at 0.060 m/s at most.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from hexapod_common.kinematics import LegKinematics
from hexapod_common.robot_config import RobotConfig


@dataclass(frozen=True)
class HoldParams:
    """Gains and timing of the stand hold (the simulator node's watchdog_* parameters)."""

    kp: float = 10.0            # N*m/rad
    kd: float = 0.1             # N*m*s/rad
    engage_ramp: float = 0.3    # s
    hold_time: float = 5.0      # s
    lower_time: float = 3.0     # s
    sit_height: float = 0.05    # m, body height the lowering ends at


def _smooth(x: float) -> float:
    """Cosine ramp from 0 at x <= 0 to 1 at x >= 1."""
    x = min(1.0, max(0.0, x))
    return 0.5 - 0.5 * math.cos(math.pi * x)


class StandHold:
    """Joint PD to the nominal stance, then down to sitting (module docstring)."""

    def __init__(self, robot: RobotConfig, params: HoldParams | None = None) -> None:
        self.params = params or HoldParams()
        kin = LegKinematics.from_config(robot)
        feet = np.array(robot.nominal_foot_positions, dtype=float)
        self.q_stand = kin.inverse(feet).reshape(-1)
        feet[:, 2] = -self.params.sit_height
        self.q_sit = kin.inverse(feet).reshape(-1)
        self.engaged_at: float | None = None
        self.q_engaged = self.q_stand.copy()
        self.lowering = True
        self.stay = False           # hold q_engaged (a robot on its belly)

    def engage(self, time: float, q: np.ndarray, lower: bool = True, stay: bool = False
               ) -> None:
        """Start holding at ``time`` [s] from joint angles ``q`` (18,).

        ``lower``: sit down after the hold (False before the first command: stand on).
        ``stay``: hold ``q`` itself (the body rests on its belly: it is not stood up).
        """
        self.engaged_at = float(time)
        self.q_engaged = np.asarray(q, dtype=float).copy()
        self.lowering = lower
        self.stay = stay

    def target(self, time: float) -> np.ndarray:
        """Joint angle targets (18,) [rad] at ``time`` [s]."""
        p = self.params
        if self.stay:
            return self.q_engaged
        since = 0.0 if self.engaged_at is None else time - self.engaged_at
        ramp = _smooth(since / p.engage_ramp) if p.engage_ramp > 0 else 1.0
        stand = (1.0 - ramp) * self.q_engaged + ramp * self.q_stand
        if not self.lowering:
            return stand
        down = _smooth((since - p.hold_time) / p.lower_time) if p.lower_time > 0 else float(
            since >= p.hold_time)
        return (1.0 - down) * stand + down * self.q_sit

    def torques(self, time: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Joint torques (18,) [N*m] of the hold at ``time`` (before the actuator limit)."""
        p = self.params
        return p.kp * (self.target(time) - np.asarray(q)) - p.kd * np.asarray(qd)
