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

import numpy as np

from hexapod_common.jit import kernel, state_field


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


# The machine's state vector (GaitStateMachine.vector; machine_step_kernel): the state
# number, when it was entered [s], tripod A's share when double support began, the
# timeouts, the completed steps and the stability guard's firings so far, and the
# machine's four times [s] (transfer_time, lift_timeout, swing_timeout, down_timeout).
(M_STATE, M_ENTERED, M_SHARE_START, M_TIMEOUTS, M_CYCLES, M_GUARDS, M_TRANSFER,
 M_LIFT_TIMEOUT, M_SWING_TIMEOUT, M_DOWN_TIMEOUT) = range(10)


@kernel
def machine_share_a_kernel(mv, time):  # pragma: no cover - compiled
    """Tripod A's share of the body wrench at ``time`` [s] (GaitStateMachine.share_a)."""
    s = int(mv[M_STATE])
    if s == 0:
        if mv[M_TRANSFER] <= 0:
            return 0.5
        frac = (time - mv[M_ENTERED]) / mv[M_TRANSFER]
        frac = frac if frac < 1.0 else 1.0          # Python's min(1.0, frac)
        return mv[M_SHARE_START] + (0.5 - mv[M_SHARE_START]) * frac
    return 1.0 if s <= 3 else 0.0                   # B swings in 1-3: A alone supports


@kernel
def _machine_enter(mv, state, time):  # pragma: no cover - compiled
    if state == 0:
        mv[M_SHARE_START] = machine_share_a_kernel(mv, time)
        mv[M_CYCLES] += 1.0
    mv[M_STATE] = float(state)
    mv[M_ENTERED] = time


@kernel
def machine_step_kernel(mv, t, lag_a, lag_b, lift_threshold, down_threshold,
                        swing_feet_down, swing_feet_up, moving, support_margin,
                        min_support_margin):  # pragma: no cover - compiled
    """Advance the machine's state vector ``mv`` by one tick; returns the state number.

    The transitions of the module docstring (TransitionInputs names the inputs).
    """
    s = int(mv[M_STATE])
    dwell = t - mv[M_ENTERED]
    lift = s == 1 or s == 4
    swing = s == 2 or s == 5
    if s == 0:
        transferred = mv[M_TRANSFER] <= 0 or dwell >= mv[M_TRANSFER]
        if moving and transferred:
            most = lag_b if lag_b > lag_a else lag_a        # Python's max(lag_a, lag_b)
            if most >= lift_threshold:
                _machine_enter(mv, 4 if lag_a >= lag_b else 1, t)
    elif (lift or swing) and support_margin < min_support_margin:
        mv[M_GUARDS] += 1.0
        _machine_enter(mv, s + (2 if lift else 1), t)
    elif lift:
        if swing_feet_up or dwell >= mv[M_LIFT_TIMEOUT]:
            if not swing_feet_up:
                mv[M_TIMEOUTS] += 1.0
            _machine_enter(mv, s + 1, t)
    elif swing:
        support_lag = lag_a if s <= 3 else lag_b
        if support_lag >= down_threshold or dwell >= mv[M_SWING_TIMEOUT]:
            if support_lag < down_threshold:
                mv[M_TIMEOUTS] += 1.0
            _machine_enter(mv, s + 1, t)
    else:
        if swing_feet_down or dwell >= mv[M_DOWN_TIMEOUT]:
            if not swing_feet_down:
                mv[M_TIMEOUTS] += 1.0
            _machine_enter(mv, 0, t)
    return int(mv[M_STATE])


class GaitStateMachine:
    """Fig. 5-3 with the load transfer of double support.

    The state lives in one vector (``vector``, the M_* indices) that the compiled tick
    (machine_step_kernel) advances: the gait planner's compiled tripod tick advances the
    same vector. The attributes below read and write it.

    Args:
        transfer_time: time to move the load share from the supporting tripod to an equal
            share after a touchdown [s].
        lift_timeout, swing_timeout, down_timeout: bounds on the stepping states [s].
    """

    state = state_field(M_STATE, WalkState, "the state (WalkState)")
    entered = state_field(M_ENTERED, float, "when the state was entered [s]")
    share_start = state_field(M_SHARE_START, float,
                                "tripod A's share when double support began")
    timeouts = state_field(M_TIMEOUTS, int, "state timeouts so far")
    cycles = state_field(M_CYCLES, int, "completed steps (touchdowns)")
    guards = state_field(M_GUARDS, int,
                           "steps put down early by the stability guard (min_support_margin)")
    transfer_time = state_field(M_TRANSFER, float, "[s]")
    lift_timeout = state_field(M_LIFT_TIMEOUT, float, "[s]")
    swing_timeout = state_field(M_SWING_TIMEOUT, float, "[s]")
    down_timeout = state_field(M_DOWN_TIMEOUT, float, "[s]")

    def __init__(self, transfer_time: float, lift_timeout: float, swing_timeout: float,
                 down_timeout: float) -> None:
        self.vector = np.zeros(10)
        self.transfer_time = transfer_time
        self.lift_timeout = lift_timeout
        self.swing_timeout = swing_timeout
        self.down_timeout = down_timeout
        self.reset(0.0)

    def reset(self, time: float) -> None:
        self.state = WalkState.DOUBLE_SUPPORT
        self.entered = time
        self.share_start = 0.5
        self.timeouts = 0
        self.cycles = 0
        self.guards = 0

    def share_a(self, time: float) -> float:
        """Tripod A's share of the body wrench (1: A alone supports, 0: B alone)."""
        return machine_share_a_kernel(self.vector, float(time))

    def update(self, x: TransitionInputs) -> WalkState:
        """Advance the machine by one tick; returns the (possibly new) state."""
        return WalkState(machine_step_kernel(
            self.vector, float(x.time), float(x.lag_a), float(x.lag_b),
            float(x.lift_threshold), float(x.down_threshold), bool(x.swing_feet_down),
            bool(x.swing_feet_up), bool(x.moving), float(x.support_margin),
            float(x.min_support_margin)))
