"""The simulator node as a separate process over DDS.

The simulator node as a separate process over DDS: lockstep stepping, rejected commands, the
watchdog, real-time publishing rates and start-up parameter checks.
"""

from __future__ import annotations

import subprocess

import pytest
from ros_helpers import TRUTH, executable, ros_args, spin_until, start, stop

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from hexapod_msgs.msg import FootContacts, JointTorques  # noqa: E402

pytestmark = pytest.mark.ros
CONTROL_PERIOD_NS = 2_000_000


def ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class Probe:
    """The test's own node: records what the simulator publishes, sends torques."""

    def __init__(self, node):
        self.node = node
        self.joint_stamps: list[int] = []
        self.odom_stamps: list[int] = []
        self.contact_stamps: list[int] = []
        self.diag: dict[str, str] = {}
        self.diag_level = None
        self.diag_message = ""
        self.pub = node.create_publisher(JointTorques, "/hexapod/joint_torques", 100)
        # KEEP_ALL: a busy test process must not drop states (the rate test looks at gaps).
        keep_all = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                              reliability=ReliabilityPolicy.RELIABLE)
        self.subs = [
            node.create_subscription(JointState, "/joint_states", self.on_joints, keep_all),
            node.create_subscription(Odometry, "/odom", self.on_odom, keep_all),
            node.create_subscription(FootContacts, "/hexapod/foot_contacts", self.on_contacts,
                                     keep_all),
            node.create_subscription(DiagnosticArray, "/diagnostics", self.on_diag, 10),
        ]
        self.answer = 0          # answer this many more new states with zero torque
        self.answered: set[int] = set()

    def close(self):
        for sub in self.subs:
            self.node.destroy_subscription(sub)
        self.node.destroy_publisher(self.pub)

    def unique_stamps(self) -> list[int]:
        return sorted(set(self.joint_stamps))

    def on_joints(self, msg):
        """Answer every state like a controller, a re-sent one too.

        Answer like a controller: every state, including a re-sent one (our earlier answer may have
        been lost while discovery was still going on).
        """
        stamp = ns(msg.header.stamp)
        self.joint_stamps.append(stamp)
        if stamp in self.answered:
            self.send(msg.header.stamp, [0.0] * 18)
        elif self.answer > 0:
            self.answer -= 1
            self.answered.add(stamp)
            self.send(msg.header.stamp, [0.0] * 18)

    def send(self, stamp, effort):
        cmd = JointTorques()
        cmd.header.stamp = stamp
        cmd.effort = effort
        self.pub.publish(cmd)

    def on_odom(self, msg):
        self.odom_stamps.append(ns(msg.header.stamp))

    def on_contacts(self, msg):
        self.contact_stamps.append(ns(msg.header.stamp))

    def on_diag(self, msg):
        for status in msg.status:
            if status.name.startswith("hexapod_sim"):
                self.diag = {kv.key: kv.value for kv in status.values}
                self.diag_level, self.diag_message = status.level, status.message



@pytest.fixture
def probe(ros_node):
    p = Probe(ros_node)
    yield p
    p.close()


def start_sim(tmp_path, **params):
    log = tmp_path / "simulator.log"
    proc = start([executable("simulator"), *ros_args({**TRUTH, **params})], log)
    return proc, log


def test_lockstep_steps_exactly_once_per_command(tmp_path, probe, ros_node):
    proc, log = start_sim(tmp_path, watchdog_timeout=60.0)
    try:
        assert spin_until(ros_node, lambda: probe.joint_stamps, 60), log.read_text()
        probe.answer = 300
        assert spin_until(ros_node, lambda: len(probe.unique_stamps()) == 301, 120), \
            (len(probe.unique_stamps()), log.read_text())
        # Nothing more may happen without commands (republishing keeps the same stamp).
        spin_until(ros_node, lambda: False, 1.0)
        stamps = probe.unique_stamps()
        assert len(stamps) == 301
        assert stamps == [k * CONTROL_PERIOD_NS for k in range(301)]
        assert spin_until(ros_node, lambda: probe.diag.get("ticks") == "300", 5), probe.diag
        # Every command stepped once, except answers to a re-sent state that came after its
        # step (the probe answers re-sends too, as a controller does): counted stale, not
        # applied. (Seen once in CI with the simulator under SCHED_FIFO: 301 commands.)
        assert int(probe.diag["commands"]) - int(probe.diag["stale"]) == 300
        assert probe.diag["rejected"] == "0"
    finally:
        assert stop(proc) == 0, log.read_text()


def test_rejected_commands_are_not_applied(tmp_path, probe, ros_node):
    proc, log = start_sim(tmp_path, watchdog_timeout=60.0)
    try:
        assert spin_until(ros_node, lambda: probe.joint_stamps, 60), log.read_text()
        from builtin_interfaces.msg import Time
        t0 = Time(sec=0, nanosec=0)
        probe.send(t0, [0.0] * 17)                       # wrong length
        probe.send(t0, [0.0] * 17 + [float("nan")])      # NaN
        probe.send(t0, [float("inf")] + [0.0] * 17)      # inf
        spin_until(ros_node, lambda: False, 1.0)
        assert probe.unique_stamps() == [0]              # none of them stepped the sim
        probe.send(t0, [0.0] * 18)                       # a valid one does
        assert spin_until(ros_node, lambda: probe.unique_stamps() == [0, CONTROL_PERIOD_NS], 10)
        assert spin_until(ros_node, lambda: probe.diag.get("rejected") == "3"
                          and probe.diag.get("ticks") == "1", 5), probe.diag
    finally:
        stop(proc)
    text = log.read_text()
    assert "rejected joint torque command: 17 values, expected 18" in text
    assert "rejected joint torque command: non-finite values" in text


def test_watchdog_engages_and_releases(tmp_path, probe, ros_node):
    proc, log = start_sim(tmp_path, watchdog_timeout=0.3)
    try:
        assert spin_until(ros_node, lambda: probe.diag.get("watchdog") == "engaged", 30), \
            log.read_text()
        engaged_ticks = int(probe.diag["ticks"])
        # It kept stepping, safely: new states keep coming. (Waited for: the diagnostics
        # that said "engaged" can be taken before the states already queued behind them.)
        assert spin_until(ros_node, lambda: len(probe.unique_stamps()) >= 2, 30), probe.diag
        probe.answer = 10 ** 6
        assert spin_until(ros_node, lambda: probe.diag.get("watchdog") == "ok"
                          and int(probe.diag.get("commands", 0)) > 50, 30), probe.diag
        assert int(probe.diag["ticks"]) > engaged_ticks
    finally:
        probe.answer = 0
        stop(proc)
    text = log.read_text()
    assert "watchdog engaged" in text and "watchdog released" in text


@pytest.mark.parametrize("pacing", ["realtime", "lockstep"])
def test_use_sim_time_does_not_stop_the_clock_it_drives(tmp_path, probe, ros_node, pacing):
    """With use_sim_time the simulator still steps and publishes /clock.

    Its timers run on the wall clock: they would otherwise wait for the clock they drive.
    No torques are sent here, so the watchdog steps it.
    """
    from rosgraph_msgs.msg import Clock

    clocks = []
    sub = ros_node.create_subscription(Clock, "/clock", lambda m: clocks.append(
        m.clock.sec + m.clock.nanosec * 1e-9), 10)
    proc, log = start_sim(tmp_path, pacing=pacing, use_sim_time="true",
                          watchdog_timeout=0.05)
    try:
        assert spin_until(ros_node, lambda: clocks and clocks[-1] >= 0.2, 60), log.read_text()
        assert proc.poll() is None
    finally:
        stop(proc)
        ros_node.destroy_subscription(sub)
    assert clocks == sorted(clocks)


def test_realtime_publishes_at_the_configured_rates(tmp_path, probe, ros_node):
    proc, log = start_sim(tmp_path, pacing="realtime", odom_rate_hz=100.0,
                          contacts_rate_hz=250.0, watchdog_timeout=60.0)
    try:
        probe.answer = 10 ** 6
        assert spin_until(ros_node, lambda: len(probe.odom_stamps) >= 60, 60), log.read_text()
        assert spin_until(ros_node, lambda: "late" in probe.diag, 5)
    finally:
        probe.answer = 0
        stop(proc)
    # Rates in simulation time: every state is one 2 ms tick; odom every 10 ms; contacts
    # every 4 ms. (No wall-clock assertion: late and missing counts are reported instead.)
    js = probe.unique_stamps()
    assert all(b - a == CONTROL_PERIOD_NS for a, b in zip(js, js[1:]))
    od = sorted(set(probe.odom_stamps))
    assert all(b - a == 10_000_000 for a, b in zip(od, od[1:]))
    fc = sorted(set(probe.contact_stamps))
    assert all(b - a == 4_000_000 for a, b in zip(fc, fc[1:]))
    assert {"late", "missing"} <= set(probe.diag)


@pytest.mark.parametrize("params, message", [
    ({"timestep": -0.5}, "parameter 'timestep' is refused (physics timestep [s, range "
                         "[1e-05, 0.01]]): Invalid parameter value (-0.5)"),
    ({"odom_rate_hz": 300.0}, "parameter 'odom_rate_hz' = 300.0 Hz must divide"),
    ({"pacing": "fast"}, "parameter 'pacing' = 'fast' must be lockstep or realtime"),
    ({"sched_priority": 120}, "parameter 'sched_priority': Invalid parameter value (120)"),
])
def test_bad_parameter_stops_start_up_with_its_name(params, message):
    out = subprocess.run([executable("simulator"), *ros_args(params)], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode != 0
    assert message in out.stdout + out.stderr


def test_reset_push_pendulum_and_target_over_ros(tmp_path, probe, ros_node):
    from geometry_msgs.msg import PointStamped
    from std_srvs.srv import Trigger

    from hexapod_msgs.msg import BodyPush

    seen = {"pend": None, "target": None, "odom": None, "origin_at_0": False}

    def on_odom(m):
        seen["odom"] = m
        # Kept as a flag: the probe answers at once, so the state at t = 0 is soon
        # followed by newer ones.
        if ns(m.header.stamp) == 0 and abs(m.pose.pose.position.y) < 1e-9:
            seen["origin_at_0"] = True

    subs = [
        ros_node.create_subscription(JointState, "/hexapod/pendulum",
                                     lambda m: seen.__setitem__("pend", m), 10),
        ros_node.create_subscription(PointStamped, "/hexapod/target",
                                     lambda m: seen.__setitem__("target", m), 10),
        ros_node.create_subscription(Odometry, "/odom", on_odom, 10),
    ]
    push_pub = ros_node.create_publisher(BodyPush, "/hexapod/push", 10)
    proc, log = start_sim(tmp_path, watchdog_timeout=60.0, pendulum=True,
                          pendulum_initial_angle=0.05, target_path="circle")
    try:
        probe.answer = 10 ** 6
        assert spin_until(ros_node, lambda: seen["pend"] is not None
                          and seen["target"] is not None and push_pub.get_subscription_count(),
                          60), log.read_text()
        assert seen["pend"].name == ["pendulum"]
        assert seen["target"].header.frame_id == "odom"
        # A sideways push (40 N for 0.05 s) moves the body to +y.
        push = BodyPush(duration=0.05)
        push.force.y = 40.0
        push_pub.publish(push)
        assert spin_until(ros_node, lambda: seen["odom"] is not None
                          and seen["odom"].pose.pose.position.y > 0.005, 60), log.read_text()
        # Pushes beyond the declared bounds are refused with the reason (a 1e6 N push made
        # MuJoCo diverge and reset time), and so is one stamped with the wall clock.
        for force, torque, duration, sec in ((1e6, 0.0, 0.1, 0), (1e30, 0.0, 0.1, 0),
                                             (0.0, 1e4, 0.1, 0), (40.0, 0.0, 1e5, 0),
                                             (40.0, 0.0, 0.05, 1_797_000_000)):
            bad = BodyPush(duration=duration)
            bad.force.y, bad.torque.z = force, torque
            bad.header.stamp.sec = sec
            push_pub.publish(bad)
        assert spin_until(ros_node, lambda: probe.diag.get("rejected_pushes") == "5", 60), (
            probe.diag, log.read_text()[-3000:])
        # Reset: back to the initial pose (at the origin, time 0).
        client = ros_node.create_client(Trigger, "/hexapod/reset")
        assert client.wait_for_service(timeout_sec=30)
        seen["origin_at_0"] = False         # the body is at y > 0.005 now
        future = client.call_async(Trigger.Request())
        assert spin_until(ros_node, future.done, 30) and future.result().success
        assert spin_until(ros_node, lambda: seen["origin_at_0"], 30)
        ros_node.destroy_client(client)
    finally:
        probe.answer = 0
        stop(proc)
        for s in subs:
            ros_node.destroy_subscription(s)
        ros_node.destroy_publisher(push_pub)
    text = log.read_text()
    assert "push at t = " in text
    for reason in ("|force| = 1e+06 N > max_push_force = 500.0 N",
                   "|torque| = 10000 N*m > max_push_torque = 100.0 N*m",
                   "> max_push_duration = 10.0 s", "more than max_push_ahead = 3600.0 s"):
        assert reason in text, text[-3000:]


def test_a_second_simulator_on_the_domain_is_reported_by_both(tmp_path, probe, ros_node):
    """Two simulators on one domain: each logs an ERROR and /diagnostics says so.

    The controller, which would feed both, logs an ERROR naming the publishers too.
    """
    import time

    first = start([executable("simulator"), *ros_args(TRUTH)], tmp_path / "first.log")
    second = start([executable("simulator"), *ros_args(TRUTH)], tmp_path / "second.log")
    controller = start([executable("controller")], tmp_path / "controller.log")
    try:
        deadline = time.monotonic() + 120
        texts = {"first": "other node(s) named /simulator on this domain",
                 "second": "other node(s) named /simulator on this domain",
                 "controller": "2 publishers on /joint_states"}
        while time.monotonic() < deadline and not all(
                text in (tmp_path / f"{n}.log").read_text() for n, text in texts.items()):
            assert first.poll() is None and second.poll() is None
            rclpy.spin_once(ros_node, timeout_sec=0.2)
        for n, text in texts.items():
            assert text in (tmp_path / f"{n}.log").read_text(), n
        assert spin_until(ros_node, lambda: probe.diag.get("other_simulators") == "1", 60)
    finally:
        stop(first)
        stop(second)
        stop(controller)


def test_realtime_ticks_without_commands_raise_the_diagnostics_level(tmp_path, probe, ros_node):
    """Realtime: once the commands stop, /diagnostics goes to ERROR naming the share."""
    from diagnostic_msgs.msg import DiagnosticStatus

    proc, log = start_sim(tmp_path, pacing="realtime", watchdog_timeout=60.0)
    try:
        probe.answer = 10 ** 6
        assert spin_until(ros_node, lambda: int(probe.diag.get("commands", 0)) > 500, 60), \
            log.read_text()
        probe.answer = 0                 # the controller is gone: every tick now misses
        probe.answered.clear()
        assert spin_until(ros_node, lambda: probe.diag_level == DiagnosticStatus.ERROR, 60), \
            (probe.diag, probe.diag_message)
        assert "late or missing command" in probe.diag_message
        assert float(probe.diag["late_or_missing_rate"]) >= 0.2
    finally:
        probe.answer = 0
        stop(proc)


def test_realtime_never_applies_a_command_of_another_run(tmp_path, probe, ros_node):
    """Realtime: torques of another run are counted as stale and never applied.

    Stamped after the latest state (the run before a reset) or older than the watchdog
    timeout: they neither count as commands nor release the watchdog.
    """
    # A 3 s watchdog: this test process, answering 500 states a second on a loaded machine,
    # may answer late; a late answer of this run still counts as a command.
    proc, log = start_sim(tmp_path, pacing="realtime", watchdog_timeout=3.0)
    try:
        probe.answer = 10 ** 6
        assert spin_until(ros_node, lambda: int(probe.diag.get("commands", 0)) > 300, 60), \
            log.read_text()
        probe.answer = 0                 # the controller is gone ...
        probe.answered.clear()
        assert spin_until(ros_node, lambda: "watchdog engaged" in log.read_text(), 30)
        spin_until(ros_node, lambda: False, 2.5)        # /diagnostics comes once a second
        commands = int(probe.diag["commands"])
        stale = int(probe.diag["stale"])
        latest = max(probe.joint_stamps)
        for k in range(20):              # ... and only commands of other runs arrive
            for when in (latest + 20_000_000_000 + k, max(0, latest - 5_000_000_000 - k)):
                stamp = JointTorques().header.stamp
                stamp.sec, stamp.nanosec = divmod(when, 1_000_000_000)
                probe.send(stamp, [6.0] * 18)
            spin_until(ros_node, lambda: False, 0.05)   # paced: the simulator keeps 10
        assert spin_until(ros_node, lambda: int(probe.diag.get("stale", 0)) >= stale + 40, 30), \
            (stale, latest, probe.diag.get("stale"))
        assert int(probe.diag["commands"]) == commands
        assert "watchdog released" not in log.read_text().split("watchdog engaged")[-1]
    finally:
        stop(proc)
