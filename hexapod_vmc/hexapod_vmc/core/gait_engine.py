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

The tick is compiled: the clock (engine_clock_kernel), the stance feet's shares and
lift-offs (stance_legs_kernel) and the feet in the air with their reflexes
(engine_feet_kernel); only a leg leaving service is handled in Python. Its plans are the
former Python tick's (main 169d6ee) to the bit on the runs docs/performance.md lists.

Frames: {B} (the body frame) for the feet, as the planner's targets; [m], [s].
"""

from __future__ import annotations

import math

import numpy as np

from hexapod_common.jit import kernel, state_field

from .gait_schedule import Gait
from .plan_kernels import swing_path_kernel, swing_targets_kernel
from .swing_reflexes import (
    EARLY,
    SwingReflexes,
    carry_kernel,
    reflex_down_kernel,
    reflex_lift_kernel,
    reflex_swing_kernel,
)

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


# The engine's state vector (GaitEngine.vector): the clock's phase, the feet put down, the
# Down and lift-off timeouts and the ticks the clock waited, since the start.
E_PHASE, E_TOUCHDOWNS, E_TIMEOUTS, E_HOLDS = range(4)
# The parameter vector of its feet's tick (engine_vector): GaitParams' values it reads.
(P_MAX_FOOT_OFFSET, P_STUB_ERROR, P_DOWN_TIMEOUT, P_DOWN_DEPTH, P_LANDING_SPEED,
 P_SWING_TIME, P_MIN_STEP, P_MAX_STEP, P_STANCE_TIME) = range(9)


def engine_vector(p) -> np.ndarray:
    """Return the engine kernels' parameter vector of GaitParams ``p`` (the P_* indices)."""
    return np.array([p.max_foot_offset, p.stub_error, p.down_timeout, p.down_depth,
                     p.landing_speed, p.swing_time, p.min_step, p.max_step, p.stance_time],
                    dtype=float)


@kernel
def engine_clock_kernel(foot_vel, offsets, phase, moving, duty, prm, speeds,
                        leg_phase):  # pragma: no cover - compiled
    """Return the clock's rate r [1/s] of a tick (module docstring).

    Writes each nominal foot's ground speed relative to the body ``speeds`` (m,) [m/s] and
    each leg's phase since its lift-off offset ``leg_phase`` (m,). The half stride of the
    fastest foot (half_stride), and GaitEngine.rate of it (0 speed when not moving).
    """
    fastest = 0.0
    for i in range(foot_vel.shape[0]):
        speeds[i] = math.hypot(foot_vel[i, 0], foot_vel[i, 1])
        if i == 0 or speeds[i] > fastest:
            fastest = speeds[i]
        leg_phase[i] = np.mod(phase - offsets[i], 1.0)
    stride = half_stride_kernel(prm[P_MIN_STEP], prm[P_MAX_STEP], prm[P_STANCE_TIME],
                                fastest)
    return clock_rate_kernel(duty, fastest if moving else 0.0, stride, prm[P_SWING_TIME])


@kernel
def half_stride_kernel(min_step, max_step, stance_time, speed):  # pragma: no cover - compiled
    """Return half_stride's D [m]: clip(stance_time speed / 2, min_step, max_step).

    Python's min(max_step, max(min_step, .)) written out in its order.
    """
    half = 0.5 * stance_time * speed
    low = half if half > min_step else min_step
    return low if low < max_step else max_step


@kernel
def clock_rate_kernel(duty, speed, stride, swing_time):  # pragma: no cover - compiled
    """Return GaitEngine.rate [1/s]: min((1 - duty) / swing_time, speed duty / (2 stride)).

    The swing-time limit alone at a speed of at most 1e-9 m/s.
    """
    limit = (1.0 - duty) / swing_time
    if speed <= 1e-9:
        return limit
    r = speed * duty / (2.0 * stride)
    return r if r < limit else limit


@kernel
def _stub_distance(goals, liftoff_B, i, stub_error):  # pragma: no cover - compiled
    """Leg i's stub distance [m]: stub_error, or half its swing's length, at least 1 cm.

    Slow gaits' swings are short: a stub then is half of one.
    """
    length = math.hypot(goals[i, 0] - liftoff_B[i, 0], goals[i, 1] - liftoff_B[i, 1])
    half = 0.5 * length
    least = 0.01 if 0.01 > half else half                               # max(half, 0.01)
    return least if least < stub_error else stub_error                 # min(stub_error, .)


@kernel
def _touch(i, t, mode, since, share, unloading, progress, ev):  # pragma: no cover - compiled
    mode[i], since[i] = STANCE, t
    share[i] = 0.0
    unloading[i] = False
    ev[E_TOUCHDOWNS] += 1.0
    progress[i] = np.nan


@kernel
def engine_feet_kernel(t, dt, feet_B, contact, feet_vel_W_B, reflexes_on, p_nom, mode, share,
                       unloading, since, liftoff_B, down_B, progress, targets, goals, path_B,
                       path_rate, path_accel, foot_vel, dirs, speeds, leg_phase, lifted,
                       moving, r, duty, step_height, capture_x, capture_y, hold, ev, prm,
                       r_mode, anchor_xy, lift_z, raise_z, until, stuck_since, search_since,
                       rprm, counts, goal, p_des, landing,
                       rate):  # pragma: no cover - compiled
    """Run the swing and Down feet's part of a tick, and the clock (module docstring).

    After stance_legs_kernel (``hold``: its clock waits; ``lifted``: the legs it lifted
    off): the reflexes' lift of the lifted legs, then each foot in the air: its touchdown,
    its swing on the path (swing_path_kernel) toward its place ahead (swing_targets_kernel,
    moved by the capture offset), its landing and Down, with the swing reflexes
    (swing_reflexes' kernels, with ``reflexes_on``). Writes ``p_des`` (m, 3), ``landing``
    (m,) and ``rate`` (m, 3), the targets' velocities relative to the body [m/s] (a swing
    foot's on its path, a Down foot's with the ground; 0 in stance, out or held by a
    reflex: GaitPlan.target_rate_B); ``goal`` (m, 3) is scratch. Advances the clock
    ``ev[E_PHASE]`` by r dt unless it waits. The state arrays are GaitEngine's, the
    planner's swing path and the reflexes'.
    """
    m = p_nom.shape[0]
    swing_len = 1.0 - duty
    if reflexes_on:
        for i in range(m):
            if lifted[i]:
                reflex_lift_kernel(i, feet_B, r_mode, anchor_xy, lift_z, raise_z, until,
                                   stuck_since, search_since)
    for i in range(m):
        for c in range(3):
            p_des[i, c] = p_nom[i, c]
            goal[i, c] = p_nom[i, c]
            rate[i, c] = 0.0
        landing[i] = False
    per = 1e-9 if 1e-9 > r else r                                       # max(r, 1e-9)
    idx = np.empty(1, dtype=np.int64)
    for i in range(m):
        if mode[i] == STANCE:
            progress[i] = np.nan
            continue
        if mode[i] == OUT:
            progress[i] = np.nan
            p_des[i, 2] = p_nom[i, 2] + OUT_LIFT
            for c in range(3):
                targets[i, c] = p_des[i, c]
            continue
        idx[0] = i
        if mode[i] == SWING:
            lp = leg_phase[i]
            prog = lp / swing_len if lp < swing_len else 1.0
            progress[i] = prog
            # A foot that reads contact in the second half of its swing is down, unless
            # it is held back from its path (a toe against a face: a stub).
            stub = _stub_distance(goals, liftoff_B, i, prm[P_STUB_ERROR])
            blocked = math.hypot(path_B[i, 0] - feet_B[i, 0],
                                 path_B[i, 1] - feet_B[i, 1]) > stub
            held = reflexes_on and r_mode[i] != 0
            if contact[i] and prog >= 0.5 and not blocked and not held:
                if reflexes_on:
                    counts[EARLY] += 1
                _touch(i, t, mode, since, share, unloading, progress, ev)
                continue
            if prog >= 1.0:
                mode[i], since[i] = DOWN, t
                for c in range(3):
                    down_B[i, c] = targets[i, c]
            else:
                if reflexes_on:
                    carry_kernel(idx, anchor_xy, foot_vel, dt)
                # Forward on the path until LAND of the swing, then over the ground with it
                # (the landing: the damper on the velocity over the ground), so the foot
                # comes down at rest over the place it lands on.
                rest = (1.0 - LAND) * swing_len / per
                if prog < LAND:
                    remaining = (LAND - prog) * swing_len / per
                    ahead = 0.5 * speeds[i] * duty / per if moving else 0.0
                    swing_targets_kernel(idx, p_nom, dirs, ahead + speeds[i] * rest,
                                         prm[P_MAX_FOOT_OFFSET], step_height, goal)
                    goal[i, 0] += capture_x
                    goal[i, 1] += capture_y
                    for c in range(3):
                        goals[i, c] = goal[i, c]
                    swing_path_kernel(idx, path_B, path_rate, path_accel, goal, foot_vel, dt,
                                      remaining)
                else:
                    for c in range(2):
                        path_B[i, c] += foot_vel[i, c] * dt
                        path_rate[i, c] = foot_vel[i, c]
                        path_accel[i, c] = 0.0
                    landing[i] = True
                for c in range(2):
                    p_des[i, c] = path_B[i, c]
                    rate[i, c] = path_rate[i, c]
                # Up at once, level for the first half, then down to the ground at the
                # swing's end (a half cosine: coming to rest over it).
                if prog < 0.5:
                    frac = 1.0
                else:
                    part = (prog - 0.5) / 0.5
                    frac = 0.5 * (1.0 + math.cos(math.pi * (part if part < 1.0 else 1.0)))
                p_des[i, 2] = p_nom[i, 2] + step_height * frac
                if reflexes_on:
                    reflex_swing_kernel(idx, t, t - since[i], p_des, down_B, feet_B,
                                        feet_vel_W_B, foot_vel, step_height, path_B,
                                        path_rate, path_accel,
                                        _stub_distance(goals, liftoff_B, i, prm[P_STUB_ERROR]),
                                        r_mode, anchor_xy, lift_z, raise_z, until,
                                        stuck_since, p_nom, rprm, counts)
                    if r_mode[i] != 0:          # held over the anchor: a target at rest
                        rate[i, 0], rate[i, 1] = 0.0, 0.0
                for c in range(3):
                    targets[i, c] = p_des[i, c]
                # A foot rising first or retracting from a stub is not through its swing
                # yet: the clock waits for it (as the tripod's swing does).
                hold = hold or (reflexes_on and r_mode[i] != 0)
                continue
        # Down: lowered with the ground until it touches.
        if contact[i]:
            _touch(i, t, mode, since, share, unloading, progress, ev)
            continue
        if t - since[i] >= prm[P_DOWN_TIMEOUT]:
            ev[E_TIMEOUTS] += 1.0
            _touch(i, t, mode, since, share, unloading, progress, ev)
            continue
        progress[i] = 1.0
        for c in range(2):
            down_B[i, c] += foot_vel[i, c] * dt
            p_des[i, c] = down_B[i, c]
            rate[i, c] = foot_vel[i, c]
        low = p_nom[i, 2] - prm[P_DOWN_DEPTH]
        if prm[P_LANDING_SPEED] > 0:
            high = down_B[i, 2] - prm[P_LANDING_SPEED] * (t - since[i])
            p_des[i, 2] = high if high > low else low                   # max(low, high)
        else:
            p_des[i, 2] = low
        if reflexes_on:
            reflex_down_kernel(idx, t, p_des, feet_B, contact, search_since, rprm, counts)
        landing[i] = True
        hold = True             # the clock waits for the foot to find the ground
    if not hold:
        ev[E_PHASE] = (ev[E_PHASE] + r * dt) % 1.0
    else:
        ev[E_HOLDS] += 1.0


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
    return half_stride_kernel(p.min_step, p.max_step, p.stance_time, float(speed))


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

    The tick is compiled (engine_clock_kernel, stance_legs_kernel, engine_feet_kernel) on
    the arrays below and the state vector ``vector``.

    Args:
        gait: the gait walked (switched with :meth:`switch`).
        p_nom_B: (m, 3) nominal foot positions in {B} [m].
    """

    phase = state_field(E_PHASE, float, "the clock's phase in the cycle [0, 1)")
    touchdowns = state_field(E_TOUCHDOWNS, int, "feet put down since the start")
    timeouts = state_field(E_TIMEOUTS, int, "Down and lift-off timeouts since the start")
    holds = state_field(E_HOLDS, int, "ticks the clock waited")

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
        #: The clock's phase, the feet put down, the Down and lift-off timeouts and the
        #: ticks the clock waited since the start (the E_* indices; the attributes below).
        self.vector = np.zeros(4)
        self._vector_of = None            # the GaitParams _prm was built from
        self._idle_reflexes = None
        self._zeros = np.zeros((m, 3))
        self._goal = self.p_nom.copy()    # scratch: the swing feet's goals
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
        return clock_rate_kernel(float(duty), float(speed), float(stride), float(swing_time))

    def step(self, p, t: float, dt: float, feet_B: np.ndarray, contact: np.ndarray,
             feet_vel_W_B: np.ndarray | None, foot_vel: np.ndarray, dirs: np.ndarray,
             moving: bool, step_height: float,
             capture_xy: tuple, reflexes, path_B: np.ndarray, path_rate: np.ndarray,
             path_accel: np.ndarray):
        """One tick; returns (stance, share, landing (m,), p_des, target rates (m, 3)).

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
        contact = np.asarray(contact, dtype=np.bool_)
        prm = self._vector(p)
        # The clock from the fastest foot (turning, the outer feet): no stride is longer
        # than the rule's.
        speeds, leg_phase = np.empty(m), np.empty(m)
        r = engine_clock_kernel(foot_vel, self.offsets, self.phase, bool(moving), duty, prm,
                                speeds, leg_phase)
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
        # Swing and Down feet, the reflexes and the clock (engine_feet_kernel).
        rf = reflexes if reflexes is not None else self._no_reflexes(p)
        p_des, landing, rate = np.empty((m, 3)), np.empty(m, dtype=np.bool_), np.empty((m, 3))
        engine_feet_kernel(
            float(t), float(dt), feet_B, contact,
            feet_vel_W_B if feet_vel_W_B is not None else self._zeros, reflexes is not None,
            self.p_nom, self.mode, self.share, self.unloading, self.since, self.liftoff_B,
            self.down_B, self.progress, self.targets, self.goals, path_B, path_rate,
            path_accel, foot_vel, dirs, speeds, leg_phase, lifted, bool(moving), r, duty,
            float(step_height), float(capture_xy[0]), float(capture_xy[1]), bool(hold),
            self.vector, prm, rf.mode, rf.anchor_xy, rf.lift_z, rf.raise_z, rf.until,
            rf.stuck_since, rf.search_since, rf._vector(), rf._counts, self._goal, p_des,
            landing, rate)
        stance = self.mode == STANCE
        return stance, np.where(stance, self.share, 0.0), landing, p_des, rate

    def _vector(self, p) -> np.ndarray:
        """Return the kernels' parameter vector of GaitParams ``p``, rebuilt when they change."""
        if self._vector_of is not p:
            self._prm, self._vector_of = engine_vector(p), p
        return self._prm

    def _no_reflexes(self, p):
        """Return a SwingReflexes whose arrays stand in for none (terrain_reflexes off)."""
        if self._idle_reflexes is None:
            self._idle_reflexes = SwingReflexes(p, self.p_nom)
        return self._idle_reflexes
