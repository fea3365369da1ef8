"""Object tracking that walks (in-process, deterministic): the target leads the robot away.

The thesis' tracking experiment (tracking_circle_pendulum, test_pendulum) has the target
circle the point where the robot ends up, so the robot mostly turns on the spot. Here the
target moves off along a line, a figure eight, or stops and restarts (config/scenarios/
tracking_*.yaml), with and without the pendulum. Asserted after the settle time, from the
issue's numbers: the robot walks (its path is at least half the target's), the distance
to the target stays within 0.15 m of the 0.5 m follow distance, the bearing error RMS is
at most 0.15 rad, and the pendulum stays within the thesis' 0.055 rad.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scenario_runs import fetch, prefetch

pytestmark = pytest.mark.walk

SCENARIOS = Path(__file__).resolve().parent.parent / "config" / "scenarios"
NAMES = ["tracking_line", "tracking_line_pendulum", "tracking_figure_eight_pendulum",
         "tracking_stop_go"]
FOLLOW = 0.5            # [m] tracking.follow_distance (config/gait_planner.yaml)


def walk(name: str) -> dict:
    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import load_scenario

    sc = load_scenario(SCENARIOS / f"{name}.yaml")
    m, a = run_inprocess(sc, score_estimator=False)
    sel = a["t"] >= sc.settle_time

    def path_length(x, y):
        return float(np.sum(np.hypot(np.diff(x[sel]), np.diff(y[sel]))))

    return {"metrics": m, "robot_path": path_length(a["x"], a["y"]),
            "target_path": path_length(a["target_x"], a["target_y"]), "t": a["t"],
            "speed": np.hypot(np.gradient(a["x"], a["t"]), np.gradient(a["y"], a["t"]))}


def _duration(name: str) -> float:
    from hexapod_bringup.scenario.spec import load_scenario

    return load_scenario(SCENARIOS / f"{name}.yaml").duration


# In the session's background pool (scenario_runs), beside the tests that need no walk.
prefetch("tracking", walk, {name: name for name in NAMES}, seconds=_duration)


@pytest.fixture(scope="module")
def runs() -> dict:
    return fetch("tracking")


@pytest.mark.parametrize("name", NAMES)
def test_the_robot_walks_after_a_moving_target(runs, name):
    r = runs[name]
    m = r["metrics"]
    assert not m["fell"], m["fell_at"]
    assert r["target_path"] >= 0.75                     # the target went somewhere
    assert r["robot_path"] >= 0.5 * r["target_path"], r     # and the robot walked after it
    assert abs(m["target_distance_min"] - FOLLOW) <= 0.15, m["target_distance_min"]
    assert abs(m["target_distance_max"] - FOLLOW) <= 0.15, m["target_distance_max"]
    assert m["bearing_error_rms"] <= 0.15
    if "pendulum" in name:
        assert m["pendulum_peak"] <= 0.055


def test_the_robot_stops_and_restarts_with_the_target(runs):
    """stop_go: the robot's speed follows the target's 4 s moving / 3 s standing."""
    t, speed = runs["tracking_stop_go"]["t"], runs["tracking_stop_go"]["speed"]
    # The target stands in [4, 7), [11, 14), [18, 20) s and moves in [7, 11), [14, 18).
    for lo, hi, moving in ((9.0, 11.0, True), (12.5, 14.0, False), (16.0, 18.0, True),
                           (19.0, 20.0, False)):
        mean = float(speed[(t >= lo) & (t < hi)].mean())
        assert (mean >= 0.07) if moving else (mean <= 0.02), (lo, hi, mean)
