"""Malformed messages on every topic the nodes subscribe to do not stop them or the robot.

The three nodes as processes (lockstep) walk the robot at 0.3 m/s while this test
publishes, seeded, a few thousand malformed messages: on the state topics (joint states,
odometry, foot contacts), the plan (gait commands), the torques, and the user inputs (walk
commands, /cmd_vel, pushes). Each has something wrong: random sizes, NaN / inf / huge
values, walk states outside Fig. 5-3, load shares outside [0, 1], wrong joint names, and
stamps that are 0, far in the future or past, or between two control ticks. User inputs
get only values the nodes must refuse (a valid command would legitimately steer the
robot). Afterwards every node is alive (and stops cleanly), the robot has not fallen, and
it walks on at the commanded speed.
"""

from __future__ import annotations

import math
import random

import pytest
from ros_helpers import TRUTH, executable, ros_args, spin_until, start, stop

rclpy = pytest.importorskip("rclpy")
from geometry_msgs.msg import Point, Twist, Vector3  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from hexapod_msgs.msg import (  # noqa: E402
    BodyPose,
    BodyPush,
    FootContacts,
    GaitCommand,
    JointTorques,
    WalkCommand,
)

pytestmark = pytest.mark.ros

SEED = 20261215
MESSAGES = 3000
PER_SPIN = 50       # about 6 a topic: within the nodes' queues of 10
BAD_FLOATS = [math.nan, math.inf, -math.inf, 1e308, -1e308, 1e30]


class Rng:
    """The numpy Generator calls the fuzz makes, on Python's random.

    A numpy call per field value made the fuzz CPU-bound in this process (70 us a value).
    """

    def __init__(self, seed: int):
        self._r = random.Random(seed)
        self.random, self.uniform, self.normal = (self._r.random, self._r.uniform,
                                                  lambda: self._r.gauss(0.0, 1.0))

    def choice(self, seq):
        return seq[self._r.randrange(len(seq))]

    def integers(self, low: int, high: int | None = None, size: int | None = None):
        """Like Generator.integers: [0, low) or [low, high); ``size`` values as a list."""
        low, high = (0, low) if high is None else (low, high)
        if size is None:
            return self._r.randrange(low, high)
        return [self._r.randrange(low, high) for _ in range(size)]


class Fuzzer:
    """Seeded malformed messages; ``now_ns`` is the latest simulation time seen on /odom."""

    def __init__(self, node, seed: int):
        self.rng = Rng(seed)
        self.now_ns = 0
        self.pubs = {
            "joint_states": node.create_publisher(JointState, "/joint_states", 10),
            "odom": node.create_publisher(Odometry, "/odom", 10),
            "foot_contacts": node.create_publisher(FootContacts, "/hexapod/foot_contacts", 10),
            "gait_command": node.create_publisher(GaitCommand, "/hexapod/gait_command", 10),
            "joint_torques": node.create_publisher(JointTorques, "/hexapod/joint_torques", 10),
            "walk_command": node.create_publisher(WalkCommand, "/hexapod/walk_command", 10),
            "cmd_vel": node.create_publisher(Twist, "/cmd_vel", 10),
            "push": node.create_publisher(BodyPush, "/hexapod/push", 10),
            "body_pose": node.create_publisher(BodyPose, "/hexapod/body_pose", 10),
        }
        self.sent = dict.fromkeys(self.pubs, 0)

    # Field values ------------------------------------------------------------------------
    def number(self, good: float = 0.0) -> float:
        r = self.rng.random()
        if r < 0.4:
            return float(self.rng.choice(BAD_FLOATS))
        return float(good + self.rng.normal() * 10.0 ** int(self.rng.integers(-3, 4)))

    def numbers(self, n_good: int) -> list[float]:
        n = int(self.rng.choice([0, 1, n_good - 1, n_good, n_good + 1, 40]))
        return [self.number() for _ in range(max(n, 0))]

    def stamp(self, header) -> None:
        """0, far future, far past, or between two ticks near now (never a tick's stamp)."""
        kind = self.rng.integers(4)
        if kind == 0:
            ns = 0
        elif kind == 1:
            ns = self.now_ns + int(self.rng.integers(10**9, 2**31 * 10**9 // 4))
        elif kind == 2:
            ns = int(self.rng.integers(0, max(self.now_ns - 10**9, 1)))
        else:
            tick = self.now_ns - self.now_ns % 2_000_000 + 2_000_000 * int(
                self.rng.integers(-20, 20))
            ns = max(0, tick + int(self.rng.integers(1, 2_000_000)))
        header.stamp.sec, header.stamp.nanosec = divmod(ns, 10**9)

    # Messages ----------------------------------------------------------------------------
    def joint_states(self):
        m = JointState()
        self.stamp(m.header)
        m.name = [f"j{i}" for i in range(int(self.rng.integers(0, 20)))]
        m.position, m.velocity, m.effort = (self.numbers(18) for _ in range(3))
        return m

    def odom(self):
        m = Odometry()
        self.stamp(m.header)
        p, q = m.pose.pose.position, m.pose.pose.orientation
        p.x, p.y, p.z = self.number(), self.number(), self.number(0.15)
        q.x, q.y, q.z, q.w = self.number(), self.number(), self.number(), self.number(1.0)
        v = m.twist.twist.linear
        v.x, v.y, v.z = self.number(), self.number(), self.number()
        return m

    def foot_contacts(self):
        m = FootContacts()
        self.stamp(m.header)
        n = int(self.rng.choice([0, 3, 5, 6, 7, 12]))
        m.leg_names = ["LF", "LM", "LR", "RF", "RM", "RR", "XX"][:min(n, 7)]
        m.in_contact = [bool(b) for b in self.rng.integers(0, 2, n)]
        m.position = [Point(x=self.number(), y=self.number(), z=self.number())
                      for _ in range(int(self.rng.integers(0, 8)))]
        m.force = [Vector3(x=self.number(), y=self.number(), z=self.number())
                   for _ in range(int(self.rng.integers(0, 8)))]
        return m

    def gait_command(self):
        m = GaitCommand()
        self.stamp(m.header)
        m.walk_state = int(self.rng.choice([0, 3, 6, 7, 42, 255]))
        n = int(self.rng.choice([0, 5, 6, 7]))
        m.leg_names = ["LF", "LM", "LR", "RF", "RM", "RR", "XX"][:n]
        m.stance = [bool(b) for b in self.rng.integers(0, 2, n)]
        m.landing = [bool(b) for b in self.rng.integers(0, 2, int(self.rng.choice([0, n])))]
        m.load_share_a = self.number(0.5)
        m.body_velocity = Vector3(x=self.number(), y=self.number(), z=self.number())
        m.yaw_rate, m.body_height = self.number(), self.number(0.15)
        m.body_roll, m.body_pitch = self.number(), self.number()
        m.foot_targets = [Point(x=self.number(), y=self.number(), z=self.number(-0.15))
                          for _ in range(int(self.rng.choice([0, 5, 6, 7])))]
        m.pods = [Point(x=self.number()) for _ in range(int(self.rng.integers(0, 4)))]
        m.lag = self.numbers(2)
        m.lift_threshold, m.down_threshold = self.number(), self.number()
        return m

    def joint_torques(self):
        m = JointTorques()
        self.stamp(m.header)
        m.effort = self.numbers(18)
        if self.rng.random() < 0.5:
            m.name = [f"j{i}" for i in range(len(m.effort))]
        return m

    def walk_command(self):
        # Only what must be refused: a non-finite value, or a stamp beyond schedule.max_ahead.
        m = WalkCommand(speed=0.3, heading=0.0, turn_rate=0.0)
        if self.rng.random() < 0.7:
            setattr(m, str(self.rng.choice(["speed", "heading", "turn_rate"])),
                    float(self.rng.choice(BAD_FLOATS[:3])))
        else:
            ns = self.now_ns + int(self.rng.integers(61 * 10**9, 10**6 * 10**9))
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(ns, 10**9)
        return m

    def cmd_vel(self):
        m = Twist()
        field = [m.linear, m.angular][int(self.rng.integers(2))]
        setattr(field, str(self.rng.choice(["x", "y", "z"])),
                float(self.rng.choice(BAD_FLOATS[:3])))
        return m

    def push(self):
        # Refused: non-finite, beyond max_push_force / torque / duration, or far ahead.
        m = BodyPush(duration=0.1)
        kind = self.rng.integers(4)
        if kind == 0:
            m.force.x = float(self.rng.choice(BAD_FLOATS))
        elif kind == 1:
            m.force.z = float(self.rng.uniform(501, 1e9))
        elif kind == 2:
            m.duration = float(self.rng.choice([0.0, -1.0, 1e5, math.nan]))
        else:
            ns = self.now_ns + int(self.rng.integers(3601 * 10**9, 10**7 * 10**9))
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(ns, 10**9)
        return m

    def body_pose(self):
        # Refused: a non-finite field, or stamped far ahead.
        m = BodyPose()
        if self.rng.integers(2):
            setattr(m, str(self.rng.choice(["height", "roll", "pitch", "yaw"])),
                    float(self.rng.choice(BAD_FLOATS[:3])))
        else:
            m.pitch = 0.1
            ns = self.now_ns + int(self.rng.integers(61 * 10**9, 10**6 * 10**9))
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(ns, 10**9)
        return m

    def publish_one(self):
        topic = str(self.rng.choice(list(self.pubs)))
        self.pubs[topic].publish(getattr(self, topic)())
        self.sent[topic] += 1


@pytest.fixture
def graph(tmp_path):
    procs = {}
    try:        # the nodes started are stopped also when a later one cannot start
        procs["gait_planner"] = start([executable("gait_planner"), *ros_args(
            {"command_timeout": 60.0})], tmp_path / "gait_planner.log")
        procs["controller"] = start([executable("controller")], tmp_path / "controller.log")
        procs["simulator"] = start([executable("simulator"), *ros_args(
            {**TRUTH, "watchdog_timeout": 5.0, "start_subscribers":
             '["/joint_states:2", "/odom:1", "/hexapod/foot_contacts:1"]'})],
            tmp_path / "simulator.log")
        yield procs, tmp_path
    finally:
        codes = {name: stop(p) for name, p in procs.items()}
    assert codes == dict.fromkeys(procs, 0), codes       # each was alive and stopped cleanly


def test_malformed_messages_on_every_topic_leave_the_robot_walking(graph, ros_node):
    procs, logs = graph
    # The robot as the simulator sees it: /tf (odom -> base_link, 50 Hz), a topic the fuzz
    # leaves alone (it does publish on /odom).
    from tf2_msgs.msg import TFMessage

    odom = []

    def on_tf(msg):
        for t in msg.transforms:
            if t.child_frame_id == "base_link":
                odom.append(t)
    ros_node.create_subscription(TFMessage, "/tf", on_tf, 100)
    walk = ros_node.create_publisher(WalkCommand, "/hexapod/walk_command", 10)
    fuzz = Fuzzer(ros_node, SEED)

    def t():
        if not odom:
            return -1.0
        return odom[-1].header.stamp.sec + odom[-1].header.stamp.nanosec * 1e-9

    def position():
        p = odom[-1].transform.translation
        return p.x, p.y, p.z

    last_cmd = [-1.0]

    def command():
        if t() - last_cmd[0] >= 0.2 or last_cmd[0] < 0:
            walk.publish(WalkCommand(speed=0.3))
            last_cmd[0] = max(t(), 0.0)

    # Walking first.
    def walking():
        command()
        return t() >= 2.0
    assert spin_until(ros_node, walking, 300), (logs / "simulator.log").read_text()[-2000:]
    # The fuzz, while it walks: PER_SPIN messages per spin of this node (which waits for the
    # next /tf, at most 20 ms): 3000 in 3-6 s of simulated time (six runs, 2026-12-24).
    x0 = position()[0]
    t0 = t()

    def fuzzing():
        command()
        fuzz.now_ns = odom[-1].header.stamp.sec * 10**9 + odom[-1].header.stamp.nanosec
        for _ in range(PER_SPIN):
            fuzz.publish_one()
        return sum(fuzz.sent.values()) >= MESSAGES
    assert spin_until(ros_node, fuzzing, 900)
    for name, p in procs.items():
        assert p.poll() is None, f"{name} died:\n" + (logs / f"{name}.log").read_text()[-3000:]
    z_during = [m.transform.translation.z for m in odom
                if m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 >= t0]
    assert min(z_during) >= 0.12, min(z_during)               # never fell
    # And it walks on, forward at about 0.3 m/s.
    x1, t1 = position()[0], t()
    assert spin_until(ros_node, lambda: (command(), t() >= t1 + 3.0)[1], 300)
    x2, _, z2 = position()
    assert x2 - x1 >= 0.5 * 0.3 * 3.0 and z2 >= 0.12, (x1, x2, z2)
    # And while it was fuzzed it walked too, near the commanded 0.3 m/s: 0.267-0.288 m/s
    # in four runs (before the clock was the time base and a /cmd_vel with a NaN in an
    # unused field was refused, 0.03-0.06 m/s).
    print("fuzz sent", fuzz.sent, f"over {t1 - t0:.2f} s of simulated time; walked "
          f"{x1 - x0:.2f} m meanwhile")
    assert x1 - x0 >= 0.8 * 0.3 * (t1 - t0), (x0, x1, t0, t1)
