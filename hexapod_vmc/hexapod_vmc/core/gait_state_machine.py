"""The walking state machine of thesis §5.3, Fig. 5-3.

States (numbered as published in GaitCommand.walk_state):

    0 DOUBLE_SUPPORT   both tripods in stance (load transferred toward an equal share)
    1 B_LIFT   2 B_SWING   3 B_DOWN     right lobe: tripod A supports, B steps
    4 A_LIFT   5 A_SWING   6 A_DOWN     left lobe: tripod B supports, A steps

Transitions (the trigger events of Fig. 5-3):
- DOUBLE_SUPPORT -> X_LIFT: the load transfer is complete and the lag of the tripod that
  is further behind reaches ``lift_threshold`` (that tripod X is lifted);
- X_LIFT -> X_SWING: every foot of X is off the ground (foot switches), or
  ``lift_timeout`` has passed;
- X_SWING -> X_DOWN: the supporting tripod's lag reaches ``down_threshold`` (the swing
  pod, mirroring it, is that far ahead), or ``swing_timeout`` has passed;
- X_DOWN -> DOUBLE_SUPPORT: every foot of X touches the ground, or ``down_timeout`` has
  passed (then the feet that touch are used);
- X_LIFT or X_SWING -> X_DOWN at once when the body's centre comes closer than
  ``min_support_margin`` to the edge of the supporting tripod's triangle (a stability
  guard the thesis does not need for steady walking; it keeps sudden changes of
  direction, e.g. the diamond of Fig. 6-6, from tipping the robot over).

"Lag" is the distance by which a tripod's virtual pod trails its nominal place along the
commanded motion (see gait_planner). Timeouts keep the machine cycling when a foot
switch never changes; they are reported in GaitCommand.
"""

from __future__ import annotations

from dataclasses import dataclass
import enum


class WalkState(enum.IntEnum):
    DOUBLE_SUPPORT = 0
    B_LIFT = 1
    B_SWING = 2
    B_DOWN = 3
    A_LIFT = 4
    A_SWING = 5
    A_DOWN = 6

    @property
    def swing_tripod(self) -> str | None:
        """"A", "B", or None in double support."""
        return _SWING_TRIPOD[self]

    @property
    def phase(self) -> str:
        """"double_support", "lift", "swing" or "down"."""
        return _PHASE[self]


# By state number (looked up several times per tick).
_SWING_TRIPOD = (None, "B", "B", "B", "A", "A", "A")
_PHASE = ("double_support", "lift", "swing", "down", "lift", "swing", "down")


@dataclass
class TransitionInputs:
    """What the machine looks at in one tick.

    Attributes:
        time: [s].
        lag_a, lag_b: lag of tripod A's and B's pod along the commanded motion [m]
            (0 when no motion is commanded).
        lift_threshold, down_threshold: current thresholds [m].
        swing_feet_down: every foot of the swing tripod reads contact.
        swing_feet_up: no foot of the swing tripod reads contact.
        moving: a motion is commanded (otherwise the robot stands in double support).
        support_margin: distance of the body centre inside the supporting tripod's
            triangle (horizontal, negative outside) [m]; +inf in double support.
        min_support_margin: the stability guard's threshold [m].
    """

    time: float
    lag_a: float
    lag_b: float
    lift_threshold: float
    down_threshold: float
    swing_feet_down: bool
    swing_feet_up: bool
    moving: bool
    support_margin: float = float("inf")
    min_support_margin: float = -float("inf")


class GaitStateMachine:
    """Fig. 5-3 with the load transfer of double support.

    Args:
        transfer_time: time to move the load share from the supporting tripod to an equal
            share after a touchdown [s].
        lift_timeout, swing_timeout, down_timeout: bounds on the stepping states [s].
    """

    def __init__(self, transfer_time: float, lift_timeout: float, swing_timeout: float,
                 down_timeout: float) -> None:
        self.transfer_time = transfer_time
        self.lift_timeout = lift_timeout
        self.swing_timeout = swing_timeout
        self.down_timeout = down_timeout
        self.reset(0.0)

    def reset(self, time: float) -> None:
        self.state = WalkState.DOUBLE_SUPPORT
        self.entered = time
        self.share_start = 0.5     # tripod A's share when double support began
        self.timeouts = 0
        self.cycles = 0            # completed steps (touchdowns)

    def share_a(self, time: float) -> float:
        """Tripod A's share of the body wrench (1: A alone supports, 0: B alone)."""
        s = self.state
        if s == WalkState.DOUBLE_SUPPORT:
            if self.transfer_time <= 0:
                return 0.5
            frac = min(1.0, (time - self.entered) / self.transfer_time)
            return self.share_start + (0.5 - self.share_start) * frac
        return 1.0 if s.swing_tripod == "B" else 0.0

    def _enter(self, state: WalkState, time: float) -> None:
        if state == WalkState.DOUBLE_SUPPORT:
            self.share_start = self.share_a(time)
            self.cycles += 1
        self.state = state
        self.entered = time

    def update(self, x: TransitionInputs) -> WalkState:
        """Advance the machine by one tick; returns the (possibly new) state."""
        s, t = self.state, x.time
        dwell = t - self.entered
        if s == WalkState.DOUBLE_SUPPORT:
            transferred = self.transfer_time <= 0 or dwell >= self.transfer_time
            if x.moving and transferred:
                behind = "A" if x.lag_a >= x.lag_b else "B"
                if max(x.lag_a, x.lag_b) >= x.lift_threshold:
                    self._enter(WalkState.A_LIFT if behind == "A" else WalkState.B_LIFT, t)
        elif s.phase in ("lift", "swing") and x.support_margin < x.min_support_margin:
            self._enter(WalkState(int(s) + (2 if s.phase == "lift" else 1)), t)
        elif s.phase == "lift":
            if x.swing_feet_up or dwell >= self.lift_timeout:
                self.timeouts += not x.swing_feet_up
                self._enter(WalkState(int(s) + 1), t)
        elif s.phase == "swing":
            support_lag = x.lag_a if s.swing_tripod == "B" else x.lag_b
            if support_lag >= x.down_threshold or dwell >= self.swing_timeout:
                self.timeouts += support_lag < x.down_threshold
                self._enter(WalkState(int(s) + 1), t)
        elif s.phase == "down":
            if x.swing_feet_down or dwell >= self.down_timeout:
                self.timeouts += not x.swing_feet_down
                self._enter(WalkState.DOUBLE_SUPPORT, t)
        return self.state
