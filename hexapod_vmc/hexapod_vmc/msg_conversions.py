"""Core objects <-> hexapod_msgs / common_interfaces messages (the nodes' adapters)."""

from __future__ import annotations

import math

from geometry_msgs.msg import Point, Vector3
import numpy as np

from hexapod_common.conversions import ns_to_stamp, stamp_to_ns
from hexapod_msgs.msg import GaitCommand, VmcState

from .core.gait_planner import GaitPlan
from .core.gait_state_machine import WalkState
from .core.measurement import measurement_from_state
from .core.posture import Posture
from .core.walking_controller import ControlOutput


def measurement_from_msgs(joint_state, odom, in_contact,
                          pendulum=(float("nan"), float("nan")),
                          target_xy=(float("nan"), float("nan"))):
    """Measurement from /joint_states, /odom, the foot switches and the pendulum state."""
    p = odom.pose.pose.position
    o = odom.pose.pose.orientation
    lin, ang = odom.twist.twist.linear, odom.twist.twist.angular
    return measurement_from_state(
        stamp_to_ns(joint_state.header.stamp) * 1e-9, joint_state.position,
        joint_state.velocity, p.z, (o.x, o.y, o.z, o.w), (lin.x, lin.y, lin.z),
        (ang.x, ang.y, ang.z), in_contact, (p.x, p.y), pendulum, target_xy)


def in_service_list(plan: GaitPlan) -> list[bool]:
    """Return the plan's legs in service as the messages carry them: [] for all."""
    if plan.in_service is None or bool(np.all(plan.in_service)):
        return []
    return [bool(v) for v in plan.in_service]


def plan_to_msg(plan: GaitPlan, stamp, leg_names, command,
                msg: GaitCommand | None = None, command_ns: int | None = None) -> GaitCommand:
    """Fill a GaitCommand from a plan.

    The GaitCommand of a plan; ``msg``, a GaitCommand made here before, is refilled instead of
    building a new one (its nested messages are reused). ``command`` (speed, heading, turn
    rate) was given at ``command_ns`` [ns] (its ``header.stamp``; None: ``stamp``).
    """
    if msg is None or len(msg.foot_targets) != len(plan.p_des_B) or len(msg.pods) != len(
            plan.pods_B):
        msg = GaitCommand()
        msg.foot_targets = [Point() for _ in range(len(plan.p_des_B))]
        msg.pods = [Point() for _ in range(len(plan.pods_B))]
    msg.header.stamp = stamp
    msg.header.frame_id = "base_link"
    msg.walk_state = int(plan.walk_state)
    msg.leg_names = list(leg_names)
    msg.stance = np.asarray(plan.stance, dtype=bool).tolist()
    msg.landing = [] if plan.landing is None else np.asarray(plan.landing, dtype=bool).tolist()
    # -1 for "not a tripod's" and "in stance" (NaN would make equal messages unequal).
    msg.load_share_a = -1.0 if math.isnan(plan.share_a) else float(plan.share_a)
    msg.gait = plan.gait
    msg.load_share = [] if plan.share is None else np.asarray(plan.share, dtype=float).tolist()
    msg.swing_phase = ([] if plan.swing_phase is None
                       else [-1.0 if math.isnan(v) else v
                             for v in np.asarray(plan.swing_phase, dtype=float).tolist()])
    v = msg.body_velocity
    v.x, v.y, v.z = float(plan.v_xy[0]), float(plan.v_xy[1]), 0.0
    msg.yaw_rate = float(plan.yaw_rate)
    msg.body_height = float(plan.height)
    msg.body_roll = float(plan.roll)
    msg.body_pitch = float(plan.pitch)
    for points, values in ((msg.foot_targets, plan.p_des_B), (msg.pods, plan.pods_B)):
        for point, (x, y, z) in zip(points, values.tolist()):
            point.x, point.y, point.z = x, y, z
    if plan.target_rate_B is None:
        msg.foot_target_rates = []
    else:
        if len(msg.foot_target_rates) != len(plan.target_rate_B):
            msg.foot_target_rates = [Vector3() for _ in range(len(plan.target_rate_B))]
        for rate, (x, y, z) in zip(msg.foot_target_rates, plan.target_rate_B.tolist()):
            rate.x, rate.y, rate.z = x, y, z
    msg.lag = [float(v) for v in plan.lag]
    msg.lift_threshold, msg.down_threshold = (float(v) for v in plan.thresholds)
    msg.cycles = int(plan.cycles)
    msg.timeouts = int(plan.timeouts)
    msg.fallen = bool(plan.fallen)
    msg.posture = int(plan.posture)
    msg.in_service = in_service_list(plan)
    msg.fast_swing_share = float(plan.fast_share)
    msg.careful_landing_share = float(plan.careful_share)
    c = msg.command
    c.speed, c.heading, c.turn_rate = float(command[0]), float(command[1]), float(command[2])
    if command_ns is None:
        c.header.stamp = stamp
    else:
        ns_to_stamp(command_ns, c.header.stamp)
    return msg


def gait_command_problem(msg, num_legs: int) -> str | None:
    """Name the first field of a GaitCommand the controller cannot use, with its value.

    None when the message is usable: one stance flag and one foot target per leg, a walk
    state of Fig. 5-3, a load share in [0, 1] (tripod A's, or NaN with one per leg), finite
    body motion and foot targets.
    """
    if len(msg.stance) != num_legs or len(msg.foot_targets) != num_legs:
        return (f"stance / foot_targets have {len(msg.stance)} / {len(msg.foot_targets)} "
                f"entries, the robot has {num_legs} legs")
    if len(msg.landing) not in (0, num_legs):
        return f"landing has {len(msg.landing)} entries, the robot has {num_legs} legs"
    if msg.posture not in Posture._value2member_map_:
        return f"posture = {msg.posture} is not a posture (0-4)"
    if msg.walk_state not in WalkState._value2member_map_:
        return f"walk_state = {msg.walk_state} is not a state of Fig. 5-3 (0-6)"
    if len(msg.load_share) not in (0, num_legs):
        return f"load_share has {len(msg.load_share)} entries, the robot has {num_legs} legs"
    if len(msg.in_service) not in (0, num_legs):
        return f"in_service has {len(msg.in_service)} entries, the robot has {num_legs} legs"
    if len(msg.swing_phase) not in (0, num_legs):
        return f"swing_phase has {len(msg.swing_phase)} entries, the robot has {num_legs} legs"
    for i, s in enumerate(msg.load_share):
        if not 0.0 <= s <= 1.0:
            return f"load_share[{i}] = {s} is outside [0, 1]"
    for name in ("fast_swing_share", "careful_landing_share"):
        if not 0.0 <= getattr(msg, name) <= 1.0:         # NaN too
            return f"{name} = {getattr(msg, name)} is outside [0, 1]"
    if msg.load_share_a == -1.0:
        if not len(msg.load_share):
            return "load_share_a = -1 (a gait other than the tripod) needs a load_share per leg"
    elif not 0.0 <= msg.load_share_a <= 1.0:
        return f"load_share_a = {msg.load_share_a} is outside [0, 1]"
    v = msg.body_velocity
    for name, value in (("body_velocity.x", v.x), ("body_velocity.y", v.y),
                        ("yaw_rate", msg.yaw_rate), ("body_height", msg.body_height),
                        ("body_roll", msg.body_roll), ("body_pitch", msg.body_pitch)):
        if not math.isfinite(value):
            return f"{name} = {value} is not finite"
    for i, p in enumerate(msg.foot_targets):
        if not (math.isfinite(p.x) and math.isfinite(p.y) and math.isfinite(p.z)):
            return f"foot_targets[{i}] = ({p.x}, {p.y}, {p.z}) is not finite"
    if len(msg.foot_target_rates) not in (0, num_legs):
        return (f"foot_target_rates has {len(msg.foot_target_rates)} entries, the robot has "
                f"{num_legs} legs")
    for i, r in enumerate(msg.foot_target_rates):
        if not (math.isfinite(r.x) and math.isfinite(r.y) and math.isfinite(r.z)):
            return f"foot_target_rates[{i}] = ({r.x}, {r.y}, {r.z}) is not finite"
    return None


def msg_to_plan(msg: GaitCommand) -> GaitPlan:
    return GaitPlan(
        time=stamp_to_ns(msg.header.stamp) * 1e-9, walk_state=WalkState(msg.walk_state),
        stance=np.array(msg.stance, dtype=bool),
        share_a=math.nan if msg.load_share_a == -1.0 else msg.load_share_a,
        v_xy=(msg.body_velocity.x, msg.body_velocity.y), yaw_rate=msg.yaw_rate,
        height=msg.body_height, roll=msg.body_roll, pitch=msg.body_pitch,
        p_des_B=np.array([[p.x, p.y, p.z] for p in msg.foot_targets]),
        target_rate_B=(np.array([[r.x, r.y, r.z] for r in msg.foot_target_rates])
                       if len(msg.foot_target_rates) else None),
        pods_B=np.array([[p.x, p.y, p.z] for p in msg.pods]),
        lag=tuple(msg.lag), thresholds=(msg.lift_threshold, msg.down_threshold),
        cycles=msg.cycles, timeouts=msg.timeouts,
        landing=np.array(msg.landing, dtype=bool) if len(msg.landing) else None,
        fallen=bool(msg.fallen),
        share=np.array(msg.load_share, dtype=float) if len(msg.load_share) else None,
        swing_phase=(np.where(np.array(msg.swing_phase) < 0, np.nan, msg.swing_phase)
                     if len(msg.swing_phase) else None),
        gait=msg.gait or "tripod", posture=int(msg.posture),
        in_service=np.array(msg.in_service, dtype=bool) if len(msg.in_service) else None,
        fast_share=msg.fast_swing_share, careful_share=msg.careful_landing_share)


def output_to_vmc_state(out: ControlOutput, plan: GaitPlan, stamp, leg_names) -> VmcState:
    msg = VmcState()
    msg.header.stamp = stamp
    msg.header.frame_id = "base_link"
    w = out.wrench_B.tolist()
    msg.body_wrench.force = Vector3(x=w[0], y=w[1], z=w[2])
    msg.body_wrench.torque = Vector3(x=w[3], y=w[4], z=w[5])
    e = out.wrench_error.tolist()
    msg.wrench_error.force = Vector3(x=e[0], y=e[1], z=e[2])
    msg.wrench_error.torque = Vector3(x=e[3], y=e[4], z=e[5])
    msg.wrench_scale = float(out.wrench_scale)
    msg.qp_solved = bool(out.qp_solved)
    msg.leg_names = list(leg_names)
    msg.stance = [bool(s) for s in plan.stance]
    msg.leg_forces = [Vector3(x=x, y=y, z=z) for x, y, z in out.leg_forces_B.tolist()]
    msg.pulling = [bool(p) for p in out.pulling]
    msg.friction_use = out.friction_use.tolist()
    msg.torques = out.torques.tolist()
    msg.saturated = [bool(s) for s in out.saturated]
    msg.admissible = bool(out.admissible)
    msg.fallback = bool(out.fallback)
    msg.walk_state = int(plan.walk_state)
    msg.fallen = bool(plan.fallen)
    msg.posture = int(plan.posture)
    msg.in_service = in_service_list(plan)
    return msg
