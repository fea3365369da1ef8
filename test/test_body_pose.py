"""Body posing (core/body_pose.py): the pose's geometry, limits and rates, and the robot posed.

Standing, roll +-0.2, pitch +-0.2, yaw +-0.3 rad and height 0.10-0.18 m are each reached
within 0.02 rad or 5 mm in 1 s, stepping to a footprint of their own where needed
(issue: posing); walking at 0.2 m/s a pitch of -0.15 rad and a body height of 0.12 m are
held within 0.03 rad and 8 mm RMS, and a yaw offset keeps the walking direction. The
expected values are worked out here from the geometry, not taken from the code under test.
Through the nodes: test_ros_walking's "gaits" case sends a pose over /hexapod/body_pose.
"""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest
from scenario_runs import fetch, prefetch

from hexapod_common.kinematics import LegKinematics
from hexapod_common.robot_config import RobotConfig
from hexapod_vmc.core.body_pose import (
    BodyPose,
    PoseParams,
    PoseRamp,
    footprint_for,
    limit_pose,
    posed_feet,
    reachable,
    stance_footprint,
)
from hexapod_vmc.core.gait_planner import GaitPlanner, gait_profile
from hexapod_vmc.core.measurement import measurement_from_state

ROBOT = RobotConfig()
P_NOM = np.array(ROBOT.nominal_foot_positions, dtype=float)
HIPS = np.array(ROBOT.hip_positions, dtype=float)
LEG = ROBOT.thigh_length + ROBOT.shank_length


def rot_x(a):
    return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])


def rot_y(a):
    return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])


def rot_z(a):
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])


def feet_seen_from(pose: BodyPose) -> np.ndarray:
    """Return the nominal feet in the frame of a body raised by height, turned Rz Ry Rx."""
    r = rot_z(pose.yaw) @ rot_y(pose.pitch) @ rot_x(pose.roll)
    return np.array([r.T @ (f - np.array([0.0, 0.0, pose.height])) for f in P_NOM])


def limits(pose: BodyPose, params: PoseParams | None = None):
    return limit_pose(pose, params or PoseParams(), LegKinematics.from_config(ROBOT),
                      ROBOT.joint_limits(), P_NOM)


def test_posed_feet_are_the_nominal_ones_seen_from_the_posed_body():
    # A yaw turns the feet the other way about the body's z axis; a height lowers them.
    yawed = posed_feet(P_NOM, BodyPose(yaw=0.3))
    c, s = math.cos(0.3), math.sin(0.3)
    expected = np.column_stack([c * P_NOM[:, 0] + s * P_NOM[:, 1],
                                -s * P_NOM[:, 0] + c * P_NOM[:, 1], P_NOM[:, 2]])
    np.testing.assert_allclose(yawed, expected, atol=1e-15)
    np.testing.assert_allclose(posed_feet(P_NOM, BodyPose(height=0.02))[:, 2], -0.17)
    pose = BodyPose(0.01, 0.1, -0.12, 0.2)
    np.testing.assert_allclose(posed_feet(P_NOM, pose), feet_seen_from(pose), atol=1e-15)


def test_a_pose_beyond_its_ranges_is_clipped_and_says_why():
    p = PoseParams()
    limited, why = limits(BodyPose(roll=0.5))
    assert limited == BodyPose(roll=p.max_roll)
    assert "roll +0.500 beyond +-0.25" in why
    ok, why = limits(BodyPose(height=-0.04, roll=-0.2))
    assert ok == BodyPose(height=-0.04, roll=-0.2) and why == ""


@pytest.mark.parametrize("pose", [BodyPose(pitch=0.2), BodyPose(pitch=-0.2),
                                  BodyPose(roll=0.2), BodyPose(yaw=0.3), BodyPose(yaw=-0.3),
                                  BodyPose(height=0.03), BodyPose(height=-0.05)])
def test_the_issues_poses_are_within_reach_on_their_own_footprints(pose):
    """Pitch +-0.2, roll 0.2, yaw +-0.3, height 0.10-0.18 m: none is limited.

    The nominal footprint does not reach pitch 0.2 (the rear hips 0.16 sin 0.2 = 32 mm up:
    0.182 m over the ground, out of the legs' 0.95 x 0.2 m from feet 0.09 m out), yaw 0.3
    or height 0.18 m; each stands on its own footprint, checked here with the test's own
    rotations: every foot on the ground, within 0.95 of the leg's length from its hip.
    """
    limited, why = limits(pose)
    assert limited == pose and why == ""
    feet = footprint_for(pose, PoseParams(), LegKinematics.from_config(ROBOT),
                         ROBOT.joint_limits(), P_NOM)
    assert np.array_equal(feet[:, 2], P_NOM[:, 2])                  # on the ground
    r = rot_z(pose.yaw) @ rot_y(pose.pitch) @ rot_x(pose.roll)
    seen = np.array([r.T @ (f - np.array([0.0, 0.0, pose.height])) for f in feet])
    assert np.linalg.norm(seen - HIPS, axis=1).max() <= 0.95 * LEG + 1e-9


def test_a_pose_footprint_turns_with_the_yaw_and_draws_feet_in_toward_the_hips():
    """stance_footprint: the nominal feet turned by the yaw; too far ones drawn toward the hip."""
    turned = stance_footprint(P_NOM, BodyPose(yaw=0.3), HIPS, 1.0)    # nothing too far
    assert np.allclose(turned, P_NOM @ rot_z(0.3).T, atol=1e-12)
    up = BodyPose(height=0.03)
    feet = stance_footprint(P_NOM, up, HIPS, 0.1825)
    out0 = P_NOM[:, :2] - HIPS[:, :2]                                   # 0.090 m out
    out = feet[:, :2] - HIPS[:, :2]
    along = np.sum(out * out0, axis=1) / np.sum(out0 * out0, axis=1)
    assert np.allclose(out, along[:, None] * out0, atol=1e-12)          # straight in
    # 0.18 m below the hips: sqrt(0.1825^2 - 0.18^2) = 0.030 m out, less than half of
    # 0.090: held at half.
    assert np.allclose(along, 0.5, atol=1e-12)
    tall = stance_footprint(P_NOM, BodyPose(height=0.01), HIPS, 0.1825)
    far = np.hypot(*(tall[:, :2] - HIPS[:, :2]).T)
    # 0.16 m below: at most sqrt(0.1825^2 - 0.16^2) = 0.0878 m out (the middle legs, 0.085
    # m out, stay).
    expected = np.minimum(np.hypot(*out0.T), math.sqrt(0.1825 ** 2 - 0.16 ** 2))
    assert np.allclose(far, expected, atol=1e-12) and expected.min() < expected.max()


@pytest.mark.parametrize("pose", [BodyPose(height=0.05), BodyPose(0.03, 0.2, 0.2, 0.3)])
def test_a_pose_beyond_the_legs_reach_is_scaled_down_to_it(pose):
    """Scaled along the pose until a leg of its footprint is at max_leg_extension.

    Height 0.05 (0.20 m): with the feet drawn in halfway (0.045 m out from the hips) the
    legs reach sqrt(0.19^2 - 0.045^2) = 0.1846 m down: height offset 0.0346 m.
    """
    limited, why = limits(pose)
    assert "within reach" in why
    scale = [lv / v for lv, v in zip(limited, pose) if v != 0.0]
    assert max(scale) - min(scale) < 1e-12 and 0.0 < scale[0] < 1.0
    if pose == BodyPose(height=0.05):
        half = 0.5 * math.hypot(0.03, 0.085)
        assert limited.height == pytest.approx(math.sqrt((0.95 * LEG) ** 2 - half ** 2)
                                               - 0.15, abs=1e-5)
    kin, lim = LegKinematics.from_config(ROBOT), ROBOT.joint_limits()
    beyond = BodyPose(*(1.01 * v for v in limited))
    feet = footprint_for(beyond, PoseParams(), kin, lim, P_NOM)
    r = rot_z(beyond.yaw) @ rot_y(beyond.pitch) @ rot_x(beyond.roll)
    seen = np.array([r.T @ (f - np.array([0.0, 0.0, beyond.height])) for f in feet])
    assert not reachable(kin, lim, seen, 0.95)


@pytest.mark.parametrize("field", ["height", "roll", "pitch", "yaw"])
def test_a_non_finite_pose_is_refused_naming_the_field_and_changes_nothing(field):
    planner = GaitPlanner(ROBOT, gait_profile("thesis"))
    planner.set_pose(BodyPose(roll=0.1))
    with pytest.raises(ValueError, match=f"body pose {field} = nan is not finite"):
        planner.set_pose(BodyPose(**{field: math.nan}))
    assert planner.poser.target == BodyPose(roll=0.1) and planner.poses_limited == 0


def test_the_pose_moves_toward_the_command_at_its_rates():
    ramp = PoseRamp(PoseParams(angular_rate=0.5, height_rate=0.1))
    ramp.target = BodyPose(height=-0.03, roll=0.2, pitch=-0.05, yaw=0.1)
    pose = ramp.step(0.1)
    assert pose == pytest.approx((-0.01, 0.05, -0.05, 0.05), abs=1e-15)
    assert ramp.yaw_rate == pytest.approx(0.5)
    for _ in range(10):
        pose = ramp.step(0.1)
    assert pose == ramp.target and ramp.yaw_rate == 0.0


def standing(t: float):
    q = LegKinematics.from_config(ROBOT).inverse(P_NOM).reshape(-1)
    return measurement_from_state(t, q, np.zeros(18), ROBOT.nominal_height,
                                  (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                                  [True] * 6)


def test_the_plan_carries_the_pose_and_a_yaw_offset_keeps_the_walking_direction():
    planner = GaitPlanner(ROBOT, gait_profile("thesis"))
    planner.set_pose(BodyPose(height=-0.02, roll=0.1, pitch=-0.1, yaw=0.2))
    t, plans = 0.0, []
    for _ in range(300):                    # 0.6 s: the pose is reached (0.6 rad/s)
        plans.append(planner.update(standing(t)))
        t += 0.002
    # While the yaw offset moves, the desired yaw rate carries it (the heading hold's set
    # point integrates it); the planner's own walk does not turn.
    assert plans[10].yaw_rate == pytest.approx(0.6) and planner.yaw_rate == 0.0
    last = plans[-1]
    assert (last.height, last.roll, last.pitch, last.yaw_rate) == pytest.approx(
        (planner.params.body_height - 0.02, 0.1, -0.1, 0.0))
    assert last.stance.all()                 # standing posed: no step
    for _ in range(1000):                   # 2 s: the speed is reached (accel_limit)
        planner.set_command(0.2, 0.0, 0.0, t)    # forward in the command's frame
        plan = planner.update(standing(t))
        t += 0.002
    # The body is yawed 0.2 rad left of the walking direction: in its heading frame the
    # desired velocity points 0.2 rad right.
    assert math.atan2(plan.v_xy[1], plan.v_xy[0]) == pytest.approx(-0.2)
    assert math.hypot(*plan.v_xy) == pytest.approx(0.2)


# The robot posed -------------------------------------------------------------------------
STANDING = textwrap.dedent("""
    name: pose_standing
    description: standing, one pose after another, each held 1.3 s
    duration: 20.5
    settle_time: 0.5
    timeline:
      - {t: 0.0, speed: 0.0}
      - {t: 1.0, pose: {roll: 0.2}}
      - {t: 2.3, pose: {roll: -0.2}}
      - {t: 3.6, pose: {pitch: 0.2}}
      - {t: 4.9, pose: {}}
      - {t: 6.2, pose: {pitch: -0.2}}
      - {t: 7.5, pose: {}}
      - {t: 8.8, pose: {yaw: 0.3}}
      - {t: 10.1, pose: {}}
      - {t: 11.4, pose: {yaw: -0.3}}
      - {t: 12.7, pose: {}}
      - {t: 14.0, pose: {height: -0.05}}
      - {t: 15.3, pose: {}}
      - {t: 16.6, pose: {height: 0.03}}
      - {t: 17.9, pose: {pitch: 0.3}}
      - {t: 19.2, pose: {}}
""")
WALKING = textwrap.dedent("""
    name: pose_walking
    description: walking 0.2 m/s, posed nose up and low, then yawed beyond the nominal reach
    duration: 12.0
    settle_time: 0.5
    timeline:
      - {t: 0.0, speed: 0.2, heading: 0.0, turn_rate: 0.0}
      - {t: 2.0, pose: {height: -0.03, pitch: -0.15}}
      - {t: 8.0, pose: {yaw: 0.3}}
""")


def posed_run(text: str) -> dict:
    from pathlib import Path
    import tempfile

    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import load_scenario

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "pose.yaml"
        path.write_text(text)
        sc = load_scenario(path)
    out: list = []
    metrics, a = run_inprocess(sc, sim_out=out, score_estimator=False)
    qw, qx, qy, qz = a["qw"], a["qx"], a["qy"], a["qz"]
    return {"metrics": metrics, "t": a["t"], "z": a["z"], "x": a["x"], "y": a["y"],
            "roll": np.arctan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy)),
            "pitch": np.arcsin(np.clip(2 * (qw * qy - qz * qx), -1.0, 1.0)),
            "yaw": np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz)),
            "limited": out[1].poses_limited, "segments": sc.segments,
            "restances": out[1].restances, "gait": out[1].gait_name,
            "nominal": bool(np.array_equal(out[1].footprint, out[1].p_nom0))}


prefetch("body_pose", posed_run, {"standing": STANDING, "walking": WALKING},
         seconds=lambda text: 20.5 if "standing" in text else 12.0)


@pytest.mark.walk
def test_standing_each_pose_is_reached_within_a_second():
    r = fetch("body_pose")["standing"]
    assert not r["metrics"]["fell"]
    t = r["t"]
    base = {k: r[k][np.searchsorted(t, 0.9)] for k in ("z", "roll", "pitch", "yaw")}
    segments = [s for s in r["segments"] if s.pose is not None]
    for seg, nxt in zip(segments, segments[1:] + [None]):
        goal = seg.pose
        if seg.pose.pitch == 0.3:           # beyond reach: the limited pose is the goal
            goal, why = limits(seg.pose)
            assert "within reach" in why and 0.2 < goal.pitch < 0.25
        end = nxt.t if nxt is not None else t[-1]
        held = (t >= seg.t + 1.0) & (t < end)
        errors = {"z": r["z"][held] - base["z"] - goal.height,
                  "roll": r["roll"][held] - goal.roll, "pitch": r["pitch"][held] - goal.pitch,
                  "yaw": r["yaw"][held] - base["yaw"] - goal.yaw}
        for k, e in errors.items():
            bound = 0.005 if k == "z" else 0.02
            assert np.abs(e).max() < bound, (seg.t, goal, k, np.abs(e).max())
    assert r["limited"] == 1
    # The feet stepped to the poses' footprints (pitch, yaw, height: each there and back,
    # pitch 0.3 there) and stand on the nominal one again, in the thesis' tripod.
    assert r["restances"] >= 9 and r["nominal"] and r["gait"] == "tripod"


@pytest.mark.walk
def test_walking_a_pose_is_held_and_a_yaw_offset_keeps_the_walking_direction():
    r = fetch("body_pose")["walking"]
    m, t = r["metrics"], r["t"]
    assert not m["fell"] and r["limited"] == 0
    base_z = r["z"][(t >= 1.0) & (t < 2.0)].mean()      # the walk's own height, unposed
    held = (t >= 3.0) & (t < 8.0)
    assert np.sqrt(np.mean((r["pitch"][held] + 0.15) ** 2)) < 0.03
    assert np.sqrt(np.mean((r["z"][held] - (base_z - 0.03)) ** 2)) < 0.008
    # Yaw 0.3 rad is beyond the nominal footprint's reach: the feet step to its own
    # footprint as they walk (re-stance).
    yawed = t >= 9.0
    assert np.abs(r["yaw"][yawed] - 0.3).max() < 0.02 and r["restances"] == 1
    # Still along world x at the commanded speed (within 10 %), with the body turned.
    k = t >= 9.0
    dt = t[k][-1] - t[k][0]
    vx = (r["x"][k][-1] - r["x"][k][0]) / dt
    vy = (r["y"][k][-1] - r["y"][k][0]) / dt
    assert vx == pytest.approx(0.2, rel=0.1) and abs(vy) < 0.02


def test_the_pose_rotation_is_scipys_euler_zyx():
    """pose_rotation (written out, no scipy in the nodes) against scipy's Rotation, to 1e-15."""
    from scipy.spatial.transform import Rotation

    from hexapod_vmc.core.body_pose import BodyPose, pose_rotation

    rng = np.random.default_rng(11)
    for roll, pitch, yaw in rng.uniform(-1.5, 1.5, (200, 3)):
        expect = Rotation.from_euler("ZYX", (yaw, pitch, roll)).as_matrix()
        got = pose_rotation(BodyPose(roll=roll, pitch=pitch, yaw=yaw))
        assert np.abs(got - expect).max() < 1e-15
    assert np.array_equal(pose_rotation(BodyPose()), np.eye(3))
