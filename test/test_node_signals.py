"""A node stopped by Ctrl-C under ros2 launch gets SIGINT twice, and still ends cleanly.

A terminal's Ctrl-C signals the whole foreground process group, and ros2 launch then
signals each node again; a user's `kill` may come twice too. The second signal must not
land in rclpy's destructors (seen under ros2 launch: the simulator aborted in
pybind11 with "Fatal Python error: Aborted", the planner and controller died by SIGINT,
exit code -2).
"""

from __future__ import annotations

import os
import signal
import time

import pytest
from ros_helpers import executable, start, wait_for_log


@pytest.mark.parametrize("signame", ["SIGINT", "SIGTERM"])
def test_a_node_signalled_again_while_it_stops_exits_with_status_0(tmp_path, signame):
    log = tmp_path / "gait_planner.log"
    proc = start([executable("gait_planner"), "--ros-args", "-p", "sched_priority:=0"], log)
    try:
        wait_for_log(log, "gait planner ready", proc)
        sig = getattr(signal, signame)
        deadline = time.monotonic() + 30.0              # a bound against hangs
        while proc.poll() is None and time.monotonic() < deadline:
            try:
                os.killpg(proc.pid, sig)                # again and again until it has ended
            except ProcessLookupError:
                break
            time.sleep(0.002)
        code = proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    text = log.read_text()
    assert code == 0, text[-3000:]
    assert "Traceback" not in text and "Fatal" not in text, text[-3000:]
