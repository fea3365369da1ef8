"""``hexapod_scenario``: run scenario files and write results; plot bags.

    hexapod_scenario run FILE [FILE ...] --out DIR [--backend inprocess|ros] [--bag]
    hexapod_scenario plot BAG [--out PNG]

For each scenario, DIR/<name>/ gets ``metrics.json`` (see scenario/metrics.py for the
definitions) and ``timeseries.csv`` (one row per control tick); with ``--bag`` (ros
backend) also ``bag/`` (rosbag2, MCAP, all of our topics) and ``plot.png`` drawn from it.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

from .metrics import FIELDS
from .spec import ScenarioError, load_scenario


def write_results(out: Path, metrics: dict, arrays: dict) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    with open(out / "timeseries.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(FIELDS)
        n = len(arrays["t"])
        for i in range(n):
            w.writerow([f"{arrays[k][i]:.9g}" for k in FIELDS])


def progress_bar(name: str):
    def show(frac: float) -> None:
        bar = "#" * int(30 * frac)
        sys.stderr.write(f"\r{name:32s} [{bar:30s}] {100 * frac:5.1f}%")
        sys.stderr.flush()
    return show


def run(args) -> int:
    files = [Path(f) for f in args.files]
    scenarios = []
    for f in files:
        try:
            scenarios.append(load_scenario(f))
        except (ScenarioError, FileNotFoundError) as err:
            print(f"hexapod_scenario: {err}", file=sys.stderr)
            return 2
    out_root = Path(args.out)
    failed = 0
    for sc in scenarios:
        out = out_root if (args.flat and len(scenarios) == 1) else out_root / sc.name
        show = progress_bar(sc.name) if not args.quiet else None
        if args.backend == "inprocess":
            from .inprocess import run_inprocess
            metrics, arrays = run_inprocess(sc, progress=show)
        else:
            from .ros_backend import run_ros
            bag = out / "bag" if args.bag else None
            if bag is not None and bag.exists():
                import shutil
                shutil.rmtree(bag)
            metrics, arrays = run_ros(sc, out, progress=show, bag=bag)
        if show:
            show(1.0)
            sys.stderr.write("\n")
        metrics["backend"] = args.backend
        write_results(out, metrics, arrays)
        if args.backend == "ros" and args.bag:
            from .plots import plot_bag
            first = sc.description.split(": ", 1)[-1].split("\n")[0][:90]
            plot_bag(out / "bag", out / "plot.png", title=f"{sc.name}: {first}")
        verdict = "FELL" if metrics["fell"] else "ok"
        print(f"{sc.name}: {verdict}; speed {metrics['speed_mean']:.3f} m/s, turn rate "
              f"{metrics['turn_rate_mean']:+.3f} rad/s, {metrics['gait_cycles']} steps, "
              f"{metrics['displacement']:.2f} m in {metrics['sim_time']:.1f} s sim / "
              f"{metrics['wall_time']:.1f} s wall -> {out / 'metrics.json'}")
        failed += metrics["fell"]
    return 1 if failed else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="hexapod_scenario", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run scenario files")
    r.add_argument("files", nargs="+", help="scenario YAML files (config/scenarios/)")
    r.add_argument("--out", required=True, help="results folder")
    r.add_argument("--backend", choices=("inprocess", "ros"), default="inprocess")
    r.add_argument("--flat", action="store_true",
                   help="with one scenario, write straight into --out")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--bag", action="store_true",
                   help="ros backend: record a bag (DIR/<name>/bag) and plot it")
    pl = sub.add_parser("plot", help="draw the thesis-style figure of a bag")
    pl.add_argument("bag", help="rosbag2 folder with /odom and /hexapod/gait_command")
    pl.add_argument("--out", help="PNG file (default: <bag>/../plot.png)")
    args = parser.parse_args(argv)
    if args.command == "run":
        if args.bag and args.backend != "ros":
            parser.error("--bag needs --backend ros")
        return run(args)
    if args.command == "plot":
        from .plots import plot_bag
        bag = Path(args.bag)
        png = Path(args.out) if args.out else bag.resolve().parent / "plot.png"
        try:
            print(plot_bag(bag, png))
        except (ValueError, FileNotFoundError) as err:
            print(f"hexapod_scenario: {err}", file=sys.stderr)
            return 2
        return 0
    return 2


if __name__ == "__main__":
    sys.exit(main())
