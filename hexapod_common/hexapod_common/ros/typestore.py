"""The project's message types for rosbags (bags, and fast decoding of hot topics).

``make_typestore()``: ROS 2 Jazzy's standard types plus hexapod_msgs (from the installed
.msg files), for the recorder's embedded definitions and for ``CdrDecoder``.

``CdrDecoder`` subscribes to a topic in serialized form and hands the callback rosbags'
decoding of it: objects with the rclpy messages' field names (sequences of numbers as
numpy arrays), built faster than rclpy's conversion into its Python classes for nested
messages (docs/performance.md). The nodes use it on their per-tick inputs. A
message that does not decode is logged (throttled) and dropped; the node goes on.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path


def hexapod_msgs_dir() -> Path:
    """Find the installed hexapod_msgs/msg folder (ament index, or beside the module)."""
    try:
        from ament_index_python.packages import get_package_share_directory
        path = Path(get_package_share_directory("hexapod_msgs")) / "msg"
        if path.is_dir():
            return path
    except Exception:  # noqa: BLE001 - fall back to the module location
        pass
    import hexapod_msgs

    prefix = Path(hexapod_msgs.__file__).resolve()
    for parent in prefix.parents:
        candidate = parent / "share" / "hexapod_msgs" / "msg"
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError("cannot find the hexapod_msgs message definitions")


def make_typestore():
    """Jazzy's standard types plus hexapod_msgs, for the embedded definitions."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted(hexapod_msgs_dir().glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"hexapod_msgs/msg/{path.stem}"))
    store.register(types)
    return store


def type_name(msg_class) -> str:
    """'pkg/msg/Name' of an rclpy message class."""
    pkg = msg_class.__module__.split(".")[0]
    return f"{pkg}/msg/{msg_class.__name__}"


class CdrDecoder:
    """Raw subscriptions decoded by rosbags (module docstring)."""

    def __init__(self) -> None:
        self.store = make_typestore()

    def subscribe(self, node, msg_class, topic: str, callback: Callable, qos):
        """Subscribe a callback that receives the decoded message.

        node.create_subscription(msg_class, topic, ...) whose callback receives the decoded
        message.
        """
        return node.create_subscription(msg_class, topic,
                                        self.decoding(node, msg_class, topic, callback), qos,
                                        raw=True)

    def decoding(self, node, msg_class, topic: str, callback: Callable) -> Callable:
        """Return a function of one serialized message that hands ``callback`` its decoding.

        What ``subscribe`` calls for each message (a message that does not decode is logged,
        throttled, and dropped), for messages that come another way: from a node in the same
        process (nodes/onboard.py).
        """
        name = type_name(msg_class)
        deserialize = self.store.deserialize_cdr
        from .node_main import ThrottledLogger

        throttled = ThrottledLogger(node.get_logger())

        def on_raw(data: bytes) -> None:
            try:
                msg = deserialize(data, name)
            except Exception as err:  # noqa: BLE001 - a bad message must not stop the node
                throttled.error("decode", f"{topic}: message does not decode as {name}: "
                                f"{err!r}; dropped", 1.0)
                return
            callback(msg)

        return on_raw


class OdometryFactory:
    """New nav_msgs/Odometry messages of a typestore's (rosbags') classes.

    The objects a CdrDecoder subscription to /odom hands its callback, built directly
    (about 5 us, against 22 us to encode one and decode it back; 2026-12-22, by hand):
    for a node that hands its estimate to others in the same process. The covariances are
    one shared read-only zero array (unknown, as REP 105's consumers read it).
    """

    def __init__(self, store, frame_id: str, child_frame_id: str) -> None:
        import numpy as np

        t = store.types
        self.odometry, self.header, self.time = (
            t["nav_msgs/msg/Odometry"], t["std_msgs/msg/Header"], t["builtin_interfaces/msg/Time"])
        self.pose_cov, self.pose, self.point, self.quaternion = (
            t["geometry_msgs/msg/PoseWithCovariance"], t["geometry_msgs/msg/Pose"],
            t["geometry_msgs/msg/Point"], t["geometry_msgs/msg/Quaternion"])
        self.twist_cov, self.twist, self.vector = (
            t["geometry_msgs/msg/TwistWithCovariance"], t["geometry_msgs/msg/Twist"],
            t["geometry_msgs/msg/Vector3"])
        self.frame_id, self.child_frame_id = frame_id, child_frame_id
        self.covariance = np.zeros(36)
        self.covariance.setflags(write=False)

    def __call__(self, stamp_ns: int, position, quat_xyzw, v, w):
        """Return a new message stamped ``stamp_ns`` [ns].

        Pose (position (3,) [m], quat_xyzw (4,)) in ``frame_id``; twist (v, w (3,) [m/s,
        rad/s]) in ``child_frame_id``.
        """
        x, y, z = (float(c) for c in position)
        qx, qy, qz, qw = (float(c) for c in quat_xyzw)
        vx, vy, vz = (float(c) for c in v)
        wx, wy, wz = (float(c) for c in w)
        sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
        return self.odometry(
            header=self.header(stamp=self.time(sec=sec, nanosec=nanosec),
                               frame_id=self.frame_id),
            child_frame_id=self.child_frame_id,
            pose=self.pose_cov(pose=self.pose(position=self.point(x=x, y=y, z=z),
                                              orientation=self.quaternion(x=qx, y=qy, z=qz,
                                                                          w=qw)),
                               covariance=self.covariance),
            twist=self.twist_cov(twist=self.twist(linear=self.vector(x=vx, y=vy, z=vz),
                                                  angular=self.vector(x=wx, y=wy, z=wz)),
                                 covariance=self.covariance))
