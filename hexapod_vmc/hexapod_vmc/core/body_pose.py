"""Body posing: a commanded offset of the body's height and attitude from the gait's nominal body.

Not in the thesis, but in its spirit: a pose is the set point of the body's virtual springs.
A pose (``BodyPose``: height [m], roll, pitch, yaw [rad]) is an offset from the body the gait
plans (the planner's ``body_height``, over the support plane with ground following, and the
support plane's slope), expressed in the heading frame {H}. The gait planner
(GaitPlanner.set_pose) adds it to the desired body height, roll and pitch it sends the
stance controller; the yaw offset reaches the heading hold (body_hold) as a desired yaw
rate while it changes, so the hold's set point moves by the offset (and the yaw damper is
fed forward instead of fighting the turn).

The feet stay where they are: the nominal foot positions the planner measures lags and aims
swing feet at are the nominal ones seen from the posed body (``posed_feet``: the body
raised by the height offset and turned by the attitude offset over the
footprint), so a posed robot neither steps to undo its pose standing nor walks it away.
Walking with a yaw offset keeps the walking direction of the command: the desired velocity
in the body's heading frame is the command turned by minus the offset.

A pose the nominal footprint does not reach (a tall body, a large pitch or yaw) is stood on
a footprint of its own (``stance_footprint``), and the feet step there (the gait planner's
re-stance, a few steps in place): the footprint turned with the body's yaw, each foot then
drawn along the ground toward the point below its hip (at most halfway) until its leg is
no more extended than halfway between the nominal stance's extension and
``max_leg_extension``.
``footprint_for`` is the footprint a pose stands on: the nominal one whenever it reaches the
pose (small poses need no step), else the pose's own.

Limits (``PoseParams``): each offset within its range, then the whole pose scaled down
until every foot of its footprint (``footprint_for``) is within reach from the posed body
(``reachable``: the inverse kinematics' knee-down solution inside the joint limits, the
hip-foot distance at most ``max_leg_extension`` of the leg's length). A pose beyond them is
limited (``limit_pose`` says so). The pose in force moves toward the commanded one at
``angular_rate`` and ``height_rate`` (``PoseRamp``).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import NamedTuple

import numpy as np

from hexapod_common.kinematics import LegKinematics, UnreachableError
from hexapod_common.params import param, validate

#: The pose's fields, in order: height [m], roll, pitch, yaw [rad].
POSE_FIELDS = ("height", "roll", "pitch", "yaw")


class BodyPose(NamedTuple):
    """An offset of the body from the gait's nominal body, in the heading frame {H}.

    height: up [m]; roll, pitch, yaw: the body turned by Rz(yaw) Ry(pitch) Rx(roll) [rad]
    (REP 103: roll positive left side up, pitch positive nose down, yaw positive CCW).
    """

    height: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0


@dataclass(frozen=True)
class PoseParams:
    """Body pose limits and rates (the gait planner node's ``pose.*`` parameters)."""

    max_height: float = param(0.05, "m", 0.0, 0.2,
                              doc="largest height offset, up or down (then the reach "
                                  "limit: max_leg_extension)")
    max_roll: float = param(0.25, "rad", 0.0, 1.0, doc="largest roll offset, either way")
    max_pitch: float = param(0.25, "rad", 0.0, 1.0, doc="largest pitch offset, either way")
    max_yaw: float = param(0.35, "rad", 0.0, 1.0,
                           doc="largest yaw offset, either way (acts through the "
                               "controller's heading hold, hold.k_heading > 0)")
    max_leg_extension: float = param(0.95, "-", 0.5, 1.0,
                                     doc="a pose is scaled down until every foot of its "
                                         "footprint (the nominal one, or the pose's own) "
                                         "is at most this fraction of the leg's length "
                                         "(thigh + shank) from its hip, and its joints "
                                         "inside their limits")
    angular_rate: float = param(0.6, "rad/s", 0.01, 10.0,
                                doc="the roll, pitch and yaw offsets move toward the "
                                    "command at most this fast")
    height_rate: float = param(0.1, "m/s", 0.001, 2.0,
                               doc="the height offset moves toward the command at most "
                                   "this fast")


def pose_rotation(pose: BodyPose) -> np.ndarray:
    """Return R = Rz(yaw) Ry(pitch) Rx(roll) (3, 3): the posed body's axes in the nominal one.

    The product written out (scipy's ``Rotation.from_euler("ZYX", (yaw, pitch, roll))``
    to 1e-15, test_body_pose), so that no node imports scipy.spatial for it (0.27-0.32 s
    of CPU after a node's own imports; import and warm-up about 0.1 s less without it,
    2026-12-25). The nominal pose is the identity exactly.
    """
    if pose.yaw == 0.0 and pose.pitch == 0.0 and pose.roll == 0.0:
        return np.eye(3)
    cy, sy = math.cos(pose.yaw), math.sin(pose.yaw)
    cp, sp = math.cos(pose.pitch), math.sin(pose.pitch)
    cr, sr = math.cos(pose.roll), math.sin(pose.roll)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def posed_feet(p_nom_B: np.ndarray, pose: BodyPose, out: np.ndarray | None = None
               ) -> np.ndarray:
    """Return the nominal feet (m, 3) seen from the posed body [m].

    ``p_nom_B``: the nominal foot positions in the unposed body frame. The posed body is
    raised by ``pose.height`` and turned by pose_rotation; a foot at f in the unposed
    frame is at R^T (f - (0, 0, height)) in the posed one.
    """
    f = np.asarray(p_nom_B, dtype=float).copy()
    f[:, 2] -= pose.height
    result = f @ pose_rotation(pose)            # rows: R^T f
    if out is None:
        return result
    out[:] = result
    return out


def reachable(kin: LegKinematics, joint_limits: np.ndarray, feet_B: np.ndarray,
              max_extension: float) -> bool:
    """Tell whether every foot position (m, 3) in {B} is within reach of its leg.

    Within reach: the knee-down inverse kinematics exists, each joint inside its limits
    (``joint_limits`` (3 m, 2) [rad], RobotConfig.joint_limits) and each foot at most
    ``max_extension`` of (thigh + shank) from its hip.
    """
    d = np.linalg.norm(np.asarray(feet_B, dtype=float) - kin.p_BH, axis=1)
    if np.any(d > max_extension * (kin.L1 + kin.L2)):
        return False
    try:
        q = kin.inverse(feet_B).reshape(-1)
    except UnreachableError:
        return False
    return bool(np.all(q >= joint_limits[:, 0]) and np.all(q <= joint_limits[:, 1]))


def stands_on(kin: LegKinematics, joint_limits: np.ndarray, footprint_B: np.ndarray,
              pose: BodyPose, max_extension: float) -> bool:
    """Tell whether the posed body reaches every foot of a footprint (unposed {B}, [m]).

    ``reachable`` of the footprint seen from the posed body (``posed_feet``).
    """
    return reachable(kin, joint_limits, posed_feet(footprint_B, pose), max_extension)


def restance_extension(kin: LegKinematics, p_nom_B: np.ndarray, max_extension: float
                       ) -> float:
    """Return the hip-foot distance [m] a re-stanced leg keeps to at most.

    Halfway between the nominal stance's most extended leg and ``max_extension`` of the
    leg's length (thigh + shank): room left for the pose's own motion.
    """
    length = kin.L1 + kin.L2
    nominal = float(np.linalg.norm(np.asarray(p_nom_B, dtype=float) - kin.p_BH, axis=1).max())
    return 0.5 * (nominal + max_extension * length)


def stance_footprint(p_nom_B: np.ndarray, pose: BodyPose, hips_B: np.ndarray,
                     extension: float) -> np.ndarray:
    """Return the footprint (m, 3) a pose stands on, in the unposed body frame [m].

    The nominal feet ``p_nom_B`` turned about the body's vertical by the pose's yaw; then
    each foot whose hip (``hips_B`` (m, 3) in {B}, carried by the pose) is further than
    ``extension`` [m] from it is drawn along the ground (its height unchanged) straight
    toward the point below the hip until it is at ``extension``, but at most halfway there
    (the footprint keeps half its reach out from the hips; a pose that needs more is
    beyond reach, limit_pose).
    """
    f = np.asarray(p_nom_B, dtype=float).copy()
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    f[:, :2] = f[:, :2] @ np.array([[c, s], [-s, c]])      # rows: Rz(yaw) f
    hips = np.asarray(hips_B, dtype=float) @ pose_rotation(pose).T
    hips[:, 2] += pose.height
    down = hips[:, 2] - f[:, 2]                             # hip over the ground [m]
    out = f[:, :2] - hips[:, :2]
    far = np.hypot(out[:, 0], out[:, 1])
    room = np.sqrt(np.maximum(0.0, extension ** 2 - down ** 2))
    scale = np.maximum(0.5, np.where(far > room, room / np.maximum(far, 1e-12), 1.0))
    f[:, :2] = hips[:, :2] + out * scale[:, None]
    return f


def footprint_for(pose: BodyPose, params: PoseParams, kin: LegKinematics,
                  joint_limits: np.ndarray, p_nom_B: np.ndarray) -> np.ndarray:
    """Return the footprint (m, 3) ``pose`` stands on: the nominal one if it reaches, else its own.

    Its own: stance_footprint at restance_extension. In the unposed body frame [m].
    """
    p_nom_B = np.asarray(p_nom_B, dtype=float)
    if stands_on(kin, joint_limits, p_nom_B, pose, params.max_leg_extension):
        return p_nom_B.copy()
    return stance_footprint(p_nom_B, pose, kin.p_BH,
                            restance_extension(kin, p_nom_B, params.max_leg_extension))


def limit_pose(pose: BodyPose, params: PoseParams, kin: LegKinematics,
               joint_limits: np.ndarray, p_nom_B: np.ndarray) -> tuple[BodyPose, str]:
    """Return the pose within the limits (module docstring) and why it was limited ("": not).

    Raises:
        ValueError: naming the field when a value is not finite.
    """
    for name, v in zip(POSE_FIELDS, pose):
        if not math.isfinite(v):
            raise ValueError(f"body pose {name} = {v!r} is not finite")
    bounds = (params.max_height, params.max_roll, params.max_pitch, params.max_yaw)
    clipped = BodyPose(*(max(-b, min(b, v)) for v, b in zip(pose, bounds)))
    why = ", ".join(f"{n} {v:+.3f} beyond +-{b}" for n, v, b, c
                    in zip(POSE_FIELDS, pose, bounds, clipped) if c != v)

    def fits(scale: float) -> bool:
        scaled = BodyPose(*(scale * v for v in clipped))
        feet = footprint_for(scaled, params, kin, joint_limits, p_nom_B)
        return stands_on(kin, joint_limits, feet, scaled, params.max_leg_extension)

    if fits(1.0):
        return clipped, why
    lo, hi = 0.0, 1.0                   # the nominal stance (scale 0) is within reach
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    limited = BodyPose(*(lo * v for v in clipped))
    reach = (f"scaled by {lo:.3f} to keep every foot of its footprint within reach "
             f"(max_leg_extension {params.max_leg_extension}, joint limits)")
    return limited, f"{why}; {reach}" if why else reach


class PoseRamp:
    """The pose in force, moving toward the commanded one at PoseParams' rates."""

    def __init__(self, params: PoseParams | None = None) -> None:
        self.set_params(params or PoseParams())
        self.reset()

    def set_params(self, params: PoseParams) -> None:
        validate(params)
        self.params = params

    def reset(self) -> None:
        self.target = BodyPose()
        self.pose = BodyPose()
        self.yaw_rate = 0.0         # d(yaw offset)/dt of the last step [rad/s]

    def step(self, dt: float) -> BodyPose:
        """Move the pose toward the target by dt [s]; returns it (also ``yaw_rate``)."""
        p = self.params
        if self.pose == self.target:
            # There (each component's step below ends on the target's value): the same
            # pose and rate without the loop.
            self.yaw_rate = (self.target.yaw - self.pose.yaw) / dt if dt > 0 else 0.0
            self.pose = self.target
            return self.pose
        moved = []
        for v, goal, rate in zip(self.pose, self.target,
                                 (p.height_rate, p.angular_rate, p.angular_rate,
                                  p.angular_rate)):
            d = goal - v
            step = rate * dt
            moved.append(goal if abs(d) <= step else v + math.copysign(step, d))
        self.yaw_rate = (moved[3] - self.pose.yaw) / dt if dt > 0 else 0.0
        self.pose = BodyPose(*moved)
        return self.pose
