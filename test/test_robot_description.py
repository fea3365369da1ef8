"""The URDF generated from the MuJoCo model describes the simulated robot.

Loaded by MuJoCo's own URDF parser (not our code) and compared with the MJCF model:
joint names, order, axes, ranges and torque limits, link masses, and the world positions
of every link and foot at random joint angles. Also: the tf2_msgs built into the
environment (where no tf2_msgs is installed) has the upstream type hash.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from hexapod_common.robot_config import RobotConfig
from hexapod_sim.simulator import HexapodSim, SimConfig
from hexapod_sim.urdf import robot_urdf

#: Makes MuJoCo keep the fixed foot links as bodies, and gives the URDF a floating base.
MUJOCO_WRAPPER = ('<mujoco><compiler fusestatic="false" discardvisual="false"/></mujoco>'
                  '<link name="world"/><joint name="root" type="floating">'
                  '<parent link="world"/><child link="base_link"/></joint>')


def load_urdf(urdf: str) -> mujoco.MjModel:
    head, _, tail = urdf.partition('<robot name="hexapod_vmc">')
    return mujoco.MjModel.from_xml_string(head + '<robot name="hexapod_vmc">' + MUJOCO_WRAPPER
                                          + tail)


@pytest.fixture(scope="module", params=[False, True], ids=["robot", "with_pendulum"])
def models(request):
    sim = HexapodSim(RobotConfig(), SimConfig(pendulum=request.param))
    urdf = robot_urdf(sim.model)
    return sim.model, load_urdf(urdf), urdf


def test_joints_match_the_mjcf(models):
    mjcf, from_urdf, _ = models
    robot = RobotConfig()

    def hinges(m):
        return [m.joint(j).name for j in range(m.njnt)
                if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]

    assert hinges(from_urdf) == hinges(mjcf)
    assert hinges(from_urdf)[:18] == list(robot.joint_names)
    for name in hinges(mjcf):
        a, b = mjcf.joint(name), from_urdf.joint(name)
        assert np.allclose(a.axis, b.axis, atol=1e-12), name
        assert bool(a.limited[0]) == bool(b.limited[0]), name
        if a.limited[0]:
            assert np.allclose(a.range, b.range, atol=1e-9), name


def test_torque_limits_and_masses_match(models):
    mjcf, from_urdf, urdf = models
    robot = RobotConfig()
    efforts = {j.get("name"): float(j.find("limit").get("effort"))
               for j in ET.fromstring(urdf).iter("joint") if j.find("limit") is not None}
    for name in robot.joint_names:
        assert efforts[name] == pytest.approx(robot.torque_limit), name
    for b in range(1, mjcf.nbody):
        name = mjcf.body(b).name
        if name in ("floor", "target") or mjcf.body_rootid[b] != mjcf.body("base_link").id:
            continue
        assert from_urdf.body(name).mass[0] == pytest.approx(mjcf.body(name).mass[0],
                                                             rel=1e-9), name
    base = mjcf.body("base_link").id
    assert from_urdf.body_subtreemass[from_urdf.body("base_link").id] == pytest.approx(
        mjcf.body_subtreemass[base], rel=1e-9)


def test_link_and_foot_positions_match_at_random_angles(models):
    mjcf, from_urdf, _ = models
    rng = np.random.default_rng(7)
    da, db = mujoco.MjData(mjcf), mujoco.MjData(from_urdf)
    names = [mjcf.joint(j).name for j in range(mjcf.njnt)
             if mjcf.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    bodies = [mjcf.body(b).name for b in range(mjcf.nbody)
              if mjcf.body_rootid[b] == mjcf.body("base_link").id]
    feet = [mjcf.site(s).name for s in range(mjcf.nsite) if mjcf.site(s).name.endswith("_foot")]
    for _ in range(20):
        pose = np.concatenate([rng.uniform(-1, 1, 3), rng.normal(size=4)])
        pose[3:] /= np.linalg.norm(pose[3:])
        for d, m in ((da, mjcf), (db, from_urdf)):
            adr = m.jnt_qposadr[m.joint("root").id]
            d.qpos[adr:adr + 7] = pose
        for name in names:
            lo, hi = mjcf.joint(name).range if mjcf.joint(name).limited[0] else (-3.0, 3.0)
            value = rng.uniform(lo, hi)
            da.qpos[mjcf.jnt_qposadr[mjcf.joint(name).id]] = value
            db.qpos[from_urdf.jnt_qposadr[from_urdf.joint(name).id]] = value
        mujoco.mj_kinematics(mjcf, da)
        mujoco.mj_kinematics(from_urdf, db)
        for name in bodies:
            assert np.allclose(da.body(name).xpos, db.body(name).xpos, atol=1e-9), name
            assert np.allclose(da.body(name).xmat, db.body(name).xmat, atol=1e-9), name
        for name in feet:       # MJCF foot sites, URDF foot links
            assert np.allclose(da.site(name).xpos, db.body(name).xpos, atol=1e-9), name


def test_tf2_msgs_has_the_upstream_type_hash():
    """The environment's TFMessage has upstream Jazzy's type hash.

    Built from the standard definition where no tf2_msgs is installed; with the same hash
    RViz, Foxglove and the tf2 tools accept what the simulator publishes.
    """
    import json
    from pathlib import Path

    from rosbags.typesys import Stores, get_typestore
    tf2_msgs = pytest.importorskip("tf2_msgs")

    upstream = get_typestore(Stores.ROS2_JAZZY).hash_rihs01("tf2_msgs/msg/TFMessage")

    prefix = Path(tf2_msgs.__file__).resolve()
    described = None
    for parent in prefix.parents:
        candidate = parent / "share" / "tf2_msgs" / "msg" / "TFMessage.json"
        if candidate.is_file():
            described = json.loads(candidate.read_text())
            break
    assert described is not None, "no share/tf2_msgs/msg/TFMessage.json beside tf2_msgs"
    assert described["type_hashes"][0]["hash_string"] == upstream
