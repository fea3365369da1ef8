"""Swing reflexes for terrain (not in the thesis): lift first, toe stub, early and late touchdown.

The thesis walks on flat ground: its swing target jumps to the mirror place as Swing
begins, and a swing foot is put down at a fixed depth. On a step, an obstacle or stairs a
foot that stands at the foot of a face is then pulled into the face by its swing spring
(300 N/m): friction on the face holds it, the foot never rises, and the robot stalls at
the face or trips. With ``terrain_reflexes`` the gait planner hands its swing targets
to :class:`SwingReflexes`, which changes them per foot, from the legs' own kinematics
only (a blind robot: no map, no vision, and no force sensing beyond the foot switches,
which read a vertical load and so miss a toe against a face):

- **Lift first.** From Lift until the foot has risen ``lift_clearance`` of the step height
  above the point it left (or for at most ``lift_hold_time`` of Swing), its x, y target
  stays over that point of the ground (it moves backward with the ground, relative to the
  body), so the foot rises before it moves forward. The swing path then starts from the
  foot, moving with the ground.
- **Toe stub.** A foot in Swing whose path point is more than ``stub_error`` ahead of it
  while it moves toward the path slower than ``stub_speed`` over the ground is stubbed:
  its target steps ``stub_retract`` back from the foot and ``stub_lift`` above it (at most
  ``max_swing_rise`` above its nominal place) for ``stub_time``; then the path goes on
  from the foot, and the raised height holds for the rest of the swing (the Down target
  descends from it).
- **Early touchdown.** In the second half of a swing, when every swing foot reads ground
  contact, the swing ends (the planner passes the down threshold at once), and Down
  hands the feet to the stance distribution. (Holding each foot that touches there and
  handing it over at once, alone, made the 4 cm step down fall: feet that scuffed the
  edge were put in stance on it.)
- **Late touchdown.** In Down, a foot that has come within ``search_margin`` of the
  thesis' Down target without touching the ground reaches on downward at
  ``search_speed``, at most ``search_depth`` further.

Frames: everything is in the body frame {B} [m], like the planner's targets; velocities
over the ground are the feet's velocities relative to the body plus the body's twist.
"""

from __future__ import annotations

import math

import numpy as np

from hexapod_common.jit import kernel, state_field

NORMAL, LIFTING, STUBBED = 0, 1, 2


@kernel
def carry_kernel(legs, points_xy, ground_vel_B, dt):  # pragma: no cover - compiled
    """Move the points (m, 2) of ``legs`` by their ground velocities (m, 2) times dt [s]."""
    for leg in legs:
        points_xy[leg, 0] += ground_vel_B[leg, 0] * dt
        points_xy[leg, 1] += ground_vel_B[leg, 1] * dt


# The parameter vector of the compiled reflexes (SwingReflexes._vector) and their counters.
(LIFT_CLEARANCE, LIFT_HOLD_TIME, STUB_SPEED, STUB_DELAY, STUB_TIME, STUB_RETRACT, STUB_LIFT,
 MAX_SWING_RISE, SEARCH_MARGIN, SEARCH_SPEED, SEARCH_DEPTH) = range(11)
(STUBS, EARLY, SWING_TICKS, DOWN_TICKS, HELD_TICKS, STUBBED_TICKS,
 SEARCHING_TICKS) = range(7)
COUNTERS = ("stubs", "early", "swing_ticks", "down_ticks", "held_ticks", "stubbed_ticks",
            "searching_ticks")


@kernel
def reflex_swing_kernel(legs, t, elapsed, p_des, down_B, feet_B, feet_vel_W_B, ground_vel_B,
                        step_height, path_B, path_rate, path_accel, stub_error, mode,
                        anchor_xy, lift_z, raise_z, until, stuck_since, p_nom, prm,
                        counts):  # pragma: no cover - compiled
    """SwingReflexes.swing on its state arrays; ``prm``: the parameter vector (above).

    Python's max(a, b) and min(a, b) are written out in its order (a unless b is larger,
    or smaller), so the results are those of the rule in plain Python to the bit.
    """
    for leg in legs:
        counts[SWING_TICKS] += 1
        if mode[leg] == LIFTING:
            risen = feet_B[leg, 2] - lift_z[leg] >= prm[LIFT_CLEARANCE] * step_height
            if risen or elapsed >= prm[LIFT_HOLD_TIME]:
                mode[leg] = NORMAL
            else:
                counts[HELD_TICKS] += 1
                p_des[leg, 0], p_des[leg, 1] = anchor_xy[leg, 0], anchor_xy[leg, 1]
                _restart_path(leg, feet_B, ground_vel_B, path_B, path_rate, path_accel)
                continue
        if mode[leg] == NORMAL:
            dx, dy = path_B[leg, 0] - feet_B[leg, 0], path_B[leg, 1] - feet_B[leg, 1]
            dist = math.hypot(dx, dy)
            stuck = False
            if dist > stub_error:
                toward = (feet_vel_W_B[leg, 0] * dx + feet_vel_W_B[leg, 1] * dy) / dist
                stuck = toward < prm[STUB_SPEED]
            if not stuck:
                stuck_since[leg] = math.inf
            elif stuck_since[leg] == math.inf:
                stuck_since[leg] = t
            if t - stuck_since[leg] >= prm[STUB_DELAY]:
                # Stubbed: step back from the foot, away from its path point, and up.
                counts[STUBS] += 1
                mode[leg] = STUBBED
                stuck_since[leg] = math.inf
                until[leg] = t + prm[STUB_TIME]
                anchor_xy[leg, 0] = feet_B[leg, 0] - prm[STUB_RETRACT] * (dx / dist)
                anchor_xy[leg, 1] = feet_B[leg, 1] - prm[STUB_RETRACT] * (dy / dist)
                base = feet_B[leg, 2]
                if raise_z[leg] > base:
                    base = raise_z[leg]
                top, up = p_nom[leg, 2] + prm[MAX_SWING_RISE], base + prm[STUB_LIFT]
                raise_z[leg] = up if up < top else top
        if mode[leg] == STUBBED:
            if t < until[leg]:
                counts[STUBBED_TICKS] += 1
                p_des[leg, 0], p_des[leg, 1] = anchor_xy[leg, 0], anchor_xy[leg, 1]
                _restart_path(leg, feet_B, ground_vel_B, path_B, path_rate, path_accel)
            else:
                mode[leg] = NORMAL
        if raise_z[leg] > p_des[leg, 2]:
            p_des[leg, 2] = raise_z[leg]
            down_B[leg, 2] = raise_z[leg]


@kernel
def reflex_down_kernel(legs, t, p_des, feet_B, contact, search_since, prm,
                       counts):  # pragma: no cover - compiled
    """SwingReflexes.down on its state arrays (as reflex_swing_kernel)."""
    for leg in legs:
        counts[DOWN_TICKS] += 1
        if contact[leg]:
            continue
        if search_since[leg] == math.inf and feet_B[leg, 2] <= p_des[leg, 2] + prm[SEARCH_MARGIN]:
            search_since[leg] = t
        if search_since[leg] < math.inf:
            counts[SEARCHING_TICKS] += 1
            reach = prm[SEARCH_SPEED] * (t - search_since[leg])
            p_des[leg, 2] -= reach if reach < prm[SEARCH_DEPTH] else prm[SEARCH_DEPTH]


@kernel
def reflex_lift_kernel(leg, feet_B, mode, anchor_xy, lift_z, raise_z, until, stuck_since,
                       search_since):  # pragma: no cover - compiled
    """SwingReflexes.lift of one leg on its state arrays: held over the point it leaves."""
    mode[leg] = LIFTING
    anchor_xy[leg, 0], anchor_xy[leg, 1] = feet_B[leg, 0], feet_B[leg, 1]
    lift_z[leg] = feet_B[leg, 2]
    raise_z[leg] = -math.inf
    until[leg] = -math.inf
    stuck_since[leg] = math.inf
    search_since[leg] = math.inf


@kernel
def _restart_path(leg, feet_B, ground_vel_B, path_B, path_rate,
                  path_accel):  # pragma: no cover - compiled
    """Restart the swing path of ``leg`` at its foot, moving with the ground."""
    path_B[leg, 0], path_B[leg, 1] = feet_B[leg, 0], feet_B[leg, 1]
    path_rate[leg, 0], path_rate[leg, 1] = ground_vel_B[leg, 0], ground_vel_B[leg, 1]
    path_accel[leg, 0], path_accel[leg, 1] = 0.0, 0.0


class SwingReflexes:
    """Per-foot reflex state of the swing feet (module docstring); one per gait planner."""

    def __init__(self, params, p_nom_B: np.ndarray) -> None:
        self.params = params
        self.p_nom = np.asarray(p_nom_B, dtype=float)
        self._vector_of = None                # the params _prm was built from
        self.reset()

    def reset(self) -> None:
        m = len(self.p_nom)
        self.mode = np.zeros(m, dtype=int)
        self.anchor_xy = np.zeros((m, 2))     # where the foot is held over the ground [m]
        self.lift_z = np.zeros(m)             # the foot's z at lift-off [m]
        self.raise_z = np.full(m, -np.inf)    # the least swing target z after a stub [m]
        self.until = np.zeros(m)              # end of a stub's retraction [s]
        self.stuck_since = np.full(m, np.inf)  # since when the foot has looked stuck [s]
        self.search_since = np.full(m, np.inf)  # since when it has searched downward [s]
        # Counters since the start, for diagnostics, tests and bench/terrain_reflexes.py
        # (COUNTERS, read and written as attributes): toe stubs detected (all feet) and
        # swings ended by an early touchdown; foot-ticks in Swing and in Down, and of them:
        # held by lift first, retracting from a stub, searching downward.
        self._counts = np.zeros(len(COUNTERS), dtype=np.int64)

    def _vector(self) -> np.ndarray:
        """Return the compiled reflexes' parameter vector, rebuilt when the params change."""
        p = self.params
        if self._vector_of is not p:
            self._prm = np.array([
                p.lift_clearance, p.lift_hold_time, p.stub_speed, p.stub_delay, p.stub_time,
                p.stub_retract, p.stub_lift, p.max_swing_rise, p.search_margin,
                p.search_speed, p.search_depth], dtype=float)
            self._vector_of = p
        return self._prm

    def lift(self, legs, feet_B: np.ndarray) -> None:
        """Hold a tripod entering Lift over the points its feet leave."""
        for leg in legs:
            reflex_lift_kernel(int(leg), np.asarray(feet_B, dtype=float), self.mode,
                               self.anchor_xy, self.lift_z, self.raise_z, self.until,
                               self.stuck_since, self.search_since)

    def carry(self, legs, ground_vel_B: np.ndarray, dt: float) -> None:
        """Move the held points backward with the ground by ``dt`` [s] (ground_vel_B (6, 2))."""
        carry_kernel(np.asarray(legs), self.anchor_xy, ground_vel_B, float(dt))

    def holding(self, legs) -> bool:
        """Whether a swing foot is still rising first or retracting from a stub."""
        return any(self.mode[np.asarray(legs)].tolist())        # NORMAL is 0

    def early_touchdown(self, legs, contact, phase: float) -> bool:
        """Whether a swing should end now: past half of it, every swing foot reads contact."""
        if phase < 0.5 or not all(bool(contact[leg]) for leg in legs):
            return False
        self.early += 1
        return True

    def swing(self, legs, t: float, elapsed: float, p_des: np.ndarray, down_B: np.ndarray,
              feet_B: np.ndarray, feet_vel_W_B: np.ndarray, ground_vel_B: np.ndarray,
              step_height: float, path_B: np.ndarray, path_rate: np.ndarray,
              path_accel: np.ndarray, stub_error: float | None = None) -> None:
        """Change the Swing targets ``p_des`` (and the Down start ``down_B``) in place.

        feet_vel_W_B (m, 3): the feet's velocities over the ground, in {B} [m/s];
        ground_vel_B (6, 2): the ground's velocity under each nominal foot relative to the
        body [m/s]; path_*: the planner's swing path state, restarted at a held foot;
        stub_error: the stub's distance [m] (None: the parameter's).
        """
        error = self.params.stub_error if stub_error is None else stub_error
        reflex_swing_kernel(np.asarray(legs), float(t), float(elapsed), p_des, down_B, feet_B,
                            feet_vel_W_B, ground_vel_B, float(step_height), path_B, path_rate,
                            path_accel, float(error), self.mode, self.anchor_xy, self.lift_z,
                            self.raise_z, self.until, self.stuck_since, self.p_nom,
                            self._vector(), self._counts)

    def down(self, legs, t: float, p_des: np.ndarray, feet_B: np.ndarray, contact) -> None:
        """Lower the Down targets ``p_des`` of feet that reached them in the air, in place.

        A foot that has come within ``search_margin`` of its Down target without reading
        ground contact reaches on downward from then at ``search_speed``, at most
        ``search_depth`` further.
        """
        reflex_down_kernel(np.asarray(legs), float(t), p_des, feet_B,
                           np.asarray(contact, dtype=np.bool_), self.search_since,
                           self._vector(), self._counts)


for _i, _name in enumerate(COUNTERS):
    setattr(SwingReflexes, _name, state_field(_i, int, f"the {_name} counter (reset: 0)",
                                              "_counts"))
