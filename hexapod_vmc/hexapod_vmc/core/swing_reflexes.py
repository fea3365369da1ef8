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

import numpy as np

from hexapod_common.jit import kernel

NORMAL, LIFTING, STUBBED = 0, 1, 2


@kernel
def carry_kernel(legs, points_xy, ground_vel_B, dt):  # pragma: no cover - compiled
    """Move the points (m, 2) of ``legs`` by their ground velocities (m, 2) times dt [s]."""
    for leg in legs:
        points_xy[leg, 0] += ground_vel_B[leg, 0] * dt
        points_xy[leg, 1] += ground_vel_B[leg, 1] * dt


class SwingReflexes:
    """Per-foot reflex state of the swing feet (module docstring); one per gait planner."""

    def __init__(self, params, p_nom_B: np.ndarray) -> None:
        self.params = params
        self.p_nom = np.asarray(p_nom_B, dtype=float)
        self.reset()

    def reset(self) -> None:
        self.mode = np.zeros(6, dtype=int)
        self.anchor_xy = np.zeros((6, 2))     # where the foot is held over the ground [m]
        self.lift_z = np.zeros(6)             # the foot's z at lift-off [m]
        self.raise_z = np.full(6, -np.inf)    # the least swing target z after a stub [m]
        self.until = np.zeros(6)              # end of a stub's retraction [s]
        self.stuck_since = np.full(6, np.inf)  # since when the foot has looked stuck [s]
        self.search_since = np.full(6, np.inf)  # since when it has searched downward [s]
        # Counters since the start, for diagnostics, tests and bench/terrain_reflexes.py:
        #: toe stubs detected (all feet) and swings ended by an early touchdown;
        self.stubs = 0
        self.early = 0
        #: foot-ticks in Swing and in Down, and of them: held by lift first, retracting
        #: from a stub, searching downward.
        self.swing_ticks = 0
        self.down_ticks = 0
        self.held_ticks = 0
        self.stubbed_ticks = 0
        self.searching_ticks = 0

    def lift(self, legs, feet_B: np.ndarray) -> None:
        """Hold a tripod entering Lift over the points its feet leave."""
        for leg in legs:
            self.mode[leg] = LIFTING
            self.anchor_xy[leg] = feet_B[leg, :2]
            self.lift_z[leg] = feet_B[leg, 2]
            self.raise_z[leg] = -np.inf
            self.until[leg] = -np.inf
            self.stuck_since[leg] = np.inf
            self.search_since[leg] = np.inf

    def carry(self, legs, ground_vel_B: np.ndarray, dt: float) -> None:
        """Move the held points backward with the ground by ``dt`` [s] (ground_vel_B (6, 2))."""
        carry_kernel(np.asarray(legs), self.anchor_xy, ground_vel_B, float(dt))

    def holding(self, legs) -> bool:
        """Whether a swing foot is still rising first or retracting from a stub."""
        return any(self.mode[leg] != NORMAL for leg in legs)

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

        feet_vel_W_B (6, 3): the feet's velocities over the ground, in {B} [m/s];
        ground_vel_B (6, 2): the ground's velocity under each nominal foot relative to the
        body [m/s]; path_*: the planner's swing path state, restarted at a held foot;
        stub_error: the stub's distance [m] (None: the parameter's).
        """
        p = self.params
        error = p.stub_error if stub_error is None else stub_error
        for leg in legs:
            self.swing_ticks += 1
            if self.mode[leg] == LIFTING:
                risen = feet_B[leg, 2] - self.lift_z[leg] >= p.lift_clearance * step_height
                if risen or elapsed >= p.lift_hold_time:
                    self.mode[leg] = NORMAL
                else:
                    self.held_ticks += 1
                    p_des[leg, :2] = self.anchor_xy[leg]
                    self._restart_path(leg, feet_B, ground_vel_B, path_B, path_rate, path_accel)
                    continue
            if self.mode[leg] == NORMAL:
                d = path_B[leg, :2] - feet_B[leg, :2]
                dist = float(np.hypot(d[0], d[1]))
                stuck = False
                if dist > error:
                    toward = (feet_vel_W_B[leg, 0] * d[0] + feet_vel_W_B[leg, 1] * d[1]) / dist
                    stuck = toward < p.stub_speed
                if not stuck:
                    self.stuck_since[leg] = np.inf
                elif self.stuck_since[leg] == np.inf:
                    self.stuck_since[leg] = t
                if t - self.stuck_since[leg] >= p.stub_delay:
                    self._stub(leg, t, feet_B, d / dist)
            if self.mode[leg] == STUBBED:
                if t < self.until[leg]:
                    self.stubbed_ticks += 1
                    p_des[leg, :2] = self.anchor_xy[leg]
                    self._restart_path(leg, feet_B, ground_vel_B, path_B, path_rate, path_accel)
                else:
                    self.mode[leg] = NORMAL
            if self.raise_z[leg] > p_des[leg, 2]:
                p_des[leg, 2] = self.raise_z[leg]
                down_B[leg, 2] = self.raise_z[leg]

    def down(self, legs, t: float, p_des: np.ndarray, feet_B: np.ndarray, contact) -> None:
        """Lower the Down targets ``p_des`` of feet that reached them in the air, in place.

        A foot that has come within ``search_margin`` of its Down target without reading
        ground contact reaches on downward from then at ``search_speed``, at most
        ``search_depth`` further.
        """
        p = self.params
        for leg in legs:
            self.down_ticks += 1
            if contact[leg]:
                continue
            if (self.search_since[leg] == np.inf
                    and feet_B[leg, 2] <= p_des[leg, 2] + p.search_margin):
                self.search_since[leg] = t
            if self.search_since[leg] < np.inf:
                self.searching_ticks += 1
                p_des[leg, 2] -= min(p.search_depth,
                                     p.search_speed * (t - self.search_since[leg]))

    def _stub(self, leg: int, t: float, feet_B: np.ndarray, toward: np.ndarray) -> None:
        p = self.params
        self.stubs += 1
        self.mode[leg] = STUBBED
        self.stuck_since[leg] = np.inf
        self.until[leg] = t + p.stub_time
        self.anchor_xy[leg] = feet_B[leg, :2] - p.stub_retract * toward
        base = max(feet_B[leg, 2], self.raise_z[leg])
        self.raise_z[leg] = min(self.p_nom[leg, 2] + p.max_swing_rise, base + p.stub_lift)

    @staticmethod
    def _restart_path(leg, feet_B, ground_vel_B, path_B, path_rate, path_accel) -> None:
        path_B[leg, :2] = feet_B[leg, :2]
        path_rate[leg] = ground_vel_B[leg]
        path_accel[leg] = 0.0
