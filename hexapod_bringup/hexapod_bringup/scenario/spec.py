"""Scenario files (config/scenarios/*.yaml): format, validation and the command timeline.

Format (every key documented; unknown keys are errors)::

    name: fig6_2_straight_steps        # identifier (default: the file name); letters,
                                       #   digits, _ - . (it names the results folder)
    description: Thesis Fig. 6-2 ...   # free text
    duration: 12.0                     # [s] > 0, simulated time
    settle_time: 1.5                   # [s] >= 0, < duration: errors are measured from
                                       #   this long after the start of each segment
    expect: {...}                      # optional: the thesis' reported values (report)
    robot: octopod                     # optional: a robot shipped (hexapod, octopod,
                                       #   round_hexapod) or a robot description file
                                       #   (relative to this file's folder); default:
                                       #   the thesis hexapod
    profile: thesis                    # optional: the gait planner starts from this
                                       #   profile (config/profiles/<name>.yaml), which
                                       #   its planner: section then overrides; without
                                       #   one, from the defaults (the robust walk)
    timeline:                          # segments, in time order; each holds from t
      - {t: 0.0, speed: 0.2, heading: 0.0, turn_rate: 0.0}
      - {t: 4.0, speed: 0.4}           # inputs not set keep following their last
                                       #   setting (a ramp or sine goes on)
      - {t: 8.0, speed: {ramp_to: 0.5, over: 1.0}}      # linear ramp, then hold
      - {t: 9.0, turn_rate: {sine: {amplitude: 0.4, frequency: 0.25}}}
      - {t: 10.0, pose: {height: -0.03, pitch: -0.15}}  # a body pose from t (the
                                       #   offsets height [m], roll, pitch, yaw [rad];
                                       #   unset ones 0), held until the next pose
      - {t: 11.0, posture: sit}        # stand or sit: the planner's stand / sit service
                                       #   at t (sit: once standing still)
      - {t: 12.0, leg_out: LM}         # a leg out of service (leg_in: back), from t
    simulator:                         # optional simulator parameters (SimConfig,
      pendulum: true                   #   config/simulator.yaml): the §6.1 pendulum,
      target_path: circle              #   a target object (none, static, circle, line),
      terrain_boxes: [[1, 0, 0, 0.1, 0.5, 0.01]]   # boxes (x, y, z, half_x, half_y, half_z)
      terrain: rough                   #   a course (hexapod_sim.terrain: step_up, stairs,
      terrain_height: 0.02             #   slope, rough, ...) and its terrain_* numbers
    planner: {accel_limit: 0.2}        # optional gait planner parameters (GaitParams,
                                       #   config/gait_planner.yaml)
    sensors:                           # optional sensor models (hexapod_sim.sensors; the
      imu: {latency: 0.002}            #   simulator node's imu.*, encoders.* and
      encoders: {enabled: true}        #   foot_switches.* parameters,
      foot_switches: {enabled: true}   #   config/simulator_sensors.yaml)
    options:
      balance: false                   # balance the pendulum (eq. 6.1, LQR gains)
      track: false                     # follow the target (turn rate and speed from it)
      estimator: false                 # the planner and controller run from the state
                                       #   estimator (IMU with hexapod_sim.sensors' default
                                       #   noise, encoders, foot switches), not the
                                       #   simulator's true body state
      pushes: []                       # [{t: 3.0, force: [0, 20, 0], duration: 0.1}]
                                       #   torque: [0, 0, 0] too; walk_state: 2 starts
                                       #   the push at the first tick from t whose plan
                                       #   is in that state (GaitCommand numbering 0-6:
                                       #   a chosen gait phase; in-process backend only)

Inputs: speed [m/s], heading [rad, body frame, CCW+], turn_rate [rad/s, CCW+]. A value
is a number (a :class:`Step`), ``{ramp_to: v, over: T}`` (a :class:`Ramp` from the value
at the segment start to v in T seconds, then held) or ``{sine: {amplitude, frequency,
offset, phase}}`` (a :class:`Sine`: offset + amplitude * sin(2 pi frequency (t -
t_segment) + phase); offset defaults to the value at the segment start). An input a
segment does not set keeps following its last setting. Segments and pushes start before
``duration``; speeds and turn rates stay within the planner's ``max_speed`` and
``max_turn_rate`` (no silent limiting); headings are radians within +-2 pi; a key may
appear once.

The ``simulator``, ``planner`` and ``sensors`` sections are read by the parameters' own
declarations (``hexapod_common.params.from_mapping``), the ones the nodes declare their
ROS parameters from: the same names, units, ranges and checks. Errors name the file, the
line and the key.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
import math
from pathlib import Path
import re
from typing import Any

import yaml

from hexapod_common import read_text
from hexapod_common.params import from_mapping
from hexapod_common.robot_config import ROBOTS, RobotConfig, load_robot_config
from hexapod_sim.sensors import EncoderParams, FootSwitchParams, ImuParams, RobotSensors
from hexapod_sim.simulator import SimConfig
from hexapod_vmc.core.body_pose import POSE_FIELDS, BodyPose
from hexapod_vmc.core.gait_planner import (
    PROFILES,
    GaitParams,
    GaitPlanner,
    envelope_speed_limit,
    profile_values,
)

INPUTS = ("speed", "heading", "turn_rate")
#: A segment's keys besides the inputs.
SEGMENT_KEYS = ("t", "gait", "pose", "posture", "leg_out", "leg_in")
#: A segment's ``posture``: the gait planner's stand and sit services.
POSTURE_REQUESTS = ("stand", "sit")
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")
_YAML12_FLOAT = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?")
TOP_KEYS = {"name", "description", "duration", "settle_time", "timeline", "options",
            "expect", "simulator", "planner", "sensors", "profile", "robot"}
#: The command envelope's parameters, which the thesis profile sets larger than the defaults.
ENVELOPE_KEYS = ("max_speed", "max_speed_sideways", "turn_speed_reduction", "max_turn_rate")
#: Said with an envelope error that the thesis profile's envelope would have passed.
OLD_FILE = ("; a file without a profile walks the defaults, whose envelope is smaller than "
            "the thesis profile's, which such a file walked before 2026-12-23: add "
            "'profile: thesis' to keep that walk (docs/scenarios.md)")
#: The sensors section's parts: (key, parameter class), as the simulator node's prefixes.
SENSOR_KEYS = {"imu": ImuParams, "encoders": EncoderParams, "foot_switches": FootSwitchParams}
OPTION_KEYS = {"balance", "track", "pushes", "estimator"}


class ScenarioError(ValueError):
    """A scenario file is malformed; the message names the file, line and key."""


@dataclass(frozen=True)
class Step:
    """The input jumps to ``value`` at the segment start and holds it."""

    value: float

    def at(self, start: float, dt: float) -> float:
        """Return the input ``dt`` [s] into its segment, from ``start`` at the segment start."""
        return self.value


@dataclass(frozen=True)
class Ramp:
    """Linear from the value at the segment start to ``to`` in ``over`` [s], then held."""

    to: float
    over: float

    def at(self, start: float, dt: float) -> float:
        frac = 1.0 if self.over <= 0 else min(1.0, max(0.0, dt / self.over))
        return start + (self.to - start) * frac


@dataclass(frozen=True)
class Sine:
    """A sine about an offset (the value at the segment start when None).

    offset + amplitude sin(2 pi frequency dt + phase); offset None: the value at the segment start.
    frequency [Hz], phase [rad].
    """

    amplitude: float
    frequency: float
    offset: float | None = None
    phase: float = 0.0

    def at(self, start: float, dt: float) -> float:
        off = start if self.offset is None else self.offset
        return off + self.amplitude * math.sin(2 * math.pi * self.frequency * dt + self.phase)


@dataclass(frozen=True)
class Segment:
    t: float
    values: dict          # input name -> Step | Ramp | Sine
    line: int = 0
    gait: str = ""        # the gait switched to at t ("": none; WalkCommand.gait)
    pose: BodyPose | None = None    # the body pose from t (None: the last one holds)
    posture: str = ""               # "stand" or "sit" at t (the planner's services)
    legs: tuple = ()                # ((leg name, in service), ...) at t


@dataclass(frozen=True)
class Push:
    """A push on the body: force [N] and torque [N*m] in the world frame for duration [s].

    It starts at t [s], or, with walk_state (0-6, GaitCommand.walk_state), at the first tick
    from t whose gait plan is in that state (a chosen gait phase).
    """

    t: float
    force: tuple
    torque: tuple
    duration: float
    walk_state: int | None = None


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    duration: float
    settle_time: float
    segments: tuple
    simulator: SimConfig = SimConfig()
    planner: GaitParams = GaitParams()
    imu: ImuParams = ImuParams()
    encoders: EncoderParams = EncoderParams()
    foot_switches: FootSwitchParams = FootSwitchParams()
    balance: bool = False
    track: bool = False
    estimator: bool = False
    pushes: tuple = ()
    expect: dict = field(default_factory=dict)
    path: str = ""
    profile: str = ""           # the planner's profile ("": the defaults)
    robot: str = ""             # a robot shipped or a description file ("": the hexapod)

    def robot_config(self) -> RobotConfig:
        """Return the robot the scenario walks (``robot``; the built-in hexapod)."""
        return load_robot_config(self.robot or None)

    def timeline(self) -> Timeline:
        return Timeline(self.segments)


class Timeline:
    """The three user inputs as functions of time, from the segments.

    Each input follows the last segment that set it: a ramp or a sine goes on through
    later segments that set other inputs only. A ramp starts from the input's value at
    the start of its segment; a sine's offset defaults to that value.
    """

    def __init__(self, segments: tuple) -> None:
        self.segments = segments
        # For each segment and input: (index of the segment whose spec is in force, the
        # value the input had when that segment started).
        self._active: list[dict] = []
        active = {k: (None, 0.0) for k in INPUTS}
        for i, seg in enumerate(segments):
            for k in seg.values:
                active[k] = (i, self._eval(active[k], k, seg.t))
            self._active.append(dict(active))
        # Per segment: the gait asked by then, and the command when it is constant there
        # (every input a step: computed once, at the first call).
        self._gaits = []
        self._poses: list[BodyPose] = []
        for seg in segments:
            self._gaits.append(seg.gait or (self._gaits[-1] if self._gaits else ""))
            self._poses.append(seg.pose if seg.pose is not None
                               else self._poses[-1] if self._poses else BodyPose())
        self._constant = [self.is_constant(i) for i in range(len(segments))]
        self._commands: dict[int, tuple[float, float, float]] = {}

    def _eval(self, spec: tuple, key: str, t: float) -> float:
        index, start = spec
        if index is None:
            return start
        return self._value(self.segments[index], key, start, t)

    @staticmethod
    def _value(seg: Segment, key: str, start: float, t: float) -> float:
        return seg.values[key].at(start, t - seg.t)

    def segment_index(self, t: float) -> int:
        i = 0
        for j, seg in enumerate(self.segments):
            if seg.t <= t + 1e-12:
                i = j
        return i

    def gait(self, t: float) -> str:
        """Return the gait the timeline asks for at time t [s] ("": none asked yet)."""
        return self._gaits[self.segment_index(t)] if self.segments else ""

    def pose(self, t: float) -> BodyPose:
        """Return the body pose the timeline asks for at time t [s] (BodyPose() before any)."""
        return self._poses[self.segment_index(t)] if self.segments else BodyPose()

    def command(self, t: float) -> tuple[float, float, float]:
        """(speed, heading, turn_rate) in force at time t [s]."""
        i = self.segment_index(t)
        if i in self._commands:
            return self._commands[i]
        command = tuple(self._eval(self._active[i][k], k, t) for k in INPUTS)
        if self._constant and self._constant[i]:
            self._commands[i] = command
        return command

    def is_constant(self, i: int) -> bool:
        """Tell whether the inputs stay constant during segment i (no ramp or sine in force)."""
        specs = [self.segments[idx].values[k] for k, (idx, _) in self._active[i].items()
                 if idx is not None]
        return all(isinstance(v, Step) for v in specs)


# Parsing with line numbers ---------------------------------------------------------------
def _err(path: str, node, key: str, msg: str, cls: type = ScenarioError) -> ValueError:
    """Return ``cls`` (a ScenarioError, or scenario/sweep.py's SweepError) naming the line."""
    line = node.start_mark.line + 1 if node is not None else 0
    return cls(f"{path}:{line}: '{key}': {msg}")


def _mapping(path: str, node, key: str, cls: type = ScenarioError) -> dict:
    if not isinstance(node, yaml.MappingNode):
        raise _err(path, node, key, "must be a mapping", cls)
    out = {}
    for k, v in node.value:
        if not isinstance(k, yaml.ScalarNode):
            raise _err(path, k, key, "keys must be plain names", cls)
        if k.value in out:
            raise _err(path, k, f"{key}.{k.value}" if key != "<top>" else k.value,
                       f"appears twice (first on line {out[k.value][0].start_mark.line + 1})",
                       cls)
        out[k.value] = (k, v)
    return out


def _scalar(path: str, node, key: str):
    if not isinstance(node, yaml.ScalarNode):
        raise _err(path, node, key, "must be a single value")
    value = yaml.safe_load(yaml.serialize(node))
    if isinstance(value, str) and node.style is None and _YAML12_FLOAT.fullmatch(value):
        return float(value)             # YAML 1.1 reads 1.0e12 (no exponent sign) as text
    return value


def _number(path: str, node, key: str, lo: float | None = None, hi: float | None = None,
            strict_lo: bool = False) -> float:
    value = _scalar(path, node, key)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _err(path, node, key, f"must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise _err(path, node, key, f"must be finite, got {value!r}")
    if lo is not None and (value < lo or (strict_lo and value <= lo)):
        op = ">" if strict_lo else ">="
        raise _err(path, node, key, f"must be {op} {lo}, got {value!r}")
    if hi is not None and value > hi:
        raise _err(path, node, key, f"must be <= {hi}, got {value!r}")
    return value


def _walk_state(path, node, key) -> int:
    v = _number(path, node, key, lo=0.0, hi=6.0)
    if v != int(v):
        raise _err(path, node, key, f"{v} is not a walk state number (0-6, "
                   "GaitCommand.walk_state)")
    return int(v)


def _bool(path, node, key) -> bool:
    value = _scalar(path, node, key)
    if not isinstance(value, bool):
        raise _err(path, node, key, f"must be true or false, got {value!r}")
    return value


def _vector(path, node, key, n: int) -> tuple:
    if not isinstance(node, yaml.SequenceNode) or len(node.value) != n:
        raise _err(path, node, key, f"must be a list of {n} numbers")
    return tuple(_number(path, v, key) for v in node.value)


def _input_value(path: str, node, key: str):
    if isinstance(node, yaml.ScalarNode):
        return Step(_number(path, node, key))
    m = _mapping(path, node, key)
    if set(m) == {"ramp_to", "over"}:
        return Ramp(_number(path, m["ramp_to"][1], f"{key}.ramp_to"),
                    _number(path, m["over"][1], f"{key}.over", lo=0.0))
    if set(m) == {"sine"}:
        s = _mapping(path, m["sine"][1], f"{key}.sine")
        unknown = set(s) - {"amplitude", "frequency", "offset", "phase"}
        if unknown:
            k = sorted(unknown)[0]
            raise _err(path, s[k][0], f"{key}.sine.{k}", "unknown key; known: amplitude, "
                       "frequency, offset, phase")
        for req in ("amplitude", "frequency"):
            if req not in s:
                raise _err(path, m["sine"][1], f"{key}.sine", f"needs '{req}'")
        return Sine(_number(path, s["amplitude"][1], f"{key}.sine.amplitude"),
                    _number(path, s["frequency"][1], f"{key}.sine.frequency", lo=0.0),
                    _number(path, s["offset"][1], f"{key}.sine.offset") if "offset" in s
                    else None,
                    _number(path, s["phase"][1], f"{key}.sine.phase") if "phase" in s else 0.0)
    k = sorted(m)[0] if m else key
    raise _err(path, node, key, f"must be a number, {{ramp_to, over}} or {{sine: ...}}; "
               f"got keys {sorted(m)}" if m else "is empty")


def load_scenario(path: str | Path, text: str | None = None) -> Scenario:
    """Parse and validate a scenario file; raises ScenarioError naming file, line and key.

    ``text``: the file's content, when it is not read from ``path`` (a sweep's case, made
    in memory: ``path`` then only names it, and a relative ``robot`` file is found from its
    folder).
    """
    path = str(path)
    try:
        root = yaml.compose(read_text(path) if text is None else text)
    except ValueError as err:           # read_text: unreadable, not UTF-8
        raise ScenarioError(str(err)) from None
    except yaml.YAMLError as err:
        raise ScenarioError(f"{path}: not valid YAML: {err}") from None
    if root is None:
        raise ScenarioError(f"{path}:1: the file is empty")
    top = _mapping(path, root, "<top>")
    for k, (knode, _) in top.items():
        if k not in TOP_KEYS:
            raise _err(path, knode, k, f"unknown key; known: {sorted(TOP_KEYS)}")
    robot_name, robot = "", RobotConfig()
    if "robot" in top:
        robot_name = str(_scalar(path, top["robot"][1], "robot"))
        if robot_name not in ROBOTS:        # a file, relative to the scenario's folder
            file = (Path(path).resolve().parent / robot_name).resolve()
            if not file.is_file():
                raise _err(path, top["robot"][1], "robot",
                           f"{robot_name!r} is no robot shipped (known: {', '.join(ROBOTS)}) "
                           f"and no file ({file})")
            robot_name = str(file)
        try:
            robot = load_robot_config(robot_name)
        except (OSError, ValueError) as err:
            raise _err(path, top["robot"][1], "robot", str(err)) from None
    for req in ("duration", "timeline"):
        if req not in top:
            raise _err(path, root, req, "is required")
    duration = _number(path, top["duration"][1], "duration", lo=0.0, strict_lo=True)
    settle = (_number(path, top["settle_time"][1], "settle_time", lo=0.0)
              if "settle_time" in top else 1.0)
    if settle >= duration:
        node = top["settle_time"][1] if "settle_time" in top else top["duration"][1]
        raise _err(path, node, "settle_time", f"{settle} s leaves nothing to measure in a "
                   f"duration of {duration} s")
    name = str(_scalar(path, top["name"][1], "name")) if "name" in top else Path(path).stem
    if not _NAME.fullmatch(name):
        raise _err(path, top["name"][1] if "name" in top else root, "name",
                   f"{name!r} must be letters, digits, '_', '-' or '.' (it names the results "
                   "folder)")
    desc = str(_scalar(path, top["description"][1], "description")) if "description" in top else ""
    tl_node = top["timeline"][1]
    if not isinstance(tl_node, yaml.SequenceNode) or not tl_node.value:
        raise _err(path, tl_node, "timeline", "must be a non-empty list of segments")
    segments = []
    gaits = []              # (key, node, gait name): checked with the planner
    steps = []              # (key, input, node, commanded values): checked with the planner
    last_t = -math.inf
    for i, seg_node in enumerate(tl_node.value):
        key = f"timeline[{i}]"
        m = _mapping(path, seg_node, key)
        for k, (knode, _) in m.items():
            if k not in SEGMENT_KEYS and k not in INPUTS:
                raise _err(path, knode, f"{key}.{k}", f"unknown key; known: t, "
                           f"{', '.join(INPUTS)}, {', '.join(SEGMENT_KEYS[1:])}")
        if "t" not in m:
            raise _err(path, seg_node, f"{key}.t", "is required")
        t = _number(path, m["t"][1], f"{key}.t", lo=0.0)
        if t <= last_t:
            raise _err(path, m["t"][1], f"{key}.t", f"must be later than the previous segment "
                       f"({last_t})")
        if i == 0 and t != 0.0:
            raise _err(path, m["t"][1], f"{key}.t", "the first segment must start at 0")
        last_t = t
        values = {k: _input_value(path, m[k][1], f"{key}.{k}") for k in INPUTS if k in m}
        if t >= duration:
            raise _err(path, m["t"][1], f"{key}.t", f"{t} s is not before the end of the "
                       f"scenario (duration {duration} s)")
        for k, v in values.items():
            node = m[k][1]
            targets = [v.value] if isinstance(v, Step) else [v.to] if isinstance(v, Ramp) else []
            if k == "speed" and any(x < 0 for x in targets):
                raise _err(path, node, f"{key}.speed", "must be >= 0 (use heading)")
            if k == "heading" and any(abs(x) > 2 * math.pi for x in targets):
                raise _err(path, node, f"{key}.heading", f"{targets[0]} is beyond +-2 pi: "
                           "headings are in radians")
            steps.append((key, k, node, targets))
        gait = str(_scalar(path, m["gait"][1], f"{key}.gait")) if "gait" in m else ""
        if "gait" in m:
            gaits.append((key, m["gait"][1], gait))
        pose = None
        if "pose" in m:
            pm = _mapping(path, m["pose"][1], f"{key}.pose")
            for k, (knode, _) in pm.items():
                if k not in POSE_FIELDS:
                    raise _err(path, knode, f"{key}.pose.{k}",
                               f"unknown key; known: {', '.join(POSE_FIELDS)}")
            pose = BodyPose(*(_number(path, pm[k][1], f"{key}.pose.{k}") if k in pm else 0.0
                              for k in POSE_FIELDS))
        posture = ""
        if "posture" in m:
            posture = str(_scalar(path, m["posture"][1], f"{key}.posture"))
            if posture not in POSTURE_REQUESTS:
                raise _err(path, m["posture"][1], f"{key}.posture",
                           f"{posture!r} is not one of {', '.join(POSTURE_REQUESTS)}")
        legs = tuple((str(_scalar(path, m[k][1], f"{key}.{k}")), k == "leg_in")
                     for k in ("leg_out", "leg_in") if k in m)
        for (leg, _), k in zip(legs, [k for k in ("leg_out", "leg_in") if k in m]):
            if leg not in robot.leg_names:
                raise _err(path, m[k][1], f"{key}.{k}", f"no leg {leg!r}; the legs are "
                           + ", ".join(robot.leg_names))
        segments.append(Segment(t, values, seg_node.start_mark.line + 1, gait, pose, posture,
                                legs))
    opts: dict[str, Any] = {}
    if "options" in top:
        om = _mapping(path, top["options"][1], "options")
        for k, (knode, vnode) in om.items():
            key = f"options.{k}"
            if k not in OPTION_KEYS:
                raise _err(path, knode, key, f"unknown key; known: {sorted(OPTION_KEYS)}")
            if k in ("balance", "track", "estimator"):
                opts[k] = _bool(path, vnode, key)
            elif k == "pushes":
                if not isinstance(vnode, yaml.SequenceNode):
                    raise _err(path, vnode, key, "must be a list of pushes")
                pushes = []
                for j, pn in enumerate(vnode.value):
                    pk = f"{key}[{j}]"
                    pm = _mapping(path, pn, pk)
                    unknown = set(pm) - {"t", "force", "torque", "duration", "walk_state"}
                    if unknown:
                        u = sorted(unknown)[0]
                        raise _err(path, pm[u][0], f"{pk}.{u}", "unknown key; known: t, force, "
                                   "torque, duration, walk_state")
                    for req in ("t", "force", "duration"):
                        if req not in pm:
                            raise _err(path, pn, f"{pk}.{req}", "is required")
                    pushes.append(Push(
                        _number(path, pm["t"][1], f"{pk}.t", lo=0.0),
                        _vector(path, pm["force"][1], f"{pk}.force", 3),
                        _vector(path, pm["torque"][1], f"{pk}.torque", 3) if "torque" in pm
                        else (0.0, 0.0, 0.0),
                        _number(path, pm["duration"][1], f"{pk}.duration", lo=0.0,
                                strict_lo=True),
                        _walk_state(path, pm["walk_state"][1], f"{pk}.walk_state")
                        if "walk_state" in pm else None))
                opts[k] = tuple(pushes)
    profile = ""
    planner_base: dict = {}
    if "profile" in top:
        profile = str(_scalar(path, top["profile"][1], "profile"))
        if profile not in PROFILES:
            raise _err(path, top["profile"][1], "profile",
                       f"{profile!r} is no profile; known: {', '.join(PROFILES)}")
        planner_base = profile_values(profile)
    sections = {"simulator": _parameters(path, top, "simulator", SimConfig),
                "planner": _parameters(path, top, "planner", GaitParams, base=planner_base)}
    sensors = _mapping(path, top["sensors"][1], "sensors") if "sensors" in top else {}
    for k, (knode, _) in sensors.items():
        if k not in SENSOR_KEYS:
            raise _err(path, knode, f"sensors.{k}", f"unknown key; known: {sorted(SENSOR_KEYS)}")
    for k, cls in SENSOR_KEYS.items():
        sections[k] = _parameters(path, sensors, k, cls, where=f"sensors.{k}")
    try:        # rates and latencies against the control period, as the simulator node
        RobotSensors(sections["simulator"].control_period, sections["imu"],
                     sections["encoders"], sections["foot_switches"])
    except ValueError as err:
        raise _err(path, top["sensors"][1], "sensors", str(err)) from None
    limits = {"speed": sections["planner"].max_speed,
              "turn_rate": sections["planner"].max_turn_rate}
    for key, k, node, targets in steps:
        if k in limits and any(abs(x) > limits[k] for x in targets):
            def fits(thesis, k=k, targets=targets):
                return all(abs(x) <= getattr(thesis, f"max_{k}") for x in targets)
            hint = _old_file_hint(profile, sections["planner"], fits)
            raise _err(path, node, f"{key}.{k}", f"{targets[0]} is beyond the planner's limit "
                       f"{limits[k]} (planner.max_{'speed' if k == 'speed' else 'turn_rate'}); "
                       "the metrics would compare against the limited value" + hint)
    planner = GaitPlanner(robot, sections["planner"])
    for key, node, gait in gaits:
        try:
            planner.gait(gait)
        except ValueError as err:
            raise _err(path, node, f"{key}.gait", str(err)) from None
    for j, push in enumerate(opts.get("pushes", ())):
        if push.t >= duration:
            raise _err(path, top["options"][1], f"options.pushes[{j}].t",
                       f"{push.t} s is not before the end of the scenario ({duration} s)")
    if opts.get("balance") and not sections["simulator"].pendulum:
        raise _err(path, top["options"][1], "options.balance",
                   "needs the pendulum: set simulator.pendulum: true")
    expect = {}
    if "expect" in top:
        em = _mapping(path, top["expect"][1], "expect")
        expect = {k: _scalar(path, v, f"expect.{k}") for k, (_, v) in em.items()}
    scenario = Scenario(name=name, description=desc, duration=duration, settle_time=settle,
                        segments=tuple(segments), expect=expect, path=path, profile=profile,
                        robot=robot_name, **sections, **opts)
    _check_envelope(path, scenario, tl_node)
    return scenario


def _check_envelope(path: str, scenario: Scenario, tl_node) -> None:
    """Refuse a timeline whose commands leave the planner's command envelope (sampled 10 ms).

    The planner would limit them, and the metrics would compare against the limited value.
    """
    timeline = scenario.timeline()
    planner = GaitPlanner(scenario.robot_config(), scenario.planner)
    for k in range(int(scenario.duration / 0.01) + 1):
        t = min(k * 0.01, scenario.duration)
        speed, heading, turn = timeline.command(t)
        gait = timeline.gait(t) or scenario.planner.gait
        limit = envelope_speed_limit(scenario.planner, heading, turn)
        gait_limit, gait_turn = planner.gait_limits(heading, turn, (gait,))
        if abs(turn) > gait_turn + 1e-9:
            i = max(j for j, seg in enumerate(scenario.segments) if seg.t <= t + 1e-12)
            raise _err(path, tl_node.value[i], f"timeline[{i}]",
                       f"turn rate {turn:.3f} rad/s at t = {t:.2f} s is beyond gait {gait}'s "
                       f"limit {gait_turn:.3f} rad/s (no foot faster than its top speed, 2 "
                       "max_step (1 - duty) / (duty swing_time))")
        if speed > min(limit, gait_limit) + 1e-9:
            i = max(j for j, seg in enumerate(scenario.segments) if seg.t <= t + 1e-12)
            hint = "" if speed > gait_limit + 1e-9 else _old_file_hint(
                scenario.profile, scenario.planner, lambda thesis: (
                    speed <= envelope_speed_limit(thesis, heading, turn) + 1e-9))
            limit = min(limit, gait_limit)
            raise _err(path, tl_node.value[i], f"timeline[{i}]",
                       f"speed {speed:.3f} m/s at t = {t:.2f} s (heading {heading:.3f} rad, "
                       f"turn rate {turn:.3f} rad/s) is beyond the planner's command envelope "
                       f"there, {limit:.3f} m/s (planner.max_speed, max_speed_sideways, "
                       f"turn_speed_reduction; gait {gait}: no foot faster than its top "
                       "speed, 2 max_step (1 - duty) / (duty swing_time)); the metrics would "
                       "compare against the limited value" + hint)


def _old_file_hint(profile: str, planner: GaitParams, fits) -> str:
    """OLD_FILE when a file without a profile asks for what the thesis envelope allows.

    ``fits(thesis)``: whether the refused command is within the envelope of ``planner``
    with the thesis profile's envelope parameters. Read only when a command is refused.
    """
    if profile:
        return ""
    thesis = dataclasses.replace(planner, **{
        k: v for k, v in profile_values("thesis").items() if k in ENVELOPE_KEYS})
    return OLD_FILE if fits(thesis) else ""


def _parameters(path: str, top: dict, name: str, cls, where: str | None = None,
                base: dict | None = None):
    """Read the ``name`` section as a ``cls`` (SimConfig, GaitParams, a sensor's).

    The ``name`` section of the mapping ``top`` as a ``cls``, through the parameters'
    declarations, over ``base`` (a profile's values; the declared defaults under both).
    ``where``: the section's full key for errors (default ``name``).
    """
    if name not in top:
        return from_mapping(cls, base, where=f"profile: {where or name}.") if base else cls()
    where = where or name
    node = top[name][1]
    values = {**(base or {}), **{k: yaml.safe_load(yaml.serialize(v))
                                 for k, (_, v) in _mapping(path, node, where).items()}}
    try:
        return from_mapping(cls, values, where=f"{where}.")
    except (TypeError, ValueError) as err:
        raise _err(path, node, where, str(err)) from None
