#!/usr/bin/env python3
"""Steady speed and turn rate against the command: ./dev bench steady_speed [--window S].

Each command of test/test_disturbances.py's list (and 0.45 m/s sideways, the envelope's
edge) is walked in-process for 3 s plus the window (default 4 s), twice: with the heading
hold and path spring (body_hold, the default) and without them (hold.k_heading =
hold.k_path = 0: eq. 5.1's dampers alone, the thesis). Printed per command: the mean
velocity along the commanded direction over the window (from the body's positions, in the
heading frame) as a fraction of the command, the velocity across it [m/s], and the turn
rate (slope of the yaw) as a fraction of the command or, for none, in rad/s. Independent
runs go to all cores.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
import math
import sys

COMMANDS = [
    (0.2, 0.0, 0.0), (0.5, 0.0, 0.0), (0.8, 0.0, 0.0),
    (0.2, math.pi / 2, 0.0), (0.4, -math.pi / 2, 0.0), (0.45, math.pi / 2, 0.0),
    (0.2, math.pi, 0.0), (0.4, math.pi, 0.0),
    (0.2, math.pi / 4, 0.0), (0.4, -3 * math.pi / 4, 0.0),
    (0.0, 0.0, 0.3), (0.0, 0.0, -0.8), (0.3, 0.0, 0.5),
]


def walk(args) -> dict:
    import numpy as np

    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.metrics import derived
    from hexapod_bringup.scenario.spec import Scenario, Segment, Step
    from hexapod_vmc.core.body_hold import HoldGains

    (v, h, w), hold, window = args
    sc = Scenario(name="steady", description="", duration=3.0 + window, settle_time=3.0,
                  segments=(Segment(0.0, {"speed": Step(v), "heading": Step(h),
                                          "turn_rate": Step(w)}),))
    m, a = run_inprocess(sc, hold=None if hold else HoldGains(k_heading=0.0, k_path=0.0),
                         score_estimator=False)
    t = a["t"]
    sel = t >= 3.0
    d = derived(a)
    vx, vy = np.gradient(a["x"][sel], t[sel]), np.gradient(a["y"][sel], t[sel])
    c, s = np.cos(d["yaw"][sel]), np.sin(d["yaw"][sel])
    hx, hy = np.mean(c * vx + s * vy), np.mean(-s * vx + c * vy)
    return {"fell": m["fell"], "along": hx * math.cos(h) + hy * math.sin(h),
            "across": -hx * math.sin(h) + hy * math.cos(h),
            "turn": float(np.polyfit(t[sel], np.unwrap(d["yaw"][sel]), 1)[0])}


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--window", type=float, default=4.0, help="measured window [s]")
    args = ap.parse_args(argv)
    jobs = [(c, hold, args.window) for c in COMMANDS for hold in (True, False)]
    with ProcessPoolExecutor() as pool:
        res = dict(zip([(c, hold) for c, hold, _ in jobs], pool.map(walk, jobs)))
    print(f"steady state over {args.window:.0f} s after 3 s; with the heading hold and path "
          "spring | without (eq. 5.1 alone)")
    print(f"{'speed':>5s} {'heading':>7s} {'turn':>5s}  {'along':>6s} {'across':>7s} "
          f"{'turn':>7s}  |  {'along':>6s} {'across':>7s} {'turn':>7s}")
    for c in COMMANDS:
        v, h, w = c
        cells = []
        for hold in (True, False):
            r = res[(c, hold)]
            along = f"{r['along'] / v:6.3f}" if v else f"{r['along']:+6.3f}"
            turn = f"{r['turn'] / w:7.3f}" if w else f"{r['turn']:+7.4f}"
            cells.append(f"{along} {r['across']:+7.3f} {turn}" + (" FELL" if r["fell"] else ""))
        print(f"{v:5.2f} {math.degrees(h):7.0f} {w:5.2f}  {cells[0]}  |  {cells[1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
