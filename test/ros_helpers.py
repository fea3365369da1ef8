"""Helpers for tests that run ROS 2 nodes as separate processes."""

from __future__ import annotations

import os
from pathlib import Path
import signal
import subprocess
import sys
import time


def ros_env(**extra: str) -> dict:
    """Return the test's environment (domain id and localhost discovery from conftest)."""
    env = dict(os.environ)
    env.update(extra)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def start(args: list[str], log_path: Path, **extra_env: str) -> subprocess.Popen:
    """Start a process with stdout and stderr into ``log_path``."""
    log = open(log_path, "w")
    return subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, env=ros_env(**extra_env),
                            start_new_session=True)


def python_script(code: str) -> list[str]:
    return [sys.executable, "-c", code]


def stop(proc: subprocess.Popen, timeout: float = 10.0) -> int:
    """SIGINT, then wait; SIGKILL the process group if it does not end."""
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGINT)
        except ProcessLookupError:
            pass
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode


def wait_for_file(path: Path, timeout: float, proc: subprocess.Popen | None = None) -> bool:
    """Wait until ``path`` exists (or ``proc`` has ended); a bound, not a timing assertion."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists():
            return True
        if proc is not None and proc.poll() is not None:
            return path.exists()
        time.sleep(0.05)
    return False


def wait_for_log(path: Path, text: str, proc: subprocess.Popen, timeout: float = 120) -> str:
    """Wait until the log at ``path`` holds ``text``; return the log.

    AssertionError (with the log) when ``proc`` ends first; ``timeout`` is a bound against
    hangs, not a timing assertion.
    """
    deadline = time.monotonic() + timeout
    while text not in path.read_text() and time.monotonic() < deadline:
        assert proc.poll() is None, path.read_text()
        time.sleep(0.2)
    return path.read_text()


#: The simulator's parameter for a graph of three nodes (simulator, planner, controller) run
#: from the simulator's true state: the switch back from its default, the state estimator's
#: /odom (with this, the simulator publishes /odom itself).
TRUTH = {"state_source": "truth"}


def executable(name: str) -> str:
    """Path of a project executable in the environment running the tests."""
    return str(Path(sys.prefix) / "bin" / name)


def ros_args(params: dict) -> list[str]:
    out = ["--ros-args"]
    for key, value in params.items():
        out += ["-p", f"{key}:={value}"]
    return out


def spin_until(node, predicate, timeout: float) -> bool:
    """Spin ``node`` until ``predicate()`` holds; ``timeout`` is a bound against hangs."""
    import rclpy

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        rclpy.spin_once(node, timeout_sec=0.02)
    return predicate()
