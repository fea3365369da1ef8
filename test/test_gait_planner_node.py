"""The gait planner node's command schedule, driven in-process (deterministic).

A walk command stamped far ahead of simulation time (a wall-clock stamp) is refused, one
whose state is planned already takes effect at the next state, the schedule is bounded,
and a simulator reset drops the commands scheduled in the old run.
"""

from __future__ import annotations

import dataclasses

import pytest

rclpy = pytest.importorskip("rclpy")
from sensor_msgs.msg import JointState  # noqa: E402

from hexapod_common.conversions import stamp_to_ns  # noqa: E402
from hexapod_common.robot_config import RobotConfig  # noqa: E402
from hexapod_msgs.msg import WalkCommand  # noqa: E402
from hexapod_vmc.nodes.gait_planner_node import GaitPlannerNode  # noqa: E402

pytestmark = pytest.mark.ros


def command(speed: float, stamp_s: float) -> WalkCommand:
    msg = WalkCommand(speed=speed)
    ns = int(round(stamp_s * 1e9))
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    return msg


def state(stamp_s: float) -> JointState:
    import numpy as np

    from hexapod_common.kinematics import LegKinematics

    robot = RobotConfig()
    q = LegKinematics.from_config(robot).inverse(np.array(robot.nominal_foot_positions))
    msg = JointState(position=q.reshape(-1).tolist(), velocity=[0.0] * q.size)
    ns = int(round(stamp_s * 1e9))
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    return msg


def odom(stamp_s: float):
    from nav_msgs.msg import Odometry

    msg = Odometry()
    msg.pose.pose.position.z = RobotConfig().nominal_height
    msg.pose.pose.orientation.w = 1.0
    ns = int(round(stamp_s * 1e9))
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    return msg


def thesis_profile() -> list:
    """Return the thesis profile's planner parameters (config/profiles/thesis.yaml)."""
    from rclpy.parameter import Parameter

    from hexapod_vmc.core.gait_planner import profile_values

    return [Parameter(k, value=v) for k, v in profile_values("thesis").items()]


@pytest.fixture()
def planner_node(ros_node):
    """Give a planner node on the thesis profile (it plans from joints and contacts alone)."""
    node = GaitPlannerNode(parameter_overrides=thesis_profile())
    yield node
    node.destroy_node()


def test_wall_clock_stamps_are_refused_and_late_ones_apply_at_the_next_state(planner_node):
    node = planner_node
    node.plan(state(2.0), [True] * 6)                    # a state at 2 s is planned
    node.walk_callback(command(0.3, 1_797_000_000.0))    # a wall-clock stamp
    assert node.queue == []
    node.walk_callback(command(0.25, 61.0))              # 59 s ahead: within max_ahead
    node.walk_callback(command(0.2, 1.0))                # its state is past
    stamps = [c[0] for c in node.queue]
    assert stamps == [2_000_000_001, 61_000_000_000]     # next state first, then the 61 s
    node.plan(state(2.002), [True] * 6)
    assert node.planner.command[0] == pytest.approx(0.2)
    assert [c[0] for c in node.queue] == [61_000_000_000]
    # The plan says when its command was given: here after its state (off the tick grid).
    assert stamp_to_ns(node.last_msg.command.header.stamp) == 2_000_000_001


def test_each_plan_carries_the_stamp_of_the_command_it_was_planned_with(planner_node):
    """GaitCommand.command.header.stamp: the stamp of the walk command in force (0 before)."""
    node = planner_node
    node.walk_callback(command(0.2, 0.5))
    got = []
    for k in range(248, 253):
        node.plan(state(k * 0.002), [True] * 6)
        got.append((stamp_to_ns(node.last_msg.command.header.stamp),
                    node.last_msg.command.speed))
    assert got == [(0, 0.0), (0, 0.0), (500_000_000, pytest.approx(0.2)),
                   (500_000_000, pytest.approx(0.2)), (500_000_000, pytest.approx(0.2))]
    node.walk_callback(command(0.1, 0.0))               # stamp 0: given at the next state
    node.plan(state(0.506), [True] * 6)
    assert stamp_to_ns(node.last_msg.command.header.stamp) == 506_000_000


def test_the_schedule_is_bounded_and_a_reset_drops_the_old_run(planner_node):
    node = planner_node
    node.schedule = dataclasses.replace(node.schedule, max_queued=5)
    node.plan(state(1.0), [True] * 6)
    for k in range(10):
        node.walk_callback(command(0.1, 2.0 + k))
    assert len(node.queue) == 5
    node.walk_callback(command(0.3, 0.0))                # stamp 0: at the next state
    assert len(node.queue) == 5                          # the bound holds for it too
    node.plan(state(0.0), [True] * 6)                    # time went back: a reset
    assert node.queue == []


@pytest.mark.parametrize("field,value", [("velocity", [0.0] * 19), ("position", [0.0] * 17),
                                         ("velocity", [float("nan")] * 18)])
def test_a_malformed_state_is_skipped_without_moving_or_resetting_the_planner(planner_node,
                                                                              field, value):
    """Found by test_fuzz: 18 positions with 19 velocities crashed the planner (exit 2)."""
    node = planner_node
    node.plan(state(2.0), [True] * 6)
    planned = node.last_msg
    bad = state(1.0)                    # older, and malformed: must not reset the planner
    setattr(bad, field, value)
    node.plan(bad, [True] * 6)
    assert node.last_ns == 2_000_000_000 and node.last_msg is planned
    bad = state(3.0)                    # newer, malformed: must not move its time
    setattr(bad, field, value)
    node.plan(bad, [True] * 6)
    assert node.last_ns == 2_000_000_000
    node.plan(state(2.002), [True] * 6)           # the stream goes on
    assert node.last_ns == 2_002_000_000


def test_a_stray_older_state_within_the_window_does_not_reset_the_planner(planner_node):
    node = planner_node
    node.plan(state(2.0), [True] * 6)
    node.plan(state(2.002), [True] * 6)
    cycles_state = node.planner.machine.state
    node.plan(state(2.001), [True] * 6)          # between two ticks, older: skipped
    assert node.last_ns == 2_002_000_000 and node.planner.machine.state == cycles_state
    node.plan(state(0.0), [True] * 6)            # a reset (beyond the window): taken
    assert node.last_ns == 0


def test_a_planner_that_fell_behind_plans_the_newest_states(planner_node):
    """Realtime: with BEHIND newer states complete, the oldest is skipped, not planned late.

    Two waiting states (the most lockstep ever has: the simulator publishes the next state
    only after the torques that need this plan) are both planned, in order.
    """
    from hexapod_vmc.nodes.gait_planner_node import BEHIND

    node = planner_node
    planned: list[int] = []
    plan = node.plan
    node.plan = lambda js, contact: (planned.append(js.header.stamp.nanosec), plan(js, contact))
    for k in (2, 4):                                  # lockstep's worst case: two waiting
        node.pending.put(k * 1_000_000, state(k * 1e-3))
        node.contacts.put(k * 1_000_000, [True] * 6)
        node.odoms.put(k * 1_000_000, odom(k * 1e-3))
    node._retry_pending()
    assert planned == [2_000_000, 4_000_000] and node.skipped_states == 0
    planned.clear()
    for k in range(6, 16, 2):                         # five states came while it was busy
        node.pending.put(k * 1_000_000, state(k * 1e-3))
        node.contacts.put(k * 1_000_000, [True] * 6)
        node.odoms.put(k * 1_000_000, odom(k * 1e-3))
    node._retry_pending()
    assert BEHIND == 2
    assert planned == [12_000_000, 14_000_000] and node.skipped_states == 3
    assert node.last_ns == 14_000_000


@pytest.mark.parametrize("name, value", [("ground_following", True),
                                         ("terrain_reflexes", True), ("capture_gain", 1.0)])
def test_a_state_is_planned_once_its_odometry_is_in(ros_node, request, name, value):
    """The support plane needs the body pose of the state's own stamp (/odom).

    The swing reflexes and the capture step need its twist. Each alone on the thesis profile.
    """
    from rclpy.parameter import Parameter

    node = GaitPlannerNode(parameter_overrides=[p for p in thesis_profile() if p.name != name]
                           + [Parameter(name, value=value)])
    request.addfinalizer(node.destroy_node)
    assert node.odom_sub is not None
    node.pending.put(2_000_000, state(2e-3))
    node.contacts.put(2_000_000, [True] * 6)
    node._retry_pending()
    assert node.last_ns == -1                         # waiting for /odom
    node.take("odometry", 2_000_000, odom(2e-3))
    assert node.last_ns == 2_000_000
    if name == "ground_following":
        # The nominal stance 0.15 m below a body at z = 0.15: the feet's centres at z = 0,
        # the ground a foot radius below; the plan holds body_height above that ground.
        p = node.planner.params
        foot = node.planner.robot.foot_radius
        assert node.last_msg.body_height == pytest.approx(p.body_height - foot, abs=1e-9)


def test_with_the_defaults_the_planner_waits_for_odometry(ros_node, request):
    node = GaitPlannerNode()
    request.addfinalizer(node.destroy_node)
    assert node.planner.params.ground_following and node.odom_sub is not None
    node.pending.put(2_000_000, state(2e-3))
    node.contacts.put(2_000_000, [True] * 6)
    node._retry_pending()
    assert node.last_ns == -1                         # waiting for /odom


def test_a_state_whose_odometry_never_comes_is_left_out_not_planned_from_no_pose(
        ros_node, request):
    """Realtime: a state without its /odom is skipped once a newer state is complete.

    The estimator had no estimate of it (its IMU reading was missed at start-up, say) while
    the next state came with its foot contacts and its /odom. Planned from no pose, the
    state would measure the body at zero height: the support plane's first fit, taken
    whole, put the ground 0.15 m too low and the next plans held the body near the floor
    (a realtime start of the default graph pulled the body down to 0.05-0.08 m in 16 of
    27 starts, by hand, 2026-12-24). It waits while no newer state is complete.
    """
    node = GaitPlannerNode()
    request.addfinalizer(node.destroy_node)
    planned: list[int] = []
    plan = node.plan
    node.plan = lambda js, contact: (planned.append(js.header.stamp.nanosec), plan(js, contact))
    for k in (2, 4):
        node.pending.put(k * 1_000_000, state(k * 1e-3))
        node.contacts.put(k * 1_000_000, [True] * 6)
    node._retry_pending()
    assert planned == [] and node.no_body_state == 0      # both wait for their /odom
    node.take("odometry", 4_000_000, odom(4e-3))           # 2 ms's never comes
    assert planned == [4_000_000] and node.no_body_state == 1
    p = node.planner.params
    foot = node.planner.robot.foot_radius
    assert node.last_msg.body_height == pytest.approx(p.body_height - foot, abs=1e-9)


def test_without_ground_following_the_planner_needs_no_odometry(planner_node):
    node = planner_node
    assert not node.planner.params.ground_following         # the thesis profile
    assert node.odom_sub is None
    node.pending.put(2_000_000, state(2e-3))
    node.contacts.put(2_000_000, [True] * 6)
    node._retry_pending()
    assert node.last_ns == 2_000_000


def test_a_walk_command_switches_the_gait_and_an_unknown_one_is_refused(planner_node):
    node = planner_node
    node.plan(state(1.0), [True] * 6)
    msg = command(0.1, 0.0)
    msg.gait = "ripple"
    node.walk_callback(msg)
    node.plan(state(1.002), [True] * 6)
    assert node.planner.requested == "ripple" and node.planner.command[0] == pytest.approx(0.1)
    bad = command(0.05, 0.0)
    bad.gait = "gallop"
    node.walk_callback(bad)                       # refused whole, by name: nothing queued
    assert node.queue == [] and node.skipped.counts.get("walk command value") == 1
    node.plan(state(1.004), [True] * 6)
    assert node.planner.requested == "ripple" and node.planner.command[0] == pytest.approx(0.1)


def test_a_bad_gait_parameter_stops_start_up_with_its_name(ros_node):
    from rclpy.parameter import Parameter

    with pytest.raises(ValueError, match="parameter 'gait' = 'gallop'"):
        GaitPlannerNode(parameter_overrides=[Parameter("gait", value="gallop")])


def test_a_body_pose_applies_at_its_stamp_is_limited_with_a_count_and_a_nan_one_is_refused(
        planner_node):
    from hexapod_msgs.msg import BodyPose as BodyPoseMsg

    node = planner_node
    node.plan(state(1.0), [True] * 6)
    msg = BodyPoseMsg(height=-0.02, roll=0.1)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1, 4_000_000       # at 1.004 s
    node.pose_callback(msg)
    node.plan(state(1.002), [True] * 6)
    assert tuple(node.planner.poser.target) == (0.0, 0.0, 0.0, 0.0)      # not yet
    node.plan(state(1.004), [True] * 6)
    assert tuple(node.planner.poser.target) == (-0.02, 0.1, 0.0, 0.0)
    node.pose_callback(BodyPoseMsg(pitch=0.5))                          # beyond the range
    node.plan(state(1.006), [True] * 6)
    assert node.planner.poser.target.pitch < 0.25 and node.planner.poses_limited == 1
    node.pose_callback(BodyPoseMsg(yaw=float("nan")))                   # refused whole
    assert node.queue == [] and node.skipped.counts.get("body pose value") == 1
    node.plan(state(1.008), [True] * 6)
    assert node.planner.poser.target.pitch > 0.0 and node.planner.poses_limited == 1


def test_the_leg_service_takes_a_leg_out_and_refuses_an_unknown_one_with_its_name(
        planner_node):
    from hexapod_msgs.srv import SetLegService

    node = planner_node
    node.plan(state(1.0), [True] * 6)
    bad = node.leg_service_callback(SetLegService.Request(leg="LX", in_service=False),
                                    SetLegService.Response())
    assert not bad.success and "no leg 'LX'; the legs are LF, LM, LR, RF, RM, RR" in bad.message
    ok = node.leg_service_callback(SetLegService.Request(leg="RM", in_service=False),
                                   SetLegService.Response())
    assert ok.success and list(node.planner.in_service) == [True] * 4 + [False, True]
    node.plan(state(1.002), [True] * 6)
    assert list(node.last_msg.in_service) == [True] * 4 + [False, True]
    assert node.planner.leg_requests_refused == 1
