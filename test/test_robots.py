"""The robots shipped walk from their descriptions alone (issue 36, in part).

Each robot is named in a scenario file (``robot: octopod``), as a user chooses one, and run
in-process with the declared gains: nothing per robot but its description. The eight-legged
robot (config/robots/octopod.yaml) alternates its two groups of four feet under the thesis'
state machine, the stance wrench spread over four feet by the general distribution; the
round one (config/robots/round_hexapod.yaml) has its legs mounted radially. The walks run
in the session's background pool (scenario_runs.prefetch), beside the tests that need none.
"""

from __future__ import annotations

import math
from pathlib import Path
import tempfile

import numpy as np
import pytest
from scenario_runs import fetch, prefetch

from hexapod_bringup.scenario.inprocess import run_inprocess
from hexapod_bringup.scenario.spec import ScenarioError, load_scenario
from hexapod_common.robot_config import load_robot_config
from hexapod_vmc.core.gait_engine import top_speed
from hexapod_vmc.core.gait_planner import GaitParams, GaitPlanner

#: Closed-loop walks, every test: ordered after the others (conftest), so that the pool has
#: made the prefetched ones by then; not in the quick tier.
pytestmark = pytest.mark.walk

COMMANDS = {"forward": (0.2, 0.0, 0.0), "sideways": (0.2, math.pi / 2, 0.0),
            "turning": (0.0, 0.0, 0.5)}
GROUNDS = {"flat": "", "rough": "simulator: {terrain: rough, terrain_height: 0.02}"}
#: The other robots on both grounds; the thesis hexapod on flat ground (its rough ground,
#: with more, is test_terrain's).
WALKS = {(robot, command, ground): (robot, COMMANDS[command], GROUNDS[ground])
         for robot in ("octopod", "round_hexapod") for command in COMMANDS
         for ground in GROUNDS}
WALKS.update({("hexapod", command, "flat"): ("hexapod", COMMANDS[command], "")
              for command in COMMANDS})


def scenario(folder: Path, robot: str, command: tuple, extra: str, seconds: float = 10.0,
             gait: str = ""):
    speed, heading, turn = command
    path = folder / "walk.yaml"
    planner = f"planner: {{gait: {gait}}}\n" if gait else ""
    path.write_text(f"name: walk\nrobot: {robot}\nduration: {seconds}\nsettle_time: 2.0\n"
                    f"{extra}\n{planner}timeline:\n"
                    f"  - {{t: 0.0, speed: {speed}, heading: {heading}, turn_rate: {turn}}}\n")
    return load_scenario(path)


def walk(job: tuple) -> dict:
    """Return the metrics of 10 s of ``job`` = (robot, command, scenario text), in-process."""
    with tempfile.TemporaryDirectory() as tmp:
        return run_inprocess(scenario(Path(tmp), *job), score_estimator=False)[0]


prefetch("robots", walk, WALKS, seconds=10.0)


@pytest.fixture(scope="module")
def walks() -> dict:
    return fetch("robots")


@pytest.mark.parametrize("key", sorted(WALKS), ids=["-".join(k) for k in sorted(WALKS)])
def test_each_robot_walks_forward_sideways_and_turning(walks, key):
    """No fall, and within 10 % of the commanded speed or turn rate (after 2 s)."""
    robot, command, _ = key
    speed, _, turn = COMMANDS[command]
    metrics = walks[key]
    assert not metrics["fell"], metrics["fell_at"]
    if speed > 0:
        assert metrics["speed_mean"] == pytest.approx(speed, rel=0.10)
        assert abs(metrics["turn_rate_mean"]) < 0.05
    else:
        assert metrics["turn_rate_mean"] == pytest.approx(turn, rel=0.10)
        assert metrics["speed_mean"] < 0.02
    # It walked on its own feet: the body stayed up near its nominal height.
    assert metrics["z_min"] > 0.8 * load_robot_config(robot).nominal_height


def test_the_octopod_alternates_its_two_groups_of_four(tmp_path):
    """A group's four feet lift together (each may land on its own: early touchdown).

    At least four feet are always down, and the two groups are never in the air at once.
    (In the first step from standing, two feet of group A that touched down early lift
    once more: the step's lifts of all four are at one tick all the same.)
    """
    _, arrays = run_inprocess(scenario(tmp_path, "octopod", COMMANDS["forward"], "", 4.0),
                              touchdowns=True)
    stance = ~np.asarray(arrays["swinging"], dtype=bool)
    assert stance.shape[1] == 8
    robot = load_robot_config("octopod")
    a = [robot.leg_index(leg) for leg in robot.tripod_a]
    b = [robot.leg_index(leg) for leg in robot.tripod_b]
    assert stance.sum(axis=1).min() >= 4
    for group in (a, b):
        lifted = ~stance[:, group]
        lifts = lifted[1:] & ~lifted[:-1]            # feet leaving stance at a tick
        together = lifts.all(axis=1)                 # all four of the group at once
        assert together.sum() >= 5                   # steps in 4 s
        assert lifts[~together].sum() <= 2
    assert not ((~stance[:, a]).any(axis=1) & (~stance[:, b]).any(axis=1)).any()


def test_the_octopod_walks_the_wave_the_ripple_and_the_tetrapod_by_their_laws(tmp_path):
    """The shipped files name the hexapod's legs: for eight, the gaits' laws (layout_gait).

    The wave lifts one leg at a time, each side back to front; the ripple each side's
    four a quarter cycle apart, the sides half a cycle apart; the tetrapod a leg of each
    side at a time. Each at 0.8 of its top speed, 8 s: no fall, within 10 %. And a leg out
    of service (the wave on the other seven).
    """
    robot = load_robot_config("octopod")
    planner = GaitPlanner(robot)
    p = GaitParams()
    wave, ripple, tetrapod = (planner.gait(g) for g in ("wave", "ripple", "tetrapod"))
    assert wave.min_stance() == 7 and ripple.min_stance() >= 6 and tetrapod.min_stance() == 6
    offsets = dict(zip(ripple.legs, ripple.offsets))
    assert [offsets[leg] for leg in ("L4", "L3", "L2", "L1")] == [0.0, 0.25, 0.5, 0.75]
    assert [offsets[leg] for leg in ("R4", "R3", "R2", "R1")] == [0.5, 0.75, 0.0, 0.25]
    for gait in (wave, ripple, tetrapod):
        speed = round(0.8 * top_speed(gait, p.max_step, p.swing_time), 3)
        m, _ = run_inprocess(scenario(tmp_path, "octopod", (speed, 0.0, 0.0), "", 8.0,
                                      gait=gait.name), score_estimator=False)
        assert not m["fell"], (gait.name, m["fell_at"])
        assert m["speed_mean"] == pytest.approx(speed, rel=0.10), gait.name
    path = tmp_path / "out.yaml"
    path.write_text("name: out\nrobot: octopod\nduration: 10.0\nsettle_time: 2.0\n"
                    "timeline:\n  - {t: 0.0, speed: 0.05, heading: 0.0, turn_rate: 0.0}\n"
                    "  - {t: 2.0, leg_out: L2}\n")
    m, a = run_inprocess(load_scenario(path), score_estimator=False)
    assert not m["fell"] and not a["refused_requests"], a["refused_requests"]
    assert m["speed_mean"] == pytest.approx(0.05, rel=0.15)


def test_a_scenario_names_its_robot_and_a_bad_one_is_refused(tmp_path):
    assert scenario(tmp_path, "octopod", COMMANDS["forward"], "").robot_config().num_legs == 8
    with pytest.raises(ScenarioError, match=r"'robot': 'spider' is no robot shipped \(known: "
                                            r"hexapod, octopod, round_hexapod\) and no file"):
        scenario(tmp_path, "spider", COMMANDS["forward"], "")
    # A node's robot_config (load_robot_config) the same: a name, not a file.
    with pytest.raises(ValueError, match=r"'spider' is no robot shipped; known: hexapod, "
                                         r"octopod, round_hexapod"):
        load_robot_config("spider")
