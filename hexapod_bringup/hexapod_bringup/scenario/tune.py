"""Tuning: an optuna study over named parameters, scored on the cases of a sweep.

Format (config/sweeps/*.tune.yaml; every key documented, unknown keys are errors)::

    name: capture_step                 # identifier (default: the file name)
    description: ...                   # free text
    set: pushes_tuning.yaml            # the scenario set every trial walks: a sweep file
                                       #   (relative to this file) or a sweep shipped
    held_out: pushes_held_out.yaml     # optional: a second sweep, walked by the defaults
                                       #   and by the best trial only
    parameters:                        # tuned: an axis path (sweep.py) set in every case,
      planner.capture_gain: {uniform: [0.0, 2.0]}   # and its range; `log: true` samples
      planner.capture_max: {uniform: [0.02, 0.12]}  #   the range on a log scale
    trials: 50                         # trials to complete (the first: the defaults)
    seed: 0                            # the sampler's seed (optuna's TPE; with the trials
                                       #   made so far when a study resumes)

The objective of a set, minimised: ``fell_share + SPEED_WEIGHT * speed_error``.
``fell_share`` is the share of its cases that fell or did not run (invalid, error or
crashed: values the loader refuses score as falls). ``speed_error`` is the mean over the
cases that walked of |speed_mean - speed_cmd_mean| / speed_cmd_mean. With SPEED_WEIGHT
0.1, a case more walked without a fall outweighs any speed error under 10 / cases.

Trial 0 walks the defaults: each parameter's value in the set's base scenario, else in its
``profile``, else the declared default (planner.* from GaitParams, simulator.* from
SimConfig). Each trial is a sweep of the set's cases with the trial's values set
(``OUT/<name>/trials/NNNN/``), run on the sweep's executor, so its cases run on every
core or on a Dask cluster and a stopped study resumes: the study is kept in optuna's
journal file (``OUT/<name>/study.log``), a trial that was running is run again with the
same values (its finished cases are kept). ``OUT/<name>/trials.csv`` has one row per
trial, ``tuning.json`` the defaults', the best trial's and the held-out figures, and
``tuning.png`` each trial's objective beside the defaults'.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from pathlib import Path
import re
import sys
from typing import Callable

import yaml

from .sweep import (
    Axis,
    Sweep,
    SweepError,
    error_at,
    load_sweep,
    make_cases,
    read_top,
    run_sweep,
    sweep_file,
)

TOP_KEYS = {"name", "description", "set", "held_out", "parameters", "trials", "seed"}
SPEED_WEIGHT = 0.1
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")


@dataclasses.dataclass(frozen=True)
class Parameter:
    """A tuned parameter: an axis path and its range [lo, hi] (``log``: on a log scale)."""

    path: str
    lo: float
    hi: float
    log: bool = False


@dataclasses.dataclass(frozen=True)
class Tuning:
    """A parsed tuning file (module docstring)."""

    name: str
    description: str
    path: str
    set: Sweep
    held_out: Sweep | None
    parameters: tuple
    trials: int
    seed: int


def _sweep_ref(path: str, node, key: str) -> Sweep:
    ref = yaml.safe_load(yaml.serialize(node))
    if not isinstance(ref, str) or not ref:
        raise error_at(path, node, key, "must name a sweep file or a sweep shipped")
    file = beside = Path(path).resolve().parent / ref
    if not file.is_file():
        file = sweep_file(ref)
        if not file.is_file():
            raise error_at(path, node, key, f"{ref!r} is no file ({beside}) and no sweep "
                       f"shipped (config/sweeps/{ref}.yaml)")
    return load_sweep(file)


def load_tuning(path: str | Path) -> Tuning:
    """Parse a tuning file and the sweeps it names; raises SweepError naming the key."""
    path = str(path)
    root, top = read_top(path, TOP_KEYS, ("set", "parameters"))

    def value(key, default=None):
        return yaml.safe_load(yaml.serialize(top[key][1])) if key in top else default

    name = str(value("name", Path(path).name.split(".")[0]))
    if not _NAME.fullmatch(name):
        raise error_at(path, top.get("name", (None, root))[1], "name",
                   f"{name!r} must be letters, digits, '_', '-' or '.'")
    params = []
    spec = value("parameters")
    if not isinstance(spec, dict) or not spec:
        raise error_at(path, top["parameters"][1], "parameters", "must map axis paths to "
                   "{uniform: [lo, hi]}")
    for p, s in spec.items():
        where = f"parameters.{p}"
        rng = s.get("uniform") if isinstance(s, dict) else None
        if (not isinstance(s, dict) or set(s) - {"uniform", "log"} or not isinstance(rng, list)
                or len(rng) != 2 or any(isinstance(x, bool) or not isinstance(x, (int, float))
                                        for x in rng)
                or not all(math.isfinite(x) for x in rng) or rng[0] >= rng[1]):
            raise error_at(path, top["parameters"][1], where, f"must be {{uniform: [lo, hi]}} "
                       f"with lo < hi (and optionally log: true), got {s!r}")
        log = bool(s.get("log", False))
        if log and rng[0] <= 0:
            raise error_at(path, top["parameters"][1], where, f"log: true needs lo > 0, got "
                       f"{rng[0]}")
        if not (p.startswith("planner.") or p.startswith("simulator.")) or p.count(".") != 1:
            raise error_at(path, top["parameters"][1], where, "a tuned parameter is planner.NAME "
                       "or simulator.NAME (the sections with declared defaults)")
        params.append(Parameter(p, float(rng[0]), float(rng[1]), log))
    trials, seed = value("trials", 50), value("seed", 0)
    for key, v in (("trials", trials), ("seed", seed)):
        if isinstance(v, bool) or not isinstance(v, int) or v < (1 if key == "trials" else 0):
            raise error_at(path, top[key][1], key, f"must be a whole number >= "
                       f"{1 if key == 'trials' else 0}, got {v!r}")
    the_set = _sweep_ref(path, top["set"][1], "set")
    held = _sweep_ref(path, top["held_out"][1], "held_out") if "held_out" in top else None
    for sw in (the_set, held):
        if sw is not None:
            clash = {a.path for a in sw.axes} & {p.path for p in params}
            if clash:
                raise SweepError(f"{path}: {sorted(clash)} is both tuned and an axis of "
                                 f"sweep {sw.name}")
    return Tuning(name, str(value("description", "")), path, the_set, held, tuple(params),
                  trials, seed)


def defaults(tuning: Tuning, sweep: Sweep | None = None) -> dict:
    """Return each tuned parameter's value without tuning (module docstring)."""
    from hexapod_sim.simulator import SimConfig
    from hexapod_vmc.core.gait_planner import GaitParams, profile_values

    base = (sweep or tuning.set).base
    out = {}
    for p in tuning.parameters:
        section, key = p.path.split(".")
        given = (base.get(section) or {}).get(key)
        if given is None and section == "planner" and base.get("profile"):
            given = profile_values(str(base["profile"])).get(key)
        if given is None:
            cls = GaitParams if section == "planner" else SimConfig
            fields = {f.name: f for f in dataclasses.fields(cls)}
            if key not in fields:
                raise SweepError(f"{tuning.path}: 'parameters.{p.path}': {cls.__name__} has "
                                 f"no parameter {key!r}")
            given = fields[key].default
        out[p.path] = given
    return out


def with_values(sweep: Sweep, values: dict, name: str) -> Sweep:
    """Return ``sweep`` with each ``values`` path set in every case (one-value grid axes)."""
    return dataclasses.replace(sweep, name=name, grid=sweep.grid + tuple(
        Axis(p, values=(v,)) for p, v in values.items()))


def objective(results: list[dict]) -> dict:
    """Return the objective of a set's results: ``loss``, ``fell_share``, ``speed_error``."""
    walked = [r for r in results if r["status"] == "ok" and not r["metrics"]["fell"]]
    errors = [abs(r["metrics"]["speed_mean"] - r["metrics"]["speed_cmd_mean"])
              / r["metrics"]["speed_cmd_mean"] for r in walked
              if r["metrics"].get("speed_mean") is not None
              and (r["metrics"].get("speed_cmd_mean") or 0) > 0]
    fell_share = 1.0 - len(walked) / len(results)
    speed_error = sum(errors) / len(errors) if errors else 0.0
    return {"loss": fell_share + SPEED_WEIGHT * speed_error, "fell_share": fell_share,
            "speed_error": speed_error, "cases": len(results)}


def evaluate(sweep: Sweep, values: dict, name: str, out: Path, executor,
             say: Callable[[str], None] | None = None) -> dict:
    """Walk ``sweep``'s cases with ``values`` set (a sweep under ``out``); its objective."""
    return objective(run_sweep(with_values(sweep, values, name), out, executor, say)["results"])


def fingerprint(tuning: Tuning) -> str:
    """Return a digest of what a study's trials depend on.

    Its sets' cases, its parameters and their ranges, the sampler's seed and the code.
    """
    import hashlib

    from .sweep import code_version

    parts = [repr(tuning.parameters), str(tuning.seed), code_version()]
    for sweep in (tuning.set, tuning.held_out):
        if sweep is not None:
            parts += [c.text for c in make_cases(sweep, Path("cases"))]
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16]


def run_tuning(tuning: Tuning, out: Path, executor, trials: int | None = None,
               say: Callable[[str], None] | None = None) -> dict:
    """Run the study to ``trials`` (default the file's) complete trials; write the results.

    Returns tuning.json's content.
    """
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    folder = out / tuning.name
    folder.mkdir(parents=True, exist_ok=True)
    storage = JournalStorage(JournalFileBackend(str(folder / "study.log")))
    study = optuna.create_study(study_name=tuning.name, storage=storage, load_if_exists=True,
                                direction="minimize")
    # Seeded by the file's seed and the trials made so far: a study run afresh proposes the
    # same trials every time, and a resumed one does not propose the earlier ones again.
    study.sampler = optuna.samplers.TPESampler(seed=tuning.seed * 100_003 + len(study.trials))
    dists = {p.path: optuna.distributions.FloatDistribution(p.lo, p.hi, log=p.log)
             for p in tuning.parameters}
    made = study.user_attrs.get("fingerprint")
    if made is None and not study.trials:
        study.set_user_attr("fingerprint", fingerprint(tuning))
    elif made != fingerprint(tuning):
        raise SweepError(f"{folder / 'study.log'}: this study was made by another version of "
                         f"{tuning.path} (its set, held-out set, parameters or seed differ, or "
                         "the project's code changed): choose another --out, or remove that "
                         "folder to start afresh")
    base_values = defaults(tuning)
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        study.tell(t.number, state=TrialState.FAIL)     # stopped: run it again, same values
        study.enqueue_trial(t.params, skip_if_exists=False)
    if not study.trials:
        study.enqueue_trial(base_values)
    want = trials or tuning.trials
    ran = 0
    while len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))) < want:
        trial = study.ask(dists)
        n = len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
        name = f"{n:04d}"
        result = evaluate(tuning.set, trial.params, name, folder / "trials", executor)
        for k, v in result.items():
            trial.set_user_attr(k, v)
        study.tell(trial, result["loss"])
        ran += 1
        if say:
            say(f"trial {n}: {json.dumps(trial.params)}: loss {result['loss']:.4f} (fell "
                f"{result['fell_share']:.3f}, speed error {result['speed_error']:.4f})")
    done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    first = done[0]
    best = min(done, key=lambda t: (t.value, t.number))
    summary = {"name": tuning.name, "trials": len(done), "trials_run": ran,
               "defaults": {"values": first.params, **first.user_attrs},
               "best": {"trial": done.index(best), "values": best.params, **best.user_attrs}}
    if tuning.held_out is not None:
        held = {}
        for label, values in (("defaults", defaults(tuning, tuning.held_out)),
                              ("best", best.params)):
            held[label] = {"values": values, **evaluate(tuning.held_out, values, label,
                                                       folder / "held_out", executor)}
        summary["held_out"] = held
    _write_trials(tuning, done, folder / "trials.csv")
    _plot(tuning, done, summary, folder / "tuning.png")
    (folder / "tuning.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary


def _write_trials(tuning: Tuning, done: list, file: Path) -> None:
    cols = ["trial", *[p.path for p in tuning.parameters], "loss", "fell_share",
            "speed_error", "cases"]
    with open(file, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for i, t in enumerate(done):
            w.writerow([i, *[repr(t.params[p.path]) for p in tuning.parameters],
                        *[repr(t.user_attrs[k]) for k in cols[-4:]]])


def _plot(tuning: Tuning, done: list, summary: dict, file: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.2))
    loss = [t.value for t in done]
    ax.plot(range(len(loss)), loss, "o", label="trial")
    ax.plot(range(len(loss)), [min(loss[:i + 1]) for i in range(len(loss))], "-",
            label="best so far")
    ax.axhline(loss[0], color="C3", ls="--", label="the defaults (trial 0)")
    ax.set_xlabel("trial")
    ax.set_ylabel(f"fell share + {SPEED_WEIGHT} x speed error")
    ax.set_title(f"tuning {tuning.name}: {', '.join(p.path for p in tuning.parameters)}",
                 fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(file, dpi=90)
    plt.close(fig)


def main(file: str, out: str, dask: str | None, workers: int | None, trials: int | None,
         quiet: bool) -> int:
    """Run ``hexapod_scenario tune``; return its exit status (0, 2: a bad file, 130)."""
    from .sweep import executor_for

    try:
        tuning = load_tuning(file)
        say = None if quiet else (lambda text: print(text, file=sys.stderr, flush=True))
        with executor_for(dask, workers) as executor:
            summary = run_tuning(tuning, Path(out), executor, trials, say)
    except (SweepError, ValueError) as err:
        print(f"hexapod_scenario tune: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hexapod_scenario tune: interrupted; the trials and cases that ended are kept: "
              "run the same command to resume", file=sys.stderr)
        return 130
    d, b = summary["defaults"], summary["best"]
    print(f"tune {tuning.name}: {summary['trials']} trials ({summary['trials_run']} run); "
          f"defaults {json.dumps(d['values'])}: loss {d['loss']:.4f}; best trial "
          f"{b['trial']} {json.dumps(b['values'])}: loss {b['loss']:.4f}")
    if "held_out" in summary:
        h = summary["held_out"]
        print(f"held out ({h['best']['cases']} cases): defaults loss "
              f"{h['defaults']['loss']:.4f} (fell {h['defaults']['fell_share']:.3f}), best "
              f"loss {h['best']['loss']:.4f} (fell {h['best']['fell_share']:.3f})")
    print(f"-> {Path(out) / tuning.name}/tuning.json")
    return 0
