#!/usr/bin/env python3
"""Realtime soak: ./dev bench soak_realtime [--minutes M] [--busy 0 2] [--state-source S ...].

Options also: ``--sched-priority P``, ``--repeat N``, ``--sync-tolerance S``, ``--logs DIR``,
``--reset-period S``.

Runs the simulator (``pacing:=realtime``) and the loop for ``--minutes`` of wall time
while this script walks the robot through a repeating command pattern (forward, turning,
sideways, backward, standing; 60 s a round), once per value of ``--busy``: with that many
busy loops (``while True: pass`` processes at normal priority) competing for the cores.
The loop is, per value of ``--state-source``: ``truth``, the gait planner and the
controller as two processes from the simulator's true state; ``estimator``, hexapod_vmc's
onboard process (state estimator, planner and controller) from the simulator's sensors
(the small robot's, the simulator's default). With several sources or ``--repeat`` the
runs are interleaved (truth, estimator, truth, ...) so that both meet the same machine.
The nodes run with their own default scheduling unless ``--sched-priority`` is given
(0: normal scheduling).

Printed per run: falls (the body below FALL_HEIGHT or tilted more than FALL_TILT, from
/ground_truth/odom, the same for either source), the share of control ticks whose torques
were late (computed from an older state) or missing (none arrived in time), from the
simulator's final counts, the torque commands the simulator took per tick (1.00: each state
answered once; a re-sent state's second answer adds to it), the longest run of ticks
without a new command and the longest gap between two ticks, the /diagnostics levels seen,
each node's RSS growth from the end of the warm-up (WARMUP s) to the end, each process's
CPU share of a core over the run (/proc/PID/stat; near 1.0 a process is saturated), and how
often the loop degraded (from /diagnostics: states the planner or the controller skipped
because newer ones were complete, states the planner left out because their body state
never came, plans the controller substituted). The run starts once
the controller's first torques are seen. A fall ends nothing: the simulator is reset
through its service and the run goes on, so every fall of the run is counted (once: the
next one counts after the body has stood again for UP_TIME).

With ``--reset-period S`` (0: none) the script also resets the simulator through the same
service every S seconds of the run (at most once a round), RESET_AT seconds into a round of
the pattern, while the 0.3 m/s forward command is in force: the robot starts again from its
initial pose under a walking command. Printed: the resets made and the falls within
AFTER_RESET seconds of one (each also counts among the falls).
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
import re
import shutil
import subprocess
import sys
import tempfile
import time

FALL_HEIGHT = 0.08      # [m] body origin above the floor
FALL_TILT = 0.7         # [rad] roll or pitch
UP_HEIGHT = 0.12        # [m] standing again after a reset: above this ...
UP_TIME = 1.0           # [s] ... upright for this long (late /tf of the fall do not count)
WARMUP = 30.0           # [s] wall time before the first RSS sample
#: (duration [s], speed [m/s], heading [rad], turn rate [rad/s]); repeated
PATTERN = [(12.0, 0.3, 0.0, 0.0), (12.0, 0.3, 0.0, 0.3), (12.0, 0.2, math.pi / 2, 0.0),
           (12.0, 0.2, math.pi, 0.0), (12.0, 0.0, 0.0, 0.0)]
ROUND = sum(p[0] for p in PATTERN)
RESET_AT = 5.0          # [s] into a round: walking forward at 0.3 m/s (PATTERN[0])
AFTER_RESET = 30.0      # [s] a fall this soon after a planned reset counts against it


def command_at(t: float) -> tuple[float, float, float]:
    t = t % ROUND
    for dur, speed, heading, turn in PATTERN:
        if t < dur:
            return speed, heading, turn
        t -= dur
    return 0.0, 0.0, 0.0


def now_up(z: float, up_z: float) -> bool:
    """Whether the body stands again after a reset (a fall counts once, however long)."""
    return z > UP_HEIGHT and up_z > math.cos(0.2)


def rss_kib(pid: int) -> int:
    text = Path(f"/proc/{pid}/status").read_text()
    return int(re.search(r"VmRSS:\s+(\d+)", text).group(1))


def cpu_s(pid: int) -> float:
    """Return the CPU time [s] a process has used (user + system, /proc/PID/stat)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def busy_loops(n: int) -> list[subprocess.Popen]:
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def reset_due(t: float, period: float, done: int) -> bool:
    """Whether the run's next planned reset (the ``done``-th, from 0) is due at ``t`` [s].

    The k-th falls RESET_AT s into the first round that starts at or after k * ``period``
    (k from 1), so that it comes under the forward command; at most one a round (a period
    shorter than a round is a round); ``period`` 0: never.
    """
    if period <= 0:
        return False
    k = done + 1
    return t >= math.ceil(k * max(period, ROUND) / ROUND - 1e-9) * ROUND + RESET_AT


def soak(minutes: float, busy: int, prio: int | None, keep: Path | None = None,
         sync_tolerance: float = 0.0, source: str = "truth", reset_period: float = 0.0) -> dict:
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    import rclpy
    from std_srvs.srv import Trigger

    from hexapod_msgs.msg import JointTorques, WalkCommand

    exe = lambda n: str(Path(sys.prefix) / "bin" / n)  # noqa: E731
    sched = lambda p: [] if prio is None else ["-p", f"sched_priority:={p}"]  # noqa: E731
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    result: dict = dict(busy=busy, source=source, falls=0, levels=set(), fall_times=[],
                        degraded={}, reset_times=[], falls_after_reset=0)
    controller_args = ["-p", f"sync_tolerance:={sync_tolerance}", *sched(prio)]
    if source == "truth":
        loop = {"gait_planner": [exe("gait_planner"), "--ros-args",
                                 *sched(None if prio is None else max(0, prio - 5))],
                "controller": [exe("controller"), "--ros-args", *controller_args]}
    else:       # the three nodes in one process, at the controller's priority
        loop = {"onboard": [exe("onboard"), "--ros-args", *controller_args]}
    loop["simulator"] = [exe("simulator"), "--ros-args", "-p", "pacing:=realtime",
                         "-p", f"state_source:={source}", *sched(prio)]
    with tempfile.TemporaryDirectory() as tmp:
        logs = {n: open(Path(tmp) / f"{n}.log", "w") for n in loop}
        procs = {n: subprocess.Popen(cmd, stdout=logs[n], stderr=subprocess.STDOUT, env=env)
                 for n, cmd in loop.items()}
        rclpy.init()
        node = rclpy.create_node("soak_driver")
        pub = node.create_publisher(WalkCommand, "/hexapod/walk_command", 10)
        reset = node.create_client(Trigger, "/hexapod/reset")
        state = dict(fallen=False, last_truth=0.0, up_since=math.inf, torques=False)

        def on_truth(msg: Odometry) -> None:
            q, z = msg.pose.pose.orientation, msg.pose.pose.position.z
            # The body's up axis in the world: z component = cos(roll) cos(pitch).
            up_z = 1.0 - 2.0 * (q.x * q.x + q.y * q.y)
            state["last_truth"] = time.monotonic()
            if not now_up(z, up_z):
                state["up_since"] = math.inf
            elif state["fallen"]:
                state["up_since"] = min(state["up_since"], time.monotonic())
                if time.monotonic() - state["up_since"] > UP_TIME:
                    state["fallen"] = False     # standing again after the reset
            if (z < FALL_HEIGHT or up_z < math.cos(FALL_TILT)) and not state["fallen"]:
                state["fallen"] = True
                result["falls"] += 1
                t_fall = time.monotonic() - t0
                result["fall_times"].append(round(t_fall, 1))
                if result["reset_times"] and t_fall - result["reset_times"][-1] <= AFTER_RESET:
                    result["falls_after_reset"] += 1
                reset.call_async(Trigger.Request())

        def on_diag(msg: DiagnosticArray) -> None:
            for st in msg.status:
                if st.name.startswith("hexapod_vmc"):
                    node_name = st.name.rsplit("/", 1)[-1]
                    for kv in st.values:
                        if kv.key in ("older states skipped", "plans substituted",
                                      "states without a body state skipped"):
                            result["degraded"][f"{node_name}: {kv.key}"] = int(kv.value)
                if st.name.startswith("hexapod_sim"):
                    lvl = st.level if isinstance(st.level, int) else st.level[0]
                    result["levels"].add({0: "OK", 1: "WARN", 2: "ERROR"}.get(lvl, str(lvl)))

        node.create_subscription(Odometry, "/ground_truth/odom", on_truth, 10)
        torque_sub = node.create_subscription(
            JointTorques, "/hexapod/joint_torques", lambda _: state.update(torques=True), 10)
        node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
        loops = []
        t0 = time.monotonic()
        rss0: dict[str, int] = {}
        try:
            # Wait for the control loop (the controller's first torques), then load the
            # machine.
            while time.monotonic() - t0 < 180 and not (state["last_truth"] and state["torques"]):
                rclpy.spin_once(node, timeout_sec=0.1)
            node.destroy_subscription(torque_sub)   # 500 Hz: not for this process to read
            loops = busy_loops(busy)
            t0 = time.monotonic()
            cpu0 = {n: cpu_s(p.pid) for n, p in procs.items()}
            end = t0 + 60.0 * minutes
            last_pub = 0.0
            while time.monotonic() < end:
                now = time.monotonic()
                if now - last_pub >= 0.1:
                    speed, heading, turn = command_at(now - t0)
                    pub.publish(WalkCommand(speed=speed, heading=heading, turn_rate=turn))
                    last_pub = now
                if reset_due(now - t0, reset_period, len(result["reset_times"])):
                    # A planned reset under the walking command (module docstring).
                    result["reset_times"].append(round(now - t0, 1))
                    reset.call_async(Trigger.Request())
                if not rss0 and now - t0 > WARMUP:
                    rss0 = {n: rss_kib(p.pid) for n, p in procs.items()}
                rclpy.spin_once(node, timeout_sec=0.02)
            rss1 = {n: rss_kib(p.pid) for n, p in procs.items()}
            cpu = {n: cpu_s(p.pid) - cpu0[n] for n, p in procs.items()}
            wall = time.monotonic() - t0
        finally:
            for p in loops:
                p.kill()
            node.destroy_node()
            rclpy.try_shutdown()
            for p in procs.values():
                p.terminate()
            for p in procs.values():
                try:
                    p.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    p.kill()
            for f in logs.values():
                f.close()
        text = (Path(tmp) / "simulator.log").read_text()
        if keep is not None:
            keep.mkdir(parents=True, exist_ok=True)
            for n in logs:
                shutil.copy(Path(tmp) / f"{n}.log", keep / f"{source}_busy{busy}_{n}.log")
    m = re.search(r"ticks=(\d+), commands=(\d+), rejected=\d+, late=(\d+), missing=(\d+)",
                  text)
    ticks, commands, late, missing = (int(g) for g in m.groups()) if m else (0, 0, 0, 0)
    gaps = re.search(r"longest_missing_run=(\d+), longest_tick_gap_ms=(\d+)", text)
    result.update(gaps=[int(g) for g in gaps.groups()] if gaps else None)
    # CPU per wall second of the run: 1.0 is one core's worth (SCHED_FIFO nodes cannot
    # take more than the cores give; near 1.0 a node is saturated).
    result.update(cpu_share={n: round(c / wall, 2) for n, c in cpu.items()})
    result.update(ticks=ticks, commands=commands, late=late, missing=missing,
                  rss_growth_kib={n: rss1[n] - rss0.get(n, rss1[n]) for n in rss1})
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--busy", type=int, nargs="+", default=[0, 2],
                        help="busy loops per run (one run per value)")
    parser.add_argument("--sched-priority", type=int, default=None,
                        help="every node's sched_priority (default: the nodes' own default)")
    parser.add_argument("--sync-tolerance", type=float, default=0.0,
                        help="the controller's sync_tolerance [s] (default: 0, the "
                             "controller's own default)")
    parser.add_argument("--state-source", nargs="+", choices=("truth", "estimator"),
                        default=["truth"], help="the loop's state (one run per value)")
    parser.add_argument("--repeat", type=int, default=1,
                        help="runs per busy value and source, interleaved")
    parser.add_argument("--logs", type=Path, default=None,
                        help="keep the nodes' logs in this folder")
    parser.add_argument("--reset-period", type=float, default=0.0,
                        help="reset the simulator under the 0.3 m/s command every S s of the "
                             "run (0: only after falls)")
    args = parser.parse_args()
    os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    from hexapod_common.ros.transport import default_dds_transport
    default_dds_transport()             # as the nodes (hexapod_common.ros.transport)
    sched = "nodes' default" if args.sched_priority is None else str(args.sched_priority)
    for busy in args.busy:
        for _ in range(args.repeat):
            for source in args.state_source:
                r = soak(args.minutes, busy, args.sched_priority, args.logs,
                         args.sync_tolerance, source, args.reset_period)
                print(summary(r, args.minutes, sched), flush=True)


def summary(r: dict, minutes: float, sched: str) -> str:
    n = max(r["ticks"], 1)
    rss = ", ".join(f"{k} {v / 1024:+.2f} MB" for k, v in r["rss_growth_kib"].items())
    return (f"{minutes:g} min realtime walking from the {r['source']}, {r['busy']} busy "
            f"loops, scheduling {sched}: falls {r['falls']} {r['fall_times']}; ticks "
            f"{r['ticks']}, torque commands per tick {r['commands'] / n:.2f}, late "
            f"{100 * r['late'] / n:.2f} %, missing "
            f"{100 * r['missing'] / n:.2f} %; longest run without a new command / tick gap "
            f"{r['gaps']} ticks / ms; diagnostics {sorted(r['levels'])}; RSS growth {rss}; "
            f"degraded ticks {r['degraded']}; CPU share of a core {r['cpu_share']}"
            + (f"; planned resets {len(r['reset_times'])} {r['reset_times']}, falls within "
               f"{AFTER_RESET:g} s of one {r['falls_after_reset']}" if r["reset_times"] else ""))

if __name__ == "__main__":
    main()
