#!/usr/bin/env python3
"""The largest disturbance survived at 0.3 m/s: ./dev bench limits [--params-file F] [...].

Options: --params-file F (a gait planner parameter file), --planner K=V, --only D,
--workers N or --dask ADDRESS, --cases DIR,
--gait G (walk gait G, config/gaits, at 0.8 of its top speed when that is below 0.3 m/s;
its pushes start at six times a sixth of its cycle apart instead of in walk states 1-6),
--robot R (a robot shipped, config/robots, or a description file; default the hexapod).

For each disturbance, a bisection between a value that is survived and one that is not
(in-process, deterministic). The bisections run side by side: each step's trials, one
per disturbance, are the cases of one sweep (hexapod_bringup/scenario/sweep.py,
``--cases DIR``/stepN) on a local pool of every core (``--workers N``) or on the Dask
cluster at ``--dask ADDRESS``; a stopped run resumes (the same code and trials keep their
results):

- push sideways / forward: the impulse [N*s] of a 0.2 s push on the body (world y / x),
  started at t = 3 s in each walk state 1-6 (the six stepping phases of Fig. 5-3); the
  worst phase counts. Survived: no fall;
- step up, step down, obstacle (0.1 m deep), stairs (three steps, 0.3 m treads): the
  height [m]; rough ground (3 m): the amplitude [m]; slope (1 m ramps up and down, a 1 m
  plateau): the angle [deg]; cross slope (rising to the left, the robot starts on it):
  the angle [deg]. Survived: no fall, and the body reached x = 0.3 m past the course's
  end (the far side; the cross slope: x = 2.7 m, 10 s at 0.3 m/s) within the run;
- friction: the lowest coefficient of feet and floor [-] on which 10 s of 0.3 m/s walk
  without a fall at a mean speed within 10 % of the command.

A bisection assumes survival is monotone in the value; the
figure is the largest value it saw survived, to the resolution printed. Prints a table and
writes it as JSON (``--out``, default results/limits.json).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
import sys
import time

SPEED = 0.3             # [m/s] walking speed of every trial
PUSH_T, PUSH_DURATION = 3.0, 0.2

# name -> (unit, low survived, high not survived, scale to the run's value)
TERRAIN = {
    "step up": ("m", 0.0, 0.12), "step down": ("m", 0.0, 0.15),
    "obstacle": ("m", 0.0, 0.1), "stairs (3)": ("m", 0.0, 0.08),
    "rough ground": ("m", 0.0, 0.08), "slope up and down": ("deg", 0.0, 30.0),
    "cross slope": ("deg", 0.0, 40.0),
}


def _course(name: str, value: float) -> tuple[dict, float, float]:
    """Return a terrain trial's simulator parameters, duration [s] and far side x [m]."""
    start = 0.6
    if name == "step up":
        return {"terrain": "step_up", "terrain_height": value}, 10.0, start + 1.5
    if name == "step down":
        return {"terrain": "step_down", "terrain_height": value}, 10.0, start + 1.5
    if name == "obstacle":
        return ({"terrain": "obstacle", "terrain_height": value, "terrain_length": 0.1}, 10.0,
                start + 0.1 + 0.8)
    if name == "stairs (3)":
        return ({"terrain": "stairs", "terrain_height": value, "terrain_length": 0.3,
                 "terrain_steps": 3}, 12.0, start + 0.9 + 0.8)
    if name == "rough ground":
        return ({"terrain": "rough", "terrain_height": value, "terrain_length": 3.0}, 16.0,
                start + 3.0 + 0.3)
    a = math.radians(value)
    if name == "cross slope":
        return ({"terrain": "cross_slope", "terrain_angle": a, "terrain_length": 4.0}, 12.0,
                2.7)
    end = start + 2 * math.cos(a) + 1.0
    return ({"terrain": "slope", "terrain_angle": a, "terrain_length": 1.0}, 17.0, end + 0.3)


def gait_speed(planner: tuple, robot: str = "") -> tuple[float, float | None]:
    """Return the walking speed [m/s] of the trials and the gait's cycle [s] (None: tripod).

    The tripod walks SPEED; another gait 0.8 of its top speed where that is lower, its
    cycle from its clock (gait_engine.GaitEngine.rate).
    """
    import dataclasses

    from hexapod_common.robot_config import load_robot_config
    from hexapod_vmc.core.gait_engine import GaitEngine, half_stride, top_speed
    from hexapod_vmc.core.gait_planner import GaitParams, GaitPlanner

    p = dataclasses.replace(GaitParams(), **dict(planner))
    gait = GaitPlanner(load_robot_config(robot or None), p).gait(p.gait)
    if gait is None:
        return SPEED, None
    speed = min(SPEED, 0.8 * top_speed(gait, p.max_step, p.swing_time))
    return speed, 1.0 / GaitEngine.rate(gait.duty, speed, half_stride(p, speed),
                                        p.swing_time)


def trial_case(kind: str, name: str, value: float, phase: int | None = None,
               planner: tuple = (), robot: str = "") -> tuple[dict, dict, float | None]:
    """Return a trial of ``value`` of disturbance ``name``: (settings, scenario, far side).

    The scenario document is a sweep case's (scenario/sweep.py); ``far``: the x [m] a
    terrain trial must reach (None otherwise). ``planner``: (name, value) pairs of gait
    planner parameters (``--planner``); ``robot``: a robot shipped or a description file
    ("": the hexapod).
    """
    speed, cycle = gait_speed(planner, robot)
    push, sim, far = None, {}, None
    duration = 7.0
    if kind == "push":
        force = value / PUSH_DURATION
        f = [0.0, force, 0.0] if name == "push sideways" else [force, 0.0, 0.0]
        push = {"t": PUSH_T, "force": f, "torque": [0.0, 0.0, 0.0], "duration": PUSH_DURATION}
        if cycle is None:
            push["walk_state"] = phase
        else:
            push["t"] = PUSH_T + (phase - 1) * cycle / 6
    elif kind == "terrain":
        sim, duration, far = _course(name, value)
        duration *= max(1.0, SPEED / speed)         # a slower gait gets the time it needs
    else:
        sim, duration = {"friction": value}, 10.0
    doc = {"duration": duration, "settle_time": 2.0,
           "timeline": [{"t": 0.0, "speed": speed, "heading": 0.0, "turn_rate": 0.0}],
           "simulator": sim, "planner": dict(planner)}
    if push is not None:
        doc["options"] = {"pushes": [push]}
    if robot:
        doc["robot"] = robot if "/" not in robot and not robot.endswith(".yaml") else str(
            Path(robot).resolve())
    return {"disturbance": name, "phase": phase or 0, "value": value}, doc, far


def survived(kind: str, metrics: dict, far: float | None, speed: float) -> bool:
    """Whether a trial's run (its sweep case's metrics) survived (module docstring)."""
    if metrics["fell"]:
        return False
    if kind == "push":
        return metrics["pushes_applied"] >= 1    # (a push that never came would not count)
    if kind == "terrain":
        return metrics["x_max"] >= far
    return abs(metrics["speed_mean"] - speed) <= 0.1 * speed


def trials(jobs: list[tuple], states: list[dict], values: list[float], round_name: str,
           cases: Path, executor) -> list[bool]:
    """Run one trial per job (``values[i]`` of job i) as the cases of one sweep round.

    The round's sweep goes under ``cases``, on ``executor`` (scenario/sweep.py's).
    """
    from hexapod_bringup.scenario.sweep import documents_sweep, run_sweep

    items, fars = [], []
    for (kind, name, _, _, phase, _, planner, robot), value in zip(jobs, values):
        settings, doc, far = trial_case(kind, name, value, phase, planner, robot)
        items.append((settings, doc))
        fars.append(far)
    summary = run_sweep(documents_sweep(round_name, items, score_estimator=False), cases,
                        executor)
    out = []
    for i, (job, far, result) in enumerate(zip(jobs, fars, summary["results"])):
        if result["status"] != "ok":
            raise SystemExit(f"{round_name} case {i} ({job[1]} {values[i]}) did not run: "
                             f"{result['status']}: {result['message']}")
        out.append(survived(job[0], result["metrics"], far, states[i]["speed"]))
    return out


def yaml_value(text: str):
    """Read a command-line value as YAML does (true, 0.5, ...)."""
    import yaml

    return yaml.safe_load(text)


def bisect_all(jobs: list[tuple], cases: Path, executor) -> list[tuple]:
    """Bisect every job side by side: one sweep of a trial per job and step.

    Returns, per job, (job, largest survived, smallest failed, trials).
    """
    states = []
    for kind, name, lo, hi, phase, iterations, planner, robot in jobs:
        good, bad = (hi, lo) if kind == "friction" else (lo, hi)    # friction: downward
        states.append({"good": good, "bad": bad, "runs": [], "done": False,
                       "steps": iterations, "speed": gait_speed(planner, robot)[0]})
    # Step 0: the far bound; a bound that is survived ends its bisection there.
    first = trials(jobs, states, [st["bad"] for st in states], "step0", cases, executor)
    for st, ok in zip(states, first):
        if ok:
            st["good"], st["done"] = st["bad"], True
    for step in range(1, max((j[5] for j in jobs), default=0) + 1):
        live = [i for i, st in enumerate(states) if not st["done"] and step <= st["steps"]]
        if not live:
            break
        mids = [0.5 * (states[i]["good"] + states[i]["bad"]) for i in live]
        results = trials([jobs[i] for i in live], [states[i] for i in live], mids,
                         f"step{step}", cases, executor)
        for i, mid, ok in zip(live, mids, results):
            states[i]["runs"].append((mid, ok))
            states[i]["good" if ok else "bad"] = mid
    return [(job, st["good"], st["bad"], st["runs"]) for job, st in zip(jobs, states)]


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=6, help="bisection steps per value")
    ap.add_argument("--out", default="results/limits.json")
    ap.add_argument("--params-file", default=None, metavar="YAML",
                    help="gait planner parameters for every trial from a ROS parameter "
                         "file's /**/gait_planner section (e.g. "
                         "config/gait_planner_terrain.yaml); --planner overrides them")
    ap.add_argument("--planner", action="append", default=[], metavar="NAME=VALUE",
                    help="a gait planner parameter for every trial (e.g. "
                         "ground_following=true); repeatable")
    ap.add_argument("--gait", default=None, metavar="GAIT",
                    help="the gait of every trial (tripod, ripple, wave, tetrapod or a gait "
                         "file; same as --planner gait=GAIT)")
    ap.add_argument("--robot", default="", metavar="ROBOT",
                    help="a robot shipped (hexapod, octopod, round_hexapod) or a robot "
                         "description file (default: the hexapod)")
    from hexapod_bringup.scenario.sweep import add_executor_arguments

    add_executor_arguments(ap, "trials")
    ap.add_argument("--cases", default=None, metavar="DIR",
                    help="the trials' sweep folders (step0, step1, ...; a stopped run "
                         "resumes from them); default results/limits_cases/<a digest of "
                         "the planner, robot and steps>, so that runs of other settings "
                         "side by side keep apart")
    ap.add_argument("--only", action="append", default=[], metavar="DISTURBANCE",
                    help="bisect only this row (e.g. 'cross slope'); repeatable")
    args = ap.parse_args(argv)
    from hexapod_common.params import from_mapping
    from hexapod_vmc.core.gait_planner import GaitParams

    overrides = {}
    if args.params_file:
        import yaml
        data = yaml.safe_load(Path(args.params_file).read_text()) or {}
        try:
            overrides.update(data["/**/gait_planner"]["ros__parameters"])
        except (KeyError, TypeError):
            ap.error(f"--params-file {args.params_file}: no /**/gait_planner: "
                     "ros__parameters: section")
    for item in args.planner:
        key, sep, text = item.partition("=")
        if not sep:
            ap.error(f"--planner {item!r}: expected NAME=VALUE")
        overrides[key] = yaml_value(text)
    if args.gait:
        overrides["gait"] = args.gait
    from_mapping(GaitParams, overrides, "--planner")       # a bad name or value stops here
    planner = tuple(sorted(overrides.items()))
    try:
        speed, cycle = gait_speed(planner, args.robot)
    except (OSError, ValueError) as e:
        ap.error(str(e))
    jobs = [("push", f"push {d}", 0.0, 16.0, s, args.iterations, planner, args.robot)
            for d in ("sideways", "forward") for s in range(1, 7)]
    jobs += [("terrain", name, lo, hi, None, args.iterations, planner, args.robot)
             for name, (_, lo, hi) in TERRAIN.items()]
    jobs.append(("friction", "friction", 0.01, 1.0, None, args.iterations, planner,
                 args.robot))
    if args.only:
        jobs = [j for j in jobs if j[1] in args.only or (j[0] == "friction"
                                                        and "lowest friction" in args.only)]
        if not jobs:
            ap.error(f"--only {args.only}: no such disturbance")
    wall = time.perf_counter()
    from hexapod_bringup.scenario.sweep import executor_for

    if args.cases is None:
        import hashlib
        key = json.dumps([planner, args.robot, args.iterations, args.only], default=str)
        args.cases = f"results/limits_cases/{hashlib.sha256(key.encode()).hexdigest()[:12]}"

    with executor_for(args.dask, args.workers) as executor:
        results = bisect_all(jobs, Path(args.cases), executor)
    rows = {}
    for (kind, name, lo, hi, phase, _, _, _), good, bad, runs in results:
        unit = "-" if kind == "friction" else TERRAIN.get(name, ("N*s",))[0]
        row = rows.setdefault(name, {"unit": unit, "phases": {}})
        if kind == "push":
            row["phases"][phase] = good
            row["value"] = min(row["phases"].values())
        else:
            row["value"] = good
        row["resolution"] = abs(bad - good) if good != bad else 0.0
    if cycle is not None:
        print(f"gait {dict(planner)['gait']}: pushes at 3 s + k/6 of its {cycle:.3f} s cycle, "
              "k = 0-5 (columns 1-6)")
    print(f"largest disturbance survived at {speed:.3f} m/s ({args.iterations} bisection steps, "
          f"{time.perf_counter() - wall:.0f} s on {executor}; robot "
          f"{args.robot or 'hexapod'}; planner {dict(planner) or 'defaults'})")
    print(f"{'disturbance':22s} {'limit':>8s}  unit   resolution  per walk state 1-6")
    for name, row in rows.items():
        per = ("  ".join(f"{row['phases'][s]:.2f}" for s in sorted(row["phases"]))
               if row["phases"] else "")
        label = "lowest friction" if name == "friction" else name
        print(f"{label:22s} {row['value']:8.3f}  {row['unit']:5s}  "
              f"{row['resolution']:9.3f}  {per}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"speed": speed, "iterations": args.iterations,
                               "robot": args.robot or "hexapod",
                               "planner": dict(planner), "limits": rows}, indent=2))
    print(f"written: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
