"""ROS 2 simulator node: ``ros2 run hexapod_sim simulator``.

Topic names are relative to the node's namespace (hexapod_common.ros.topics): shown here
without one. Publishes (stamps are simulation time):
  /joint_states            sensor_msgs/JointState       every control tick: the joint
                                                        encoders' readings (encoders.*; by
                                                        default a small robot's), or with
                                                        encoders.enabled false the exact
                                                        joint state
  /odom                    nav_msgs/Odometry            with state_source "truth" only: the
                                                        true state, pose in "odom", twist in
                                                        "base_link" (by default, state_source
                                                        "estimator", the state_estimator
                                                        node publishes /odom instead)
  /ground_truth/odom       nav_msgs/Odometry            the true state, for evaluation
  /imu                     sensor_msgs/Imu              angular rate and specific force in
                                                        "base_link" (hexapod_sim.sensors:
                                                        imu.* noise, biases, rate, latency
                                                        and resolution, seeded; no
                                                        orientation), every tick
  /hexapod/foot_contacts   hexapod_msgs/FootContacts    foot switches (in_contact: their
                                                        model's, foot_switches.*, by default
                                                        a small robot's; with
                                                        foot_switches.enabled false the
                                                        contact as it is), the true
                                                        positions and forces
  /clock                   rosgraph_msgs/Clock          every control tick (while it has
                                                        subscribers: the controller and the
                                                        planner, whose time base it is)
  /hexapod/pendulum        sensor_msgs/JointState       with the pendulum option
  /hexapod/target          geometry_msgs/PointStamped   with a target path
  /tf                      tf2_msgs/TFMessage           every moving link, and with
                                                        state_source "truth" odom ->
                                                        base_link (by default the
                                                        state_estimator node's instead), at
                                                        tf_rate_hz
  /tf_static               tf2_msgs/TFMessage           the feet frames (transient local)
  /robot_description       std_msgs/String              the URDF (hexapod_sim.urdf, from the
                                                        compiled model; transient local)
  /diagnostics             diagnostic_msgs/DiagnosticArray  counters, once a second
Sensor timing (hexapod_sim.sensors.RobotSensors): every message goes out every control
tick, stamped with the tick's time; a sensor's reading changes at its rate_hz and is
its latency old. The sensors' parameters default to a small robot's
(hexapod_sim.sensors.SMALL_ROBOT_IMU, _ENCODERS, _FOOT_SWITCHES; README, "Sensors");
config/simulator_exact_sensors.yaml gives the exact joint state and contact and the IMU at
once and unquantised.
Subscribes:
  /hexapod/joint_torques   hexapod_msgs/JointTorques    18 torques, joint order of config
  /hexapod/push            hexapod_msgs/BodyPush        external push on the body
Services:
  /hexapod/reset           std_srvs/Trigger             back to the initial pose

Pacing (parameter ``pacing``):
  lockstep  one control tick per torque command whose header.stamp equals the stamp of
            the latest published state: deterministic, as fast as the graph allows;
  realtime  a wall-clock timer steps every control period with the latest command,
            counting late commands (computed from an older state) and missing ones; a
            command stamped after the latest state (the run before a reset) or more than
            ``watchdog_timeout`` before it is never applied (counted as ``stale``). Runs
            of ticks without a new command, and ticks that came late, of GAP_WARN periods
            or more are logged (WARN, throttled); the longest of each is in the final counts.
Watchdog (hexapod_sim.watchdog, standing in for a motor driver's): with no valid command
for ``watchdog_timeout`` a joint PD (``watchdog_kp``, ``watchdog_damping``) brings the legs to
the nominal stance and holds the robot standing; if the silence lasts
``watchdog_hold_time`` it lowers the body over ``watchdog_lower_time`` to
``watchdog_sit_height``. Before the first command (a controller still starting) it holds
the stance without lowering. A warning is logged; in lockstep mode the
simulation then advances at the wall clock's pace so it never freezes. A command of the wrong
length or with NaN / inf is rejected with a throttled error and never applied.
A tick whose physics diverges is undone (HexapodSim.step: state and time of its start
restored, a push cancelled), logged at ERROR and counted (``divergences``); /diagnostics
then reports level ERROR for DIVERGENCE_ERROR_TIME. Another node of the same name on the
domain (a second simulator) is logged at ERROR and reported in /diagnostics (level ERROR,
``other_simulators``; ``hardware_id`` and ``pid`` tell the two apart). In realtime
pacing, a share of late or missing commands over the last LATE_WINDOW s of LATE_WARN or
more gives level WARN, of LATE_ERROR or more ERROR (``late_or_missing_rate``).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import math
import os
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PointStamped, TransformStamped, Vector3
from nav_msgs.msg import Odometry
import numpy as np
import rclpy
from rclpy.clock import Clock as TimerClock
from rclpy.clock import ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu as ImuMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger
from tf2_msgs.msg import TFMessage

from hexapod_common.conversions import ns_to_stamp, quat_wxyz_to_xyzw, stamp_to_ns
from hexapod_common.params import param
from hexapod_common.robot_config import load_robot_config
from hexapod_common.ros import topics
from hexapod_common.ros.node_main import (
    DEFAULT_SCHED_PRIORITY,
    ThrottledLogger,
    declare_sched_priority,
    log_final,
    run_node,
)
from hexapod_common.ros.odometry import fill_body_transform, fill_odometry
from hexapod_common.ros.params import READ_ONLY, declare_config
from hexapod_common.ros.qos import LOOP_PUBLISHER_DEPTH
from hexapod_msgs.msg import BodyPush, FootContacts, JointTorques

from .sensors import (
    SMALL_ROBOT_ENCODERS,
    SMALL_ROBOT_FOOT_SWITCHES,
    SMALL_ROBOT_IMU,
    EncoderParams,
    FootSwitchParams,
    ImuParams,
    RobotSensors,
    sample_ticks,
)
from .simulator import HexapodSim, SimConfig
from .urdf import LinkFrames, fixed_transforms, robot_urdf, subtree_bodies
from .watchdog import HoldParams, StandHold


@dataclass(frozen=True)
class SimNodeConfig:
    """Node-level parameters of the simulator (the physics ones are SimConfig)."""

    pacing: str = param("lockstep", "-", doc="lockstep or realtime")
    state_source: str = param("estimator", "-",
                              doc="who publishes /odom, the body state the controller and "
                                  "planner run from: estimator (the state_estimator node, "
                                  "from /imu, /joint_states and the foot switches, which "
                                  "then also publishes odom -> base_link on /tf; as on a "
                                  "physical robot) or truth (this node, the simulator's "
                                  "state, for comparison); the true state is on "
                                  "/ground_truth/odom either way")
    watchdog_timeout: float = param(0.5, "s", 0.01, 60.0,
                                    doc="no valid command for this long engages the watchdog "
                                        "(wall time in lockstep, sim time in realtime)")
    watchdog_kp: float = param(10.0, "N*m/rad", 0.0, 100.0,
                               doc="watchdog: joint stiffness of the stand hold")
    watchdog_damping: float = param(0.1, "N*m*s/rad", 0.0, 0.3,
                                    doc="watchdog: joint damping of the stand hold (below "
                                        "2 I / dt = 0.3 for a stable 500 Hz loop)")
    watchdog_hold_time: float = param(5.0, "s", 0.0, 1e6,
                                      doc="watchdog: stand this long, then lower the body")
    watchdog_lower_time: float = param(3.0, "s", 0.0, 1e3,
                                       doc="watchdog: lower the body over this long")
    watchdog_sit_height: float = param(0.05, "m", 0.02, 0.15,
                                       doc="watchdog: body height the lowering ends at")
    republish_period: float = param(0.05, "s", 0.001, 10.0,
                                    doc="lockstep: re-send the waiting state this often")
    odom_rate_hz: float = param(500.0, "Hz", 1.0, 10000.0,
                                doc="/odom rate; a divisor of the control rate")
    contacts_rate_hz: float = param(500.0, "Hz", 1.0, 10000.0,
                                    doc="/hexapod/foot_contacts rate; a divisor of the "
                                        "control rate")
    tf_rate_hz: float = param(50.0, "Hz", 1.0, 10000.0,
                              doc="/tf rate (odom -> base_link and every moving link); a "
                                  "divisor of the control rate")
    max_sim_time: float = param(0.0, "s", 0.0, 1e7,
                                doc="stop the node after this much simulated time (0: never)")
    start_subscribers: tuple = param((), "-",
                                     doc="hold the first state until these topics have "
                                         "subscribers, as 'topic:count' (e.g. '/odom:2')")
    max_push_force: float = param(500.0, "N", 0.0, 1e5,
                                  doc="a /hexapod/push with a larger force is refused")
    max_push_torque: float = param(100.0, "N*m", 0.0, 1e5,
                                   doc="a /hexapod/push with a larger torque is refused")
    max_push_duration: float = param(10.0, "s", 0.0, 1e4,
                                     doc="a /hexapod/push lasting longer is refused")
    max_push_ahead: float = param(3600.0, "s", 0.0, 1e7,
                                  doc="a /hexapod/push stamped further ahead of the "
                                      "simulation time is refused (a wall-clock stamp)")
    max_pending_pushes: int = param(1000, "-", 1, 1000000,
                                    doc="most pushes waiting for their time; more are refused")


#: Realtime: a run of this many control periods without a new command, or between two
#: ticks, is logged (WARN, throttled) and its length kept in the final counts.
GAP_WARN = 5


#: /diagnostics reports ERROR for this long after a numerical divergence [s, wall time].
DIVERGENCE_ERROR_TIME = 10.0
#: Realtime: /diagnostics reports WARN / ERROR when this fraction of the control ticks of
#: the last LATE_WINDOW seconds (wall time) had a late or missing command.
LATE_WARN, LATE_ERROR, LATE_WINDOW = 0.05, 0.20, 5.0


class SimulatorNode(Node):
    def __init__(self) -> None:
        super().__init__("simulator")
        self.throttled = ThrottledLogger(self.get_logger())   # reports, once per key and period
        # First: a bad value stops the node at once.
        declare_sched_priority(self, DEFAULT_SCHED_PRIORITY["simulator"])
        self.declare_parameter("robot_config", "", _desc(
            "robot description YAML, or a robot shipped: hexapod, octopod, round_hexapod "
            "(empty: the built-in hexapod, config/robot.yaml)"))
        robot = load_robot_config(self.get_parameter("robot_config").value or None)
        # The simulator reads every parameter at start-up only.
        sim_cfg = declare_config(self, SimConfig, read_only=True)
        self.cfg = declare_config(self, SimNodeConfig, read_only=True)
        if self.cfg.state_source not in ("truth", "estimator"):
            raise ValueError(f"parameter 'state_source' = {self.cfg.state_source!r} must be "
                             "truth or estimator")
        # The sensors default to a small robot's (hexapod_sim.sensors.SMALL_ROBOT_*).
        imu_params = declare_config(self, ImuParams, prefix="imu.", read_only=True,
                                    defaults=SMALL_ROBOT_IMU)
        encoder_params = declare_config(self, EncoderParams, prefix="encoders.",
                                        read_only=True, defaults=SMALL_ROBOT_ENCODERS)
        switch_params = declare_config(self, FootSwitchParams, prefix="foot_switches.",
                                       read_only=True, defaults=SMALL_ROBOT_FOOT_SWITCHES)
        if self.cfg.pacing not in ("lockstep", "realtime"):
            raise ValueError(f"parameter 'pacing' = {self.cfg.pacing!r} must be lockstep "
                             f"or realtime")
        self.declare_parameter("model_path", "", _desc(
            "MJCF file of one's own, checked against the robot description (empty: the "
            "model generated from it)"))
        self.sim = HexapodSim(robot, sim_cfg, self.get_parameter("model_path").value or None)
        self.max_sim_ns = int(round(self.cfg.max_sim_time * 1e9))   # 0: no end
        c = self.cfg
        self.hold = StandHold(robot, HoldParams(
            kp=c.watchdog_kp, kd=c.watchdog_damping, hold_time=c.watchdog_hold_time,
            lower_time=c.watchdog_lower_time, sit_height=c.watchdog_sit_height))
        if sim_cfg.start_posture == "lying":    # until the first command: stay folded
            self.hold.engage(0.0, self.sim.initial_joint_angles(), lower=False, stay=True)
        control_rate = 1.0 / sim_cfg.control_period
        # Ticks between messages, as a sensor's samples (a rate that does not divide the
        # control rate stops start-up, naming the parameter).
        period = sim_cfg.control_period
        self.odom_div = sample_ticks("odom_rate_hz", self.cfg.odom_rate_hz, period)
        self.contacts_div = sample_ticks("contacts_rate_hz", self.cfg.contacts_rate_hz, period)
        self.tf_div = sample_ticks("tf_rate_hz", self.cfg.tf_rate_hz, period)
        self.joint_names = list(robot.joint_names)
        self.leg_names = list(robot.leg_names)
        self.n = len(self.joint_names)

        depth = LOOP_PUBLISHER_DEPTH
        self.pub_joints = self.create_publisher(JointState, topics.JOINT_STATES, depth)
        self.pub_odom = (self.create_publisher(Odometry, topics.ODOM, depth)
                         if self.cfg.state_source == "truth" else None)
        self.pub_truth = self.create_publisher(Odometry, topics.GROUND_TRUTH_ODOM, depth)
        self.pub_imu = self.create_publisher(ImuMsg, topics.IMU, depth)
        # The sensors read each state once (their noise is drawn once per tick, also when a
        # lockstep re-send publishes the state again). A bad rate or latency stops here.
        self.sensors = RobotSensors(sim_cfg.control_period, imu_params, encoder_params,
                                    switch_params)
        self.msg_imu = ImuMsg()
        self.msg_imu.header.frame_id = "base_link"
        self.msg_imu.orientation_covariance[0] = -1.0     # no orientation (REP 145)
        g2, a2 = imu_params.gyro_noise ** 2, imu_params.accel_noise ** 2
        for i in (0, 4, 8):
            self.msg_imu.angular_velocity_covariance[i] = g2
            self.msg_imu.linear_acceleration_covariance[i] = a2
        self.pub_contacts = self.create_publisher(FootContacts, topics.FOOT_CONTACTS, depth)
        # One message object per state topic, refilled every tick (publish serializes at
        # once, so nothing published is changed afterwards).
        self.msg_odom = Odometry()
        self.msg_odom.header.frame_id = "odom"
        self.msg_odom.child_frame_id = "base_link"
        self.msg_joints = JointState()
        self.msg_joints.name = list(self.joint_names)
        self.msg_contacts = FootContacts()
        self.msg_contacts.header.frame_id = "odom"
        self.msg_contacts.leg_names = list(self.leg_names)
        self.msg_contacts.position = [Point() for _ in self.leg_names]
        self.msg_contacts.force = [Vector3() for _ in self.leg_names]
        self.pub_clock = self.create_publisher(Clock, topics.CLOCK, depth)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        self.pub_pend = (self.create_publisher(JointState, topics.PENDULUM, depth)
                         if sim_cfg.pendulum else None)
        self.pub_target = (self.create_publisher(PointStamped, topics.TARGET, depth)
                           if sim_cfg.target_path != "none" else None)
        self._publish_description()
        self.create_subscription(JointTorques, topics.JOINT_TORQUES, self.torques_callback, 10)
        self.create_subscription(BodyPush, topics.PUSH, self.push_callback, 10)
        self.create_service(Trigger, topics.RESET, self.reset_callback)

        self.counts = dict(ticks=0, commands=0, rejected=0, late=0, missing=0, stale=0,
                           watchdog_ticks=0, rejected_pushes=0, divergences=0,
                           longest_missing_run=0, longest_tick_gap_ms=0, resent=0)
        self.missing_run = 0                        # realtime: ticks since the last command
        self.last_tick_wall = -math.inf             # realtime: wall time of the last tick
        self.last_divergence_wall = -math.inf
        self.tick_history: deque[tuple[float, int, int]] = deque()    # (wall, ticks, bad)
        self.watchdog_engaged = False
        self.watchdog_wall = time.monotonic()      # lockstep: wall time the hold has run to
        self.latest_cmd: np.ndarray | None = None
        self.latest_cmd_stamp = -1
        self.latest_cmd_sim_time = -math.inf
        self.watchdog_ns = int(self.cfg.watchdog_timeout * 1e9)
        self.cmd_since_tick = False
        self.last_valid_wall = time.monotonic()
        self.last_publish_wall = time.monotonic()
        self.state_stamp_ns = 0
        self.pushes: list[tuple] = []
        self.done = False

        self.waits = []
        # The state topics, by name: what start_subscribers may wait for, and what
        # reliable readers must have acknowledged before the node exits.
        # Names as resolved in this node's namespace (/r1/odom under -r __ns:=/r1).
        state = {pub.topic_name: pub for pub in (
            self.pub_joints, self.pub_odom, self.pub_truth, self.pub_imu, self.pub_contacts,
            self.pub_clock, self.pub_pend, self.pub_target) if pub is not None}
        self.state_publishers = state
        for item in self.cfg.start_subscribers:
            topic, _, count = item.rpartition(":")
            try:
                resolved = self.resolve_topic_name(topic) if topic else ""
            except Exception:  # noqa: BLE001 - rclpy raises several kinds for a bad name
                resolved = ""
            if resolved not in state or not count.isdigit():
                raise ValueError(f"parameter 'start_subscribers' entry {item!r} must be "
                                 f"'topic:count' with topic one of {sorted(state)}")
            self.waits.append((state[resolved], resolved, int(count)))
        self.started = not self.waits
        # The simulator drives /clock: its timers run on the steady wall clock, also with
        # use_sim_time (they would otherwise wait for the clock they drive).
        wall = TimerClock(clock_type=ClockType.STEADY_TIME)
        if self.started:
            self.publish_state()
        else:
            self.create_timer(0.02, self.start_timer_callback, clock=wall)
        if self.cfg.pacing == "lockstep":
            self.create_timer(min(self.cfg.republish_period, self.cfg.watchdog_timeout / 2),
                              self.lockstep_timer_callback, clock=wall)
        else:
            self.create_timer(sim_cfg.control_period, self.realtime_tick_callback, clock=wall)
        self.create_timer(1.0, self.publish_diagnostics, clock=wall)
        self.get_logger().info(
            f"simulator ready: {self.cfg.pacing}, control {control_rate:g} Hz, physics "
            f"{1.0 / sim_cfg.timestep:g} Hz, pendulum={sim_cfg.pendulum}, "
            f"target={sim_cfg.target_path}")

    # Commands ----------------------------------------------------------------------------
    def torques_callback(self, msg: JointTorques) -> None:
        tau = np.asarray(msg.effort, dtype=float)
        # One throttled log call per reason, so each kind of bad command is reported.
        if tau.shape != (self.n,):
            self.counts["rejected"] += 1
            self.throttled.error(
                "torque size", f"rejected joint torque command: {tau.size} values, "
                f"expected {self.n}", 1.0)
            return
        if not np.all(np.isfinite(tau)):
            self.counts["rejected"] += 1
            self.throttled.error(
                "torque not finite", "rejected joint torque command: non-finite values "
                f"{tau.tolist()}", 1.0)
            return
        if msg.name and list(msg.name) != self.joint_names:
            self.counts["rejected"] += 1
            self.throttled.error(
                "torque names", "rejected joint torque command: joint names differ from "
                f"the configured order {self.joint_names}", 1.0)
            return
        stamp = stamp_to_ns(msg.header.stamp)
        if self.cfg.pacing == "realtime" and not (
                self.state_stamp_ns - self.watchdog_ns <= stamp <= self.state_stamp_ns):
            # Not computed from a state of this run: from a state not yet published (the
            # run before a reset), or older than the watchdog's timeout. Never applied.
            self.counts["stale"] += 1
            return
        self.counts["commands"] += 1
        self.last_valid_wall = time.monotonic()
        if self.watchdog_engaged:
            self.watchdog_engaged = False
            self.get_logger().info("watchdog released: valid torque commands again")
        if self.cfg.pacing == "lockstep":
            if stamp != self.state_stamp_ns:
                self.counts["stale"] += 1
                return
            self.advance(tau)
        else:
            self.latest_cmd = tau
            self.latest_cmd_stamp = stamp
            self.latest_cmd_sim_time = self.sim.data.time
            self.cmd_since_tick = True

    def safe_torques(self) -> np.ndarray:
        d = self.sim.data
        return self.hold.torques(d.time, d.qpos[self.sim.qpos_adr], d.qvel[self.sim.qvel_adr])

    def engage_watchdog(self) -> None:
        if not self.watchdog_engaged:
            self.watchdog_engaged = True
            self.watchdog_wall = time.monotonic()
            d = self.sim.data
            # Before the first command the controller is still starting: stand, never sit;
            # a body on its belly (lying, or sat down) is held as it is, not stood up.
            resting = (self.sim.state().p_WB[2] - self.sim.ground_below_body()
                       < self.cfg.watchdog_sit_height)
            self.hold.engage(d.time, d.qpos[self.sim.qpos_adr],
                             lower=self.counts["commands"] > 0, stay=resting)
            self.get_logger().warning(
                f"watchdog engaged: no valid torque command for {self.cfg.watchdog_timeout} s;"
                + (" the body rests on its belly: holding the joints where they are"
                   if resting else
                   " holding the robot standing (joint PD to the nominal stance)"
                   + (f", lowering it after {self.cfg.watchdog_hold_time:g} s"
                      if self.counts["commands"] else ", until the controller is ready")))

    def advance(self, tau: np.ndarray) -> None:
        self.start_due_pushes()
        self.sim.step(tau)
        if len(self.sim.divergences) > self.counts["divergences"]:
            t, reason = self.sim.divergences[-1]
            self.counts["divergences"] = len(self.sim.divergences)
            self.last_divergence_wall = time.monotonic()
            self.throttled.error(
                "divergence", f"numerical divergence at t = {t:.3f} s ({reason}): the "
                "tick is undone, time kept, any push cancelled", 1.0)
        self.counts["ticks"] += 1
        if self.watchdog_engaged:
            self.counts["watchdog_ticks"] += 1
        self.publish_state()
        if self.cfg.max_sim_time and self.sim.stamp_ns >= self.max_sim_ns:
            self.done = True

    def start_timer_callback(self) -> None:
        if self.started:
            return
        if all(pub.get_subscription_count() >= n for pub, _, n in self.waits):
            self.started = True
            self.last_valid_wall = time.monotonic()
            self.get_logger().info("subscribers matched: starting")
            self.publish_state()

    def lockstep_timer_callback(self) -> None:
        if not self.started:
            return
        now = time.monotonic()
        if now - self.last_valid_wall > self.cfg.watchdog_timeout:
            self.engage_watchdog()
            # At the pace of the wall clock (a timer period of ticks at a time, at most 50):
            # the hold's timing is in simulated seconds.
            wall_ahead = now - self.watchdog_wall
            ticks = max(1, min(50, int(wall_ahead / self.sim.config.control_period)))
            for _ in range(ticks):
                self.advance(self.safe_torques())
            self.watchdog_wall += ticks * self.sim.config.control_period
            self.watchdog_wall = max(self.watchdog_wall, now - 0.1)
        elif now - self.last_publish_wall > self.cfg.republish_period:
            self.counts["resent"] += 1
            self.publish_state()

    def realtime_tick_callback(self) -> None:
        if not self.started:
            return
        sim_time = self.sim.data.time
        if (self.latest_cmd is None
                or sim_time - self.latest_cmd_sim_time > self.cfg.watchdog_timeout):
            if self.latest_cmd is not None or sim_time > self.cfg.watchdog_timeout:
                self.engage_watchdog()
            tau = self.safe_torques()
        else:
            tau = self.latest_cmd
        if self.latest_cmd is not None:
            if not self.cmd_since_tick:
                self.counts["missing"] += 1
            elif self.latest_cmd_stamp != self.state_stamp_ns:
                self.counts["late"] += 1
        self.note_gaps()
        self.cmd_since_tick = False
        self.advance(tau)

    def note_gaps(self) -> None:
        """Realtime: count and log runs of ticks without a new command, and late ticks."""
        now = time.monotonic()
        period = self.sim.config.control_period
        if self.last_tick_wall > -math.inf and now - self.last_tick_wall > GAP_WARN * period:
            gap_ms = round(1e3 * (now - self.last_tick_wall))
            self.counts["longest_tick_gap_ms"] = max(self.counts["longest_tick_gap_ms"], gap_ms)
            self.throttled.warning("tick gap", f"simulator tick {gap_ms} ms after the previous "
                                   f"one (period {1e3 * period:g} ms) at t = "
                                   f"{self.sim.data.time:.3f} s", 1.0)
        self.last_tick_wall = now
        if self.latest_cmd is None or self.cmd_since_tick:
            if self.missing_run >= GAP_WARN:
                self.throttled.warning(
                    "command gap", f"no new torque command for {self.missing_run} ticks "
                    f"({1e3 * self.missing_run * period:g} ms) before t = "
                    f"{self.sim.data.time:.3f} s: the last one was applied meanwhile", 1.0)
            self.missing_run = 0
        else:
            self.missing_run += 1
            self.counts["longest_missing_run"] = max(self.counts["longest_missing_run"],
                                                     self.missing_run)

    def push_callback(self, msg: BodyPush) -> None:
        """Queue a push; it starts at header.stamp (simulation time), or now if zero."""
        force = [msg.force.x, msg.force.y, msg.force.z]
        torque = [msg.torque.x, msg.torque.y, msg.torque.z]
        values = force + torque + [msg.duration]
        c, ns = self.cfg, stamp_to_ns(msg.header.stamp)
        problem = None
        if not all(math.isfinite(v) for v in values) or msg.duration <= 0:
            problem = "finite values and duration > 0 needed"
        elif math.hypot(*force) > c.max_push_force:
            problem = f"|force| = {math.hypot(*force):g} N > max_push_force = {c.max_push_force} N"
        elif math.hypot(*torque) > c.max_push_torque:
            problem = (f"|torque| = {math.hypot(*torque):g} N*m > max_push_torque = "
                       f"{c.max_push_torque} N*m")
        elif msg.duration > c.max_push_duration:
            problem = f"duration {msg.duration} s > max_push_duration = {c.max_push_duration} s"
        elif (ns - self.state_stamp_ns) * 1e-9 > c.max_push_ahead:
            problem = (f"header.stamp = {ns * 1e-9:.3f} s is more than max_push_ahead = "
                       f"{c.max_push_ahead} s after the simulation time "
                       f"{self.state_stamp_ns * 1e-9:.3f} s")
        elif len(self.pushes) >= c.max_pending_pushes:
            problem = f"{len(self.pushes)} pushes wait already (max_pending_pushes)"
        if problem is not None:
            self.counts["rejected_pushes"] += 1
            # One report per kind of bad push (the problem's first word) a second.
            self.throttled.error(f"push {problem.split(' ', 1)[0]}",
                                 f"rejected push: force {force} N, torque {torque} N*m, "
                                 f"duration {msg.duration} s: {problem}", 1.0)
            return
        self.pushes.append((ns, force, torque, msg.duration))
        self.pushes.sort(key=lambda p: p[0])

    def start_due_pushes(self) -> None:
        while self.pushes and self.pushes[0][0] <= self.state_stamp_ns:
            _, force, torque, duration = self.pushes.pop(0)
            self.sim.push(force, torque, duration)
            self.get_logger().info(f"push at t = {self.sim.data.time:.3f} s: force {force} N, "
                                   f"torque {torque} N*m for {duration} s")

    def reset_callback(self, request, response):
        self.sim.reset()
        self.sensors.reset()        # no acceleration across the reset, no older samples
        self.latest_cmd = None
        self.pushes.clear()             # scheduled in the run that ended
        self.publish_state()
        response.success = True
        response.message = "reset to the initial pose"
        return response

    # Publishing --------------------------------------------------------------------------
    def _publish_description(self) -> None:
        """Publish the URDF and the fixed frames once (transient local), and set up /tf.

        Both are generated from the compiled model (hexapod_sim.urdf), so what RViz and
        Foxglove show is what is simulated.
        """
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        model = self.sim.model
        self.tf_bodies = subtree_bodies(model)
        self.pub_description = self.create_publisher(String, topics.ROBOT_DESCRIPTION, latched)
        self.pub_description.publish(String(data=robot_urdf(model)))
        self.pub_tf_static = self.create_publisher(TFMessage, topics.TF_STATIC, latched)
        fixed = TFMessage()
        fixed.transforms = [_transform_msg(t) for t in fixed_transforms(model, self.tf_bodies)]
        start_ns = self.sim.stamp_ns
        for t in fixed.transforms:
            ns_to_stamp(start_ns, t.header.stamp)
        self.pub_tf_static.publish(fixed)
        self.pub_tf = self.create_publisher(TFMessage, topics.TF, 100)
        self.link_frames = LinkFrames(model, self.tf_bodies)
        self.msg_tf = TFMessage()
        # odom -> base_link is the odometry's (REP 105): the true pose here, else the
        # state estimator's (one publisher per frame).
        self.tf_body = self.cfg.state_source == "truth"
        self.msg_tf.transforms = []
        if self.tf_body:
            body = TransformStamped()
            body.header.frame_id, body.child_frame_id = "odom", "base_link"
            self.msg_tf.transforms.append(body)
        for parent, child in zip(self.link_frames.parents, self.link_frames.children):
            t = TransformStamped()
            t.header.frame_id, t.child_frame_id = parent, child
            self.msg_tf.transforms.append(t)

    def publish_tf(self, s, stamp) -> None:
        """Publish odom -> base_link and each moving link on its parent.

        odom -> base_link is the true body pose; not with the estimator as the state source.

        One message, built at start-up and refilled (frame names never change).
        """
        msg = self.msg_tf
        if self.tf_body:
            fill_body_transform(msg.transforms[0], stamp, s.p_WB, quat_wxyz_to_xyzw(s.quat_WB))
        pos, quat = self.link_frames.compute(self.sim.data)
        links = msg.transforms[1:] if self.tf_body else msg.transforms
        for t, (x, y, z), (qx, qy, qz, qw) in zip(links, pos.tolist(),
                                                  quat.tolist()):
            t.header.stamp = stamp
            tr, rot = t.transform.translation, t.transform.rotation
            tr.x, tr.y, tr.z = x, y, z
            rot.x, rot.y, rot.z, rot.w = qx, qy, qz, qw
        self.pub_tf.publish(msg)

    def publish_state(self) -> None:
        """Publish the current state on all topics.

        A lockstep re-send of a waiting state goes out on all of them again, for late
        subscribers.

        Order: what the loop's next node joins with the joint state first, then
        /joint_states (the trigger of the controller, the planner and the state estimator),
        then what no node of the loop waits for, so it is off the critical path. From the
        truth: the odometry, the pendulum and the planner's target, /joint_states, then the
        foot contacts (the planner's plan is needed one tick later) and /clock. From the
        estimator (no /odom here): the IMU and the foot contacts, which it joins, before
        /joint_states; the ground truth (evaluation only) after it.
        """
        s = self.sim.state()
        self.last_publish_wall = time.monotonic()
        ns = s.stamp_ns     # tick x period: exact however long the run (s.time drifts)
        self.state_stamp_ns = ns
        js = self.msg_joints
        ns_to_stamp(ns, js.header.stamp)
        stamp = js.header.stamp
        tick = s.tick
        r = self.sensors.read(s)
        im = self.msg_imu
        im.header.stamp = stamp
        w, f = im.angular_velocity, im.linear_acceleration
        w.x, w.y, w.z = r.gyro.tolist()
        f.x, f.y, f.z = r.accel.tolist()
        self.pub_imu.publish(im)
        from_truth = self.pub_odom is not None
        if from_truth:
            self.publish_truth(s, stamp, tick)
        else:
            self.publish_contacts(s, r, stamp, tick)
        if self.pub_pend is not None:
            pj = JointState()
            pj.header.stamp = stamp
            pj.name = ["pendulum"]
            pj.position = [s.pendulum_angle]
            pj.velocity = [s.pendulum_rate]
            self.pub_pend.publish(pj)
        if self.pub_target is not None:
            pt = PointStamped()
            pt.header.stamp = stamp
            pt.header.frame_id = "odom"
            pt.point.x, pt.point.y, pt.point.z = s.p_W_target.tolist()
            self.pub_target.publish(pt)
        js.position = r.q.tolist()
        js.velocity = r.qd.tolist()
        js.effort = r.tau.tolist()
        self.pub_joints.publish(js)
        if from_truth:
            self.publish_contacts(s, r, stamp, tick)
        else:
            self.publish_truth(s, stamp, tick)
        if tick % self.tf_div == 0:
            self.publish_tf(s, stamp)
        if self.pub_clock.get_subscription_count():     # nodes with use_sim_time, bags
            clock = Clock()
            clock.clock = stamp
            self.pub_clock.publish(clock)

    def publish_truth(self, s, stamp, tick: int) -> None:
        """Publish the ground truth odometry (and /odom from the truth), at its rate."""
        if tick % self.odom_div == 0:
            od = self.msg_odom
            od.header.stamp = stamp
            fill_odometry(od, s.p_WB, quat_wxyz_to_xyzw(s.quat_WB), s.v_B, s.w_B)
            self.pub_truth.publish(od)
            if self.pub_odom is not None:
                self.pub_odom.publish(od)

    def publish_contacts(self, s, r, stamp, tick: int) -> None:
        """Publish the foot switches (with the true contact points and forces), at their rate."""
        if tick % self.contacts_div == 0:
            fc = self.msg_contacts
            fc.header.stamp = stamp
            fc.in_contact = r.contact.tolist()
            for point, (x, y, z) in zip(fc.position, s.p_WF.tolist()):
                point.x, point.y, point.z = x, y, z
            for force, (x, y, z) in zip(fc.force, s.f_contact_W.tolist()):
                force.x, force.y, force.z = x, y, z
            self.pub_contacts.publish(fc)

    def late_rate(self) -> float:
        """Return the share of the last LATE_WINDOW s of ticks with a late or missing command."""
        now = time.monotonic()
        self.tick_history.append((now, self.counts["ticks"],
                                  self.counts["late"] + self.counts["missing"]))
        while len(self.tick_history) > 1 and now - self.tick_history[1][0] >= LATE_WINDOW:
            self.tick_history.popleft()
        _, ticks0, bad0 = self.tick_history[0]
        ticks = self.counts["ticks"] - ticks0
        return (self.counts["late"] + self.counts["missing"] - bad0) / ticks if ticks else 0.0

    def other_simulators(self) -> int:
        """How many other nodes of this node's name and namespace are on the domain.

        Another simulator would take the same torque commands and publish states of its own
        under the same topics: both robots fall. The graph is checked once a second.
        """
        me = (self.get_name(), self.get_namespace())
        return sum(1 for entry in self.get_node_names_and_namespaces() if entry == me) - 1

    def publish_diagnostics(self) -> None:
        others = self.other_simulators()
        if others > 0:
            self.throttled.error("second simulator",
                f"{others} other node(s) named {self.get_fully_qualified_name()} on this domain "
                f"(ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')}): a second simulator "
                "takes the same torques and publishes on the same topics; run it on another "
                "domain or namespace", 5.0)
        status = DiagnosticStatus()
        status.name = f"hexapod_sim: {self.get_fully_qualified_name()}"
        status.hardware_id = f"mujoco pid {os.getpid()}"      # tells two simulators apart
        status.level = DiagnosticStatus.WARN if self.watchdog_engaged else DiagnosticStatus.OK
        status.message = "watchdog engaged" if self.watchdog_engaged else "ok"
        if time.monotonic() - self.last_divergence_wall < DIVERGENCE_ERROR_TIME:
            status.level = DiagnosticStatus.ERROR
            status.message = "numerical divergence (tick undone, push cancelled)"
        late_rate = self.late_rate()
        if late_rate >= LATE_WARN:
            level = DiagnosticStatus.ERROR if late_rate >= LATE_ERROR else DiagnosticStatus.WARN
            if level > status.level:
                status.level = level
                status.message = (f"{100 * late_rate:.0f} % of the ticks of the last "
                                  f"{LATE_WINDOW:g} s had a late or missing command")
        if others > 0:
            status.level = DiagnosticStatus.ERROR
            status.message = "another simulator on this domain"
        values = dict(self.counts, sim_time=f"{self.sim.data.time:.3f}",
                      other_simulators=others, pid=os.getpid(),
                      late_or_missing_rate=f"{late_rate:.3f}",
                      pacing=self.cfg.pacing,
                      watchdog="engaged" if self.watchdog_engaged else "ok")
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        arr = DiagnosticArray()
        ns_to_stamp(self.state_stamp_ns, arr.header.stamp)
        arr.status = [status]
        self.pub_diag.publish(arr)

    def on_shutdown(self) -> None:
        if self.done and rclpy.ok():
            # Finished at max_sim_time: let reliable readers (recorder, scenario driver)
            # acknowledge the last states before the writers go away with them.
            for pub in self.state_publishers.values():
                pub.wait_for_all_acked(Duration(seconds=2.0))
        counts = ", ".join(f"{k}={v}" for k, v in self.counts.items())
        if self.sim.lost_commands:      # the injected link faults (SimConfig.command_*)
            counts += f", lost_commands={self.sim.lost_commands}"
        log_final(self, f"simulator stopped at t = {self.sim.data.time:.3f} s: {counts}")


def _transform_msg(t) -> TransformStamped:
    """Convert a hexapod_sim.urdf.Transform to a TransformStamped (no stamp)."""
    msg = TransformStamped()
    msg.header.frame_id, msg.child_frame_id = t.parent, t.child
    tr, rot = msg.transform.translation, msg.transform.rotation
    tr.x, tr.y, tr.z = t.translation
    rot.x, rot.y, rot.z, rot.w = t.rotation_xyzw
    return msg


def _desc(text: str):
    """Describe a parameter the simulator reads at start-up only."""
    from rcl_interfaces.msg import ParameterDescriptor
    return ParameterDescriptor(description=text + READ_ONLY, read_only=True)


def main(args: list[str] | None = None) -> None:
    run_node(SimulatorNode, "simulator", args)


if __name__ == "__main__":
    main()
