"""Building the MuJoCo model, adding the optional parts, and checking it against the config.

The robot's model is generated from the robot description (hexapod_sim.robot_model), or
read from the simulator's ``model_path`` (a model of one's own). Optional parts are added here
with MuJoCo's model-editing API (``mujoco.MjSpec``) from the simulator configuration,
never by editing the XML: the pendulum of thesis §6.1, a target object moved along a
path (mocap body), terrain boxes and a terrain course (hexapod_sim.terrain).
:func:`check_model` compares the compiled model with the kinematics config (joint names and
order, counts, link lengths, hip positions, axes, mass) and raises ``ModelMismatchError``
naming every mismatch.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np

from hexapod_common.robot_config import JOINT_TYPES, RobotConfig

from .robot_model import robot_spec
from .terrain import add_terrain

BASE_BODY = "base_link"


class ModelMismatchError(ValueError):
    """The MuJoCo model does not match the kinematics configuration."""


def build_model(config, model_path: str | Path | None = None,
                robot: RobotConfig | None = None) -> mujoco.MjModel:
    """Compile the robot with the optional parts selected in ``config`` (a SimConfig).

    The robot is ``model_path``'s MJCF when given, else generated from ``robot`` (the
    built-in description when None).
    """
    if model_path:
        path = Path(model_path)
        if not path.is_file():
            raise FileNotFoundError(f"model_path '{path}' does not exist")
        spec = mujoco.MjSpec.from_file(str(path))
    else:
        path = "the robot description"
        spec = robot_spec(robot or RobotConfig())
    spec.option.timestep = config.timestep
    friction = [config.friction, 0.005, 0.0001]
    for geom in spec.geoms:
        # Feet and ground both: MuJoCo takes the foot's (priority 1) or, between geoms
        # of equal priority, the larger of the two coefficients.
        if geom.name == "floor" or geom.name.endswith("_foot"):
            geom.friction = friction
    base = spec.body(BASE_BODY)
    if base is None:
        raise ModelMismatchError(f"model '{path}' has no body named '{BASE_BODY}'")
    if config.pendulum:
        _add_pendulum(spec, base, config)
    if config.target_path != "none":
        target = spec.worldbody.add_body(name="target", mocap=True,
                                         pos=[*config.target_center, config.target_height])
        target.add_geom(name="target", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.03, 0, 0],
                        rgba=[0.1, 0.6, 0.9, 0.8], contype=0, conaffinity=0)
    for i, (x, y, z, hx, hy, hz) in enumerate(config.terrain_boxes):
        spec.worldbody.add_geom(name=f"terrain_{i}", type=mujoco.mjtGeom.mjGEOM_BOX,
                                pos=[x, y, z], size=[hx, hy, hz], contype=1, conaffinity=1,
                                friction=friction, rgba=[0.5, 0.45, 0.4, 1])
    add_terrain(spec, config, friction)
    return spec.compile()


def _add_pendulum(spec, base, config) -> None:
    """Thesis §6.1: a 30 cm, 0.18 kg pendulum on a pin about the body y axis, on the back.

    Modelled as a point mass at the tip of a light rod (2 g), hinged on top of the body.
    """
    length = config.pendulum_length
    pend = base.add_body(name="pendulum", pos=[0.0, 0.0, 0.03])
    pend.add_joint(name="pendulum", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0],
                   damping=0.0, armature=0.0, limited=False,
                   ref=0.0)
    pend.add_geom(name="pendulum_rod", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                  fromto=[0, 0, 0, 0, 0, length], size=[0.003, 0, 0], mass=0.002,
                  rgba=[0.6, 0.6, 0.6, 1], contype=0, conaffinity=0)
    pend.add_geom(name="pendulum_bob", type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=[0, 0, length],
                  size=[0.015, 0, 0], mass=config.pendulum_mass, rgba=[0.8, 0.1, 0.1, 1],
                  contype=0, conaffinity=0)


def check_model(model: mujoco.MjModel, robot: RobotConfig, tol: float = 1e-6) -> None:
    """Raise ModelMismatchError listing every difference between model and config."""
    problems: list[str] = []
    expected = robot.joint_names
    hinge = [model.joint(j).name for j in range(model.njnt)
             if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
             and model.joint(j).name != "pendulum"]
    if len(hinge) != len(expected):
        problems.append(f"model has {len(hinge)} leg joints, config expects {len(expected)}")
    actuated = [model.joint(model.actuator_trnid[a, 0]).name for a in range(model.nu)]
    if actuated != list(expected):
        problems.append(f"actuator joint order {actuated} differs from config joint order "
                        f"{list(expected)}")
    base = model.body(BASE_BODY).id
    for i, leg in enumerate(robot.leg_names):
        side = robot.sides[i]
        for jt in JOINT_TYPES:
            name = f"{leg}_{jt}"
            try:
                model.joint(name)
            except KeyError:
                problems.append(f"joint '{name}' is missing from the model")
        try:
            hip = model.body(f"{leg}_hip")
            shank = model.body(f"{leg}_shank")
            foot = model.site(f"{leg}_foot")
        except KeyError as err:
            problems.append(f"leg {leg}: {err}")
            continue
        try:
            radius = float(model.geom(f"{leg}_foot").size[0])
            if abs(radius - robot.foot_radius) > tol:
                problems.append(f"foot radius of {leg}: model {radius} m, config "
                                f"{robot.foot_radius} m")
        except KeyError:
            problems.append(f"geom '{leg}_foot' is missing from the model")
        if hip.parentid[0] != base:
            problems.append(f"body '{leg}_hip' is not a child of '{BASE_BODY}'")
        if not np.allclose(hip.pos, robot.hip_positions[i], atol=tol):
            problems.append(f"hip position of {leg}: model {hip.pos.tolist()}, config "
                            f"{list(robot.hip_positions[i])}")
        w, x, y, z = (float(v) for v in hip.quat)
        yaw = robot.leg_yaws[i]
        if (abs(x) > tol or abs(y) > tol
                or abs(math.remainder(2.0 * math.atan2(z, w) - yaw, 2.0 * math.pi)) > 1e-6):
            problems.append(f"mount yaw of {leg}: model quaternion {[w, x, y, z]}, config "
                            f"hip_yaws {yaw} rad")
        thigh_len = float(np.linalg.norm(shank.pos))
        if abs(thigh_len - robot.thigh_length) > tol:
            problems.append(f"thigh length of {leg}: model {thigh_len:.6f} m, config "
                            f"{robot.thigh_length} m")
        shank_len = float(np.linalg.norm(foot.pos))
        if abs(shank_len - robot.shank_length) > tol:
            problems.append(f"shank length of {leg}: model {shank_len:.6f} m, config "
                            f"{robot.shank_length} m")
        for part, geom, expected in (("thigh", f"{leg}_thigh", robot.thigh_mass),
                                     ("shank", f"{leg}_shank", robot.shank_mass)):
            try:
                mass = float(model.body(geom).mass[0])
            except KeyError:
                continue
            if abs(mass - expected) > 1e-3 * max(expected, 1e-6) + 1e-6:
                problems.append(f"{part} mass of {leg}: model {mass} kg, config {expected} kg")
        axes = {"hip_z": [0, 0, side], "hip_x": [side, 0, 0], "knee": [side, 0, 0]}
        for jt, axis in axes.items():
            try:
                jid = model.joint(f"{leg}_{jt}").id
            except KeyError:
                continue
            if not np.allclose(model.jnt_axis[jid], axis, atol=tol):
                problems.append(f"axis of {leg}_{jt}: model {model.jnt_axis[jid].tolist()}, "
                                f"config {axis}")
            damping = float(model.dof_damping[model.jnt_dofadr[jid]])
            if abs(damping - robot.joint_damping) > 1e-9:
                problems.append(f"damping of {leg}_{jt}: model {damping}, config "
                                f"{robot.joint_damping} N*m*s/rad")
            if abs(float(model.dof_armature[model.jnt_dofadr[jid]]) - robot.joint_armature) > 1e-9:
                problems.append(f"armature of {leg}_{jt}: model "
                                f"{float(model.dof_armature[model.jnt_dofadr[jid]])}, config "
                                f"{robot.joint_armature} kg*m^2")
            limits = getattr(robot, f"{jt}_limits")
            if not np.allclose(model.jnt_range[jid], limits, atol=tol):
                problems.append(f"range of {leg}_{jt}: model {model.jnt_range[jid].tolist()}, "
                                f"config {list(limits)}")
    body_mass = float(model.body(BASE_BODY).mass[0])
    if abs(body_mass - robot.body_mass) > 1e-3 * robot.body_mass:
        problems.append(f"body mass: model {body_mass} kg, config {robot.body_mass} kg")
    if problems:
        raise ModelMismatchError("model does not match the robot config:\n  - "
                                 + "\n  - ".join(problems))
