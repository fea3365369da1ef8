"""VMC controller node: ``ros2 run hexapod_vmc controller``.

Subscribes /clock, /joint_states, /odom and /hexapod/gait_command (in the onboard process
they come from its state estimator and gait planner instead, not over DDS;
nodes/onboard.py) and, for every state whose joint state and odometry (same header.stamp)
are in, runs one control tick (thesis ch. 3-5) with the gait command planned from the
previous state (plan latency, below): the stance controller (eq. 5.1, force distribution,
eq. 4.5) on the stance legs and the swing controller (eq. 5.2, eq. 4.1) on the swing legs,
with torque limits.
Publishes /hexapod/joint_torques (hexapod_msgs/JointTorques, stamp = the state's; its
optional ``name`` is left empty, the order is the fixed joint order) and
/hexapod/vmc_state (hexapod_msgs/VmcState: body wrench, per-leg forces, torques,
saturation and admissibility flags), every tick while it has subscribers (a bag
recorder, a plot; with none the message is not built).
The compiled kernels are loaded at start-up (``warm_up_kernels``), not in the first tick.

Parameters: every stance gain as ``stance.<name>``, swing gain as ``swing.<name>`` and
heading hold / path spring gain as ``hold.<name>`` (core.body_hold; units and ranges in
the descriptions and config/controller.yaml); they can be changed while running
(``ros2 param set /controller stance.k_z 1200.0``); out-of-range values are refused with
the reason. ``sync_tolerance`` [s]: 0 matches stamps exactly (lockstep); in
real-time mode a larger value lets the controller use slightly older odometry and plans
(in the onboard process, plans only: each state waits for its own estimate, which the
estimator hands on right after it). A state is answered once; only the same state coming
again (a lockstep re-send) is answered again, with the same torques.
Non-finite state messages are logged and skipped (no torque is sent; the simulator's
watchdog then holds the robot standing). Every stamp is checked against the simulation
clock (/clock, the time base: stamp_buffer.TimeBase): a message stamped more than 0.1 s
before or after it (0, an old run, the wall clock) is skipped with a warning and cannot
reset the controller; only the clock going back is a reset. More than one publisher of
the joint states (a second simulator) is logged at ERROR once every 5 s.

Plan latency: the torques for the state at t_k use the gait command planned from the
state at t_(k-1) (from t_k itself for the first state, and the first after a reset);
README, "Virtual model control, as built". When that plan never came but a later one did
(lost from a full queue), the newest plan up to t_k is used, with a warning.
"""

from __future__ import annotations

import math

from nav_msgs.msg import Odometry
import numpy as np
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.clock import Clock as TimerClock
from rclpy.clock import ClockType
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from hexapod_common.conversions import stamp_to_ns
from hexapod_common.robot_config import load_robot_config
from hexapod_common.ros import topics
from hexapod_common.ros.diagnostics import SkippedMessages
from hexapod_common.ros.node_main import (
    DEFAULT_SCHED_PRIORITY,
    ThrottledLogger,
    declare_sched_priority,
    run_node,
)
from hexapod_common.ros.params import READ_ONLY, declare_config, update_config
from hexapod_common.ros.qos import LOOP_PUBLISHER_DEPTH
from hexapod_common.ros.typestore import CdrDecoder
from hexapod_msgs.msg import GaitCommand, JointTorques, VmcState

from ..core.admissible_distribution import DistributionParams
from ..core.body_hold import HoldGains
from ..core.gain_scaling import GainScaling
from ..core.gait_planner import GaitPlan
from ..core.pendulum_balance import BalanceParams
from ..core.stance_controller import StanceGains
from ..core.swing_controller import SwingGains
from ..core.walking_controller import WalkingController, warm_up_kernels
from ..msg_conversions import (
    gait_command_problem,
    measurement_from_msgs,
    msg_to_plan,
    output_to_vmc_state,
)
from ..stamp_buffer import StampBuffer
from .stamp_gate import StampGate


def _finite_state(js: JointState, od: Odometry) -> bool:
    p, o = od.pose.pose.position, od.pose.pose.orientation
    t = od.twist.twist
    values = [*js.position, *js.velocity, p.z, o.x, o.y, o.z, o.w, t.linear.x, t.linear.y,
              t.linear.z, t.angular.x, t.angular.y, t.angular.z]
    return all(math.isfinite(v) for v in values)


class ControllerNode(Node):
    def __init__(self, state_in_process: bool = False) -> None:
        """Start the node; ``state_in_process``: its state comes from a node of this process.

        With it the node subscribes to none of /clock, /joint_states, /odom and
        /hexapod/gait_command: in nodes/onboard.py the state estimator hands it the messages
        it receives itself (``clock_callback``, ``joint_callback``) and each estimate it
        makes (``odometry_from_process``: the /odom message, as a subscription decodes it),
        and the gait planner each plan (``plan_from_process``: its stamp and the planner's
        GaitPlan, the object a GaitCommand decodes to, without the message in between).
        """
        super().__init__("controller")
        self.throttled = ThrottledLogger(self.get_logger())   # reports, once per key and period
        # First: a bad value stops the node at once.
        declare_sched_priority(self, DEFAULT_SCHED_PRIORITY["controller"])
        self.declare_parameter("robot_config", "", ParameterDescriptor(
            description="robot description YAML, or a robot shipped: hexapod, octopod, "
                        "round_hexapod "
                        "(empty: the built-in hexapod, config/robot.yaml)" + READ_ONLY,
            read_only=True))
        robot = load_robot_config(self.get_parameter("robot_config").value or None)
        self.stance_gains = declare_config(self, StanceGains, prefix="stance.")
        self.swing_gains = declare_config(self, SwingGains, prefix="swing.")
        self.hold_gains = declare_config(self, HoldGains, prefix="hold.")
        scaling = declare_config(self, GainScaling, prefix="scaling.", read_only=True)
        self.balance = declare_config(self, BalanceParams, prefix="balance.", read_only=True)
        self.distribution = declare_config(self, DistributionParams, prefix="distribution.",
                                           read_only=True)
        try:
            self.declare_parameter("sync_tolerance", 0.0, ParameterDescriptor(
                description="largest age difference of odometry (and of plans) accepted "
                            "for a state [s, range [0, 1]]; 0 = exact stamps (lockstep); in "
                            "the onboard process plans only (each state waits for its own "
                            "estimate)" + READ_ONLY,
                read_only=True, floating_point_range=[
                    FloatingPointRange(from_value=0.0, to_value=1.0, step=0.0)]))
        except (InvalidParameterValueException, InvalidParameterTypeException) as err:
            raise ValueError(f"parameter 'sync_tolerance': {err} (a number of seconds in "
                             "[0, 1])") from None
        self.tolerance_ns = int(self.get_parameter("sync_tolerance").value * 1e9)
        # The odometry accepted for a state: in this process's estimator graph the estimate
        # of each state follows it at once (nodes/onboard.py), so the state waits for its
        # own estimate; an older one would put the body feedback a tick behind.
        self.odom_tolerance_ns = 0 if state_in_process else self.tolerance_ns
        self.controller = WalkingController(robot, self.stance_gains, self.swing_gains,
                                            self.balance, self.distribution, self.hold_gains,
                                            scaling)
        warm_up_kernels(robot)
        self.robot = robot
        self.leg_names = list(robot.leg_names)
        self.joint_names = list(robot.joint_names)
        keep = max(100_000_000, self.tolerance_ns)       # 0.1 s, or the sync tolerance
        self.joints = StampBuffer(keep)
        self.odoms = StampBuffer(keep)
        self.gaits = StampBuffer(keep)
        self.pendulums = StampBuffer(keep)
        self.answered = StampBuffer(keep)       # stamps of the states answered
        # The simulation clock is the time base the stamps are checked against (TimeBase).
        self.gate = StampGate(self, keep)
        self.time_base = self.gate.time_base
        depth = LOOP_PUBLISHER_DEPTH
        self.pub_tau = self.create_publisher(JointTorques, topics.JOINT_TORQUES, depth)
        self.pub_state = self.create_publisher(VmcState, topics.VMC_STATE, depth)
        if state_in_process:
            # From the state estimator and the gait planner of this process
            # (nodes/onboard.py): /clock, /joint_states and /odom as a subscription's
            # messages, the plans as the planner made them (plan_from_process).
            self.odometry_from_process = self.odom_callback
        else:
            # Odometry and the gait command are nested messages: decoded by rosbags, faster
            # than rclpy's Python classes (typestore.CdrDecoder).
            decoder = CdrDecoder()
            self.create_subscription(Clock, topics.CLOCK, self.clock_callback, 10)
            self.create_subscription(JointState, topics.JOINT_STATES, self.joint_callback, 10)
            decoder.subscribe(self, Odometry, topics.ODOM, self.odom_callback, 10)
            decoder.subscribe(self, GaitCommand, topics.GAIT_COMMAND, self.gait_callback, 10)
        if self.balance.enabled:
            self.create_subscription(JointState, topics.PENDULUM, self.pendulum_callback, 10)
        self.add_on_set_parameters_callback(self.on_parameters)
        # Once a second (wall clock, also with use_sim_time): more than one publisher of
        # the joint states means a second simulator (or another node) on this namespace.
        self.create_timer(1.0, self.check_state_publishers,
                          clock=TimerClock(clock_type=ClockType.STEADY_TIME))
        self.ticks = 0
        self.plan_substitutes = 0
        self.skipped_states = 0
        # What it could not use, counted on /diagnostics (hexapod_common.ros.diagnostics).
        self.skipped = SkippedMessages(self, "hexapod_vmc", extra=lambda: {
            "ticks": self.ticks, "plans substituted": self.plan_substitutes,
            "older states skipped": self.skipped_states,
            "re-sent states answered": self.resent_answers})
        self.answered_ns = -1
        self.last_reply: JointTorques | None = None     # the torques sent for answered_ns
        self.resent_answers = 0
        self.get_logger().info("controller ready")

    def clock_callback(self, msg: Clock) -> None:
        """Take the simulation clock, the time base (TimeBase); on a reset start afresh."""
        back = self.time_base.update(stamp_to_ns(msg.clock))
        if back is None:
            return
        for table in (self.joints, self.odoms, self.gaits, self.pendulums, self.answered):
            table.reset()
        self.controller.reset()     # the set points of eq. 6.1 and the heading hold
        self.answered_ns = -1
        self.last_reply = None
        for ns, key, value in back:         # the new run's states that came before its clock
            self.take(key, ns, value)

    def admit(self, key: str, ns: int, value) -> bool:
        """Whether a message of ``key`` stamped ``ns`` belongs to this run (StampGate)."""
        return self.gate.admit(key, ns, value)

    def take(self, key: str, ns: int, value) -> None:
        """Store an admitted message and tick the state it completes."""
        if key == "gait command":
            self.gaits.put(ns, value)
            # The newest state waiting for a plan, if any: complete (its odometry is in)
            # and not answered yet. (A stray joint state, with no odometry of its stamp,
            # is never one.)
            ns = self.joints.newest         # the usual one: no scan of the buffer
            if ns <= self.answered_ns or ns not in self.odoms:
                waiting = [k for k in self.joints if k > self.answered_ns and k in self.odoms]
                if not waiting:
                    return
                ns = max(waiting)
        else:
            {"joint state": self.joints, "odometry": self.odoms,
             "pendulum": self.pendulums}[key].put(ns, value)
        # Only a state that comes again (a lockstep re-send) is answered again; its
        # odometry or a plan coming after the state was answered is not a request.
        self.try_tick(ns, resend=key == "joint state")

    def joint_callback(self, msg: JointState) -> None:
        ns = stamp_to_ns(msg.header.stamp)
        if self.admit("joint state", ns, msg):
            self.take("joint state", ns, msg)

    def odom_callback(self, msg: Odometry) -> None:
        ns = stamp_to_ns(msg.header.stamp)
        if self.admit("odometry", ns, msg):
            self.take("odometry", ns, msg)

    def gait_callback(self, msg: GaitCommand) -> None:
        # Checked and converted on arrival, while the controller waits for the next state.
        # A plan stamped outside the clock's window (an old one, 0, the wall clock) is
        # refused (admit), so it cannot reset the stored plans.
        problem = gait_command_problem(msg, len(self.leg_names))
        if problem is not None:
            # Counted and throttled per field (the problem's first word), so each kind is
            # reported.
            field = problem.split(" ", 1)[0]
            n = self.skipped.count(f"gait command {field}")
            self.throttled.warning(f"gait command {field}", f"gait command skipped: {problem} "
                                   f"({n} of this kind so far)", 1.0)
            return
        ns = stamp_to_ns(msg.header.stamp)
        plan = msg_to_plan(msg)
        if self.admit("gait command", ns, plan):
            self.take("gait command", ns, plan)

    def plan_from_process(self, ns: int, plan: GaitPlan) -> None:
        """Take a plan of the gait planner in this process: stamp [ns], its GaitPlan.

        The plan the planner made, as msg_to_plan would give it back from its GaitCommand
        (the same numbers: the message's fields are float64), without building, encoding,
        decoding and checking the message (nodes/onboard.py).
        """
        if self.admit("gait command", ns, plan):
            self.take("gait command", ns, plan)

    def pendulum_callback(self, msg: JointState) -> None:
        ns = stamp_to_ns(msg.header.stamp)
        if self.admit("pendulum", ns, msg):
            self.take("pendulum", ns, msg)

    def check_state_publishers(self) -> int:
        """Log an ERROR when the joint states have more than one publisher; return how many."""
        topic = self.resolve_topic_name(topics.JOINT_STATES)
        n = self.count_publishers(topic)
        if n > 1:
            self.throttled.error("several publishers",
                f"{n} publishers on {topic}: the states of several simulators (or of a "
                "simulator and another node) arrive mixed and these torques go to all of "
                "them; run each robot in its own namespace or ROS domain", 5.0)
        return n

    def plan_stamp(self, ns: int) -> int:
        """Return the stamp of the plan for the state at ``ns``.

        Stamp of the plan for the state at ``ns``: the previous answered state's (plan
        latency, module docstring), or ``ns`` when there is none (first state, after a
        reset). Answered states only: a stray joint state between two ticks is no plan's.
        """
        older = [k for k in self.answered if k < ns]
        return max(older) if older else ns

    def try_tick(self, ns: int, resend: bool = False) -> None:
        """Compute once the state of a stamp and its plan are in.

        A re-sent state (lockstep republish; ``resend``: the call is for its joint state)
        is answered again with the same torques: the earlier reply may have been lost.
        They are not computed again, because the controller is stateful (the heading
        hold's and eq. 6.1's set points): a second update with the same inputs would move
        those set points by a rounding error and make the walk differ from one without the
        re-send (at 1e-11 m after 3 s, seen as a netns and bag determinism flake). The
        state's odometry or a plan coming after it was answered sends nothing.
        """
        js = self.joints.get(ns)
        if js is None:
            return
        if ns == self.answered_ns and self.last_reply is not None:
            if not resend:
                return
            self.resent_answers += 1
            self.pub_tau.publish(self.last_reply)
            return
        if self.joints.newest > ns and any(k > ns and k in self.odoms for k in self.joints):
            # A newer state is complete already (realtime: the controller fell behind):
            # serve the newest; torques for this one would come too late anyway. (Never in
            # lockstep, where the next state waits for this one's torques.)
            self.skipped_states += 1
            return
        gait = self.gaits.latest_within(self.plan_stamp(ns), self.tolerance_ns)
        od = self.odoms.latest_within(ns, self.odom_tolerance_ns)
        if gait is None and od is not None and self.gaits.newest > self.plan_stamp(ns):
            # The previous state's plan never came, but a later one did (the planner sends
            # them in order: it was lost from a full queue): the newest plan up to this
            # state instead, so one lost message cannot stall the loop.
            gait = self.gaits.latest_within(ns, self.gaits.keep_ns)
            if gait is not None:
                self.plan_substitutes += 1
                self.throttled.warning(
                    "substitute", f"no plan for the state before t = {ns * 1e-9:.3f} s; used "
                    f"the newest one ({self.plan_substitutes} so far)", 2.0)
        if gait is None or od is None:
            return
        pendulum = (float("nan"), float("nan"))
        if self.balance.enabled:
            pm = self.pendulums.get(ns)
            if pm is None:
                return                      # wait for the pendulum state of this stamp
            pendulum = (pm.position[0], pm.velocity[0])
        if len(js.position) != len(self.joint_names) or len(js.velocity) != len(self.joint_names):
            self.skipped.count("joint state size")
            self.throttled.error(
                "joint state size", f"joint state with {len(js.position)} positions, expected "
                f"{len(self.joint_names)}; skipped", 1.0)
            return
        if not _finite_state(js, od):
            self.skipped.count("non-finite state")
            self.throttled.error(
                "state not finite", "non-finite joint state or odometry; no torques sent", 1.0)
            return
        meas = measurement_from_msgs(js, od, [False] * len(self.leg_names), pendulum)
        plan = gait
        out = self.controller.update(meas, plan)
        if not np.all(np.isfinite(out.torques)):
            self.throttled.error(
                "torques not finite", "non-finite torques computed; not sent", 1.0)
            return
        cmd = JointTorques()
        cmd.header.stamp = js.header.stamp
        cmd.effort = out.torques.tolist()
        self.pub_tau.publish(cmd)
        self.last_reply = cmd
        self.answered_ns = ns
        self.answered.put(ns, True)
        if self.pub_state.get_subscription_count():
            self.pub_state.publish(output_to_vmc_state(out, plan, js.header.stamp,
                                                       self.leg_names))
        self.ticks += 1
        if plan.fallen != (self.skipped.error is not None):
            self.skipped.set_error("the gait planner reports the robot down (GaitCommand."
                                   "fallen): walking commands are held until it stands"
                                   if plan.fallen else None)
        # Per-tick conditions, each reported at most once in 2 s (ThrottledLogger: a
        # throttled rclpy log call costs ~0.4 ms even when it logs nothing).
        if out.saturated.any():
            self.throttled.warning(
                "saturated", f"torque limit reached on {int(out.saturated.sum())} joints", 2.0)
        if not out.admissible:
            self.throttled.warning("admissible", "body wrench not admissible for the stance "
                                   f"legs (fallback={out.fallback})", 2.0)

    def on_parameters(self, params) -> SetParametersResult:
        try:
            stance = update_config(self.stance_gains, params, prefix="stance.")
            swing = update_config(self.swing_gains, params, prefix="swing.")
            hold = update_config(self.hold_gains, params, prefix="hold.")
        except ValueError as err:
            return SetParametersResult(successful=False, reason=str(err))
        if stance is not None or swing is not None or hold is not None:
            self.stance_gains = stance or self.stance_gains
            self.swing_gains = swing or self.swing_gains
            self.hold_gains = hold or self.hold_gains
            self.controller.set_gains(self.stance_gains, self.swing_gains, self.hold_gains)
            self.get_logger().info("gains updated")
        return SetParametersResult(successful=True)


def main(args: list[str] | None = None) -> None:
    run_node(ControllerNode, "controller", args)


if __name__ == "__main__":
    main()
