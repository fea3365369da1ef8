#!/usr/bin/env python3
"""Walks driven from the state estimator over IMU seeds: ./dev bench estimator_seeds.

The tests run each thesis scenario from the estimator with one IMU (default noise and
biases, seed 0: test_walking, test_pendulum). A seed is one draw of the IMU's constant
biases and its noise: a walk that stands on one seed may fall on another. This runs each
scenario given (default: the fast walks, top_speed and mu06_top_speed, where it matters)
in-process from the truth and from an EstimatorBeside fed by ImuParams(seed=s) for
each seed (default 0-3), independent runs on all cores, and prints per run: whether and
when it fell, the mean speed over the scenario's window, and the estimator's velocity and
attitude RMS error in the loop (scenario.estimation).

``--substitute FIELDS`` drives the loop from the estimate's FIELDS only and the truth
for the rest (R: attitude, T: roll and pitch only, Y: heading only, v: velocity, w:
angular rate, h: height, p: position), to find which estimate makes a walk fall.
``--planner KEY=VALUE`` overrides gait planner parameters (e.g. max_step=0.08).
``--sensors FILE`` gives the walks a simulator parameter file's sensors (e.g.
config/simulator_sensors.yaml: encoders, foot switches, the IMU's timing), the seed
applied to the IMU, the encoders and the foot switches alike.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
import dataclasses
import os
from pathlib import Path
import sys

SCENARIOS = Path(__file__).resolve().parent.parent / "config" / "scenarios"


def substituted(inner, fields: str):
    """Return an estimate callable: ``inner``'s estimate for ``fields``, the truth for the rest."""
    import numpy as np

    from hexapod_vmc.core.state_estimator import Estimate

    def yaw(R):
        return float(np.arctan2(R[1, 0], R[0, 0]))

    def rot_z(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def estimate(s):
        e = inner(s)
        R = e.R_WB if "R" in fields else s.R_WB
        if "T" in fields or "Y" in fields:      # the tilt of one, the heading of the other
            tilt = e.R_WB if "T" in fields else s.R_WB
            head = e.R_WB if "Y" in fields else s.R_WB
            R = rot_z(yaw(head) - yaw(tilt)) @ tilt
        return Estimate(e.time, R, e.v_B if "v" in fields else s.v_B,
                        e.w_B if "w" in fields else s.w_B,
                        e.height if "h" in fields else float(s.p_WB[2]),
                        e.p_xy if "p" in fields else s.p_WB[:2])
    return estimate


def walk(job) -> tuple:
    name, seed, fields, planner, sensors = job
    from hexapod_bringup.scenario.estimation import EstimatorBeside
    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import load_scenario
    from hexapod_sim.sensors import RobotSensors, sensor_params

    sc = load_scenario(SCENARIOS / f"{name}.yaml")
    if planner:
        sc = dataclasses.replace(sc, planner=dataclasses.replace(sc.planner, **planner))
    imu, encoders, switches = sensor_params(sensors, (sc.imu, sc.encoders, sc.foot_switches))
    if seed is not None:
        imu, encoders, switches = (dataclasses.replace(p, seed=seed)
                                   for p in (imu, encoders, switches))
    sc = dataclasses.replace(sc, imu=imu, encoders=encoders, foot_switches=switches)
    if seed is None:
        metrics, _ = run_inprocess(sc)
        return job, metrics, None
    # The loop's joint readings and switches are these sensors' too (run_inprocess).
    beside = EstimatorBeside(sensors=RobotSensors(sc.simulator.control_period, imu, encoders,
                                                  switches))
    metrics, _ = run_inprocess(sc, estimate=substituted(beside, fields) if fields else beside)
    return job, metrics, beside.figures(sc.settle_time)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", default=["top_speed", "mu06_top_speed"])
    parser.add_argument("--seeds", default="0,1,2,3", help="IMU seeds (comma separated)")
    parser.add_argument("--substitute", default="",
                        help="the estimate's fields the loop uses (R T Y v w h p; "
                             "default: all)")
    parser.add_argument("--planner", action="append", default=[],
                        help="gait planner parameter KEY=VALUE (repeatable)")
    parser.add_argument("--sensors", type=Path, default=None,
                        help="a simulator parameter file whose imu.*, encoders.* and "
                             "foot_switches.* the walks take")
    args = parser.parse_args()
    sensors = {}
    if args.sensors is not None:
        import yaml

        for node in yaml.safe_load(args.sensors.read_text()).values():
            sensors.update(node.get("ros__parameters", {}))
    planner = {}
    for item in args.planner:
        key, _, value = item.partition("=")
        planner[key] = float(value)
    seeds = [None] + [int(s) for s in args.seeds.split(",") if s]
    jobs = [(name, seed, args.substitute, planner, sensors) for name in args.scenarios
            for seed in seeds]
    print(f"{len(jobs)} runs on {os.cpu_count()} cores; planner overrides {planner or 'none'};"
          f" estimate fields used: {args.substitute or 'all'}; sensors "
          f"{args.sensors or 'exact joints and switches'}")
    print(f"{'scenario':<18} {'source':<10} {'fell at [s]':>11} {'speed [m/s]':>11} "
          f"{'vel RMS [m/s]':>13} {'att RMS [rad]':>13}")
    with ProcessPoolExecutor() as pool:
        for (name, seed, *_), m, f in pool.map(walk, jobs):
            fell = f"{m['fell_at']:.2f}" if m["fell"] else "-"
            source = "truth" if seed is None else f"seed {seed}"
            vel = f"{f['velocity_rms']:.4f}" if f else "-"
            att = f"{f['attitude_rms']:.4f}" if f else "-"
            print(f"{name:<18} {source:<10} {fell:>11} {m['speed_mean']:>11.3f} {vel:>13} "
                  f"{att:>13}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
