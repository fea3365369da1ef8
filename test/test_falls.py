"""Falls are detected onboard, the walk is held while the robot is down, and it resumes after.

Unit cases of the detector (fall_detector) with the expected values derived by hand, the
planner's hold, and a closed loop (in-process, deterministic): a roll push that tumbles the
walking robot is detected within 0.5 s of the moment the scenario metrics' criterion (the
simulator's truth: height above the ground, roll, pitch) says it fell.
"""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

from hexapod_bringup.scenario.metrics import FALL_ANGLE, FALL_Z, derived
from hexapod_common.robot_config import RobotConfig
from hexapod_vmc.core.fall_detector import FallDetector, FallParams
from hexapod_vmc.core.gait_planner import GaitPlanner
from hexapod_vmc.core.measurement import measurement_from_state

#: Feet 0.15 m below the body in {B} (the nominal stance's height).
FEET = np.array([[0.19, 0.125, -0.15], [0.0, 0.125, -0.15], [-0.19, 0.125, -0.15],
                 [0.19, -0.125, -0.15], [0.0, -0.125, -0.15], [-0.19, -0.125, -0.15]])
ALL = np.ones(6, dtype=bool)


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def test_the_criteria_are_the_scenario_metrics():
    p = FallParams()
    assert p.max_tilt == FALL_ANGLE and p.min_height == FALL_Z[0]


def test_standing_upright_is_not_a_fall():
    d = FallDetector()
    assert not d.update(0.0, np.eye(3), FEET, ALL)
    # Rolled 0.5 rad (under 0.6): the feet's mean depth below the body along the vertical
    # is 0.15 cos 0.5 - 0.125 sin 0.5 * (mean of +-1) = 0.1316 m: still standing.
    assert not d.update(0.002, rot_x(0.5), FEET, ALL)


@pytest.mark.parametrize("tilt", [0.61, 1.2, math.pi])
def test_a_tilt_beyond_max_tilt_is_a_fall(tilt):
    d = FallDetector()
    assert d.update(0.0, rot_x(tilt), FEET, np.zeros(6, dtype=bool))
    assert d.falls == 1 and "tilted" in d.why


def test_a_body_on_its_feet_lower_than_min_height_is_a_fall():
    d = FallDetector()
    low = FEET.copy()
    low[:, 2] = -0.07            # 7 cm above the feet in contact: under 8 cm
    assert d.update(0.0, np.eye(3), low, ALL)
    assert "above its feet" in d.why


def test_feet_in_the_air_do_not_count_for_the_height():
    d = FallDetector()
    low = FEET.copy()
    low[:3, 2] = -0.02           # three feet lifted high, out of contact
    contact = np.array([False, False, False, True, True, True])
    assert not d.update(0.0, np.eye(3), low, contact)


def test_it_stands_again_after_recover_time_upright_and_high():
    p = FallParams(recover_time=1.0)
    d = FallDetector(p)
    assert d.update(0.0, rot_x(1.0), FEET, ALL)
    assert d.update(0.5, np.eye(3), FEET, ALL)          # upright since 0.5 s
    assert d.update(1.4, np.eye(3), FEET, ALL)          # 0.9 s: not yet
    mid = FEET.copy()
    mid[:, 2] = -0.10                                   # under stand_height 0.12: again
    assert d.update(1.45, np.eye(3), mid, ALL)
    assert d.update(2.4, np.eye(3), FEET, ALL)          # upright since 2.4 s
    assert not d.update(3.4, np.eye(3), FEET, ALL)      # 1.0 s upright and high
    assert d.falls == 1


def meas(t: float, R=np.eye(3)):
    """Return a measurement at zero joint angles (feet level with the hips), attitude R."""
    from scipy.spatial.transform import Rotation

    return measurement_from_state(t, np.zeros(18), np.zeros(18), 0.15,
                                  Rotation.from_matrix(R).as_quat(), (0, 0, 0), (0, 0, 0),
                                  [True] * 6)


def test_the_planner_holds_walking_commands_while_down_and_counts_them():
    planner = GaitPlanner(RobotConfig())
    planner.set_command(0.3, 0.0, 0.2, 0.0)
    plan = planner.update(meas(0.0, rot_x(1.0)))
    assert plan.fallen and plan.v_xy == (0.0, 0.0) and plan.yaw_rate == 0.0
    planner.set_command(0.3, 0.0, 0.2, 0.002)
    plan = planner.update(meas(0.002, rot_x(1.0)))
    assert plan.fallen and plan.v_xy == (0.0, 0.0)
    assert planner.commands_held == 1
    # A command to stand still is not a walking command: not counted.
    planner.set_command(0.0, 0.0, 0.0, 0.004)
    assert planner.commands_held == 1


def test_a_reset_of_the_planner_clears_the_fall():
    planner = GaitPlanner(RobotConfig())
    assert planner.update(meas(0.0, rot_x(1.0))).fallen
    planner.reset(0.0)
    assert not planner.falls.fallen


#: A 15 N*m, 0.3 s roll push at 1 s tumbles the robot walking 0.3 m/s.
PUSH_T = 1.0
TUMBLE = textwrap.dedent(f"""
    name: tumble
    duration: 2.5
    settle_time: 0.5
    timeline:
      - {{t: 0.0, speed: 0.3, heading: 0.0, turn_rate: 0.0}}
    options:
      pushes:
        - {{t: {PUSH_T}, force: [0, 0, 0], torque: [15.0, 0, 0], duration: 0.3}}
""")


@pytest.mark.walk
def test_a_tumbling_push_is_detected_within_half_a_second_and_the_walk_is_held(tmp_path):
    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import load_scenario

    path = tmp_path / "tumble.yaml"
    path.write_text(TUMBLE)
    out: list = []
    metrics, a = run_inprocess(load_scenario(path), sim_out=out)
    planner = out[1]
    assert metrics["fell"]
    d = derived(a)
    truth = ((a["z"] - a["ground"] < FALL_Z[0]) | (np.abs(d["roll"]) > FALL_ANGLE)
             | (np.abs(d["pitch"]) > FALL_ANGLE))
    t_truth = a["t"][np.argmax(truth)]
    assert not a["fallen"][a["t"] < PUSH_T].any()          # walking: never a false alarm
    t_detected = a["t"][np.argmax(a["fallen"])]
    assert a["fallen"].any() and t_detected - t_truth <= 0.5, (t_truth, t_detected)
    # The 0.3 m/s command went on every tick: once down, it was held, not walked.
    assert planner.commands_held > 0
    assert planner.falls.falls >= 1


@pytest.mark.ros
def test_a_fall_through_the_nodes_is_reported_at_error_and_the_walk_is_held(tmp_path):
    """The three nodes in lockstep report a fall and hold the walk.

    The fall is in VmcState and GaitCommand within 0.5 s of the truth's, ERROR on /diagnostics
    from the planner and the controller, and no walk after it.
    """
    from rosbags.highlevel import AnyReader

    from hexapod_bringup.scenario.ros_backend import run_ros
    from hexapod_bringup.scenario.spec import load_scenario
    from hexapod_common.conversions import roll_pitch_yaw, rotation_from_quat_xyzw

    path = tmp_path / "tumble.yaml"
    path.write_text(TUMBLE)
    bag = tmp_path / "run" / "bag"
    from hexapod_bringup.recorder_node import DEFAULT_TOPICS

    # Every topic it records by default (the driver waits for its subscribers), and
    # /diagnostics.
    wanted = ["/" + t.lstrip("/") for t in DEFAULT_TOPICS] + ["/diagnostics"]
    topics_arg = "topics:=[" + ", ".join(f"'{t}'" for t in wanted) + "]"
    metrics, _ = run_ros(load_scenario(path), tmp_path / "run", bag=bag, score_estimator=False,
                         extra_args={"recorder": ["-p", topics_arg]})
    assert metrics["fell"]
    truth_t, vmc, plans, diag_errors = None, [], [], set()
    with AnyReader([bag]) as reader:
        read = [c for c in reader.connections if c.topic in (
            "/diagnostics", "/ground_truth/odom", "/hexapod/vmc_state", "/hexapod/gait_command")]
        for conn, _, raw in reader.messages(connections=read):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/diagnostics":
                diag_errors |= {s.name.split(": ")[-1] for s in msg.status if s.level == 2}
                continue
            t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            if conn.topic == "/ground_truth/odom" and truth_t is None:
                p, o = msg.pose.pose.position, msg.pose.pose.orientation
                roll, pitch, _ = roll_pitch_yaw(rotation_from_quat_xyzw(o.x, o.y, o.z, o.w))
                # The scenario metrics' criterion (flat ground: the height is z).
                if p.z < FALL_Z[0] or max(abs(roll), abs(pitch)) > FALL_ANGLE:
                    truth_t = t
            elif conn.topic == "/hexapod/vmc_state":
                vmc.append((t, msg.fallen))
            elif conn.topic == "/hexapod/gait_command":
                plans.append((t, msg.fallen, msg.body_velocity.x, msg.command.speed))
    assert truth_t is not None
    first_vmc = min(t for t, fallen in vmc if fallen)
    assert first_vmc - truth_t <= 0.5, (truth_t, first_vmc)
    assert not any(fallen for t, fallen in vmc if t < PUSH_T)      # before the push: walking
    down = [p for p in plans if p[1]]
    assert down and all(vx == 0.0 for _, _, vx, _ in down)      # no walk while down
    assert all(speed == pytest.approx(0.3) for *_, speed in down)   # though commanded
    assert {"/gait_planner", "/controller"} <= diag_errors, diag_errors
