"""The ``ros`` backend: the three nodes as separate processes (lockstep) over DDS.

With the scenario's ``options.estimator`` a fourth, the state_estimator node, publishes
/odom from /imu, /joint_states and the foot switches (the simulator's ``state_source``
``estimator``); it runs in one process with the planner and the controller (hexapod_vmc's
``onboard``), which take their state and the plan there, as on a robot's computer; the
driver records the truth from /ground_truth/odom either way, and then the estimate too,
and scores it (metrics["estimation"], as the in-process backend).
Without it the driver records the sensors (/imu, /joint_states, the foot switches) and,
after the run, feeds them to the same estimator (core.state_estimator, started as the
node starts it) and scores that: metrics["estimation"] of a run from the truth, the
estimator beside the loop, as the in-process backend's.

This process is the scenario driver: it publishes the timeline as WalkCommands stamped
with the simulation time they apply at and the timeline's body poses (BodyPose) stamped
with the tick they change at, schedules pushes the same way, and records
/ground_truth/odom, /hexapod/gait_command and /hexapod/pendulum by stamp. Node logs go to
``<out>/logs/``.

A command goes out when it changes and otherwise every ``keepalive_ticks`` (well inside
the planner's command_timeout): the planner holds a command until the next one, so it
plans as if it had one every tick (the in-process loop sets it every tick). The
timeline's first ``AHEAD_MESSAGES`` messages, within ``AHEAD_SECONDS`` (every shipped
scenario's whole timeline), are in the planner, acknowledged, before the simulator
starts; the rest follow as the run's states come in, that many ahead. Lockstep does not
wait for this driver, and on a loaded machine it fell seconds behind the run (the
simulator and the onboard process under SCHED_FIFO above it): with a one-second lead the
planner then timed out and stood (seen in CI, 2026-12-25). ``late_commands`` in the
metrics counts the ticks the planner planned with another command than the timeline's,
read off each plan's ``command.header.stamp`` (0 in a deterministic run). The recorded
topics are taken as serialized messages (only the stamp is read on arrival) and
deserialized after the run, so recording costs the loop little.

Start order: planner and controller (or onboard) first; once the planner's subscription
to /hexapod/walk_command is matched, the first commands are sent and acknowledged, and the
simulator starts.
"""

from __future__ import annotations

import bisect
import os
from pathlib import Path
import signal
import struct
import subprocess
import sys
import time

import numpy as np
import yaml

from hexapod_common.conversions import stamp_to_ns
from hexapod_common.ros import topics
from hexapod_common.ros.params import to_parameters
from hexapod_vmc.core import body_pose
from hexapod_vmc.core.gait_planner import plans_from_body_state

from .metrics import Recorder, compute_metrics
from .spec import Scenario

AHEAD_MESSAGES = 8000       # commands and poses ahead of the newest state (the planner's
                            # schedule.max_queued is 10000)
AHEAD_SECONDS = 50.0        # and at most this far (its schedule.max_ahead is 60 s)
BATCH = 250                 # sent before the start, then acknowledged (by DDS on arrival,
                            # before the planner takes them: its subscription keeps
                            # schedule.max_queued)
KEEPALIVE_MAX_TICKS = 50    # an unchanged command is re-sent at least every 0.1 s
START_TIMEOUT = 120.0       # bound on start-up (discovery), not a timing assertion
STALL_TIMEOUT = 60.0        # no progress for this long means a node died


def _exe(name: str) -> str:
    return str(Path(sys.prefix) / "bin" / name)


def _start(args: list[str], log: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen(args, stdout=open(log, "w"), stderr=subprocess.STDOUT, env=env,
                            start_new_session=True)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(timeout=10)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait()


def _check_alive(procs: list, logs: Path, finished_ok: tuple = ()) -> None:
    """Raise if a node exited.

    Nodes named in ``finished_ok`` may have exited with status 0 (the simulator stops at
    max_sim_time while its last messages are still in flight).
    """
    for proc, name in procs:
        if proc.poll() is not None and not (name in finished_ok and proc.returncode == 0):
            tail = (logs / f"{name}.log").read_text(errors="replace").strip().splitlines()[-5:]
            raise RuntimeError(f"{name} exited with status {proc.returncode}: "
                               + " | ".join(tail))


def raw_stamp_ns(data: bytes) -> int:
    """header.stamp [ns] of a serialized message whose first field is std_msgs/Header.

    CDR (little-endian, as Fast DDS writes on x86): a 4-byte encapsulation header, then
    header.stamp.sec (int32) and header.stamp.nanosec (uint32). Other encodings raise
    ValueError (tested against rclpy's deserialize_message).
    """
    if len(data) < 12 or data[:2] != b"\x00\x01":
        raise ValueError(f"not a little-endian CDR message: {bytes(data[:4])!r}")
    sec, nanosec = struct.unpack_from("<iI", data, 4)
    return sec * 1_000_000_000 + nanosec


def keepalive_ticks(scenario: Scenario, period: float) -> int:
    """Return the ticks between re-sends of an unchanged command.

    Ticks between re-sends of an unchanged command: a quarter of the planner's command_timeout (the
    scenario's, or the default), at most KEEPALIVE_MAX_TICKS.
    """
    timeout = scenario.planner.command_timeout
    return max(1, min(KEEPALIVE_MAX_TICKS, int(timeout / (4 * period))))


def node_params(node: str, params: dict, path: Path) -> Path:
    """Write a ``--params-file`` for ``node`` holding ``params``; return its path.

    A ``--params-file`` for ``node`` holding ``params`` (an empty list is left out: a parameter
    file cannot type it, and the node's default is the same).
    """
    params = {k: v for k, v in params.items() if v != []}
    path.write_text(yaml.safe_dump({node: {"ros__parameters": params}}))
    return path


def simulator_params(scenario: Scenario, path: Path, record: bool = False,
                     score_estimator: bool = True) -> Path:
    """Write the simulator's parameter file for a scenario; return its path.

    The simulator's parameters: the scenario's SimConfig and sensors (every declared field, as
    the in-process backend uses them) and lockstep pacing until the scenario's end.
    ``score_estimator`` (a run from the truth): the driver hears the sensors (run_ros).
    """
    sim = scenario.simulator
    est = int(scenario.estimator)       # the state estimator node hears the sensors
    drv = int(not est and score_estimator)      # the driver hears the sensors
    planner_odom = int(plans_from_body_state(scenario.planner, scenario.track))
    params = {
        **to_parameters(sim),
        **to_parameters(scenario.imu, "imu."),
        **to_parameters(scenario.encoders, "encoders."),
        **to_parameters(scenario.foot_switches, "foot_switches."),
        "pacing": "lockstep",
        "max_sim_time": float(scenario.duration),
        "watchdog_timeout": 30.0,
        "state_source": "estimator" if est else "truth",
        # From the truth: the controller, the planner and this driver (when it scores the
        # estimator beside the loop from the sensors) must hear the first joint state, the
        # planner and this driver the first foot contacts, the controller (and the planner
        # when it plans from the body state: ground following, the swing reflexes, the
        # capture step or tracking, the defaults) the first odometry. From the estimator:
        # the onboard process (estimator, planner and controller, nodes/onboard.py) reads
        # the sensors once, for all three; this driver waits for the estimate's subscribers
        # itself. This driver must hear the first true odometry; the recorder everything.
        "start_subscribers": [f"/joint_states:{(1 if est else 2 + drv) + record}",
                              f"/ground_truth/odom:{1 + record}",
                              f"/hexapod/foot_contacts:{(1 if est else 1 + drv) + record}",
                              f"/imu:{(1 if est else drv) + record}"]
                             + ([] if est else [f"/odom:{1 + record + planner_odom}"])
                             + ([f"/clock:{int(record)}"] if record else []),
    }
    if sim.pendulum:     # the driver, the recorder and the balancing controller
        params["start_subscribers"].append(f"/hexapod/pendulum:{1 + record + scenario.balance}")
    if sim.target_path != "none":     # the driver, the recorder and the tracking planner
        params["start_subscribers"].append(f"/hexapod/target:{1 + record + scenario.track}")
    return node_params("simulator", params, path)


def run_ros(scenario: Scenario, out: Path, progress=None,
            extra_args: dict[str, list[str]] | None = None,
            bag: Path | None = None, sched_priority: int | None = None,
            score_estimator: bool = True) -> tuple[dict, dict]:
    """Run ``scenario`` through the three nodes; returns (metrics, recorded arrays).

    ``sched_priority`` > 0 runs the simulator and the controller under SCHED_FIFO with that
    priority (their ``sched_priority`` parameter) and the planner, the recorder and this
    driver, which records the metrics, five below, so they keep up with them; it needs
    CAP_SYS_NICE (root). 0 runs everything under normal scheduling; None (the default) is
    the nodes' default, DEFAULT_SCHED_PRIORITY, where the system permits it, else 0.

    With ``bag``, the recorder node records all of the project's topics there (rosbag2,
    MCAP); it is started first and stopped last, so the bag holds the whole run.

    A run from the truth scores the state estimator beside it (metrics["estimation"], from
    the sensors' topics this driver then records) unless ``score_estimator`` is False: then
    it does not subscribe to /imu, /joint_states and /hexapod/foot_contacts (each
    subscriber costs each publish there ~40-50 us of CPU over loopback UDP, measured) and
    the metrics have no "estimation", as the in-process backend's.
    """
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import PointStamped
    from nav_msgs.msg import Odometry
    import rclpy
    from rclpy.duration import Duration
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Imu, JointState

    from hexapod_common.ros.node_main import (
        DEFAULT_SCHED_PRIORITY,
        apply_sched_priority,
        default_dds_transport,
        make_executor,
        sched_fifo_permitted,
    )
    from hexapod_common.ros.typestore import make_typestore
    from hexapod_msgs.msg import BodyPose, BodyPush, FootContacts, GaitCommand, WalkCommand

    phased = [j for j, p in enumerate(scenario.pushes) if p.walk_state is not None]
    if phased:
        # The push would have to be stamped from a gait command this driver receives
        # after the simulator may have stepped past it: not deterministic.
        raise ValueError(f"{scenario.path or scenario.name}: options.pushes[{phased[0]}] "
                         "has a walk_state; pushes at a gait phase run in-process only "
                         "(--backend inprocess)")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    default_dds_transport()             # this driver's and the nodes' (node_main)
    extra_args = {k: list(v) for k, v in (extra_args or {}).items()}
    if sched_priority is None:
        sched_priority = DEFAULT_SCHED_PRIORITY["simulator"] if sched_fifo_permitted() else 0
    # The simulator and the controller are the loop's critical path; the planner's plan is
    # needed one tick later; the recorder and this driver must keep up with it.
    lower = max(1, sched_priority - 5) if sched_priority else 0
    for name, prio in (("simulator", sched_priority), ("controller", sched_priority),
                       ("state_estimator", sched_priority), ("gait_planner", lower),
                       ("recorder", lower)):
        if name == "gait_planner" and scenario.estimator:
            continue        # in the onboard process, which takes the controller's
        extra_args.setdefault(name, []).extend(["-p", f"sched_priority:={prio}"])
    if scenario.robot:          # every node walks the scenario's robot
        for name in ("simulator", "controller", "state_estimator", "gait_planner"):
            extra_args.setdefault(name, []).extend(["-p", f"robot_config:={scenario.robot}"])
    # The controller keeps the feet inside the friction cone of the simulated ground.
    extra_args.setdefault("controller", []).extend(
        ["-p", f"distribution.friction_coefficient:={float(scenario.simulator.friction)!r}"])
    if scenario.balance:
        extra_args.setdefault("controller", []).extend(["-p", "balance.enabled:=true"])
    if scenario.track:
        extra_args.setdefault("gait_planner", []).extend(["-p", "tracking.enabled:=true"])
    logs = Path(out) / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    period_ns = 2_000_000
    ticks = int(round(scenario.duration / 0.002))
    timeline = scenario.timeline()

    # A context of its own, so the driver works inside programs that already use rclpy.
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("scenario_driver", context=context)
    executor = make_executor(context)
    if sched_priority:
        apply_sched_priority(lower)         # raises without CAP_SYS_NICE
    executor.add_node(node)

    def spin() -> None:
        executor.spin_once(timeout_sec=0.05)
    pub_cmd = node.create_publisher(WalkCommand, topics.WALK_COMMAND, 1000)
    pub_push = node.create_publisher(BodyPush, topics.PUSH, 10)
    pub_pose = node.create_publisher(BodyPose, topics.BODY_POSE, 1000)
    # The timeline's stand / sit requests: the planner's services, called once the newest
    # state has reached their time (not stamped: a few ticks later through the nodes).
    from std_srvs.srv import Trigger
    postures = [(seg.t, seg.posture) for seg in scenario.segments if seg.posture]
    service_clients = ({what: node.create_client(Trigger, topic) for what, topic
                        in (("stand", topics.STAND), ("sit", topics.SIT))}
                       if postures else {})
    service_calls: list = []        # (t, request, future)
    # And its legs out of / back in service (the planner's set_leg_service).
    from hexapod_msgs.srv import SetLegService
    leg_requests = [(seg.t, name, back) for seg in scenario.segments
                    for name, back in seg.legs]
    if leg_requests:
        service_clients["leg"] = node.create_client(SetLegService, topics.SET_LEG_SERVICE)
    # newest: the stamp of the newest state (odometry) received [ns].
    state = {"newest": -1, "first_wall": None, "last_wall": None}

    def stamp(ns: int) -> Time:
        return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    # Serialized messages by stamp [ns], deserialized after the run.
    odoms: dict[int, bytes] = {}        # the truth (/ground_truth/odom)
    estimates: dict[int, bytes] = {}    # the estimator's /odom (options.estimator)
    gaits: dict[int, bytes] = {}
    pends: dict[int, bytes] = {}
    targets: dict[int, bytes] = {}
    # The sensors by stamp, recorded when the estimator beside a run from the truth is scored.
    beside = not scenario.estimator and score_estimator
    sensors: dict[str, dict[int, bytes]] = {"imu": {}, "joints": {}, "contacts": {}}
    # The timeline's messages in order: (tick, publisher, message), a body pose when it
    # changes (before that tick's command), a command when it changes or is due again.
    keepalive = keepalive_ticks(scenario, period_ns * 1e-9)
    events: list[tuple[int, object, object]] = []
    last_command, last_tick, last_pose = None, -keepalive, body_pose.BodyPose()
    for k in range(ticks):
        ns = k * period_ns
        pose = timeline.pose(ns * 1e-9)
        if pose != last_pose:
            msg = BodyPose(height=pose.height, roll=pose.roll, pitch=pose.pitch,
                           yaw=pose.yaw)
            msg.header.stamp = stamp(ns)
            events.append((k, pub_pose, msg))
            last_pose = pose
        command = timeline.command(ns * 1e-9) + (timeline.gait(ns * 1e-9),)
        if command == last_command and k - last_tick < keepalive:
            continue                    # the planner still holds it
        speed, heading, turn, gait = command
        msg = WalkCommand(speed=speed, heading=heading, turn_rate=turn, gait=gait)
        msg.header.stamp = stamp(ns)
        events.append((k, pub_cmd, msg))
        last_command, last_tick = command, k
    event_ticks = [k for k, _, _ in events]
    command_ticks = [k for k, pub, _ in events if pub is pub_cmd]
    ahead_ticks = int(AHEAD_SECONDS * 1e9) // period_ns
    sent = [0]                          # events published

    def send_ahead(tick: int, limit: int | None = None) -> None:
        """Publish the events ahead of the state at ``tick`` (AHEAD_MESSAGES, AHEAD_SECONDS)."""
        due = bisect.bisect_right(event_ticks, tick)        # events the planner applied
        end = min(len(events), due + AHEAD_MESSAGES,
                  bisect.bisect_right(event_ticks, tick + ahead_ticks))
        if limit is not None:
            end = min(end, sent[0] + limit)
        while sent[0] < end:
            _, pub, msg = events[sent[0]]
            pub.publish(msg)
            sent[0] += 1

    def on_odom(msg: bytes) -> None:
        # Odometry comes every tick in lockstep; it also drives the commands and progress
        # (a /clock subscription would wake this process once more per tick).
        ns = raw_stamp_ns(msg)
        odoms[ns] = msg
        state["newest"] = ns
        now = time.perf_counter()
        if state["first_wall"] is None:
            state["first_wall"] = now
        state["last_wall"] = now
        send_ahead(ns // period_ns)
        while postures and ns * 1e-9 >= postures[0][0] - 1e-12:
            at, what = postures.pop(0)
            service_calls.append((at, what, service_clients[what].call_async(
                Trigger.Request())))
        while leg_requests and ns * 1e-9 >= leg_requests[0][0] - 1e-12:
            at, name, back = leg_requests.pop(0)
            service_calls.append((at, f"leg {'in' if back else 'out'} {name}",
                                  service_clients["leg"].call_async(SetLegService.Request(
                                      leg=name, in_service=back))))
        if progress is not None and (ns // period_ns) % 250 == 0:
            progress(min(1.0, ns * 1e-9 / scenario.duration))

    def on_gait(msg: bytes) -> None:
        gaits[raw_stamp_ns(msg)] = msg

    def on_estimate(msg: bytes) -> None:
        estimates[raw_stamp_ns(msg)] = msg

    def on_pend(msg: bytes) -> None:
        pends[raw_stamp_ns(msg)] = msg

    # KEEP_ALL (reliable): lockstep does not wait for this driver, so a bounded queue could
    # drop samples when the machine is busy; with KEEP_ALL none is lost.
    keep_all = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(Odometry, topics.GROUND_TRUTH_ODOM, on_odom, keep_all, raw=True)
    if scenario.estimator:
        node.create_subscription(Odometry, topics.ODOM, on_estimate, keep_all, raw=True)
    node.create_subscription(GaitCommand, topics.GAIT_COMMAND, on_gait, keep_all, raw=True)
    node.create_subscription(JointState, topics.PENDULUM, on_pend, keep_all, raw=True)

    def on_target(msg: bytes) -> None:
        targets[raw_stamp_ns(msg)] = msg

    node.create_subscription(PointStamped, topics.TARGET, on_target, keep_all, raw=True)
    if beside:
        for key, kind, topic in (("imu", Imu, topics.IMU),
                                 ("joints", JointState, topics.JOINT_STATES),
                                 ("contacts", FootContacts, topics.FOOT_CONTACTS)):
            table = sensors[key]
            node.create_subscription(kind, topic,
                                     lambda msg, table=table: table.__setitem__(
                                         raw_stamp_ns(msg), msg), keep_all, raw=True)

    procs = []
    try:
        if bag is not None:
            procs.append((_start([_exe("recorder"), "--ros-args", "-p", f"output:={bag}",
                                  *extra_args.get("recorder", [])],
                                 logs / "recorder.log"), "recorder"))
        # The planner takes the scenario's GaitParams (every declared field).
        planner_file = node_params("gait_planner", to_parameters(scenario.planner),
                                   logs / "gait_planner_params.yaml")
        planner_args = ["--params-file", str(planner_file)]
        if scenario.estimator:
            # The state estimator, the planner and the controller as one process, as on a
            # robot's computer (hexapod_vmc/nodes/onboard.py); each node's arguments go to
            # it.
            nodes = [("onboard", planner_args, extra_args.get("state_estimator", [])
                      + extra_args.get("gait_planner", []) + extra_args.get("controller", []))]
        else:
            nodes = [("gait_planner", planner_args, extra_args.get("gait_planner", [])),
                     ("controller", [], extra_args.get("controller", []))]
        for name, files, more in nodes:
            procs.append((_start([_exe(name), "--ros-args", *files, *more],
                                 logs / f"{name}.log"), name))
        deadline = time.monotonic() + START_TIMEOUT
        # The planner, and the recorder when there is one, must hear every command.
        expected = 1 + (bag is not None)
        # And every body pose, when the timeline sets one (a pose published before the
        # planner matched this publisher would be lost to it).
        posed = any(seg.pose is not None for seg in scenario.segments)
        while (pub_cmd.get_subscription_count() < expected
               or (posed and pub_pose.get_subscription_count() < expected)
               or not all(c.service_is_ready() for c in service_clients.values())):
            spin()
            _check_alive(procs, logs)
            if time.monotonic() > deadline:
                raise RuntimeError("gait_planner did not subscribe to /hexapod/walk_command "
                                   f"(and /hexapod/body_pose); see {logs}")
        if scenario.estimator:
            # The estimator's /odom: this driver and the recorder must subscribe to it
            # before the first state (the controller and the planner take it in their
            # process).
            wanted = 1 + (bag is not None)
            while (node.count_subscribers(node.resolve_topic_name(topics.ODOM)) < wanted
                   or node.count_publishers(node.resolve_topic_name(topics.ODOM)) < 1):
                spin()
                _check_alive(procs, logs)
                if time.monotonic() > deadline:
                    raise RuntimeError("the state estimator's /odom did not reach its "
                                       f"subscribers; see {logs}")
        # The planner must hold the first messages before it plans tick 0: sent in batches,
        # each acknowledged (reliable QoS) before the next, then the simulator starts.
        while True:
            before = sent[0]
            send_ahead(-1, BATCH)
            for pub in (pub_cmd, pub_pose):
                if not pub.wait_for_all_acked(Duration(seconds=START_TIMEOUT)):
                    raise RuntimeError("gait_planner did not acknowledge the first walk "
                                       f"commands and body poses; see {logs}")
            if sent[0] == before:
                break
        params = simulator_params(scenario, logs / "simulator_params.yaml", bag is not None,
                                  score_estimator)
        procs.append((_start([_exe("simulator"), "--ros-args", "--params-file", str(params),
                              *extra_args.get("simulator", [])], logs / "simulator.log"),
                      "simulator"))
        deadline = time.monotonic() + START_TIMEOUT
        def simulator_hears_pushes() -> bool:
            # The simulator's own subscription: the recorder, started first, subscribes to
            # pushes too, and a push published before the simulator matched was lost to it.
            return any(i.node_name == "simulator"
                       for i in node.get_subscriptions_info_by_topic(pub_push.topic_name))

        # Until the simulator has started (a subscriber to pushes) and, when there are pushes
        # to send, has itself matched. The graph query runs at most every 50 ms, and only
        # then: run on every message while the loop ran, the recorded Fig. 6-2 walk
        # (./dev demo) measured 0.171 m/s in its 0.2 m/s segment instead of 0.200.
        next_query = 0.0
        while True:
            if pub_push.get_subscription_count() >= 1:
                if not scenario.pushes:
                    break
                if time.monotonic() >= next_query:
                    if simulator_hears_pushes():
                        break
                    next_query = time.monotonic() + 0.05
            spin()
            _check_alive(procs, logs)
            if time.monotonic() > deadline:
                raise RuntimeError(f"simulator did not start; see {logs}")
        for push in scenario.pushes:
            msg = BodyPush()
            msg.header.stamp = stamp(int(round(push.t / 0.002)) * period_ns)
            msg.force.x, msg.force.y, msg.force.z = push.force
            msg.torque.x, msg.torque.y, msg.torque.z = push.torque
            msg.duration = push.duration
            pub_push.publish(msg)
        last_ns = (ticks - 1) * period_ns
        last_progress = (time.monotonic(), -1)
        def have_last() -> bool:
            return (last_ns in odoms and last_ns in gaits
                    and (not scenario.estimator or last_ns in estimates)
                    and (not beside or all(last_ns in t for t in sensors.values()))
                    and (not scenario.simulator.pendulum or last_ns in pends)
                    and (scenario.simulator.target_path == "none" or last_ns in targets))

        next_check = 0.0
        while not have_last():
            spin()
            # The nodes' liveness, ten times a second (a poll per message cost this driver
            # more than its callbacks).
            if state["newest"] < last_ns and time.monotonic() >= next_check:
                _check_alive(procs, logs, finished_ok=("simulator",))
                next_check = time.monotonic() + 0.1
            if state["newest"] != last_progress[1]:
                last_progress = (time.monotonic(), state["newest"])
            elif time.monotonic() - last_progress[0] > STALL_TIMEOUT:
                raise RuntimeError(f"the run stalled at t = {state['newest'] * 1e-9:.3f} s; "
                                   f"see {logs}")
    finally:
        for proc, _ in reversed(procs):
            _stop(proc)
        executor.remove_node(node)
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        if sched_priority:
            apply_sched_priority(0)
    wall = (state["last_wall"] or 0) - (state["first_wall"] or 0)
    rec = Recorder()
    missing = [k for k in range(ticks) if k * period_ns not in odoms or k * period_ns not in gaits
               or (scenario.estimator and k * period_ns not in estimates)
               or (beside and any(k * period_ns not in t for t in sensors.values()))
               or (scenario.simulator.pendulum and k * period_ns not in pends)
               or (scenario.simulator.target_path != "none" and k * period_ns not in targets)]
    if missing:
        raise RuntimeError(f"the driver missed the state or plan of {len(missing)} ticks "
                           f"(first at t = {missing[0] * 0.002:.3f} s); see {logs}")
    nan = float("nan")
    # The recorded messages are decoded by rosbags (typestore), the same numbers as rclpy's
    # classes and faster for the nested ones (measured 2026-12-24 by hand, per message:
    # Odometry 16 against 106 us, GaitCommand 62 against 110, Imu 10 against 28; JointState
    # 39 against 36).
    decode = make_typestore().deserialize_cdr
    late = 0
    for k in range(ticks):
        ns = k * period_ns
        od = decode(odoms[ns], "nav_msgs/msg/Odometry")
        gc = decode(gaits[ns], "hexapod_msgs/msg/GaitCommand")
        # The walk command the planner planned this tick with: the timeline's newest one.
        given = command_ticks[bisect.bisect_right(command_ticks, k) - 1] * period_ns
        late += stamp_to_ns(gc.command.header.stamp) != given
        pendulum = (float(decode(pends[ns], "sensor_msgs/msg/JointState").position[0])
                    if ns in pends else nan)
        if ns in targets:
            point = decode(targets[ns], "geometry_msgs/msg/PointStamped").point
            target = (point.x, point.y)
        else:
            target = (nan, nan)
        p, o = od.pose.pose.position, od.pose.pose.orientation
        lin, ang = od.twist.twist.linear, od.twist.twist.angular
        rec.add(ns * 1e-9, (p.x, p.y, p.z), (o.x, o.y, o.z, o.w), (lin.x, lin.y, lin.z),
                (ang.x, ang.y, ang.z), (gc.command.speed, gc.command.heading,
                                        gc.command.turn_rate),
                gc.walk_state, gc.cycles, pendulum, target, posture=gc.posture)
    arrays = rec.arrays()
    # The stand / sit requests the planner refused (t, request, its reason), as in-process;
    # one never answered says so.
    arrays["refused_requests"] = [
        (at, what, (f.result().message if not f.result().success else None)
         if f.done() else "no answer") for at, what, f in service_calls]
    arrays["refused_requests"] = [r for r in arrays["refused_requests"] if r[2] is not None]
    if sensors["joints"]:
        # The largest joint torque applied, per tick (the simulator's /joint_states effort).
        arrays["torque_max"] = np.array([
            max((abs(e) for e in decode(sensors["joints"][k * period_ns],
                                        "sensor_msgs/msg/JointState").effort), default=nan)
            if k * period_ns in sensors["joints"] else nan for k in range(ticks)])
    metrics = compute_metrics(arrays, scenario, wall)
    if scenario.estimator or beside:
        if beside:
            estimates = _estimate_beside(sensors, ticks, period_ns, decode,
                                         scenario.robot_config())
        metrics["estimation"] = _score_estimates(arrays, estimates, ticks, period_ns,
                                                 scenario.settle_time, decode)
    # The ticks planned with another command than the timeline's (one that came after its
    # tick: the run may then differ from the in-process one; it stays a valid run).
    metrics["late_commands"] = late
    return metrics, arrays


def _estimate_beside(sensors: dict, ticks: int, period_ns: int, decode, robot=None) -> dict:
    """Run the state estimator over a run's recorded sensors, as the node would.

    ``sensors``: serialized /imu, /joint_states, /hexapod/foot_contacts by stamp [ns];
    ``decode(raw, type name)``: a rosbags typestore's deserialize_cdr.
    Returns the estimates by stamp, as (R_WB, v_B, height, p_xy) (what _score_estimates
    reads of an /odom); started as the node starts (level, at rest, at (0, 0), the
    nominal height), with its default parameters and ``robot`` (the built-in one: None).
    """
    import numpy as np

    from hexapod_common.robot_config import RobotConfig
    from hexapod_vmc.core.state_estimator import StateEstimator

    robot = robot or RobotConfig()
    estimator = StateEstimator(robot)
    estimator.reset(None, robot.nominal_height, (0.0, 0.0))
    out = {}
    for k in range(ticks):
        ns = k * period_ns
        js = decode(sensors["joints"][ns], "sensor_msgs/msg/JointState")
        fc = decode(sensors["contacts"][ns], "hexapod_msgs/msg/FootContacts")
        im = decode(sensors["imu"][ns], "sensor_msgs/msg/Imu")
        w, f = im.angular_velocity, im.linear_acceleration
        e = estimator.update(ns * 1e-9, np.array(js.position, dtype=float),
                             np.array(js.velocity, dtype=float),
                             np.array(fc.in_contact, dtype=bool),
                             np.array([w.x, w.y, w.z]), np.array([f.x, f.y, f.z]))
        out[ns] = (e.R_WB, tuple(e.v_B), e.height, tuple(e.p_xy))
    return out


def _score_estimates(arrays: dict, estimates: dict, ticks: int, period_ns: int,
                     settle_time: float, decode) -> dict:
    """Score estimates against the truth the run recorded from /ground_truth/odom.

    ``arrays``: the run's recorded arrays, one row per tick; ``estimates`` by stamp [ns]:
    the estimator node's /odom (serialized) or _estimate_beside's tuples; ``decode``: as
    _estimate_beside's.
    """
    from hexapod_common.conversions import rotation_from_quat_xyzw

    from .estimation import error_rows, estimation_figures

    def parts(raw: bytes):
        od = decode(raw, "nav_msgs/msg/Odometry")
        p, o, v = od.pose.pose.position, od.pose.pose.orientation, od.twist.twist.linear
        return (rotation_from_quat_xyzw(o.x, o.y, o.z, o.w), (v.x, v.y, v.z), p.z,
                (p.x, p.y))
    a = arrays
    rows = []                               # error_rows' ticks
    for k in range(ticks):
        ns = k * period_ns
        estimate = estimates[ns]
        R_e, v_e, h_e, p_e = estimate if isinstance(estimate, tuple) else parts(estimate)
        R = rotation_from_quat_xyzw(a["qx"][k], a["qy"][k], a["qz"][k], a["qw"][k])
        rows.append((ns * 1e-9, R_e, v_e, h_e, p_e, R, (a["vx"][k], a["vy"][k], a["vz"][k]),
                     a["z"][k], (a["x"][k], a["y"][k])))
    return estimation_figures(error_rows(rows), settle_time)
