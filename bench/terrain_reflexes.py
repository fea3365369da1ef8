#!/usr/bin/env python3
"""How often the terrain settings act: ./dev bench terrain_reflexes [--scenarios].

Walks each terrain course at 0.3 m/s (in-process, deterministic; one process per run on
all cores) with the gait planner settings of config/gait_planner_terrain.yaml (ground
following, the swing reflexes of core/swing_reflexes.py, a 4.5 cm step) and prints per
course: fall, the far x reached, mean speed, and the reflexes' counters: toe stubs
detected, swings ended by an early touchdown, and the share of swing-foot ticks held by
lift first or retracting from a stub, and of Down foot-ticks searching downward.

With ``--scenarios`` it also runs every file in config/scenarios with the same settings
and prints fall, mean speed and turn rate beside the file's own (thesis) settings.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
import dataclasses
import math
import os
from pathlib import Path
import sys

import yaml

ROOT = Path(__file__).resolve().parent.parent
TERRAIN_FILE = ROOT / "config" / "gait_planner_terrain.yaml"
SCENARIOS = ROOT / "config" / "scenarios"
#: (label, limits.py course name, value, heading [rad], speed [m/s]); None: flat ground.
COURSES = [("step up 4 cm", "step up", 0.04, 0.0, 0.3),
           ("step down 4 cm", "step down", 0.04, 0.0, 0.3),
           ("obstacle 3 cm", "obstacle", 0.03, 0.0, 0.3),
           ("stairs 3 x 3 cm", "stairs (3)", 0.03, 0.0, 0.3),
           ("rough +-2 cm", "rough ground", 0.02, 0.0, 0.3),
           ("slope 15 deg", "slope", 15.0, 0.0, 0.3),
           ("cross slope 10 deg", "cross slope", 10.0, 0.0, 0.3),
           ("flat, forward", None, 0.0, 0.0, 0.3),
           ("flat, sideways", None, 0.0, math.pi / 2, 0.2)]


def terrain_settings() -> dict:
    return yaml.safe_load(TERRAIN_FILE.read_text())["/**/gait_planner"]["ros__parameters"]


def course(job):
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import limits

    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import Scenario, Segment, Step
    from hexapod_sim.simulator import SimConfig
    from hexapod_vmc.core.gait_planner import GaitParams

    label, name, value, heading, speed = job
    sim, duration, far = ({}, 8.0, None) if name is None else limits._course(name, value)
    sc = Scenario(name=label, description="", duration=duration, settle_time=2.0,
                  segments=(Segment(0.0, {"speed": Step(speed), "heading": Step(heading),
                                          "turn_rate": Step(0.0)}),),
                  simulator=SimConfig(**sim),
                  planner=dataclasses.replace(GaitParams(), **terrain_settings()))
    out: list = []
    m, a = run_inprocess(sc, sim_out=out, score_estimator=False)
    r = out[1].reflexes
    share = lambda n, d: 100.0 * n / d if d else 0.0          # noqa: E731
    return (label, m["fell"], float(a["x"].max()), far, m["speed_mean"], r.stubs, r.early,
            share(r.held_ticks, r.swing_ticks), share(r.stubbed_ticks, r.swing_ticks),
            share(r.searching_ticks, r.down_ticks))


def scenario(job):
    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import load_scenario

    name, terrain = job
    sc = load_scenario(SCENARIOS / f"{name}.yaml")
    if terrain:
        sc = dataclasses.replace(sc, planner=dataclasses.replace(sc.planner,
                                                                 **terrain_settings()))
    m, _ = run_inprocess(sc, score_estimator=False)
    return name, terrain, m["fell"], m["speed_mean"], m["turn_rate_mean"]


def main(argv: list[str]) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog="terrain_reflexes",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--scenarios", action="store_true",
                        help="also every file in config/scenarios, beside its own settings")
    args = parser.parse_args(argv)
    print(f"settings: {TERRAIN_FILE.relative_to(ROOT)} {terrain_settings()}")
    with ProcessPoolExecutor(os.cpu_count()) as pool:
        rows = list(pool.map(course, COURSES))
        print(f"{'course':20s} {'fell':>5s} {'x max':>6s} {'far':>5s} {'speed':>6s} "
              f"{'stubs':>5s} {'early':>5s} {'held %':>7s} {'stub %':>7s} {'search %':>8s}")
        for label, fell, xmax, far, v, stubs, early, held, stubbed, search in rows:
            far_s = f"{far:5.2f}" if far is not None else "    -"
            print(f"{label:20s} {str(bool(fell)):>5s} {xmax:6.2f} {far_s} {v:6.3f} "
                  f"{stubs:5d} {early:5d} {held:7.1f} {stubbed:7.1f} {search:8.1f}")
        if args.scenarios:
            names = sorted(p.stem for p in SCENARIOS.glob("*.yaml"))
            runs = list(pool.map(scenario, [(n, t) for n in names for t in (False, True)]))
            print(f"\n{'scenario':32s} {'own settings: fell, speed, turn':>34s}   "
                  f"{'terrain file: fell, speed, turn':>34s}")
            for i in range(0, len(runs), 2):
                (name, _, f0, v0, w0), (_, _, f1, v1, w1) = runs[i], runs[i + 1]
                print(f"{name:32s} {str(bool(f0)):>10s} {v0:10.3f} {w0:10.3f}   "
                      f"{str(bool(f1)):>10s} {v1:10.3f} {w1:10.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
