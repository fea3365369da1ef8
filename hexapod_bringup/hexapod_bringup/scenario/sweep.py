"""Sweeps: one scenario run over axes of its settings, every case into one table.

Format (config/sweeps/*.yaml; every key documented, unknown keys are errors)::

    name: push_phases                  # identifier (default: the file name); letters,
                                       #   digits, _ - . (it names the results folder)
    description: ...                   # free text
    base: my_walk.yaml                 # the scenario every case starts from: a scenario
                                       #   file (relative to this file's folder), a
                                       #   scenario shipped by name (config/scenarios/
                                       #   <name>.yaml), or a scenario written here as a
                                       #   mapping (spec.py's format)
    grid:                              # every combination of these values (a product;
      planner.capture_gain: [0.0, 0.5] #   the first axis varies slowest)
      options.pushes.0.walk_state: [1, 2, 3, 4, 5, 6]
    random:                            # optional: `samples` draws for each grid point
      samples: 10                      #   (without a grid: `samples` cases)
      seed: 0                          # the draws: the same on every run and executor
      axes:
        simulator.terrain_seed: {integers: [0, 1000]}      # lo <= n <= hi
        simulator.terrain_height: {uniform: [0.0, 0.03]}   # lo <= x < hi
        options.pushes.0.force.1: {choice: [10.0, 20.0]}

An axis is a path into the base scenario's document: names of mapping keys and list
indices, joined by dots (``timeline.0.speed``, ``options.pushes.0.force.1``). A key that
the base lacks is added (``planner.capture_gain`` with no ``planner`` section); a list
index must exist. Each case is the base with its axes' values set, checked by the scenario
loader (spec.py) as a file would be: a case it refuses is recorded ``invalid`` with the
loader's message, and the other cases run.

Results, under ``OUT/<name>/``:

- ``cases/NNNN.yaml``: each case's scenario (``hexapod_scenario run`` runs it alone);
- ``cases/NNNN.json``: its settings, status and metrics (written when the case ends);
- ``table.csv``: one row per case, in case order: ``case``, ``status`` (``ok``: it ran,
  fallen or not; ``invalid``, ``error``: an exception in the run, ``crashed``: its worker
  died ``MAX_ATTEMPTS`` times while running it), ``message``, the axes, then the metrics
  (metrics.py's scalars, lists as ``name_0``, ``name_1``, ...; ``pushes_applied``: the
  pushes that started; ``x_max``: the body's largest x [m]) without the wall-clock ones,
  so that the table of a run does not depend on where or how fast it ran;
- ``summary.png``: per axis, the mean speed of each case against the axis' value, falls
  marked.

A sweep that is stopped (Ctrl-C, a killed driver) resumes: run the same command again and
only the cases without a result of the same scenario and the same code (code_version: the
project's modules and config files) run. Cases run on an executor:
:class:`LocalPool` (default: a process pool on every core) or :class:`DaskCluster` (a
Dask distributed scheduler's address; the workers run in this project's environment).
"""

from __future__ import annotations

from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
import copy
import csv
import dataclasses
from dataclasses import dataclass
import hashlib
import itertools
import json
import math
import os
from pathlib import Path
import re
import sys
import traceback
from typing import Callable

import yaml

from hexapod_common import read_text

from . import spec
from .spec import ScenarioError

TOP_KEYS = {"name", "description", "base", "grid", "random"}
RANDOM_KEYS = {"samples", "seed", "axes"}
DISTRIBUTIONS = ("uniform", "integers", "choice")
STATUSES = ("ok", "invalid", "error", "crashed")
#: Metrics left out of the table: they measure the machine, not the walk.
MACHINE_METRICS = {"wall_time", "real_time_factor", "scenario", "backend"}
#: The table's first metric columns (the others follow in name order).
FIRST_METRICS = ("fell", "fell_at", "pushes_applied", "speed_mean", "speed_cmd_mean",
                 "speed_rmse", "heading_rmse", "turn_rate_mean", "turn_rate_rmse",
                 "displacement", "gait_cycles")
#: A case whose worker died this many times while running it is recorded ``crashed``
#: (Dask's scheduler counts the same: distributed.scheduler.allowed-failures, 3).
MAX_ATTEMPTS = 3
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")


class SweepError(ValueError):
    """A sweep file is malformed; the message names the file, line and key."""


@dataclass(frozen=True)
class Axis:
    """One swept setting: a path into the scenario and its values or distribution."""

    path: str
    values: tuple = ()                  # a grid axis
    distribution: str = ""              # a random axis: uniform, integers or choice
    args: tuple = ()

    def draw(self, rng) -> object:
        """Return one value of a random axis from ``rng`` (numpy Generator)."""
        if self.distribution == "uniform":
            return float(rng.uniform(self.args[0], self.args[1]))
        if self.distribution == "integers":
            return int(rng.integers(self.args[0], self.args[1], endpoint=True))
        return self.args[int(rng.integers(len(self.args)))]


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file (module docstring)."""

    name: str
    description: str
    path: str                           # the sweep file
    base: dict                          # the base scenario's document
    base_dir: str                       # the folder a relative robot file is found from
    grid: tuple                         # Axis, with values
    random: tuple                       # Axis, with a distribution
    samples: int
    seed: int
    #: Cases given whole instead of base + axes: ((settings, scenario document), ...), as
    #: a bench makes them (documents_sweep).
    documents: tuple = ()
    #: Whether each case scores the state estimator beside a run from the truth, as
    #: ``hexapod_scenario run`` does (a bench that needs only falls and speeds: False).
    score_estimator: bool = True

    @property
    def axes(self) -> tuple:
        if self.documents:
            return tuple(Axis(p) for p in self.documents[0][0])
        return self.grid + self.random


def documents_sweep(name: str, items: list[tuple[dict, dict]], description: str = "",
                    score_estimator: bool = True) -> Sweep:
    """Return a sweep of the given cases: ``items`` are (settings, scenario document) pairs.

    A bench whose cases are not a product of axes (bench/command_envelope.py: each
    command's duration follows its ramp) runs them so, on the same executors and with the
    same results folder; every ``settings`` has the same keys (the table's axis columns).
    """
    if not items or any(list(s) != list(items[0][0]) for s, _ in items):
        raise ValueError(f"sweep {name}: cases must be given, each with the same settings")
    return Sweep(name, description, f"<{name}>", {}, ".", (), (), 0, 0,
                 tuple((dict(s), copy.deepcopy(d)) for s, d in items), score_estimator)


@dataclass(frozen=True)
class Case:
    """One run of a sweep: its index, settings and scenario text."""

    index: int
    settings: dict                      # axis path -> value
    text: str                           # the scenario's YAML
    path: str                           # where its YAML is written
    label: str                          # names it in messages: <sweep>/cases/NNNN.yaml, the
                                        #   same wherever the results are
    score_estimator: bool = True        # run_inprocess's: the estimator scored beside a run
                                        #   from the truth (metrics' estimation.*)
    code: str = ""                      # code_version() of the run (run_sweep sets it)

    @property
    def digest(self) -> str:
        """Return what a kept result must match: the scenario, the options and the code."""
        extra = "" if self.score_estimator else "\n# without the estimator's score"
        return hashlib.sha256((self.text + extra + self.code).encode()).hexdigest()[:16]


#: The packages a case's result depends on, with their installed config/ files.
CODE_PACKAGES = ("hexapod_common", "hexapod_sim", "hexapod_vmc", "hexapod_bringup")
_CODE: list[str] = []


def code_version() -> str:
    """Return a digest of the project's code and configuration as installed here.

    Every module of CODE_PACKAGES and every file of their share/<package>/config/: a kept
    result counts only for the same code, so a sweep resumed after an edit (or a bench run
    again on other code) runs its cases afresh instead of mixing in old results.
    """
    if not _CODE:
        import importlib

        from hexapod_common import share_directory

        digest = hashlib.sha256()
        for name in CODE_PACKAGES:
            root = Path(importlib.import_module(name).__file__).resolve().parent
            config = share_directory(name) / "config"
            files = sorted(root.rglob("*.py")) + (sorted(p for p in config.rglob("*")
                                                         if p.is_file())
                                                  if config.is_dir() else [])
            for f in files:
                digest.update(f"{name}:{f.name}".encode())
                digest.update(f.read_bytes())
        _CODE.append(digest.hexdigest()[:16])
    return _CODE[0]


# The file --------------------------------------------------------------------------------
def error_at(path: str, node, key: str, msg: str) -> SweepError:
    """Return a SweepError naming the file, ``node``'s line and ``key`` (as spec.py's)."""
    return spec._err(path, node, key, msg, SweepError)


def mapping_at(path: str, node, key: str) -> dict:
    """Return a mapping node's {key: (key node, value node)} (as spec.py's).

    Raises SweepError for another kind of node or a key given twice.
    """
    return spec._mapping(path, node, key, SweepError)


def read_top(path: str, known: set, required: tuple) -> tuple:
    """Return a file's (root node, top-level mapping).

    Raises SweepError naming a key that is unknown or missing.
    """
    root = compose(path)
    top = mapping_at(path, root, "<top>")
    for k, (knode, _) in top.items():
        if k not in known:
            raise error_at(path, knode, k, f"unknown key; known: {sorted(known)}")
    for req in required:
        if req not in top:
            raise error_at(path, root, req, "is required")
    return root, top


def compose(path: str):
    """Return a YAML file's node tree (line numbers for errors); SweepError if unreadable."""
    try:
        root = yaml.compose(read_text(path))
    except ValueError as err:
        raise SweepError(str(err)) from None
    except yaml.YAMLError as err:
        raise SweepError(f"{path}: not valid YAML: {err}") from None
    if root is None:
        raise SweepError(f"{path}:1: the file is empty")
    return root


def _data(node):
    return yaml.safe_load(yaml.serialize(node))


def _axis_path(path: str, node, key: str) -> str:
    if not key or any(not part for part in key.split(".")):
        raise error_at(path, node, key or "<axis>", "an axis is a dotted path such as "
                   "planner.capture_gain or options.pushes.0.walk_state")
    return key


def _base(path: str, node) -> tuple[dict, str, str]:
    """Return the base scenario's document, the folder it is relative to, and its source."""
    from hexapod_common import config_file

    if isinstance(node, yaml.MappingNode):
        return _data(node), str(Path(path).resolve().parent), "inline"
    ref = _data(node)
    if not isinstance(ref, str) or not ref:
        raise error_at(path, node, "base", "must be a scenario file, a scenario's name or a "
                   "scenario mapping")
    file = (Path(path).resolve().parent / ref).resolve()
    if not file.is_file():
        shipped = config_file("hexapod_bringup", "scenarios") / f"{ref}.yaml"
        if not shipped.is_file():
            raise error_at(path, node, "base", f"{ref!r} is no file ({file}) and no scenario "
                       f"shipped (config/scenarios/{ref}.yaml)")
        file = shipped
    try:
        doc = yaml.safe_load(read_text(file))
    except (ValueError, yaml.YAMLError) as err:
        raise error_at(path, node, "base", str(err)) from None
    if not isinstance(doc, dict):
        raise error_at(path, node, "base", f"{file}: not a scenario mapping")
    return doc, str(file.parent), str(file)


def sweep_file(ref: str) -> Path:
    """Return the sweep file ``ref`` names: a path, or a sweep shipped by name.

    A sweep shipped: share/hexapod_bringup/config/sweeps/<ref>.yaml. A path that is
    neither is returned as given (its load then names it).
    """
    from hexapod_common import config_file

    path = Path(ref)
    if path.is_file() or path.suffix:
        return path
    try:
        shipped = config_file("hexapod_bringup", f"sweeps/{ref}.yaml")
    except (FileNotFoundError, ValueError):
        return path
    return shipped if Path(shipped).is_file() else path


def load_sweep(path: str | Path) -> Sweep:
    """Parse a sweep file; raises SweepError naming file, line and key.

    The cases' scenarios are checked when they are made (:func:`make_cases`).
    """
    path = str(path)
    root, top = read_top(path, TOP_KEYS, ("base",))
    name = str(_data(top["name"][1])) if "name" in top else Path(path).stem
    if not _NAME.fullmatch(name):
        raise error_at(path, top["name"][1] if "name" in top else root, "name",
                   f"{name!r} must be letters, digits, '_', '-' or '.'")
    description = str(_data(top["description"][1])) if "description" in top else ""
    base, base_dir, _ = _base(path, top["base"][1])
    grid = []
    if "grid" in top:
        for key, (knode, vnode) in mapping_at(path, top["grid"][1], "grid").items():
            values = _data(vnode)
            if not isinstance(values, list) or not values:
                raise error_at(path, vnode, f"grid.{key}", "must be a non-empty list of values")
            grid.append(Axis(_axis_path(path, knode, key), values=tuple(values)))
    rand, samples, seed = [], 0, 0
    if "random" in top:
        r = mapping_at(path, top["random"][1], "random")
        for k, (knode, _) in r.items():
            if k not in RANDOM_KEYS:
                raise error_at(path, knode, f"random.{k}", f"unknown key; known: "
                           f"{sorted(RANDOM_KEYS)}")
        for req in ("samples", "axes"):
            if req not in r:
                raise error_at(path, top["random"][1], f"random.{req}", "is required")
        samples = _data(r["samples"][1])
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            raise error_at(path, r["samples"][1], "random.samples", f"must be a whole number "
                       f">= 1, got {samples!r}")
        seed = _data(r["seed"][1]) if "seed" in r else 0
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise error_at(path, r["seed"][1], "random.seed", f"must be a whole number >= 0, "
                       f"got {seed!r}")
        for key, (knode, vnode) in mapping_at(path, r["axes"][1], "random.axes").items():
            where = f"random.axes.{key}"
            spec = _data(vnode)
            if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in \
                    DISTRIBUTIONS:
                raise error_at(path, vnode, where, f"must be one of {{uniform: [lo, hi]}}, "
                           f"{{integers: [lo, hi]}}, {{choice: [values]}}; got {spec!r}")
            dist, args = next(iter(spec.items()))
            if not isinstance(args, list) or not args:
                raise error_at(path, vnode, where, f"{dist}: must be a non-empty list")
            if dist in ("uniform", "integers"):
                kind = int if dist == "integers" else (int, float)
                if (len(args) != 2 or any(isinstance(a, bool) or not isinstance(a, kind)
                                          for a in args)
                        or not all(math.isfinite(a) for a in args) or args[0] > args[1]):
                    raise error_at(path, vnode, where, f"{dist}: must be [lo, hi] with "
                               f"{'whole ' if dist == 'integers' else ''}numbers lo <= hi, "
                               f"got {args!r}")
            rand.append(Axis(_axis_path(path, knode, key), distribution=dist,
                             args=tuple(args)))
    paths = [a.path for a in grid + rand]
    for p in paths:
        if paths.count(p) > 1:
            raise SweepError(f"{path}: axis {p!r} is both in grid and in random.axes")
    if not paths:
        raise error_at(path, root, "grid", "a sweep needs at least one axis (grid or random)")
    return Sweep(name, description, path, base, base_dir, tuple(grid), tuple(rand), samples,
                 seed)


# Cases -----------------------------------------------------------------------------------
def set_path(doc: dict, path: str, value) -> None:
    """Set ``value`` at the dotted ``path`` of the scenario document ``doc`` (in place).

    Raises:
        ValueError: naming the path's part that is no mapping key or list index there.
    """
    parts = path.split(".")
    node = doc
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        where = ".".join(parts[:i + 1])
        if isinstance(node, list):
            if not re.fullmatch(r"\d+", part) or int(part) >= len(node):
                raise ValueError(f"axis {path!r}: {where!r}: the base's list has "
                                 f"{len(node)} items, no index {part!r}")
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        elif isinstance(node, dict):
            if last:
                node[part] = value
            else:
                if node.get(part) is None:
                    node[part] = {}
                node = node[part]
        else:
            raise ValueError(f"axis {path!r}: {'.'.join(parts[:i])!r} is a value "
                             f"({node!r}), not a mapping or list")


def _absolute_robot(doc: dict, base_dir: str) -> None:
    robot = doc.get("robot")
    if isinstance(robot, str):
        from hexapod_common.robot_config import ROBOTS

        if robot not in ROBOTS and not Path(robot).is_absolute():
            doc["robot"] = str((Path(base_dir) / robot).resolve())


def settings_list(sweep: Sweep) -> list[dict]:
    """Return every case's settings (axis path -> value), in case order.

    Grid points in product order (the first axis slowest), each with ``samples`` random
    draws; draw ``j`` of grid point ``g`` comes from the seed (seed, g, j), so a case's
    values do not depend on the other cases or on the order they run in.
    """
    import numpy as np

    points = (list(itertools.product(*(a.values for a in sweep.grid))) if sweep.grid
              else [()])
    out = []
    for g, point in enumerate(points):
        fixed = {a.path: v for a, v in zip(sweep.grid, point)}
        for j in range(sweep.samples if sweep.random else 1):
            rng = np.random.default_rng([sweep.seed, g, j])
            out.append({**fixed, **{a.path: a.draw(rng) for a in sweep.random}})
    return out


def make_cases(sweep: Sweep, folder: Path) -> list[Case]:
    """Return the sweep's cases, their scenarios written under ``folder`` (cases/NNNN.yaml).

    Raises:
        SweepError: an axis names no place in the base scenario.
    """
    given = sweep.documents or [(s, None) for s in settings_list(sweep)]
    width = max(4, len(str(len(given) - 1)))
    cases = []
    for i, (settings, whole) in enumerate(given):
        doc = copy.deepcopy(sweep.base if whole is None else whole)
        for p, v in settings.items() if whole is None else ():
            try:
                set_path(doc, p, v)
            except ValueError as err:
                raise SweepError(f"{sweep.path}: {err}") from None
        doc["name"] = f"{sweep.name}-{i:0{width}d}"
        _absolute_robot(doc, sweep.base_dir)
        text = (f"# Case {i} of sweep {sweep.name} ({Path(sweep.path).name}): "
                + json.dumps(settings) + "\n" + yaml.safe_dump(doc, sort_keys=False))
        file = f"{i:0{width}d}.yaml"
        cases.append(Case(i, settings, text, str(folder / file),
                          f"{sweep.name}/{folder.name}/{file}", sweep.score_estimator))
    return cases


# One case (in a worker) ------------------------------------------------------------------
def flat_metrics(metrics: dict) -> dict:
    """Return the table's metric columns of one run's metrics (module docstring)."""
    out = {}
    for key, value in metrics.items():
        if key in MACHINE_METRICS or key == "segments":
            continue
        if isinstance(value, dict):
            for k, v in flat_metrics(value).items():
                out[f"{key}.{k}"] = v
        elif isinstance(value, (list, tuple)):
            if all(isinstance(v, (int, float, bool)) or v is None for v in value):
                for j, v in enumerate(value):
                    out[f"{key}_{j}"] = v
        else:
            out[key] = value
    return out


def run_case(case: Case) -> dict:
    """Run one case in-process; return its result (never raises for the case's faults).

    The result: ``case``, ``digest`` (of its scenario), ``settings``, ``status`` (ok,
    invalid, error), ``message`` and ``metrics`` (metrics.json's, plus pushes_applied and
    x_max).
    """
    from .inprocess import run_inprocess
    from .spec import load_scenario

    out = {"case": case.index, "digest": case.digest, "settings": case.settings,
           "status": "ok", "message": "", "metrics": None}
    try:
        sc = load_scenario(case.label, text=case.text)
    except ScenarioError as err:
        out.update(status="invalid", message=str(err))
        return out
    try:
        metrics, arrays = run_inprocess(sc, score_estimator=case.score_estimator)
    except Exception as err:            # noqa: BLE001 - the case is recorded, not lost
        out.update(status="error", message=f"{type(err).__name__}: {err}",
                   traceback=traceback.format_exc())
        return out
    metrics["pushes_applied"] = int(len(arrays["pushes"]))
    metrics["x_max"] = float(arrays["x"].max()) if len(arrays["x"]) else None
    if metrics.get("speed_mean") is None:
        out["message"] = (f"nothing measured: no segment is longer than settle_time "
                          f"({sc.settle_time:g} s), so the speed and turn-rate figures "
                          "are null")
    out["metrics"] = metrics
    return out


def unfinished(case: Case, message: str, status: str = "crashed") -> dict:
    """Return the result of a case that did not run to its end.

    Its worker died (``status`` "crashed"), or the executor could not run it ("error").
    """
    return {"case": case.index, "digest": case.digest, "settings": case.settings,
            "status": status, "message": message, "metrics": None}


# Executors -------------------------------------------------------------------------------
def _run_marked(case: Case) -> dict:
    """Return run_case's result; ``cases/NNNN.running`` holds the worker's pid meanwhile.

    A local pool's worker: the mark left by one that died names the case it was running.
    """
    mark = Path(case.path).with_suffix(".running")
    mark.write_text(f"{os.getpid()}\n")
    try:
        return run_case(case)
    finally:
        mark.unlink(missing_ok=True)


def _ignore_interrupts() -> None:
    """Make a local pool's worker leave Ctrl-C to the driver, which stops the pool."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _Executor:
    """What both executors share: ``with executor:`` closes it at the end."""

    def close(self) -> None:
        """Release what the executor holds (its processes or its connection)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class LocalPool(_Executor):
    """Cases on a process pool of this machine (``workers`` processes; default every core).

    The pool lives from the first ``run`` to ``close`` (a tuning's trials share it). On
    Ctrl-C the driver stops it, dropping the cases running (they run again on resume). A
    worker that dies (killed, out of memory) breaks the pool. The cases it was running
    (their ``.running`` marks are left) count an attempt each, and every unfinished case
    runs again on a new pool; a case at ``MAX_ATTEMPTS`` is recorded ``crashed``.
    """

    def __init__(self, workers: int | None = None) -> None:
        self.workers = workers or len(os.sched_getaffinity(0))
        if self.workers < 1:
            raise ValueError(f"workers: {self.workers} must be >= 1")
        self._pool: ProcessPoolExecutor | None = None

    def __str__(self) -> str:
        return f"a local pool of {self.workers} processes"

    def close(self) -> None:
        """Stop the pool's processes (after their cases)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def run(self, cases: list[Case], done: Callable[[dict], None],
            say: Callable[[str], None] = lambda text: None) -> None:
        attempts = {c.index: 0 for c in cases}
        todo = list(cases)
        while todo:
            if self._pool is None:
                self._pool = ProcessPoolExecutor(self.workers, initializer=_ignore_interrupts)
            pool = self._pool
            running = {pool.submit(_run_marked, c): c for c in todo}
            todo = []
            try:
                while running:
                    finished, _ = wait(running, return_when=FIRST_COMPLETED)
                    for f in finished:
                        case = running.pop(f)
                        try:
                            result = f.result()
                        except BrokenProcessPool:
                            mark = Path(case.path).with_suffix(".running")
                            if mark.exists():           # it was running when one died
                                mark.unlink()
                                attempts[case.index] += 1
                                say(f"case {case.index}: its worker died (attempt "
                                    f"{attempts[case.index]} of {MAX_ATTEMPTS})")
                            if attempts[case.index] >= MAX_ATTEMPTS:
                                done(unfinished(case, f"its worker process died "
                                                   f"{MAX_ATTEMPTS} times running it"))
                            else:
                                todo.append(case)
                            continue
                        except Exception as err:    # noqa: BLE001 - e.g. not picklable
                            result = unfinished(case, f"{type(err).__name__}: {err}", "error")
                        done(result)
            except KeyboardInterrupt:
                # Ctrl-C: the cases running are dropped (their workers ignore it), the rest
                # cancelled; the finished ones' results are kept.
                processes = list(getattr(pool, "_processes", {}).values())
                pool.shutdown(wait=False, cancel_futures=True)
                for proc in processes:
                    proc.terminate()
                self._pool = None
                raise
            if todo:                            # the pool broke: a new one for the rest
                pool.shutdown(wait=True, cancel_futures=True)
                self._pool = None
                todo.sort(key=lambda c: c.index)
                say(f"a worker died: {len(todo)} unfinished cases run again on a new pool")


class DaskCluster(_Executor):
    """Cases on a Dask distributed cluster: its scheduler's ``address`` (tcp://host:port).

    The workers need this project's environment (``./dev run dask worker ADDRESS``). The
    scheduler runs a case again when its worker dies; one that has lost
    distributed.scheduler.allowed-failures workers (3) is recorded ``crashed``.
    """

    def __init__(self, address: str) -> None:
        self.address = address
        self._client = None

    def __str__(self) -> str:
        return f"the Dask cluster at {self.address}"

    def close(self) -> None:
        """Close the connection to the scheduler (the cluster runs on)."""
        if self._client is not None:
            self._client.close()
            self._client = None

    def run(self, cases: list[Case], done: Callable[[dict], None],
            say: Callable[[str], None] = lambda text: None) -> None:
        from distributed import Client, as_completed
        from distributed.scheduler import KilledWorker

        if self._client is None:
            try:
                self._client = Client(self.address, timeout="20s")
            except (OSError, TimeoutError, ValueError) as err:
                raise SweepError(f"--dask {self.address}: no Dask scheduler answered there "
                                 f"({type(err).__name__}: {err}); start one with `./dev run "
                                 "dask scheduler` and workers with `./dev run dask worker "
                                 "ADDRESS`") from None
        client = self._client
        futures = {client.submit(run_case, c, pure=False,
                                 key=f"hexapod-sweep-{c.digest}-{c.index}"): c
                   for c in cases}
        try:
            for f in as_completed(futures):
                case = futures[f]
                try:
                    result = f.result()
                except KilledWorker as err:
                    result = unfinished(case, f"its workers died running it: {err}")
                except Exception as err:    # noqa: BLE001 - e.g. no such module there
                    result = unfinished(case, f"{type(err).__name__}: {err}", "error")
                done(result)
        finally:
            client.cancel(list(futures))


def executor_for(dask: str | None, workers: int | None):
    """Return the executor a command line names: the Dask cluster at ``dask``, or a pool."""
    return DaskCluster(dask) if dask else LocalPool(workers)


def positive_int(text: str) -> int:
    """Read a command-line count that must be a whole number >= 1 (argparse's type)."""
    import argparse

    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: must be a whole number >= 1")
    return value


def add_executor_arguments(parser, what: str = "cases") -> None:
    """Add ``--workers N`` or ``--dask ADDRESS`` (executor_for's arguments) to ``parser``."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--workers", type=positive_int, default=None, metavar="N",
                       help="local process pool size (default: every core)")
    group.add_argument("--dask", default=None, metavar="ADDRESS",
                       help=f"run the {what} on the Dask distributed scheduler at ADDRESS "
                            "(tcp://host:port), whose workers run in this environment")


# The driver ------------------------------------------------------------------------------
def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(text)
    os.replace(tmp, path)


def _kept(case: Case) -> dict | None:
    """Return a case's result from an earlier run of the same scenario, or None."""
    file = Path(case.path).with_suffix(".json")
    try:
        result = json.loads(file.read_text())
    except (OSError, ValueError):
        return None
    ok = (isinstance(result, dict) and result.get("digest") == case.digest
          and result.get("status") in ("ok", "invalid", "error"))
    return result if ok else None


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return json.dumps(value) if isinstance(value, (list, dict)) else str(value)


def write_table(sweep: Sweep, results: list[dict], file: Path) -> list[str]:
    """Write table.csv (module docstring); returns its columns."""
    rows = sorted(results, key=lambda r: r["case"])
    flat = [flat_metrics(r["metrics"]) if r.get("metrics") else {} for r in rows]
    names = {k for f in flat for k in f}
    metric_cols = ([k for k in FIRST_METRICS if k in names]
                   + sorted(names.difference(FIRST_METRICS)))
    cols = ["case", "status", "message"] + [a.path for a in sweep.axes] + metric_cols
    with open(file, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r, f in zip(rows, flat):
            w.writerow([r["case"], r["status"], r["message"].splitlines()[0] if r["message"]
                        else ""] + [_cell(r["settings"].get(a.path)) for a in sweep.axes]
                       + [_cell(f.get(k)) for k in metric_cols])
    return cols


def plot_summary(sweep: Sweep, results: list[dict], file: Path) -> None:
    """Draw summary.png: per axis, each case's mean speed against its value, falls marked."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes = sweep.axes[:8]
    fig, panels = plt.subplots(1, len(axes), figsize=(3.6 * len(axes), 3.2), squeeze=False)
    ran = [r for r in results if r.get("metrics")]
    for ax, axis in zip(panels[0], axes):
        values = [r["settings"][axis.path] for r in ran]
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool)
                      for v in values)
        labels = sorted({json.dumps(v) for v in values}) if not numeric else []
        x = [v if numeric else labels.index(json.dumps(v)) for v in values]
        speed = [r["metrics"].get("speed_mean") for r in ran]
        fell = [bool(r["metrics"].get("fell")) for r in ran]
        for mark, sel, label in (("o", False, "walked"), ("x", True, "fell")):
            pts = [(xi, s if s is not None else 0.0) for xi, s, f in zip(x, speed, fell)
                   if f is sel]
            if pts:
                ax.plot(*zip(*pts), mark, color="C3" if sel else "C0", label=label,
                        alpha=0.7)
        if labels:
            ax.set_xticks(range(len(labels)), labels, rotation=30, fontsize=7)
        ax.set_xlabel(axis.path, fontsize=8)
        ax.set_ylabel("mean speed [m/s]")
        ax.grid(alpha=0.3)
    panels[0][0].legend(fontsize=7)
    counts = {s: sum(r["status"] == s for r in results) for s in STATUSES}
    falls = sum(bool(r["metrics"].get("fell")) for r in ran)
    fig.suptitle(f"sweep {sweep.name}: {len(results)} cases, {falls} fell, "
                 + ", ".join(f"{n} {s}" for s, n in counts.items() if s != "ok" and n),
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(file, dpi=90)
    plt.close(fig)


def run_sweep(sweep: Sweep, out: Path, executor, progress: Callable[[str], None] | None
              = None) -> dict:
    """Run every case of ``sweep`` without a result yet; write table.csv and summary.png.

    Returns ``{"cases", "ran", "kept", status: count, "fell", "folder", "results"}``
    (``results``: every case's result, in case order). A KeyboardInterrupt
    leaves every finished case's result in place (the next run resumes) and is re-raised.
    """
    folder = out / sweep.name
    (folder / "cases").mkdir(parents=True, exist_ok=True)
    code = code_version()
    cases = [dataclasses.replace(c, code=code) for c in make_cases(sweep, folder / "cases")]
    results = {}
    for c in cases:
        _write_atomic(Path(c.path), c.text)
        kept = _kept(c)
        if kept is not None:
            results[c.index] = kept
    todo = [c for c in cases if c.index not in results]
    kept = len(results)

    def done(result: dict) -> None:
        case = cases[result["case"]]
        _write_atomic(Path(case.path).with_suffix(".json"),
                      json.dumps(result, indent=1, default=str) + "\n")
        results[result["case"]] = result
        if progress is not None:
            progress(f"{len(results)}/{len(cases)} case {result['case']}: {result['status']}"
                     + (" (fell)" if (result.get("metrics") or {}).get("fell") else ""))

    for c in cases:                     # the marks of an earlier run that was killed
        Path(c.path).with_suffix(".running").unlink(missing_ok=True)
    if todo:
        executor.run(todo, done, progress or (lambda text: None))
    ordered = [results[c.index] for c in cases]
    write_table(sweep, ordered, folder / "table.csv")
    plot_summary(sweep, ordered, folder / "summary.png")
    summary = {"cases": len(cases), "ran": len(todo), "kept": kept, "folder": str(folder),
               "fell": sum(bool((r.get("metrics") or {}).get("fell")) for r in ordered)}
    summary.update({s: sum(r["status"] == s for r in ordered) for s in STATUSES})
    summary["results"] = ordered
    return summary


def main(file: str, out: str, dask: str | None, workers: int | None, quiet: bool) -> int:
    """Run ``hexapod_scenario sweep``; return its exit status.

    0: every case ran; 1: some did not; 2: a bad file or option; 130: interrupted.
    """
    name = Path(file).stem
    try:
        sweep = load_sweep(sweep_file(file))
        name = sweep.name
        say = None if quiet else (lambda text: print(text, file=sys.stderr, flush=True))
        with executor_for(dask, workers) as executor:
            if say:
                say(f"sweep {sweep.name}: on {executor}")
            summary = run_sweep(sweep, Path(out), executor, say)
    except (SweepError, ValueError) as err:
        print(f"hexapod_scenario sweep: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"hexapod_scenario sweep: interrupted; the cases that ended are kept under "
              f"{Path(out) / name}/cases: run the same command to resume",
              file=sys.stderr)
        return 130
    print(f"sweep {sweep.name}: {summary['cases']} cases ({summary['ran']} run, "
          f"{summary['kept']} kept from an earlier run): {summary['ok']} ok, "
          f"{summary['fell']} fell, {summary['invalid']} invalid, {summary['error']} error, "
          f"{summary['crashed']} crashed -> {summary['folder']}/table.csv")
    return 0 if summary["ok"] == summary["cases"] else 1
