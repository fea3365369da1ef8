"""``hexapod_scenario sweep``: one scenario over axes, every case into one table.

The sweeps run as a user runs them: the command in its own process, on its local process
pool or on a Dask distributed cluster that the test starts on localhost (two worker
processes). The tables are compared byte for byte between the executors, after a worker
is killed mid-sweep and after an interrupted sweep is resumed; the walks are
deterministic (in-process, seeded), so equal tables mean no case was lost or changed.
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import pytest
import yaml

from hexapod_bringup.scenario.sweep import SweepError, load_sweep, make_cases, settings_list

CLI = str(Path(sys.executable).parent / "hexapod_scenario")

SWEEP = """\
name: pushes
base:
  duration: 3.0
  settle_time: 1.0
  timeline:
    - {t: 0.0, speed: 0.3, heading: 0.0, turn_rate: 0.0}
  options:
    pushes: [{t: 1.5, force: [0.0, 10.0, 0.0], duration: 0.2, walk_state: 1}]
grid:
  options.pushes.0.walk_state: [1, 4]
  planner.capture_gain: [0.5, 99.0]
random:
  samples: 3
  seed: 7
  axes:
    options.pushes.0.force.1: {uniform: [5.0, 10.0]}
"""
VALID = 6       # capture_gain 99 is out of its range [0, 5]: those 6 cases are invalid


def sweep_cmd(file: Path, out: Path, *extra: str) -> list[str]:
    return [CLI, "sweep", str(file), "--out", str(out), *extra]


def rows(out: Path) -> list[dict]:
    with open(out / "pushes" / "table.csv", newline="") as f:
        return list(csv.DictReader(f))


def wait_for(predicate, proc: subprocess.Popen, what: str, timeout: float = 120.0):
    """Poll ``predicate`` until it returns something true; fail if ``proc`` ends first."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        if proc.poll() is not None:
            pytest.fail(f"the sweep ended ({proc.returncode}) before {what}:\n"
                        f"{proc.communicate()[1]}")
        time.sleep(0.01)
    pytest.fail(f"no {what} within {timeout} s")


def walked(out: Path) -> list[Path]:
    """Return the results of the cases that walked (not the invalid ones) so far."""
    found = []
    for f in (out / "pushes" / "cases").glob("*.json"):
        try:
            if json.loads(f.read_text())["status"] == "ok":
                found.append(f)
        except (OSError, ValueError):
            pass            # being written
    return found


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("sweep") / "pushes.yaml"
    path.write_text(SWEEP)
    return path


@pytest.fixture(scope="module")
def reference(sweep_file, tmp_path_factory) -> Path:
    """Run the sweep once, uninterrupted, on a local pool of two processes."""
    out = tmp_path_factory.mktemp("reference")
    run = subprocess.run(sweep_cmd(sweep_file, out, "--workers", "2"), capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 1, run.stderr         # 1: some cases are invalid
    assert "12 cases (12 run, 0 kept" in run.stdout
    return out


# The file ----------------------------------------------------------------------------------
@pytest.mark.parametrize("text, expected", [
    ("base: {duration: 1}\ngrid: {planner.x: [1]}\nseeds: 3\n",
     "pushes.yaml:3: 'seeds': unknown key"),
    ("base: {duration: 1}\ngrid:\n  planner.capture_gain: 0.5\n",
     "pushes.yaml:3: 'grid.planner.capture_gain': must be a non-empty list"),
    ("base: {duration: 1}\nrandom:\n  samples: 2\n  axes:\n    simulator.terrain_seed: "
     "{gauss: [0, 1]}\n", "pushes.yaml:5: 'random.axes.simulator.terrain_seed': must be one of"),
    ("base: {duration: 1}\nrandom: {samples: 0, axes: {planner.capture_gain: "
     "{uniform: [0, 1]}}}\n", "'random.samples': must be a whole number >= 1, got 0"),
    ("base: nowhere.yaml\ngrid: {planner.capture_gain: [0.5]}\n",
     "pushes.yaml:1: 'base': 'nowhere.yaml' is no file"),
    ("base: {duration: 1}\n", "'grid': a sweep needs at least one axis"),
])
def test_a_sweep_file_with_a_mistake_is_refused_naming_the_line_and_key(tmp_path, text,
                                                                        expected):
    path = tmp_path / "pushes.yaml"
    path.write_text(text)
    with pytest.raises(SweepError) as err:
        load_sweep(path)
    assert expected in str(err.value)


def test_an_axis_that_names_no_place_in_the_scenario_is_refused(tmp_path, capsys):
    path = tmp_path / "pushes.yaml"
    path.write_text(SWEEP.replace("options.pushes.0.walk_state", "options.pushes.2.walk_state"))
    with pytest.raises(SweepError) as err:
        make_cases(load_sweep(path), tmp_path)
    assert "axis 'options.pushes.2.walk_state'" in str(err.value)
    assert "list has 1 items, no index '2'" in str(err.value)
    from hexapod_bringup.scenario.cli import main

    assert main(sweep_cmd(path, tmp_path / "out")[1:]) == 2       # the command, in-process
    assert "no index '2'" in capsys.readouterr().err


def test_the_cases_are_the_grid_in_order_each_with_seeded_draws(sweep_file, tmp_path):
    sweep = load_sweep(sweep_file)
    settings = settings_list(sweep)
    assert len(settings) == 2 * 2 * 3
    # The first axis varies slowest, then the second, then the draws of each grid point.
    assert [s["options.pushes.0.walk_state"] for s in settings] == [1] * 6 + [4] * 6
    assert [s["planner.capture_gain"] for s in settings] == ([0.5] * 3 + [99.0] * 3) * 2
    forces = [s["options.pushes.0.force.1"] for s in settings]
    assert all(5.0 <= f < 10.0 for f in forces) and len(set(forces)) == 12
    assert settings_list(load_sweep(sweep_file)) == settings          # the same every run
    other = tmp_path / "other.yaml"
    other.write_text(SWEEP.replace("seed: 7", "seed: 8"))
    assert [s["options.pushes.0.force.1"] for s in settings_list(load_sweep(other))] != forces
    # A case is the base with its values set, named after the sweep and its index.
    case = make_cases(sweep, tmp_path)[4]
    assert "name: pushes-0004" in case.text and "capture_gain: 99.0" in case.text
    assert f"- {forces[4]}" in case.text


# Running -----------------------------------------------------------------------------------
@pytest.mark.walk
def test_a_sweep_runs_every_case_and_records_the_ones_it_cannot_run(reference, tmp_path):
    table = rows(reference)
    assert [int(r["case"]) for r in table] == list(range(12))
    invalid = [r for r in table if r["status"] == "invalid"]
    assert len(invalid) == 12 - VALID and all(r["planner.capture_gain"] == "99.0"
                                              for r in invalid)
    assert all("'planner.capture_gain'" in r["message"] and "99.0" in r["message"]
               for r in invalid)
    ran = [r for r in table if r["status"] == "ok"]
    assert len(ran) == VALID
    # Pushes of 1-2 N*s (5-10 N for 0.2 s) at walk states 1 and 4: each came, none fells
    # the robot, and it walks on at the commanded 0.3 m/s.
    for r in ran:
        assert r["pushes_applied"] == "1" and r["fell"] == "False"
        assert abs(float(r["speed_mean"]) - 0.3) <= 0.15 * 0.3
    assert (reference / "pushes" / "summary.png").stat().st_size > 10_000
    # A case's scenario file runs alone to the same figures as its row.
    case = reference / "pushes" / "cases" / "0000.yaml"
    from hexapod_bringup.scenario.cli import main

    assert main(["run", str(case), "--out", str(tmp_path), "--quiet"]) == 0   # in-process
    alone = json.loads((tmp_path / "pushes-0000" / "metrics.json").read_text())
    for key in ("speed_mean", "displacement", "z_rmse", "turn_rate_mean"):
        assert repr(alone[key]) == table[0][key], key


@pytest.mark.walk
def test_a_dask_cluster_gives_the_same_table_with_a_worker_killed_mid_sweep(sweep_file,
                                                                             reference,
                                                                             tmp_path):
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        proc = subprocess.Popen(sweep_cmd(sweep_file, tmp_path, "--dask",
                                          cluster.scheduler_address),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            wait_for(lambda: walked(tmp_path), proc, "a case walked")
            busy = wait_for(lambda: [w for w, keys in client.processing().items() if keys],
                            proc, "a worker with a case")
            pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
            os.kill(pid, signal.SIGKILL)
            stdout, stderr = proc.communicate(timeout=300)
        finally:
            proc.kill()
    assert proc.returncode == 1, stderr
    assert f"{VALID} ok, 0 fell, {12 - VALID} invalid, 0 error, 0 crashed" in stdout
    assert len(walked(tmp_path)) == VALID
    assert (tmp_path / "pushes" / "table.csv").read_text() == \
        (reference / "pushes" / "table.csv").read_text()


@pytest.mark.walk
def test_a_killed_worker_loses_no_case_and_an_interrupted_sweep_resumes(sweep_file, reference,
                                                                         tmp_path):
    marks = tmp_path / "pushes" / "cases"

    def running_pid(parent: int):
        """Return the pid in a case's .running mark that is a worker of ``parent``."""
        for mark in marks.glob("*.running"):
            try:
                pid = int(mark.read_text())
                ppid = int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                continue                    # being written, gone, or an earlier run's
            if ppid == parent:
                return pid
        return None

    cmd = sweep_cmd(sweep_file, tmp_path, "--workers", "2")
    # Ctrl-C (the whole process group) once a case has walked.
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        wait_for(lambda: walked(tmp_path), proc, "a case walked")
        os.killpg(proc.pid, signal.SIGINT)
        _, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert "interrupted; the cases that ended are kept" in stderr
    assert "Traceback" not in stderr
    assert not (tmp_path / "pushes" / "table.csv").exists()
    kept = len(list(marks.glob("*.json")))
    assert 1 <= kept < 12
    # The same command resumes; a worker of its pool is killed while it runs a case.
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        os.kill(wait_for(lambda: running_pid(proc.pid), proc, "a case running"),
                signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        proc.kill()
    assert proc.returncode == 1, stderr
    assert "unfinished cases run again on a new pool" in stderr
    assert f"12 cases ({12 - kept} run, {kept} kept from an earlier run)" in stdout
    assert f"{VALID} ok, 0 fell, {12 - VALID} invalid, 0 error, 0 crashed" in stdout
    assert not list(marks.glob("*.running"))
    # No case lost or changed: the table is the uninterrupted run's, byte for byte.
    assert (tmp_path / "pushes" / "table.csv").read_text() == \
        (reference / "pushes" / "table.csv").read_text()


def test_the_shipped_sweep_loads_with_its_cases(tmp_path):
    from hexapod_bringup.scenario.sweep import sweep_file as shipped

    sweep = load_sweep(shipped("push_phases_seeds"))
    cases = make_cases(sweep, tmp_path)
    assert len(cases) == 5 * 6 * 7
    from hexapod_bringup.scenario.spec import load_scenario

    for case in cases[::37]:
        sc = load_scenario(case.path, text=case.text)
        assert len(sc.pushes) == 1 and sc.simulator.terrain == "rough"



@pytest.mark.walk
def test_a_case_with_nothing_to_measure_reports_empty_metrics_with_a_message(tmp_path):
    from hexapod_bringup.scenario.sweep import run_case

    path = tmp_path / "short.yaml"
    path.write_text(SWEEP.replace("  duration: 3.0\n  settle_time: 1.0\n",
                                  "  duration: 1.0\n  settle_time: 0.6\n")
                    .replace("t: 1.5, force", "t: 0.2, force")
                    .replace("    - {t: 0.0, speed: 0.3, heading: 0.0, turn_rate: 0.0}\n",
                             "    - {t: 0.0, speed: 0.3, heading: 0.0, turn_rate: 0.0}\n"
                             "    - {t: 0.5, speed: 0.2}\n"))
    result = run_case(make_cases(load_sweep(path), tmp_path)[0])
    assert result["status"] == "ok"
    assert result["metrics"]["speed_mean"] is None and result["metrics"]["fell"] is False
    assert result["message"].startswith("nothing measured: no segment is longer than "
                                        "settle_time (0.6 s)")


def test_a_bench_gives_its_cases_whole_with_the_same_settings_each(tmp_path):
    from hexapod_bringup.scenario.sweep import documents_sweep

    walk = yaml.safe_load(SWEEP)["base"]
    fast = {**walk, "timeline": [{"t": 0.0, "speed": 0.6, "heading": 0.0, "turn_rate": 0.0}]}
    sweep = documents_sweep("given", [({"speed": 0.3}, walk), ({"speed": 0.6}, fast)],
                            score_estimator=False)
    cases = make_cases(sweep, tmp_path)
    assert [c.settings for c in cases] == [{"speed": 0.3}, {"speed": 0.6}]
    assert [a.path for a in sweep.axes] == ["speed"]
    loaded = [yaml.safe_load(c.text) for c in cases]
    assert loaded[1]["timeline"] == fast["timeline"] and loaded[0]["name"] == "given-0000"
    assert not cases[0].score_estimator and cases[0].digest != make_cases(
        documents_sweep("given", [({"speed": 0.3}, walk)]), tmp_path)[0].digest
    with pytest.raises(ValueError, match="each with the same settings"):
        documents_sweep("given", [({"speed": 0.3}, walk), ({"turn": 0.1}, walk)])


def test_a_result_is_kept_only_for_the_same_scenario_and_the_same_code(tmp_path, monkeypatch):
    """Run with an executor that records what it is given and returns fixed metrics."""
    from hexapod_bringup.scenario import sweep as sweeps

    ran = []

    class Recorder:
        def run(self, cases, done, say):
            for c in cases:
                ran.append(c.index)
                done({"case": c.index, "digest": c.digest, "settings": c.settings,
                      "status": "ok", "message": "", "metrics": {"fell": False,
                                                                 "speed_mean": 0.3}})

    path = tmp_path / "pushes.yaml"
    path.write_text(SWEEP)
    sweep = load_sweep(path)
    assert sweeps.run_sweep(sweep, tmp_path, Recorder())["ran"] == 12
    ran.clear()
    assert sweeps.run_sweep(sweep, tmp_path, Recorder())["kept"] == 12 and ran == []
    # Another draw of the forces: only the cases whose scenario changed run.
    path.write_text(SWEEP.replace("[5.0, 10.0]", "[5.0, 10.5]"))
    assert sweeps.run_sweep(load_sweep(path), tmp_path, Recorder())["ran"] == 12
    ran.clear()
    path.write_text(SWEEP.replace("[5.0, 10.0]", "[5.0, 10.5]")
                    .replace("walk_state: [1, 4]", "walk_state: [1, 5]"))
    summary = sweeps.run_sweep(load_sweep(path), tmp_path, Recorder())
    assert summary["ran"] == 6 and ran == list(range(6, 12))
    # The same file on other code (an edit of a package or a config file): every case.
    monkeypatch.setattr(sweeps, "_CODE", ["edited"])
    ran.clear()
    assert sweeps.run_sweep(load_sweep(path), tmp_path, Recorder())["ran"] == 12
