"""The onboard process's controller and its state estimator, on one executor in this process.

A module of its own: it initialises rclpy itself (twice), which a module-scoped ``ros_node``
fixture of another test module would already have done.
"""

from __future__ import annotations

import time

import pytest

rclpy = pytest.importorskip("rclpy")

pytestmark = pytest.mark.ros


def _onboard_lockstep_torques(tolerance: float) -> tuple[dict, dict]:
    """Run the simulator and the onboard nodes on one executor in this process (lockstep).

    Returns ({state stamp [ns]: [torques sent for it, in order]}, the simulator's counts)
    after 0.5 s of simulated standing, the controller with ``sync_tolerance`` ``tolerance``.
    """
    from rclpy.executors import SingleThreadedExecutor

    from hexapod_common.conversions import stamp_to_ns
    from hexapod_sim.simulator_node import SimulatorNode
    from hexapod_vmc.nodes.onboard import make_onboard_nodes

    rclpy.init(args=["--ros-args", "-p", "pacing:=lockstep", "-p", "state_source:=estimator",
                     "-p", "max_sim_time:=0.5", "-p", "watchdog_timeout:=30.0",
                     "-p", f"sync_tolerance:={tolerance}"])
    sent: dict[int, list] = {}
    try:
        sim = SimulatorNode()
        nodes = [sim, *make_onboard_nodes()]
        controller = nodes[-1]
        publish = controller.pub_tau.publish

        def record(msg) -> None:
            sent.setdefault(stamp_to_ns(msg.header.stamp), []).append(tuple(msg.effort))
            publish(msg)
        controller.pub_tau.publish = record
        executor = SingleThreadedExecutor()
        for node in nodes:
            executor.add_node(node)
        deadline = time.monotonic() + 120.0      # a bound against hangs
        while not sim.done and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
        counts = dict(sim.counts)
        for node in nodes:
            node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return sent, counts


def test_the_onboard_controller_answers_each_state_once_from_its_own_estimate():
    """With sync_tolerance 0.01 the onboard controller waits for each state's own estimate.

    In the onboard process the estimator hands each state to the controller before it
    estimates; a controller that took the newest odometry within sync_tolerance ticked on the
    previous state's estimate (the body feedback a tick late; 20-minute realtime soaks on
    2026-12-24: 7 falls with 0.01 before the fix, 3 at the defaults after it,
    docs/results.md) and then answered the same state a second time when its own estimate
    came. The torques equal those of sync_tolerance 0 bit for bit, and
    a state goes out twice only when the simulator re-sent it.
    """
    exact, counts0 = _onboard_lockstep_torques(0.0)
    tolerant, counts = _onboard_lockstep_torques(0.01)
    assert counts["ticks"] >= 240 and counts0["ticks"] == counts["ticks"], (counts0, counts)
    assert {k: v[0] for k, v in tolerant.items()} == {k: v[0] for k, v in exact.items()}
    twice = sum(len(v) - 1 for v in tolerant.values())
    assert twice <= counts["resent"], (twice, counts)
    assert all(len(set(v)) == 1 for v in tolerant.values())   # a re-send: the same torques
