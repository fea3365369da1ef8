"""The DDS transport of the project's processes (no ROS import: safe before rclpy).

Fast DDS (2.14 here, rmw_fastrtps_cpp) talks over shared memory between processes of one
host, and a process killed with SIGKILL leaves its shared-memory port behind: a node
restarted on that port can stay deaf for good to a publisher that knew the old one
(eProsima/Fast-DDS#5053, #2811). Seen here: a gait planner killed and restarted into a
running graph never received a walk command in 2 of 27 restarts (test_watchdog), and it
mapped its port's segment as deleted. So every process of the project that joins the
graph (the nodes, the scenario driver, walk_command, the tests) calls
``default_dds_transport()`` before ``rclpy.init``, which keeps the discovery range the
user asked for but leaves shared memory out:

- ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (which in rmw_fastrtps always adds shared
  memory) becomes ``SYSTEM_DEFAULT`` with the profile ``config/fastdds_localhost_udp.xml``
  (UDPv4 on 127.0.0.1 only, the same reach);
- unset or ``SUBNET``: ``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``.

A user who chose Fast DDS's transports or profile (DDS_TRANSPORT_CHOICES), another RMW,
static peers, the deprecated ROS_LOCALHOST_ONLY, or ``HEXAPOD_DDS_TRANSPORT=keep`` keeps
the middleware's own defaults. Measured: the lockstep loop is as fast over UDP (README,
"Running the nodes"), and processes that use shared memory (ros2 topic, ros2 bag with
LOCALHOST) still talk to these over UDP.
"""

from __future__ import annotations

import os

#: Environment variables with which a user chooses Fast DDS's transports (or its whole
#: configuration); default_dds_transport leaves the choice to them when one is set.
DDS_TRANSPORT_CHOICES = ("FASTDDS_BUILTIN_TRANSPORTS", "FASTRTPS_DEFAULT_PROFILES_FILE",
                         "FASTDDS_DEFAULT_PROFILES_FILE", "ROS_STATIC_PEERS",
                         "ROS_LOCALHOST_ONLY")
PROFILE = "fastdds_localhost_udp.xml"       # config/, installed by hexapod_common


def default_dds_transport() -> str | None:
    """Leave Fast DDS's shared-memory transport out of this process and its children.

    Sets environment variables (module docstring); call before ``rclpy.init``. Returns what
    it selected ("UDPv4 localhost" or "UDPv4"), or None where the user's choice stands.
    """
    if os.environ.get("HEXAPOD_DDS_TRANSPORT", "") == "keep":
        return None
    if os.environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") != "rmw_fastrtps_cpp":
        return None
    if any(os.environ.get(name) for name in DDS_TRANSPORT_CHOICES):
        return None
    reach = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "")
    if reach == "LOCALHOST":
        from hexapod_common import config_file
        try:
            profile = config_file("hexapod_common", PROFILE)
        except FileNotFoundError:
            return None                 # not installed: the middleware's defaults
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"
        os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
        return "UDPv4 localhost"
    if reach in ("", "SUBNET"):
        os.environ["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"
        return "UDPv4"
    return None
