"""Gait planner node: ``ros2 run hexapod_vmc gait_planner``.

Subscribes:
  /hexapod/walk_command   hexapod_msgs/WalkCommand   speed, heading, turn rate; a
                          non-empty ``gait`` switches the gait (the ``gait`` parameter's
                          names; an unknown one is refused with a warning, the walk goes on)
  /cmd_vel                geometry_msgs/Twist        mapped to the same three inputs:
                          speed = |(linear.x, linear.y)|, heading = atan2(linear.y,
                          linear.x), turn_rate = angular.z (teleop tools work)
  /joint_states, /hexapod/foot_contacts (same stamp)   the robot state
  /odom                   nav_msgs/Odometry          the body pose of the same stamp, with
                          ground_following (the support plane) or tracking
  /hexapod/target         geometry_msgs/PointStamped the target, with tracking
  /hexapod/body_pose      hexapod_msgs/BodyPose      a body pose (height, roll, pitch, yaw
                          offsets; core/body_pose.py), stamped like a WalkCommand; one
                          beyond the pose.* limits or the legs' reach is limited with a
                          warning (counted: "poses limited"), a non-finite one refused
  /clock                  rosgraph_msgs/Clock        the time base the stamps are checked
                          against (stamp_buffer.TimeBase): a state stamped more than
                          0.05 s before or 0.1 s after it is skipped with a warning; only
                          the clock going back resets the planner
Services:
  /hexapod/stand          std_srvs/Trigger           stand up (core/posture.py): the feet
                          down at their places, then the body up on the height spring
  /hexapod/set_leg_service hexapod_msgs/SetLegService a leg out of service or back in
                          (core/gait_engine.py); refused with the reason (an unknown
                          leg, ...) and counted ("leg requests refused")
  /hexapod/sit            std_srvs/Trigger           sit down once standing still (a walk
                          is stopped first), then relax the legs; a request the posture
                          does not allow (stand while standing, ...) fails with the
                          reason and is counted ("posture requests refused")
Publishes:
  /hexapod/gait_command   hexapod_msgs/GaitCommand   one per state, same stamp; a planner
                          that has fallen behind (realtime, BEHIND newer states complete)
                          plans the newest and skips the older ones (counted on
                          /diagnostics, "older states skipped")

Command timing: a WalkCommand with a non-zero header.stamp takes effect at that
simulation time (commands may be sent ahead; scenario playback uses this to be
deterministic); a zero stamp, and every /cmd_vel, takes effect at the next state. A stamp
already past takes effect at the next state, with a warning; one more than
``schedule.max_ahead`` beyond the newest state (e.g. a wall-clock stamp) is refused with a
warning, as is a command beyond ``schedule.max_queued`` waiting ones; a simulator reset
drops the waiting commands of the old run.
Commands are limited to the command envelope (GaitPlanner.limit_command: an ellipse of
``max_speed`` forward and ``max_speed_sideways`` sideways, shrinking with the turn rate,
measured by bench/command_envelope.py; a warning says so); a non-finite command
is rejected with a warning; with no command for ``command_timeout`` the robot stops and
stands. Every GaitParams field is a parameter (``ros2 param set`` works; out-of-range
values are refused with the reason).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
import math

from geometry_msgs.msg import PointStamped, Twist
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from hexapod_common.conversions import stamp_to_ns
from hexapod_common.params import param
from hexapod_common.robot_config import load_robot_config
from hexapod_common.ros import topics
from hexapod_common.ros.diagnostics import SkippedMessages
from hexapod_common.ros.node_main import (
    DEFAULT_SCHED_PRIORITY,
    ThrottledLogger,
    declare_sched_priority,
    run_node,
    uses_events_executor,
)
from hexapod_common.ros.params import READ_ONLY, declare_config, update_config
from hexapod_common.ros.qos import LOOP_PUBLISHER_DEPTH
from hexapod_common.ros.typestore import CdrDecoder
from hexapod_msgs.msg import BodyPose as BodyPoseMsg
from hexapod_msgs.msg import FootContacts, GaitCommand, WalkCommand
from hexapod_msgs.srv import SetLegService

from ..core.body_pose import POSE_FIELDS, BodyPose, PoseParams
from ..core.fall_detector import FallParams
from ..core.gait_planner import GaitParams, GaitPlanner, TrackingParams, plans_from_body_state
from ..core.measurement import measurement_from_state
from ..core.posture import Posture, PostureParams
from ..core.walking_controller import warm_up_kernels
from ..msg_conversions import measurement_from_msgs, plan_to_msg
from ..stamp_buffer import StampBuffer
from .stamp_gate import StampGate


@dataclass(frozen=True)
class ScheduleParams:
    """How far ahead walk commands may be scheduled (read at start-up)."""

    max_ahead: float = param(60.0, "s", 0.01, 3600.0,
                             doc="a command stamped further ahead of the newest state is "
                                 "refused (a wall-clock stamp, say)")
    max_queued: int = param(10000, "-", 1, 1000000,
                            doc="most commands waiting for their time; more are refused "
                                "(also the depth of the walk command and body pose "
                                "subscriptions)")


#: Realtime: with this many newer complete states waiting, the oldest is not planned (the
#: planner fell behind; its plan would come too late). In lockstep at most two states wait
#: (the simulator publishes the next state only after the torques that need this plan).
BEHIND = 2


class GaitPlannerNode(Node):
    def __init__(self, state_in_process: bool = False, **kwargs) -> None:
        """Start the node; ``state_in_process``: its state comes from a node of this process.

        With it the node subscribes to none of /clock, /joint_states, /hexapod/foot_contacts
        and /odom: the state estimator of nodes/onboard.py hands it the messages it receives
        itself (``clock_callback``, ``joint_callback``, ``contacts_callback``) once it has
        used them, and each estimate (``odometry_from_process``: the /odom message, as a
        subscription decodes it); and it hands each plan to ``plan_listeners`` (the
        controller there: its stamp [ns] and the GaitPlan), publishing it as a GaitCommand
        only while /hexapod/gait_command has a subscriber. ``kwargs``: rclpy Node options
        (tests').
        """
        super().__init__("gait_planner", **kwargs)
        self.throttled = ThrottledLogger(self.get_logger())   # reports, once per key and period
        # First: a bad value stops the node at once.
        declare_sched_priority(self, DEFAULT_SCHED_PRIORITY["gait_planner"])
        self.declare_parameter("robot_config", "", ParameterDescriptor(
            description="robot description YAML, or a robot shipped: hexapod, octopod, "
                        "round_hexapod "
                        "(empty: the built-in hexapod, config/robot.yaml)" + READ_ONLY,
            read_only=True))
        robot = load_robot_config(self.get_parameter("robot_config").value or None)
        params = declare_config(self, GaitParams)
        tracking = declare_config(self, TrackingParams, prefix="tracking.")
        self.schedule = declare_config(self, ScheduleParams, prefix="schedule.", read_only=True)
        falls = declare_config(self, FallParams, prefix="fall.", read_only=True)
        pose = declare_config(self, PoseParams, prefix="pose.")
        posture = declare_config(self, PostureParams, prefix="posture.")
        self.planner = GaitPlanner(robot, params, tracking, falls, pose, posture)
        # The planner's compiled kernels loaded now, not in the first tick.
        warm_up_kernels(robot, controller=False)
        self.leg_names = list(robot.leg_names)
        self.pub = self.create_publisher(GaitCommand, topics.GAIT_COMMAND,
                                         LOOP_PUBLISHER_DEPTH)
        # Functions of each plan (stamp [ns], GaitPlan) in this process (nodes/onboard.py).
        self.plan_listeners: list = []
        self.state_in_process = state_in_process
        if not state_in_process:
            self.create_subscription(JointState, topics.JOINT_STATES, self.joint_callback, 10)
            # FootContacts is a nested message: decoded by rosbags, faster than rclpy's
            # classes.
            CdrDecoder().subscribe(self, FootContacts, topics.FOOT_CONTACTS,
                                   self.contacts_callback, 10)
        # As deep as the schedule: scheduled commands come in bursts faster than they are
        # taken (a scenario's timeline, acknowledged by DDS as they arrive; with a depth of
        # 1000, 250 of the 6100 of fig6_7's were lost, 2026-12-25).
        depth = self.schedule.max_queued
        self.walk_sub = self.create_subscription(WalkCommand, topics.WALK_COMMAND,
                                                 self.walk_callback, depth)
        self.twist_sub = self.create_subscription(Twist, topics.CMD_VEL, self.twist_callback, 10)
        self.pose_sub = self.create_subscription(BodyPoseMsg, topics.BODY_POSE,
                                                 self.pose_callback, depth)
        self.create_service(Trigger, topics.STAND, self.stand_callback)
        self.create_service(Trigger, topics.SIT, self.sit_callback)
        self.create_service(SetLegService, topics.SET_LEG_SERVICE, self.leg_service_callback)
        self.add_on_set_parameters_callback(self.on_parameters)
        self.odoms = StampBuffer(50_000_000)
        self.targets = StampBuffer(50_000_000)
        self.odom_sub = None
        self.target_sub = None
        self.subscribe_inputs()
        self.contacts = StampBuffer(50_000_000)
        # States waiting for their foot contacts (the simulator may be one tick ahead:
        # the controller needs this tick's plan only for the next state).
        self.pending = StampBuffer(50_000_000)
        # The simulation clock is the time base the stamps are checked against (TimeBase).
        self.gate = StampGate(self, 50_000_000)
        self.time_base = self.gate.time_base
        # What it could not use, counted on /diagnostics (hexapod_common.ros.diagnostics).
        self.limited = 0
        self.skipped_states = 0
        self.no_body_state = 0      # states left out: their /odom never came (_retry_pending)
        self.skipped = SkippedMessages(self, "hexapod_vmc", extra=lambda: {
            "commands limited": self.limited, "older states skipped": self.skipped_states,
            "states without a body state skipped": self.no_body_state,
            "falls": self.planner.falls.falls,
            "poses limited": self.planner.poses_limited,
            "re-stances": self.planner.restances,
            "posture": self.posture_name(),
            "posture requests refused": self.planner.posture.refused,
            "legs out of service": ", ".join(
                n for n, s in zip(self.leg_names, self.planner.in_service) if not s) or "none",
            "leg requests refused": self.planner.leg_requests_refused,
            "walking commands held while down": self.planner.commands_held})
        if not state_in_process:
            self.create_subscription(Clock, topics.CLOCK, self.clock_callback, 10)
        # (stamp_ns, seq, command, gait) of a walk command; (stamp_ns, seq, None, BodyPose)
        # of a body pose.
        self.queue: list[tuple] = []
        self.seq = 0
        self.last_ns = -1
        # When the walk command in force was given [ns]: its stamp, or the state it was
        # applied at (stamp 0, or late); 0 before any (the plan's command.header.stamp).
        self.command_ns = 0
        self.last_msg: GaitCommand | None = None
        self.last_plan: tuple | None = None     # (GaitPlan, command) of the last state planned
        self.get_logger().info("gait planner ready")

    def odometry_from_process(self, msg) -> None:
        """Take an estimate of the state estimator in this process (nodes/onboard.py).

        Kept only when the plan needs the body state (``needs_odometry``).
        """
        if self.needs_odometry():
            self.odom_callback(msg)

    # Commands ---------------------------------------------------------------------------
    def enqueue(self, stamp_ns: int, speed: float, heading: float, turn: float, src: str,
                gait: str = ""):
        try:
            if gait:
                self.planner.gait(gait)     # an unknown gait is refused here, by name
            limited = self.planner.limit_command(speed, heading, turn)
        except ValueError as err:
            self.skipped.count(f"{src} value")
            self.throttled.warning(
                "command value", f"rejected {src}: {err}", 1.0)
            return
        if (abs(limited[0] - abs(speed)) > 1e-12
                or abs(limited[2] - turn) > 1e-12):
            p = self.planner.params
            self.limited += 1
            self.throttled.warning("command limited",
                f"{src} limited to speed {limited[0]:.3f} m/s, turn rate {limited[2]:.3f} "
                f"rad/s (the command envelope at heading {limited[1]:.3f} rad: max_speed "
                f"{p.max_speed}, max_speed_sideways {p.max_speed_sideways}, "
                f"turn_speed_reduction {p.turn_speed_reduction}, max_turn_rate "
                f"{p.max_turn_rate})", 2.0)
        self.schedule_item(stamp_ns, src, (speed, heading, turn), gait)

    def schedule_item(self, stamp_ns: int, src: str, command, payload) -> None:
        """Queue a walk command (command, gait) or a body pose (None, BodyPose) for its stamp."""
        newest = max(self.last_ns, self.pending.newest)
        if stamp_ns > 0 and newest >= 0:
            if stamp_ns <= self.last_ns:
                # Its state is planned already: it takes effect at the next one (after the
                # commands applied so far, before those scheduled later).
                if self.last_ns - stamp_ns > 100_000_000:
                    self.throttled.warning("command stamp past",
                        f"{src} stamped {stamp_ns * 1e-9:.3f} s, "
                        f"{(self.last_ns - stamp_ns) * 1e-9:.3f} s before the last planned "
                        f"state: applied at the next state", 2.0)
                stamp_ns = self.last_ns + 1
            elif stamp_ns - newest > self.schedule.max_ahead * 1e9:
                self.skipped.count(f"{src} stamp")
                self.throttled.warning("command stamp ahead",
                    f"rejected {src}: header.stamp = {stamp_ns * 1e-9:.3f} s is more than "
                    f"schedule.max_ahead = {self.schedule.max_ahead} s after the newest state "
                    f"({newest * 1e-9:.3f} s); stamp with simulation time, or 0 for now", 2.0)
                return
        if len(self.queue) >= self.schedule.max_queued:
            self.skipped.count(f"{src} queue full")
            self.throttled.warning(
                "command queue full", f"rejected {src}: {len(self.queue)} commands wait already "
                f"(schedule.max_queued)", 2.0)
            return
        self.seq += 1
        bisect.insort(self.queue, (stamp_ns, self.seq, command, payload))

    def pose_callback(self, msg: BodyPoseMsg) -> None:
        pose = BodyPose(*(getattr(msg, k) for k in POSE_FIELDS))
        for name, v in zip(POSE_FIELDS, pose):
            if not math.isfinite(v):
                self.skipped.count("body pose value")
                self.throttled.warning("body pose value",
                    f"rejected body pose: {name} = {v!r} is not finite", 1.0)
                return
        self.schedule_item(stamp_to_ns(msg.header.stamp), "body pose", None, pose)

    def walk_callback(self, msg: WalkCommand) -> None:
        self.enqueue(stamp_to_ns(msg.header.stamp), msg.speed, msg.heading, msg.turn_rate,
                     "walk command", msg.gait)

    def twist_callback(self, msg: Twist) -> None:
        # Every field checked, also the ones a walking robot does not use (linear.z,
        # angular.x / y): a non-finite one marks the whole message malformed.
        for part in ("linear", "angular"):
            vec = getattr(msg, part)
            for axis in ("x", "y", "z"):
                if not math.isfinite(getattr(vec, axis)):
                    self.skipped.count("/cmd_vel value")
                    self.throttled.warning("cmd_vel value",
                        f"rejected /cmd_vel: {part}.{axis} = {getattr(vec, axis)!r} is not "
                        "finite", 1.0)
                    return
        vx, vy = msg.linear.x, msg.linear.y
        self.enqueue(0, math.hypot(vx, vy), math.atan2(vy, vx), msg.angular.z, "/cmd_vel")

    def drain_commands(self) -> None:
        """Take every command already received before planning a tick.

        The SingleThreadedExecutor (HEXAPOD_EXECUTOR=single) hands out one message per
        subscription per wait, so a burst of scheduled commands would otherwise trickle
        in one per tick, after the states they were meant for. (Uses the executor's own
        take call on the subscription handle.) The default EventsExecutor needs none of
        this.
        """
        if uses_events_executor():
            return          # it delivers every message in arrival order already
        for sub, callback in ((self.walk_sub, self.walk_callback),
                              (self.twist_sub, self.twist_callback),
                              (self.pose_sub, self.pose_callback)):
            while True:
                with sub.handle:
                    taken = sub.handle.take_message(sub.msg_type, sub.raw)
                if taken is None:
                    break
                callback(taken[0])

    def apply_commands(self, now_ns: int) -> None:
        while self.queue and self.queue[0][0] <= now_ns:
            stamp, _, cmd, payload = self.queue.pop(0)
            if cmd is None:
                self.apply_pose(payload)        # a body pose
                continue
            gait = payload
            self.command_ns = stamp if stamp > 0 else now_ns
            if gait:
                self.planner.set_gait(gait)
            self.planner.set_command(*cmd, self.command_ns * 1e-9)

    def posture_name(self) -> str:
        state = self.planner.posture.state
        return "unknown (no state yet)" if state is None else Posture(state).name.lower()

    def _posture_request(self, what: str, response):
        t = max(self.last_ns, 0) * 1e-9
        before = self.posture_name()
        why = self.planner.stand(t) if what == "stand" else self.planner.sit()
        return self._answer(response, f"{what} refused", what, why,
                            f"{what}: from {before} at t = {t:.3f} s"
                            + (" (once standing still)" if what == "sit" else ""))

    def _answer(self, response, key: str, what: str, why: str, done: str):
        """Fill a service response: refused with ``why`` (warned under ``key``), or ``done``."""
        response.success = not why
        if why:
            response.message = f"{what} refused: {why}"
            self.throttled.warning(key, response.message, 1.0)
        else:
            response.message = done
            self.get_logger().info(done)
        return response

    def leg_service_callback(self, request, response):
        t = max(self.last_ns, 0) * 1e-9
        why = self.planner.set_leg_service(request.leg, request.in_service, t)
        what = f"leg {request.leg!r} {'in' if request.in_service else 'out of'} service"
        return self._answer(response, "leg request refused", what, why,
                            f"{what} from t = {t:.3f} s")

    def stand_callback(self, request, response):
        return self._posture_request("stand", response)

    def sit_callback(self, request, response):
        return self._posture_request("sit", response)

    def apply_pose(self, pose: BodyPose) -> None:
        limited, why = self.planner.set_pose(pose)
        if why:
            self.throttled.warning("body pose limited",
                f"body pose limited to height {limited.height:+.4f} m, roll "
                f"{limited.roll:+.4f}, pitch {limited.pitch:+.4f}, yaw {limited.yaw:+.4f} rad: "
                f"{why}", 2.0)

    # State ------------------------------------------------------------------------------
    def needs_odometry(self) -> bool:
        """Whether a state is planned only with the /odom of its stamp (plans_from_body_state)."""
        return plans_from_body_state(self.planner.params, self.planner.tracking.enabled)

    def subscribe_inputs(self) -> None:
        """Subscribe /odom and /hexapod/target once the parameters need them."""
        if self.odom_sub is None and self.needs_odometry() and not self.state_in_process:
            self.odom_sub = self.create_subscription(Odometry, topics.ODOM,
                                                     self.odom_callback, 10)
        if self.target_sub is None and self.planner.tracking.enabled:
            self.target_sub = self.create_subscription(PointStamped, topics.TARGET,
                                                       self.target_callback, 10)

    def _complete(self, ns: int) -> bool:
        if ns not in self.contacts:
            return False
        if self.needs_odometry() and ns not in self.odoms:
            return False
        if not self.planner.tracking.enabled:
            return True
        if not self.targets and self.count_publishers(topics.TARGET) == 0:
            return True                 # nothing publishes a target: plan without tracking
        return ns in self.targets

    def _retry_pending(self) -> None:
        """Plan the waiting states in stamp order.

        Plan the waiting states in stamp order: each once its inputs are in, or, when a newer foot-
        contact message has come (its own was skipped: a decimated topic), with the newest older
        contacts. Deterministic in lockstep, where every state has its contacts and each topic
        arrives in order.
        """
        while self.pending:
            ns = min(self.pending)
            if len(self.pending) > BEHIND and self._complete(ns) and sum(
                    1 for k in self.pending if k > ns and self._complete(k)) >= BEHIND:
                # BEHIND newer states are complete: the planner has fallen behind (realtime,
                # a busy machine); plan the newest instead of this one, whose plan would come
                # too late. Never in lockstep, where at most two states wait.
                self.pending.pop(ns)
                self.skipped_states += 1
                continue
            if self._complete(ns):
                contact = self.contacts[ns]
            elif self.needs_odometry() and ns not in self.odoms:
                if any(k > ns and self._complete(k) for k in self.pending):
                    # Its body state never came (the estimator had no estimate of it) and a
                    # newer state is complete: left out. Planned from no pose it would
                    # measure the body at zero height, level, at rest (a support plane
                    # 0.15 m too low, taken whole as the first fit at start-up: the body
                    # pulled down toward the floor). Never in lockstep, where each state's
                    # body state comes before the next state.
                    self.pending.pop(ns)
                    self.no_body_state += 1
                    continue
                return
            elif any(k > ns and k in self.contacts for k in self.pending):
                # A later state has its contacts, so this one's were skipped (a decimated
                # topic): the newest older ones. (A stray contact message, of no state,
                # proves nothing and is not used for it.)
                older = [k for k in self.contacts if k < ns]
                if not older:
                    self.pending.pop(ns)
                    continue
                contact = self.contacts[max(older)]
            else:
                return
            self.plan(self.pending.pop(ns), contact)

    def clock_callback(self, msg: Clock) -> None:
        """Take the simulation clock, the time base (TimeBase); on a reset start afresh."""
        back = self.time_base.update(stamp_to_ns(msg.clock))
        if back is None:
            return
        for table in (self.pending, self.contacts, self.odoms, self.targets):
            table.reset()
        self.reset_planner(self.time_base.now_ns)
        for ns, key, value in back:         # the new run's states that came before its clock
            self.take(key, ns, value)

    def reset_planner(self, ns: int) -> None:
        """Start the stateful planner afresh at ``ns`` (the simulation was reset)."""
        self.planner.reset(ns * 1e-9)
        # Commands scheduled for the old run's future; the ones to apply now stay.
        self.queue = [c for c in self.queue if c[0] == 0]
        self.last_ns = -1
        self.command_ns = 0

    def admit(self, key: str, ns: int, value) -> bool:
        """Whether a message of ``key`` stamped ``ns`` belongs to this run (StampGate)."""
        return self.gate.admit(key, ns, value)

    def take(self, key: str, ns: int, value) -> None:
        """Store an admitted message and plan the states it completes."""
        if key == "joint state":
            self.store_state(ns, value)
        else:
            {"foot contacts": self.contacts, "odometry": self.odoms,
             "target": self.targets}[key].put(ns, value)
        self._retry_pending()

    def contacts_callback(self, msg: FootContacts) -> None:
        ns = stamp_to_ns(msg.header.stamp)
        contact = list(msg.in_contact)
        if len(contact) != len(self.leg_names):
            self.skipped.count("foot contacts size")
            self.throttled.error(
                "contacts size", f"foot contacts with {len(contact)} legs, expected "
                f"{len(self.leg_names)}; skipped", 1.0)
            return
        if self.admit("foot contacts", ns, contact):
            self.take("foot contacts", ns, contact)

    def odom_callback(self, msg: Odometry) -> None:
        ns = stamp_to_ns(msg.header.stamp)
        if self.admit("odometry", ns, msg):
            self.take("odometry", ns, msg)

    def target_callback(self, msg: PointStamped) -> None:
        ns = stamp_to_ns(msg.header.stamp)
        if self.admit("target", ns, msg):
            self.take("target", ns, msg)

    def joint_callback(self, msg: JointState) -> None:
        ns = stamp_to_ns(msg.header.stamp)
        if self.admit("joint state", ns, msg):
            self.take("joint state", ns, msg)

    def store_state(self, ns: int, msg: JointState) -> None:
        """Keep a state until its foot contacts are in."""
        if self.time_base.now_ns < 0 and (self.pending.went_back(ns) or self.before_window(ns)):
            # Time went back beyond the window (a reset): inputs stamped after it are from
            # the old run. An older stamp within it (late or stray) changes nothing.
            # (Without a clock only: with one, only the clock resets.)
            for table in (self.contacts, self.odoms, self.targets):
                table.drop_newer(ns)
        self.pending.put(ns, msg)

    def before_window(self, ns: int) -> bool:
        """Whether ``ns`` lies further back than the window before the last planned state.

        Such a stamp is a reset (time went back); a smaller step back is a late or stray
        message.
        """
        return ns < self.last_ns - self.pending.keep_ns

    def plan(self, js: JointState, contact: list[bool]) -> None:
        ns = stamp_to_ns(js.header.stamp)
        if ns == self.last_ns and self.last_plan is not None:
            # A re-sent state: the planner is stateful, so send the same plan again.
            self.send(ns, js.header.stamp, *self.last_plan)
            return
        # Checked first: a state that cannot be planned (a malformed message) neither
        # resets the planner nor moves its time.
        n = 3 * len(self.leg_names)
        if (len(js.position) != n or len(js.velocity) != n
                or len(contact) != len(self.leg_names)):
            self.skipped.count("joint state size")
            self.throttled.error(
                "joint state size", f"state with {len(js.position)} joint positions / "
                f"{len(js.velocity)} velocities / {len(contact)} contacts "
                f"does not match the robot ({n} joints, "
                f"{len(self.leg_names)} legs); skipped", 1.0)
            return
        if not all(math.isfinite(v) for v in (*js.position, *js.velocity)):
            self.skipped.count("non-finite joint state")
            self.throttled.error(
                "joint state not finite", "non-finite joint state; skipped", 1.0)
            return
        if ns < self.last_ns:
            if self.time_base.now_ns >= 0 or not self.before_window(ns):
                # Late or stray, within the window: planning it would take the stateful
                # planner back in time.
                self.skipped.count("joint state late")
                self.throttled.warning(
                    "joint state late", f"joint state stamped {ns * 1e-9:.6f} s, before the "
                    f"last planned one ({self.last_ns * 1e-9:.6f} s): "
                    "skipped", 2.0)
                return
            self.reset_planner(ns)          # the simulation was reset (no clock: by the stamp)
        self.last_ns = ns
        # The planner uses joint angles, foot switches and time; ground following also the
        # body pose (the support plane), tracking the body pose and the target.
        od, tg = self.odoms.get(ns), self.targets.get(ns)
        if od is not None and self.needs_odometry():
            target = ((tg.point.x, tg.point.y) if self.planner.tracking.enabled
                      and tg is not None else (math.nan, math.nan))
            meas = measurement_from_msgs(js, od, contact, target_xy=target)
        else:
            meas = measurement_from_state(ns * 1e-9, js.position, js.velocity, 0.0,
                                          (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0),
                                          (0.0, 0.0, 0.0), contact)
        self.drain_commands()
        if ns == 0:
            self.get_logger().info(f"first state: {len(self.queue)} scheduled commands queued")
        self.apply_commands(ns)
        plan = self.planner.update(meas)
        if plan.fallen != (self.skipped.error is not None):
            self.report_fall(plan)
        self.last_plan = (plan, self.planner.command, self.command_ns)
        self.send(ns, js.header.stamp, *self.last_plan)

    def report_fall(self, plan) -> None:
        """Say at ERROR that the robot is down (fall_detector), or that it stands again."""
        falls = self.planner.falls
        if plan.fallen:
            text = (f"the robot has fallen at t = {plan.time:.3f} s ({falls.why}): walking "
                    "commands are held until it stands again")
            self.get_logger().error(text)
        else:
            text = None
            self.get_logger().info(f"the robot stands again at t = {plan.time:.3f} s: walking "
                                   "commands are executed")
        self.skipped.set_error(text)

    def send(self, ns: int, stamp, plan, command, command_ns: int) -> None:
        """Hand a plan to the listeners in this process, and publish it.

        With listeners (nodes/onboard.py) the GaitCommand is built and published only while
        /hexapod/gait_command has a subscriber (a bag, a tool): the controller there takes
        the plan itself.
        """
        for listener in self.plan_listeners:
            listener(ns, plan)
        if self.plan_listeners and not self.pub.get_subscription_count():
            return
        self.last_msg = plan_to_msg(plan, stamp, self.leg_names, command,
                                    self.last_msg, command_ns)     # refilled, not rebuilt
        self.pub.publish(self.last_msg)

    def on_parameters(self, params) -> SetParametersResult:
        try:
            new = update_config(self.planner.params, params)
            tracking = update_config(self.planner.tracking, params, prefix="tracking.")
            pose = update_config(self.planner.poser.params, params, prefix="pose.")
            posture = update_config(self.planner.posture.params, params, prefix="posture.")
        except ValueError as err:
            return SetParametersResult(successful=False, reason=str(err))
        if new is not None:
            self.planner.set_params(new)
        if tracking is not None:
            self.planner.tracking = tracking      # switched on or off while running
        if pose is not None:
            self.planner.poser.set_params(pose)     # the commanded pose is not re-limited
        if posture is not None:
            self.planner.posture.set_params(posture)
        self.subscribe_inputs()
        return SetParametersResult(successful=True)


def main(args: list[str] | None = None) -> None:
    run_node(GaitPlannerNode, "gait_planner", args)


if __name__ == "__main__":
    main()
