"""Bag recorder node: ``ros2 run hexapod_bringup recorder --ros-args -p output:=BAG_DIR``.

Records topics into a rosbag2 bag in the MCAP storage layout (a folder holding
``metadata.yaml`` and ``<name>_0.mcap``; ros2 profile, cdr encoding, message definitions
embedded, ``hexapod_msgs`` included), so ``ros2 bag info``, Foxglove and PlotJuggler open
it. Messages are written as received (serialized CDR, no decoding), time-stamped with
the node's clock (wall time; simulation time with ``use_sim_time:=true``).

Parameters:
  output    bag folder to create [path]; must not exist (default: rosbag2_<date-time>)
  topics    topics to record (default: all of this project's, see DEFAULT_TOPICS);
            relative names are resolved in the recorder's namespace
  min_free_space  [MiB] stop before the filesystem has less free space (default 4; 0:
            until a write fails)

metadata.yaml has ``ros_distro: jazzy``, each topic's offered QoS profiles (those of its
publishers when its first message arrives) and ``custom_data: {mcap_chunk_compression:
zstd}``: the MCAP chunks are zstd-compressed (the 12 s demo: 21.0 MB of messages in a
7.8 MB file; README).
/tf_static and /robot_description are subscribed transient local, so they are recorded
also when the recorder starts after their publisher.

An output that cannot be created (a parent that is a file, no permission) stops the node
at start-up naming the path and the reason (exit 2). A requested topic of a type that is
not this project's is recorded once somebody publishes it; if none has after 5 s, a
warning names it, and the final log line lists the topics never recorded.

A write that fails (a full disk, an I/O error), or less than ``min_free_space`` (4 MiB) free
on the bag's filesystem, ends the recording: an error names the bag and the reason, the
bag is closed with what it holds (its summary and metadata.yaml, when the filesystem still
takes them; otherwise the error says so and how to recover it) and the node exits with
status 1.

On SIGINT or SIGTERM the messages already received are written (also those the executor
had not handed out yet) and the bag is closed cleanly (message counts in metadata.yaml
match the file). Written with the rosbags library (rosbag2 layout, MCAP storage); the MCAP file
is written in chunks of about 1 MiB and flushed twice a second, so after a hard kill
(SIGKILL, power loss) everything up to the last complete chunk is still readable
(metadata.yaml is then missing; ``ros2 bag reindex`` or the mcap tools recover it).
"""

from __future__ import annotations

from pathlib import Path
import shutil
import time

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from hexapod_common.ros import topics
from hexapod_common.ros.node_main import declare_sched_priority, log_final, run_node
from hexapod_common.ros.params import READ_ONLY
from hexapod_common.ros.typestore import make_typestore

#: This project's topics (hexapod_common.ros.topics: relative, so resolved in the recorder's
#: namespace) and their types.
DEFAULT_TOPICS = {
    topics.JOINT_STATES: "sensor_msgs/msg/JointState",
    topics.ODOM: "nav_msgs/msg/Odometry",
    topics.GROUND_TRUTH_ODOM: "nav_msgs/msg/Odometry",
    topics.IMU: "sensor_msgs/msg/Imu",
    topics.CLOCK: "rosgraph_msgs/msg/Clock",
    topics.FOOT_CONTACTS: "hexapod_msgs/msg/FootContacts",
    topics.JOINT_TORQUES: "hexapod_msgs/msg/JointTorques",
    topics.WALK_COMMAND: "hexapod_msgs/msg/WalkCommand",
    topics.GAIT_COMMAND: "hexapod_msgs/msg/GaitCommand",
    topics.VMC_STATE: "hexapod_msgs/msg/VmcState",
    topics.PENDULUM: "sensor_msgs/msg/JointState",
    topics.TARGET: "geometry_msgs/msg/PointStamped",
    topics.PUSH: "hexapod_msgs/msg/BodyPush",
    topics.BODY_POSE: "hexapod_msgs/msg/BodyPose",
    topics.CMD_VEL: "geometry_msgs/msg/Twist",
    topics.TF: "tf2_msgs/msg/TFMessage",
    topics.TF_STATIC: "tf2_msgs/msg/TFMessage",
    topics.ROBOT_DESCRIPTION: "std_msgs/msg/String",
}

#: Topics published once and kept (transient local): recorded with a transient-local
#: subscription, so the recorder gets them also when it starts after their publisher.
LATCHED_TOPICS = {topics.TF_STATIC, topics.ROBOT_DESCRIPTION}

#: The distro written into metadata.yaml (rosbag2 writes the distro it was built for).
ROS_DISTRO = "jazzy"


#: The recorder checks its filesystem's free space after this many bytes of messages.
FREE_SPACE_CHECK = 128 * 1024

#: A requested topic whose type is unknown and that nobody publishes is reported after [s].
PENDING_WARNING = 5.0


def import_msg_class(msgtype: str):
    pkg, _, name = msgtype.split("/")
    module = __import__(f"{pkg}.msg", fromlist=[name])
    return getattr(module, name)


def rosbags_qos(profile):
    """Convert an rclpy QoSProfile to rosbags' Qos, for a topic's ``offered_qos_profiles``.

    The policies' numbering is the rmw one in both; durations in seconds and nanoseconds
    (rclpy's "infinite", INT64_MAX ns, as rosbag2 writes it: 9223372036 s 854775807 ns).
    """
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    def duration(d) -> QosTime:
        sec, nsec = divmod(int(d.nanoseconds), 1_000_000_000)
        return QosTime(sec, nsec)

    return Qos(QosHistory(int(profile.history)), int(profile.depth),
               QosReliability(int(profile.reliability)), QosDurability(int(profile.durability)),
               duration(profile.deadline), duration(profile.lifespan),
               QosLiveliness(int(profile.liveliness)),
               duration(profile.liveliness_lease_duration),
               bool(profile.avoid_ros_namespace_conventions))


class BagRecorder:
    """A rosbag2 (MCAP) writer for serialized messages; ROS-free apart from the types.

    The MCAP chunks are zstd-compressed (the storage's own compression, as rosbag2's MCAP
    storage does by default; readers decompress transparently). metadata.yaml gets the
    distro (``distro``), each topic's offered QoS profiles (given to ``add``) and, in
    ``custom_data``, ``mcap_chunk_compression: zstd`` (its ``compression_mode`` stays empty:
    that field is for rosbag2's own file and message compression, which a reader would
    otherwise try to undo).
    """

    def __init__(self, output: Path, distro: str = ROS_DISTRO) -> None:
        from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer

        self.path = Path(output)
        if self.path.exists():
            raise ValueError(f"parameter 'output' = '{self.path}' already exists")
        self.distro = distro
        self.store = make_typestore()
        self.writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self.writer.set_custom_data("mcap_chunk_compression", "zstd")
        try:
            self.writer.open()
        except OSError as err:       # a parent that is a file, no permission, read-only
            raise ValueError(f"parameter 'output' = '{self.path}': cannot create the bag "
                             f"there: {err.strerror or err}") from None
        self.connections = {}
        self.counts: dict[str, int] = {}
        self.closed = False

    def add(self, topic: str, msgtype: str, offered_qos=()) -> None:
        """Add a topic (absolute name) with the QoS profiles its publishers offer (rosbags Qos)."""
        self.connections[topic] = self.writer.add_connection(
            topic, msgtype, typestore=self.store, offered_qos_profiles=list(offered_qos))
        self.counts.setdefault(topic, 0)

    def write(self, topic: str, stamp_ns: int, data: bytes) -> None:
        if not self.closed:
            self.writer.write(self.connections[topic], stamp_ns, data)
            self.counts[topic] += 1

    def flush(self) -> None:
        """Push the written chunks to the file, so a hard kill loses at most the open one."""
        if not self.closed and self.writer.storage is not None:
            self.writer.storage.bio.flush()

    def close(self) -> None:
        """Close the bag: the MCAP summary, then metadata.yaml (OSError if they fail)."""
        if not self.closed:
            self.closed = True
            self.writer.close()
            self._write_distro()

    def _write_distro(self) -> None:
        """Put the distro into metadata.yaml (rosbags writes its own name there)."""
        import yaml

        meta = self.path / "metadata.yaml"
        data = yaml.safe_load(meta.read_text())
        data["rosbag2_bagfile_information"]["ros_distro"] = self.distro
        tmp = meta.with_suffix(".yaml.tmp")
        tmp.write_text(yaml.safe_dump(data, sort_keys=False))
        tmp.replace(meta)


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
        self.declare_parameter("min_free_space", 4.0, ParameterDescriptor(
            description="[MiB] stop and close the bag when its filesystem has less free "
                        "space than this (0: record until a write fails)" + READ_ONLY,
            read_only=True, floating_point_range=[FloatingPointRange(
                from_value=0.0, to_value=1e6)]))
        output = self.get_parameter("output").value or time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S")
        # Names resolved in the recorder's namespace: /r1/odom under -r __ns:=/r1.
        self.known = {self.resolve_topic_name(k): v for k, v in DEFAULT_TOPICS.items()}
        self.latched = {self.resolve_topic_name(k) for k in LATCHED_TOPICS}
        self.topics = []
        for name in self.get_parameter("topics").value:
            try:
                self.topics.append(self.resolve_topic_name(name))
            except Exception as err:  # noqa: BLE001 - rclpy raises several kinds
                raise ValueError(f"parameter 'topics' entry {name!r} is not a valid topic "
                                 f"name: {err}") from None
        self.bag = BagRecorder(Path(output))
        self.subs = []
        # KEEP_ALL, reliable: a busy recorder slows reliable publishers instead of dropping.
        self.qos = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                              reliability=ReliabilityPolicy.RELIABLE)
        self.latched_qos = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                                      reliability=ReliabilityPolicy.RELIABLE,
                                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.types: dict[str, str] = {}
        self.pending = set(self.topics)
        self.started = time.monotonic()
        self.warned_pending = False
        self.subscribe_known()
        # Wall-clock timers: with use_sim_time they must not wait for /clock, which may
        # start only once this recorder has subscribed.
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.5, self.subscribe_known, clock=wall)
        self.create_timer(0.5, self.flush, clock=wall)
        self.min_free = int(self.get_parameter("min_free_space").value * 2**20)
        self.done = False           # the spin loop ends (a file error, a full disk)
        self.close_error: str | None = None
        self.unchecked = 0          # bytes of messages since the last free-space check
        self.exit_code = 0
        self.get_logger().info(f"recording {len(self.topics)} topics to {self.bag.path}")

    def subscribe_known(self) -> None:
        """Subscribe to every requested topic whose type is known or now published.

        The topic enters the bag with its first message, with the QoS profiles its
        publishers offer then (metadata.yaml's ``offered_qos_profiles``, which playback
        uses).
        """
        published = dict(self.get_topic_names_and_types())
        for topic in sorted(self.pending):
            msgtype = self.known.get(topic) or (published.get(topic) or [None])[0]
            if msgtype is None:
                continue
            self.types[topic] = msgtype
            self.bag.counts[topic] = 0
            cls = import_msg_class(msgtype)
            self.subs.append(self.create_subscription(
                cls, topic, lambda data, t=topic: self.on_message(t, data),
                self.latched_qos if topic in self.latched else self.qos, raw=True))
            self.pending.discard(topic)
        if self.pending and not self.warned_pending and (
                time.monotonic() - self.started > PENDING_WARNING):
            self.warned_pending = True
            self.get_logger().warning(
                f"not recording {', '.join(sorted(self.pending))}: no such topic has appeared "
                f"in {PENDING_WARNING:g} s (its type is not one of this project's); recorded "
                "once it is published")

    def on_message(self, topic: str, data: bytes) -> bool:
        """Write one message; False once the bag is closed (after a failure)."""
        if self.bag.closed:
            return False
        try:
            if topic not in self.bag.connections:
                offered = [rosbags_qos(info.qos_profile)
                           for info in self.get_publishers_info_by_topic(topic)]
                self.bag.add(topic, self.types[topic], offered)
            self.bag.write(topic, self.get_clock().now().nanoseconds, data)
        except OSError as err:
            self.fail(f"cannot write to the bag {self.bag.path}: {err.strerror or err}")
            return False
        self.unchecked += len(data)
        if self.unchecked >= FREE_SPACE_CHECK:
            self.check_free_space()
        return True

    def flush(self) -> None:
        """Flush the written chunks (so a hard kill loses at most the open one)."""
        if self.bag.closed:
            return
        try:
            self.bag.flush()
        except OSError as err:
            self.fail(f"cannot write to the bag {self.bag.path}: {err.strerror or err}")
            return
        self.check_free_space()

    def check_free_space(self) -> None:
        """Stop before the bag's filesystem is full (min_free_space).

        Checked every FREE_SPACE_CHECK bytes of messages: the file grows a chunk (about
        1 MiB) at a time, and closing needs room for the open chunk and the summary, so
        the default margin leaves room for two chunks.
        """
        self.unchecked = 0
        try:
            free = shutil.disk_usage(self.bag.path).free
        except OSError as err:
            self.fail(f"cannot check the free space of {self.bag.path}: {err.strerror or err}")
            return
        if free < self.min_free:
            self.fail(f"only {free / 2**20:.1f} MiB free on the filesystem of {self.bag.path} "
                      f"(min_free_space = {self.min_free / 2**20:g} MiB): stopped recording "
                      "before the disk is full")

    def fail(self, reason: str) -> None:
        """Stop recording: close the bag with what it holds, end the node (exit status 1)."""
        self.get_logger().error(f"{reason}; closing the bag")
        self.done, self.exit_code = True, 1
        self.close_bag()

    def close_bag(self) -> None:
        try:
            self.bag.close()
        except OSError as err:
            self.close_error = err.strerror or str(err)
            self.get_logger().error(
                f"the bag {self.bag.path} could not be closed ({err.strerror or err}): "
                "metadata.yaml is missing; its complete chunks are readable, and "
                "'mcap recover' or 'ros2 bag reindex' rebuild the rest")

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
                n += self.on_message(sub.topic_name, taken[0])
        return n

    def on_shutdown(self) -> None:
        drained = self.drain()
        if drained:
            self.get_logger().info(f"wrote {drained} messages received before the stop")
        if not self.bag.closed:
            self.close_bag()
        total = sum(self.bag.counts.values())
        # Only requested topics are ever subscribed: counts holds nothing else.
        silent = sorted(t for t, n in self.bag.counts.items()
                        if n == 0 and t not in self.known)
        state = ("bag closed" if self.close_error is None else
                 f"bag left without its summary and metadata ({self.close_error})")
        log_final(self, f"{state}: {self.bag.path} ({total} messages)"
                  + (f"; nothing was received on {', '.join(silent)}" if silent else "")
                  + (f"; never recorded (never appeared): {', '.join(sorted(self.pending))}"
                     if self.pending else ""))


def main(args: list[str] | None = None) -> None:
    run_node(RecorderNode, "recorder", args)


if __name__ == "__main__":
    main()
