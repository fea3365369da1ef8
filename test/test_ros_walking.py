"""The three nodes as separate processes over DDS (lockstep).

The three nodes as separate processes over DDS (lockstep): walking from a WalkCommand published by
the test, bad commands, parameters changed while running, and the ros backend against the in-
process one.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path
import re
import textwrap

import pytest
from ros_helpers import TRUTH, executable, ros_args, spin_until, start, stop, wait_for_log
from scenario_runs import fetch, prefetch

rclpy = pytest.importorskip("rclpy")
from nav_msgs.msg import Odometry  # noqa: E402
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.duration import Duration  # noqa: E402

from hexapod_msgs.msg import GaitCommand, WalkCommand  # noqa: E402

pytestmark = pytest.mark.ros

LONG_TIMEOUT = 60.0     # s, the planner's command_timeout while the test commands
MAX_SPEED = 0.8         # m/s, GaitParams.max_speed (documented default)


@pytest.fixture
def graph(tmp_path):
    """Planner, controller and simulator (lockstep) as three processes."""
    procs = {
        # The test publishes its commands from a process that shares two cores with the
        # loop (which runs faster than real time): a long command_timeout keeps a
        # starved test from stopping the robot. The silence check sets it to 0.5 s.
        "gait_planner": start([executable("gait_planner"), *ros_args(
            {"command_timeout": LONG_TIMEOUT})], tmp_path / "gait_planner.log"),
        "controller": start([executable("controller")], tmp_path / "controller.log"),
        "simulator": start([executable("simulator"), *ros_args(
            {**TRUTH, "watchdog_timeout": 60.0, "start_subscribers":
             # The controller and the test's watcher: the run starts only once the test
             # hears the state (the loop runs faster than real time).
             '["/joint_states:2", "/odom:2", "/hexapod/foot_contacts:1"]'})],
            tmp_path / "simulator.log"),
    }
    yield procs, tmp_path
    for p in procs.values():
        stop(p)


class Watcher:
    def __init__(self, node):
        self.odom: Odometry | None = None
        self.gait: GaitCommand | None = None
        self.subs = [node.create_subscription(Odometry, "/odom", self.on_odom, 10),
                     node.create_subscription(GaitCommand, "/hexapod/gait_command",
                                              self.on_gait, 10)]
        self.pub = node.create_publisher(WalkCommand, "/hexapod/walk_command", 10)
        self.node = node

    def on_odom(self, msg):
        self.odom = msg

    def on_gait(self, msg):
        self.gait = msg

    def t(self) -> float:
        return (self.odom.header.stamp.sec + self.odom.header.stamp.nanosec * 1e-9
                if self.odom else -1.0)

    def gait_t(self) -> float:
        """Return the stamp of the newest gait command [s] (-1 before the first)."""
        s = self.gait.header.stamp if self.gait else None
        return -1.0 if s is None else s.sec + s.nanosec * 1e-9

    def position(self):
        p = self.odom.pose.pose.position
        return p.x, p.y, p.z

    def walk(self, speed, heading, turn, duration: float, timeout: float = 600.0) -> bool:
        """Publish the command until the planner has taken it, then for ``duration``.

        Publish the command (zero stamp: at once) until the planner has taken it, then keep
        publishing for ``duration`` of simulated time from that moment.

        The moment and the pose there are kept in ``t_go`` and ``start``, so checks do not
        depend on how long the command took to arrive (the loop does not wait for it).
        """
        msg = WalkCommand(speed=speed, heading=heading, turn_rate=turn)
        expected = min(speed, MAX_SPEED)
        last = [-1.0]
        self.t_go = None

        # The first command must reach the planner: wait until it has matched.
        spin_until(self.node, lambda: self.pub.get_subscription_count() >= 1, 30)

        def publish_and_check():
            if self.t() - last[0] >= 0.1 or last[0] < 0:
                self.pub.publish(msg)
                last[0] = max(self.t(), 0.0)
            if (self.t_go is None and self.gait is not None and self.odom is not None
                    and self.gait.command.speed == pytest.approx(expected)
                    and self.gait.command.heading == pytest.approx(heading)
                    and self.gait.command.turn_rate == pytest.approx(turn)):
                self.t_go, self.start = self.t(), self.position()
            return self.t_go is not None and self.t() >= self.t_go + duration
        return spin_until(self.node, publish_and_check, timeout)

    def close(self):
        for s in self.subs:
            self.node.destroy_subscription(s)
        self.node.destroy_publisher(self.pub)


def set_param(node, target: str, name: str, value: float):
    client = node.create_client(SetParameters, f"/{target}/set_parameters")
    assert client.wait_for_service(timeout_sec=60)
    req = SetParameters.Request(parameters=[Parameter(name=name, value=ParameterValue(
        type=ParameterType.PARAMETER_DOUBLE, double_value=value))])
    future = client.call_async(req)
    spin_until(node, future.done, 60)
    node.destroy_client(client)
    return future.result().results[0]


def test_walks_from_a_walk_command_and_handles_bad_input(graph, ros_node):
    procs, logs = graph
    w = Watcher(ros_node)
    try:
        # 4 s after the planner took the command (0.3 m/s, from standing).
        assert w.walk(0.3, 0.0, 0.0, duration=4.0), (logs / "simulator.log").read_text()[-2000:]
        x, y, z = w.position()
        dx, dy = x - w.start[0], y - w.start[1]
        # walked forward, >= 0.5 m
        assert dx >= 0.5 and abs(dy) <= 0.2 * dx, (w.t_go, w.start, (x, y, z), w.t())
        assert 0.12 <= z <= 0.18                            # standing tall, not fallen
        assert w.gait.command.speed == pytest.approx(0.3)

        # Gains can be changed while running; out-of-range values are refused.
        ok = set_param(ros_node, "controller", "stance.k_z", 1200.0)
        assert ok.successful
        bad = set_param(ros_node, "controller", "stance.k_z", -5.0)
        assert not bad.successful and "stance.k_z" in bad.reason and "out of range" in bad.reason
        bad = set_param(ros_node, "gait_planner", "step_height", 0.5)
        assert not bad.successful and "step_height" in bad.reason
        # Parameters read at start-up only refuse a change with the reason.
        for target, name in (("simulator", "friction"), ("controller", "sync_tolerance"),
                             ("controller", "balance.max_force")):
            bad = set_param(ros_node, target, name, 0.5)
            assert not bad.successful and "read-only" in bad.reason, (target, name, bad)

        # Gait commands another node publishes that the controller cannot use (a walk state
        # outside Fig. 5-3, a NaN foot target, a stamp of 0 in the middle of the run) are
        # skipped, logged and counted: the controller stays up and the robot walks on.
        impostor = ros_node.create_publisher(GaitCommand, "/hexapod/gait_command", 200)
        # The controller and this test's own watcher must have matched it first: samples
        # published before discovery completes reach nobody.
        assert spin_until(ros_node, lambda: impostor.get_subscription_count() >= 2, 60)
        # Each kind is sent (a burst at a time, its subscriber keeps only the last 10)
        # until the controller has logged it: on a busy machine a burst can be dropped
        # from the controller's queue before its executor takes it.
        reasons = {"walk_state": "walk_state = 42 is not a state",
                   "foot_target": "foot_targets[0] = (nan",
                   "stamp": "header.stamp = 0.000000 s is more than 0.1 s before the "
                            "simulation clock"}
        for change, reason in reasons.items():
            def burst(change=change, reason=reason):
                for _ in range(5):
                    msg = copy.deepcopy(w.gait)
                    if change == "walk_state":
                        msg.walk_state = 42
                    elif change == "foot_target":
                        msg.foot_targets[0].x = float("nan")
                    else:
                        msg.header.stamp.sec, msg.header.stamp.nanosec = 0, 0
                    impostor.publish(msg)
                return reason in (logs / "controller.log").read_text()
            assert spin_until(ros_node, burst, 120), (logs / "controller.log").read_text()[-3000:]
        assert impostor.wait_for_all_acked(Duration(seconds=60))   # delivered, then gone
        ros_node.destroy_publisher(impostor)
        assert w.walk(0.3, 0.0, 0.0, duration=1.0, timeout=120)
        assert procs["controller"].poll() is None
        assert w.odom.pose.pose.position.z >= 0.12

        # A NaN command is rejected (the last good one stays); an out-of-range speed is
        # limited to max_speed.
        w.pub.publish(WalkCommand(speed=float("nan"), heading=0.0, turn_rate=0.0))
        assert w.walk(5.0, 0.0, 0.0, duration=0.5)      # waits for speed == max_speed
        assert w.gait.command.speed == pytest.approx(MAX_SPEED)

        # Silence: after command_timeout (set to 0.5 s while running) the robot stops and
        # stands.
        assert set_param(ros_node, "gait_planner", "command_timeout", 0.5).successful
        t_stop = w.t()
        assert spin_until(ros_node, lambda: w.t() >= t_stop + 2.5, 600)
        assert w.gait.body_velocity.x == 0.0 and w.gait.yaw_rate == 0.0
        v = w.odom.twist.twist.linear
        assert math.hypot(v.x, v.y) < 0.05
        assert w.odom.pose.pose.position.z >= 0.12

        # After a simulator reset (time back to 0) the planner and controller go on: the
        # robot walks again from the origin. (The watchdog only steps after 60 s.)
        from std_srvs.srv import Trigger

        assert set_param(ros_node, "gait_planner", "command_timeout", LONG_TIMEOUT).successful

        client = ros_node.create_client(Trigger, "/hexapod/reset")
        assert client.wait_for_service(timeout_sec=30)
        t_before = w.t()
        future = client.call_async(Trigger.Request())
        assert spin_until(ros_node, future.done, 30) and future.result().success
        ros_node.destroy_client(client)
        # A state of the new run (its clock starts again at 0). The lockstep loop runs
        # faster than real time: a test process starved on a loaded machine may see its
        # first states only late, so nothing here depends on seeing them early.
        assert spin_until(ros_node, lambda: w.t() < t_before, 30)
        # Before a new command the robot stands where the reset put it, at the origin (no
        # old command walks it), whenever it is sampled.
        origin = w.position()
        assert abs(origin[0]) <= 0.05
        t_reset = w.t()
        # A plan of the new run 0.3 s on (each topic is read on its own: the newest
        # odometry says nothing of how far the plans have come in).
        assert spin_until(ros_node, lambda: t_reset + 0.3 <= w.gait_t() < t_before, 30), \
            (w.gait_t(), t_reset, t_before)
        assert spin_until(ros_node, lambda: w.t() >= t_reset + 0.3, 30)
        assert w.gait.body_velocity.x == 0.0 and abs(w.position()[0] - origin[0]) <= 0.01
        assert w.walk(0.3, 0.0, 0.0, duration=2.0, timeout=50)
        assert w.position()[0] - origin[0] >= 0.2
    finally:
        w.close()
    for p in procs.values():
        stop(p)
    planner_log = (logs / "gait_planner.log").read_text()
    assert "rejected walk command: walk command speed = nan is not finite" in planner_log
    assert "limited to speed 0.800 m/s" in planner_log


def test_ctrl_c_stops_all_three_nodes_cleanly_mid_run(graph, ros_node):
    """SIGINT while the loop runs stops every node cleanly.

    SIGINT while the loop runs: every node exits with status 0, and no callback publishes into a
    shut-down context (no traceback, no FATAL log).
    """
    procs, logs = graph
    w = Watcher(ros_node)
    try:
        assert w.walk(0.3, 0.0, 0.0, duration=1.0)
    finally:
        w.close()
    codes = {name: stop(p) for name, p in procs.items()}
    assert codes == {name: 0 for name in procs}, codes
    for name in procs:
        text = (logs / f"{name}.log").read_text()
        assert "Traceback" not in text and "FATAL" not in text, text[-2000:]


SHORT = textwrap.dedent("""
    name: backend_check
    duration: 3.0
    settle_time: 1.0
    timeline:
      - {t: 0.0, speed: 0.3, heading: 0.2, turn_rate: 0.0}
      - {t: 1.5, turn_rate: {sine: {amplitude: 0.3, frequency: 0.5}}}
    options:
      pushes: [{t: 2.0, force: [0.0, 15.0, 0.0], duration: 0.1}]
""")
# The gaits over the wire: WalkCommand.gait switches the planner to ripple and back, and
# the controller runs from GaitCommand's per-foot load shares meanwhile; a body pose goes
# over /hexapod/body_pose (BodyPose) too, tall enough that the feet step to its own
# footprint (a re-stance, as the ripple is asked for).
GAITS = textwrap.dedent("""
    name: backend_gait_check
    duration: 3.0
    settle_time: 1.0
    timeline:
      - {t: 0.0, speed: 0.15, heading: 0.2, turn_rate: 0.0}
      - {t: 0.3, pose: {height: 0.025, yaw: 0.05}}
      - {t: 0.5, gait: ripple}
      - {t: 2.2, gait: tripod}
""")

# Another robot over the wire: the eight-legged one (config/robots/octopod.yaml), named in
# the scenario, which gives every node its robot_config.
OCTOPOD = textwrap.dedent("""
    name: backend_octopod_check
    robot: octopod
    duration: 3.0
    settle_time: 1.0
    timeline:
      - {t: 0.0, speed: 0.2, heading: 0.3, turn_rate: 0.0}
      - {t: 1.5, turn_rate: {sine: {amplitude: 0.3, frequency: 0.5}}}
""")


#: The cases of test_ros_backend_matches_inprocess: (sched_priority, executor, scenario,
#: resend, score).
BACKEND_CASES = {"events": (0, "events", SHORT, False, True),
                 "sched_fifo": (20, "events", SHORT, False, False),
                 "single_resend_faults": (0, "single", SHORT, True, False),
                 "gaits": (0, "events", GAITS, False, False),
                 "octopod": (0, "events", OCTOPOD, False, False)}


def backend_pair(case: str) -> dict:
    """Run BACKEND_CASES[case] through the three nodes (run_ros) and in-process.

    Returns both metrics, the simulator's and the controller's logs, and what the
    in-process simulators counted (lost commands; the gait run's touchdowns and last gait).
    The cases under normal scheduling run in the background pool (prefetch, ros=True);
    sched_fifo in the test, where SCHED_FIFO is permitted (the niced pool would starve it),
    and single_resend_faults too: in the niced pool (its nodes starved by the tests beside
    it, the state re-sent every 5 ms) one run's walk differed from the in-process one
    (speed_mean by 1.2e-5 m/s, fresh-clone CI on 2026-12-24; not explained).
    """
    import os
    import tempfile

    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.ros_backend import run_ros
    from hexapod_bringup.scenario.spec import load_scenario

    sched_priority, executor, text, resend, score = BACKEND_CASES[case]
    before = os.environ.get("HEXAPOD_EXECUTOR")
    os.environ["HEXAPOD_EXECUTOR"] = executor
    try:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "backend_check.yaml"
            path.write_text(text)
            sc = load_scenario(path)
            extra = None
            if resend:
                extra = {"simulator": ["-p", "republish_period:=0.005"]}
                sc = dataclasses.replace(sc, simulator=dataclasses.replace(
                    sc.simulator, command_loss_rate=0.05, command_stall_period=1.0,
                    command_stall_time=0.02))
            ros_m, _ = run_ros(sc, Path(tmp) / "ros", sched_priority=sched_priority,
                               extra_args=extra, score_estimator=score)
            logs = {name: (Path(tmp) / "ros" / "logs" / f"{name}.log").read_text()
                    for name in ("simulator", "controller")}
    finally:
        if before is None:
            os.environ.pop("HEXAPOD_EXECUTOR", None)
        else:
            os.environ["HEXAPOD_EXECUTOR"] = before
    sims = []
    inp_m, _ = run_inprocess(sc, sim_out=sims, score_estimator=score)
    return {"ros": ros_m, "inprocess": inp_m, "logs": logs,
            "lost_commands": sims[0].lost_commands,
            "touchdowns": sims[-1].engine.touchdowns, "gait_name": sims[-1].gait_name,
            "pose": tuple(sims[-1].pose), "restances": sims[-1].restances}


prefetch("backend", backend_pair, {c: c for c, v in BACKEND_CASES.items()
                                   if not v[0] and not v[3]}, seconds=3.0, ros=True)


@pytest.mark.prefetched
@pytest.mark.parametrize("case", list(BACKEND_CASES))
def test_ros_backend_matches_inprocess(case):
    """The three-process run computes the in-process loop's numbers.

    Lockstep makes the three-process run compute on the same numbers as the in-process loop: the
    metrics agree to 1e-9 (in practice they are identical), also with the nodes under SCHED_FIFO
    (where the system permits it) and on rclpy's SingleThreadedExecutor (HEXAPOD_EXECUTOR=single)
    instead of the EventsExecutor.

    ``resend``: the simulator re-sends the state it waits on every 5 ms (republish_period;
    50 ms by default), shorter than a slow tick's round trip, so that states reach the
    planner and the controller twice (about 130 of the 1500 here). The nodes answer a
    re-sent state with the reply they sent for it, and the walk is then bit for bit the
    in-process one. (The controller once computed a re-sent state again; the second
    update moved the heading hold's set point by a rounding error, and the walk drifted
    from the in-process one by 1e-11 m in 3 s: a determinism flake of test_netns and
    test_bags on slow machines.) The same case injects the link faults of test_walking
    (SimConfig.command_*: 5 % of the commands lost, a 20 ms stall at 1 and 2 s), which the
    simulator node applies as the in-process loop does.

    ``score``: both runs also score the state estimator beside them (metrics["estimation"]:
    from the sensors' topics through the nodes); the other cases leave it out of both
    (score_estimator=False), so the driver does not subscribe to the sensors.

    The cases under normal scheduling but the re-sends are run in the background pool
    (backend_pair).
    """
    from hexapod_common.ros.node_main import sched_fifo_permitted

    sched_priority, executor, text, resend, score = BACKEND_CASES[case]
    if sched_priority and not sched_fifo_permitted():
        pytest.skip("SCHED_FIFO needs CAP_SYS_NICE")
    r = backend_pair(case) if sched_priority or resend else fetch("backend")[case]
    ros_m, inp_m, final = r["ros"], r["inprocess"], r["logs"]["simulator"]
    if resend:
        resent = int(re.search(r"resent=(\d+)", final).group(1))
        assert resent >= 1, final[-2000:]       # states did go out twice (~130 here)
    if sched_priority:
        log = r["logs"]["controller"]
        assert f"threads run under SCHED_FIFO, priority {sched_priority}" in log
    assert not inp_m["fell"] and inp_m["gait_cycles"] >= (8 if text is SHORT else 4)
    if resend:              # the node lost the same commands as the in-process loop
        lost = int(re.search(r"lost_commands=(\d+)", final).group(1))
        assert lost == r["lost_commands"] >= 20, (lost, r["lost_commands"])
    if text is GAITS:       # it walked ripple, and was back on the tripod at the end
        assert r["touchdowns"] >= 6 and r["gait_name"] == "tripod"
        # Posed 2.5 cm up on a footprint of its own (one re-stance); the run through the
        # nodes computes the same numbers (compare, below).
        assert r["pose"] == (0.025, 0.0, 0.0, 0.05) and r["restances"] == 1

    def compare(a, b, where="metrics"):
        if isinstance(a, dict):
            for k in a:
                if k not in ("wall_time", "real_time_factor"):
                    compare(a[k], b[k], f"{where}.{k}")
        elif isinstance(a, list):
            assert len(a) == len(b), where
            for i, (x, y) in enumerate(zip(a, b)):
                compare(x, y, f"{where}[{i}]")
        elif isinstance(a, float):
            if resend:
                # Bit for bit (NaN where the in-process run has NaN). (The estimation
                # figures, not scored here, would not be: they are scored against the truth
                # as /ground_truth/odom carries it, a quaternion, whose rounding, through
                # arccos near 0, moves them by ~1e-14.)
                assert b == a or (math.isnan(a) and math.isnan(b)), (where, a, b)
            else:
                assert b == pytest.approx(a, abs=1e-9), where
        else:
            assert a == b, where
    assert ros_m.pop("late_commands") == 0
    assert set(ros_m) == set(inp_m) and ("estimation" in ros_m) == score
    compare(inp_m, ros_m)


@pytest.mark.parametrize("node, params, message", [
    ("controller", {"sync_tolerance": -1.0}, "parameter 'sync_tolerance'"),
    ("controller", {"robot_config": "/nonexistent/robot.yaml"}, "robot.yaml: cannot read"),
    ("controller", {"sched_priority": 150}, "parameter 'sched_priority'"),
    ("simulator", {"sched_priority": 150}, "parameter 'sched_priority'"),
    ("simulator", {"imu.latency": 0.003},
     "parameter 'imu.latency' = 0.003 s must be a whole number of control periods"),
    ("simulator", {"encoders.rate_hz": 300.0},
     "parameter 'encoders.rate_hz' = 300.0 Hz must divide the control rate 500 Hz"),
    ("gait_planner", {"sched_priority": -1}, "parameter 'sched_priority'"),
    # A parameter that moved (hexapod_common.params.RETIRED) names where it went.
    ("gait_planner", {"foot_radius": 0.005},
     "parameter 'foot_radius' was moved to the robot description on 2026-12-25: "
     "robot.foot_radius in config/robot.yaml"),
    ("controller", {"swing.careful_landing_start": 0.5},
     "parameter 'swing.careful_landing_start' was removed from the controller on "
     "2026-12-25: it takes the fast swing's and the careful landing's shares from each "
     "plan"),
])
def test_bad_parameter_stops_start_up_with_its_name(tmp_path, node, params, message):
    """Exit 2 with the parameter's name, no traceback, and never "ready" first."""
    import subprocess

    proc = subprocess.run([executable(node), *ros_args(params)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert message in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    assert "ready" not in proc.stdout + proc.stderr


def test_a_misspelt_parameter_is_named_with_the_one_meant(tmp_path):
    """A parameter a node does not declare (rclpy ignores it) is named at start-up."""
    log = tmp_path / "gait_planner.log"
    proc = start([executable("gait_planner"), *ros_args({"stance_tim": 0.3, "max_sped": 1.0})],
                 log)
    try:
        # The warnings come in name order: wait for the last one (CI once read the log
        # between the two lines).
        text = wait_for_log(log, "parameter 'stance_tim'", proc)
        assert ("parameter 'stance_tim' is not a parameter of gait_planner and is ignored; "
                "did you mean 'stance_time'") in text, text
        assert "parameter 'max_sped' is not a parameter of gait_planner" in text
        assert "'max_speed'" in text
    finally:
        stop(proc)


def test_a_node_started_from_a_real_time_process_starts_up_under_normal_scheduling(tmp_path):
    """A node started from a SCHED_FIFO process starts up under normal scheduling.

    A child inherits SCHED_FIFO; the node leaves it before its start-up (the LQR gains,
    the kernel warm-up: a spinning BLAS pool under SCHED_FIFO starved its own workers).
    """
    import os
    import subprocess
    import time

    from hexapod_common.ros.node_main import sched_fifo_permitted

    if not sched_fifo_permitted():
        pytest.skip("SCHED_FIFO is not permitted here (needs CAP_SYS_NICE)")
    for priority, ready in ((0, "controller ready"),
                            (None, "threads run under SCHED_FIFO, priority 50")):
        log = tmp_path / f"controller_{priority}.log"
        params = {"balance.enabled": "true"}
        if priority is not None:
            params["sched_priority"] = priority     # normal scheduling once it runs too
        with open(log, "w") as out:
            proc = subprocess.Popen(
                [executable("controller"), *ros_args(params)],
                stdout=out, stderr=subprocess.STDOUT, start_new_session=True,
                preexec_fn=lambda: os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10)))
        try:
            deadline = time.monotonic() + 120
            while ready not in log.read_text() and time.monotonic() < deadline:
                assert proc.poll() is None, log.read_text()
                time.sleep(0.2)
            assert ready in log.read_text(), log.read_text()
            if priority == 0:
                assert os.sched_getscheduler(proc.pid) == os.SCHED_OTHER
            else:
                # By default, once started, the controller runs real-time (ros2_control's
                # practice), at its default priority 50.
                assert os.sched_getscheduler(proc.pid) == os.SCHED_FIFO
                assert os.sched_getparam(proc.pid).sched_priority == 50
        finally:
            stop(proc)
