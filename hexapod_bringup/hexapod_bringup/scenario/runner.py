"""Run one scenario on a backend and write its results folder.

Run one scenario on a backend and write its results folder (metrics.json, timeseries.csv, plot.png;
bag/ and video.mp4 when asked for): what ``hexapod_scenario run`` and ``hexapod_scenario report``
do for each scenario.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from .metrics import FIELDS


def write_results(out: Path, metrics: dict, arrays: dict, timeseries: bool = True) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    if not timeseries:
        return
    with open(out / "timeseries.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(FIELDS)
        n = len(arrays["t"])
        for i in range(n):
            w.writerow([f"{arrays[k][i]:.9g}" for k in FIELDS])


def plot_title(name: str, description: str, width: int = 100) -> str:
    """Return a plot's title: the scenario name and its description's first sentence.

    The part after the description's first ": " (its source, e.g. "Thesis Fig. 6-2: ..."),
    up to the first sentence end (a full stop before a capital, a quote or a bracket, so
    "eq. 6.1" stays whole); longer than ``width`` characters, it is cut at the last whole
    word within them and ends with "...".
    """
    import re

    text = " ".join(description.split(": ", 1)[-1].split())
    first = re.split(r"(?<=\.)\s+(?=[A-Z\"(])", text, maxsplit=1)[0]
    if len(first) > width:
        first = first[:width].rsplit(" ", 1)[0].rstrip(",;:") + " ..."
    return f"{name}: {first}"


def run_one(sc, out: Path, backend: str, bag: bool, video: bool, fps: float, show,
            timeseries: bool = True, sched_priority: int | None = None) -> dict:
    from .plots import plot_bag, plot_series, series_from_arrays
    title = plot_title(sc.name, sc.description)
    if backend == "inprocess":
        from .inprocess import run_inprocess
        frames, sims = ([] if video else None), []
        metrics, arrays = run_inprocess(sc, progress=show, frames=frames, fps=fps, sim_out=sims)
        plot_series(series_from_arrays(arrays), out / "plot.png", title)
        if video:
            from .video import render_video
            metrics["video_frames"] = render_video(sims[0].model, frames, out / "video.mp4", fps)
    else:
        from .ros_backend import run_ros
        bag_dir = out / "bag" if bag else None
        if bag_dir is not None and bag_dir.exists():
            import shutil
            shutil.rmtree(bag_dir)
        metrics, arrays = run_ros(sc, out, progress=show, bag=bag_dir,
                                  sched_priority=sched_priority)
        if bag_dir is not None:
            plot_bag(bag_dir, out / "plot.png", title)
            if video:
                from hexapod_sim.simulator import HexapodSim

                from .video import configurations_from_bag, render_video
                sim = HexapodSim(config=sc.simulator)
                metrics["video_frames"] = render_video(
                    sim.model, configurations_from_bag(bag_dir, sim, fps), out / "video.mp4", fps)
        else:
            plot_series(series_from_arrays(arrays), out / "plot.png", title)
    metrics["backend"] = backend
    write_results(out, metrics, arrays, timeseries)
    return metrics
