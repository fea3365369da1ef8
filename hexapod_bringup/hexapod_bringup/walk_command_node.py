"""Publish a walk command from the command line: ``ros2 run hexapod_bringup walk_command``.

    walk_command --speed 0.3 [--heading 0.0] [--turn-rate 0.0] [--gait ripple]
                 [--duration 5.0] [--rate 10]

Publishes hexapod_msgs/WalkCommand on /hexapod/walk_command at ``--rate`` Hz for
``--duration`` seconds (wall time; 0 = until Ctrl-C), then a stop command (all zero).
Units: speed [m/s], heading [rad, body frame, CCW+], turn rate [rad/s, CCW+]; ``--gait``
switches the gait (WalkCommand.gait; empty keeps it). Useful
where the ``ros2`` command-line tools are not installed.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException

from hexapod_common.ros import topics
from hexapod_common.ros.node_main import default_dds_transport
from hexapod_msgs.msg import WalkCommand


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="walk_command", description=__doc__.split("\n\n")[0])
    parser.add_argument("--speed", type=float, required=True, help="speed [m/s]")
    parser.add_argument("--heading", type=float, default=0.0, help="heading [rad]")
    parser.add_argument("--turn-rate", type=float, default=0.0, help="turn rate [rad/s]")
    parser.add_argument("--gait", default="", help="gait to switch to (tripod, ripple, wave, "
                        "tetrapod or a gait file); empty: keep the gait walked")
    parser.add_argument("--duration", type=float, default=5.0, help="seconds; 0 = forever")
    parser.add_argument("--rate", type=float, default=10.0, help="publish rate [Hz]")
    args = parser.parse_args(rclpy.utilities.remove_ros_args(argv if argv is not None
                                                               else sys.argv)[1:])
    for name in ("speed", "heading", "turn_rate", "duration", "rate"):
        if not math.isfinite(getattr(args, name)):
            parser.error(f"--{name.replace('_', '-')} = {getattr(args, name)} is not finite")
    if args.rate <= 0 or args.duration < 0:
        parser.error("--rate must be > 0 and --duration >= 0")
    default_dds_transport()
    rclpy.init(args=argv)
    node = rclpy.create_node("walk_command")
    pub = node.create_publisher(WalkCommand, topics.WALK_COMMAND, 10)
    msg = WalkCommand(speed=args.speed, heading=args.heading, turn_rate=args.turn_rate,
                      gait=args.gait)
    end = time.monotonic() + args.duration if args.duration > 0 else math.inf
    try:
        while rclpy.ok() and time.monotonic() < end:
            pub.publish(msg)
            rclpy.spin_once(node, timeout_sec=1.0 / args.rate)
        pub.publish(WalkCommand())
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
