"""The robot's onboard computer: ``ros2 run hexapod_vmc onboard``.

The state_estimator, gait_planner and controller nodes in one process, as they would run
on a physical robot's computer: each keeps its name, parameters (``-p`` for all, or the
parameter files keyed ``/**/state_estimator``, ``/**/gait_planner`` and ``/**/controller``),
topics and /diagnostics. The simulator's state topics (/clock, /joint_states, /imu,
/hexapod/foot_contacts) have one reader here, the estimator, which hands each message on:
to the controller first (it then waits for the estimate), and to the planner once the
estimate and the controller's torques are out (its plan is for the next state: plan
latency). The estimator hands each estimate to the controller and the planner as the /odom
message a subscription would decode (rosbags' classes), the planner each plan to the
controller as its GaitPlan (what the GaitCommand decodes to): no message is encoded or
decoded between them. /odom and /hexapod/gait_command are published while they have a
subscriber (bags, anyone else). The loop's critical path is then simulator -> this process ->
simulator, one DDS hop each way as from the truth (simulator -> controller -> simulator),
and the planner plans after the torques are sent, off that path. README, "Beyond the
thesis: the body state from onboard sensors".

Run the simulator with ``state_source:=estimator`` (its default) and nothing
else of the loop beside it. The nodes spin on one executor; the process runs under the
highest of their ``sched_priority``; a parameter none of them declares is named in a
warning.
"""

from __future__ import annotations

from hexapod_common.ros.node_main import run_node

from .controller_node import ControllerNode
from .gait_planner_node import GaitPlannerNode
from .state_estimator_node import StateEstimatorNode


def make_onboard_nodes() -> list:
    """Return [state estimator, gait planner, controller], fed by the estimator directly."""
    estimator = StateEstimatorNode()
    planner = GaitPlannerNode(state_in_process=True)
    controller = ControllerNode(state_in_process=True)
    estimator.clock_listeners += [controller.clock_callback, planner.clock_callback]
    # The controller first: it waits for the estimate; the planner once the estimate and the
    # torques are out (its plan is for the next state: plan latency).
    estimator.joint_listeners.append(controller.joint_callback)
    estimator.estimate_listeners += [controller.odometry_from_process,
                                     planner.odometry_from_process]
    estimator.late_joint_listeners.append(planner.joint_callback)
    estimator.late_contacts_listeners.append(planner.contacts_callback)
    planner.plan_listeners.append(controller.plan_from_process)
    return [estimator, planner, controller]


def main(args: list[str] | None = None) -> None:
    run_node(make_onboard_nodes, "onboard", args)


if __name__ == "__main__":
    main()
