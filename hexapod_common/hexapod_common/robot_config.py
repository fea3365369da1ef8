"""The robot description shared by the controller, the planner and the simulator check.

Thesis §5.1 / Fig. 4-1 give: total mass about 3.8 kg, body a teardrop ellipsoid 45.0 cm
long and 8.0 cm wide, six legs of two 10.0 cm links and 0.07 kg each, a gimbal hip (one
joint about z, one about x) and a knee pin about x, nominal body height 15.0 cm.
The thesis gives no hip positions, joint limits or torque limits: the values chosen here
are documented in config/robot.yaml and the README.

Joint structure (the structure of thesis eq. 4.6): per leg the chain is
``hip_z`` (proximal; axis = body z) -> ``hip_x`` (axis = body x yawed by hip_z) ->
``knee`` (parallel to hip_x). Right legs are the mirror image of left legs, with mirrored
axes, so a positive angle means the same motion on both sides: +hip_z swings the foot
backward, +hip_x lifts the thigh, +knee lifts the shank relative to the thigh.

Frames: body frame {B} at the body centre, x forward, y left, z up (REP 103).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .params import from_mapping, param, validate

JOINT_TYPES = ("hip_z", "hip_x", "knee")


@dataclass(frozen=True)
class RobotConfig:
    """Geometry, masses and limits of the hexapod. Lengths [m], masses [kg], angles [rad]."""

    leg_names: tuple = param(("LF", "LM", "LR", "RF", "RM", "RR"), "-",
                             doc="leg names; joint order is leg by leg in this order")
    hip_positions: tuple = param(
        ((0.16, 0.04, 0.0), (0.0, 0.04, 0.0), (-0.16, 0.04, 0.0),
         (0.16, -0.04, 0.0), (0.0, -0.04, 0.0), (-0.16, -0.04, 0.0)), "m", -1.0, 1.0,
        doc="hip positions p_BH (Px, Py, 0) in the body frame, one per leg")
    sides: tuple = param((1, 1, 1, -1, -1, -1), "-", -1, 1,
                         doc="+1 for a left leg, -1 for a right (mirrored) leg")
    hip_yaws: tuple = param((), "rad", -3.2, 3.2,
                            doc="each leg's mount yaw about the vertical through its hip: "
                                "at zero joint angles a leg points along +y (left) or -y "
                                "(right) turned by this (hips on a circle, legs radiating); "
                                "empty: 0 for every leg (the thesis robot)")
    thigh_length: float = param(0.10, "m", 0.01, 1.0, doc="hip-to-knee link length L")
    shank_length: float = param(0.10, "m", 0.01, 1.0, doc="knee-to-foot link length L")
    nominal_height: float = param(0.15, "m", 0.02, 1.0,
                                  doc="nominal body height above the ground (thesis: 15.0 cm)")
    nominal_foot_positions: tuple = param(
        ((0.19, 0.125, -0.15), (0.0, 0.125, -0.15), (-0.19, 0.125, -0.15),
         (0.19, -0.125, -0.15), (0.0, -0.125, -0.15), (-0.19, -0.125, -0.15)), "m", -1.0, 1.0,
        doc="nominal stance foot positions p_BF in the body frame")
    body_mass: float = param(3.38, "kg", 0.01, 100.0,
                             doc="body mass (total 3.8 kg minus six 0.07 kg legs)")
    leg_mass: float = param(0.07, "kg", 0.0, 10.0,
                            doc="mass of one leg: its two links and, the rest, its hip (a "
                                "point mass at the hip joint)")
    thigh_mass: float = param(0.0344, "kg", 0.0, 10.0,
                              doc="mass of a thigh link (a uniform rod, hip to knee; the "
                                  "swing controller's leg inertia)")
    shank_mass: float = param(0.0351, "kg", 0.0, 10.0,
                              doc="mass of a shank link with its foot (a uniform rod, knee to "
                                  "foot; the swing controller's leg inertia)")
    joint_armature: float = param(0.0003, "kg*m^2", 0.0, 1.0,
                                  doc="rotor inertia reflected to each joint (the swing "
                                      "controller's leg inertia)")
    body_length: float = param(0.45, "m", 0.01, 2.0, doc="body ellipsoid length (45.0 cm)")
    body_width: float = param(0.08, "m", 0.01, 1.0, doc="body ellipsoid width (8.0 cm)")
    body_height: float = param(0.06, "m", 0.01, 1.0, doc="body ellipsoid height (chosen)")
    hip_z_limits: tuple = param((-1.0, 1.0), "rad", -3.2, 3.2, doc="hip_z joint range")
    hip_x_limits: tuple = param((-1.5, 1.2), "rad", -3.2, 3.2, doc="hip_x joint range")
    knee_limits: tuple = param((-2.7, 0.0), "rad", -3.2, 3.2, doc="knee joint range")
    torque_limit: float = param(6.0, "N*m", 0.0, 100.0, doc="actuator torque limit per joint")
    joint_damping: float = param(0.005, "N*m*s/rad", 0.0, 10.0,
                                 doc="viscous damping of each joint (the gear train's)")
    link_radius: float = param(0.006, "m", 0.001, 0.2,
                               doc="radius of the capsule of each link (thigh, shank)")
    foot_radius: float = param(0.005, "m", 0.001, 0.1,
                               doc="radius of each (point) foot's sphere: the feet's centres "
                                   "stand this far above the ground")
    tripod_a: tuple = param(("LF", "RM", "LR"), "-",
                            doc="the first of the two leg groups that alternate (the thesis' "
                                "tripod A: front-left, middle-right, rear-left)")
    tripod_b: tuple = param(("RF", "LM", "RR"), "-",
                            doc="the other leg group (the thesis' tripod B: the other three "
                                "legs)")

    def __post_init__(self) -> None:
        validate(self)
        m = len(self.leg_names)
        for name in ("hip_positions", "sides", "nominal_foot_positions", "hip_yaws"):
            value = getattr(self, name)
            if name == "hip_yaws" and not value:
                continue
            if len(value) != m:
                raise ValueError(f"parameter '{name}' has {len(value)} entries, "
                                 f"expected one per leg ({m})")
        for name in ("hip_positions", "nominal_foot_positions"):
            for i, v in enumerate(getattr(self, name)):
                if len(v) != 3:
                    raise ValueError(f"parameter '{name}[{i}]' = {v!r} must have 3 entries")
        for i, s in enumerate(self.sides):
            if s not in (1, -1):
                raise ValueError(f"parameter 'sides[{i}]' = {s!r} must be +1 or -1")
        for name in ("hip_z_limits", "hip_x_limits", "knee_limits"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ValueError(f"parameter '{name}' = {(lo, hi)!r} needs lower < upper")
        for name in ("tripod_a", "tripod_b"):
            unknown = [leg for leg in getattr(self, name) if leg not in self.leg_names]
            if unknown:
                raise ValueError(f"parameter '{name}' names unknown legs {unknown}")
        if sorted(self.tripod_a + self.tripod_b) != sorted(self.leg_names):
            raise ValueError(f"parameters 'tripod_a' and 'tripod_b' must split the {m} legs "
                             f"{list(self.leg_names)} between them, each leg once")
        for name in ("thigh_mass", "shank_mass", "torque_limit"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"parameter '{name}' = {getattr(self, name)!r} must be > 0")
        if not self.thigh_mass + self.shank_mass < self.leg_mass:
            raise ValueError(f"parameters 'thigh_mass' + 'shank_mass' = "
                             f"{self.thigh_mass + self.shank_mass!r} kg must be below "
                             f"'leg_mass' = {self.leg_mass!r} kg (the rest is the hip's)")
        self._check_geometry()

    def _check_geometry(self) -> None:
        """Raise ValueError naming the field when the legs cannot stand as described.

        Each hip lies on the body (inside its bounding box, a millimetre's slack); each
        nominal foot is within the leg's reach and its joint angles (the knee-down branch)
        inside the joint ranges.
        """
        from .kinematics import LegKinematics, UnreachableError

        half = (0.5 * self.body_length, 0.5 * self.body_width, 0.5 * self.body_height)
        for i, hip in enumerate(self.hip_positions):
            if any(abs(c) > h + 1e-3 for c, h in zip(hip, half)):
                raise ValueError(
                    f"parameter 'hip_positions[{i}]' = {list(hip)!r} (leg "
                    f"{self.leg_names[i]}) lies outside the body: its half extents "
                    f"(body_length, body_width, body_height over 2) are {list(half)!r} m")
        feet = np.array(self.nominal_foot_positions, dtype=float)
        try:
            angles = LegKinematics.from_config(self).inverse(feet)
        except UnreachableError as err:
            i = err.leg
            raise ValueError(
                f"parameter 'nominal_foot_positions[{i}]' = {feet[i].tolist()!r} (leg "
                f"{self.leg_names[i]}) is out of the leg's reach (thigh_length, "
                f"shank_length): {err}") from None
        for i, q in enumerate(angles):
            for angle, joint in zip(q, JOINT_TYPES):
                lo, hi = getattr(self, f"{joint}_limits")
                if not lo - 1e-9 <= angle <= hi + 1e-9:
                    raise ValueError(
                        f"parameter '{joint}_limits' = {(lo, hi)!r} cannot reach "
                        f"'nominal_foot_positions[{i}]' = {feet[i].tolist()!r} (leg "
                        f"{self.leg_names[i]}): it needs {joint} = {angle:.4f} rad")

    # Derived quantities -------------------------------------------------------------
    @property
    def num_legs(self) -> int:
        return len(self.leg_names)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Fixed joint order: leg by leg (leg_names order), each hip_z, hip_x, knee."""
        return tuple(f"{leg}_{j}" for leg in self.leg_names for j in JOINT_TYPES)

    @property
    def total_mass(self) -> float:
        return self.body_mass + self.num_legs * self.leg_mass

    def leg_index(self, name: str) -> int:
        try:
            return self.leg_names.index(name)
        except ValueError:
            raise ValueError(f"unknown leg {name!r}; legs are {self.leg_names}") from None

    @property
    def leg_yaws(self) -> tuple[float, ...]:
        """Each leg's mount yaw [rad] (hip_yaws; 0 for every leg when it is empty)."""
        return tuple(float(v) for v in self.hip_yaws) or (0.0,) * self.num_legs

    @property
    def thesis_tripods(self) -> bool:
        """Whether tripod_a and tripod_b are the thesis' tripods (eq. 4.13's distribution).

        Six legs in two groups of three, each with one leg alone on its side. Other robots
        alternate their two leg groups too, but spread the wrench by the general
        distribution (core/admissible_distribution.py).
        """
        if self.num_legs != 6 or len(self.tripod_a) != 3 or len(self.tripod_b) != 3:
            return False
        for legs in (self.tripod_a, self.tripod_b):
            sides = [self.sides[self.leg_index(leg)] for leg in legs]
            if sorted(sides.count(s) for s in (1, -1)) != [1, 2]:
                return False
        return True

    def tripod_indices(self, which: str) -> tuple[int, ...]:
        legs = {"A": self.tripod_a, "B": self.tripod_b}[which]
        return tuple(self.leg_index(leg) for leg in legs)

    def joint_limits(self) -> np.ndarray:
        """(num_legs * 3, 2) lower / upper joint limits [rad] in joint order."""
        per_leg = np.array([self.hip_z_limits, self.hip_x_limits, self.knee_limits])
        return np.tile(per_leg, (self.num_legs, 1))


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping.

    Raises:
        ValueError: naming the file, when it is missing, unreadable or not a YAML mapping.
    """
    import yaml

    from . import read_text

    try:
        data = yaml.safe_load(read_text(path)) or {}
    except yaml.YAMLError as err:
        raise ValueError(f"{path}: not valid YAML: {err}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: top level must be a mapping, got {type(data).__name__}")
    return data


#: The robots shipped, by name: the description file each is (config/robots/, installed
#: with hexapod_common; "hexapod", the thesis robot, is the built-in one, config/robot.yaml).
ROBOTS = ("hexapod", "octopod", "round_hexapod")


def robot_file(name: str) -> Path | None:
    """Return the description file of shipped robot ``name`` (None: the built-in one).

    Raises:
        ValueError: naming the robots shipped, when ``name`` is none of them.
    """
    if name not in ROBOTS:
        raise ValueError(f"{name!r} is no robot shipped; known: {', '.join(ROBOTS)} (or a "
                         "robot description file's path)")
    if name == "hexapod":
        return None
    from . import config_file

    return config_file("hexapod_common", f"robots/{name}.yaml")


def load_robot_config(path: str | Path | None = None) -> RobotConfig:
    """Return the RobotConfig of ``path`` (key ``robot``), or the defaults when None.

    ``path`` may also name a robot shipped (ROBOTS: "hexapod", "octopod", "round_hexapod").
    """
    if path is None or str(path) == "hexapod":
        return RobotConfig()
    if str(path) in ROBOTS:
        path = robot_file(str(path))
    elif not Path(path).exists() and "/" not in str(path) and Path(path).suffix == "":
        robot_file(str(path))           # a name, and none shipped: raises, naming them
    data = load_yaml(path)
    if set(data) != {"robot"}:
        raise ValueError(f"{path}: the top level must hold the one key 'robot', got "
                         f"{sorted(data)}")
    try:
        return from_mapping(RobotConfig, data["robot"])
    except (TypeError, ValueError) as err:
        raise ValueError(f"{path}: robot: {err}") from None
