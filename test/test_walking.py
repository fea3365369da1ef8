"""Closed-loop walking (thesis ch. 6), in-process: MuJoCo + gait planner + VMC controller.

Every scenario asserts no fall (z in [0.08, 0.25] m and |roll|, |pitch| < 0.6 rad for
the whole run) and that the walk state cycles through both lobes of Fig. 5-3. Errors are
measured after each segment's settle_time (scenario files, config/scenarios/).

Each thesis scenario is asserted twice (``source``): with the loop driven from the
simulator's true body state, and from the state estimator with the default IMU noise
(scenario_runs), as a physical robot would be driven, with the same criteria.
"""

from __future__ import annotations

import math

import pytest
from scenario_runs import SCENARIOS, SOURCES, fetch, need, prefetch, run

from hexapod_bringup.scenario.inprocess import run_inprocess
from hexapod_bringup.scenario.spec import load_scenario

WALKS = ("fig6_2_straight_steps", "top_speed", "fig6_3_circle_facing_centre", "fig6_1_sideways",
         "fig6_1_backward", "fig6_1_diagonal", "fig6_1_turn_on_spot", "fig6_1_arc")
need(*WALKS, sources=SOURCES)


@pytest.fixture(params=SOURCES)
def source(request) -> str:
    """Return where the loop's body state came from: the truth, or the estimator."""
    return request.param


def metrics_of(name: str, source: str = "truth") -> dict:
    """Return the scenario's metrics from its run of this session (scenario_runs)."""
    return run(name, source)["metrics"]


def assert_walked(m: dict) -> None:
    assert not m["fell"], f"fell at t = {m['fell_at']}"
    assert m["both_lobes"], m["walk_states_visited"]
    assert m["walk_states_visited"] == [0, 1, 2, 3, 4, 5, 6]


@pytest.mark.parametrize("name", WALKS)
def test_the_fall_detector_never_fires_in_a_walk(name, source):
    """Not once in a walk that did not fall (the planner would have held its commands)."""
    assert not run(name, source)["arrays"]["fallen"].any()


def test_fig6_2_speed_steps(source):
    m = metrics_of("fig6_2_straight_steps", source)
    assert_walked(m)
    for seg, commanded in zip(m["segments"], (0.2, 0.4, 0.5)):
        assert seg["command"][0] == commanded
        assert seg["speed_mean"] == pytest.approx(commanded, rel=0.10)
        # Body height within 1 cm of the 15 cm set point; roll and pitch steady.
        assert 0.14 <= seg["z_min"] and seg["z_max"] <= 0.16
        assert seg["roll_rms"] <= 0.05 and seg["pitch_rms"] <= 0.05
    assert m["heading_rmse"] <= 0.1 and abs(m["turn_rate_mean"]) <= 0.02


#: Issue 37's link faults: 5 % of the torque commands lost, and a 20 ms stall once a second.
LINK_FAULTS = {"command_loss_rate": 0.05, "command_stall_period": 1.0,
               "command_stall_time": 0.02, "command_fault_seed": 1}


def faulted_walk(name: str) -> tuple[dict, int]:
    """Run scenario ``name`` with LINK_FAULTS; (metrics, commands lost)."""
    import dataclasses

    sc = load_scenario(SCENARIOS / f"{name}.yaml")
    sc = dataclasses.replace(sc, simulator=dataclasses.replace(sc.simulator, **LINK_FAULTS))
    sims = []
    m, _ = run_inprocess(sc, sim_out=sims, score_estimator=False)
    return m, sims[0].lost_commands


prefetch("link_faults", faulted_walk, {"fig6_2": "fig6_2_straight_steps"}, seconds=12.0)


def test_fig6_2_with_lost_commands_and_stalls_keeps_its_speeds():
    """5 % of the commands lost and 20 ms stalls once a second (SimConfig.command_*).

    The actuators hold the last command that arrived, as in a realtime tick without one.
    No fall, and each speed step within 10 % of its command and of the walk without faults.
    """
    m, lost = fetch("link_faults")["fig6_2"]
    assert_walked(m)
    assert lost >= 0.05 * 6000          # random losses and 11 stalls of 10 ticks
    clean = metrics_of("fig6_2_straight_steps")
    for seg, ref, commanded in zip(m["segments"], clean["segments"], (0.2, 0.4, 0.5)):
        assert seg["speed_mean"] == pytest.approx(commanded, rel=0.10)
        assert seg["speed_mean"] == pytest.approx(ref["speed_mean"], rel=0.10)


def test_top_speed_0_8_m_s(source):
    m = metrics_of("top_speed", source)
    assert_walked(m)
    assert m["segments"][0]["t_end"] - m["segments"][0]["t_start"] - 2.0 >= 5.0  # 5 s measured
    assert m["speed_mean"] == pytest.approx(0.8, rel=0.10)


def test_fig6_3_circle_facing_the_centre(source):
    m = metrics_of("fig6_3_circle_facing_centre", source)
    assert_walked(m)
    assert m["turn_rate_mean"] == pytest.approx(0.3, rel=0.10)
    assert m["path_radius"] == pytest.approx(0.2 / 0.3, rel=0.15)
    assert m["facing_error_rms"] <= 0.15         # the body x axis points at the centre


@pytest.mark.parametrize("name, heading", [
    ("fig6_1_sideways", math.pi / 2), ("fig6_1_backward", math.pi),
    ("fig6_1_diagonal", math.pi / 4),
])
def test_fig6_1_straight_paths(name, heading, source):
    m = metrics_of(name, source)
    assert_walked(m)
    assert m["speed_mean"] == pytest.approx(0.2, rel=0.15)
    x, y = m["final_position"]                    # started at the origin facing +x
    direction = math.atan2(y, x)
    assert abs(math.remainder(direction - heading, 2 * math.pi)) <= 0.15 * math.pi / 2
    assert abs(m["final_yaw"]) <= 0.1


def test_fig6_1_turn_on_the_spot(source):
    m = metrics_of("fig6_1_turn_on_spot", source)
    assert_walked(m)
    assert m["turn_rate_mean"] == pytest.approx(0.5, rel=0.15)
    assert m["displacement"] <= 0.1


def test_fig6_1_arc(source):
    m = metrics_of("fig6_1_arc", source)
    assert_walked(m)
    assert m["turn_rate_mean"] == pytest.approx(0.3, rel=0.15)
    assert m["path_radius"] == pytest.approx(0.2 / 0.3, rel=0.15)


def test_same_scenario_gives_the_same_numbers_twice():
    """A fresh run in this process gives the numbers of the session's run (another process)."""
    a = dict(metrics_of("fig6_1_diagonal"))
    b, _ = run_inprocess(load_scenario(SCENARIOS / "fig6_1_diagonal.yaml"))
    for m in (a, b):
        m.pop("wall_time"), m.pop("real_time_factor")
    assert a == b
