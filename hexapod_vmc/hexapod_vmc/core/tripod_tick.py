"""The tripod's planning tick, compiled: Fig. 5-3's walk from the lags to the foot targets.

One call of :func:`tripod_tick_kernel` does what the gait planner does each tick walking
the tripod (gait_planner's module docstring): the state machine's transition
(gait_state_machine, on its state vector), the swing tripod's targets in Lift, Swing and
Down (the mirror place, the swing path, the careful landing, the capture step), the swing
reflexes (swing_reflexes' kernels, on their state arrays) and the stance, landing and load
share of every foot. It is the planner's former Python tick (main 169d6ee) written as one
kernel, operation for operation: Python's min and max are written out in their order, and
the values the planner takes with Python's own ``math.hypot`` (which can differ from the
C library's that numba calls in the last bit), the step height, the fades and the
capture offset, come in as arguments. The time series of the runs docs/performance.md
lists are byte-identical beside that tick.

Frames: the body frame {B} for the feet [m], velocities relative to the body [m/s]
unless named over the ground; times [s].
"""

from __future__ import annotations

import math

import numpy as np

from hexapod_common.jit import kernel

from .gait_state_machine import (
    M_ENTERED,
    M_STATE,
    M_SWING_TIMEOUT,
    M_TRANSFER,
    machine_share_a_kernel,
    machine_step_kernel,
)
from .plan_kernels import (
    add_scaled_xy_kernel,
    shift_xy_kernel,
    support_margin_kernel,
    swing_path_step_kernel,
    swing_targets_kernel,
)
from .swing_reflexes import (
    EARLY,
    carry_kernel,
    reflex_down_kernel,
    reflex_lift_kernel,
    reflex_swing_kernel,
)

# The parameter vector of the tick (tick_vector): GaitParams' values it reads.
(MIN_SUPPORT_MARGIN, SWING_PATH, MAX_FOOT_OFFSET, LANDING_HEIGHT, FAST_LANDING_HEIGHT,
 PATH_ACCEL_LEAD, DOWN_DEPTH, FAST_DOWN_DEPTH, LANDING_SPEED, FAST_LANDING_SPEED) = range(10)
# The planner's own scalars the tick keeps (GaitPlanner._tick_state): the swing's elapsed
# fraction and its predicted rest [s].
SWING_PHASE, REMAINING = range(2)


def tick_vector(p) -> np.ndarray:
    """Return the tick's parameter vector of GaitParams ``p`` (the indices above)."""
    return np.array([
        p.min_support_margin, float(p.swing_path), p.max_foot_offset, p.landing_height,
        p.fast_landing_height, p.path_accel_lead, p.down_depth, p.fast_down_depth,
        p.landing_speed, p.fast_landing_speed], dtype=float)


@kernel
def tripod_tick_kernel(t, dt, feet_B, contact, feet_vel_W_B, reflexes_on, p_nom, tripods,
                       foot_vel, dirs, lag_ab, mean_speed, moving, lift, down, lead, fast,
                       care, step_height, capture_on, capture_x, capture_y, mv, ts, prm,
                       liftoff_B, down_B, path_B, path_rate, path_accel, goal, mode,
                       anchor_xy, lift_z, raise_z, until, stuck_since, search_since, rprm,
                       counts, stub_error, p_des, stance, landing, share,
                       swing_phase, rate):  # pragma: no cover - compiled
    """One tripod planning tick (module docstring); returns (state, share_a, still).

    Inputs: the tick's time ``t`` and the time since the last plan ``dt`` [s]; the feet
    ``feet_B`` (m, 3), their switches ``contact`` (m,) and velocities over the ground
    ``feet_vel_W_B`` (m, 3) (read with ``reflexes_on``); the nominal feet ``p_nom``
    (m, 3); the tripods' legs ``tripods`` (2, k) (A, B); from lag_kernel ``foot_vel``,
    ``dirs`` (m, 2), ``lag_ab`` (2,) and ``mean_speed``; ``moving``; the thresholds
    ``lift``, ``down`` and the touchdown ``lead`` [m]; the fast swing's and the careful
    landing's shares ``fast``, ``care``; the ``step_height`` [m]; the capture offset
    (``capture_x``, ``capture_y``) [m], applied with ``capture_on``.
    State, changed in place: the machine's vector ``mv``, the tick's scalars ``ts``, the
    planner's lift-off, Down and swing path arrays, the reflexes' arrays and counters.
    Parameters: ``prm`` (tick_vector), ``rprm`` (the reflexes' vector), ``stub_error``.
    Outputs, written: ``p_des`` (m, 3) targets, ``stance``, ``landing`` (m,), ``share``
    (m,) each foot's load share (0 in the air), ``swing_phase`` (m,) (NaN in stance),
    ``rate`` (m, 3) the targets' velocities relative to the body [m/s]: a swing foot's on
    its path, times the careful share, in Swing and not held by a reflex; else 0 (in
    stance, Lift and Down)
    (GaitPlan.target_rate_B).
    """
    state = int(mv[M_STATE])
    swing_row = -1 if state == 0 else (1 if state <= 3 else 0)     # B in 1-3, A in 4-6
    margin = math.inf
    feet_down, feet_up = True, False
    if swing_row >= 0:
        legs = tripods[swing_row]
        feet_down, feet_up = True, True
        for leg in legs:
            if contact[leg]:
                feet_up = False
            else:
                feet_down = False
        margin = support_margin_kernel(feet_B, tripods[1 - swing_row])
    down_threshold = down if moving else -math.inf
    if reflexes_on and (state == 2 or state == 5):
        legs = tripods[swing_row]
        early = not ts[SWING_PHASE] < 0.5      # as SwingReflexes.early_touchdown
        for leg in legs:
            if not contact[leg]:
                early = False
        if early:
            counts[EARLY] += 1
            down_threshold = -math.inf      # early touchdown ends the swing
        else:
            for leg in legs:
                if mode[leg] != 0:
                    down_threshold = math.inf   # a lifting or stubbed foot is not down yet
                    break
    previous = state
    state = machine_step_kernel(mv, t, lag_ab[0], lag_ab[1], lift, down_threshold, feet_down,
                                feet_up, moving, margin, prm[MIN_SUPPORT_MARGIN])
    swing_row = -1 if state == 0 else (1 if state <= 3 else 0)
    phase = 0 if state == 0 else (state - 1) % 3 + 1       # 1 lift, 2 swing, 3 down
    entered = state != previous
    if entered and phase == 1:
        for i in range(feet_B.shape[0]):
            for c in range(3):
                liftoff_B[i, c] = feet_B[i, c]
        if reflexes_on:
            for leg in tripods[swing_row]:
                reflex_lift_kernel(leg, feet_B, mode, anchor_xy, lift_z, raise_z, until,
                                   stuck_since, search_since)
    if entered:
        ts[SWING_PHASE] = 0.0
    m = feet_B.shape[0]
    for i in range(m):
        for c in range(3):
            p_des[i, c] = p_nom[i, c]
            rate[i, c] = 0.0
        stance[i] = True
        landing[i] = False
    swing_path = prm[SWING_PATH] != 0.0
    if swing_row >= 0:
        idx = tripods[swing_row]
        support = 1 - swing_row
        for leg in idx:
            stance[leg] = False
        if reflexes_on and phase != 3:
            carry_kernel(idx, anchor_xy, foot_vel, dt)
        if phase == 1:
            for leg in idx:
                p_des[leg, 0], p_des[leg, 1] = liftoff_B[leg, 0], liftoff_B[leg, 1]
                p_des[leg, 2] = p_nom[leg, 2] + step_height
                if reflexes_on:
                    p_des[leg, 0], p_des[leg, 1] = anchor_xy[leg, 0], anchor_xy[leg, 1]
        elif phase == 2:
            # Mirror the supporting tripod: as far ahead as it will be behind at touchdown.
            swing_targets_kernel(idx, p_nom, dirs, lag_ab[support] + lead,
                                 prm[MAX_FOOT_OFFSET], step_height, p_des)
            if swing_path:
                _swing_path(idx, p_nom, p_des, dirs, foot_vel, lag_ab[support], down, lead,
                            mean_speed, care, fast, step_height, t, dt, entered, mv, ts, prm,
                            liftoff_B, path_B, path_rate, path_accel, goal)
            if capture_on:
                shift_xy_kernel(idx, p_des, capture_x, capture_y)
            for i in range(m):
                for c in range(3):
                    down_B[i, c] = p_des[i, c]
            if swing_path:
                add_scaled_xy_kernel(idx, rate, care, path_rate)     # rate is 0 here
                if ts[REMAINING] > 0.01:
                    add_scaled_xy_kernel(idx, p_des, fast * prm[PATH_ACCEL_LEAD], path_accel)
            if reflexes_on:
                reflex_swing_kernel(idx, t, t - mv[M_ENTERED], p_des, down_B, feet_B,
                                    feet_vel_W_B, foot_vel, step_height, path_B, path_rate,
                                    path_accel, stub_error, mode, anchor_xy, lift_z, raise_z,
                                    until, stuck_since, p_nom, rprm, counts)
                for leg in idx:
                    if mode[leg] != 0:          # held over the anchor: a target at rest
                        rate[leg, 0], rate[leg, 1] = 0.0, 0.0
        else:
            # Down: the target moves with the ground; the feet's dampers act on their
            # velocity over it (landing). A foot that is down is handed over at once.
            if not entered:
                for leg in idx:
                    down_B[leg, 0] += foot_vel[leg, 0] * dt
                    down_B[leg, 1] += foot_vel[leg, 1] * dt
            depth = (1.0 - fast) * prm[DOWN_DEPTH] + fast * prm[FAST_DOWN_DEPTH]
            descent_speed = (1.0 - fast) * prm[LANDING_SPEED] + fast * prm[FAST_LANDING_SPEED]
            careful = swing_path and care > 0 and descent_speed > 0
            descent = descent_speed / care * (t - mv[M_ENTERED]) if careful else 0.0
            for leg in idx:
                p_des[leg, 0], p_des[leg, 1] = down_B[leg, 0], down_B[leg, 1]
                p_des[leg, 2] = p_nom[leg, 2] - depth
                if careful:
                    low = down_B[leg, 2] - descent
                    if low > p_des[leg, 2] or low != low:    # np.maximum
                        p_des[leg, 2] = low
            if reflexes_on:
                reflex_down_kernel(idx, t, p_des, feet_B, contact, search_since, rprm, counts)
            for leg in idx:
                landing[leg] = True
                stance[leg] = contact[leg]
    share_a = machine_share_a_kernel(mv, t)
    if state == 0:
        # Stability guard: a tripod whose triangle barely holds the body centre cannot
        # carry its share without pulling; give the load to the one that can.
        m_a = support_margin_kernel(feet_B, tripods[0])
        m_b = support_margin_kernel(feet_B, tripods[1])
        least = m_b if m_b < m_a else m_a
        most = m_b if m_b > m_a else m_a
        if least < prm[MIN_SUPPORT_MARGIN] and most > 0:
            pa = 0.0 if 0.0 > m_a else m_a
            pb = 0.0 if 0.0 > m_b else m_b
            share_a = pa / (pa + pb)
    for i in range(m):
        share[i] = 0.0
        swing_phase[i] = np.nan
    for leg in tripods[0]:
        share[leg] = share_a if stance[leg] else 0.0
    for leg in tripods[1]:
        share[leg] = 1.0 - share_a if stance[leg] else 0.0
    if swing_row >= 0:
        value = 0.0 if phase == 1 else (1.0 if phase == 3 else ts[SWING_PHASE])
        for leg in tripods[swing_row]:
            swing_phase[leg] = value
    still = state == 0 and not moving and t - mv[M_ENTERED] >= mv[M_TRANSFER]
    return state, share_a, still


@kernel
def _swing_path(idx, p_nom, p_des, dirs, foot_vel, support_lag, down, lead, mean_speed, care,
                fast, step_height, t, dt, entered, mv, ts, prm, liftoff_B, path_B, path_rate,
                path_accel, goal):  # pragma: no cover - compiled
    """Swing targets on the path (GaitPlanner's swing path; gait_planner module docstring).

    The path starts where Lift held the feet, at rest (in the fast swing, by its share
    ``fast``, moving with the ground), and ends at the mirror place at touchdown moving
    with the ground (foot_vel); the swing is predicted to end when the support's lag,
    growing at about the feet's mean speed, reaches ``down`` (or at the swing timeout).
    Over the last 40 % of the predicted swing the path comes down to the landing height.
    """
    if entered:
        for leg in idx:
            path_B[leg, 0], path_B[leg, 1] = liftoff_B[leg, 0], liftoff_B[leg, 1]
            path_rate[leg, 0], path_rate[leg, 1] = fast * foot_vel[leg, 0], fast * foot_vel[leg, 1]
            path_accel[leg, 0], path_accel[leg, 1] = 0.0, 0.0
    elapsed = t - mv[M_ENTERED]
    remaining = mv[M_SWING_TIMEOUT] - elapsed
    if mean_speed > 1e-9:
        ahead = (down - support_lag) / mean_speed
        remaining = ahead if ahead < remaining else remaining     # Python's min
    ts[REMAINING] = remaining
    swing_path_step_kernel(idx, p_nom, dirs, down + lead, prm[MAX_FOOT_OFFSET], step_height,
                           path_B, path_rate, path_accel, goal, foot_vel, dt, remaining, p_des)
    rest = 0.0 if 0.0 > remaining else remaining                    # max(remaining, 0.0)
    span = elapsed + rest
    phase = elapsed / (1e-9 if 1e-9 > span else span)               # max(span, 1e-9)
    ts[SWING_PHASE] = phase
    height = (1.0 - fast) * prm[LANDING_HEIGHT] + fast * prm[FAST_LANDING_HEIGHT]
    low = 1.0 - care * (1.0 - height)
    if phase < 0.6:
        frac = 1.0
    else:
        part = (phase - 0.6) / 0.4
        frac = 1.0 - (1.0 - low) * (part if part < 1.0 else 1.0)
    for leg in idx:
        p_des[leg, 2] = p_nom[leg, 2] + step_height * frac
