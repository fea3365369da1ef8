"""The robot's onboard computer: ``ros2 run hexapod_vmc onboard``.

The state_estimator and the controller nodes in one process, as they would run on a
physical robot's computer: each keeps its name, parameters (``-p`` for both, or the
parameter files keyed ``/**/state_estimator`` and ``/**/controller``), topics and
/diagnostics. The estimator still publishes /odom (for the planner, bags and anyone else);
the controller takes each estimate straight from it in the process, the same serialized
/odom message decoded by the same code as a subscription's, instead of over DDS. That
takes one DDS hop off the loop's critical path: simulator -> this process -> simulator, as
from the truth (simulator -> controller -> simulator). README, "Beyond the thesis: the body
state from onboard sensors".

Run the simulator with ``state_source:=estimator`` (its default), the gait planner beside
it. Both nodes spin on one executor; the process runs under the higher of their
``sched_priority``; a parameter neither declares is named in a warning.
"""

from __future__ import annotations

from hexapod_common.ros.node_main import run_node

from .controller_node import ControllerNode
from .state_estimator_node import StateEstimatorNode


def make_onboard_nodes() -> list:
    """Return [state estimator, controller], the controller fed by the estimator directly."""
    estimator = StateEstimatorNode()
    controller = ControllerNode(odometry_in_process=True)
    estimator.estimate_listeners.append(controller.odometry_from_process)
    return [estimator, controller]


def main(args: list[str] | None = None) -> None:
    run_node(make_onboard_nodes, "onboard", args)


if __name__ == "__main__":
    main()
