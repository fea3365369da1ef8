#!/usr/bin/env python3
"""Walk with the nodes on separate hosts: each in its own Linux network namespace.

    sudo ./dev run python tools/netns_walk.py --out DIR [--netns] [--duration 3.0]

The simulator, gait planner, controller and a small driver (which schedules a walk command
for t = 2 ms and records /odom) run as four processes, lockstep. With ``--netns`` each
runs in its own network namespace, linked to a bridge in a fifth one by a veth pair
(10.77.0.1-4/24, a multicast route for DDS discovery): no loopback, shared memory or host
interface joins them, so every DDS packet crosses the veth links (Fast DDS restricted to
UDPv4, discovery range SUBNET). Without ``--netns`` the same four processes share this
host. Lockstep makes the walk deterministic, so both give the same /odom at every stamp:
test/test_netns.py compares them. Needs root (or CAP_NET_ADMIN) and ``ip`` for --netns.

Writes DIR/odom.json ([stamp_ns, x, y, z] per message), DIR/<role>.log and, with --netns,
DIR/links.json (the namespaces' names and the packets each veth link carried).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import signal
import subprocess
import sys

ROLES = ("simulator", "gait_planner", "controller", "driver")
SUBNET = "10.77.0"

DRIVER = r"""
import json, sys, time
import rclpy
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from nav_msgs.msg import Odometry
from hexapod_msgs.msg import WalkCommand

out, duration = sys.argv[1], float(sys.argv[2])
rclpy.init()
node = rclpy.create_node("netns_driver")
# Keep up with the nodes (SCHED_FIFO 45-50 by default), as the scenario driver does: starved,
# it fell more than the simulator's writer history (1000 states) behind and lost odometry.
from hexapod_common.ros.node_main import apply_sched_priority
try:
    apply_sched_priority(40)
except PermissionError:
    pass                                # normal scheduling, as the nodes then run too
pub = node.create_publisher(WalkCommand, "hexapod/walk_command", 10)
deadline = time.monotonic() + 120
while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.05)
cmd = WalkCommand(speed=0.3, heading=0.0, turn_rate=0.0)
cmd.header.stamp.nanosec = 2_000_000      # scheduled at t = 2 ms: the same in every run
pub.publish(cmd)
end = time.monotonic() + 1.0               # let it arrive before the run starts
while time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.05)
odom = []
keep_all = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)

def on_odom(m):
    p = m.pose.pose.position
    odom.append([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, p.x, p.y, p.z])

node.create_subscription(Odometry, "odom", on_odom, keep_all)   # the simulator starts now
deadline = time.monotonic() + 600
while (not odom or odom[-1][0] < duration * 1e9 - 2_000_000) and time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.05)
json.dump(odom, open(out, "w"))
print(f"driver: {len(odom)} odometry messages, last at {odom[-1][0] * 1e-9 if odom else -1:.3f} s")
"""


def netns_profile() -> str:
    """Return the one-host Fast DDS profile (config/fastdds_localhost_udp.xml) for netns.

    The same transport (UDPv4, 4 MiB socket buffers) and writer heartbeat, without what
    ties it to the loopback interface (the interface whitelist and the 127.0.0.1 peers), so
    the participants find each other over the veth links (discovery range SUBNET).
    """
    import xml.etree.ElementTree as ET

    from hexapod_common import config_file
    from hexapod_common.ros.transport import PROFILE

    ns = "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"
    ET.register_namespace("", ns)
    root = ET.parse(config_file("hexapod_common", PROFILE)).getroot()
    for parent in root.iter():
        for child in list(parent):
            if child.tag in (f"{{{ns}}}interfaceWhiteList", f"{{{ns}}}maxInitialPeersRange",
                             f"{{{ns}}}initialPeersList"):
                parent.remove(child)
    for rtps in root.iter(f"{{{ns}}}rtps"):
        for builtin in rtps.findall(f"{{{ns}}}builtin"):
            if not len(builtin):
                rtps.remove(builtin)        # it held only the peers
    return ET.tostring(root, encoding="unicode")



def sh(*args: str) -> None:
    subprocess.run(args, check=True, capture_output=True)


class Namespaces:
    """One network namespace per role on a bridge in a fifth (all removed on close)."""

    def __init__(self) -> None:
        tag = f"hx{os.getpid() % 100000}"
        self.lan = f"{tag}-lan"
        self.names = {role: f"{tag}-{role}" for role in ROLES}
        self.created: list[str] = []
        try:
            self._create(tag)
        except BaseException:
            self.close()
            raise

    def _create(self, tag: str) -> None:
        sh("ip", "netns", "add", self.lan)
        self.created.append(self.lan)
        sh("ip", "-n", self.lan, "link", "add", "br0", "type", "bridge")
        sh("ip", "-n", self.lan, "link", "set", "br0", "up")
        for i, role in enumerate(ROLES):
            ns = self.names[role]
            sh("ip", "netns", "add", ns)
            self.created.append(ns)
            a, b = f"{tag}v{i}a", f"{tag}v{i}b"
            sh("ip", "link", "add", a, "type", "veth", "peer", "name", b)
            sh("ip", "link", "set", a, "netns", ns)
            sh("ip", "link", "set", b, "netns", self.lan)
            sh("ip", "-n", ns, "link", "set", a, "name", "eth0")
            sh("ip", "-n", ns, "addr", "add", f"{SUBNET}.{i + 1}/24", "dev", "eth0")
            sh("ip", "-n", ns, "link", "set", "eth0", "up")
            sh("ip", "-n", ns, "link", "set", "lo", "up")
            sh("ip", "-n", ns, "route", "add", "224.0.0.0/4", "dev", "eth0")
            sh("ip", "-n", self.lan, "link", "set", b, "master", "br0", "up")

    def prefix(self, role: str) -> list[str]:
        return ["ip", "netns", "exec", self.names[role]]

    def packets(self) -> dict:
        """Packets sent and received on each role's link."""
        out = {}
        for role, ns in self.names.items():
            stats = json.loads(subprocess.run(
                ["ip", "-n", ns, "-j", "-s", "link", "show", "eth0"], check=True,
                capture_output=True, text=True).stdout)[0]["stats64"]
            out[role] = {"tx_packets": stats["tx"]["packets"],
                         "rx_packets": stats["rx"]["packets"]}
        return out

    def close(self) -> None:
        for ns in reversed(self.created):
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)
        self.created = []


def executable(name: str) -> str:
    return str(Path(sys.prefix) / "bin" / name)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="folder for the results")
    parser.add_argument("--netns", action="store_true", help="one network namespace a node")
    parser.add_argument("--duration", type=float, default=3.0, help="simulated seconds")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.netns:
        # Over the network between the namespaces (UDP; shared memory would bypass it),
        # not the one-host profile the tests' environment may name.
        # UDPv4 on every interface (the veth links), with the one-host profile's socket
        # buffers and writer heartbeat (netns_profile): with Fast DDS's defaults (the
        # system's 208 KiB buffers, a heartbeat every 3 s) the driver lost blocks of 15-140
        # odometry messages in 4 of 6 runs on 2026-12-22.
        profile = args.out / "fastdds_netns.xml"
        profile.write_text(netns_profile())
        env = {k: v for k, v in os.environ.items() if k not in ("FASTRTPS_DEFAULT_PROFILES_FILE",
                                                                "FASTDDS_BUILTIN_TRANSPORTS")}
        env.update(ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET",
                   FASTRTPS_DEFAULT_PROFILES_FILE=str(profile))
    else:
        from hexapod_common.ros.transport import default_dds_transport
        default_dds_transport()     # UDP too, on one host (hexapod_common.ros.transport)
        env = dict(os.environ)
    env["PYTHONUNBUFFERED"] = "1"
    commands = {
        "simulator": [executable("simulator"), "--ros-args", "-p", "pacing:=lockstep",
                      "-p", "state_source:=truth",
                      "-p", f"max_sim_time:={args.duration}", "-p", "watchdog_timeout:=60.0",
                      "-p", 'start_subscribers:=["joint_states:2", "odom:3", '
                            '"hexapod/foot_contacts:1"]'],
        "gait_planner": [executable("gait_planner"), "--ros-args", "-p",
                         "command_timeout:=60.0"],
        "controller": [executable("controller")],
        "driver": [sys.executable, "-c", DRIVER, str(args.out / "odom.json"),
                   str(args.duration)],
    }
    spaces = Namespaces() if args.netns else None
    procs = {}
    try:
        for role in ROLES:
            prefix = spaces.prefix(role) if spaces else []
            log = open(args.out / f"{role}.log", "w")
            procs[role] = subprocess.Popen(prefix + commands[role], stdout=log,
                                           stderr=subprocess.STDOUT, env=env,
                                           start_new_session=True)
        code = procs["driver"].wait(timeout=900)
        if spaces:
            (args.out / "links.json").write_text(json.dumps(
                {"namespaces": [spaces.lan, *spaces.names.values()],
                 "packets": spaces.packets()}, indent=1))
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGINT)
        for proc in procs.values():
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        if spaces:
            spaces.close()
    odom = json.loads((args.out / "odom.json").read_text()) if code == 0 else []
    if odom:
        print(f"{'netns' if args.netns else 'one host'}: {len(odom)} odometry messages; "
              f"x {odom[0][1]:.3f} -> {odom[-1][1]:.3f} m in {odom[-1][0] * 1e-9:.3f} s")
    return code


if __name__ == "__main__":
    sys.exit(main())
