"""Bag recorder node: ``ros2 run hexapod_bringup recorder --ros-args -p output:=BAG_DIR``.

Records topics into a rosbag2 bag in the MCAP storage layout (a folder holding
``metadata.yaml`` and ``<name>_0.mcap``; ros2 profile, cdr encoding, message definitions
embedded, ``hexapod_msgs`` included), so ``ros2 bag info``, Foxglove and PlotJuggler open
it. Messages are written as received (serialized CDR, no decoding), time-stamped with
the node's clock (wall time; simulation time with ``use_sim_time:=true``).

Parameters:
  output    bag folder to create [path]; must not exist (default: rosbag2_<date-time>)
  topics    topics to record (default: all of this project's, see DEFAULT_TOPICS)

An output that cannot be created (a parent that is a file, no permission) stops the node
at start-up naming the path and the reason (exit 2). A requested topic of a type that is
not this project's is recorded once somebody publishes it; if none has after 5 s, a
warning names it, and the final log line lists the topics never recorded.

On SIGINT or SIGTERM the messages already received are written (also those the executor
had not handed out yet) and the bag is closed cleanly (message counts in metadata.yaml
match the file). Written with the rosbags library (rosbag2 layout, MCAP storage); the MCAP file
is written in chunks of about 1 MiB and flushed twice a second, so after a hard kill
(SIGKILL, power loss) everything up to the last complete chunk is still readable
(metadata.yaml is then missing; ``ros2 bag reindex`` or the mcap tools recover it).
"""

from __future__ import annotations

from pathlib import Path
import time

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from hexapod_common.ros.node_main import declare_sched_priority, log_final, run_node
from hexapod_common.ros.params import READ_ONLY
from hexapod_common.ros.typestore import make_typestore

DEFAULT_TOPICS = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/odom": "nav_msgs/msg/Odometry",
    "/clock": "rosgraph_msgs/msg/Clock",
    "/hexapod/foot_contacts": "hexapod_msgs/msg/FootContacts",
    "/hexapod/joint_torques": "hexapod_msgs/msg/JointTorques",
    "/hexapod/walk_command": "hexapod_msgs/msg/WalkCommand",
    "/hexapod/gait_command": "hexapod_msgs/msg/GaitCommand",
    "/hexapod/vmc_state": "hexapod_msgs/msg/VmcState",
    "/hexapod/pendulum": "sensor_msgs/msg/JointState",
    "/hexapod/target": "geometry_msgs/msg/PointStamped",
    "/hexapod/push": "hexapod_msgs/msg/BodyPush",
    "/cmd_vel": "geometry_msgs/msg/Twist",
}


#: A requested topic whose type is unknown and that nobody publishes is reported after [s].
PENDING_WARNING = 5.0


def import_msg_class(msgtype: str):
    pkg, _, name = msgtype.split("/")
    module = __import__(f"{pkg}.msg", fromlist=[name])
    return getattr(module, name)


class BagRecorder:
    """A rosbag2 (MCAP) writer for serialized messages; ROS-free apart from the types."""

    def __init__(self, output: Path) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer

        self.path = Path(output)
        if self.path.exists():
            raise ValueError(f"parameter 'output' = '{self.path}' already exists")
        self.store = make_typestore()
        self.writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        try:
            self.writer.open()
        except OSError as err:       # a parent that is a file, no permission, read-only
            raise ValueError(f"parameter 'output' = '{self.path}': cannot create the bag "
                             f"there: {err.strerror or err}") from None
        self.connections = {}
        self.counts: dict[str, int] = {}
        self.closed = False

    def add(self, topic: str, msgtype: str):
        self.connections[topic] = self.writer.add_connection(topic, msgtype, typestore=self.store)
        self.counts[topic] = 0

    def write(self, topic: str, stamp_ns: int, data: bytes) -> None:
        if not self.closed:
            self.writer.write(self.connections[topic], stamp_ns, data)
            self.counts[topic] += 1

    def flush(self) -> None:
        """Push the written chunks to the file, so a hard kill loses at most the open one."""
        if not self.closed and self.writer.storage is not None:
            self.writer.storage.bio.flush()

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self.writer.close()


class RecorderNode(Node):
    def __init__(self, **node_options) -> None:
        """``node_options`` go to rclpy's Node (e.g. parameter_overrides, context)."""
        super().__init__("recorder", **node_options)
        declare_sched_priority(self)       # first: a bad value stops the node at once
        self.declare_parameter("output", "", ParameterDescriptor(
            description="bag folder to create (must not exist); default rosbag2_<date-time>"
                        + READ_ONLY, read_only=True))
        self.declare_parameter("topics", list(DEFAULT_TOPICS), ParameterDescriptor(
            description="topics to record; their types must be known (ours) or published"
                        + READ_ONLY, read_only=True))
        output = self.get_parameter("output").value or time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S")
        self.topics = list(self.get_parameter("topics").value)
        self.bag = BagRecorder(Path(output))
        self.subs = []
        # KEEP_ALL, reliable: a busy recorder slows reliable publishers instead of dropping.
        self.qos = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                              reliability=ReliabilityPolicy.RELIABLE)
        self.pending = set(self.topics)
        self.started = time.monotonic()
        self.warned_pending = False
        self.subscribe_known()
        # Wall-clock timers: with use_sim_time they must not wait for /clock, which may
        # start only once this recorder has subscribed.
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.5, self.subscribe_known, clock=wall)
        self.create_timer(0.5, self.bag.flush, clock=wall)
        self.get_logger().info(f"recording {len(self.topics)} topics to {self.bag.path}")

    def subscribe_known(self) -> None:
        """Subscribe to every requested topic whose type is known or now published."""
        published = dict(self.get_topic_names_and_types())
        for topic in sorted(self.pending):
            msgtype = DEFAULT_TOPICS.get(topic) or (published.get(topic) or [None])[0]
            if msgtype is None:
                continue
            self.bag.add(topic, msgtype)
            cls = import_msg_class(msgtype)
            self.subs.append(self.create_subscription(
                cls, topic, lambda data, t=topic: self.on_message(t, data),
                self.qos, raw=True))
            self.pending.discard(topic)
        if self.pending and not self.warned_pending and (
                time.monotonic() - self.started > PENDING_WARNING):
            self.warned_pending = True
            self.get_logger().warning(
                f"not recording {', '.join(sorted(self.pending))}: no such topic has appeared "
                f"in {PENDING_WARNING:g} s (its type is not one of this project's); recorded "
                "once it is published")

    def on_message(self, topic: str, data: bytes) -> None:
        self.bag.write(topic, self.get_clock().now().nanoseconds, data)

    def drain(self) -> int:
        """Write what DDS has received but the executor has not handed out; return the count.

        Write the messages DDS has already received but the executor has not handed out yet;
        returns how many. Called at shutdown, so Ctrl-C loses nothing that arrived.
        """
        n = 0
        for sub in self.subs:
            while True:
                with sub.handle:
                    taken = sub.handle.take_message(sub.msg_type, True)
                if taken is None:
                    break
                self.on_message(sub.topic_name, taken[0])
                n += 1
        return n

    def on_shutdown(self) -> None:
        drained = self.drain()
        if drained:
            self.get_logger().info(f"wrote {drained} messages received before the stop")
        self.bag.close()
        total = sum(self.bag.counts.values())
        # Only requested topics are ever subscribed: counts holds nothing else.
        silent = sorted(t for t, n in self.bag.counts.items()
                        if n == 0 and t not in DEFAULT_TOPICS)
        log_final(self, f"bag closed: {self.bag.path} ({total} messages)"
                  + (f"; nothing was received on {', '.join(silent)}" if silent else "")
                  + (f"; never recorded (never appeared): {', '.join(sorted(self.pending))}"
                     if self.pending else ""))


def main(args: list[str] | None = None) -> None:
    run_node(RecorderNode, "recorder", args)


if __name__ == "__main__":
    main()
