#!/usr/bin/env python3
"""Simulator benchmark: ./dev bench bench_simulator.

Side by side in one run, on the same model:
- bare ``mujoco.mj_step`` (physics steps per second, zero torque, robot standing);
- ``HexapodSim.step`` + ``state()`` (per control tick = 2 physics steps);
- the simulator node in lockstep, driven over DDS by this process answering every state
  with zero torque (state -> command round trip included).
Ratios are what to read; absolute numbers move with the machine's load.
"""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys
import time

import mujoco
import numpy as np

from hexapod_common.ros.transport import default_dds_transport
from hexapod_sim.simulator import HexapodSim, SimConfig


def bare_mujoco(seconds: float = 2.0) -> float:
    sim = HexapodSim(config=SimConfig())
    m, d = sim.model, sim.data
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(100):
            mujoco.mj_step(m, d)
        n += 100
    return n / (time.perf_counter() - t0)


def sim_class(seconds: float = 2.0) -> float:
    sim = HexapodSim(config=SimConfig())
    tau = np.zeros(18)
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        sim.step(tau)
        sim.state()
        n += 1
    return n * sim.config.substeps / (time.perf_counter() - t0)


def node_lockstep(ticks: int = 3000) -> tuple[float, float]:
    import rclpy
    from sensor_msgs.msg import JointState

    from hexapod_msgs.msg import JointTorques

    os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    default_dds_transport()         # as the nodes (hexapod_common.ros.transport)
    exe = str(Path(sys.prefix) / "bin" / "simulator")
    # From the truth (it publishes /odom itself, as before the estimator was the default).
    proc = subprocess.Popen([exe, "--ros-args", "-p", "watchdog_timeout:=60.0",
                             "-p", "state_source:=truth"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rclpy.init()
    node = rclpy.create_node("bench_simulator_driver")
    pub = node.create_publisher(JointTorques, "/hexapod/joint_torques", 10)
    seen: list[int] = []
    t_first = [0.0]

    def on_state(msg):
        stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        if not seen:
            t_first[0] = time.perf_counter()
        if not seen or seen[-1] != stamp:
            seen.append(stamp)
        cmd = JointTorques()
        cmd.header.stamp = msg.header.stamp
        cmd.effort = [0.0] * 18
        pub.publish(cmd)

    node.create_subscription(JointState, "/joint_states", on_state, 10)
    try:
        while len(seen) < ticks + 1:
            rclpy.spin_once(node, timeout_sec=1.0)
        wall = time.perf_counter() - t_first[0]
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        proc.terminate()
        proc.wait()
    sim_time = ticks * 0.002
    return ticks * 2 / wall, sim_time / wall


def main() -> None:
    bare = bare_mujoco()
    cls = sim_class()
    node_steps, node_rtf = node_lockstep()
    print("physics steps per second (1 ms steps; real-time factor = steps/s / 1000)")
    print(f"  bare mujoco.mj_step          {bare:10.0f}   RTF {bare / 1000:7.1f}")
    print(f"  HexapodSim.step + state()    {cls:10.0f}   RTF {cls / 1000:7.1f}   "
          f"{cls / bare:.2f} x bare")
    print(f"  simulator node, lockstep     {node_steps:10.0f}   RTF {node_rtf:7.1f}   "
          f"{node_steps / bare:.3f} x bare")
    per_tick_class = 2 / cls
    per_tick_node = 2 / node_steps
    overhead = per_tick_node - per_tick_class
    print(f"per control tick: class {per_tick_class * 1e6:.0f} us, node round trip "
          f"{per_tick_node * 1e6:.0f} us, node overhead {overhead * 1e6:.0f} us")


if __name__ == "__main__":
    main()
