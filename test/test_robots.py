"""The robots shipped walk from their descriptions alone (issue 36, in part).

Each robot is named in a scenario file (``robot: octopod``), as a user chooses one, and run
in-process with the declared gains: nothing per robot but its description. The eight-legged
robot (config/robots/octopod.yaml) alternates its two groups of four feet under the thesis'
state machine, the stance wrench spread over four feet by the general distribution.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexapod_bringup.scenario.inprocess import run_inprocess
from hexapod_bringup.scenario.spec import ScenarioError, load_scenario
from hexapod_common.robot_config import ROBOTS, load_robot_config
from hexapod_vmc.core.gait_planner import GaitPlanner

COMMANDS = {"forward": (0.2, 0.0, 0.0), "sideways": (0.2, math.pi / 2, 0.0),
            "turning": (0.0, 0.0, 0.5)}
GROUNDS = {"flat": "", "rough": "simulator: {terrain: rough, terrain_height: 0.02}"}


def scenario(tmp_path, robot: str, command: tuple, ground: str, seconds: float = 10.0):
    speed, heading, turn = command
    path = tmp_path / "walk.yaml"
    path.write_text(f"name: walk\nrobot: {robot}\nduration: {seconds}\nsettle_time: 2.0\n"
                    f"{ground}\ntimeline:\n"
                    f"  - {{t: 0.0, speed: {speed}, heading: {heading}, turn_rate: {turn}}}\n")
    return load_scenario(path)


@pytest.mark.parametrize("ground", sorted(GROUNDS))
@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("robot", ROBOTS)
def test_each_robot_walks_forward_sideways_and_turning(tmp_path, robot, command, ground):
    """No fall, and within 10 % of the commanded speed or turn rate (after 2 s)."""
    speed, _, turn = COMMANDS[command]
    metrics, _ = run_inprocess(scenario(tmp_path, robot, COMMANDS[command], GROUNDS[ground]))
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


def test_a_scenario_names_its_robot_and_a_bad_one_is_refused(tmp_path):
    assert scenario(tmp_path, "octopod", COMMANDS["forward"], "").robot_config().num_legs == 8
    with pytest.raises(ScenarioError, match=r"'robot': 'spider' is no robot shipped \(known: "
                                            r"hexapod, octopod, round_hexapod\) and no file"):
        scenario(tmp_path, "spider", COMMANDS["forward"], "")
    # A leg out of service needs the wave gait, whose file names the hexapod's legs.
    planner = GaitPlanner(load_robot_config("octopod"))
    assert "does not name this robot's legs" in planner.set_leg_service("L2", False, 0.0)
