"""The README's commands, run as a user runs them (test_docs maps each README command here).

``./dev demo`` through the ROS nodes (a short scenario instead of Fig. 6-2's 12 s, the same
code path), ``hexapod_scenario plot`` on the bag it leaves, ``hexapod_scenario run`` of a
scenario file in-process and ``hexapod_scenario report``. Their outputs are read back
independently: the bag by rosbags, the metrics as JSON, the plot as a PNG.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
import subprocess
import sys
import textwrap

import pytest

REPO = Path(__file__).resolve().parent.parent
SHORT = textwrap.dedent("""
    name: short_walk
    duration: 3.0
    settle_time: 1.5
    timeline:
      - {t: 0.0, speed: 0.3, heading: 0.0, turn_rate: 0.0}
""")


def dev(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """Run ``./dev ARGS`` of this checkout from ``cwd``; the output is in the assertion."""
    proc = subprocess.run([str(REPO / "dev"), *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc


def png_size(path: Path) -> tuple[int, int]:
    import matplotlib.image as mpimg

    image = mpimg.imread(path)
    return image.shape[1], image.shape[0]


@pytest.fixture(scope="module")
def demo(tmp_path_factory) -> Path:
    """``./dev demo`` with a short scenario; its results folder (./dev runs in the checkout)."""
    work = tmp_path_factory.mktemp("demo")
    (work / "short_walk.yaml").write_text(SHORT)
    dev("demo", "--scenario", str(work / "short_walk.yaml"), "--out", str(work / "results"),
        cwd=work)
    return work / "results" / "short_walk"


def test_a_demo_scenario_that_cannot_be_read_is_named_without_a_traceback(tmp_path):
    proc = subprocess.run([str(REPO / "dev"), "demo", "--scenario", str(tmp_path / "none.yaml"),
                           "--out", str(tmp_path / "results")], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode != 0
    assert "none.yaml: cannot read" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.ros
def test_the_demo_walks_and_leaves_metrics_a_bag_a_plot_a_table_and_logs(demo):
    from rosbags.highlevel import AnyReader

    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import load_scenario

    metrics = json.loads((demo / "metrics.json").read_text())
    assert not metrics["fell"]
    # 0.3 m/s commanded; the mean after the 1.5 s settle time within 5 %.
    assert metrics["speed_mean"] == pytest.approx(0.3, rel=0.05)
    # Lockstep through the nodes, recorded: the in-process loop's walk.
    inproc, _ = run_inprocess(load_scenario(demo.parent.parent / "short_walk.yaml"))
    for key in ("speed_mean", "z_rmse", "roll_rms", "pitch_rms", "displacement"):
        assert metrics[key] == pytest.approx(inproc[key], abs=1e-9), key
    with AnyReader([demo / "bag"]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    # 3 s at 500 Hz: one odometry message per control tick (1500), give or take the start.
    assert counts["/odom"] >= 1400 and counts["/hexapod/joint_torques"] >= 1400
    assert png_size(demo / "plot.png")[0] > 500
    with open(demo / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) >= 1400 and {"t", "x", "y"} <= set(rows[0])
    assert any((demo / "logs").iterdir())


@pytest.mark.ros
def test_plot_draws_the_thesis_figure_of_a_bag(demo, tmp_path):
    out = tmp_path / "from_bag.png"
    dev("run", "hexapod_scenario", "plot", str(demo / "bag"), "--out", str(out), cwd=tmp_path)
    assert png_size(out)[0] > 500


def test_run_walks_a_scenario_file_in_process(tmp_path):
    dev("run", "hexapod_scenario", "run", str(REPO / "config/scenarios/top_speed.yaml"),
        "--out", "results/runs", "--quiet", cwd=tmp_path)
    folder = tmp_path / "results/runs/top_speed"
    metrics = json.loads((folder / "metrics.json").read_text())
    # top_speed.yaml commands 0.8 m/s; the thesis' "walks stably".
    assert not metrics["fell"] and metrics["speed_mean"] == pytest.approx(0.8, rel=0.05)
    assert png_size(folder / "plot.png")[0] > 500


def test_report_writes_a_row_and_a_figure_per_scenario(tmp_path):
    (tmp_path / "short_walk.yaml").write_text(SHORT)
    dev("run", "hexapod_scenario", "report", "short_walk.yaml", "--out", "report", cwd=tmp_path)
    report = (tmp_path / "report" / "report.md").read_text()
    assert "| short_walk |" in report and "](short_walk/plot.png)" in report
    assert png_size(tmp_path / "report" / "short_walk" / "plot.png")[0] > 500


def test_the_quick_tier_selects_no_ros_build_or_walk_test():
    """``./dev test --quick`` leaves out what starts processes, builds or walks for seconds."""
    proc = dev("test", "--quick", "--collect-only", "-q", "-p", "no:cacheprovider", cwd=REPO)
    selected = [line for line in proc.stdout.splitlines() if "::" in line]
    assert len(selected) >= 250
    for module in ("test_ros_walking.py", "test_workspace_build.py", "test_walking.py",
                   "test_ground_forces.py", "test_bags.py"):
        assert not any(module in line for line in selected), module


def test_every_in_process_test_is_selected_without_ros_and_build():
    proc = dev("test", "-m", "not ros and not build", "--collect-only", "-q",
               "-p", "no:cacheprovider", cwd=REPO)
    selected = [line for line in proc.stdout.splitlines() if "::" in line]
    assert any("test_walking.py" in line for line in selected)
    assert not any("test_ros_walking.py" in line for line in selected)


if __name__ == "__main__":
    sys.exit(pytest.main([__file__]))
