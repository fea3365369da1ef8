"""Each scenario file of config/scenarios run once per test session, in-process, on all cores.

test_walking, test_pendulum and test_ground_forces assert on the same closed-loop runs;
each module declares the scenarios it uses at import (``need``). Once collection is done,
every declared run starts in the background (``start``, from conftest), longest first, one
per core, in niced worker processes, and a test that asks for one (``run``) waits for it;
conftest orders the tests that use these runs last, so the runs overlap every other test.
A run is deterministic (in-process, fixed inputs), so where it runs changes nothing
(test_walking checks that a fresh run in the test process gives the same numbers).

Modules with closed-loop walks of their own (the terrain courses, the gaits, the pushes,
the tracking walks) declare them the same way (``prefetch``: a function and its
arguments) and take the results with ``fetch``: they run in the same background pool,
so the suite's in-process walks fill the core that the ROS tests (one lockstep loop at a
time) leave idle. A module's runs through the node processes (lockstep ``run_ros`` with
the in-process run they are compared with) go there too with ``prefetch(..., ros=True)``:
each worker has a ROS domain of its own (``_init_worker``), and the tests that read them
(marker ``prefetched``) run after the others, so the pool overlaps them with the rest
instead of the test process running them one after another.

Each run records, beside run_inprocess's metrics and arrays, every control tick's
admissibility, friction use and whether the QP solved it, MuJoCo's foot speeds over the
ground at touchdown (every contact start, and each swing's first contact), and, in a run
from the truth, how far a state estimator run beside the loop from encoders, foot
switches and an IMU (ideal: "estimation", and with hexapod_sim.sensors' default noise and
biases, seed 0: "estimation_noisy") is from the true state (scenario.estimation; all
read-only: the physics is the same with them).

``run(name, "estimator")`` is the same scenario with the planner and controller driven from
that estimator (the noisy IMU, seed 0) instead of the simulator's true body state, as a
physical robot would be (run_inprocess's ``estimate``); its "estimation_noisy" figures are
of the estimator in the loop ("estimation" is None, as in the other sources but the truth,
whose runs have no estimator beside them). ``run(name, "robot_sensors")`` is the scenario
with config/simulator_sensors.yaml's sensors (encoders, foot switches and the IMU's timing
and resolution: its ``sensors`` section), from the truth; ``"robot_sensors_estimator"`` the
same from the estimator fed by them (options.estimator). ``run(name, "actuators")`` is the
scenario from the truth with ACTUATORS' actuator models, ``"delay_4ms"`` with DELAY_4MS'
4 ms transport delay alone.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
import os
from pathlib import Path
import sys

import numpy as np

SCENARIOS = Path(__file__).resolve().parent.parent / "config" / "scenarios"

# Where the loop's body state comes from (and, robot_sensors*, which sensors it has;
# actuators: from the truth, with ACTUATORS' models).
SOURCES = ("truth", "estimator", "robot_sensors", "robot_sensors_estimator", "actuators")
#: Sources a test asks for by name only (test_walking and test_pendulum walk SOURCES).
EXTRA_SOURCES = ("delay_4ms",)
SENSOR_FILE = SCENARIOS.parent / "simulator_sensors.yaml"
#: Actuator models (SimConfig): a 2 ms transport delay, a 1 ms torque lag, a 30 rad/s
#: torque-speed line.
ACTUATORS = {"actuator_delay": 0.002, "actuator_time_constant": 0.001,
             "actuator_no_load_speed": 30.0}
#: A 4 ms transport delay alone (issue 37's actuator).
DELAY_4MS = {"actuator_delay": 0.004}


def with_robot_sensors(sc, estimator: bool):
    """Scenario ``sc`` with config/simulator_sensors.yaml as its sensors section."""
    import dataclasses

    import yaml

    from hexapod_sim.sensors import sensor_params

    params = yaml.safe_load(SENSOR_FILE.read_text())["/**/simulator"]["ros__parameters"]
    imu, encoders, switches = sensor_params(params, (sc.imu, sc.encoders, sc.foot_switches))
    return dataclasses.replace(sc, estimator=estimator, imu=imu, encoders=encoders,
                               foot_switches=switches)


_needed: set[tuple[str, str]] = set()
#: The test modules (``__name__``) that declared each run (need, prefetch).
_declared_by: dict[tuple, set[str]] = {}
#: The modules whose runs the session wants (start's ``modules``): None, all of them.
_wanted: set[str] | None = None
#: The modules whose runs through the nodes (prefetch(..., ros=True)) it wants as well.
_wanted_ros: set[str] = set()


def _declare(key: tuple, depth: int = 2) -> None:
    """Add run ``key`` to the needed ones, declared by the module ``depth`` frames up."""
    _needed.add(key)
    _declared_by.setdefault(key, set()).add(sys._getframe(depth).f_globals.get("__name__", ""))
#: A module's own runs (prefetch): key ("module", name, job) -> (function, argument,
#: duration [s of simulated time], for the order).
_jobs: dict[tuple[str, str, str], tuple[Callable, object, float]] = {}
#: The keys of _jobs that run the node processes (prefetch(..., ros=True)): started first.
_ros_jobs: set[tuple[str, str, str]] = set()


def need(*names: str, sources: tuple[str, ...] = ("truth",)) -> None:
    """Declare scenarios (file stems) a test module will ask for, from these state sources."""
    for name in names:
        if not (SCENARIOS / f"{name}.yaml").is_file():
            raise FileNotFoundError(f"no scenario {name!r} in {SCENARIOS}")
    for source in sources:
        if source not in SOURCES + EXTRA_SOURCES:
            raise ValueError(f"state source {source!r} is not one of "
                             f"{SOURCES + EXTRA_SOURCES}")
    for name in names:
        for source in sources:
            _declare((name, source))


def prefetch(name: str, fn: Callable, jobs: dict, seconds: Callable | float,
             ros: bool = False) -> None:
    """Declare a test module's own closed-loop runs: ``fn(arg)`` for each ``jobs`` item.

    They run in the background pool with the scenario runs (``start``), so that they too
    overlap the tests that need neither; ``fetch(name)`` returns ``{job: fn(arg)}``.
    ``fn`` is a module-level function (it is pickled by name); ``seconds``, the simulated
    duration of one job (a number, or a function of its argument), orders the runs,
    longest first. A job's result must not depend on where it runs: in-process and
    seeded, as the scenario runs are. ``ros``: the job runs the node processes (lockstep
    ``run_ros``, normal scheduling: never SCHED_FIFO or realtime pacing, which the niced
    worker would starve), in the worker's own ROS domain; these start before the others
    (each costs more CPU than its simulated time says), and the tests that read them carry
    the ``prefetched`` marker (conftest orders them after the rest).
    """
    for job, arg in jobs.items():
        dur = seconds(arg) if callable(seconds) else seconds
        key = ("module", name, job)
        _jobs[key] = (fn, arg, float(dur))
        if ros:
            _ros_jobs.add(key)
        _declare(key)


def fetch(name: str) -> dict:
    """Return ``{job: fn(arg)}`` of ``prefetch(name, ...)``, waiting for the runs."""
    keys = [k for k in _jobs if k[1] == name]
    if not keys:
        raise KeyError(f"no runs were prefetched under {name!r}")
    if any(k not in _futures for k in keys):
        _want_module_of(keys)
        start()
    return {k[2]: _futures[k].result() for k in keys}


def observe(key: tuple[str, str]) -> dict:
    """Run one scenario in-process; its metrics and arrays, per-tick flags and touchdowns."""
    from hexapod_bringup.scenario.estimation import EstimatorBeside
    from hexapod_bringup.scenario.inprocess import (
        run_inprocess,
        swing_touchdown_slip,
        touchdown_slip,
    )
    from hexapod_bringup.scenario.spec import load_scenario
    from hexapod_common.robot_config import RobotConfig
    from hexapod_sim.sensors import ImuParams, RobotSensors
    from hexapod_vmc.core import walking_controller

    walking_controller.warm_up_kernels(RobotConfig())
    ticks = {"admissible": [], "friction_use": [], "qp": []}
    tick = walking_controller.WalkingController.update

    def observed(self, meas, plan):
        out = tick(self, meas, plan)
        ticks["admissible"].append(out.admissible)
        ticks["friction_use"].append(float(out.friction_use.max()))
        ticks["qp"].append(out.qp_solved)
        return out

    walking_controller.WalkingController.update = observed
    name, source = key
    # The estimators beside the loop only where their figures are read: the ideal and the
    # noisy one beside a walk from the truth; the one in the loop of the *_estimator runs.
    # (Each costs about a tenth of a tick.)
    ideal = EstimatorBeside() if source == "truth" else None
    try:
        sc = load_scenario(SCENARIOS / f"{name}.yaml")
        if source.startswith("robot_sensors"):
            sc = with_robot_sensors(sc, source.endswith("estimator"))
        if source in ("actuators", "delay_4ms"):
            import dataclasses

            models = ACTUATORS if source == "actuators" else DELAY_4MS
            sc = dataclasses.replace(sc, simulator=dataclasses.replace(sc.simulator, **models))
        if source != "estimator":
            # run_inprocess scores the noisy one beside the loop (metrics["estimation"]), or
            # drives the loop from it (robot_sensors_estimator).
            metrics, arrays = run_inprocess(sc, touchdowns=True, on_state=ideal,
                                            score_estimator=source == "truth")
            noisy = metrics.get("estimation")
        else:                   # the noisy estimator in the loop
            in_loop = EstimatorBeside(sensors=RobotSensors(sc.simulator.control_period,
                                                           ImuParams()))  # default noise
            metrics, arrays = run_inprocess(sc, touchdowns=True, estimate=in_loop)
            noisy = in_loop.figures(sc.settle_time)
    finally:
        walking_controller.WalkingController.update = tick
    return {"metrics": metrics, "arrays": arrays,
            **{k: np.array(v) for k, v in ticks.items()},
            "slip": touchdown_slip(arrays["touchdowns"], sc.settle_time),
            "swing_slip": swing_touchdown_slip(arrays["touchdowns"], arrays["t"],
                                               arrays["swinging"], sc.settle_time),
            "estimation": None if ideal is None else ideal.figures(sc.settle_time),
            "estimation_noisy": noisy}


def ros_and_inprocess(job: tuple[str, bool]) -> tuple[tuple[dict, dict], tuple[dict, dict]]:
    """Return ((metrics, arrays) through the nodes, (metrics, arrays) in-process).

    ``job``: (the scenario's YAML text, whether both runs score the state estimator). The
    scenario run by run_ros (the node processes, lockstep) and by run_inprocess: the
    function a module's ``prefetch(..., ros=True)`` gives for a plain comparison of the two.
    """
    import tempfile

    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.ros_backend import run_ros
    from hexapod_bringup.scenario.spec import load_scenario

    text, score = job
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "scenario.yaml"
        path.write_text(text)
        sc = load_scenario(path)
        ros = run_ros(sc, Path(tmp) / "ros", score_estimator=score)
    return ros, run_inprocess(sc, score_estimator=score)


def _want_module_of(keys) -> None:
    """Add the modules that declared ``keys`` to the wanted ones (a run asked for outright).

    For a run through the nodes, only the module's runs through the nodes.
    """
    if _wanted is not None:
        for key in keys:
            (_wanted_ros if key in _ros_jobs else _wanted).update(_declared_by.get(key, set()))


def _duration(key: tuple) -> float:
    from hexapod_bringup.scenario.spec import load_scenario

    if key in _ros_jobs:        # first: the most CPU per simulated second (a 3-s walk
        return 1e6 + _jobs[key][2]      # through the nodes and its in-process run: 8-11 CPU s)
    if key in _jobs:
        return _jobs[key][2]
    return load_scenario(SCENARIOS / f"{key[0]}.yaml").duration


_pool: ProcessPoolExecutor | None = None
_futures: dict[tuple[str, str], object] = {}


def _init_worker(counter) -> None:
    """Run a pool worker below the test process, in a ROS domain of its own.

    Niced, it soaks the cores the tests leave idle. Its domain is the test process's
    (conftest: 1 + pid % 100) plus 1 + the worker's number (``counter``, shared by the
    workers), modulo 100 within 1..100, so the node processes of a ``ros`` job never meet
    the tests' or the other worker's.
    """
    os.nice(10)
    with counter.get_lock():
        k = counter.value
        counter.value += 1
    own = int(os.environ.get("ROS_DOMAIN_ID", "1"))
    os.environ["ROS_DOMAIN_ID"] = str(1 + (own + k) % 100)


def start(modules: set[str] | None = None, ros_modules: set[str] = frozenset()) -> None:
    """Start the declared runs in the background, longest first, one per core.

    Called once collection has declared them (conftest), with ``modules``: the test modules
    that have selected tests on the runs (a ``-m`` or ``-k`` selection, or one test file,
    starts only what it uses; None: every module), and ``ros_modules``: those whose
    selected ``prefetched`` tests read runs through the nodes (only these ``ros`` runs of
    theirs start, unless they are in ``modules`` too). The runs then overlap the tests that
    come before the first one that needs them. The workers run niced, below the test process
    and its node processes. A run asked for outright (run, fetch) adds the module that
    declared it, whose other runs then start too. (``stop`` reads the executor's private
    ``_processes`` to end its workers.)
    """
    global _pool, _wanted
    if modules is not None:
        _wanted = set(modules)
    _wanted_ros.update(ros_modules)
    todo = sorted((k for k in _needed - set(_futures)
                   if _wanted is None or _declared_by.get(k, set()) & _wanted
                   or (k in _ros_jobs and _declared_by.get(k, set()) & _wanted_ros)),
                  key=_duration, reverse=True)
    if not todo:
        return
    if _pool is None:
        import multiprocessing

        _pool = ProcessPoolExecutor(os.cpu_count() or 1, initializer=_init_worker,
                                    initargs=(multiprocessing.Value("i", 0),))
    _futures.update({key: _pool.submit(_timed, key, *((_jobs[key][0], _jobs[key][1])
                                                      if key in _jobs else (observe, key)))
                     for key in todo})


def _timed(key: tuple, fn: Callable, arg):
    """``fn(arg)``; with HEXAPOD_RUNS_LOG=FILE, a line of its CPU seconds and key appended."""
    import time

    log = os.environ.get("HEXAPOD_RUNS_LOG")
    cpu = time.process_time()
    out = fn(arg)
    if log:
        with open(log, "a") as f:
            f.write(f"{time.process_time() - cpu:.2f}\t{key!r}\n")
    return out


def stop() -> None:
    """End the pool at the end of the session: its runs still under way are not needed.

    The runs not started are cancelled and the workers still running one are terminated
    (a selection that left tests out must not wait for their runs).
    """
    global _pool
    if _pool is not None:
        workers = list((_pool._processes or {}).values())
        _pool.shutdown(wait=False, cancel_futures=True)
        for worker in workers:
            if worker.is_alive():
                worker.terminate()
        for worker in workers:
            worker.join(10.0)
        _pool = None


def run(name: str, source: str = "truth") -> dict:
    """Return the run of scenario ``name`` (observe's dict), waiting for it if under way.

    ``source``: one of SOURCES or EXTRA_SOURCES (module docstring). A run not declared
    with ``need`` is started here with every other pending one.
    """
    key = (name, source)
    if key not in _futures:
        _declare(key)
        _want_module_of([key])
        start()
    return _futures[key].result()           # a done future keeps its result
