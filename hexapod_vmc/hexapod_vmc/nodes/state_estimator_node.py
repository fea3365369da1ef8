"""State estimator node: ``ros2 run hexapod_vmc state_estimator``.

The body state from what a physical robot senses (core.state_estimator, a complementary
filter; README, "the body state from onboard sensors"), for the controller and the planner
in place of the simulator's ground truth.

Subscribes (one state = the three of one header.stamp):
  /joint_states            sensor_msgs/JointState       joint encoders (positions, rates)
  /hexapod/foot_contacts   hexapod_msgs/FootContacts    foot switches (in_contact only)
  /imu                     sensor_msgs/Imu              angular_velocity, linear_acceleration
                                                        (specific force) in base_link
  /clock                   rosgraph_msgs/Clock          the time base the stamps are checked
                                                        against; the clock going back (a
                                                        simulator reset) starts it afresh
Publishes:
  /odom                    nav_msgs/Odometry            one per state, same stamp: pose in
                                                        "odom" (x, y integrated; z the height
                                                        above the stance feet's ground, as the
                                                        controller takes it), twist in
                                                        "base_link" (REP 105)
  /tf                      tf2_msgs/TFMessage           odom -> base_link, the same pose, at
                                                        tf_rate_hz (the simulator then leaves
                                                        it out of its /tf)

Run the simulator with ``state_source:=estimator`` so this node is the only /odom
publisher. Parameters: ``estimator.<gain>`` (EstimatorParams, read only), ``tf_rate_hz``
(EstimatorNodeParams), ``robot_config``,
``sched_priority`` (SCHED_FIFO where permitted, as the controller: it is on the loop's
critical path).
The estimator's compiled kernels are loaded at start-up (``warm_up_estimator``), not in
the first estimate (0.43 s in a fresh process, inside the loop). It starts level at
(0, 0) at the robot's nominal height (config/robot.yaml) until a foot switch reads
contact; so does a reset. A state message of the wrong size or with
non-finite values is logged, counted on /diagnostics and skipped: no /odom for that stamp
(the controller then sends no torques and the simulator's watchdog holds the robot).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
import numpy as np
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from tf2_msgs.msg import TFMessage

from hexapod_common.conversions import ns_to_stamp, quat_xyzw_from_rotation, stamp_to_ns
from hexapod_common.params import param
from hexapod_common.robot_config import load_robot_config
from hexapod_common.ros import topics
from hexapod_common.ros.diagnostics import SkippedMessages
from hexapod_common.ros.node_main import (
    DEFAULT_SCHED_PRIORITY,
    ThrottledLogger,
    declare_sched_priority,
    run_node,
)
from hexapod_common.ros.odometry import fill_body_transform
from hexapod_common.ros.params import READ_ONLY, declare_config
from hexapod_common.ros.qos import LOOP_PUBLISHER_DEPTH
from hexapod_common.ros.typestore import CdrDecoder, OdometryFactory, type_name
from hexapod_msgs.msg import FootContacts

from ..core.state_estimator import EstimatorParams, StateEstimator, warm_up_estimator
from ..stamp_buffer import StampBuffer
from .stamp_gate import StampGate

KEEP_NS = 100_000_000       # messages kept waiting for the rest of their state [ns]


@dataclass(frozen=True)
class EstimatorNodeParams:
    """Node-level parameters of the state estimator (the filter's are EstimatorParams)."""

    tf_rate_hz: float = param(50.0, "Hz", 0.0, 10000.0,
                              doc="odom -> base_link on /tf at most this often, from the "
                                  "estimate (0: none)")


class StateEstimatorNode(Node):
    def __init__(self) -> None:
        super().__init__("state_estimator")
        # On the loop's critical path (simulator -> it -> controller), as the controller.
        declare_sched_priority(self, DEFAULT_SCHED_PRIORITY["state_estimator"])
        self.declare_parameter("robot_config", "", ParameterDescriptor(
            description="robot description YAML, or a robot shipped: hexapod, octopod, "
                        "round_hexapod "
                        "(empty: the built-in hexapod, config/robot.yaml)" + READ_ONLY,
            read_only=True))
        self.robot = load_robot_config(self.get_parameter("robot_config").value or None)
        self.params = declare_config(self, EstimatorParams, prefix="estimator.",
                                     read_only=True)
        self.node_params = declare_config(self, EstimatorNodeParams, read_only=True)
        self.estimator = StateEstimator(self.robot, self.params)
        warm_up_estimator(self.robot)   # compiled kernels loaded now, not in the first tick
        self.n_joints = len(self.robot.joint_names)
        self.n_legs = len(self.robot.leg_names)
        self.joints = StampBuffer(KEEP_NS)
        self.contacts = StampBuffer(KEEP_NS)
        self.imus = StampBuffer(KEEP_NS)
        # The per-state messages in and out go through rosbags (typestore.CdrDecoder): /imu
        # and /clock decoded in 14 and 3 us instead of rclpy's 33 and 9, /odom encoded in 9
        # instead of 35 (2026-12-20, by hand). Each estimate is a new /odom message of
        # rosbags' classes (5 us), the objects a subscription's decoding gives: handed as
        # it is to the listeners in this process, serialized only for a subscriber.
        self.decoder = CdrDecoder()
        self.odom_type = type_name(Odometry)
        self.serialize = self.decoder.store.serialize_cdr
        self.new_odometry = OdometryFactory(self.decoder.store, "odom", "base_link")
        self.msg_odom = None        # the last estimate's /odom
        self.skipped = SkippedMessages(self, "hexapod_vmc", extra=lambda: {
            "states estimated": self.count})
        self.gate = StampGate(self, KEEP_NS)
        self.time_base = self.gate.time_base
        self.throttled = ThrottledLogger(self.get_logger())   # reports, once per key and period
        self.count = 0
        self.last_ns = -1
        self.sent_ns = -1           # stamp of the last /odom sent
        # The nodes of the same process that take their state from this one's subscriptions
        # (nodes/onboard.py): functions of each /clock and /joint_states message received,
        # called with it before this node uses it (the controller, which then waits for the
        # estimate); of each /odom message made (rosbags' classes); and of each /joint_states and
        # /hexapod/foot_contacts message once this node has used it (the planner: off the
        # loop's critical path, after the estimate and the controller's torques).
        self.clock_listeners: list = []
        self.joint_listeners: list = []
        self.estimate_listeners: list = []
        self.late_joint_listeners: list = []
        self.late_contacts_listeners: list = []
        self.start()
        self.pub = self.create_publisher(Odometry, topics.ODOM, LOOP_PUBLISHER_DEPTH)
        rate = self.node_params.tf_rate_hz
        self.tf_period_ns = int(round(1e9 / rate)) if rate > 0 else 0
        self.tf_ns = -1             # stamp of the last odom -> base_link sent
        if self.tf_period_ns:
            self.pub_tf = self.create_publisher(TFMessage, topics.TF, 100)
            body = TransformStamped()
            body.header.frame_id, body.child_frame_id = "odom", "base_link"
            self.msg_tf = TFMessage(transforms=[body])
        self.decoder.subscribe(self, Clock, topics.CLOCK, self.clock_callback, 10)
        self.create_subscription(JointState, topics.JOINT_STATES, self.joint_callback, 10)
        self.decoder.subscribe(self, Imu, topics.IMU, self.imu_callback, 10)
        self.decoder.subscribe(self, FootContacts, topics.FOOT_CONTACTS,
                               self.contacts_callback, 10)
        self.get_logger().info("state estimator ready")

    def start(self) -> None:
        """Start the estimate afresh: level, at rest, at (0, 0), at the nominal height."""
        self.estimator.reset(None, self.robot.nominal_height, (0.0, 0.0))
        self.last_ns = -1
        self.tf_ns = -1

    def clock_callback(self, msg: Clock) -> None:
        for listener in self.clock_listeners:
            listener(msg)
        back = self.time_base.update(stamp_to_ns(msg.clock))
        if back is None:
            return
        for table in (self.joints, self.contacts, self.imus):
            table.reset()
        self.start()
        for ns, key, value in back:         # the new run's messages that came before its clock
            self.take(key, ns, value)

    def bad(self, kind: str, text: str) -> None:
        n = self.skipped.count(kind)
        self.throttled.error(kind, f"{text}; skipped ({n} of this kind so far)", 1.0)

    def joint_callback(self, msg: JointState) -> None:
        for listener in self.joint_listeners:
            listener(msg)
        self.joint_state(msg)
        for listener in self.late_joint_listeners:
            listener(msg)

    def joint_state(self, msg: JointState) -> None:
        q, qd = np.array(msg.position, dtype=float), np.array(msg.velocity, dtype=float)
        if q.size != self.n_joints or qd.size != self.n_joints:
            self.bad("joint state size", f"joint state with {q.size} positions and {qd.size} "
                     f"velocities, expected {self.n_joints}")
            return
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            self.bad("joint state value", "joint state with non-finite values")
            return
        ns = stamp_to_ns(msg.header.stamp)
        if self.gate.admit("joint state", ns, (q, qd)):
            self.take("joint state", ns, (q, qd))

    def contacts_callback(self, msg: FootContacts) -> None:
        self.foot_contacts(msg)
        for listener in self.late_contacts_listeners:
            listener(msg)

    def foot_contacts(self, msg: FootContacts) -> None:
        contact = np.array(list(msg.in_contact), dtype=bool)
        if contact.size != self.n_legs:
            self.bad("foot contacts size", f"foot contacts with {contact.size} legs, expected "
                     f"{self.n_legs}")
            return
        ns = stamp_to_ns(msg.header.stamp)
        if self.gate.admit("foot contacts", ns, contact):
            self.take("foot contacts", ns, contact)

    def imu_callback(self, msg: Imu) -> None:
        w, f = msg.angular_velocity, msg.linear_acceleration
        gyro, accel = np.array([w.x, w.y, w.z]), np.array([f.x, f.y, f.z])
        if not (np.all(np.isfinite(gyro)) and np.all(np.isfinite(accel))):
            self.bad("imu value", f"imu reading with non-finite values (angular_velocity "
                     f"{gyro.tolist()}, linear_acceleration {accel.tolist()})")
            return
        ns = stamp_to_ns(msg.header.stamp)
        if self.gate.admit("imu", ns, (gyro, accel)):
            self.take("imu", ns, (gyro, accel))

    def take(self, key: str, ns: int, value) -> None:
        {"joint state": self.joints, "foot contacts": self.contacts,
         "imu": self.imus}[key].put(ns, value)
        if ns == self.last_ns:
            # A lockstep re-send of the state estimated last: its estimate again (for a
            # subscriber that missed it), the filter not advanced twice.
            if key == "joint state" and self.sent_ns == ns:
                self.send(self.msg_odom)
            return
        if ns < self.last_ns or not (ns in self.joints and ns in self.contacts
                                      and ns in self.imus):
            return
        self.estimate(ns)

    def estimate(self, ns: int) -> None:
        q, qd = self.joints[ns]
        gyro, accel = self.imus[ns]
        try:
            e = self.estimator.update(ns * 1e-9, q, qd, self.contacts[ns], gyro, accel)
        except ValueError as err:        # time went back without a clock reset
            self.bad("state stamp", f"state at t = {ns * 1e-9:.3f} s: {err}")
            return
        self.last_ns = ns
        if not (math.isfinite(e.height) and np.all(np.isfinite(e.R_WB))
                and np.all(np.isfinite(e.v_B))):
            self.bad("estimate value", f"non-finite estimate at t = {ns * 1e-9:.3f} s; "
                     "no /odom sent")
            return
        position = (e.p_xy[0], e.p_xy[1], e.height)
        quat = quat_xyzw_from_rotation(e.R_WB)
        od = self.msg_odom = self.new_odometry(ns, position, quat, e.v_B, e.w_B)
        self.send(od)
        self.sent_ns = ns
        self.count += 1
        # /tf: the first estimate, then the first one a tf period or more after the last sent.
        if self.tf_period_ns and (self.tf_ns < 0 or ns - self.tf_ns >= self.tf_period_ns):
            body = self.msg_tf.transforms[0]
            ns_to_stamp(ns, body.header.stamp)
            fill_body_transform(body, body.header.stamp, position, quat)
            self.pub_tf.publish(self.msg_tf)
            self.tf_ns = ns

    def send(self, od) -> None:
        """Hand /odom to the listeners in this process, then publish it.

        ``od``: the rosbags Odometry, new for each estimate (a listener may keep it). The
        listeners have it first: the controller's torques go out before the estimate's DDS
        send, which is off the loop's critical path. Without listeners it is always
        published; with them (nodes/onboard.py), serialized and published only while /odom
        has a subscriber (a bag, a tool).
        """
        for listener in self.estimate_listeners:
            listener(od)
        if self.estimate_listeners and not self.pub.get_subscription_count():
            return
        self.pub.publish(self.serialize(od, self.odom_type).tobytes())


def main(args: list[str] | None = None) -> None:
    run_node(StateEstimatorNode, "state_estimator", args)


if __name__ == "__main__":
    main()
