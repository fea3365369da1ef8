"""The walking state machine (Fig. 5-3) and the planner's command handling, unit level."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hexapod_common.kinematics import LegKinematics
from hexapod_common.robot_config import RobotConfig
from hexapod_vmc.core.gait_planner import GaitParams, GaitPlanner
from hexapod_vmc.core.gait_state_machine import GaitStateMachine, TransitionInputs, WalkState
from hexapod_vmc.core.measurement import Measurement

CFG = RobotConfig()


def inputs(t, lag_a=0.0, lag_b=0.0, down=True, up=False, moving=True):
    return TransitionInputs(t, lag_a, lag_b, 0.02, 0.04, down, up, moving)


def test_state_machine_walks_the_right_lobe_then_the_left():
    m = GaitStateMachine(transfer_time=0.04, lift_timeout=0.15, swing_timeout=0.6,
                         down_timeout=0.2)
    assert m.state == WalkState.DOUBLE_SUPPORT and m.share_a(0.0) == 0.5
    # B is further behind than A and past the lift threshold: B is lifted (right lobe).
    assert m.update(inputs(0.10, lag_a=0.01, lag_b=0.03)) == WalkState.B_LIFT
    assert m.share_a(0.10) == 1.0                      # A alone carries the body
    assert m.update(inputs(0.11, up=False, down=False)) == WalkState.B_LIFT
    assert m.update(inputs(0.12, up=True, down=False)) == WalkState.B_SWING
    assert m.update(inputs(0.13, lag_a=0.03, up=True, down=False)) == WalkState.B_SWING
    assert m.update(inputs(0.20, lag_a=0.041, up=True, down=False)) == WalkState.B_DOWN
    assert m.update(inputs(0.21, down=False)) == WalkState.B_DOWN
    assert m.update(inputs(0.22, down=True)) == WalkState.DOUBLE_SUPPORT
    # Load transfer: from A alone (1.0) to an equal share over transfer_time.
    assert m.share_a(0.22) == pytest.approx(1.0)
    assert m.share_a(0.24) == pytest.approx(0.75)
    assert m.share_a(0.30) == pytest.approx(0.5)
    # Before the transfer is done nothing is lifted, however far A lags.
    assert m.update(inputs(0.23, lag_a=0.05)) == WalkState.DOUBLE_SUPPORT
    assert m.update(inputs(0.27, lag_a=0.05)) == WalkState.A_LIFT     # left lobe
    assert m.cycles == 1 and m.timeouts == 0


def test_state_machine_timeouts_keep_it_cycling():
    m = GaitStateMachine(0.0, lift_timeout=0.1, swing_timeout=0.2, down_timeout=0.1)
    m.update(inputs(0.0, lag_a=0.05))
    assert m.state == WalkState.A_LIFT
    assert m.update(inputs(0.11, down=True, up=False)) == WalkState.A_SWING   # timed out
    assert m.update(inputs(0.32)) == WalkState.A_DOWN
    assert m.update(inputs(0.43, down=False)) == WalkState.DOUBLE_SUPPORT
    assert m.timeouts == 3


def test_the_stability_guard_puts_a_lifting_or_swinging_tripod_down_and_is_counted():
    """Below min_support_margin a Lift or Swing goes straight to Down (Fig. 5-3's guard)."""
    m = GaitStateMachine(0.0, lift_timeout=0.1, swing_timeout=0.2, down_timeout=0.1)
    assert m.update(inputs(0.0, lag_a=0.05)) == WalkState.A_LIFT
    low = TransitionInputs(0.01, 0.0, 0.0, 0.02, 0.04, False, False, True, 0.01, 0.015)
    assert m.update(low) == WalkState.A_DOWN and m.guards == 1 and m.timeouts == 0
    assert m.update(inputs(0.02, down=True)) == WalkState.DOUBLE_SUPPORT
    assert m.update(inputs(0.03, lag_b=0.05)) == WalkState.B_LIFT
    assert m.update(inputs(0.04, up=True, down=False)) == WalkState.B_SWING
    # A margin at the threshold is no reason; below it is.
    edge = TransitionInputs(0.05, 0.0, 0.0, 0.02, 0.04, False, True, True, 0.015, 0.015)
    assert m.update(edge) == WalkState.B_SWING
    low = TransitionInputs(0.06, 0.0, 0.0, 0.02, 0.04, False, True, True, -0.01, 0.015)
    assert m.update(low) == WalkState.B_DOWN and m.guards == 2 and m.cycles == 1


def test_standing_still_never_steps():
    m = GaitStateMachine(0.0, 0.1, 0.2, 0.1)
    for i in range(100):
        assert m.update(inputs(0.01 * i, lag_a=0.1, moving=False)) == WalkState.DOUBLE_SUPPORT


def standing_measurement(t: float) -> Measurement:
    q = LegKinematics.from_config(CFG).inverse(np.array(CFG.nominal_foot_positions))
    return Measurement(t, q, np.zeros((6, 3)), 0.15, np.eye(3), np.zeros(3), np.zeros(3),
                       np.ones(6, dtype=bool))


def test_commands_are_limited_and_non_finite_rejected():
    planner = GaitPlanner(CFG, GaitParams(max_speed=1.0, max_turn_rate=1.5,
                                          turn_speed_reduction=0.15))
    # Forward at the turn limit: max_speed shrunk by 0.15 per rad/s, 1.0 (1 - 0.15 1.5).
    assert planner.set_command(5.0, 0.0, 9.0, 0.0) == pytest.approx((0.775, 0.0, 1.5))
    assert planner.set_command(5.0, 0.0, 0.0, 0.0) == (1.0, 0.0, 0.0)
    speed, heading, turn = planner.set_command(0.3, 3 * math.pi, -0.2, 0.0)
    assert (speed, turn) == (0.3, -0.2) and heading == pytest.approx(math.pi)
    speed, heading, _ = planner.set_command(-0.2, 0.0, 0.0, 0.0)   # negative: opposite way
    assert speed == 0.2 and abs(heading) == pytest.approx(math.pi)
    for bad in (float("nan"), float("inf")):
        with pytest.raises(ValueError, match="speed = .* is not finite"):
            planner.set_command(bad, 0.0, 0.0, 0.0)
        with pytest.raises(ValueError, match="turn_rate = .* is not finite"):
            planner.set_command(0.1, 0.0, bad, 0.0)
    assert planner.command == (0.2, planner.command[1], 0.0)       # the last good one stays


def test_the_command_envelope_is_an_ellipse_shrinking_with_the_turn_rate():
    """Sideways max_speed_sideways; between, (v cos h / a)^2 + (v sin h / b)^2 = 1."""
    planner = GaitPlanner(CFG, GaitParams(max_speed=0.8, max_speed_sideways=0.45,
                                          turn_speed_reduction=0.15, max_turn_rate=1.5))
    speed, heading, _ = planner.set_command(100.0, math.pi / 2, 0.0, 0.0)
    assert speed == pytest.approx(0.45) and heading == pytest.approx(math.pi / 2)
    speed, _, _ = planner.set_command(-100.0, math.pi / 2, 0.0, 0.0)     # to the right
    assert speed == pytest.approx(0.45)
    for h in (math.pi / 4, 3 * math.pi / 4, -math.pi / 3):
        v, _, _ = planner.set_command(10.0, h, 0.0, 0.0)
        assert (v * math.cos(h) / 0.8) ** 2 + (v * math.sin(h) / 0.45) ** 2 == pytest.approx(1.0)
        v, _, w = planner.set_command(10.0, h, -1.0, 0.0)
        assert w == -1.0
        assert ((v * math.cos(h) / 0.8) ** 2 + (v * math.sin(h) / 0.45) ** 2
                == pytest.approx(0.85 ** 2))
    # Inside the envelope nothing changes.
    assert planner.set_command(0.3, math.pi / 2, 0.5, 0.0) == pytest.approx((0.3, math.pi / 2,
                                                                               0.5))


def test_silence_stops_the_robot():
    """With no command for command_timeout the desired motion ramps to zero."""
    params = GaitParams(command_timeout=0.5, accel_limit=1.0)
    planner = GaitPlanner(CFG, params)
    planner.set_command(0.3, 0.0, 0.2, 0.0)
    plan = None
    for k in range(0, 500):                               # 1 s at 500 Hz
        plan = planner.update(standing_measurement(k * 0.002))
        if k == 240:                                      # t = 0.48 s, still commanded
            assert plan.v_xy[0] == pytest.approx(0.3, abs=1e-9)
    assert plan.v_xy == (0.0, 0.0) and plan.yaw_rate == 0.0
    # The stale command is dropped: a command_timeout raised afterwards (ros2 param set)
    # does not bring it back, and the robot stands until a new command comes.
    assert planner.command == (0.0, 0.0, 0.0)
    planner.set_params(dataclasses.replace(params, command_timeout=60.0))
    for k in range(500, 1000):
        plan = planner.update(standing_measurement(k * 0.002))
    assert plan.v_xy == (0.0, 0.0) and plan.yaw_rate == 0.0


def test_bad_gait_params_are_refused_by_name():
    with pytest.raises(ValueError, match="parameter 'step_height' = -0.01 is outside"):
        GaitPlanner(CFG, GaitParams(step_height=-0.01))


def test_the_swing_path_is_the_minimum_jerk_segment_to_its_goal():
    """One call of swing_path_kernel is the quintic with the given ends, evaluated at dt.

    Reference: the quintic solved for independently (numpy, the 6 x 6 boundary system at
    0 and T: position, velocity, acceleration); then, re-planned tick after tick as the
    planner does, the path arrives at the goal moving at the goal's rate.
    """
    from hexapod_vmc.core.plan_kernels import swing_path_kernel

    rng = np.random.default_rng(7)
    legs = np.array([0, 3, 5])
    target, goal = rng.uniform(-0.1, 0.1, (6, 3)), rng.uniform(-0.1, 0.1, (6, 3))
    rate, accel, goal_rate = (rng.uniform(-1, 1, (6, 2)), rng.uniform(-5, 5, (6, 2)),
                              rng.uniform(-1, 1, (6, 2)))
    T, dt = 0.15, 0.002

    def rows(t):
        return [[t ** k for k in range(6)],
                [k * t ** (k - 1) if k else 0.0 for k in range(6)],
                [k * (k - 1) * t ** (k - 2) if k > 1 else 0.0 for k in range(6)]]

    A = np.array(rows(0.0) + rows(T))
    expect = {}
    for leg in legs:
        for c in range(2):
            coef = np.linalg.solve(A, [target[leg, c], rate[leg, c], accel[leg, c],
                                       goal[leg, c], goal_rate[leg, c], 0.0])
            expect[leg, c] = np.array(rows(dt)) @ coef
    t0, r0, a0 = target.copy(), rate.copy(), accel.copy()
    swing_path_kernel(legs, target, rate, accel, goal, goal_rate, dt, T)
    for (leg, c), (p, v, a) in expect.items():
        assert (target[leg, c], rate[leg, c], accel[leg, c]) == pytest.approx((p, v, a),
                                                                              rel=1e-9, abs=1e-9)
    untouched = [i for i in range(6) if i not in legs]
    np.testing.assert_array_equal(target[untouched], t0[untouched])
    np.testing.assert_array_equal(rate[untouched], r0[untouched])
    np.testing.assert_array_equal(accel[untouched], a0[untouched])
    # Re-planned every tick while the goal moves at its rate, as in a swing.
    for k in range(1, int(round(T / dt)) + 1):
        goal[:, :2] += goal_rate * dt
        swing_path_kernel(legs, target, rate, accel, goal, goal_rate, dt, T - k * dt)
    np.testing.assert_allclose(target[legs, :2], goal[legs, :2], atol=1e-9)
    np.testing.assert_allclose(rate[legs], goal_rate[legs], atol=1e-9)



def _down_targets(speed: float, heading: float) -> tuple[list, GaitPlanner]:
    """Walk the robot in MuJoCo at a steady command; each Down tick's (time, leg, target z).

    Only ticks at the command's full speed (past the acceleration ramp) are kept.
    """
    from hexapod_common.conversions import quat_wxyz_to_xyzw
    from hexapod_sim.simulator import HexapodSim
    from hexapod_vmc.core.gait_planner import gait_profile
    from hexapod_vmc.core.measurement import measurement_from_state
    from hexapod_vmc.core.walking_controller import WalkingController

    # The thesis profile: the swing reflexes' late touchdown (a default) searches on below
    # the descent's floor.
    sim, planner = HexapodSim(CFG), GaitPlanner(CFG, gait_profile("thesis"))
    ctl = WalkingController(CFG)
    rows = []
    for _ in range(int((speed / planner.params.accel_limit + 4.0) / 0.002)):
        s = sim.state()
        planner.set_command(speed, heading, 0.0, s.time)        # a fresh command each tick
        meas = measurement_from_state(s.time, s.q, s.qd, s.p_WB[2],
                                      quat_wxyz_to_xyzw(s.quat_WB), s.v_B, s.w_B, s.contact,
                                      s.p_WB[:2])
        plan = planner.update(meas)
        if plan.walk_state.phase == "down" and abs(np.hypot(*plan.v_xy) - speed) < 1e-9:
            legs = np.flatnonzero(plan.landing)
            rows += [(meas.time, int(leg), float(plan.p_des_B[leg, 2])) for leg in legs]
        sim.step(ctl.update(meas, plan).torques)
    return rows, planner


@pytest.mark.parametrize("speed, heading, care, fast", [
    (0.2, 0.0, 1.0, 0.0), (0.55, 0.0, 0.75, 0.5), (0.8, 0.0, 1.0, 1.0),
    (0.2, math.pi / 2, 1.0, 0.0), (0.225, math.pi / 2, 0.5, 0.0), (0.3, math.pi / 2, 0.0, 0.0)])
def test_the_careful_descent_fades_with_the_sideways_speed_and_speeds_up_when_fast(
        speed, heading, care, fast):
    """Down: the target descends at most landing_speed / care toward down_depth.

    fast (the fast swing's share): 0 up to 0.5 m/s of desired speed, 1 from 0.6 m/s,
    linear between, times the sideways share (1 up to 0.2 m/s across the heading, 0 from
    0.25 m/s); landing_speed and down_depth move to fast_landing_speed and
    fast_down_depth with it. care: (1 - fast) times the smaller of the careful landing's
    shares (1 up to 0.5 m/s of desired speed, 0 from 0.6; and the sideways share), plus
    fast. With care 0 the target is at down_depth below the nominal foot from the first
    Down tick (the thesis).
    """
    rows, planner = _down_targets(speed, heading)
    p = planner.params
    depth = (1.0 - fast) * p.down_depth + fast * p.fast_down_depth
    rate = (1.0 - fast) * p.landing_speed + fast * p.fast_landing_speed
    floor = planner.p_nom[:, 2] - depth
    limited = 0
    by_leg: dict = {}
    for t, leg, z in rows:
        by_leg.setdefault(leg, []).append((t, z))
    assert len(by_leg) == 6 and len(rows) > (100 if fast == 0.0 else 50), len(rows)
    for leg, ticks in by_leg.items():
        for (t0, z0), (t1, z1) in zip(ticks, ticks[1:]):
            if care == 0.0:
                assert z1 == pytest.approx(floor[leg], abs=1e-12)
            elif t1 - t0 < 0.003:                          # the same Down state
                assert z1 == pytest.approx(max(floor[leg], z0 - rate / care * (t1 - t0)),
                                           abs=1e-9)
                limited += z1 > floor[leg] + 1e-9
    assert care == 0.0 or limited > (20 if fast == 0.0 else 5), limited


def _swing_plans(params: GaitParams, speed: float, heading: float, turn: float,
                 seconds: float = 3.0) -> list:
    """Walk the robot in MuJoCo at a steady command; each tick's plan past the ramp."""
    from hexapod_common.conversions import quat_wxyz_to_xyzw
    from hexapod_sim.simulator import HexapodSim
    from hexapod_vmc.core.measurement import measurement_from_state
    from hexapod_vmc.core.walking_controller import WalkingController

    sim, planner, ctl = HexapodSim(CFG), GaitPlanner(CFG, params), WalkingController(CFG)
    plans = []
    for _ in range(int((speed / params.accel_limit + 1.0 + seconds) / 0.002)):
        s = sim.state()
        planner.set_command(speed, heading, turn, s.time)
        meas = measurement_from_state(s.time, s.q, s.qd, s.p_WB[2],
                                      quat_wxyz_to_xyzw(s.quat_WB), s.v_B, s.w_B, s.contact,
                                      s.p_WB[:2])
        plan = planner.update(meas)
        if s.time > speed / params.accel_limit + 1.0:
            plans.append(plan)
        sim.step(ctl.update(meas, plan).torques)
    return plans


def test_one_step_height_and_the_swing_path_at_every_speed():
    """The steps rise step_height and the swing targets follow the path at every speed.

    Until 2026-12-25 the steps rose toward fast_step_height near the envelope, and the path
    faded into the thesis' target (which jumps to the mirror place as Swing begins) between
    0.5 and 0.7 m/s of the feet's speed where the fast swing did not keep it. Now: the
    thesis profile at top speed lifts its 0.03 m on every tick, and at 0.6 m/s backward
    and to the side (no fast swing: 0.3 m/s across the heading) a swing foot's target moves
    at most 6 mm a tick (4.7 mm measured; the mirror place is a stride, about 13 cm, from
    where the foot lifted). Without the swing reflexes, whose lift hold and stub move a
    target by up to 14 mm a tick. An old file
    that sets a removed parameter is told what became of it.
    """
    from hexapod_common.params import from_mapping
    from hexapod_vmc.core.gait_planner import envelope_speed_limit, gait_profile

    top = _swing_plans(gait_profile("thesis"), 0.8, 0.0, 0.0, seconds=1.0)
    assert {plan.step_height for plan in top} == {0.03}
    assert all(plan.fast_share == 1.0 for plan in top)
    # 0.6 m/s backward and to the side, 0.3 m/s of it across the heading: no fast swing,
    # the feet at 0.6 m/s, where the old fade gave the path half the target.
    heading = 5 * math.pi / 6
    p = GaitParams(terrain_reflexes=False)        # the path alone (docstring)
    assert p.max_speed_sideways < 0.6 <= envelope_speed_limit(p, heading, 0.0)
    plans = _swing_plans(p, 0.6, heading, 0.0)
    assert all(np.hypot(*plan.v_xy) == pytest.approx(0.6) for plan in plans)
    assert all(plan.fast_share == 0.0 for plan in plans)
    moves, swings = [], 0
    for a, b in zip(plans, plans[1:]):
        air = ~np.asarray(a.stance) & ~np.asarray(b.stance)
        if b.walk_state.phase == "swing":
            swings += 1
        if air.any():
            moves.append(np.abs(b.p_des_B[air, :2] - a.p_des_B[air, :2]).max())
    assert swings > 100 and max(moves) < 0.006, (swings, max(moves))
    for name in ("fast_step_height", "fast_step_start", "fast_step_end"):
        with pytest.raises(ValueError, match=rf"parameter '{name}' was removed from the gait "
                                             r"planner on 2026-12-25: the swing feet rise "
                                             r"step_height at every speed"):
            from_mapping(GaitParams, {name: 0.045})
    for name in ("swing_path_start", "swing_path_end"):
        with pytest.raises(ValueError, match=rf"parameter '{name}' was removed from the gait "
                                             r"planner on 2026-12-25: the swing feet follow "
                                             r"the swing path at every speed"):
            from_mapping(GaitParams, {name: 0.5})
    for name in ("path_lead", "fast_path_lead"):
        with pytest.raises(ValueError, match=rf"parameter '{name}' was removed from the gait "
                                             r"planner on 2026-12-25: each plan carries the "
                                             r"swing targets' velocities"):
            from_mapping(GaitParams, {name: 0.02})


def test_the_feet_ground_velocity_kernel_is_the_body_twist_plus_the_leg_rates():
    """Each foot: J_leg qd + v_B + w_B x p_B, against numpy's einsum and cross."""
    from hexapod_vmc.core.plan_kernels import ground_velocity_kernel

    rng = np.random.default_rng(7)
    jac, qd = rng.normal(size=(6, 3, 3)), rng.normal(size=(6, 3))
    v, w, feet = rng.normal(size=3), rng.normal(size=3), rng.normal(size=(6, 3))
    out = np.empty((6, 3))
    ground_velocity_kernel(jac, qd, v, w, feet, out)
    expected = np.einsum("mij,mj->mi", jac, qd) + v + np.cross(w, feet)
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-12)
