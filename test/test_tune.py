"""``hexapod_scenario tune``: an optuna study over named parameters on a sweep's cases.

A short study (two trials, interrupted in the second and resumed) as a user runs it (the
command in its own process, the local pool): the first trial walks the configured
defaults, every trial's objective is the documented formula of its own table (recomputed
here from table.csv), the best trial is the least, the held-out set is walked by the
defaults and the best, an interrupted study resumes with the trials it had, and a changed
file is not mixed into an earlier study.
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

from hexapod_bringup.scenario.sweep import SweepError
from hexapod_bringup.scenario.tune import load_tuning

CLI = str(Path(sys.executable).parent / "hexapod_scenario")
REPO = Path(__file__).resolve().parents[1]

SET = """\
name: small_set
base:
  duration: 2.0
  settle_time: 0.5
  timeline:
    - {t: 0.0, speed: 0.3, heading: 0.0, turn_rate: 0.0}
  options:
    pushes: [{t: 1.0, force: [0.0, 10.0, 0.0], duration: 0.2, walk_state: 1}]
grid:
  options.pushes.0.walk_state: [1, 4]
"""
TUNING = """\
name: small
set: small_set.yaml
held_out: held.yaml
parameters:
  planner.capture_gain: {uniform: [0.0, 2.0]}
  planner.capture_max: {uniform: [0.02, 0.12]}
trials: 2
seed: 0
"""


def tuning_files(folder: Path) -> Path:
    (folder / "small_set.yaml").write_text(SET)
    (folder / "held.yaml").write_text(SET.replace("name: small_set", "name: held")
                                      .replace("[1, 4]", "[2]"))
    (folder / "small.yaml").write_text(TUNING)
    return folder / "small.yaml"


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def loss_of(table: list[dict]) -> float:
    """Return the documented objective of a trial's table: fell share + 0.1 x speed error."""
    walked = [r for r in table if r["status"] == "ok" and r["fell"] == "False"]
    err = [abs(float(r["speed_mean"]) - float(r["speed_cmd_mean"])) / float(r["speed_cmd_mean"])
           for r in walked]
    return (1 - len(walked) / len(table)) + 0.1 * (sum(err) / len(err) if err else 0.0)


@pytest.mark.walk
def test_a_study_starts_from_the_defaults_scores_each_trial_and_resumes(tmp_path):
    file = tuning_files(tmp_path)
    out = tmp_path / "out"
    cmd = [CLI, "tune", str(file), "--out", str(out), "--workers", "2"]
    # Ctrl-C in the second trial: the first is kept, the second runs again.
    first = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             start_new_session=True)
    try:
        end = time.monotonic() + 300
        second = out / "small" / "trials" / "0001" / "cases"
        while not list(second.glob("*.running")):      # a case of the second trial runs
            assert first.poll() is None and time.monotonic() < end, first.communicate()
            time.sleep(0.01)
        os.killpg(first.pid, signal.SIGINT)
        _, stderr = first.communicate(timeout=120)
    finally:
        first.kill()
    assert first.returncode == 130, stderr
    assert "interrupted; the trials and cases that ended are kept" in stderr
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert "tune small: 2 trials (1 run)" in run.stdout
    trials = read_csv(out / "small" / "trials.csv")
    assert [int(t["trial"]) for t in trials] == [0, 1]
    # Trial 0 walks the configured defaults (config/gait_planner.yaml).
    configured = yaml.safe_load((REPO / "config" / "gait_planner.yaml").read_text())
    planner = configured["/**/gait_planner"]["ros__parameters"]
    assert float(trials[0]["planner.capture_gain"]) == planner["capture_gain"]
    assert float(trials[0]["planner.capture_max"]) == planner["capture_max"]
    # The other samples the ranges; each trial's objective is its table's.
    assert trials[1]["planner.capture_gain"] != trials[0]["planner.capture_gain"]
    for t in trials:
        assert 0.0 <= float(t["planner.capture_gain"]) <= 2.0
        assert 0.02 <= float(t["planner.capture_max"]) <= 0.12
        table = read_csv(out / "small" / "trials" / f"{int(t['trial']):04d}" / "table.csv")
        assert len(table) == 2 and all(r["planner.capture_gain"] == t["planner.capture_gain"]
                                       for r in table)
        assert abs(float(t["loss"]) - loss_of(table)) <= 1e-12
    summary = json.loads((out / "small" / "tuning.json").read_text())
    losses = [float(t["loss"]) for t in trials]
    assert summary["best"]["trial"] == losses.index(min(losses))
    assert summary["defaults"]["loss"] == losses[0]
    held = summary["held_out"]
    assert held["defaults"]["values"] == {"planner.capture_gain": planner["capture_gain"],
                                          "planner.capture_max": planner["capture_max"]}
    assert held["best"]["values"] == summary["best"]["values"]
    for label in ("defaults", "best"):
        table = read_csv(out / "small" / "held_out" / label / "table.csv")
        assert len(table) == 1 and abs(held[label]["loss"] - loss_of(table)) <= 1e-12
    assert (out / "small" / "tuning.png").stat().st_size > 5_000
    # A study made by another version of the file is not mixed with it.
    file.write_text(TUNING.replace("{uniform: [0.0, 2.0]}", "{uniform: [0.0, 3.0]}"))
    other = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert other.returncode == 2 and "was made by another version of" in other.stderr


@pytest.mark.parametrize("change, expected", [
    (("planner.capture_gain", "controller.k_z"), "'parameters.controller.k_z': a tuned "
     "parameter is planner.NAME or simulator.NAME"),
    (("{uniform: [0.0, 2.0]}", "{uniform: [2.0, 0.0]}"), "with lo < hi"),
    (("trials: 2", "trials: 0"), "'trials': must be a whole number >= 1, got 0"),
    (("set: small_set.yaml", "set: none.yaml"), "'none.yaml' is no file"),
    (("planner.capture_gain", "planner.capture_gian"), "GaitParams has no parameter "
     "'capture_gian'"),
])
def test_a_tuning_file_with_a_mistake_is_refused_naming_the_key(tmp_path, change, expected):
    file = tuning_files(tmp_path)
    file.write_text(TUNING.replace(*change))
    with pytest.raises(SweepError) as err:
        from hexapod_bringup.scenario.tune import defaults
        defaults(load_tuning(file))
    assert expected in str(err.value)


def test_the_shipped_tuning_loads_with_its_sets_and_starts_from_the_defaults():
    from hexapod_bringup.scenario.tune import defaults

    tuning = load_tuning(REPO / "config" / "tuning" / "push_recovery.yaml")
    assert tuning.set.name == "pushes_tuning" and tuning.held_out.name == "pushes_held_out"
    configured = yaml.safe_load((REPO / "config" / "gait_planner.yaml").read_text())
    planner = configured["/**/gait_planner"]["ros__parameters"]
    assert defaults(tuning) == {p.path: planner[p.path.split(".")[1]] for p in tuning.parameters}
