#!/usr/bin/env python3
"""How often each mechanism that is not in the thesis acts: ./dev bench bench_departures.

For every thesis scenario (in-process, deterministic; one process per scenario on all
cores) it counts, per control tick:
- the unilateral limit (feet cannot pull): ticks whose eq. 5.1 wrench beyond weight
  support was scaled down, of all ticks and of the double-support ticks, and the median
  scale while it acts;
- the stability guard: swing tripods put down early because the body centre came within
  ``min_support_margin`` of the support triangle's edge, of all steps;
- the torque limit: ticks with at least one joint saturated;
- the least-squares fallback of a singular tripod: ticks that used it.
The README's "as built" section quotes this table.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
import sys

import numpy as np

SCENARIOS = sorted((Path(__file__).resolve().parent.parent / "config" / "scenarios")
                   .glob("*.yaml"))


def measure(path: Path) -> tuple[str, dict]:
    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import load_scenario
    from hexapod_vmc.core import gait_state_machine, walking_controller

    ticks = {"scale": [], "double": [], "saturated": [], "fallback": []}
    guards = []
    tick = walking_controller.WalkingController.update
    step = gait_state_machine.GaitStateMachine.update

    def counted_tick(self, meas, plan):
        out = tick(self, meas, plan)
        ticks["scale"].append(out.wrench_scale)
        ticks["double"].append(0.0 < plan.share_a < 1.0)
        ticks["saturated"].append(bool(out.saturated.any()))
        ticks["fallback"].append(out.fallback)
        return out

    def counted_step(self, x):
        if self.state.phase in ("lift", "swing") and x.support_margin < x.min_support_margin:
            guards.append(x.time)
        return step(self, x)

    walking_controller.WalkingController.update = counted_tick
    gait_state_machine.GaitStateMachine.update = counted_step
    metrics, _ = run_inprocess(load_scenario(path))
    scale, double = np.array(ticks["scale"]), np.array(ticks["double"])
    acting = scale < 1.0
    return path.stem, {
        "ticks": len(scale),
        "scaled": acting.mean(),
        "scaled_double": acting[double].mean() if double.any() else float("nan"),
        "median_scale": float(np.median(scale[acting])) if acting.any() else float("nan"),
        "guards": len(guards), "steps": metrics["gait_cycles"],
        "saturated": np.mean(ticks["saturated"]), "fallback": np.mean(ticks["fallback"]),
        "fell": metrics["fell"],
    }


def main() -> int:
    with ProcessPoolExecutor() as pool:
        rows = list(pool.map(measure, SCENARIOS))
    print("mechanisms not in the thesis, how often they act (in-process, every tick)\n")
    print(f"{'scenario':30s} {'unilateral':>10s} {'in double':>10s} {'median':>7s} "
          f"{'guard / steps':>14s} {'saturated':>10s} {'fallback':>9s}")
    for name, r in rows:
        print(f"{name:30s} {100 * r['scaled']:9.1f}% {100 * r['scaled_double']:9.1f}% "
              f"{r['median_scale']:7.2f} {r['guards']:6d} / {r['steps']:<5d} "
              f"{100 * r['saturated']:9.1f}% {100 * r['fallback']:8.2f}%"
              + ("  FELL" if r["fell"] else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
