#!/usr/bin/env python3
"""Walking benchmark: ./dev bench bench_walking [--seconds 20].

The same straight-walking scenario (0.3 m/s) three ways, side by side in one run:
  1. bare MuJoCo stepping with zero torque (mj_step only), best of 3 runs;
  2. the in-process backend (simulator class + gait planner + controller, one loop;
     without the state estimator it scores beside a run from the truth), best of 3 runs;
  3. the ros backend in lockstep (simulator, planner, controller as three processes), and
     the same with the planner and controller driven from the state_estimator node
     (options.estimator: the simulator and the onboard process, estimator + planner +
     controller), each with normal scheduling and under SCHED_FIFO,
     interleaved, best of --ros-repeats runs each;
plus the controller's per-tick compute time (planner + controller, median and p99) beside
the state estimator's (hexapod_vmc.core.state_estimator, fed a noisy IMU) and,
in realtime mode, the fraction of control ticks whose torques arrived late. The ros
runs are made twice: with normal scheduling and with the nodes under SCHED_FIFO
(``--sched-priority``, default 20; needs root / CAP_SYS_NICE, skipped otherwise).
Real-time factor = simulated time / wall time.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import re
import subprocess
import sys
import tempfile
import time

import mujoco
import numpy as np

from hexapod_bringup.scenario.inprocess import run_inprocess
from hexapod_bringup.scenario.ros_backend import run_ros
from hexapod_bringup.scenario.spec import load_scenario
from hexapod_common.conversions import quat_wxyz_to_xyzw
from hexapod_common.robot_config import RobotConfig
from hexapod_common.ros.node_main import sched_fifo_permitted
from hexapod_common.ros.transport import default_dds_transport
from hexapod_sim.sensors import Imu
from hexapod_sim.simulator import HexapodSim, SimConfig
from hexapod_vmc.core.gait_planner import GaitParams, GaitPlanner, gait_profile
from hexapod_vmc.core.measurement import measurement_from_state
from hexapod_vmc.core.state_estimator import StateEstimator
from hexapod_vmc.core.walking_controller import WalkingController

REPEATS = 3         # runs of the bare and in-process cases; the best is reported

SCENARIO = """
name: bench_walk
duration: {duration}
settle_time: 1.0
timeline:
  - {{t: 0.0, speed: 0.3, heading: 0.0, turn_rate: 0.0}}
"""


def bare(seconds: float) -> float:
    sim = HexapodSim()
    m, d = sim.model, sim.data
    steps = int(seconds / m.opt.timestep)
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(m, d)
    return seconds / (time.perf_counter() - t0)


def controller_tick_times(seconds: float = 4.0, params=None,
                          resend: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Per-tick compute times [s]: (planner + controller, the state estimator), same ticks.

    ``params``: the planner's GaitParams (the defaults when None). The 0.3 m/s command is
    sent again every tick, as a command stream does (the planner stands the robot up once
    no command came for command_timeout, 0.5 s); ``resend`` False: sent once at the start
    (the robot walks 0.5 s, then stands: how this was measured before 2026-12-25).
    """
    robot = RobotConfig()
    sim = HexapodSim(robot, SimConfig())
    planner, ctl = GaitPlanner(robot, params), WalkingController(robot)
    estimator, imu = StateEstimator(robot), Imu()
    planner.set_command(0.3, 0.0, 0.0, 0.0)
    times, est_times, previous = [], [], None
    for _ in range(int(seconds / 0.002)):
        s = sim.state()
        t = s.stamp_ns * 1e-9
        if resend:
            planner.set_command(0.3, 0.0, 0.0, t)
        meas = measurement_from_state(t, s.q, s.qd, s.p_WB[2], quat_wxyz_to_xyzw(s.quat_WB),
                                      s.v_B, s.w_B, s.contact, s.p_WB[:2])
        t0 = time.perf_counter()
        plan = planner.update(meas)
        out = ctl.update(meas, plan)
        times.append(time.perf_counter() - t0)
        gyro, accel = imu.read(previous, s)
        previous = s
        t0 = time.perf_counter()
        estimator.update(t, s.q, s.qd, s.contact, gyro, accel)
        est_times.append(time.perf_counter() - t0)
        sim.step(out.torques)
    return np.array(times), np.array(est_times)


def realtime_lateness(seconds: float, prio: int = 0) -> tuple[int, int, int]:
    """Return (ticks, late, missing) of a realtime-paced run of the three nodes.

    (ticks, late, missing) of a realtime-paced run of the three nodes (SCHED_FIFO priority ``prio``
    for the simulator and controller, prio - 5 for the planner).
    """
    exe = lambda n: str(Path(sys.prefix) / "bin" / n)  # noqa: E731
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    # Always explicit: the nodes' own default is SCHED_FIFO where permitted.
    sched = lambda p: ["-p", f"sched_priority:={p if prio else 0}"]  # noqa: E731
    with tempfile.TemporaryDirectory() as tmp:
        logs = [open(Path(tmp) / f"{n}.log", "w") for n in ("p", "c", "s")]
        procs = [subprocess.Popen([exe("gait_planner"), "--ros-args", *sched(max(1, prio - 5))],
                                  stdout=logs[0], stderr=subprocess.STDOUT, env=env),
                 subprocess.Popen([exe("controller"), "--ros-args", "-p", "sync_tolerance:=0.01",
                                   *sched(prio)],
                                  stdout=logs[1], stderr=subprocess.STDOUT, env=env)]
        time.sleep(2.0)
        sim = subprocess.Popen([exe("simulator"), "--ros-args", "-p", "pacing:=realtime",
                                "-p", "state_source:=truth",
                                "-p", f"max_sim_time:={seconds}", "-p", "watchdog_timeout:=1.0",
                                *sched(prio)],
                               stdout=logs[2], stderr=subprocess.STDOUT, env=env)
        sim.wait(timeout=seconds * 10 + 120)
        for p in procs:
            p.terminate()
            p.wait()
        text = (Path(tmp) / "s.log").read_text()
    m = re.search(r"ticks=(\d+), commands=\d+, rejected=\d+, late=(\d+), missing=(\d+)", text)
    return (int(m.group(1)), int(m.group(2)), int(m.group(3))) if m else (0, 0, 0)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--ros-repeats", type=int, default=3,
                        help="runs of each ros case, interleaved; the best is reported (0: "
                             "no ros runs and no realtime runs: the in-process figures only)")
    parser.add_argument("--sched-priority", type=int, default=20,
                        help="SCHED_FIFO priority of the second ros runs (0: skip them)")
    args = parser.parse_args()
    os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    default_dds_transport()         # as the nodes (hexapod_common.ros.transport)
    prio = args.sched_priority if args.sched_priority and sched_fifo_permitted() else 0
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench_walk.yaml"
        path.write_text(SCENARIO.format(duration=args.seconds))
        sc = load_scenario(path)
        # The in-process rows are best of REPEATS runs (as timeit reports): on a shared
        # machine noise only ever slows a run down. The ros runs are made once each.
        rtf_bare = max(bare(args.seconds) for _ in range(REPEATS))
        m_in = max((run_inprocess(sc, score_estimator=False)[0] for _ in range(REPEATS)),
                   key=lambda m: m["real_time_factor"])
        est_path = Path(tmp) / "bench_walk_estimator.yaml"
        est_path.write_text(SCENARIO.format(duration=args.seconds)
                            + "options: {estimator: true}\n")
        sc_est = load_scenario(est_path)
        # The ros runs, interleaved (a slow spell of the machine then hits every kind alike),
        # best of --ros-repeats each: the truth (three processes) and the estimator (two), with
        # normal scheduling and under SCHED_FIFO (the nodes' default where permitted).
        kinds = [("ros", sc, 0), ("est", sc_est, 0)]
        if prio:
            kinds += [("fifo", sc, prio), ("est_fifo", sc_est, prio)]
        runs: dict[str, list[dict]] = {k: [] for k, _, _ in kinds}
        for r in range(args.ros_repeats):
            for key, scen, p in kinds:
                runs[key].append(run_ros(scen, Path(tmp) / f"{key}_{r}", sched_priority=p)[0])
        best = {k: max(v, key=lambda m: m["real_time_factor"]) for k, v in runs.items() if v}
        m_ros, m_est = best.get("ros"), best.get("est")
        m_fifo, m_est_fifo = best.get("fifo"), best.get("est_fifo")
    ticks, est_ticks = controller_tick_times()
    thesis_ticks, _ = controller_tick_times(params=gait_profile("thesis"))
    # The gait engine's gaits (ripple: 0.25 m/s, wave: 0.13 m/s, their top speeds; the
    # command of 0.3 m/s is limited to them), the same ticks otherwise.
    gait_ticks = {g: controller_tick_times(params=GaitParams(gait=g))[0]
                  for g in ("ripple", "wave")}
    print(f"{args.seconds:.0f} s straight walking at 0.3 m/s; real-time factor (sim / wall; "
          f"bare and in-process: best of {REPEATS} runs; ros: best of {args.ros_repeats}, "
          "interleaved):")
    print(f"  bare MuJoCo, zero torque      {rtf_bare:8.1f}")
    print(f"  in-process backend            {m_in['real_time_factor']:8.1f}   "
          f"({m_in['real_time_factor'] / rtf_bare:.3f} x bare)")
    physics_tick = 0.002 / rtf_bare     # [s] of bare MuJoCo per control tick (two mj_steps)
    if m_ros is None:
        print("  ros backend                   (skipped: --ros-repeats 0)")
    else:
        print_ros_rows(m_in, m_ros, m_est, m_fifo, m_est_fifo, runs, prio)
    print_tick_rows(ticks, thesis_ticks, gait_ticks, est_ticks, physics_tick)
    late_pct = {}
    for label, p in (("normal scheduling", 0), (f"SCHED_FIFO {prio}", prio)):
        if m_ros is None or (label != "normal scheduling" and not prio):
            continue
        n, late, missing = realtime_lateness(min(args.seconds, 10.0), p)
        if n:
            print(f"realtime mode, {label}, {n} ticks: late {late} ({100 * late / n:.1f} %), "
                  f"missing {missing} ({100 * missing / n:.1f} %)")
            late_pct[label] = 100 * (late + missing) / n
    # The issues' targets on this machine, each as measured above (late ticks: torques
    # for an older state, or none, when the tick came).
    verdict = lambda ok: "met" if ok else "NOT met"  # noqa: E731
    print("targets:")
    print(f"  in-process >= 15x real time{'':20s}{m_in['real_time_factor']:6.1f}      "
          f"{verdict(m_in['real_time_factor'] >= 15)}")
    ratio = m_in["real_time_factor"] / rtf_bare
    print(f"  in-process >= 0.45 x bare MuJoCo{'':15s}{ratio:6.3f}      {verdict(ratio >= 0.45)}")
    onboard = (np.median(ticks) + np.median(est_ticks)) / physics_tick
    print(f"  planner + controller + estimator <= 1.0 x a tick's physics {onboard:5.2f}      "
          f"{verdict(onboard <= 1.0)}")
    rows = [] if m_ros is None else [("normal scheduling", m_ros["real_time_factor"]),
                                     ("from the estimator", m_est["real_time_factor"])]
    if m_fifo is not None:
        rows.append((f"SCHED_FIFO {prio}", m_fifo["real_time_factor"]))
        rows.append((f"estimator, SCHED_FIFO {prio}", m_est_fifo["real_time_factor"]))
    for label, rtf in rows:
        print(f"  ros lockstep >= 1.5x, {label:25s} {rtf:6.2f}      {verdict(rtf >= 1.5)}")
    for label, pct in late_pct.items():
        print(f"  realtime late < 1 %, {label:26s} {pct:6.2f} %    {verdict(pct < 1.0)}")


def print_ros_rows(m_in, m_ros, m_est, m_fifo, m_est_fifo, runs, prio) -> None:
    """Print the ros backend's real-time factors beside the in-process one's."""
    print(f"  ros backend, lockstep         {m_ros['real_time_factor']:8.2f}   "
          f"({m_ros['real_time_factor'] / m_in['real_time_factor']:.3f} x in-process)")
    print(f"  ros lockstep, from estimator  {m_est['real_time_factor']:8.2f}   "
          f"({m_est['real_time_factor'] / m_ros['real_time_factor']:.3f} x from the truth; "
          "four nodes, two processes)")
    if m_fifo is not None:
        print(f"  ros lockstep, SCHED_FIFO {prio:2d}   {m_fifo['real_time_factor']:8.2f}   "
              f"({m_fifo['real_time_factor'] / m_ros['real_time_factor']:.2f} x normal "
              f"scheduling)")
        print(f"  ros lockstep, SCHED_FIFO, est. {m_est_fifo['real_time_factor']:8.2f}   "
              f"({m_est_fifo['real_time_factor'] / m_fifo['real_time_factor']:.3f} x from the "
              "truth under SCHED_FIFO; four nodes)")
        each = "; ".join(f"{k} " + " ".join(f"{m['real_time_factor']:.2f}" for m in v)
                         for k, v in runs.items())
        print(f"  every run's real-time factor: {each}")
    else:
        print("  ros lockstep, SCHED_FIFO      (skipped: not permitted or --sched-priority 0)")
    same = m_in["displacement"] == m_ros["displacement"] and (
        m_fifo is None or m_fifo["displacement"] == m_in["displacement"])
    print(f"  same metrics all backends:    {same}")


def print_tick_rows(ticks, thesis_ticks, gait_ticks, est_ticks, physics_tick) -> None:
    """Print the per-tick compute times (medians, p99) and their ratio to the physics."""
    print(f"planner + controller per tick: median {np.median(ticks) * 1e6:.0f} us, "
          f"p99 {np.percentile(ticks, 99) * 1e6:.0f} us; the thesis profile's planner "
          f"(no ground following, swing reflexes or capture step): median "
          f"{np.median(thesis_ticks) * 1e6:.0f} us, p99 "
          f"{np.percentile(thesis_ticks, 99) * 1e6:.0f} us (defaults / thesis "
          f"{np.median(ticks) / np.median(thesis_ticks):.2f})")
    print("  per gait (defaults): tripod " + ", ".join(
        [f"median {np.median(ticks) * 1e6:.0f} us"] + [
            f"{g} median {np.median(v) * 1e6:.0f} us, p99 {np.percentile(v, 99) * 1e6:.0f} us "
            f"({np.median(v) / np.median(ticks):.2f} x tripod)" for g, v in gait_ticks.items()]))
    print(f"state estimator per tick: median "
          f"{np.median(est_ticks) * 1e6:.0f} us, p99 {np.percentile(est_ticks, 99) * 1e6:.0f} us "
          f"({np.median(est_ticks) / np.median(ticks):.2f} x planner + controller)")
    print(f"bare MuJoCo per control tick (two mj_steps, from its row above): "
          f"{physics_tick * 1e6:.0f} us; planner + controller + estimator "
          f"{(np.median(ticks) + np.median(est_ticks)) / physics_tick:.2f} x it")


if __name__ == "__main__":
    main()
