"""One robot description: the MJCF and the URDF generated from it agree with it.

The expected values are the description's own fields (config/robot.yaml's), read off the
compiled MuJoCo model and off the URDF's XML (parsed here with ElementTree, not with the
code that wrote it), for the thesis hexapod, for a description with every number changed,
and for the robots of config/robots (eight legs; a round body with radial legs). An
inconsistent description file is refused with a message naming the field; a parameter that
moved into the description is refused naming the move. The controller's kinematics are the
generated model's (against MuJoCo at random angles).
"""

from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest
import yaml

from hexapod_common.params import from_mapping
from hexapod_common.robot_config import RobotConfig, load_robot_config
from hexapod_sim.model import build_model
from hexapod_sim.robot_model import main as write_mjcf
from hexapod_sim.simulator import HexapodSim, SimConfig
from hexapod_sim.urdf import robot_urdf
from hexapod_vmc.core.gait_planner import GaitParams

THESIS = RobotConfig()
#: Every number changed: longer, heavier links, wider hips, other ranges and limits.
CHANGED = dataclasses.replace(
    THESIS, thigh_length=0.12, shank_length=0.14, thigh_mass=0.05, shank_mass=0.06,
    leg_mass=0.12, body_mass=4.5, body_length=0.5, body_width=0.12, body_height=0.07,
    hip_positions=((0.2, 0.06, 0.0), (0.0, 0.06, 0.0), (-0.2, 0.06, 0.0),
                   (0.2, -0.06, 0.0), (0.0, -0.06, 0.0), (-0.2, -0.06, 0.0)),
    nominal_foot_positions=((0.24, 0.17, -0.16), (0.0, 0.17, -0.16), (-0.24, 0.17, -0.16),
                            (0.24, -0.17, -0.16), (0.0, -0.17, -0.16),
                            (-0.24, -0.17, -0.16)),
    nominal_height=0.16, hip_z_limits=(-0.9, 0.8), hip_x_limits=(-1.4, 1.1),
    knee_limits=(-2.6, 0.0), torque_limit=8.0, joint_armature=0.0004, joint_damping=0.01,
    link_radius=0.008, foot_radius=0.007)
#: The robots shipped besides: eight legs, four a side; a round body, legs radiating.
EIGHT = load_robot_config("octopod")
ROUND = load_robot_config("round_hexapod")
ROBOTS = {"thesis": THESIS, "changed": CHANGED, "eight_legs": EIGHT, "round": ROUND}


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def robot_and_model(request):
    robot = ROBOTS[request.param]
    return robot, build_model(SimConfig(), None, robot)


def test_the_generated_model_has_the_description_s_masses_and_inertia(robot_and_model):
    robot, m = robot_and_model
    base = m.body("base_link")
    assert base.mass[0] == pytest.approx(robot.body_mass, rel=1e-12)
    a, b, c = 0.5 * robot.body_length, 0.5 * robot.body_width, 0.5 * robot.body_height
    # A solid ellipsoid of the body's mass and half axes a, b, c.
    expected = robot.body_mass / 5.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
    assert np.allclose(np.sort(base.inertia), np.sort(expected), rtol=1e-9)
    assert m.body_subtreemass[base.id] == pytest.approx(
        robot.body_mass + robot.num_legs * robot.leg_mass, rel=1e-12)
    for leg in robot.leg_names:
        assert m.body(f"{leg}_thigh").mass[0] == pytest.approx(robot.thigh_mass, rel=1e-9)
        assert m.body(f"{leg}_shank").mass[0] == pytest.approx(robot.shank_mass, rel=1e-9)
        hip = m.body(f"{leg}_hip").mass[0]
        assert hip == pytest.approx(robot.leg_mass - robot.thigh_mass - robot.shank_mass,
                                    abs=1e-12)


def test_the_generated_model_has_the_description_s_geometry_and_joints(robot_and_model):
    robot, m = robot_and_model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    base = m.body("base_link").id
    names = [m.joint(m.actuator_trnid[a, 0]).name for a in range(m.nu)]
    assert names == list(robot.joint_names)
    for a in range(m.nu):
        assert list(m.actuator_ctrlrange[a]) == [-robot.torque_limit, robot.torque_limit]
        assert m.actuator_gear[a, 0] == 1.0
    for i, leg in enumerate(robot.leg_names):
        side = robot.sides[i]
        hip, knee = m.body(f"{leg}_hip"), m.body(f"{leg}_shank")
        assert hip.parentid[0] == base
        assert np.allclose(hip.pos, robot.hip_positions[i], atol=1e-12)
        # At zero angles the leg points straight out sideways (hip -> knee -> foot along
        # +-y), turned by its mount yaw.
        yaw = robot.leg_yaws[i]
        out = np.array([-side * math.sin(yaw), side * math.cos(yaw), 0.0])
        p_knee = d.xpos[knee.id] - d.xpos[hip.id]
        p_foot = d.site_xpos[m.site(f"{leg}_foot").id] - d.xpos[knee.id]
        assert np.allclose(p_knee, robot.thigh_length * out, atol=1e-12)
        assert np.allclose(p_foot, robot.shank_length * out, atol=1e-12)
        assert m.geom(f"{leg}_foot").size[0] == robot.foot_radius
        assert m.geom(f"{leg}_thigh").size[0] == robot.link_radius
        axes = {"hip_z": (0, 0, side), "hip_x": (side, 0, 0), "knee": (side, 0, 0)}
        for joint, axis in axes.items():
            j = m.joint(f"{leg}_{joint}")
            assert list(j.axis) == list(axis), j.name
            assert list(j.range) == list(getattr(robot, f"{joint}_limits")), j.name
            assert bool(j.limited[0]), j.name
            assert m.dof_armature[j.dofadr[0]] == robot.joint_armature
            assert m.dof_damping[j.dofadr[0]] == robot.joint_damping


def test_the_generated_urdf_agrees_with_the_description(robot_and_model):
    robot, m = robot_and_model
    root = ET.fromstring(robot_urdf(m))
    links = {x.get("name"): x for x in root.iter("link")}
    joints = {x.get("name"): x for x in root.iter("joint")}
    for i, leg in enumerate(robot.leg_names):
        side = robot.sides[i]
        for part, mass in (("thigh", robot.thigh_mass), ("shank", robot.shank_mass)):
            got = float(links[f"{leg}_{part}"].find("inertial/mass").get("value"))
            assert got == pytest.approx(mass, rel=1e-9), (leg, part)
        knee = joints[f"{leg}_knee"]
        xyz = [float(v) for v in knee.find("origin").get("xyz").split()]
        assert np.allclose(xyz, [0, side * robot.thigh_length, 0], atol=1e-9)
        for joint, axis in {"hip_z": (0, 0, side), "hip_x": (side, 0, 0),
                            "knee": (side, 0, 0)}.items():
            j = joints[f"{leg}_{joint}"]
            assert np.allclose([float(v) for v in j.find("axis").get("xyz").split()], axis)
            limit = j.find("limit")
            lo, hi = getattr(robot, f"{joint}_limits")
            assert float(limit.get("lower")) == pytest.approx(lo, abs=1e-12)
            assert float(limit.get("upper")) == pytest.approx(hi, abs=1e-12)
            assert float(limit.get("effort")) == pytest.approx(robot.torque_limit)
    feet = [j for j in joints.values() if j.find("child").get("link").endswith("_foot")]
    assert len(feet) == robot.num_legs
    for j in feet:
        leg = j.find("child").get("link").removesuffix("_foot")
        side = robot.sides[robot.leg_index(leg)]
        xyz = [float(v) for v in j.find("origin").get("xyz").split()]
        assert np.allclose(xyz, [0, side * robot.shank_length, 0], atol=1e-9)


def test_a_changed_description_starts_on_its_own_nominal_stance():
    """The simulator puts the changed robot on its own feet, from its description alone."""
    sim = HexapodSim(CHANGED, SimConfig())
    s = sim.state()
    # The nominal feet 0.16 m below the body, their centres a foot radius above the ground.
    assert s.p_WB[2] == pytest.approx(0.16 + CHANGED.foot_radius, abs=1e-9)
    assert np.allclose(s.p_WF[:, 2], CHANGED.foot_radius, atol=1e-9)


def test_the_written_mjcf_is_the_generated_model(tmp_path):
    """`python -m hexapod_sim.robot_model` writes a file that, as model_path, is that model."""
    desc = tmp_path / "robot.yaml"
    desc.write_text(yaml.safe_dump({"robot": _as_yaml(CHANGED)}))
    out = tmp_path / "robot.xml"
    assert write_mjcf(["--robot", str(desc), "--out", str(out)]) == 0
    from_file = build_model(SimConfig(), out)
    generated = build_model(SimConfig(), None, CHANGED)
    for name in ("body_mass", "body_inertia", "body_pos", "jnt_axis", "jnt_range",
                 "dof_armature", "dof_damping", "geom_size", "actuator_ctrlrange"):
        assert np.allclose(getattr(from_file, name), getattr(generated, name),
                           rtol=1e-12, atol=1e-15), name
    HexapodSim(CHANGED, SimConfig(), str(out))          # checked against it: agrees


def _as_yaml(robot: RobotConfig) -> dict:
    def plain(v):
        return [plain(x) for x in v] if isinstance(v, tuple) else v
    return {f.name: plain(getattr(robot, f.name)) for f in dataclasses.fields(robot)}


@pytest.mark.parametrize("change, message", [
    ({"hip_positions": [[0.3, 0.04, 0.0], *THESIS.hip_positions[1:]]},
     r"'hip_positions\[0\]' = \[0.3, 0.04, 0.0\] \(leg LF\) lies outside the body"),
    ({"shank_length": 0.0}, r"parameter 'shank_length' = 0.0 is outside its range"),
    ({"knee_limits": [-0.5, 0.0]},
     r"parameter 'knee_limits' = \(-0.5, 0.0\) cannot reach 'nominal_foot_positions\[0\]'"),
    ({"hip_z_limits": [0.1, 1.0]},
     r"parameter 'hip_z_limits' = \(0.1, 1.0\) cannot reach 'nominal_foot_positions\[0\]'"),
    ({"thigh_mass": 0.0}, r"parameter 'thigh_mass' = 0.0 must be > 0"),
    ({"body_mass": -1.0}, r"parameter 'body_mass' = -1.0 is outside its range"),
    ({"leg_mass": 0.06}, r"'thigh_mass' \+ 'shank_mass' = .* must be below 'leg_mass'"),
    ({"thigh_length": 0.05, "shank_length": 0.05},
     r"'nominal_foot_positions\[0\]' = .* is out of the leg's reach"),
])
def test_an_inconsistent_description_is_refused_naming_the_field(tmp_path, change, message):
    data = {**_as_yaml(THESIS), **change}
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump({"robot": data}))
    with pytest.raises(ValueError, match=message) as err:
        load_robot_config(path)
    assert str(path) in str(err.value)


def test_foot_radius_moved_into_the_description_and_an_old_file_is_told_so():
    """The planner, the estimator and the simulator read the feet's radius from the robot."""
    assert "foot_radius" not in {f.name for f in dataclasses.fields(GaitParams)}
    assert "foot_radius" not in {f.name for f in dataclasses.fields(SimConfig)}
    with pytest.raises(ValueError, match=r"parameter 'foot_radius' was moved to the robot "
                                         r"description on 2026-12-25: robot.foot_radius"):
        from_mapping(GaitParams, {"foot_radius": 0.005, "step_height": 0.04})
    # Feet of another radius stand that much higher, in the model and in the estimate.
    big = dataclasses.replace(THESIS, foot_radius=0.01)
    s = HexapodSim(big, SimConfig()).state()
    assert np.allclose(s.p_WF[:, 2], 0.01, atol=1.5e-3)
    assert math.isclose(build_model(SimConfig(), None, big).geom("LF_foot").size[0], 0.01)


@pytest.mark.parametrize("name", ["thesis", "round"])
def test_the_controller_s_kinematics_are_the_generated_model_s(name):
    """Feet, swing Jacobians, joint axes, shank frames and the inverse, against MuJoCo.

    At random joint angles, for the thesis robot and for the round one, whose legs are
    mounted at a yaw (hexapod_common.kinematics: the leg turned about its hip's vertical).
    """
    from hexapod_common.kinematics import LegKinematics

    robot = ROBOTS[name]
    m = build_model(SimConfig(), None, robot)
    d = mujoco.MjData(m)
    kin = LegKinematics.from_config(robot)
    rng = np.random.default_rng(3)
    joints = [[m.joint(f"{leg}_{j}").id for j in ("hip_z", "hip_x", "knee")]
              for leg in robot.leg_names]
    for _ in range(5):
        q = rng.uniform(-0.8, 0.8, size=(robot.num_legs, 3))
        q[:, 2] = -np.abs(q[:, 2]) - 0.3                 # knee down, as inverse() gives
        for i, ids in enumerate(joints):
            d.qpos[[m.jnt_qposadr[j] for j in ids]] = q[i]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        p, jac = kin.foot_positions_and_swing_jacobians(q)
        axes, frames = kin.joint_axes(q), kin.foot_rotations(q)
        base = m.body("base_link").id
        R_WB, p_WB = d.xmat[base].reshape(3, 3), d.xpos[base]
        for i, leg in enumerate(robot.leg_names):
            site = m.site(f"{leg}_foot").id
            assert np.allclose(R_WB.T @ (d.site_xpos[site] - p_WB), p[i], atol=1e-12), leg
            jp = np.zeros((3, m.nv))
            mujoco.mj_jacSite(m, d, jp, None, site)
            cols = [m.jnt_dofadr[j] for j in joints[i]]
            assert np.allclose(R_WB.T @ jp[:, cols], jac[i], atol=1e-12), leg
            for k, j in enumerate(joints[i]):
                assert np.allclose(R_WB.T @ d.xaxis[j], axes[i, :, k], atol=1e-12), leg
            shank = R_WB.T @ d.xmat[m.body(f"{leg}_shank").id].reshape(3, 3)
            assert np.allclose(shank, frames[i], atol=1e-12), leg
        assert np.allclose(kin.inverse(p), q, atol=1e-9)
