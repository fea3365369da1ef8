"""The walking control algorithm (thesis §5.3), through virtual pod legs.

The walking control algorithm (thesis §5.3): user inputs -> desired body motion, walk state, leg
roles, load share and swing-foot targets, through virtual pod legs.

Inputs: speed V_mag [m/s], heading V_ang [rad, body frame, CCW+] and turn rate Omega
[rad/s] (WalkCommand), limited to documented ranges and rate-limited by an acceleration
bound; the measured joint angles, body attitude and foot switches.

Virtual pod leg (Fig. 5-2): the centroid of a tripod's feet; each foot keeps a fixed
offset from it (its nominal stance position, config/robot.yaml). Everything is planned
in the body frame {B} (foot positions relative to the body, as the swing controller of
eq. 5.2 takes them).

Lag: under the commanded body motion (v_d, Omega) a stance foot at p moves backward
relative to the body with velocity ``-(v_d + Omega x p)``. The lag of a tripod is the
mean displacement of its feet from their nominal positions along that direction,
normalised by the tripod's mean foot speed, in metres. For straight walking it is the
thesis' distance between the body's centre and the pod projected on the trajectory;
the same rule also triggers steps when turning on the spot.

Thresholds: the half stride is ``D = clip(stance_time * |foot speed| / 2, min_step,
max_step)``. The swing tripod is put down when the supporting tripod's lag reaches
``D - lead`` with ``lead = min(D / 2, |foot speed| * touchdown_lead)`` (the Down state and
the load transfer take time, during which the support keeps lagging), and its feet are
aimed as far ahead as the support will be behind then (mirroring it). In the Down state
the foot targets move with the ground and the feet are ``landing`` (the swing controller's
damper acts on their velocity over the ground), so they slow down over it before they
touch; a foot that is down is handed to the stance controller at once (its tripod has no
load share yet). The lift threshold is ``lift_fraction * D``.

Swing path (``swing_path``, not in the thesis): instead of jumping to the mirror place,
the swing targets follow a minimum-jerk path there (swing_path_kernel), from rest to
moving with the ground at the predicted end of the swing, at every speed; each plan
carries the path's velocity (GaitPlan.target_rate_B, times the careful share), which the
swing controller feeds forward through its own damper (SwingController.led_targets). Careful
landing, in full up to ``careful_landing_start`` of desired body speed and
``sideways_landing_start`` of desired sideways speed, faded out by ``careful_landing_end``
and ``sideways_landing_end`` (whichever is less): the path comes down to
``landing_height`` of the step height near its end and the Down target descends at most
``landing_speed``.

Fast swing (not in the thesis): from ``careful_landing_start`` to ``careful_landing_end``
of desired speed, walking not sideways (faded out by the same sideways share), the careful
landing's values move to ``fast_landing_height``, ``fast_landing_speed`` and
``fast_down_depth``, the path starts moving with the ground, keeps going at any feet's
speed, and leads by ``path_accel_lead`` times its acceleration; the
controller's swing gains move with it (swing_controller's module docstring). With its share
0 the plan is as without it.

Ground following (``ground_following``, not in the thesis): the desired body height is
``body_height`` above the support plane of the stance feet (support_plane), in the
odometry frame, and the desired pitch and roll follow its slope by ``slope_following``
(beyond ``slope_deadband``); the thesis holds the body at z_d above z = 0 and level.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from hexapod_common.conversions import roll_pitch_yaw
from hexapod_common.kinematics import LegKinematics
from hexapod_common.params import param, validate
from hexapod_common.robot_config import RobotConfig

from .body_pose import (
    BodyPose,
    PoseParams,
    PoseRamp,
    footprint_for,
    limit_pose,
    posed_feet,
    stands_on,
)
from .fall_detector import FallDetector, FallParams, tilt_and_height_kernel
from .gait_engine import STANCE, GaitEngine, command_limits, half_stride, top_speed
from .gait_schedule import (
    LAYOUT_GAITS,
    Gait,
    groups_gait,
    layout_gait,
    load_gait,
    shipped_gait,
    switch_phase_from,
)
from .gait_state_machine import M_STATE, GaitStateMachine, WalkState
from .measurement import Measurement
from .plan_kernels import capture_offset_kernel, ground_velocity_kernel, lag_kernel
from .posture import (
    UPRIGHT,
    Posture,
    PostureMachine,
    PostureParams,
    feet_below_body,
)
from .state_estimator import GRAVITY
from .support_plane import SupportPlane, dead_band
from .swing_controller import careful_landing, fast_swing_share
from .swing_reflexes import SwingReflexes
from .tripod_tick import tick_vector, tripod_tick_kernel


def envelope_speed_limit(p: GaitParams, heading: float, turn_rate: float) -> float:
    """Return the largest speed [m/s] of the command envelope at a heading and turn rate.

    An ellipse in the body frame, ``max_speed`` along x (forward, backward) and
    ``max_speed_sideways`` along y, shrunk by ``turn_speed_reduction`` per rad/s of turn
    rate. Its numbers come from bench/command_envelope.py (README, "Command envelope"):
    the largest speeds walked without a fall, with a margin.
    """
    c, s = math.cos(heading) * p.max_speed_sideways, math.sin(heading) * p.max_speed
    ellipse = (p.max_speed * p.max_speed_sideways / math.hypot(c, s)
               if p.max_speed > 0 and p.max_speed_sideways > 0 else 0.0)
    return ellipse * max(0.0, 1.0 - p.turn_speed_reduction * abs(turn_rate))


@dataclass(frozen=True)
class GaitParams:
    """Gait planner parameters (mirrored in config/gait_planner.yaml)."""

    gait: str = param("tripod", "-",
                      doc="the gait walked: tripod (the thesis' Fig. 5-3 state machine), a "
                          "gait of config/gaits (ripple, wave, tetrapod) or a gait file's "
                          "path (core/gait_schedule.py); switched while walking by "
                          "WalkCommand.gait")
    swing_time: float = param(0.2, "s", 0.05, 2.0,
                              doc="gaits other than the tripod: the shortest swing; their "
                                  "top speed is 2 max_step (1 - duty) / (duty swing_time)")
    max_speed: float = param(0.8, "m/s", 0.0, 3.0,
                             doc="speed command limit walking forward or backward (the "
                                 "tested top speed); the command envelope's long axis")
    max_speed_sideways: float = param(0.4, "m/s", 0.0, 3.0,
                                      doc="speed command limit walking sideways (heading "
                                          "+-90 deg); between, the limit is an ellipse")
    turn_speed_reduction: float = param(0.25, "s/rad", 0.0, 10.0,
                                        doc="the speed limit shrinks by this fraction per "
                                            "rad/s of commanded turn rate")
    max_turn_rate: float = param(1.0, "rad/s", 0.0, 6.0, doc="turn rate command limit")
    accel_limit: float = param(1.0, "m/s^2", 0.01, 50.0,
                               doc="rate limit of the desired body velocity")
    yaw_accel_limit: float = param(3.0, "rad/s^2", 0.01, 100.0,
                                   doc="rate limit of the desired yaw rate")
    body_height: float = param(0.15, "m", 0.05, 0.19, doc="desired body height z_d")
    step_height: float = param(0.045, "m", 0.0, 0.1,
                               doc="swing pod height above the stance (the thesis profile: "
                                   "0.03; it clears a 3 cm strip by nothing)")
    down_depth: float = param(0.02, "m", 0.0, 0.1,
                              doc="Down state: pod target below the stance height")
    stance_time: float = param(0.3, "s", 0.05, 5.0,
                               doc="desired stance duration, sets the stride")
    min_step: float = param(0.012, "m", 0.0, 0.1, doc="least half stride (down threshold)")
    max_step: float = param(0.065, "m", 0.005, 0.15, doc="largest half stride")
    touchdown_lead: float = param(0.05, "s", 0.0, 1.0,
                                  doc="put the swing tripod down this early, so the "
                                      "Down state and the load transfer fit in the stride")
    swing_path: bool = param(True, "-",
                             doc="swing feet follow a minimum-jerk path to their touchdown "
                                 "place at every speed, from rest to moving with the "
                                 "ground, with a careful landing (landing_height, "
                                 "landing_speed) below "
                                 "careful_landing_end; false: the target jumps there "
                                 "(thesis eq. 5.2)")
    landing_height: float = param(0.5, "-", 0.0, 1.0,
                                  doc="the swing path comes down to this fraction of "
                                      "step_height over the last 40 % of the swing")
    landing_speed: float = param(0.3, "m/s", 0.0, 10.0,
                                 doc="Down: the foot target descends at most this fast "
                                     "(0: it jumps to down_depth, the thesis)")
    careful_landing_start: float = param(0.5, "m/s", 0.0, 3.0,
                                         doc="desired body speed above which the careful "
                                             "landing fades out and, walking not sideways "
                                             "(sideways_landing_*), the fast swing's "
                                             "fast_* values fade in (each plan carries "
                                             "both shares to the controller: GaitCommand "
                                             "fast_swing_share, careful_landing_share)")
    careful_landing_end: float = param(0.6, "m/s", 0.0, 3.0,
                                       doc="desired body speed from which the careful "
                                           "landing is out and the fast swing in full")
    fast_landing_height: float = param(0.2, "-", 0.0, 1.0,
                                       doc="landing_height from careful_landing_end")
    fast_landing_speed: float = param(2.0, "m/s", 0.0, 10.0,
                                      doc="landing_speed from careful_landing_end")
    fast_down_depth: float = param(0.01, "m", 0.0, 0.1,
                                   doc="down_depth from careful_landing_end")
    path_accel_lead: float = param(8.57e-5, "s^2", 0.0, 0.1,
                                   doc="the fast swing's target leads its path by this times "
                                       "the path's acceleration (feed-forward for the foot's "
                                       "inertia: about 0.06 kg of foot over "
                                       "swing.fast_k_leg), times the fast share")
    sideways_landing_start: float = param(0.2, "m/s", 0.0, 3.0,
                                          doc="sideways walking speed (the desired velocity "
                                              "across the heading) above which the careful "
                                              "landing and the fast swing fade out too")
    sideways_landing_end: float = param(0.25, "m/s", 0.0, 3.0,
                                        doc="sideways walking speed from which the thesis' "
                                            "swing end and descent hold (and its swing)")
    lift_fraction: float = param(0.5, "-", 0.0, 1.0,
                                 doc="lift threshold as a fraction of the down threshold")
    max_foot_offset: float = param(0.07, "m", 0.0, 0.2,
                                   doc="swing targets stay this close to the nominal foot")
    transfer_time: float = param(0.02, "s", 0.0, 2.0,
                                 doc="load transfer to an equal share in double support")
    lift_timeout: float = param(0.15, "s", 0.01, 5.0, doc="longest Lift state")
    swing_timeout: float = param(0.6, "s", 0.01, 10.0, doc="longest Swing state")
    down_timeout: float = param(0.2, "s", 0.01, 5.0, doc="longest Down state")
    command_timeout: float = param(0.5, "s", 0.01, 60.0,
                                   doc="with no command for this long the robot stands")
    min_motion: float = param(0.005, "m/s", 0.0, 1.0,
                              doc="foot speeds below this count as standing still")
    min_support_margin: float = param(0.015, "m", -1.0, 0.2,
                                      doc="put the swing tripod down when the body centre "
                                          "is closer than this to the support triangle's "
                                          "edge; in double support, shift the load share "
                                          "away from such a tripod")
    ground_following: bool = param(True, "-",
                                   doc="hold the body body_height above the support plane "
                                       "of the stance feet (support_plane) and turn it to "
                                       "the plane's slope, instead of level at body_height "
                                       "above z = 0 (the thesis' flat ground; its profile)")
    slope_following: float = param(1.0, "-", 0.0, 1.0,
                                   doc="with ground_following, the desired pitch and roll "
                                       "follow this fraction of the support plane's slope "
                                       "(0: level, as the thesis)")
    slope_deadband: float = param(0.02, "rad", 0.0, 0.5,
                                  doc="support plane slopes below this angle count as level "
                                      "and larger ones are followed less by it (on flat "
                                      "ground the fit's slope is the feet's sinking, 1-2 "
                                      "mrad)")
    ground_filter_time: float = param(0.2, "s", 0.0, 10.0,
                                      doc="time constant of the support plane's correction "
                                          "toward each new fit of the feet")
    max_ground_slope: float = param(0.5, "rad", 0.0, 1.2,
                                    doc="the support plane's slope is limited to this "
                                        "angle along each axis")
    terrain_reflexes: bool = param(True, "-",
                                   doc="swing reflexes for terrain (core/swing_reflexes.py, "
                                       "not in the thesis): lift first, toe stub, early and "
                                       "late touchdown; false: the thesis' swing (its "
                                       "profile)")
    lift_clearance: float = param(0.3, "-", 0.0, 2.0,
                                  doc="terrain_reflexes: a lifting foot is held over the "
                                      "point it left until it has risen this fraction of "
                                      "the step height")
    lift_hold_time: float = param(0.12, "s", 0.0, 1.0,
                                  doc="terrain_reflexes: a lifting foot is held for at "
                                      "most this long into Swing")
    stub_error: float = param(0.04, "m", 0.001, 0.5,
                              doc="terrain_reflexes: a swing foot this far behind its path "
                                  "point, moving toward it slower than stub_speed for "
                                  "stub_delay, is stubbed")
    stub_speed: float = param(0.1, "m/s", -10.0, 10.0,
                              doc="terrain_reflexes: toe-stub speed threshold, the swing "
                                  "foot's speed over the ground toward its path point")
    stub_delay: float = param(0.02, "s", 0.0, 1.0,
                              doc="terrain_reflexes: how long a foot must look stuck to be "
                                  "stubbed (a free foot catches up with its path sooner)")
    stub_retract: float = param(0.02, "m", 0.0, 0.2,
                                doc="terrain_reflexes: a stubbed foot's target steps back "
                                    "this far from it, away from its path point")
    stub_lift: float = param(0.04, "m", 0.0, 0.2,
                             doc="terrain_reflexes: a stubbed foot's target rises this far "
                                 "above it, for the rest of the swing")
    stub_time: float = param(0.08, "s", 0.0, 1.0,
                             doc="terrain_reflexes: how long a stubbed foot retracts before "
                                 "its path goes on from it")
    max_swing_rise: float = param(0.08, "m", 0.0, 0.2,
                                  doc="terrain_reflexes: a stub raises a swing target at "
                                      "most this far above the foot's nominal place")
    search_margin: float = param(0.005, "m", 0.0, 0.1,
                                 doc="terrain_reflexes: a foot in the air this close to its "
                                     "Down target reaches on downward (late touchdown)")
    search_speed: float = param(0.2, "m/s", 0.0, 5.0,
                                doc="terrain_reflexes: speed of the downward search")
    search_depth: float = param(0.04, "m", 0.0, 0.2,
                                doc="terrain_reflexes: the search goes at most this far "
                                    "below the thesis' Down target")
    capture_gain: float = param(0.5, "-", 0.0, 5.0,
                                doc="push recovery (not in the thesis): the swing feet's "
                                    "touchdown places move by this times the capture "
                                    "point's offset, the body's velocity error over the "
                                    "ground times sqrt(body_height / g); 0: off (the "
                                    "thesis profile)")
    capture_max: float = param(0.05, "m", 0.0, 0.2,
                               doc="the capture step moves a touchdown place at most this "
                                   "far")


def plans_from_body_state(p: GaitParams, tracking: bool = False) -> bool:
    """Whether the planner plans from the measured body state (a node: from /odom).

    Ground following (the support plane) and tracking plan from the body pose, and the
    swing reflexes and the capture step from the body's twist.
    """
    return p.ground_following or p.terrain_reflexes or p.capture_gain > 0 or tracking


#: The gait planner's profiles: config/profiles/<name>.yaml, each a parameter file for
#: /**/gait_planner loaded after the defaults (``ros2 launch ... profile:=<name>``, a
#: scenario's ``profile: <name>``).
PROFILES = ("thesis",)


def profile_values(name: str) -> dict:
    """Return the planner parameters profile ``name`` sets (config/profiles/<name>.yaml).

    Raises:
        ValueError: naming ``name`` when it is no profile, or the file when it is malformed.
    """
    from hexapod_common import config_file
    from hexapod_common.robot_config import load_yaml

    if name not in PROFILES:
        raise ValueError(f"{name!r} is no gait planner profile; known: {', '.join(PROFILES)}")
    path = config_file("hexapod_vmc", f"profiles/{name}.yaml")
    values = (load_yaml(path).get("/**/gait_planner") or {}).get("ros__parameters")
    if not isinstance(values, dict):
        raise ValueError(f"{path}: must hold /**/gait_planner: ros__parameters: {{...}}")
    return dict(values)


def gait_profile(name: str, **overrides) -> GaitParams:
    """Return the GaitParams of profile ``name``: the defaults, the profile, ``overrides``.

    ``gait_profile("thesis")`` is the thesis' walk.
    """
    from hexapod_common.params import from_mapping

    return from_mapping(GaitParams, {**profile_values(name), **overrides},
                        where=f"profile {name}: ")

@dataclass(frozen=True)
class TrackingParams:
    """Object tracking (thesis ch. 6): turn rate and speed from the target's bearing and distance.

    Object tracking (thesis ch. 6): a linear law on the bearing and distance to a target sets the
    turn rate and speed, so the body faces and follows it (mirrored in config/gait_planner.yaml
    under tracking.*).
    """

    enabled: bool = param(False, "-", doc="follow the target on /hexapod/target")
    k_turn: float = param(3.0, "1/s", 0.0, 20.0,
                          doc="turn rate per radian of bearing error [rad/s / rad]")
    k_speed: float = param(0.5, "1/s", 0.0, 20.0,
                           doc="speed per metre beyond the follow distance [m/s / m]")
    follow_distance: float = param(0.5, "m", 0.0, 10.0, doc="distance kept to the target")
    max_speed: float = param(0.25, "m/s", 0.0, 3.0, doc="speed limit while tracking")
    feed_forward: bool = param(True, "-",
                               doc="add the target's estimated motion: its speed along the "
                                   "line of sight to the speed, and the line of sight's "
                                   "turn rate to the turn rate (not in the thesis; false: "
                                   "the linear law alone)")
    target_filter_time: float = param(0.3, "s", 0.0, 10.0,
                                      doc="time constant of the target velocity estimate "
                                          "(first-order filter of its position differences)")


@dataclass(frozen=True)
class GaitPlan:
    """The planner's output for one tick (published as GaitCommand).

    Attributes:
        time: [s]. walk_state: Fig. 5-3 state. stance: (m,) leg is under the stance
        controller. share_a: tripod A's share of the body wrench.
        v_xy: (2,) desired body velocity in the heading frame [m/s]. yaw_rate: [rad/s].
        height, roll, pitch: desired body height [m] (odometry z: body_height above the
            support plane with ground_following) and attitude [rad].
        p_des_B: (m, 3) desired foot positions in {B} [m] (used for swing legs).
        pods_B: (2, 3) current virtual pod positions of tripods A and B in {B} [m].
        lag: (2,) lags of tripods A and B [m]. thresholds: (lift, down) [m].
        cycles: completed steps. timeouts: state timeouts so far.
        landing: (m,) swing feet coming to rest over the ground (the swing controller's
            damper acts on their velocity over it); None: no foot.
        step_height: the step height of this tick [m] (GaitParams.step_height); not in
            GaitCommand (0 when a plan comes from one).
        fallen: the robot is down (fall_detector); walking commands are held meanwhile.
        share: (m,) each foot's load share (0 for a foot in the air; the tripod's: its
            tripod's share); None: from share_a.
        swing_phase: (m,) each foot in the air's progress through its swing [0, 1] (NaN
            in stance); None: not known (a plan from an old GaitCommand).
        gait: the gait walked ("tripod": the state machine; walk_state 0 in other gaits,
            whose share_a is NaN).
        posture: the posture mode (core/posture.py Posture; 0: standing).
        in_service: (m,) the legs in service (set_leg_service); None: all.
        fast_share: the fast swing's share s [0, 1] at the desired velocity v_xy
            (swing_controller.fast_swing_share of the planner's careful_landing_* and
            sideways_landing_*): the swing controller's gains and inertia shaping move to
            the fast ones by it.
        careful_share: the careful landing's share [0, 1] at the desired speed
            (swing_controller.careful_landing of careful_landing_*): the landing damper
            along x and y moves from b_land_xy to b_land as it falls.
        target_rate_B: (m, 3) the foot targets' velocities relative to the body in {B}
            [m/s] (a swing foot's on its swing path, by the careful share in the tripod;
            0 in stance, held by a reflex or in the tripod's Lift and Down); the swing
            controller leads each target by its damper over its spring times it
            (SwingController.led_targets). None: all 0.
    """

    time: float
    walk_state: WalkState
    stance: np.ndarray
    share_a: float
    v_xy: tuple
    yaw_rate: float
    height: float
    roll: float
    pitch: float
    p_des_B: np.ndarray
    pods_B: np.ndarray
    lag: tuple
    thresholds: tuple
    cycles: int
    timeouts: int
    landing: np.ndarray | None = None
    step_height: float = 0.0
    fallen: bool = False
    share: np.ndarray | None = None
    swing_phase: np.ndarray | None = None
    gait: str = "tripod"
    posture: int = 0
    in_service: np.ndarray | None = None
    fast_share: float = 0.0
    careful_share: float = 1.0
    target_rate_B: np.ndarray | None = None


def swing_shares(v_xy, p: GaitParams) -> tuple[float, float]:
    """Return (fast share, careful landing share) at a desired velocity v_xy [m/s] in {H}.

    GaitPlan's fast_share (swing_controller.fast_swing_share of ``p``'s careful_landing_*
    and sideways_landing_*) and careful_share (careful_landing of the speed by
    careful_landing_*): the one place the swing controller's fades are taken; each plan
    carries them to the controller (GaitCommand fast_swing_share, careful_landing_share).
    """
    v_x, v_y = float(v_xy[0]), float(v_xy[1])
    speed = math.hypot(v_x, v_y)
    return (fast_swing_share(speed, v_y, p.careful_landing_start, p.careful_landing_end,
                             p.sideways_landing_start, p.sideways_landing_end),
            careful_landing(speed, p.careful_landing_start, p.careful_landing_end))


_WALK_STATES = tuple(WalkState)     # by number


class GaitPlanner:
    """Turns (speed, heading, turn rate) into GaitPlans, tick by tick."""

    def __init__(self, robot: RobotConfig, params: GaitParams | None = None,
                 tracking: TrackingParams | None = None, falls: FallParams | None = None,
                 pose: PoseParams | None = None, posture: PostureParams | None = None
                 ) -> None:
        self.robot = robot
        #: Sitting, standing up, standing, walking, sitting down (core/posture.py); the
        #: belly rests on the ground with the body's centre half its height up.
        self.posture = PostureMachine(posture, 0.5 * robot.body_height)
        self.falls = FallDetector(falls)
        self.commands_held = 0      # walking commands received while the robot was down
        self.params = params or GaitParams()
        validate(self.params)
        self.tracking = tracking or TrackingParams()
        validate(self.tracking)
        self.kin = LegKinematics.from_config(robot)
        #: The nominal feet in the unposed body frame, and (p_nom, changed in place: the
        #: kernels, the gait engine and the reflexes hold it) as seen from the posed body.
        self.p_nom0 = np.array(robot.nominal_foot_positions, dtype=float)
        self.p_nom = self.p_nom0.copy()
        self.poser = PoseRamp(pose)      # the body pose (core/body_pose.py)
        self.leg_requests_refused = 0   # set_leg_service requests refused
        self.poses_limited = 0          # pose commands limited (set_pose)
        self._joint_limits = robot.joint_limits()
        self.tripods = {"A": np.array(robot.tripod_indices("A")),
                        "B": np.array(robot.tripod_indices("B"))}
        self._tripod_rows = np.array([self.tripods["A"], self.tripods["B"]])
        self.machine = GaitStateMachine(self.params.transfer_time, self.params.lift_timeout,
                                        self.params.swing_timeout, self.params.down_timeout)
        self._gaits: dict[str, Gait | None] = {}
        self.gait(self.params.gait)            # a bad gait parameter fails here
        self.reset(0.0)

    def gait(self, name: str) -> Gait | None:
        """Return the gait ``name`` (None for the tripod: the state machine).

        ValueError when it is no gait of config/gaits and no gait file, naming the parameter.
        """
        if name not in self._gaits:
            if name == "tripod":
                self._gaits[name] = None
            else:
                legs = self.robot.leg_names
                try:
                    if name.endswith((".yaml", ".yml")) or "/" in name:
                        self._gaits[name] = load_gait(name, legs)
                    else:
                        self._gaits[name] = self._shipped_gait(name)
                except (OSError, ValueError) as e:
                    raise ValueError(f"parameter 'gait' = {name!r}: no such gait ({e}); "
                                     "known: tripod and the files of config/gaits") from e
        return self._gaits[name]

    def _shipped_gait(self, name: str) -> Gait:
        """Return gait ``name`` of config/gaits, or its layout law (layout_gait).

        The law where the file does not fit this robot (it names other legs: the thesis
        hexapod's); ValueError as shipped_gait's when there is no law either.
        """
        try:
            return shipped_gait(name, self.robot.leg_names)
        except ValueError:
            if name not in LAYOUT_GAITS:
                raise
            return layout_gait(name, self.robot)

    def set_gait(self, name: str) -> None:
        """Switch to gait ``name`` while walking, at the next point the feet allow.

        ValueError for an unknown gait (the walk goes on unchanged).
        """
        self.gait(name)
        if self._gait_before_out is not None:
            self._gait_before_out = name    # walked once every leg is back in service
            return
        if self._restance is not None:
            self._restance_gait = name      # walked once the feet are on the new footprint
            return
        self.requested = name

    def set_leg_service(self, name: str, in_service: bool, time: float) -> str:
        """Take leg ``name`` out of service, or put it back; returns "" or why it is refused.

        Out: the walk goes on in the wave gait (the requested gait is walked again once
        every leg is back), the body shifts over the centroid of the nominal feet in service
        (at pose.height_rate), then the leg unloads, lifts OUT_LIFT above its nominal place
        and is held there (gait_engine). Back in: it comes down at its place and takes its
        turn in the gait again.
        """
        legs = self.robot.leg_names
        if name not in legs:
            self.leg_requests_refused += 1
            return f"no leg {name!r}; the legs are {', '.join(legs)}"
        i = legs.index(name)
        if bool(self.in_service[i]) == bool(in_service):
            self.leg_requests_refused += 1
            return f"leg {name} is {'in' if in_service else 'out of'} service already"
        if not in_service and int((~self.in_service).sum()) >= 1:
            self.leg_requests_refused += 1
            return "one leg is out of service already: the others carry the body"
        if self._restance is not None:
            self.leg_requests_refused += 1
            return "the feet are stepping to a pose's footprint (body_pose); ask again after"
        if not in_service:
            try:
                self.gait("wave")
            except ValueError as err:
                self.leg_requests_refused += 1
                return f"the wave gait, walked on the other legs, has none for this robot: {err}"
        self.in_service[i] = bool(in_service)
        self._plan_in_service = None if self.in_service.all() else self.in_service.copy()
        if not in_service and self._gait_before_out is None:
            self._gait_before_out = self.requested
            self.requested = "wave"
        if in_service:
            self.engine.set_out(i, False, time)
        nominal = self.p_nom0[:, :2]
        self._shift_target = nominal[self.in_service].mean(axis=0) - nominal.mean(axis=0)
        self._shift_still = False
        return ""

    @property
    def gait_name(self) -> str:
        """Return the gait walked now ("tripod": the state machine)."""
        return self.engine.gait.name if self.engine_on else "tripod"

    def _switch(self, t: float) -> None:
        """Switch to the requested gait where the feet allow it (module docstring)."""
        target = self.gait(self.requested)
        if (target is self.engine.gait) if self.engine_on else target is None:
            return                      # walking it (a name or a file's path: one Gait)
        e, m = self.engine, self.machine
        if not self.engine_on:
            # From the tripod's double support, once its load transfer is done.
            if m.state != WalkState.DOUBLE_SUPPORT or t - m.entered < m.transfer_time:
                return
            # Every foot is down: the legs whose swings in the new gait have begun less
            # than half ago lift now, the others stand until their turn (gait_engine).
            stand = np.ones(len(self.p_nom), dtype=bool)
            phase = switch_phase_from(stand, np.full(len(stand), np.nan), target)
            if phase is None:
                phase = switch_phase_from(stand, np.full(len(stand), np.nan), target, 0.5)
            if phase is None:
                return
            share_a = m.share_a(t)
            share = np.empty(len(stand))
            share[self.tripods["A"]] = share_a
            share[self.tripods["B"]] = 1.0 - share_a
            e.start(target, phase, t, share / max(share.max(), 1e-9))
            self.engine_on = True
        elif target is None:
            # To the tripod: no foot lifts any more; with every foot down, the state
            # machine takes over in double support.
            e.lifting = False
            if e.all_down():
                sa, sb = (float(e.share[self.tripods[k]].mean()) for k in ("A", "B"))
                m.state, m.entered = WalkState.DOUBLE_SUPPORT, t
                m.share_start = sa / (sa + sb) if sa + sb > 0 else 0.5
                self.engine_on = False
                e.lifting = True
        else:
            phase = switch_phase_from(e.mode == 0, e.progress, target)
            if phase is not None:
                e.switch(target, phase)

    def reset(self, time: float) -> None:
        self._last_limit: tuple | None = None   # limit_command's last call and result
        self.machine.reset(time)
        first = self.gait(self.params.gait)
        #: The per-leg walk of the gaits other than the tripod (on while engine_on).
        self.engine = GaitEngine(first or groups_gait(self.robot),
                                 self.p_nom)
        self.engine_on = first is not None
        self.requested = self.params.gait
        self.falls.reset()
        self.posture.reset()
        #: Legs in service (set_leg_service), the body's shift over their nominal feet
        #: [m] in {B} (its target and rate), and the gait asked for while a leg is out.
        self.in_service = np.ones(len(self.p_nom0), dtype=bool)
        self._plan_in_service: np.ndarray | None = None     # the plans': None, all in
        self._shift = np.zeros(2)
        self._shift_target = np.zeros(2)
        self._shift_rate = np.zeros(2)
        self._shift_still = False   # the shift on its target with no rate (_step_shift)
        self._gait_before_out: str | None = None
        self._still = False         # the last plan stood still on every foot
        self.poser.reset()
        self.p_nom[:] = self.p_nom0
        #: The footprint the feet stand on (or, in the air, will land on) in the unposed
        #: body frame [m]: the nominal one until a pose needs its own (body_pose); during a
        #: re-stance (set_pose) the footprint they step to (``_restance``, else None) and
        #: the gait walked before it.
        self.footprint = self.p_nom0.copy()
        self._restance: np.ndarray | None = None
        self._restance_gait = ""
        self._restance_check = False
        self.restances = 0          # re-stances begun (set_pose)
        self.command = (0.0, 0.0, 0.0)
        self.command_time = -math.inf
        self.v_xy = np.zeros(2)
        self.yaw_rate = 0.0
        self.last_time: float | None = None
        self.liftoff_B = self.p_nom.copy()
        self.down_B = self.p_nom.copy()
        self.path_B = self.p_nom.copy()         # swing path points [m] in {B} (swing_path)
        self.path_rate = np.zeros((len(self.p_nom), 2))     # their velocities [m/s]
        self.path_accel = np.zeros((len(self.p_nom), 2))    # and accelerations [m/s^2]
        self._goal = self.p_nom.copy()          # scratch: the swing path's goals
        self.plan_time: float | None = None
        p = self.params
        self.support_plane = SupportPlane(p.ground_filter_time, self.robot.foot_radius,
                                          p.max_ground_slope, p.slope_deadband)
        self._target_prev: tuple | None = None  # (time, x, y) of the last target seen
        self.reflexes = SwingReflexes(p, self.p_nom)
        #: The compiled tripod tick's scalars (tripod_tick: the swing's elapsed fraction,
        #: its predicted rest [s]) and caches (its parameter vector, the fades).
        self._tick_state = np.zeros(2)
        self._tick_vector_of = None
        self._fades_of: tuple | None = None
        self._shares_of: tuple | None = None
        self._zeros: np.ndarray | None = None
        self._target_vel = np.zeros(2)          # its estimated velocity in {W} [m/s]

    def set_params(self, params: GaitParams) -> None:
        validate(params)
        self.gait(params.gait)
        if params.gait != self.params.gait:
            self.requested = params.gait
        self.params = params
        m = self.machine
        m.transfer_time, m.lift_timeout = params.transfer_time, params.lift_timeout
        m.swing_timeout, m.down_timeout = params.swing_timeout, params.down_timeout
        sp = self.support_plane
        sp.filter_time = params.ground_filter_time
        sp.max_gradient = math.tan(params.max_ground_slope)
        sp.deadband = params.slope_deadband
        self.reflexes.params = params

    def limit_command(self, speed: float, heading: float, turn_rate: float
                      ) -> tuple[float, float, float]:
        """Validate and limit a user command to the envelope; ValueError if non-finite.

        The one place commands are limited: the turn rate to ``max_turn_rate``, then the
        speed to the envelope at that heading and turn rate (envelope_speed_limit); the heading is
        kept. A negative speed walks the opposite way.
        """
        # The same command, parameters and gaits as the last call: the same limits (a
        # scenario or a node sends its command every tick).
        # (Keyed with the signs too: -0.0 == 0.0, and the limited command keeps the sign.)
        key = (speed, heading, turn_rate, math.copysign(1.0, speed),
               math.copysign(1.0, heading), math.copysign(1.0, turn_rate))
        walked = self.engine.gait if self.engine_on else None
        last = self._last_limit
        if (last is not None and last[0] == key
                and last[1] is self.params and last[2] == self.requested and last[3] is walked):
            return last[4]
        for name, v in (("speed", speed), ("heading", heading), ("turn_rate", turn_rate)):
            if not math.isfinite(v):
                raise ValueError(f"walk command {name} = {v!r} is not finite")
        p = self.params
        if speed < 0:              # a negative speed walks the opposite way
            speed, heading = -speed, heading + math.pi
        heading = math.atan2(math.sin(heading), math.cos(heading))
        turn_rate = max(-p.max_turn_rate, min(p.max_turn_rate, turn_rate))
        turn_cap = self.gait_limits(heading, 0.0)[1]
        turn_rate = max(-turn_cap, min(turn_cap, turn_rate))
        speed = min(speed, envelope_speed_limit(p, heading, turn_rate),
                    self.gait_limits(heading, turn_rate)[0])
        self._last_limit = (key, p, self.requested, walked, (speed, heading, turn_rate))
        return speed, heading, turn_rate

    def gait_limits(self, heading: float, turn_rate: float,
                    gaits: tuple | None = None) -> tuple[float, float]:
        """Return the (speed [m/s], turn rate [rad/s]) limits of gaits of the gait engine.

        ``gaits``: names (default: the one walked and the one requested); the tripod's are
        inf. gait_engine.command_limits: no foot faster than the gait's top_speed.
        """
        p = self.params
        walked = [self.engine.gait] if self.engine_on else []
        speed, turn = math.inf, math.inf
        for g in ([self.gait(n) for n in gaits] if gaits is not None
                  else [self.gait(self.requested)] + walked):
            if g is not None:
                s, w = command_limits(top_speed(g, p.max_step, p.swing_time), self.p_nom,
                                      heading, turn_rate)
                speed, turn = min(speed, s), min(turn, w)
        return speed, turn

    def set_command(self, speed: float, heading: float, turn_rate: float, time: float
                    ) -> tuple[float, float, float]:
        """Accept a user command at ``time``; returns the limited command.

        While the robot is down (fall_detector), or is not standing (sitting, standing up,
        sitting down or asked to sit: core/posture.py), a walking command is held: kept,
        counted in ``commands_held``, and executed once the robot stands. With a yaw pose the
        command is limited at its heading in the posed body (body_pose).
        """
        yaw = self.poser.target.yaw
        if yaw == 0.0:
            self.command = self.limit_command(speed, heading, turn_rate)
        else:
            s, h, w = self.limit_command(speed, heading - yaw, turn_rate)
            self.command = (s, math.atan2(math.sin(h + yaw), math.cos(h + yaw)), w)
        if self.walking_held and (self.command[0] > 0.0 or self.command[2] != 0.0):
            self.commands_held += 1
        self.command_time = time
        return self.command

    @property
    def walking_held(self) -> bool:
        """Whether walking commands are held now (fallen, or not standing)."""
        pm = self.posture
        return (self.falls.fallen or pm.sit_requested
                or (pm.state is not None and pm.state not in UPRIGHT))

    def stand(self, time: float) -> str:
        """Stand up (core/posture.py); returns "" or why it is refused."""
        return self.posture.stand(time)

    def sit(self) -> str:
        """Sit down once standing still (core/posture.py); returns "" or why it is refused."""
        return self.posture.sit()

    def set_pose(self, pose: BodyPose) -> tuple[BodyPose, str]:
        """Command a body pose (core/body_pose.py); returns it as limited, and why ("": not).

        It is reached at PoseParams' rates. A limited pose is counted in ``poses_limited``.

        Raises:
            ValueError: naming the field when a value is not finite (the pose is unchanged).
        """
        limited, why = limit_pose(BodyPose(*(float(v) for v in pose)), self.poser.params,
                                  self.kin, self._joint_limits, self.p_nom0)
        if why:
            self.poses_limited += 1
        self.poser.target = limited
        self._restance_check = True         # the next tick: does it need other footholds?
        return limited, why

    def _reaches(self, footprint: np.ndarray, pose: BodyPose) -> bool:
        """Whether every foot of ``footprint`` (unposed body frame) is in reach at ``pose``."""
        return stands_on(self.kin, self._joint_limits, footprint, pose,
                         self.poser.params.max_leg_extension)

    def _footprint_for(self, pose: BodyPose) -> np.ndarray:
        return footprint_for(pose, self.poser.params, self.kin, self._joint_limits,
                             self.p_nom0)

    def _restance_goal(self) -> np.ndarray | None:
        """Return the footprint to step to next toward the pose target, or None: no step.

        The footprint of the pose furthest along the way from the pose in force to the
        target whose footprint is in reach from the pose in force (bisection): the feet step
        to the target's own footprint when they can reach it now; when they cannot but the
        feet where they are reach the target, the pose moves first (the footprint returned
        is the present one) and they step once it is there; else part of the way (a yaw
        beyond the footprint's reach: two rounds of steps). None once the feet are on the
        target's footprint, or when no step brings it nearer (the pose then stays).
        """
        now, target = self.poser.pose, self.poser.target
        goal = self._footprint_for(target)
        if np.abs(goal - self.footprint).max() <= 1e-3:
            return None
        if self._reaches(goal, now):
            return goal
        if self._reaches(self.footprint, target):
            return self.footprint.copy()    # the pose first, on the feet where they are

        def along(s: float) -> BodyPose:
            return BodyPose(*(a + s * (b - a) for a, b in zip(now, target)))
        lo, hi = 0.0, 1.0
        for _ in range(12):
            mid = 0.5 * (lo + hi)
            lo, hi = ((mid, hi) if self._reaches(self._footprint_for(along(mid)), now)
                      else (lo, mid))
        goal = self._footprint_for(along(lo))
        return goal if np.abs(goal - self.footprint).max() > 1e-3 else None

    def _restance_tick(self, before: BodyPose) -> bool:
        """Keep a re-stance going (``_ramp``); returns whether the landing footprint moved.

        The pose in force moves only as far as the feet reach (it is put back to ``before``
        when they do not); a foot that leaves the ground (the gait engine) lands on the
        re-stance's footprint. Once every foot is down on it, the next one is chosen, or
        the re-stance ends and the gait walked before it is asked for again.
        """
        if self.engine_on:
            e = self.engine
            lifted = e.mode != STANCE
            self.footprint[lifted] = self._restance[lifted]
        if not self._reaches(self.footprint, self.poser.pose):
            self.poser.pose, self.poser.yaw_rate = before, 0.0
        landed = (np.abs(self._restance - self.footprint).max() <= 1e-9
                  and (not self.engine_on or self.engine.all_down()))
        if not landed or (self.poser.pose != self.poser.target
                          and self.poser.pose != before):
            return False
        goal = self._restance_goal()
        if goal is not None and np.abs(goal - self._restance).max() > 1e-9:
            self._restance = goal
            return True
        if goal is None or self.poser.pose == self.poser.target:
            # On the target's footprint, or no step brings the pose nearer: done, the pose
            # held where the feet reach (counted as limited).
            if self.poser.pose != self.poser.target:
                self.poser.target = self.poser.pose
                self.poses_limited += 1
            self._restance = None
            self.requested = self._restance_gait
        return False

    def _step_shift(self, dt: float) -> bool:
        """Move the body's shift toward its target (set_leg_service); True if it moved."""
        if self._shift_still:
            return False                # on its target, the rate zero (below)
        d = self._shift_target - self._shift
        n = float(np.hypot(*d))
        if n == 0.0:
            self._shift_rate[:] = 0.0
            self._shift_still = True
            return False
        step = self.poser.params.height_rate * dt
        move = d if n <= step else d * (step / n)
        self._shift = self._shift + move
        self._shift_rate = move / dt if dt > 0 else np.zeros(2)
        return True

    def _legs_out(self, t: float) -> None:
        """Hand the legs out of service to the gait engine once the body has shifted."""
        e = self.engine
        if not self.engine_on or e.gait.name != "wave":
            return
        if np.array_equal(self._shift, self._shift_target):
            for i in np.flatnonzero(~self.in_service & ~e.out):
                e.set_out(int(i), True, t)
        if self._gait_before_out is not None and self.in_service.all() and e.all_down():
            self.requested, self._gait_before_out = self._gait_before_out, None

    @property
    def pose(self) -> BodyPose:
        """Return the body pose in force (moving toward the commanded one)."""
        return self.poser.pose

    def _start_restance(self) -> bool:
        """Begin a re-stance if the pose target needs the feet elsewhere; True if begun.

        Not with a leg out of service (the pose is then held within the footprint's
        reach) nor while not upright. The feet step in the tripod's schedule walked by the
        gait engine (config/gaits/tripod.yaml: in place when standing, in stride when
        walking); the gait asked for before is walked again once the feet are there.
        """
        if (self._restance is not None or not self.posture.upright
                or not self.in_service.all()):
            return False
        goal = self._restance_goal()
        if goal is None:
            return False
        self._restance = goal
        self._restance_gait = self.requested
        # The tripod's schedule walked by the gait engine (which steps in place, standing).
        from hexapod_common import config_file
        self.requested = str(config_file("hexapod_vmc", "gaits/tripod.yaml"))
        self.restances += 1
        return True

    def _ramp(self, time: float) -> None:
        p = self.params
        dt = 0.0 if self.last_time is None else max(0.0, time - self.last_time)
        self.last_time = time
        before = self.poser.pose
        self.poser.step(dt)
        moved = False
        if self._restance_check:
            self._restance_check = False
            moved = self._start_restance()
        if self._restance is not None:
            moved = self._restance_tick(before) or moved
        pose = self.poser.pose
        shifted = self._step_shift(dt)
        if pose != before or shifted or moved:
            posed_feet(self.footprint if self._restance is None else self._restance, pose,
                       out=self.p_nom)
            self.p_nom[:, :2] -= self._shift
        speed, heading, turn = self.command
        heading -= pose.yaw             # the command's heading in the posed body
        if self.walking_held:
            self.v_xy = np.zeros(2)     # down or not standing: no walk (held, set_command)
            self.yaw_rate = 0.0
            return
        if time - self.command_time > p.command_timeout:
            # Stale: stop and stand. Dropped, so a command_timeout raised later does not
            # bring an old command back to life.
            speed, turn = 0.0, 0.0
            self.command = (0.0, 0.0, 0.0)
        vx, vy = float(self.v_xy[0]), float(self.v_xy[1])
        dvx, dvy = speed * math.cos(heading) - vx, speed * math.sin(heading) - vy
        n = math.hypot(dvx, dvy)
        if n > p.accel_limit * dt:
            dvx, dvy = dvx * (p.accel_limit * dt / n), dvy * (p.accel_limit * dt / n)
        self.v_xy = np.array((vx + dvx, vy + dvy))
        dw = turn - self.yaw_rate
        self.yaw_rate += max(-p.yaw_accel_limit * dt, min(p.yaw_accel_limit * dt, dw))

    def track(self, meas: Measurement) -> None:
        """Object tracking: command the turn rate (and speed) from the target's bearing.

        The thesis' linear law: turn rate ``k_turn * bearing``, speed ``k_speed * (distance -
        follow_distance)``, limited to [0, max_speed]. With ``feed_forward`` the target's
        velocity (estimated from its positions) adds its component along the line of sight
        to the speed and the line of sight's rate of turn (from the target's and the body's
        velocities) to the turn rate, so a moving target is followed without the law's
        steady lag.
        """
        tr = self.tracking
        tx, ty = meas.target_xy
        if not (math.isfinite(tx) and math.isfinite(ty)):
            return
        t = meas.time
        prev = self._target_prev
        if prev is None or t < prev[0]:
            self._target_vel[:] = 0.0
        elif t > prev[0]:
            dt = t - prev[0]
            a = dt / (tr.target_filter_time + dt)
            self._target_vel += a * (np.array(((tx - prev[1]) / dt, (ty - prev[2]) / dt))
                                     - self._target_vel)
        self._target_prev = (t, tx, ty)
        yaw = roll_pitch_yaw(meas.R_WB)[2]
        dx, dy = tx - meas.p_xy[0], ty - meas.p_xy[1]
        bearing = math.remainder(math.atan2(dy, dx) - yaw, 2 * math.pi)
        distance = math.hypot(dx, dy)
        speed = tr.k_speed * (distance - tr.follow_distance)
        turn = tr.k_turn * bearing
        if tr.feed_forward and distance > 1e-6:
            ux, uy = dx / distance, dy / distance
            vt = self._target_vel
            v_W = np.asarray(meas.R_WB, dtype=float) @ np.asarray(meas.v_B, dtype=float)
            speed += ux * vt[0] + uy * vt[1]
            turn += (ux * (vt[1] - v_W[1]) - uy * (vt[0] - v_W[0])) / distance
        speed = max(0.0, min(tr.max_speed, speed))
        self.set_command(speed, 0.0, turn, t)

    def _capture_offset(self, meas: Measurement) -> tuple[float, float]:
        """Return the touchdown places' offset [m] toward the capture point (capture_gain).

        The body's velocity over the ground in the heading frame less the desired one,
        times sqrt(body_height / g) (the capture point's offset from the body of a linear
        inverted pendulum), times capture_gain, at most capture_max long, is added to the
        swing targets' x, y: after a push the feet land where they stop the body.
        """
        p = self.params
        k = p.capture_gain * math.sqrt(p.body_height / GRAVITY)
        ox, oy = capture_offset_kernel(meas.R_WB, meas.v_B, float(self.v_xy[0]),
                                       float(self.v_xy[1]), k)
        n = math.hypot(ox, oy)
        if n > p.capture_max:
            ox, oy = ox * p.capture_max / n, oy * p.capture_max / n
        return ox, oy

    def update(self, meas: Measurement) -> GaitPlan:
        """One planning tick."""
        p = self.params
        t = meas.time
        if self.tracking.enabled:
            self.track(meas)
        reflexes = self.reflexes if p.terrain_reflexes else None
        if reflexes is None:
            feet_B = self.kin.foot_positions(meas.q)
        else:
            feet_B, jac = self.kin.foot_positions_and_swing_jacobians(meas.q)
            # The feet's velocities over the ground in {B}: relative to the body, plus the
            # body's twist carrying them.
            feet_vel_W_B = np.empty_like(feet_B)
            ground_velocity_kernel(jac, np.asarray(meas.qd, dtype=float),
                                   np.asarray(meas.v_B, dtype=float),
                                   np.asarray(meas.w_B, dtype=float), feet_B, feet_vel_W_B)
        pm = self.posture
        if pm.state is None:            # the first tick: sitting if the legs are folded
            pm.start(feet_below_body(meas.R_WB, feet_B), self.falls.params.min_height, t)
        if pm.sit_requested and self._still:
            pm.sit_requested = False
            pm.enter(Posture.SITTING_DOWN, t)
            pm.h_start = self._height_above_feet(meas, feet_B)
        # A body on its belly is down on purpose: no fall while not upright.
        fallen = (self.falls.update(t, meas.R_WB, feet_B, meas.contact) if pm.upright
                  else False)
        self._ramp(t)
        if not pm.upright:
            return self._posture_plan(meas, t, feet_B)
        # Expected backward motion of each stance foot relative to the body, and the lags.
        foot_vel, dirs = np.zeros((len(feet_B), 2)), np.zeros((len(feet_B), 2))
        lag_ab, pods = np.empty(2), np.empty((2, 3))
        mean_speed = lag_kernel(feet_B, self.p_nom, float(self.v_xy[0]), float(self.v_xy[1]),
                                float(self.yaw_rate), self._tripod_rows, foot_vel, dirs,
                                lag_ab, pods)
        moving = mean_speed > p.min_motion
        if self._restance is not None and self.engine_on:
            # Re-stance: the feet step (in place, standing) until all are on its footprint.
            moving = moving or bool(np.abs(self._restance - self.footprint).max() > 1e-9)
        stride = half_stride(p, mean_speed)
        lead = min(0.5 * stride, mean_speed * p.touchdown_lead)
        down = stride - lead
        lift = p.lift_fraction * stride
        self._switch(t)
        if self._gait_before_out is not None:
            self._legs_out(t)
        if self.engine_on:
            ground = feet_vel_W_B if reflexes is not None else None
            return self._engine_plan(meas, t, feet_B, ground, foot_vel, dirs, moving,
                                     reflexes, lag_ab, pods, (lift, down), fallen)
        dt = 0.0 if self.plan_time is None else t - self.plan_time
        self.plan_time = t
        fast, care = self._fades()
        step_height = p.step_height
        # The capture offset, for a tick that may end in Swing (from Lift or Swing: the
        # states 1, 2, 4, 5).
        capture = (self._capture_offset(meas) if p.capture_gain > 0
                   and int(self.machine.vector[M_STATE]) % 3 != 0 else (0.0, 0.0))
        r = self.reflexes
        m = len(feet_B)
        p_des, stance, rate = np.empty((m, 3)), np.empty(m, dtype=np.bool_), np.empty((m, 3))
        landing, share, swing_phase = np.empty(m, dtype=np.bool_), np.empty(m), np.empty(m)
        state, share_a, still = tripod_tick_kernel(
            t, float(dt), feet_B, np.asarray(meas.contact, dtype=np.bool_),
            feet_vel_W_B if reflexes is not None else self._no_ground_velocity(m),
            reflexes is not None, self.p_nom, self._tripod_rows, foot_vel, dirs, lag_ab,
            mean_speed, bool(moving), lift, down, lead, fast, care, step_height,
            p.capture_gain > 0, capture[0], capture[1], self.machine.vector, self._tick_state,
            self._tick_vector(), self.liftoff_B, self.down_B, self.path_B, self.path_rate,
            self.path_accel, self._goal, r.mode, r.anchor_xy, r.lift_z, r.raise_z, r.until,
            r.stuck_since, r.search_since, r._vector(), r._counts, float(p.stub_error),
            p_des, stance, landing, share, swing_phase, rate)
        state = _WALK_STATES[state]
        height, roll, pitch = self._body_pose(t, meas, feet_B, stance)
        self._still = bool(still)
        return GaitPlan(
            time=t, walk_state=state, stance=stance, share_a=share_a,
            v_xy=(float(self.v_xy[0] + self._shift_rate[0]),
                  float(self.v_xy[1] + self._shift_rate[1])),
            yaw_rate=float(self.yaw_rate + self.poser.yaw_rate),
            height=height, roll=roll, pitch=pitch, p_des_B=p_des, pods_B=pods,
            lag=(float(lag_ab[0]), float(lag_ab[1])), thresholds=(lift, down),
            cycles=self.machine.cycles + self.engine.touchdowns // 3,
            timeouts=self.machine.timeouts + self.engine.timeouts, landing=landing,
            step_height=step_height, fallen=fallen, share=share,
            swing_phase=swing_phase,
            posture=Posture.STANDING if self._still else Posture.WALKING,
            in_service=self._plan_in_service, target_rate_B=rate,
            **self._swing_shares())

    def _fades(self) -> tuple[float, float]:
        """Return (fast share, careful landing share) at the desired v_xy.

        The fast swing's share (not in the thesis): from careful_landing_start to
        careful_landing_end of desired speed, walking not sideways, its values replace the
        careful landing's as that fades out (with share 0 all is as without it). The
        careful landing costs stride time, which sideways, near the legs' lateral reach,
        the walk does not have (0.4 m/s sideways walked 0.245 with it in full), and at
        0.8 m/s its descent with a 2 ms actuator delay fell.
        Kept for the last v_xy (they change only while the desired velocity does).
        """
        key = (float(self.v_xy[0]), float(self.v_xy[1]), self.params)
        if self._fades_of != key:
            p = self.params
            body_speed = float(np.hypot(*self.v_xy))
            side = careful_landing(abs(float(self.v_xy[1])), p.sideways_landing_start,
                                   p.sideways_landing_end)
            fast = fast_swing_share(body_speed, float(self.v_xy[1]), p.careful_landing_start,
                                    p.careful_landing_end, p.sideways_landing_start,
                                    p.sideways_landing_end)
            care = (1.0 - fast) * min(careful_landing(body_speed, p.careful_landing_start,
                                                      p.careful_landing_end), side) + fast
            self._fades_of, self._fades_are = key, (fast, care)
        return self._fades_are

    def _tick_vector(self) -> np.ndarray:
        """Return the compiled tripod tick's parameter vector, rebuilt when the params change."""
        if self._tick_vector_of is not self.params:
            self._tick_prm, self._tick_vector_of = tick_vector(self.params), self.params
        return self._tick_prm

    def _no_ground_velocity(self, m: int) -> np.ndarray:
        """Return a zero (m, 3) array for the tick's ground velocities without reflexes."""
        if self._zeros is None or len(self._zeros) != m:
            self._zeros = np.zeros((m, 3))
        return self._zeros

    @staticmethod
    def _height_above_feet(meas: Measurement, feet_B: np.ndarray) -> float:
        """Return the body's height above its feet in contact [m] (NaN with none).

        The fall detector's measure (tilt_and_height_kernel).
        """
        return float(tilt_and_height_kernel(np.asarray(meas.R_WB, dtype=float), feet_B,
                                            np.asarray(meas.contact, dtype=np.bool_))[1])

    def _posture_plan(self, meas: Measurement, t: float, feet_B: np.ndarray) -> GaitPlan:
        """One tick sitting, standing up or sitting down (core/posture.py)."""
        p, pm = self.params, self.posture
        m = len(self.p_nom)
        contact = np.asarray(meas.contact, dtype=bool)
        stance = np.zeros(m, dtype=bool)
        p_des = np.array(feet_B, dtype=float)
        h_feet = self._height_above_feet(meas, feet_B)
        h_body = h_feet if math.isfinite(h_feet) else pm.rest_height
        h = pm.rest_height
        if pm.state == Posture.STANDING_UP and not pm.placed:
            stage = pm.place_targets(t, feet_B, self.p_nom0, -h_body, p_des)
            if stage == 2 or (stage == 1 and contact.all()):
                pm.placed, pm.since, pm.h_start = True, t, h_body
        if pm.state == Posture.STANDING_UP and pm.placed:
            stance[:] = True
            h = pm.ramp(t, pm.h_start, p.body_height)
            if h >= p.body_height:
                pm.enter(Posture.STANDING, t)
                # Up on the nominal footprint: a pose that needs its own steps there now.
                self.footprint[:] = self.p_nom0
                self._restance_check = True
                self.machine.state = WalkState.DOUBLE_SUPPORT   # walks on from there
                self.machine.entered, self.machine.share_start = t, 0.5
        elif pm.state == Posture.SITTING_DOWN:
            stance[:] = True
            h = pm.ramp(t, pm.h_start, pm.rest_target())
            if pm.sat(t, h):
                pm.enter(Posture.SITTING, t)
        level = self._support_plane(t, meas, feet_B, stance)[0]
        share = np.where(stance, 0.5, 0.0)
        return GaitPlan(
            time=t, walk_state=WalkState.DOUBLE_SUPPORT, stance=stance, share_a=0.5,
            v_xy=(0.0, 0.0), yaw_rate=0.0, height=level + h, roll=0.0, pitch=0.0,
            p_des_B=p_des, pods_B=np.zeros((2, 3)), lag=(0.0, 0.0), thresholds=(0.0, 0.0),
            cycles=self.machine.cycles + self.engine.touchdowns // 3,
            timeouts=self.machine.timeouts + self.engine.timeouts,
            landing=np.zeros(m, dtype=bool), step_height=0.0, fallen=False, share=share,
            swing_phase=np.where(stance, np.nan, 0.0), gait=self.gait_name,
            posture=int(pm.state), in_service=self._plan_in_service)

    def _swing_shares(self) -> dict:
        """Return the plan's fast_share and careful_share (swing_shares) as its fields.

        Kept for the last desired velocity (it changes only while that does).
        """
        v_xy = (float(self.v_xy[0] + self._shift_rate[0]),
                float(self.v_xy[1] + self._shift_rate[1]))
        key = (v_xy, self.params)
        if self._shares_of != key:
            fast, careful = swing_shares(v_xy, self.params)
            self._shares_of = key
            self._shares_are = {"fast_share": fast, "careful_share": careful}
        return self._shares_are

    def _body_pose(self, t: float, meas: Measurement, feet_B: np.ndarray,
                   stance: np.ndarray) -> tuple[float, float, float]:
        """Return the desired body height [m] and roll, pitch [rad].

        Over the support plane of the stance feet in contact with ground_following
        (support_plane), else level at body_height; plus the body pose in force (body_pose).
        """
        p = self.params
        pose = self.poser.pose
        height, roll, pitch = p.body_height + pose.height, pose.roll, pose.pitch
        if p.ground_following:
            level, slope_x, slope_y = self._support_plane(t, meas, feet_B, stance)
            height += level
            pitch -= p.slope_following * dead_band(math.atan(slope_x), p.slope_deadband)
            roll += p.slope_following * dead_band(math.atan(slope_y), p.slope_deadband)
        return height, roll, pitch

    def _support_plane(self, t: float, meas: Measurement, feet_B: np.ndarray,
                       stance: np.ndarray) -> tuple[float, float, float]:
        """Return (level [m], slope x, slope y) of the stance feet in contact's support plane.

        With ground_following; (0, 0, 0) without it (z = 0, level: the thesis' ground).
        """
        if not self.params.ground_following:
            return 0.0, 0.0, 0.0
        return self.support_plane.update(t, meas.p_xy, meas.height, meas.R_WB, feet_B,
                                         stance & np.asarray(meas.contact, dtype=bool))

    def _engine_plan(self, meas, t, feet_B, feet_vel_W_B, foot_vel, dirs, moving, reflexes,
                     lag_ab, pods, thresholds, fallen) -> GaitPlan:
        """One tick of a gait other than the tripod (gait_engine)."""
        p = self.params
        dt = 0.0 if self.plan_time is None else t - self.plan_time
        self.plan_time = t
        step_height = p.step_height
        capture = self._capture_offset(meas) if p.capture_gain > 0 else (0.0, 0.0)
        e = self.engine
        stance, share, landing, p_des, rate = e.step(
            p, t, dt, feet_B, meas.contact, feet_vel_W_B, foot_vel, dirs, moving, step_height,
            capture, reflexes, self.path_B, self.path_rate, self.path_accel)
        height, roll, pitch = self._body_pose(t, meas, feet_B, stance)
        self._still = bool(stance.all() and not moving and e.all_down())
        return GaitPlan(
            time=t, walk_state=WalkState.DOUBLE_SUPPORT, stance=stance, share_a=math.nan,
            v_xy=(float(self.v_xy[0] + self._shift_rate[0]),
                  float(self.v_xy[1] + self._shift_rate[1])),
            yaw_rate=float(self.yaw_rate + self.poser.yaw_rate),
            height=height, roll=roll, pitch=pitch, p_des_B=p_des, pods_B=pods,
            lag=(float(lag_ab[0]), float(lag_ab[1])), thresholds=thresholds,
            cycles=self.machine.cycles + e.touchdowns // 3,
            timeouts=self.machine.timeouts + e.timeouts, landing=landing,
            step_height=step_height, fallen=fallen, share=share,
            swing_phase=e.progress.copy(), gait=e.gait.name,
            posture=Posture.STANDING if self._still else Posture.WALKING,
            in_service=self._plan_in_service, target_rate_B=rate,
            **self._swing_shares())
