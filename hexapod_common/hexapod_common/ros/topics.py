"""The topic contract (DESIGN.md), as names relative to the node's namespace.

Every name but ``/diagnostics`` is relative, so a namespace moves a whole robot: with
``-r __ns:=/r1`` (or the launch file's ``namespace`` argument) the simulator publishes
``/r1/joint_states``, ``/r1/odom`` ... and the planner and controller of that namespace
subscribe to them; two robots run side by side in one ROS domain. Without a namespace the
names resolve to the absolute ones of the contract (``/joint_states``, ``/hexapod/...``).

Each simulator is a world of its own, so its clock is relative too (``/r1/clock``); a node
in a namespace that runs on simulation time takes ``-r /clock:=clock`` (the launch file
adds it). ``/diagnostics`` stays absolute, as diagnostic aggregators expect; each status
carries its node's fully qualified name.
"""

from __future__ import annotations

JOINT_STATES = "joint_states"
ODOM = "odom"
GROUND_TRUTH_ODOM = "ground_truth/odom"
IMU = "imu"
CLOCK = "clock"
FOOT_CONTACTS = "hexapod/foot_contacts"
JOINT_TORQUES = "hexapod/joint_torques"
WALK_COMMAND = "hexapod/walk_command"
GAIT_COMMAND = "hexapod/gait_command"
VMC_STATE = "hexapod/vmc_state"
PENDULUM = "hexapod/pendulum"
TARGET = "hexapod/target"
PUSH = "hexapod/push"
BODY_POSE = "hexapod/body_pose"
CMD_VEL = "cmd_vel"
RESET = "hexapod/reset"
STAND = "hexapod/stand"
SIT = "hexapod/sit"
SET_LEG_SERVICE = "hexapod/set_leg_service"
ROBOT_DESCRIPTION = "robot_description"
TF = "tf"
TF_STATIC = "tf_static"
DIAGNOSTICS = "/diagnostics"


def matches(recorded: str, name: str) -> bool:
    """Whether a recorded (absolute) topic is ``name`` of some namespace.

    ``matches("/r1/odom", ODOM)`` and ``matches("/odom", ODOM)`` hold;
    ``matches("/hexapod/odom_x", ODOM)`` does not.
    """
    name = name.lstrip("/")
    return recorded == "/" + name or recorded.endswith("/" + name)
