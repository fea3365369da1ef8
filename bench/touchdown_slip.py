#!/usr/bin/env python3
"""Where touchdown slip comes from: ./dev bench touchdown_slip [SCENARIO | FILE.yaml ...].

For each scenario (a name in config/scenarios or a scenario file's path, e.g. one whose
planner section names a gait; default: every file in config/scenarios; in-process, deterministic,
one process per scenario on all cores) every touchdown after the settle time is taken
from MuJoCo (HexapodSim.log_touchdowns: a foot geom's first contact, the horizontal
speed its site arrived with, in {W}) and sorted by the walk state the planner was in at
that tick:
- down: a swing foot landing in its Down state (the landing issue 12 is about);
- swing / lift: a swing foot touching the ground before Down (a scuff);
- double support: a stance foot touching again after leaving the ground (a bounce after
  landing, or a foot that slipped off).
Printed per scenario: the count and median speed [m/s] of each, and all touchdowns'
median and 90th percentile, as test_ground_forces and the README quote them; and each
swing's first contact (swing_touchdown_slip: a swing foot's first contact start, in the air
or as it lands; stance feet's contacts left out), the touchdown issue 12 is about.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
import sys

import numpy as np

SCENARIOS = Path(__file__).resolve().parent.parent / "config" / "scenarios"
KINDS = ("down", "swing", "lift", "double support")


def measure(name: str) -> tuple[str, dict]:
    from hexapod_bringup.scenario.inprocess import (
        run_inprocess,
        swing_touchdown_slip,
        touchdown_slip,
    )
    from hexapod_bringup.scenario.spec import load_scenario
    from hexapod_vmc.core import gait_planner

    states: list[tuple[float, str]] = []
    update = gait_planner.GaitPlanner.update

    def recorded(self, meas):
        plan = update(self, meas)
        states.append((meas.time, plan.walk_state.phase))
        return plan

    gait_planner.GaitPlanner.update = recorded
    sc = load_scenario(Path(name) if name.endswith(".yaml") else SCENARIOS / f"{name}.yaml")
    metrics, arrays = run_inprocess(sc, touchdowns=True)
    td = arrays["touchdowns"]
    td = td[td[:, 0] >= sc.settle_time]
    times = np.array([t for t, _ in states])
    at = np.searchsorted(times, td[:, 0], side="right") - 1
    phase = np.array([states[max(i, 0)][1].replace("_", " ") for i in at])
    out = {"fell": metrics["fell"], "all": touchdown_slip(arrays["touchdowns"], sc.settle_time),
           "first": swing_touchdown_slip(arrays["touchdowns"], arrays["t"], arrays["swinging"],
                                         sc.settle_time)}
    for kind in KINDS:         # (gaits other than the tripod: all "double support")
        v = td[phase == kind, 2]
        out[kind] = (int(v.size), float(np.median(v)) if v.size else float("nan"))
    return sc.name, out


def main(argv: list[str]) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog="touchdown_slip", description=__doc__.split("\n")[0])
    parser.add_argument("scenarios", nargs="*", metavar="SCENARIO",
                        help="a name in config/scenarios or a scenario file (default: every "
                             "file in config/scenarios)")
    names = parser.parse_args(argv).scenarios or sorted(p.stem for p in SCENARIOS.glob("*.yaml"))
    with ProcessPoolExecutor() as pool:
        results = list(pool.map(measure, names))
    print(f"{'scenario':32s} {'all: n':>6s} {'median':>7s} {'p90':>6s}  "
          + "  ".join(f"{k + ': n, median':>22s}" for k in KINDS)
          + f"  {'swings first: n, median, p90':>30s}")
    for name, r in results:
        a = r["all"]
        med = f"{a['median']:7.3f}" if a["count"] else "      -"
        p90 = f"{a['p90']:6.2f}" if a["count"] else "     -"
        cells = "  ".join(f"{r[k][0]:>12d} {r[k][1]:9.3f}" for k in KINDS)
        w = r["first"]
        first = (f"{w['count']:>12d} {w['median']:8.3f} {w['p90']:8.3f}" if w["count"]
                 else f"{0:>12d} {'-':>8s} {'-':>8s}")
        print(f"{name:32s} {a['count']:6d} {med} {p90}  {cells}  {first}"
              + ("  FELL" if r["fell"] else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
