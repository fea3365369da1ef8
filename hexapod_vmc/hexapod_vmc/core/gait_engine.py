"""The walk of any gait of gait_schedule, leg by leg (not in the thesis; its tripod: Fig. 5-3).

The thesis walks one gait, the tripod, with the state machine of its Fig. 5-3
(gait_state_machine); the gait planner keeps it for the tripod. :class:`GaitEngine`
walks any other gait (ripple, wave, a custom one: config/gaits) from its schedule: a cycle
phase runs, and each leg lifts off once the phase has passed its offset and swings for
``1 - duty`` of the cycle. The same few laws hold for every gait and speed:

- **The clock.** The phase runs at the rate that gives the fastest stance foot (turning:
  an outer one) the stride of the thesis' rule (half stride ``D = clip(stance_time |u| /
  2, min_step, max_step)`` for its speed |u| relative to the body), but never so fast that
  a swing is shorter than ``swing_time``: rate ``r = min(duty |u| / (2 D), (1 - duty) /
  swing_time)``. A gait's top speed, the fastest a foot may move, is then ``2 max_step (1
  - duty) / (duty swing_time)`` (:func:`top_speed`); the planner limits the commanded
  speed and turn rate so that no foot is faster (:func:`command_limits`). The phase waits
  (does not run) while a foot whose swing is over has not found the ground, while a swing
  reflex holds a foot (lift first, a stub's retraction: as the tripod's swing waits), and
  while a leg whose turn has come still carries load.
- **Load share.** Each foot in stance has a load share (the admissible distribution's
  bound and weight, admissible_distribution) that rises from 0 at touchdown to 1 in
  ``transfer_time`` and falls back to 0 in ``transfer_time`` before its lift-off, so its
  force comes and goes continuously. A foot starts to unload only while at least three
  other feet carry a full share with the body centre ``min_support_margin`` inside their
  support polygon; until then its lift-off waits, for at most ``lift_timeout`` (then it
  unloads anyway; counted in ``timeouts``), and the clock with it unless another foot is
  in its swing (which must go on to land). This bookkeeping is compiled
  (stance_legs_kernel).
- **Swing.** A lifting foot rises first (with ``terrain_reflexes``: its x, y held until
  ``lift_clearance`` of the step height or ``lift_hold_time``); its x, y follow the
  planner's minimum-jerk swing path (swing_path_kernel) to a place ahead of its nominal
  place along its motion by half the ground its stance will cover (``|u_k| duty / (2 r)``
  for its own speed |u_k|), moved by the capture step; it gets there, moving with the
  ground, at ``LAND`` (0.6) of the swing and then moves with the ground, its damper acting
  on its velocity over it (``landing``, as in the tripod's Down). Its height is
  ``step_height`` above its nominal place for the first half of the swing and comes down
  to the nominal place's height at its end (a half cosine). With
  ``terrain_reflexes`` the reflexes of swing_reflexes act on it (lift first, toe stub,
  late touchdown); a swing shorter than twice ``stub_error`` stubs at half its length (at
  least 1 cm).
- **Touchdown.** A swing foot that reads contact in the second half of its swing is
  down (stance, share 0 rising), unless it is further than the stub distance from its
  path point (a toe held by a face) or a reflex holds it: foot switches also read a toe
  against a face. A foot at the end of its swing in the air is lowered with the ground's
  motion (Down: at most ``landing_speed``, to ``down_depth`` below its nominal place, then
  the late-touchdown search) until it touches, or for ``down_timeout`` (a timeout).
- **Standing.** With no motion commanded no foot lifts (a leg whose turn comes stays down
  and lifts at its next turn); feet in the air finish their swings.

Frames: {B} (the body frame) for the feet, as the planner's targets; [m], [s].
"""

from __future__ import annotations

import math

import numpy as np

from hexapod_common.jit import kernel

from .gait_schedule import Gait

STANCE, SWING, DOWN, OUT = 0, 1, 2, 3
#: A leg out of service is held this high above its nominal place [m].
OUT_LIFT = 0.05
#: The part of a swing after which its foot moves with the ground, coming down [-].
LAND = 0.6


@kernel
def polygon_margin_kernel(points, rows, n):  # pragma: no cover - compiled
    """Signed distance [m] of the origin inside the convex hull of points[rows[:n], :2].

    Positive inside, negative outside, -inf for fewer than three points or no area. An
    edge of the hull is a pair with every other point on its left or on it (a few dozen
    pairs for six feet).
    """
    if n < 3:
        return -math.inf
    area = 0.0                  # twice the largest triangle's area: none, a line
    for a in range(n):
        for b in range(a + 1, n):
            for c in range(b + 1, n):
                pa, pb, pc = rows[a], rows[b], rows[c]
                area = max(area, abs((points[pb, 0] - points[pa, 0])
                                     * (points[pc, 1] - points[pa, 1])
                                     - (points[pb, 1] - points[pa, 1])
                                     * (points[pc, 0] - points[pa, 0])))
    if area < 1e-12:
        return -math.inf
    margin = math.inf
    edges = 0
    for a in range(n):
        ax, ay = points[rows[a], 0], points[rows[a], 1]
        for b in range(n):
            if a == b:
                continue
            bx, by = points[rows[b], 0], points[rows[b], 1]
            ex, ey = bx - ax, by - ay
            length = math.hypot(ex, ey)
            if length < 1e-12:
                continue
            hull = True
            for c in range(n):
                cx, cy = points[rows[c], 0], points[rows[c], 1]
                if ex * (cy - ay) - ey * (cx - ax) < -1e-12 * length:
                    hull = False
                    break
            if hull:
                edges += 1
                margin = min(margin, (ex * (0.0 - ay) - ey * (0.0 - ax)) / length)
    return margin if edges >= 3 else -math.inf


@kernel
def stance_legs_kernel(mode, share, unloading, due_since, since, liftoff_B, path_B, path_rate,
                       path_accel, leg_phase, swing_len, rate, dt, t, transfer_time,
                       lift_timeout, min_margin, feet_B, lifts,
                       lifted):  # pragma: no cover - compiled
    """Run the stance feet's part of a tick (the module docstring's load share, lift-off).

    In place: which stance legs start to unload, the shares' ramps, and the lift-off of
    unloaded legs whose turn has come (mode, since, liftoff_B and the swing path's start;
    lifted (m,) marks them). leg_phase (m,): each leg's phase since its lift-off offset.
    Returns (the clock waits, timeouts).
    """
    m = mode.shape[0]
    rows = np.empty(m, dtype=np.int64)
    if not lifts:
        for i in range(m):
            unloading[i] = False            # standing: no foot lifts
    for i in range(m):
        if mode[i] != STANCE or unloading[i] or not lifts:
            continue
        lift_in = (1.0 - leg_phase[i]) / max(rate, 1e-9) if leg_phase[i] > 0.0 else 0.0
        if lift_in > max(transfer_time, dt) and leg_phase[i] >= swing_len:
            continue                        # not its turn yet
        if 0.5 * swing_len < leg_phase[i] < swing_len:
            continue                        # its turn passed long ago (it stood): the next
        n = 0
        for j in range(m):
            if (j != i and mode[j] == STANCE and not unloading[j]
                    and share[j] >= 1.0 - 1e-9):
                rows[n] = j
                n += 1
        if n >= 3 and polygon_margin_kernel(feet_B, rows, n) >= min_margin:
            unloading[i] = True
    ramp = 1.0 if transfer_time <= 0 else dt / transfer_time
    swinging = False
    for i in range(m):
        if mode[i] != STANCE:
            share[i] = 0.0
            swinging = swinging or mode[i] == SWING
        elif unloading[i]:
            share[i] = max(0.0, share[i] - ramp)
        else:
            share[i] = min(1.0, share[i] + ramp)
    hold = False
    timeouts = 0
    for i in range(m):
        if mode[i] != STANCE:
            continue
        # Due once the phase has passed its lift-off (at most half a swing ago).
        if not (lifts and leg_phase[i] < 0.5 * swing_len):
            due_since[i] = math.inf
            continue
        if not unloading[i]:
            # Its turn, but the other feet do not carry the body yet: unless a swing under
            # way must go on to land, the clock waits, for at most lift_timeout (then the
            # foot unloads anyway, a timeout).
            due_since[i] = min(due_since[i], t)
            if t - due_since[i] >= lift_timeout:
                unloading[i] = True
                timeouts += 1
            hold = hold or not swinging
            continue
        if share[i] > 0.0:
            hold = True                     # still carrying load: the clock waits
            continue
        mode[i] = SWING
        unloading[i] = False
        due_since[i] = math.inf
        since[i] = t
        for c in range(3):
            liftoff_B[i, c] = feet_B[i, c]
        for c in range(2):
            path_B[i, c] = feet_B[i, c]
            path_rate[i, c] = 0.0
            path_accel[i, c] = 0.0
        lifted[i] = True
    return hold, timeouts


def support_polygon_margin(points_xy: np.ndarray) -> float:
    """Signed distance [m] of the origin inside the convex hull of points (k, 2).

    Positive inside, negative outside, -inf for fewer than three points or a degenerate hull.
    The reference for polygon_margin_kernel (a monotone chain hull instead of its pairs).
    """
    pts = sorted(map(tuple, np.asarray(points_xy, dtype=float)))
    if len(pts) < 3:
        return -math.inf

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for q in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], q) <= 0:
            lower.pop()
        lower.append(q)
    for q in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], q) <= 0:
            upper.pop()
        upper.append(q)
    hull = lower[:-1] + upper[:-1]           # counter-clockwise
    if len(hull) < 3:
        return -math.inf
    margin = math.inf
    for i in range(len(hull)):
        (ax, ay), (bx, by) = hull[i], hull[(i + 1) % len(hull)]
        ex, ey = bx - ax, by - ay
        n = math.hypot(ex, ey)
        if n < 1e-12:
            continue
        margin = min(margin, (ex * (0.0 - ay) - ey * (0.0 - ax)) / n)
    return margin


def half_stride(p, speed: float) -> float:
    """Return the thesis' half stride D [m] for a foot ``speed`` [m/s] (GaitParams ``p``).

    ``D = clip(stance_time |speed| / 2, min_step, max_step)``.
    """
    return min(p.max_step, max(p.min_step, 0.5 * p.stance_time * speed))


def top_speed(gait: Gait, max_step: float, swing_time: float) -> float:
    """Return the fastest foot speed [m/s] a gait walks, half strides <= ``max_step``."""
    return 2.0 * max_step * (1.0 - gait.duty) / (gait.duty * swing_time)


def command_limits(top: float, p_nom_B: np.ndarray, heading: float,
                   turn_rate: float) -> tuple[float, float]:
    """Return (speed, turn rate) limits [m/s, rad/s] that keep every foot under ``top``.

    A stance foot at p moves relative to the body at -(v + w x p) for a body velocity v of
    ``speed`` along ``heading`` and a turn rate w; no foot may be faster than ``top`` (a
    gait's top_speed). The turn rate alone allows ``top / max |p|``; at a turn rate within
    it, the largest speed is the least over the feet of the root of
    ``|v u + w x p| = top``.
    """
    p = np.asarray(p_nom_B, dtype=float)[:, :2]
    turn_limit = top / float(np.hypot(p[:, 0], p[:, 1]).max())
    w = max(-turn_limit, min(turn_limit, turn_rate))
    ux, uy = math.cos(heading), math.sin(heading)
    speed = math.inf
    for px, py in p:
        cx, cy = -w * py, w * px               # w x p
        b = ux * cx + uy * cy
        disc = b * b - (cx * cx + cy * cy) + top * top
        speed = min(speed, max(0.0, -b + math.sqrt(max(disc, 0.0))))
    return float(speed), float(turn_limit)


class GaitEngine:
    """Per-leg stepping of one gait (module docstring); one per gait planner.

    Args:
        gait: the gait walked (switched with :meth:`switch`).
        p_nom_B: (m, 3) nominal foot positions in {B} [m].
    """

    def __init__(self, gait: Gait, p_nom_B: np.ndarray) -> None:
        self.gait = gait
        self.p_nom = np.asarray(p_nom_B, dtype=float)
        self.offsets = np.asarray(gait.offsets, dtype=float)
        m = len(self.p_nom)
        self.mode = np.full(m, STANCE)
        self.share = np.ones(m)
        self.unloading = np.zeros(m, dtype=bool)
        self.since = np.zeros(m)          # when each leg entered its mode [s]
        self.liftoff_B = self.p_nom.copy()
        self.down_B = self.p_nom.copy()
        self.phase = 0.0
        self.touchdowns = 0               # feet put down since the start
        self.timeouts = 0                 # Down and lift-off timeouts since the start
        self.holds = 0                    # ticks the clock waited
        self.progress = np.full(m, np.nan)
        self.targets = self.p_nom.copy()  # each swing foot's last Swing target [m]
        self.goals = self.p_nom.copy()    # and its touchdown place [m]
        self.lifting = True               # False: no foot lifts (a switch to the tripod)
        self.due_since = np.full(m, math.inf)  # since when a leg's lift-off has waited [s]
        self.out = np.zeros(m, dtype=bool)  # legs asked out of service (set_out)

    def start(self, gait: Gait, phase: float, time: float, share: np.ndarray) -> None:
        """Take over with every foot down (from the tripod state machine's double support)."""
        self.gait, self.offsets, self.phase = gait, np.asarray(gait.offsets, float), phase
        self.mode[:] = STANCE
        self.share[:] = np.clip(share, 0.0, 1.0)
        self.unloading[:] = False
        self.since[:] = time
        self.progress[:] = np.nan

    def switch(self, gait: Gait, phase: float) -> None:
        """Walk on in ``gait`` from ``phase`` (gait_schedule.switch_phase_from chose it)."""
        self.gait, self.offsets, self.phase = gait, np.asarray(gait.offsets, float), phase

    def all_down(self) -> bool:
        """Whether every leg in service is in stance."""
        return bool(np.all((self.mode == STANCE) | (self.mode == OUT)))

    def set_out(self, i: int, out: bool, t: float) -> None:
        """Take leg i out of service (it unloads, lifts and is held) or put it back (down)."""
        self.out[i] = out
        if not out and self.mode[i] == OUT:
            self.mode[i], self.since[i] = DOWN, t
            self.down_B[i] = self.targets[i]

    @staticmethod
    def rate(duty: float, speed: float, stride: float, swing_time: float) -> float:
        """Return the clock's rate [1/s].

        A foot at ``speed`` [m/s] covers ``2 stride`` [m] while the clock runs ``duty``, but
        no swing is shorter than ``swing_time``.
        """
        limit = (1.0 - duty) / swing_time
        if speed <= 1e-9:
            return limit
        return min(limit, speed * duty / (2.0 * stride))

    def step(self, p, t: float, dt: float, feet_B: np.ndarray, contact: np.ndarray,
             feet_vel_W_B: np.ndarray | None, foot_vel: np.ndarray, dirs: np.ndarray,
             moving: bool, step_height: float,
             capture_xy: tuple, reflexes, path_B: np.ndarray, path_rate: np.ndarray,
             path_accel: np.ndarray, path_kernel, targets_kernel):
        """One tick; returns (stance (m,), share (m,), landing (m,), p_des (m, 3)).

        p: GaitParams. feet_B (m, 3) measured feet in {B}; contact (m,) foot switches;
        feet_vel_W_B (m, 3) the feet's velocities over the ground in {B} (reflexes only);
        foot_vel (m, 2) the ground's velocity under each nominal foot relative to the body
        and dirs (m, 2) its direction; moving: a motion is commanded; capture_xy: the
        capture step's offset of the touchdown places [m]; path_*: the planner's swing path
        state (shared with the state machine's swing, so a switch keeps the feet's paths).
        """
        g = self.gait
        duty, swing_len = g.duty, 1.0 - g.duty
        m = len(self.p_nom)
        contact = np.asarray(contact, dtype=bool)
        # The clock from the fastest foot (turning, the outer feet): no stride is longer
        # than the rule's.
        speeds = np.hypot(foot_vel[:, 0], foot_vel[:, 1])
        fastest = float(speeds.max())
        stride = half_stride(p, fastest)
        r = self.rate(duty, fastest if moving else 0.0, stride, p.swing_time)
        leg_phase = np.mod(self.phase - self.offsets, 1.0)
        lifts = moving and self.lifting
        lifted = np.zeros(m, dtype=np.bool_)
        leaving = bool(self.out.any())     # a leg asked out (the bookkeeping below)
        share0 = self.share.copy() if leaving else self.share
        hold, timeouts = stance_legs_kernel(
            self.mode, self.share, self.unloading, self.due_since, self.since, self.liftoff_B,
            path_B, path_rate, path_accel, leg_phase, swing_len, r, dt, t, p.transfer_time,
            p.lift_timeout, p.min_support_margin, feet_B, lifts, lifted)
        self.timeouts += timeouts
        # A leg leaving service unloads (the transfer's ramp), then is out; one in the air
        # is out at once. Out, it is held above its nominal place.
        ramp = 1.0 if p.transfer_time <= 0 else dt / p.transfer_time
        for i in np.flatnonzero(self.out & (self.mode != OUT)) if leaving else ():
            if self.mode[i] == STANCE:
                self.unloading[i] = True
                self.share[i] = max(0.0, share0[i] - ramp)
                if self.share[i] > 0.0:
                    continue
            self.mode[i], self.since[i] = OUT, t
            self.unloading[i] = False
        if reflexes is not None:
            for i in np.flatnonzero(lifted):
                reflexes.lift([i], feet_B)
        # Swing and Down feet.
        p_des = self.p_nom.copy()
        landing = np.zeros(m, dtype=bool)
        goal = self.p_nom.copy()
        # Half the ground the stance will cover (the feet land as far ahead as they will
        # be behind at lift-off).
        ahead = 0.5 * speeds * duty / max(r, 1e-9) if moving else np.zeros(m)
        for i in range(m):
            if self.mode[i] == STANCE:
                self.progress[i] = np.nan
                continue
            if self.mode[i] == OUT:
                self.progress[i] = np.nan
                p_des[i, 2] = self.p_nom[i, 2] + OUT_LIFT
                self.targets[i] = p_des[i]
                continue
            idx = np.array([i])
            if self.mode[i] == SWING:
                lp = leg_phase[i]
                prog = lp / swing_len if lp < swing_len else 1.0
                self.progress[i] = prog
                # A foot that reads contact in the second half of its swing is down, unless
                # it is held back from its path (a toe against a face: a stub).
                blocked = math.hypot(path_B[i, 0] - feet_B[i, 0],
                                     path_B[i, 1] - feet_B[i, 1]) > self._stub_error(p, i)
                held = reflexes is not None and reflexes.holding(idx)
                if contact[i] and prog >= 0.5 and not blocked and not held:
                    if reflexes is not None:
                        reflexes.early += 1
                    self._touch(i, t)
                    continue
                if prog >= 1.0:
                    self.mode[i], self.since[i] = DOWN, t
                    self.down_B[i] = self.targets[i]
                else:
                    if reflexes is not None:
                        reflexes.carry(idx, foot_vel, dt)
                    # Forward on the path until LAND of the swing, then over the ground with
                    # it (the landing: the damper on the velocity over the ground), so the
                    # foot comes down at rest over the place it lands on.
                    rest = (1.0 - LAND) * swing_len / max(r, 1e-9)
                    if prog < LAND:
                        remaining = (LAND - prog) * swing_len / max(r, 1e-9)
                        targets_kernel(idx, self.p_nom, dirs,
                                       float(ahead[i] + speeds[i] * rest),
                                       p.max_foot_offset, step_height, goal)
                        goal[i, 0] += capture_xy[0]
                        goal[i, 1] += capture_xy[1]
                        self.goals[i] = goal[i]
                        path_kernel(idx, path_B, path_rate, path_accel, goal, foot_vel, dt,
                                    remaining)
                    else:
                        path_B[i, :2] += foot_vel[i] * dt
                        path_rate[i] = foot_vel[i]
                        path_accel[i] = 0.0
                        landing[i] = True
                    p_des[i, :2] = path_B[i, :2] + p.path_lead * path_rate[i]
                    # Up at once, level for the first half, then down to the ground at the
                    # swing's end (a half cosine: coming to rest over it).
                    frac = 1.0 if prog < 0.5 else 0.5 * (1.0 + math.cos(
                        math.pi * min(1.0, (prog - 0.5) / 0.5)))
                    p_des[i, 2] = self.p_nom[i, 2] + step_height * frac
                    if reflexes is not None:
                        down = self.down_B
                        reflexes.swing(idx, t, t - self.since[i], p_des, down, feet_B,
                                       feet_vel_W_B, foot_vel, step_height, path_B,
                                       path_rate, path_accel, self._stub_error(p, i))
                    self.targets[i] = p_des[i]
                    # A foot rising first or retracting from a stub is not through its
                    # swing yet: the clock waits for it (as the tripod's swing does).
                    hold = hold or (reflexes is not None and reflexes.holding(idx))
                    continue
            # Down: lowered with the ground until it touches.
            if contact[i]:
                self._touch(i, t)
                continue
            if t - self.since[i] >= p.down_timeout:
                self.timeouts += 1
                self._touch(i, t)
                continue
            self.progress[i] = 1.0
            self.down_B[i, :2] += foot_vel[i] * dt
            p_des[i, :2] = self.down_B[i, :2]
            low = self.p_nom[i, 2] - p.down_depth
            p_des[i, 2] = max(low, self.down_B[i, 2] - p.landing_speed * (t - self.since[i])
                              ) if p.landing_speed > 0 else low
            if reflexes is not None:
                reflexes.down(idx, t, p_des, feet_B, contact)
            landing[i] = True
            hold = True             # the clock waits for the foot to find the ground
        if not hold:
            self.phase = (self.phase + r * dt) % 1.0
        else:
            self.holds += 1
        stance = self.mode == STANCE
        return stance, np.where(stance, self.share, 0.0), landing, p_des

    def _stub_error(self, p, i: int) -> float:
        """Return the stub distance [m] of leg i's swing.

        stub_error, or half the swing's length for a shorter one (slow gaits), at least 1 cm.
        """
        length = math.hypot(self.goals[i, 0] - self.liftoff_B[i, 0],
                            self.goals[i, 1] - self.liftoff_B[i, 1])
        return min(p.stub_error, max(0.5 * length, 0.01))

    def _touch(self, i: int, t: float) -> None:
        self.mode[i], self.since[i] = STANCE, t
        self.share[i] = 0.0
        self.unloading[i] = False
        self.touchdowns += 1
        self.progress[i] = np.nan
