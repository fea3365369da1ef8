"""Standing up from the belly and sitting down (core/posture.py), in-process and through the nodes.

From lying on its belly with the legs folded (the simulator's ``start_posture: lying``), the
robot stands up on the planner's stand service, walks 0.2 m/s for 5 s, stops and sits down
on its sit service: no fall, and at the end the body rests on the ground with every joint
torque below 0.5 N*m. Walking commands given before it stands are held and counted; a
request the posture does not allow is refused with its reason and counted.
"""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest
from scenario_runs import fetch, prefetch

from hexapod_common.kinematics import LegKinematics
from hexapod_common.robot_config import RobotConfig
from hexapod_sim.simulator import FOLDED_LEG, HexapodSim, SimConfig
from hexapod_sim.watchdog import StandHold
from hexapod_vmc.core.posture import Posture, PostureMachine, PostureParams, min_jerk

ROBOT = RobotConfig()
REST = 0.5 * ROBOT.body_height          # the body's centre with the belly on the ground

STAND_WALK_SIT = textwrap.dedent("""
    name: stand_walk_sit
    description: lying on the belly; stand up, walk 0.2 m/s for 5 s, stop, sit down
    duration: 13.0
    settle_time: 0.5
    simulator: {start_posture: lying}
    timeline:
      - {t: 0.0, speed: 0.2, heading: 0.0, turn_rate: 0.0}
      - {t: 0.1, posture: stand}
      - {t: 6.0, posture: stand}
      - {t: 9.0, speed: 0.0}
      - {t: 9.5, posture: sit}
      - {t: 10.0, posture: stand}
""")


def scenario():
    from pathlib import Path
    import tempfile

    from hexapod_bringup.scenario.spec import load_scenario

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "stand_walk_sit.yaml"
        path.write_text(STAND_WALK_SIT)
        return load_scenario(path)


def posture_run(backend: str) -> dict:
    if backend == "inprocess":
        from hexapod_bringup.scenario.inprocess import run_inprocess

        out: list = []
        metrics, a = run_inprocess(scenario(), sim_out=out, score_estimator=False)
        held = out[1].commands_held
    else:
        from pathlib import Path
        import tempfile

        from hexapod_bringup.scenario.ros_backend import run_ros

        with tempfile.TemporaryDirectory() as tmp:
            metrics, a = run_ros(scenario(), Path(tmp) / "ros")
        held = None
    keep = ("t", "x", "z", "posture", "torque_max")
    return {"metrics": metrics, **{k: np.asarray(a[k]) for k in keep},
            "refused": a["refused_requests"], "held": held}


prefetch("posture", posture_run, {"inprocess": "inprocess"}, seconds=13.0)
prefetch("posture_ros", posture_run, {"ros": "ros"}, seconds=13.0, ros=True)


def check_stand_walk_sit(r: dict) -> None:
    t, P = r["t"], r["posture"].astype(int)
    assert not r["metrics"]["fell"], r["metrics"]
    # Sitting, standing up, standing (walking), sitting down, sitting: in that order.
    # (Standing and walking counted as one.)
    Q = np.where(P == Posture.WALKING, Posture.STANDING, P)
    order = [int(Q[0])] + [int(b) for a, b in zip(Q[:-1], Q[1:]) if a != b]
    assert order == [Posture.SITTING, Posture.STANDING_UP, Posture.STANDING,
                     Posture.SITTING_DOWN, Posture.SITTING], order
    stood = t[np.argmax(P == Posture.WALKING)]
    assert 2.0 < stood < 4.5
    # No walking before it stood (the command since t = 0 was held), then 0.2 m/s.
    assert np.abs(r["x"][t < stood]).max() < 0.01
    walk = (t >= stood + 1.0) & (t < 9.0)
    speed = (r["x"][walk][-1] - r["x"][walk][0]) / (t[walk][-1] - t[walk][0])
    assert speed == pytest.approx(0.2, rel=0.1)
    assert 9.0 - stood >= 5.0
    # At the end: on its belly, the legs relaxed.
    end = t >= 12.5
    assert np.all(P[end] == Posture.SITTING)
    assert np.abs(r["z"][end] - REST).max() < 0.005
    assert np.nanmax(r["torque_max"][end]) < 0.5
    # The stand asked while standing and while sitting down: refused with the reason.
    reasons = [why for _, what, why in r["refused"]]
    assert len(reasons) == 2 and "already standing" in reasons[0]
    assert "sitting down" in reasons[1], reasons


@pytest.mark.walk
def test_from_lying_it_stands_walks_stops_and_sits_in_process():
    r = fetch("posture")["inprocess"]
    check_stand_walk_sit(r)
    assert r["held"] > 0            # the walking commands before it stood, counted


@pytest.mark.ros
@pytest.mark.prefetched
def test_from_lying_it_stands_walks_stops_and_sits_through_the_nodes():
    """The same through the three nodes in lockstep: /hexapod/stand and /hexapod/sit called.

    The services are not stamped, so the requests take effect a few ticks after their
    scenario time; the torques at the end are the ones the simulator applied
    (/joint_states effort).
    """
    check_stand_walk_sit(fetch("posture_ros")["ros"])


# The parts -------------------------------------------------------------------------------
def test_the_first_posture_is_sitting_when_the_legs_are_folded():
    kin = LegKinematics.from_config(ROBOT)
    folded = kin.foot_positions(np.tile(FOLDED_LEG, (6, 1)))
    standing = np.array(ROBOT.nominal_foot_positions)
    for feet, expected in ((folded, Posture.SITTING), (standing, Posture.STANDING)):
        pm = PostureMachine(None, REST)
        pm.start(-feet[:, 2], 0.08, 0.0)
        assert pm.state == expected


def test_requests_the_posture_does_not_allow_are_refused_with_the_reason_and_counted():
    pm = PostureMachine(None, REST)
    assert pm.stand(0.0) == "no state yet (the posture is decided from the first one)"
    pm.enter(Posture.SITTING, 0.0)
    assert pm.sit() == "already sitting"
    assert pm.stand(0.0) == "" and pm.state == Posture.STANDING_UP
    assert pm.stand(0.1) == "already standing up"
    assert pm.sit() == "standing up: sit once it stands"
    pm.enter(Posture.STANDING, 1.0)
    assert pm.stand(1.0) == "already standing"
    assert pm.sit() == "" and pm.sit() == "already sitting down"
    assert pm.refused == 6


def test_standing_up_the_feet_move_out_above_the_ground_then_down():
    p = PostureParams(place_time=0.8, place_clearance=0.02, place_depth=0.03, rise_speed=0.05)
    pm = PostureMachine(p, REST)
    pm.enter(Posture.STANDING_UP, 0.0)
    start = np.full((6, 3), [0.1, 0.1, -0.015])
    nominal = np.array(ROBOT.nominal_foot_positions)
    out = np.empty((6, 3))
    assert pm.place_targets(0.0, start, nominal, -REST, out) == 0
    np.testing.assert_allclose(out[:, :2], start[:, :2])
    assert pm.place_targets(0.4, start, nominal, -REST, out) == 0
    np.testing.assert_allclose(out[:, :2], start[:, :2] + 0.5 * (nominal[:, :2]
                                                                - start[:, :2]))
    assert min_jerk(0.5) == 0.5
    assert np.all(out[:, 2] >= -REST + 0.02 - 1e-12)          # clear of the ground
    assert pm.place_targets(0.8, start, nominal, -REST, out) == 1
    np.testing.assert_allclose(out, np.column_stack([nominal[:, :2],
                                                     np.full(6, -REST + 0.02)]))
    assert pm.place_targets(1.2, start, nominal, -REST, out) == 1   # 2 cm down at 0.05 m/s
    np.testing.assert_allclose(out[:, 2], -REST)
    assert pm.place_targets(1.8, start, nominal, -REST, out) == 2
    np.testing.assert_allclose(out[:, 2], -REST - 0.03)


def test_a_sitting_plan_relaxes_the_legs():
    from hexapod_vmc.core.gait_planner import GaitPlanner
    from hexapod_vmc.core.measurement import measurement_from_state
    from hexapod_vmc.core.walking_controller import WalkingController

    q = np.tile(FOLDED_LEG, 6)
    meas = measurement_from_state(0.0, q, np.zeros(18), REST, (0.0, 0.0, 0.0, 1.0),
                                  (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), [False] * 6)
    planner = GaitPlanner(ROBOT)
    plan = planner.update(meas)
    assert plan.posture == Posture.SITTING and not plan.fallen
    out = WalkingController(ROBOT).update(meas, plan)
    assert np.all(out.torques == 0.0)


def test_a_robot_lying_on_its_belly_stays_down_under_the_watchdog():
    """The hold of a robot at rest keeps its joints where they are: it is not stood up."""
    sim = HexapodSim(ROBOT, SimConfig(start_posture="lying"))
    hold = StandHold(ROBOT)
    hold.engage(0.0, sim.initial_joint_angles(), lower=False, stay=True)
    z = []
    for _ in range(1000):           # 2 s
        s = sim.state()
        sim.step(hold.torques(s.stamp_ns * 1e-9, s.q, s.qd))
        z.append(s.p_WB[2])
    assert max(z) < REST + 0.003 and np.abs(sim.state().q - sim.initial_joint_angles()).max() < 0.1
    assert math.isclose(sim.state().p_WB[2], REST, abs_tol=0.003)


def test_a_bad_start_posture_stops_start_up_naming_it():
    with pytest.raises(ValueError, match="parameter 'start_posture' = 'kneeling' must be one"):
        SimConfig(start_posture="kneeling")
