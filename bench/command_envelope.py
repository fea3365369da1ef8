#!/usr/bin/env python3
"""Command envelope sweep: ./dev bench command_envelope [--seconds 6] [--gait G] [...].

Options: --seconds, --workers N or --dask ADDRESS, --gait G, --actuator-delay S, --out DIR.

Which walk commands the robot walks without falling, measured: for every heading (body
frame, 0 = forward) and turn rate of a grid, the largest speed (searched on SPEEDS) that
walks ``--seconds`` after the ramp-up without falling, in the in-process backend (the
same numbers as the nodes in lockstep) on flat ground, friction 1.0 (the default). A fall
is metrics.py's ("fell": the body's height over the ground outside [0.08, 0.25] m, or
|roll| or |pitch| > 0.6 rad).

It then checks the planner's envelope (GaitPlanner.limit_command, the one place the
commands are limited): every grid command limited by it must have walked. Prints the
table of largest speeds and each envelope command that fell (none expected).
Each command is a scenario case of a sweep (hexapod_bringup/scenario/sweep.py), run on
its executors: a local pool of ``--workers`` processes (default: all cores) or the Dask
cluster at ``--dask``; the cases and their results are under ``--out`` (default
results/command_envelope/<gait>-<seconds>s-delay<S>/: raw/ and limited/, each with
table.csv), and a stopped run
resumes. ``--gait G`` walks gait G (config/gaits; default the tripod): the planner limits
its commands to its top speed too, so only the envelope check runs (the grid's commands,
limited). ``--actuator-delay S`` gives the simulator that transport delay of the torques
(SimConfig.actuator_delay, whole control ticks).
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
import time

HEADINGS = [0.0, math.pi / 4, math.pi / 2, 3 * math.pi / 4, math.pi]
TURN_RATES = [0.0, 0.5, 1.0, 1.5]
SPEEDS = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]
SETTLE = 1.0            # [s] standing before the command
#: The raw sweep's planner: the command limits wide open (it measures beyond today's
#: envelope; not a gait's top speed, which its clock sets).
RAW = {"max_speed": 3.0, "max_speed_sideways": 3.0, "turn_speed_reduction": 0.0,
       "max_turn_rate": 6.0}


def command_case(speed: float, heading: float, turn: float, seconds: float, limit: bool,
                 gait: str, actuator_delay: float) -> tuple[dict, dict]:
    """Return a command's case: (settings, scenario document) for sweep.documents_sweep.

    Standing ``SETTLE`` s, then the command, held ``seconds`` after the planner's ramp to
    it. Without ``limit`` the planner's envelope is wide open (RAW).
    """
    from hexapod_vmc.core.gait_planner import GaitParams

    params = GaitParams()
    ramp = max(speed / params.accel_limit, abs(turn) / params.yaw_accel_limit)
    doc = {"duration": SETTLE + ramp + seconds, "settle_time": 0.5,
           "timeline": [{"t": 0.0, "speed": 0.0, "heading": 0.0, "turn_rate": 0.0},
                        {"t": SETTLE, "speed": speed, "heading": heading, "turn_rate": turn}],
           "planner": {"gait": gait, **({} if limit else RAW)},
           "simulator": {"actuator_delay": actuator_delay}}
    return {"speed": speed, "heading": heading, "turn_rate": turn}, doc


def run_commands(name: str, commands: list[tuple], args) -> dict[tuple, bool]:
    """Walk each (speed, heading, turn rate, limit) as a case; return whether it walked."""
    from hexapod_bringup.scenario.sweep import documents_sweep, executor_for, run_sweep

    items = [command_case(v, h, w, args.seconds, limit, args.gait, args.actuator_delay)
             for v, h, w, limit in commands]
    sweep = documents_sweep(name, items, score_estimator=False)
    with executor_for(args.dask, args.workers) as executor:
        summary = run_sweep(sweep, Path(args.out), executor)
    out = {}
    for i, ((v, h, w, _), result) in enumerate(zip(commands, summary["results"])):
        if result["status"] != "ok":
            raise SystemExit(f"{name} case {i} ({v}, {h}, {w}) did not run: "
                             f"{result['status']}: {result['message']}")
        out[(v, h, w)] = not result["metrics"]["fell"]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=6.0)
    from hexapod_bringup.scenario.sweep import add_executor_arguments

    add_executor_arguments(parser)
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="the cases' folder (raw/, limited/; a stopped run resumes "
                             "from it); default results/command_envelope/<gait>-<seconds>s-"
                             "delay<actuator delay>, so that runs of other settings side "
                             "by side keep apart")
    parser.add_argument("--gait", default="tripod")
    parser.add_argument("--actuator-delay", type=float, default=0.0)
    args = parser.parse_args()
    if args.out is None:
        args.out = (f"results/command_envelope/{Path(args.gait).stem}-{args.seconds:g}s-"
                    f"delay{args.actuator_delay:g}")
    t0 = time.monotonic()
    jobs = [(v, h, w, False) for h in HEADINGS for w in TURN_RATES for v in SPEEDS
            if v > 0 or w > 0]
    ok: dict[tuple, bool] = {}
    if args.gait != "tripod":
        # A gait of the gait engine: its top speed limits every command (its clock), so the
        # raw sweep would only repeat the envelope check; the grid is checked limited.
        ok = {job[:3]: True for job in jobs}
        jobs = []
    if jobs:
        ok.update(run_commands("raw", jobs, args))
    if args.gait == "tripod":
        print(f"largest speed walked {args.seconds:g} s without a fall (m/s; grid {SPEEDS}); "
              "'-' = fell at every speed; '*' = a lower speed fell too")
        print("heading [deg] " + "".join(f"  w={w:<4g}" for w in TURN_RATES))
    else:
        print(f"gait {args.gait}: no raw sweep (its top speed limits every command)")
    for h in HEADINGS if args.gait == "tripod" else ():
        row = []
        for w in TURN_RATES:
            good = [v for v in SPEEDS if ok.get((v, h, w), True)]
            best = max((v for v in SPEEDS
                        if all(ok.get((u, h, w), True) for u in SPEEDS if u <= v)),
                       default=None)
            mark = "*" if good and best is not None and max(good) > best else " "
            row.append(f"  {best if best is not None else '-':<5}{mark}")
        print(f"{math.degrees(h):13.0f} " + "".join(row))
    odd = [(v, h, w) for (v, h, w), walked in sorted(ok.items()) if not walked
           and any(ok.get((u, h, w), False) for u in SPEEDS if u > v)]
    for v, h, w in odd:
        print(f"  fell below a speed that walked: speed {v} heading {math.degrees(h):.0f} deg "
              f"turn {w}")
    # The envelope: each grid command as the planner limits it must walk.
    from hexapod_common.robot_config import RobotConfig
    from hexapod_vmc.core.gait_planner import GaitParams, GaitPlanner
    planner = GaitPlanner(RobotConfig(), GaitParams(gait=args.gait))
    checks = []
    for (v, h, w) in ok:
        for sign in (1.0, -1.0):
            lv, lh, lw = planner.limit_command(v, h, sign * w)
            checks.append((lv, lh, lw, True))
    # One case per distinct limited command (as the planner limits it, unrounded: a
    # rounded speed can be beyond the envelope, which the scenario loader refuses).
    checks = sorted({(round(a, 6), round(b, 6), round(c, 6)): (a, b, c, limit)
                     for a, b, c, limit in checks}.values())
    walked = run_commands("limited", checks, args)
    fell = [c for c in checks if not walked[c[:3]]]
    print(f"envelope check: {len(checks)} limited commands, {len(fell)} fell"
          + "".join(f"\n  fell: speed {c[0]:.3f} heading {c[1]:.3f} turn {c[2]:.3f}"
                    for c in fell))
    where = (f"the Dask cluster at {args.dask}" if args.dask
             else f"{args.workers or len(os.sched_getaffinity(0))} local workers")
    print(f"({time.monotonic() - t0:.0f} s wall, {where}; cases under {args.out})")


if __name__ == "__main__":
    main()
