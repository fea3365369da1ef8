"""The nodes on separate hosts: each in its own network namespace, the same walk as on one.

tools/netns_walk.py runs the simulator, planner, controller and a driver as four
processes, lockstep, once on this host and once in four network namespaces joined only by
veth links to a bridge (DDS over UDPv4, discovery range SUBNET). The walk is
deterministic, so the two runs must give the same /odom at every stamp (bit for bit); the
links' packet counters show the traffic went over them. Needs root and ``ip`` (skipped with the
reason otherwise).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
import shutil
import subprocess
import sys

import numpy as np
import pytest

pytestmark = pytest.mark.ros

SCRIPT = Path(__file__).resolve().parent.parent / "tools" / "netns_walk.py"
DURATION = 3.0      # s of simulated time


def netns_available() -> str | None:
    """Why network namespaces cannot be made here, or None."""
    if shutil.which("ip") is None:
        return "no 'ip' command (iproute2)"
    if os.geteuid() != 0:
        return "network namespaces need root (or CAP_NET_ADMIN)"
    probe = f"hxprobe{os.getpid()}"
    made = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
    if made.returncode != 0:
        return f"'ip netns add' fails here: {made.stderr.strip()}"
    subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return None


def run(out: Path, *flags: str) -> list:
    done = subprocess.run([sys.executable, str(SCRIPT), "--out", str(out), "--duration",
                           str(DURATION), *flags], capture_output=True, text=True, timeout=900)
    logs = "\n".join(p.read_text()[-1500:] for p in sorted(out.glob("*.log")))
    assert done.returncode == 0, done.stdout + done.stderr + logs
    return json.loads((out / "odom.json").read_text())


def by_stamp(odom: list) -> dict:
    """Key the odometry by stamp; a lockstep re-send of a waiting state must repeat it exactly.

    The simulator re-sends the state it waits on every ``republish_period`` (50 ms) when
    no command for it came (documented, for late subscribers): a controller slower than
    that once, at start-up or on a loaded machine, adds a copy to the driver's record
    (CI saw one at t = 0 in one run and at 1.96 s in the other, the walks identical).
    """
    out: dict = {}
    for entry in odom:
        stamp = entry[0]
        assert out.setdefault(stamp, entry) == entry, (out[stamp], entry)
    return out


@pytest.mark.skipif(netns_available() is not None, reason=str(netns_available()))
def test_nodes_in_separate_network_namespaces_walk_as_on_one_host(tmp_path):
    one_host = by_stamp(run(tmp_path / "one_host"))
    separate = by_stamp(run(tmp_path / "netns", "--netns"))
    # Every control tick's odometry arrived (500 Hz), and it is the same walk, bit for bit.
    # (It once differed by 1e-16 to 2e-11 m in the last second on slow CI runs: the
    # controller computed a re-sent state again, which moved the heading hold's set point
    # by a rounding error. It now answers a re-sent state with the torques it sent;
    # test_ros_walking's single_resend case re-sends every state.)
    assert len(separate) == len(one_host) >= int(DURATION * 500) - 1
    assert separate.keys() == one_host.keys()
    a = np.array([separate[k] for k in sorted(separate)], dtype=float)
    b = np.array([one_host[k] for k in sorted(one_host)], dtype=float)
    assert np.array_equal(a, b), np.max(np.abs(a - b))
    separate = list(separate.values())
    assert separate[-1][1] - separate[0][1] >= 0.5          # walked forward, > 0.5 m
    assert 0.12 <= separate[-1][3] <= 0.18                  # standing tall
    # The traffic crossed the links: each node sent and received over its veth (the
    # simulator one state message a topic a tick, more than 1500 packets).
    links = json.loads((tmp_path / "netns" / "links.json").read_text())
    packets = links["packets"]
    for role, counts in packets.items():
        assert counts["tx_packets"] > 100 and counts["rx_packets"] > 100, (role, counts)
    assert packets["simulator"]["tx_packets"] > 1500
    # Nothing is left behind.
    names = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    assert not any(ns in names.split() for ns in links["namespaces"]), names
