"""The main job: the thesis' Fig. 6-2 walk through the ROS 2 nodes.

Run as ``./dev demo`` or ``ros2 run hexapod_bringup hexapod_demo``.

Starts the simulator, gait planner, controller and bag recorder as four processes (ROS 2
over DDS, lockstep), drives the Fig. 6-2 speed steps (0.2 -> 0.4 -> 0.5 m/s) and leaves in
``results/demo/`` of the current folder (or --out):
  fig6_2_straight_steps/metrics.json   metrics (speed, turn rate, z, roll, pitch, steps ...)
  fig6_2_straight_steps/bag/           rosbag2 bag (MCAP) of all the project's topics
  fig6_2_straight_steps/plot.png       thesis-style figure drawn from the bag
  fig6_2_straight_steps/timeseries.csv one row per control tick
  fig6_2_straight_steps/logs/          the nodes' logs
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import sys


def main(argv: list[str] | None = None) -> int:
    from hexapod_common import config_file

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/demo",
                        help="results folder (default: results/demo in the current folder)")
    parser.add_argument("--scenario", help="scenario file (default: the installed "
                        "fig6_2_straight_steps.yaml of hexapod_bringup)")
    args = parser.parse_args(argv)
    if args.scenario is None:
        args.scenario = str(config_file("hexapod_bringup", "scenarios/fig6_2_straight_steps.yaml"))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    from hexapod_bringup.scenario.cli import main as scenario_main

    code = scenario_main(["run", args.scenario, "--out", args.out, "--backend", "ros", "--bag"])
    if code != 0:
        return code             # the scenario tool said what went wrong
    name = Path(args.scenario).stem
    out = Path(args.out) / name
    metrics = json.loads((out / "metrics.json").read_text())
    print(f"\ndemo: {'the robot FELL' if metrics['fell'] else 'walked'} "
          f"{metrics['displacement']:.2f} m in {metrics['sim_time']:.1f} s of simulated time")
    for seg in metrics["segments"]:
        print(f"  commanded {seg['command'][0]:.2f} m/s -> measured {seg['speed_mean']:.3f} m/s"
              f" (z {seg['z_min']:.3f}-{seg['z_max']:.3f} m, roll rms {seg['roll_rms']:.3f} rad)")
    print(f"results: {out}/ (metrics.json, bag/, plot.png, timeseries.csv, logs/)")
    return code


if __name__ == "__main__":
    sys.exit(main())
