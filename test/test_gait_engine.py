"""Gaits other than the tripod (core/gait_engine.py) and switching gaits while walking.

Unit checks of the engine's laws on a kinematic robot (feet drifting as stance feet do),
the controller's per-foot load shares, and closed-loop walks in-process (MuJoCo,
deterministic): ripple and wave on flat and rough ground, and tripod -> ripple -> wave ->
tripod while walking.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scenario_runs import fetch, prefetch

from hexapod_common.robot_config import RobotConfig
from hexapod_vmc.core.gait_engine import (
    command_limits,
    polygon_margin_kernel,
    support_polygon_margin,
    top_speed,
)
from hexapod_vmc.core.gait_planner import GaitParams, GaitPlan, GaitPlanner
from hexapod_vmc.core.gait_schedule import shipped_gait
from hexapod_vmc.core.gait_state_machine import WalkState
from hexapod_vmc.core.measurement import Measurement
from hexapod_vmc.core.walking_controller import WalkingController

CFG = RobotConfig()
FEET = np.array(CFG.nominal_foot_positions, dtype=float)
DT = 0.002


def kernel_margin(points) -> float:
    points = np.asarray(points, dtype=float)
    return polygon_margin_kernel(points, np.arange(len(points)), len(points))


@pytest.mark.parametrize("margin", [support_polygon_margin, kernel_margin])
def test_the_support_margin_is_the_distance_to_the_nearest_hull_edge(margin):
    square = np.array([[0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.1], [0.0, 0.05]])
    assert margin(square) == pytest.approx(0.1)
    assert margin(square + [0.15, 0.0]) == pytest.approx(-0.05)
    assert margin(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])) == -math.inf
    assert margin(square[:2]) == -math.inf


def test_the_compiled_margin_agrees_with_the_hull_on_random_feet():
    rng = np.random.default_rng(0)
    for _ in range(300):
        pts = rng.uniform(-0.3, 0.3, (int(rng.integers(3, 7)), 2))
        assert kernel_margin(pts) == pytest.approx(support_polygon_margin(pts), abs=1e-12)


def test_a_gaits_top_speed_is_its_longest_stride_over_its_stance_time():
    # Ripple (duty 0.72): swings of at least 0.2 s make a cycle of at least 0.2 / 0.28 s,
    # whose stance (0.72 of it) covers at most 2 max_step = 0.13 m.
    ripple = shipped_gait("ripple", CFG.leg_names)
    stance_time = 0.72 * 0.2 / 0.28
    assert top_speed(ripple, 0.065, 0.2) == pytest.approx(0.13 / stance_time)
    planner = GaitPlanner(CFG, GaitParams(gait="ripple"))
    assert planner.limit_command(1.0, 0.0, 0.0)[0] == pytest.approx(0.13 / stance_time)


def test_no_commanded_foot_moves_faster_than_the_gaits_top_speed():
    # One foot 0.2 m ahead of the body centre, top speed 0.1 m/s: turning at 0.25 rad/s it
    # moves 0.05 m/s sideways relative to the body from the turn alone.
    foot = np.array([[0.2, 0.0, -0.15]])
    assert command_limits(0.1, foot, math.pi / 2, 0.25) == pytest.approx((0.05, 0.5))
    assert command_limits(0.1, foot, -math.pi / 2, 0.25) == pytest.approx((0.15, 0.5))
    assert command_limits(0.1, foot, 0.0, 0.0) == pytest.approx((0.1, 0.5))
    assert command_limits(0.1, foot, 0.0, 0.6)[0] == 0.0         # beyond the turn limit
    wave = GaitPlanner(CFG, GaitParams(gait="wave"))
    top = top_speed(wave.gait("wave"), 0.065, 0.2)
    reach = np.hypot(FEET[:, 0], FEET[:, 1]).max()
    speed, heading, turn = wave.limit_command(1.0, 2.4, -1.0)
    assert turn == pytest.approx(-top / reach)                      # the turn alone: top
    for h, w in ((0.0, 0.3), (2.4, -0.4), (math.pi / 2, 0.1)):
        v, _, w = wave.limit_command(1.0, h, w)
        feet = -(v * np.array([math.cos(h), math.sin(h)])
                 + w * np.stack([-FEET[:, 1], FEET[:, 0]], axis=1))
        assert np.hypot(feet[:, 0], feet[:, 1]).max() == pytest.approx(top)


def test_an_unknown_gait_is_refused_by_name():
    with pytest.raises(ValueError, match="parameter 'gait' = 'gallop'"):
        GaitPlanner(CFG, GaitParams(gait="gallop"))
    planner = GaitPlanner(CFG)
    with pytest.raises(ValueError, match="'gallop'"):
        planner.set_gait("gallop")
    assert planner.requested == "tripod"


def kinematic_walk(gait: str, speed: float, seconds: float):
    """Return the planner and its plans walking a kinematic robot.

    Its stance feet drift back with the ground and its swing feet go where they are sent
    (the foot switches follow the plan).
    """
    planner = GaitPlanner(CFG, GaitParams(gait=gait, ground_following=False,
                                          terrain_reflexes=False, capture_gain=0.0))
    feet = FEET.copy()
    contact = np.ones(6, bool)
    plans = []
    for k in range(int(seconds / DT)):
        planner.set_command(speed, 0.0, 0.0, k * DT)
        q = planner.kin.inverse(feet)
        plan = planner.update(Measurement(k * DT, q, np.zeros_like(q), 0.15, np.eye(3),
                                          np.zeros(3), np.zeros(3), contact))
        stance = np.asarray(plan.stance, bool)
        feet[stance, 0] -= plan.v_xy[0] * DT
        feet[~stance] = plan.p_des_B[~stance]
        feet[~stance, 2] = np.maximum(feet[~stance, 2], FEET[~stance, 2])
        contact = stance | (plan.landing & (plan.p_des_B[:, 2] <= FEET[:, 2]))
        plans.append(plan)
    return planner, plans


@pytest.mark.parametrize("gait", ["ripple", "wave", "tetrapod"])
def test_load_shares_rise_and_fall_continuously_and_three_feet_always_carry(gait):
    planner, plans = kinematic_walk(gait, 0.1, 6.0)
    p = planner.params
    share = np.array([pl.share for pl in plans])
    stance = np.array([pl.stance for pl in plans])
    assert np.all((share >= 0.0) & (share <= 1.0))
    assert np.all(share[~stance] == 0.0)                  # feet in the air carry nothing
    # At most one transfer ramp's step a tick: no foot's share jumps.
    assert np.abs(np.diff(share, axis=0)).max() <= DT / p.transfer_time + 1e-9
    assert (share >= 1.0 - 1e-9).sum(axis=1).min() >= 3   # three full feet at every tick
    lifts = (stance[:-1] & ~stance[1:]).sum(axis=0)
    assert np.all(lifts >= 4), lifts                      # every leg steps, again and again
    assert all(math.isnan(pl.share_a) and pl.gait == gait for pl in plans)
    swing = np.array([pl.swing_phase for pl in plans])
    assert np.all(np.isnan(swing[stance])) and np.all((swing[~stance] >= 0)
                                                       & (swing[~stance] <= 1))


def test_a_gait_named_by_its_files_path_walks_as_by_its_name():
    from hexapod_common import config_file

    path = str(config_file("hexapod_vmc", "gaits/ripple.yaml"))
    planner, by_path = kinematic_walk(path, 0.1, 3.0)
    _, by_name = kinematic_walk("ripple", 0.1, 3.0)
    assert planner.gait_name == "ripple" and planner.requested == path
    np.testing.assert_array_equal([p.stance for p in by_path], [p.stance for p in by_name])
    planner.set_gait(path)                  # asked again: nothing changes
    assert planner.engine.gait is planner.gait(path)


def test_a_standing_robot_lifts_no_foot():
    planner, plans = kinematic_walk("ripple", 0.0, 2.0)
    assert all(pl.stance.all() for pl in plans)


def test_per_foot_shares_produce_the_wrench_and_a_foot_without_share_carries_nothing():
    from hexapod_common.kinematics import LegKinematics

    q = LegKinematics.from_config(CFG).inverse(FEET)
    ctl = WalkingController(CFG)
    stance = np.array([True, True, True, True, True, False])
    share = np.array([1.0, 0.5, 1.0, 0.0, 1.0, 0.0])      # RF just down, RR in the air
    meas = Measurement(0.0, q, np.zeros((6, 3)), 0.14, np.eye(3), np.zeros(3), np.zeros(3),
                       stance)
    plan = GaitPlan(0.0, WalkState.DOUBLE_SUPPORT, stance, math.nan, (0.0, 0.0), 0.0, 0.15,
                    0.0, 0.0, FEET.copy(), np.zeros((2, 3)), (0.0, 0.0), (0.0, 0.0), 0, 0,
                    None, share=share, gait="ripple")
    out = ctl.update(meas, plan)
    # No foot at a limit: the QP's optimum is its equality-only one, computed in the tick.
    assert out.admissible and not out.qp_solved
    commanded = out.wrench_B + out.wrench_error
    assert commanded[2] > 10.0                              # it holds the body up
    np.testing.assert_allclose(out.wrench_error, 0.0, atol=1e-9)
    f = out.leg_forces_B
    wrench = np.concatenate([f[stance].sum(0), np.cross(FEET[stance], f[stance]).sum(0)])
    np.testing.assert_allclose(wrench, commanded, atol=1e-9)
    np.testing.assert_array_equal(f[3], 0.0)                # in stance, no share yet
    assert 0 < f[1, 2] < f[0, 2]                            # half a share, less load
    # The same forces as DAQP's solution of the whole QP.
    from hexapod_vmc.core.admissible_distribution import QPWorkspace, solve_qp

    legs = np.flatnonzero(share > 0)
    f_ref = np.zeros((6, 3))
    f_ref[legs] = share[legs, None] / share.sum() * commanded[:3]
    d = ctl.admissible
    x, mode = solve_qp(QPWorkspace(), FEET, legs, len(legs), share, f_ref, commanded,
                       ctl._frame, d.f_min, d.params.max_foot_force, d.params.mu)
    np.testing.assert_allclose(f[legs], x.reshape(-1, 3), atol=1e-6)


def test_an_engine_plan_round_trips_through_gait_command():
    pytest.importorskip("rclpy")
    from builtin_interfaces.msg import Time

    from hexapod_vmc.msg_conversions import gait_command_problem, msg_to_plan, plan_to_msg

    planner, plans = kinematic_walk("wave", 0.1, 1.0)
    for k, plan in enumerate(plans[::25]):
        msg = plan_to_msg(plan, Time(nanosec=k), CFG.leg_names, planner.command)
        assert gait_command_problem(msg, 6) is None
        assert msg.load_share_a == -1.0 and msg.gait == "wave"
        back = msg_to_plan(msg)
        assert math.isnan(back.share_a) and back.gait == "wave"
        np.testing.assert_array_equal(back.share, plan.share)
        np.testing.assert_array_equal(back.swing_phase, plan.swing_phase)
    msg.load_share = []
    assert "needs a load_share per leg" in gait_command_problem(msg, 6)


# Closed-loop walks ------------------------------------------------------------------------

def walk(args):
    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import Scenario, Segment, Step
    from hexapod_sim.simulator import SimConfig

    gait, speed, duration, sim_kw, switches = args
    sc = Scenario(name=f"{gait}", description="", duration=duration, settle_time=2.0,
                  segments=(Segment(0.0, {"speed": Step(speed), "heading": Step(0.0),
                                          "turn_rate": Step(0.0)}),),
                  simulator=SimConfig(**sim_kw),
                  planner=dataclasses.replace(GaitParams(), gait=gait))
    sims, walked = [], []

    def switch(state):
        if len(sims) < 2:
            return
        planner = sims[1]
        due = [g for t, g in switches if t <= state.time]
        if due and planner.requested != due[-1]:
            planner.set_gait(due[-1])
        walked.append(planner.gait_name)

    m, a = run_inprocess(sc, sim_out=sims, score_estimator=False, on_state=switch)
    return m, a, walked


SWITCHES = ((4.0, "ripple"), (8.0, "wave"), (12.0, "tripod"))
STEP = {"terrain": "step_up", "terrain_height": 0.06}        # its face at x = 0.6 m


ROUGH = {"terrain": "rough", "terrain_height": 0.03, "terrain_length": 7.5, "terrain_seed": 0}
WALKS = {"ripple_flat": ("ripple", 0.2, 22.0, {}, ()),
         "wave_flat": ("wave", 0.1, 22.0, {}, ()),
         "ripple_rough": ("ripple", 0.2, 26.0, ROUGH, ()),
         "wave_rough": ("wave", 0.1, 28.0, ROUGH, ()),
         "ripple_step": ("ripple", 0.2, 12.0, STEP, ()),
         "wave_step": ("wave", 0.1, 18.0, STEP, ()),
         "switching": ("tripod", 0.1, 16.0, {}, SWITCHES)}
# In the session's background pool (scenario_runs), beside the tests that need no walk.
prefetch("gait_engine", walk, WALKS, seconds=lambda job: job[2])


@pytest.fixture(scope="module")
def walks() -> dict:
    return fetch("gait_engine")


@pytest.mark.walk
@pytest.mark.parametrize("name, speed", [("ripple_flat", 0.2), ("wave_flat", 0.1)])
def test_ripple_and_wave_walk_20_s_on_flat_ground_within_5_percent(walks, name, speed):
    m, a, walked = walks[name]
    assert not m["fell"], m["fell_at"]
    assert set(walked) == {name.split("_")[0]}
    t, x = a["t"], a["x"]
    i0 = np.searchsorted(t, 2.0)
    assert (x[-1] - x[i0]) / (t[-1] - t[i0]) == pytest.approx(speed, rel=0.05)


@pytest.mark.walk
@pytest.mark.parametrize("name, speed", [("ripple_rough", 0.2), ("wave_rough", 0.1)])
def test_ripple_and_wave_walk_20_s_of_rough_ground_of_3_cm(walks, name, speed):
    m, a, _ = walks[name]
    assert not m["fell"], m["fell_at"]
    rough_start = 0.6
    t_on = np.interp(rough_start, a["x"], a["t"])
    assert a["t"][-1] - t_on >= 20.0                   # 20 s on the rough part
    assert a["x"][-1] <= rough_start + 7.5               # still on it
    assert m["speed_mean"] == pytest.approx(speed, rel=0.15)


@pytest.mark.walk
@pytest.mark.parametrize("name, speed", [("ripple_step", 0.2), ("wave_step", 0.1)])
def test_ripple_and_wave_climb_a_6_cm_step(walks, name, speed):
    m, a, _ = walks[name]
    assert not m["fell"], m["fell_at"]
    # The rear hips are about 0.19 m behind the body centre: the whole robot is up.
    assert a["x"][-1] >= 0.6 + 0.3
    on = np.asarray(a["x"]) >= 0.6 + 0.3
    assert a["z"][on].min() >= 0.06 + 0.1                # the body over the top, not stuck
    assert m["speed_mean"] == pytest.approx(speed, rel=0.15)


@pytest.mark.walk
def test_switching_tripod_ripple_wave_tripod_while_walking(walks):
    m, a, walked = walks["switching"]
    assert not m["fell"], m["fell_at"]
    t, x = a["t"], np.asarray(a["x"])
    walked = np.array(walked)
    order = [walked[0]] + [g for prev, g in zip(walked, walked[1:]) if g != prev]
    assert order == ["tripod", "ripple", "wave", "tripod"]
    for start, gait in ((0.0, "tripod"),) + SWITCHES:
        switched = t[np.argmax((t >= start) & (walked == gait))]
        assert switched - start <= 1.0                  # within a cycle of the request
        # From 2 s after the request to the next one: within 10 % of 0.1 m/s, each second.
        for s in np.arange(start + 2.0, start + 4.0 - 1e-9, 1.0):
            i0, i1 = np.searchsorted(t, s), np.searchsorted(t, s + 1.0) - 1
            assert (x[i1] - x[i0]) / (t[i1] - t[i0]) == pytest.approx(0.1, rel=0.1), (gait, s)


def test_a_scenario_timeline_switches_gaits_and_refuses_bad_ones(tmp_path):
    from hexapod_bringup.scenario.spec import ScenarioError, load_scenario

    def scenario(*segments):
        path = tmp_path / "gaits.yaml"
        path.write_text("name: gaits\nduration: 6.0\nsettle_time: 1.0\ntimeline:\n"
                        + "".join(f"  - {s}\n" for s in segments))
        return path

    sc = load_scenario(scenario("{t: 0.0, speed: 0.1}", "{t: 2.0, gait: ripple}",
                                "{t: 4.0, gait: tripod}"))
    tl = sc.timeline()
    assert [tl.gait(t) for t in (0.0, 1.99, 2.0, 3.9, 4.0, 5.9)] == [
        "", "", "ripple", "ripple", "tripod", "tripod"]
    with pytest.raises(ScenarioError, match=r"gaits.yaml:6: 'timeline\[1\].gait'.*'gallop'"):
        load_scenario(scenario("{t: 0.0, speed: 0.1}", "{t: 2.0, gait: gallop}"))
    # 0.3 m/s is beyond the wave's top speed (0.13 m/s): refused, naming it.
    with pytest.raises(ScenarioError, match=r"'timeline\[1\]'.*0\.130 m/s.*gait wave: no foot"):
        load_scenario(scenario("{t: 0.0, speed: 0.3}", "{t: 2.0, gait: wave}"))
    # Turning on the spot at 1 rad/s: beyond the wave's 0.57 rad/s (its outer feet).
    with pytest.raises(ScenarioError, match=r"turn rate 1.000 rad/s .* gait wave's limit 0.57"):
        load_scenario(scenario("{t: 0.0, speed: 0.0, turn_rate: 1.0}", "{t: 2.0, gait: wave}"))
