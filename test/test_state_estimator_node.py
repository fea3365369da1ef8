"""The state_estimator node (hexapod_vmc.nodes.state_estimator_node) as a process over DDS.

The nodes with their defaults walk on a small robot's sensors from the estimate, and with
state_source truth from the truth; the four nodes (simulator with ``state_source``
estimator; state estimator, gait planner and controller in the onboard process) walk the
robot from the estimate and
give the in-process loop's numbers (the same estimator, driven by the same seeded IMU
readings); the node alone, fed by this test, answers each complete state with /odom and
skips malformed ones, alive, and puts its pose on /tf as odom -> base_link at tf_rate_hz;
the simulator then leaves that transform out of its /tf; a bad parameter stops it with its
name.
"""

from __future__ import annotations

import math
import subprocess
import textwrap

import numpy as np
import pytest
from ros_helpers import executable, ros_args, spin_until, start, stop, wait_for_log
from scenario_runs import fetch, prefetch, ros_and_inprocess

rclpy = pytest.importorskip("rclpy")
from nav_msgs.msg import Odometry  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import Imu, JointState  # noqa: E402
from tf2_msgs.msg import TFMessage  # noqa: E402

from hexapod_common.kinematics import LegKinematics  # noqa: E402
from hexapod_common.robot_config import RobotConfig  # noqa: E402
from hexapod_msgs.msg import FootContacts  # noqa: E402

pytestmark = pytest.mark.ros


SMALL_ROBOT = """
        sensors:
          imu: {latency: 0.002, gyro_resolution: 0.00106, accel_resolution: 0.0048}
          encoders: {enabled: true, counts_per_rev: 16384, velocity_time_constant: 0.002,
                     latency: 0.002, effort_resolution: 0.01, bias: 0.002, noise: 0.0002}
          foot_switches: {enabled: true, latency: 0.002, error_probability: 0.001}
"""
# A planner that plans from the body state too (the support plane and the swing reflexes,
# the launch file's terrain:=true): it then takes each estimate in the onboard process.
FROM_THE_ESTIMATE = """
        planner: {ground_following: true, terrain_reflexes: true}
"""


#: 3 s at 0.3 m/s from the estimator; a case adds its sensors and planner sections.
FOUR_NODES_WALK = textwrap.dedent("""
    name: estimator_short
    duration: 3.0
    settle_time: 1.0
    timeline:
      - {t: 0.0, speed: 0.3, heading: 0.0, turn_rate: 0.0}
    options: {estimator: true}
""")
FOUR_NODES = {"exact": "", "small_robot_planner_from_the_estimate":
              SMALL_ROBOT + FROM_THE_ESTIMATE}
# Both runs score the estimator.
prefetch("four_nodes", ros_and_inprocess,
         {case: (FOUR_NODES_WALK + textwrap.dedent(sensors), True)
          for case, sensors in FOUR_NODES.items()}, seconds=3.0, ros=True)


@pytest.mark.prefetched
@pytest.mark.parametrize("case", list(FOUR_NODES))
def test_four_nodes_walk_from_the_estimate_as_the_inprocess_loop(case):
    """3 s at 0.3 m/s from the estimator: the ROS graph's run equals the in-process one.

    The true trajectory to 1e-9 m, the estimation figures of metrics["estimation"] (the
    driver's, from /odom against /ground_truth/odom) to 1e-9; it walked 0.3 m/s +-10 %.
    With a small robot's sensors (config/simulator_sensors.yaml's, with encoder noise and
    offsets too) the simulator node publishes the models' readings (its imu.*,
    encoders.* and foot_switches.* parameters) as the in-process loop reads them; that
    case's planner also plans from the estimate (ground following, swing reflexes), which
    it takes in the onboard process. Both runs are made in the background pool
    (scenario_runs.prefetch).
    """
    (ros_m, ros_a), (inp_m, inp_a) = fetch("four_nodes")[case]
    assert ros_m["late_commands"] == 0          # every tick planned with its command
    assert not ros_m["fell"]
    assert ros_m["speed_mean"] == pytest.approx(0.3, rel=0.10)
    for key in ("x", "y", "z", "qx", "qy", "qz", "qw", "vx", "vy", "vz"):
        np.testing.assert_allclose(ros_a[key], inp_a[key], atol=1e-9, err_msg=key)
    for key, value in inp_m["estimation"].items():
        assert ros_m["estimation"][key] == pytest.approx(value, abs=1e-9), key
    assert inp_m["estimation"]["attitude_rms"] <= 0.01
    assert inp_m["estimation"]["velocity_rms"] <= 0.03


def test_the_onboard_process_runs_its_three_nodes_and_names_only_what_none_declares(
        tmp_path, ros_node):
    """hexapod_vmc's onboard: the state estimator, the planner and the controller in one process.

    The three nodes are on the graph under their names; a ``-p`` given to the process that
    one of them declares (the controller's distribution.friction_coefficient, the
    estimator's estimator.attitude_gain, the planner's command_timeout) is not warned about,
    a name none declares is, with its closest names. The simulator's state topics (/clock,
    /joint_states, /imu, /hexapod/foot_contacts) have one reader, the estimator (it hands
    them on); /odom and /hexapod/gait_command none (handed on in the process); the planner
    still reads the walk commands. Ctrl-C stops the process with status 0. (test_bags and
    test_four_nodes_walk_... run it in the loop: the ros backend starts it for
    options.estimator.)
    """
    log = tmp_path / "onboard.log"
    proc = start([executable("onboard"), *ros_args({
        "distribution.friction_coefficient": 0.8, "estimator.attitude_gain": 2.0,
        "command_timeout": 5.0, "estimator.atitude_gain": 1.0})], log)
    try:
        for ready in ("controller ready", "gait planner ready", "state estimator ready"):
            wait_for_log(log, ready, proc)
        assert spin_until(ros_node, lambda: {"controller", "gait_planner", "state_estimator"}
                          <= set(ros_node.get_node_names()), 60)

        def readers(topic):
            return sorted(i.node_name for i in ros_node.get_subscriptions_info_by_topic(topic))
        assert spin_until(ros_node, lambda: readers("/hexapod/walk_command") == ["gait_planner"],
                          30)
        for topic in ("/joint_states", "/clock", "/imu", "/hexapod/foot_contacts"):
            assert readers(topic) == ["state_estimator"], (topic, readers(topic))
        assert readers("/odom") == [] and readers("/hexapod/gait_command") == []
        # Warnings come before "ready" of the process's last node (run_node, at start-up).
        text = wait_for_log(log, "estimator.atitude_gain", proc)
        assert "parameter 'estimator.atitude_gain' is not a parameter" in text
        assert "did you mean 'estimator.attitude_gain'" in text
        for declared in ("distribution.friction_coefficient", "estimator.attitude_gain",
                         "command_timeout"):
            assert f"'{declared}' is not" not in text
    finally:
        assert stop(proc) == 0, log.read_text()


@pytest.mark.parametrize("source", ["default", "truth"])
def test_the_graph_walks_on_a_small_robots_sensors_by_default_and_from_the_truth(
        tmp_path, ros_node, source):
    """The nodes with their defaults walk from the estimate; so does the truth's graph.

    ``default``: the simulator with no state_source and no sensor parameter given, and the
    onboard process (the estimator, the planner and the controller in one process, as the
    launch file starts them by default): /odom has one publisher, the state_estimator node.
    ``truth``: the simulator with state_source truth, the planner and the controller (the
    launch file's state_source:=truth): /odom has one publisher, the simulator.
    Either way /joint_states holds 14-bit encoder readings (every angle a whole number of
    2 pi / 16384 steps), and a 0.3 m/s command is walked at 0.3 m/s +-10 % over the last 3 of
    4 s of simulated time, measured on /ground_truth/odom, without a fall (z >= 0.1 m).
    """
    from hexapod_msgs.msg import GaitCommand, WalkCommand

    procs = {}
    try:
        if source == "default":
            # As the launch file starts them: the estimator, the planner and the controller
            # in one process (the estimator reads the sensors for all three).
            procs["onboard"] = start([executable("onboard"), *ros_args(
                {"command_timeout": 60.0})], tmp_path / "onboard.log")
            # onboard and this test; onboard; onboard; this test
            sim = {"start_subscribers":
                   '["/joint_states:2", "/imu:1", "/hexapod/foot_contacts:1", '
                   '"/ground_truth/odom:1"]'}
            publisher = "state_estimator"
        else:
            procs["controller"] = start([executable("controller")],
                                        tmp_path / "controller.log")
            procs["gait_planner"] = start([executable("gait_planner"), *ros_args(
                {"command_timeout": 60.0})], tmp_path / "gait_planner.log")
            # the controller, the planner and this test; the controller; the planner; this test
            sim = {"state_source": "truth",
                   "start_subscribers": '["/joint_states:3", "/odom:1", '
                                        '"/hexapod/foot_contacts:1", "/ground_truth/odom:1"]'}
            publisher = "simulator"
        procs["simulator"] = start([executable("simulator"), *ros_args(
            {"watchdog_timeout": 60.0, **sim})], tmp_path / "simulator.log")
        truth, joints, gaits = [], [], []
        subs = [ros_node.create_subscription(
                    Odometry, "/ground_truth/odom",
                    lambda m: truth.append((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9,
                                            m.pose.pose.position.x, m.pose.pose.position.z)),
                    100),
                ros_node.create_subscription(JointState, "/joint_states",
                                             lambda m: joints.append(list(m.position)), 10),
                ros_node.create_subscription(GaitCommand, "/hexapod/gait_command",
                                             lambda m: gaits.append(m.command.speed), 10)]
        pub = ros_node.create_publisher(WalkCommand, "/hexapod/walk_command", 10)
        go, last = [None], [-1.0]

        def walked() -> bool:
            t = truth[-1][0] if truth else -1.0
            if t - last[0] >= 0.1 or last[0] < 0:
                pub.publish(WalkCommand(speed=0.3, heading=0.0, turn_rate=0.0))
                last[0] = max(t, 0.0)
            if go[0] is None and gaits and gaits[-1] == pytest.approx(0.3):
                go[0] = len(truth) - 1
            return go[0] is not None and t >= truth[go[0]][0] + 4.0
        assert spin_until(ros_node, walked, 600), [
            (tmp_path / f"{n}.log").read_text()[-2000:] for n in procs]
        publishers = ros_node.get_publishers_info_by_topic("/odom")
        assert [i.node_name for i in publishers] == [publisher]
        step = 2 * math.pi / 16384
        q = np.array(joints[-1])
        assert q.shape == (18,) and np.abs(q / step - np.round(q / step)).max() < 1e-6
        t0, x0, _ = truth[go[0]]
        # The last 3 s (the first second: the gait starting from a stand).
        start_t = t0 + 1.0
        run = [(t, x, z) for t, x, z in truth[go[0]:] if t >= start_t]
        speed = (run[-1][1] - run[0][1]) / (run[-1][0] - run[0][0])
        assert speed == pytest.approx(0.3, rel=0.10)
        assert min(z for _, _, z in truth[go[0]:]) >= 0.1
        for sub in subs:
            ros_node.destroy_subscription(sub)
        ros_node.destroy_publisher(pub)
    finally:
        for p in procs.values():
            stop(p)


@pytest.mark.parametrize("params, message", [
    ({"estimator.attitude_gain": -1.0}, "estimator.attitude_gain"),
    ({"sched_priority": 120}, "parameter 'sched_priority': Invalid parameter value (120)"),
])
def test_bad_parameter_stops_the_estimator_with_its_name(params, message):
    out = subprocess.run([executable("state_estimator"), *ros_args(params)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode != 0
    assert message in out.stdout + out.stderr


def test_bad_state_source_stops_the_simulator_with_its_name():
    out = subprocess.run([executable("simulator"), *ros_args({"state_source": "model"})],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode != 0
    assert "parameter 'state_source' = 'model' must be truth or estimator" in (out.stdout
                                                                              + out.stderr)


def test_the_node_answers_each_complete_state_and_skips_malformed_ones(tmp_path, ros_node):
    """States fed by hand: a still robot on its feet, 2 ms apart, at the nominal pose.

    Every complete state (joint state, foot switches and IMU of one stamp) gets one /odom of
    its stamp, at rest and level, the height the feet's depth plus their radius; states
    with a NaN IMU reading, a joint state of the wrong size or a NaN joint angle get none,
    and the node stays alive.
    """
    robot = RobotConfig()
    kin = LegKinematics.from_config(robot)
    feet = np.array(robot.nominal_foot_positions, dtype=float)
    q = kin.inverse(feet).reshape(-1)
    standing = -feet[:, 2].mean() + 0.005     # the feet's depth below the body + their radius
    proc = start([executable("state_estimator")], tmp_path / "state_estimator.log")
    odoms: dict[int, Odometry] = {}
    tfs: dict[int, list] = {}

    def on_odom(msg):
        odoms[msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec] = msg

    def on_tf(msg):
        for t in msg.transforms:
            tfs.setdefault(t.header.stamp.sec * 10**9 + t.header.stamp.nanosec, []).append(t)
    ros_node.create_subscription(Odometry, "/odom", on_odom, 100)
    ros_node.create_subscription(TFMessage, "/tf", on_tf, 100)
    pubs = {"clock": ros_node.create_publisher(Clock, "/clock", 10),
            "joints": ros_node.create_publisher(JointState, "/joint_states", 100),
            "contacts": ros_node.create_publisher(FootContacts, "/hexapod/foot_contacts", 100),
            "imu": ros_node.create_publisher(Imu, "/imu", 100)}
    try:
        assert spin_until(ros_node, lambda: all(p.get_subscription_count() >= 1
                                                for p in pubs.values()), 120)
        bad = {10: "imu", 11: "size", 12: "angle"}

        def send(k: int) -> None:
            ns = k * 2_000_000
            sec, nsec = divmod(ns, 10**9)
            clock = Clock()
            clock.clock.sec, clock.clock.nanosec = sec, nsec
            pubs["clock"].publish(clock)
            js = JointState()
            js.header.stamp.sec, js.header.stamp.nanosec = sec, nsec
            js.position = q.tolist()
            js.velocity = [0.0] * q.size
            if bad.get(k) == "size":
                js.position = q.tolist()[:5]
            if bad.get(k) == "angle":
                js.position = [math.nan, *q.tolist()[1:]]
            fc = FootContacts()
            fc.header.stamp = js.header.stamp
            fc.leg_names = list(robot.leg_names)
            fc.in_contact = [True] * len(robot.leg_names)
            im = Imu()
            im.header.stamp = js.header.stamp
            im.linear_acceleration.z = 9.81
            if bad.get(k) == "imu":
                im.angular_velocity.x = math.nan
            pubs["imu"].publish(im)
            pubs["contacts"].publish(fc)
            pubs["joints"].publish(js)

        for k in range(30):
            send(k)
            spin_until(ros_node, lambda k=k: k * 2_000_000 in odoms or k in bad, 2.0)
        spin_until(ros_node, lambda: len(odoms) >= 30 - len(bad), 10.0)
        assert proc.poll() is None, (tmp_path / "state_estimator.log").read_text()
        good = {k * 2_000_000 for k in range(30) if k not in bad}
        assert set(odoms) == good
        for od in odoms.values():
            p, o, v = od.pose.pose.position, od.pose.pose.orientation, od.twist.twist.linear
            assert p.z == pytest.approx(standing, abs=1e-9)
            assert abs(p.x) < 1e-6 and abs(p.y) < 1e-6
            assert abs(o.w) == pytest.approx(1.0, abs=1e-9)
            assert max(abs(v.x), abs(v.y), abs(v.z)) < 1e-6
        # /tf (tf_rate_hz 50: the first estimate, then the first one 20 ms or more after
        # the last sent; 20-24 ms had none, their states were malformed): 0, 26, 46 ms.
        spin_until(ros_node, lambda: len(tfs) >= 3, 10.0)
        assert sorted(tfs) == [0, 26_000_000, 46_000_000]
        for ns, transforms in tfs.items():
            (t,) = transforms
            assert (t.header.frame_id, t.child_frame_id) == ("odom", "base_link")
            pose = odoms[ns].pose.pose
            tr, rot = t.transform.translation, t.transform.rotation
            assert (tr.x, tr.y, tr.z) == (pose.position.x, pose.position.y, pose.position.z)
            assert (rot.x, rot.y, rot.z, rot.w) == (pose.orientation.x, pose.orientation.y,
                                                    pose.orientation.z, pose.orientation.w)
        log = (tmp_path / "state_estimator.log").read_text()
        assert "imu reading with non-finite values" in log
        assert "joint state with 5 positions" in log
        assert "joint state with non-finite values" in log
    finally:
        assert stop(proc) == 0


@pytest.mark.parametrize("source", ["truth", "estimator"])
def test_the_simulator_leaves_odom_to_base_link_to_the_estimator(tmp_path, ros_node, source):
    """With state_source estimator the simulator's /tf has the links but no base_link pose.

    (The estimator publishes it: one publisher per frame.) The simulator alone, stepped
    by its watchdog (no controller).
    """
    seen: dict[tuple[str, str], int] = {}

    def on_tf(msg):
        for t in msg.transforms:
            key = (t.header.frame_id, t.child_frame_id)
            seen[key] = seen.get(key, 0) + 1
    ros_node.create_subscription(TFMessage, "/tf", on_tf, 100)
    proc = start([executable("simulator"), *ros_args({"state_source": source,
                                                      "watchdog_timeout": 0.05})],
                 tmp_path / "simulator.log")
    try:
        assert spin_until(ros_node, lambda: sum(seen.values()) >= 200, 120), \
            (tmp_path / "simulator.log").read_text()
        links = [k for k in seen if k[0] != "odom"]
        assert len(links) >= 18, links               # every moving link on its parent
        assert (("odom", "base_link") in seen) == (source == "truth"), sorted(seen)
        assert all(parent != "odom" or child == "base_link" for parent, child in seen)
    finally:
        assert stop(proc) == 0
