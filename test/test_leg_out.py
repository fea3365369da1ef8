"""A leg out of service (core/gait_engine.py, GaitPlanner.set_leg_service), in-process.

A middle leg out, and then a rear leg out, each on its own: the body shifts over the feet
in service, the leg lifts clear and is held, and the robot walks 20 s at 0.1 m/s and turns
10 s at 0.3 rad/s on the other five in the wave gait without a fall; put back in while
walking, the leg comes down and the tripod is walked again. Requests that cannot be met
are refused with the reason and counted.
"""

from __future__ import annotations

import textwrap

import numpy as np
import pytest
from scenario_runs import fetch, prefetch

from hexapod_common.robot_config import RobotConfig

ROBOT = RobotConfig()
WALK = textwrap.dedent("""
    name: leg_out_{leg}
    description: leg {leg} out, 20 s at 0.1 m/s, 10 s turning, back in while walking
    duration: 36.0
    settle_time: 0.5
    timeline:
      - {{t: 0.0, speed: 0.0, heading: 0.0, turn_rate: 0.0}}
      - {{t: 0.5, leg_out: {leg}}}
      - {{t: 2.0, speed: 0.1}}
      - {{t: 22.0, speed: 0.0, turn_rate: 0.3}}
      - {{t: 32.0, speed: 0.1, turn_rate: 0.0}}
      - {{t: 33.0, leg_in: {leg}}}
""")


def leg_out_run(leg: str) -> dict:
    from pathlib import Path
    import tempfile

    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import load_scenario

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "leg_out.yaml"
        path.write_text(WALK.format(leg=leg))
        sc = load_scenario(path)
    i = ROBOT.leg_names.index(leg)
    contact: list[bool] = []
    out: list = []
    metrics, a = run_inprocess(sc, sim_out=out, score_estimator=False,
                               on_state=lambda s: contact.append(bool(s.contact[i])))
    planner = out[1]
    qw, qz = a["qw"], a["qz"]
    return {"metrics": metrics, "t": a["t"], "x": a["x"], "y": a["y"],
            "yaw": np.unwrap(2 * np.arctan2(qz, qw)), "contact": np.array(contact),
            "refused": a["refused_requests"], "gait": planner.gait_name,
            "in_service": planner.in_service.copy(), "timeouts": planner.engine.timeouts}


prefetch("leg_out", leg_out_run, {"middle": "LM", "rear": "LR"}, seconds=36.0)


@pytest.mark.walk
@pytest.mark.parametrize("which", ["middle", "rear"])
def test_on_five_legs_it_walks_turns_and_takes_the_leg_back_without_a_fall(which):
    r = fetch("leg_out")[which]
    t = r["t"]
    assert not r["metrics"]["fell"] and r["refused"] == []
    # Out: the foot is off the ground from 1.5 s until it is put back at 33 s.
    assert not r["contact"][(t >= 1.5) & (t < 33.0)].any()
    # 20 s at 0.1 m/s (from 1 s after the command) and 10 s turning at 0.3 rad/s.
    walk = (t >= 3.0) & (t < 22.0)
    dist = np.hypot(r["x"][walk][-1] - r["x"][walk][0], r["y"][walk][-1] - r["y"][walk][0])
    assert dist / (t[walk][-1] - t[walk][0]) == pytest.approx(0.1, rel=0.1)
    turn = (t >= 23.0) & (t < 32.0)
    rate = (r["yaw"][turn][-1] - r["yaw"][turn][0]) / (t[turn][-1] - t[turn][0])
    assert rate == pytest.approx(0.3, rel=0.1)
    # Back in while walking: the foot down again, every leg in service, the tripod walked.
    assert r["contact"][t >= 35.0].any()
    assert r["in_service"].all() and r["gait"] == "tripod"


def test_leg_requests_that_cannot_be_met_are_refused_with_the_reason_and_counted():
    from hexapod_vmc.core.gait_planner import GaitPlanner

    planner = GaitPlanner(ROBOT)
    assert planner.set_leg_service("LX", False, 0.0) == (
        "no leg 'LX'; the legs are LF, LM, LR, RF, RM, RR")
    assert planner.set_leg_service("LM", True, 0.0) == "leg LM is in service already"
    assert planner.set_leg_service("LM", False, 0.0) == ""
    assert planner.set_leg_service("LM", False, 0.0) == "leg LM is out of service already"
    assert planner.set_leg_service("RR", False, 0.0) == (
        "one leg is out of service already: the others carry the body")
    assert planner.leg_requests_refused == 4
    # The body's shift: over the centroid of the five nominal feet in service.
    nominal = np.array(ROBOT.nominal_foot_positions)[:, :2]
    keep = [0, 2, 3, 4, 5]
    np.testing.assert_allclose(planner._shift_target,
                               nominal[keep].mean(axis=0) - nominal.mean(axis=0))
    assert planner.requested == "wave"      # the five legs walk the wave gait


def test_a_scenario_naming_no_leg_is_refused_at_load(tmp_path):
    from hexapod_bringup.scenario.spec import ScenarioError, load_scenario

    path = tmp_path / "bad.yaml"
    path.write_text("duration: 5\ntimeline:\n  - {t: 0, speed: 0.0}\n  - {t: 1, leg_out: LX}\n")
    with pytest.raises(ScenarioError, match=r"bad.yaml:4: 'timeline\[1\].leg_out': no leg 'LX'"):
        load_scenario(path)
