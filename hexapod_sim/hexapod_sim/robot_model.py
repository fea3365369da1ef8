"""The robot's MuJoCo model, generated from the robot description (config/robot.yaml).

One description, no hand-kept second copy: :func:`robot_spec` builds the MJCF of a
``RobotConfig`` with MuJoCo's model-editing API (``mujoco.MjSpec``); the simulator adds
its optional parts to it (hexapod_sim.model) and the URDF on /robot_description is
generated from the compiled result (hexapod_sim.urdf).

What the description gives (config/robot.yaml): the body ellipsoid (``body_length``,
``body_width``, ``body_height``, ``body_mass``), each leg's hip position and side, the
link lengths and masses, the joint ranges, armature and damping, the torque limit, the
link and foot radii, and the nominal height. What this module adds, the same for every
robot:

- the leg's chain: a hip body of the mass the links leave of ``leg_mass`` (a point mass)
  turning about the body's z axis (``hip_z``), the thigh about the hip's x axis
  (``hip_x``), the shank about the same axis at the knee (``knee``); at zero angles the leg
  points straight out sideways, horizontal, turned by the leg's mount yaw (``hip_yaws``:
  the hip body's frame turned about the vertical). Right legs (side -1) are mirrored: their axes
  are -z, -x, -x, so a positive angle means the same motion on both sides (+hip_z swings
  the foot backward, +hip_x lifts the thigh);
- the links as capsules of ``link_radius`` from joint to joint, each a uniform rod of its
  mass; the shank's mass includes a foot sphere of FOOT_MASS at its end;
- point feet as spheres of ``foot_radius`` that collide with the ground (and the body with
  the ground: a robot on its belly); their contact parameters (priority 1: MuJoCo takes the
  foot's friction, solref and solimp alone instead of mixing them with the floor's) are
  solref 0.004 s at damping ratio 1, friction 1.0 on feet and floor (SimConfig.friction
  sets both);
- one motor per joint, gear 1, limited to +-``torque_limit``; joint order (actuators) leg
  by leg in ``leg_names`` order, each hip_z, hip_x, knee;
- an IMU site at the body centre, a foot site at each foot, a floor, a light, materials.

``python -m hexapod_sim.robot_model [--robot FILE] [--out FILE]`` writes the MJCF of a
description, to look at it in MuJoCo's viewer or to start a model of one's own from it.
A model file of one's own is the simulator's ``model_path``; it is checked against the
description at start-up (hexapod_sim.model.check_model).
"""

from __future__ import annotations

import argparse
import math
import sys

import mujoco

from hexapod_common.robot_config import RobotConfig, load_robot_config

#: Mass of a foot sphere [kg], part of the description's shank_mass.
FOOT_MASS = 1e-4
#: Rotational inertia of a hip body [kg*m^2 about each axis] (a near point mass).
HIP_INERTIA = 1e-7
#: The feet's contact: solref (time constant [s], damping ratio) and solimp.
FOOT_SOLREF = (0.004, 1.0)
FOOT_SOLIMP = (0.95, 0.99, 0.001)
#: Torsional and rolling friction of every contact (the sliding one is SimConfig.friction).
FRICTION_SPIN_ROLL = (0.005, 0.0001)
#: The body's start: this far above its nominal height [m] (the simulator resets the pose).
START_CLEARANCE = 0.005

_RGBA = {"body": (0.85, 0.45, 0.15, 1.0), "leg": (0.25, 0.28, 0.32, 1.0),
         "foot": (0.1, 0.1, 0.1, 1.0)}


def hip_mass(robot: RobotConfig) -> float:
    """Return the hip body's mass [kg]: what the two links leave of ``leg_mass``."""
    return round(robot.leg_mass - robot.thigh_mass - robot.shank_mass, 12)


def robot_spec(robot: RobotConfig) -> mujoco.MjSpec:
    """Return the MjSpec of ``robot`` (module docstring): the robot on a floor, no options.

    The timestep, friction and optional parts are the simulator's (hexapod_sim.model).
    """
    spec = mujoco.MjSpec()
    spec.modelname = "hexapod_vmc"
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    spec.option.timestep = 0.001
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.gravity = [0.0, 0.0, -9.81]
    spec.visual.headlight.ambient = [0.4, 0.4, 0.4]
    spec.visual.headlight.diffuse = [0.6, 0.6, 0.6]
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 720
    spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, rgb1=[0.82, 0.85, 0.88],
                     rgb2=[0.7, 0.74, 0.78], width=512, height=512)
    grid = spec.add_material(name="grid", texrepeat=[8, 8], reflectance=0.05)
    grid.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    for name, rgba in _RGBA.items():
        spec.add_material(name=name, rgba=list(rgba))
    friction = [1.0, *FRICTION_SPIN_ROLL]

    world = spec.worldbody
    world.add_light(name="sun", pos=[0, 0, 3], dir=[0, 0, -1],
                    type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
                   material="grid", contype=1, conaffinity=1, condim=3, friction=friction)
    base = world.add_body(name="base_link",
                          pos=[0, 0, robot.nominal_height + START_CLEARANCE])
    base.add_freejoint(name="root")
    half = [0.5 * robot.body_length, 0.5 * robot.body_width, 0.5 * robot.body_height]
    base.add_geom(name="body", type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=half,
                  mass=robot.body_mass, material="body", contype=1, conaffinity=0,
                  condim=3, friction=friction)
    # A head to see which way the robot faces (no mass, no contact).
    base.add_geom(name="head", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                  size=[0.15 * robot.body_width, 0, 0],
                  pos=[robot.body_length * 4.0 / 9.0, 0, robot.body_height / 3.0],
                  rgba=[0.2, 0.2, 0.2, 1], mass=0.0, contype=0, conaffinity=0, condim=3,
                  friction=friction)
    base.add_site(name="imu", pos=[0, 0, 0], size=[0.005, 0.005, 0.005])
    for i, leg in enumerate(robot.leg_names):
        _add_leg(base, robot, i, leg, friction)
    for leg in robot.leg_names:
        for joint in ("hip_z", "hip_x", "knee"):
            name = f"{leg}_{joint}"
            motor = spec.add_actuator(name=name, target=name,
                                      trntype=mujoco.mjtTrn.mjTRN_JOINT)
            motor.set_to_motor()
            motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            motor.ctrlrange = [-robot.torque_limit, robot.torque_limit]
            motor.gear[0] = 1.0
    return spec


def _add_leg(base, robot: RobotConfig, i: int, leg: str, friction: list) -> None:
    """Add leg ``leg`` (index ``i``) of ``robot`` to the body ``base``."""
    side = float(robot.sides[i])
    joint = {"damping": robot.joint_damping, "armature": robot.joint_armature,
             "limited": mujoco.mjtLimited.mjLIMITED_TRUE}
    link = {"type": mujoco.mjtGeom.mjGEOM_CAPSULE, "size": [robot.link_radius, 0, 0],
            "material": "leg", "contype": 0, "conaffinity": 0, "condim": 3,
            "friction": friction}
    hip = base.add_body(name=f"{leg}_hip", pos=list(robot.hip_positions[i]))
    yaw = robot.leg_yaws[i]
    if yaw != 0.0:              # the leg's mount yaw: its frame turned about the vertical
        hip.quat = [math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)]
    hip.mass = hip_mass(robot)
    hip.ipos = [0.0, 0.0, 0.0]
    hip.inertia = [HIP_INERTIA] * 3
    hip.explicitinertial = True
    hip.add_joint(name=f"{leg}_hip_z", axis=[0, 0, side], range=list(robot.hip_z_limits),
                  **joint)
    thigh = hip.add_body(name=f"{leg}_thigh")
    thigh.add_joint(name=f"{leg}_hip_x", axis=[side, 0, 0], range=list(robot.hip_x_limits),
                    **joint)
    l1, l2 = side * robot.thigh_length, side * robot.shank_length
    thigh.add_geom(name=f"{leg}_thigh", fromto=[0, 0, 0, 0, l1, 0], mass=robot.thigh_mass,
                   **link)
    shank = thigh.add_body(name=f"{leg}_shank", pos=[0, l1, 0])
    shank.add_joint(name=f"{leg}_knee", axis=[side, 0, 0], range=list(robot.knee_limits),
                    **joint)
    shank.add_geom(name=f"{leg}_shank", fromto=[0, 0, 0, 0, l2, 0],
                   mass=round(robot.shank_mass - FOOT_MASS, 12), **link)
    shank.add_geom(name=f"{leg}_foot", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                   size=[robot.foot_radius, 0, 0], pos=[0, l2, 0], contype=1,
                   conaffinity=0, condim=3, material="foot", mass=FOOT_MASS, priority=1,
                   solref=list(FOOT_SOLREF), solimp=[*FOOT_SOLIMP, 0.5, 2.0],
                   friction=friction)
    shank.add_site(name=f"{leg}_foot", pos=[0, l2, 0], size=[0.004, 0.005, 0.005])


def main(argv: list[str] | None = None) -> int:
    """Write the MJCF of a robot description (module docstring)."""
    ap = argparse.ArgumentParser(prog="python -m hexapod_sim.robot_model",
                                 description="Write the MJCF of a robot description.")
    ap.add_argument("--robot", default=None,
                    help="robot description YAML (default: the built-in, config/robot.yaml)")
    ap.add_argument("--out", default="-", help="output file (default: standard output)")
    args = ap.parse_args(argv)
    try:
        robot = load_robot_config(args.robot)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    xml = robot_spec(robot).to_xml()
    if args.out == "-":
        sys.stdout.write(xml)
    else:
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(xml)
    return 0


if __name__ == "__main__":
    sys.exit(main())
