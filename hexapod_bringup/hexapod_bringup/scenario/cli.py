"""``hexapod_scenario``: run scenario files, plot bags, render videos, write the report.

    hexapod_scenario run (FILE ... | --all) --out DIR [--backend inprocess|ros] [--bag] [--video]
    hexapod_scenario plot BAG [--out PNG]
    hexapod_scenario report --out DIR [FILE ...]
    hexapod_scenario sweep FILE --out DIR [--workers N | --dask ADDRESS]
    hexapod_scenario tune FILE --out DIR [--trials N] [--workers N | --dask ADDRESS]

For each scenario, DIR/<name>/ gets ``metrics.json`` (see scenario/metrics.py for the
definitions), ``timeseries.csv`` (one row per control tick) and ``plot.png`` (thesis
layout); with ``--bag`` (ros backend) also ``bag/`` (rosbag2, MCAP, all of our topics),
the plot then being drawn from the bag; with ``--video`` also ``video.mp4`` (MuJoCo's
off-screen renderer; from the bag for the ros backend). ``report`` runs the scenarios
(in-process) and writes DIR/report.md: every scenario's figures beside the thesis'.
``sweep`` runs a sweep file's cases (in-process, on a local process pool or a Dask
cluster) into DIR/<sweep>/table.csv and summary.png (scenario/sweep.py); ``tune`` runs an
optuna study over named parameters, each trial a sweep of a scenario set (scenario/tune.py).
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys

from .runner import run_one
from .spec import ScenarioError, load_scenario
from .sweep import add_executor_arguments, positive_int


def progress_bar(name: str):
    def show(frac: float) -> None:
        bar = "#" * int(30 * frac)
        sys.stderr.write(f"\r{name:32s} [{bar:30s}] {100 * frac:5.1f}%")
        sys.stderr.flush()
    return show


def scenario_dir() -> Path:
    """Return the installed scenarios folder, share/hexapod_bringup/config/scenarios."""
    from hexapod_common import config_file

    return config_file("hexapod_bringup", "scenarios")


def scenario_files(args) -> list[Path]:
    files = [Path(f) for f in getattr(args, "files", []) or []]
    if getattr(args, "all", False) or not files:
        files = sorted(scenario_dir().glob("*.yaml"))
    return files


def writable_folder_problem(folder: Path) -> str | None:
    """Say why results cannot be written under ``folder``, or None when they can.

    Checked before a run, so that it is not found only after it.
    """
    import os
    import tempfile

    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as err:
        return err.strerror or str(err)
    if not os.access(folder, os.W_OK):
        return "not writable"
    return None


def run(args) -> int:
    scenarios = []
    for f in scenario_files(args):
        try:
            scenarios.append(load_scenario(f))
        except (ScenarioError, FileNotFoundError) as err:
            print(f"hexapod_scenario: {err}", file=sys.stderr)
            return 2
    out_root = Path(args.out)
    problem = writable_folder_problem(out_root)
    if problem:
        print(f"hexapod_scenario: --out {out_root}: {problem}", file=sys.stderr)
        return 2
    failed = 0
    for sc in scenarios:
        out = out_root if (args.flat and len(scenarios) == 1) else out_root / sc.name
        show = progress_bar(sc.name) if not args.quiet else None
        metrics = run_one(sc, out, args.backend, args.bag, args.video, args.fps, show,
                          sched_priority=args.sched_priority)
        if show:
            show(1.0)
            sys.stderr.write("\n")
        verdict = "FELL" if metrics["fell"] else "ok"
        if metrics["speed_mean"] is None:
            # No tick after settle_time in any segment: the windowed figures are null.
            measured = (f"nothing measured: no segment is longer than settle_time "
                        f"({sc.settle_time:g} s), so the speed and turn-rate figures are null")
        else:
            measured = (f"speed {metrics['speed_mean']:.3f} m/s, turn rate "
                        f"{metrics['turn_rate_mean']:+.3f} rad/s")
        print(f"{sc.name}: {verdict}; {measured}, {metrics['gait_cycles']} steps, "
              f"{metrics['displacement']:.2f} m in {metrics['sim_time']:.1f} s sim / "
              f"{metrics['wall_time']:.1f} s wall -> {out / 'metrics.json'}")
        failed += metrics["fell"]
    return 1 if failed else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="hexapod_scenario", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run scenario files")
    r.add_argument("files", nargs="*", help="scenario YAML files (config/scenarios/)")
    r.add_argument("--all", action="store_true", help="every file in config/scenarios/")
    r.add_argument("--out", required=True, help="results folder")
    r.add_argument("--backend", choices=("inprocess", "ros"), default="inprocess")
    r.add_argument("--flat", action="store_true",
                   help="with one scenario, write straight into --out")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--bag", action="store_true",
                   help="ros backend: record a bag (DIR/<name>/bag) and plot it")
    r.add_argument("--video", action="store_true", help="also render DIR/<name>/video.mp4")
    r.add_argument("--fps", type=float, default=30.0, help="video frames per second of sim time")
    r.add_argument("--sched-priority", type=int, default=None, metavar="N",
                   help="ros backend: run the simulator and controller under SCHED_FIFO "
                        "priority N, the others at N - 5 (1-99; needs root / CAP_SYS_NICE); "
                        "0 = normal scheduling; default: 50 where permitted, else 0")
    rp = sub.add_parser("report", help="run the scenarios and write report.md")
    rp.add_argument("files", nargs="*", help="scenario files (default: all)")
    rp.add_argument("--out", required=True, help="report folder")
    sw = sub.add_parser("sweep", help="run a sweep file's cases into one table")
    sw.add_argument("file", help="sweep YAML file (config/sweeps/)")
    sw.add_argument("--out", required=True, help="results folder (DIR/<sweep name>/)")
    add_executor_arguments(sw)
    sw.add_argument("--quiet", action="store_true", help="no line per case")
    tu = sub.add_parser("tune", help="tune parameters on a sweep's cases (optuna)")
    tu.add_argument("file", help="tuning YAML file (config/tuning/)")
    tu.add_argument("--out", required=True, help="results folder (DIR/<tuning name>/)")
    tu.add_argument("--trials", type=positive_int, default=None, metavar="N",
                    help="complete N trials (default: the file's trials)")
    add_executor_arguments(tu)
    tu.add_argument("--quiet", action="store_true", help="no line per trial")
    pl = sub.add_parser("plot", help="draw the thesis-style figure of a bag")
    pl.add_argument("bag", help="rosbag2 folder with /odom and /hexapod/gait_command")
    pl.add_argument("--out", help="PNG file (default: plot.png beside the bag folder)")
    args = parser.parse_args(argv)
    if args.command == "run":
        if args.bag and args.backend != "ros":
            parser.error("--bag needs --backend ros")
        if args.video and args.backend == "ros" and not args.bag:
            parser.error("--video with the ros backend renders from the bag: add --bag")
        if not args.files and not args.all:
            parser.error("name scenario files or use --all")
        return run(args)
    if args.command == "report":
        from .report import write_report
        return write_report(scenario_files(args), Path(args.out))
    if args.command == "sweep":
        from .sweep import main as sweep_main
        return sweep_main(args.file, args.out, args.dask, args.workers, args.quiet)
    if args.command == "tune":
        from .tune import main as tune_main
        return tune_main(args.file, args.out, args.dask, args.workers, args.trials,
                         args.quiet)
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
