"""The MuJoCo hexapod and the ROS-free simulator class (thesis §5.1 numbers)."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from hexapod_common.kinematics import LegKinematics
from hexapod_common.robot_config import RobotConfig
from hexapod_sim.model import ModelMismatchError
from hexapod_sim.robot_model import robot_spec
from hexapod_sim.simulator import HexapodSim, SimConfig

CFG = RobotConfig()


@pytest.fixture(scope="module")
def sim() -> HexapodSim:
    return HexapodSim(CFG, SimConfig())


def subtree_mass(model: mujoco.MjModel, body: str) -> float:
    root = model.body(body).id
    ids = [b for b in range(model.nbody) if _is_descendant(model, b, root)]
    return float(sum(model.body_mass[b] for b in ids))


def _is_descendant(model, b, root) -> bool:
    while b != 0:
        if b == root:
            return True
        b = model.body_parentid[b]
    return False


def test_mass_and_dimensions_match_the_thesis(sim):
    m = sim.model
    assert sum(m.body_mass) == pytest.approx(3.8, rel=0.02)            # "about 3.8 kg"
    for leg in CFG.leg_names:
        assert subtree_mass(m, f"{leg}_hip") == pytest.approx(0.07, rel=0.02)  # per leg
        thigh = np.linalg.norm(m.body(f"{leg}_shank").pos)
        shank = np.linalg.norm(m.site(f"{leg}_foot").pos)
        assert thigh == pytest.approx(0.10, rel=0.02) and shank == pytest.approx(0.10, rel=0.02)
    size = m.geom("body").size
    assert 2 * size[0] == pytest.approx(0.45, rel=0.02)                # 45.0 cm long
    assert 2 * size[1] == pytest.approx(0.08, rel=0.02)                # 8.0 cm wide
    assert m.nu == 18 and m.opt.timestep == 0.001


def test_swing_jacobian_matches_mujoco(sim):
    """The kinematics' J_v equals MuJoCo's site Jacobian.

    The core's J_v (foot relative to body, in {B}) equals MuJoCo's site Jacobian restricted to the
    leg joints and rotated into the body frame.
    """
    rng = np.random.default_rng(0)
    kin = LegKinematics.from_config(CFG)
    m, d = sim.model, sim.data
    for _ in range(3):
        q = rng.uniform(-0.6, 0.3, size=18)
        sim.reset(q)
        R_WB = d.xmat[sim.base_id].reshape(3, 3)
        jv = kin.swing_jacobians(q.reshape(6, 3))
        p_B = kin.foot_positions(q.reshape(6, 3))
        for leg in range(6):
            jacp = np.zeros((3, m.nv))
            mujoco.mj_jacSite(m, d, jacp, None, sim.foot_sites[leg])
            cols = sim.qvel_adr[3 * leg:3 * leg + 3]
            np.testing.assert_allclose(R_WB.T @ jacp[:, cols], jv[leg], atol=1e-10)
            p_W = d.site_xpos[sim.foot_sites[leg]]
            np.testing.assert_allclose(R_WB.T @ (p_W - d.xpos[sim.base_id]), p_B[leg],
                                       atol=1e-10)
    sim.reset()


def test_zero_torque_settles_without_nan_and_dissipates():
    sim = HexapodSim(CFG, SimConfig(initial_drop=0.02))
    e0 = sim.energy()
    for _ in range(1500):                                   # 3 s
        sim.step(np.zeros(18))
    s = sim.state()
    assert np.all(np.isfinite(s.q)) and np.all(np.isfinite(s.p_WB))
    assert sim.energy() < e0 - 0.5                          # it fell and lost energy
    assert np.abs(s.v_W).max() < 0.05                       # and came to rest
    assert s.p_WB[2] > 0.0                                  # on, not through, the floor


def test_joint_pd_stand_settles_at_the_kinematic_height():
    """A joint PD to the nominal stance stands at the kinematic height.

    A joint PD to the nominal stance holds the body at the height the kinematics predict: nominal
    foot depth 0.15 m below the body plus the 5 mm foot radius.
    """
    sim = HexapodSim(CFG, SimConfig(initial_drop=0.01))
    q0 = sim.nominal_joint_angles()
    for _ in range(1500):
        s = sim.state()
        sim.step(60.0 * (q0 - s.q) - 0.15 * s.qd)      # kd < 2 I / dt (see model notes)
    s = sim.state()
    predicted = -np.array(CFG.nominal_foot_positions)[:, 2].mean() + 0.005
    assert s.p_WB[2] == pytest.approx(predicted, abs=0.005)
    assert s.contact.all()
    # Ground reaction forces carry the weight (3.8 kg * g).
    assert s.f_contact_W[:, 2].sum() == pytest.approx(sum(sim.model.body_mass) * 9.81, rel=1e-3)


def test_contact_flags_agree_with_foot_heights():
    sim = HexapodSim(CFG, SimConfig())
    q0 = sim.nominal_joint_angles()
    lifted = CFG.leg_index("LM")
    q_lift = q0.copy()
    q_lift[3 * lifted + 1] += 0.5                             # raise the LM thigh
    for i in range(1500):
        s = sim.state()
        target = q0 if i < 500 else q_lift
        sim.step(60.0 * (target - s.q) - 0.15 * s.qd)
    s = sim.state()
    foot_z = s.p_WF[:, 2]
    for leg in range(6):
        if leg == lifted:
            assert foot_z[leg] > 0.02 and not s.contact[leg]
        else:
            assert foot_z[leg] < 0.0065 and s.contact[leg]   # sphere centre at ~5 mm


def test_model_config_mismatch_names_the_mismatch(tmp_path):
    # A model file of one's own (model_path; here the default robot's, written out) is
    # checked against the description the nodes are given.
    own = tmp_path / "own.xml"
    own.write_text(robot_spec(CFG).to_xml())
    HexapodSim(CFG, SimConfig(), str(own))                    # agrees: starts

    def sim(**changed):
        return HexapodSim(dataclasses.replace(CFG, **changed), SimConfig(), str(own))

    with pytest.raises(ModelMismatchError, match=r"thigh length of LF: model 0.100000 m, "
                                                 r"config 0.12 m"):
        sim(thigh_length=0.12)
    hips = list(CFG.hip_positions)
    hips[5] = (-0.2, -0.04, 0.0)
    with pytest.raises(ModelMismatchError, match="hip position of RR"):
        sim(hip_positions=tuple(hips))
    with pytest.raises(ModelMismatchError, match="actuator joint order"):
        sim(leg_names=("LM", "LF", "LR", "RF", "RM", "RR"))
    # The swing controller's leg inertia (thigh, shank, armature) is the model's too, and
    # what the generated model takes from the description besides: the feet, the damping
    # and the legs' mount yaws.
    for changed, message in (
            ({"thigh_mass": 0.03}, r"thigh mass of LF: model 0.0344 kg, config 0.03 kg"),
            ({"joint_armature": 0.0005}, r"armature of LF_hip_z: model 0.0003, config 0.0005"),
            ({"foot_radius": 0.007}, r"foot radius of LF: model 0.005 m, config 0.007 m"),
            ({"joint_damping": 0.01}, r"damping of LF_hip_z: model 0.005, config 0.01"),
            ({"hip_yaws": (0.0, 0.1, 0.0, 0.0, 0.0, 0.0)},
             r"mount yaw of LM: .* hip_yaws 0.1 rad")):
        with pytest.raises(ModelMismatchError, match=message):
            sim(**changed)
    # Without a model_path the model is the description's: any of these starts.
    for changed in ({"thigh_length": 0.12}, {"thigh_mass": 0.03}, {"hip_positions": tuple(hips)}):
        HexapodSim(dataclasses.replace(CFG, **changed), SimConfig())
    with pytest.raises(ValueError, match="'thigh_mass' \\+ 'shank_mass'"):
        dataclasses.replace(CFG, thigh_mass=0.05)


def test_bad_sim_config_and_inputs_raise():
    with pytest.raises(ValueError, match="whole multiple of 'timestep'"):
        SimConfig(timestep=0.001, control_period=0.0025)
    with pytest.raises(ValueError, match="target_path"):
        SimConfig(target_path="spiral")
    sim = HexapodSim(CFG, SimConfig())
    with pytest.raises(ValueError, match="tau must have 18 values"):
        sim.step(np.zeros(17))
    with pytest.raises(ValueError, match="tau holds non-finite"):
        sim.step(np.full(18, np.nan))


def test_pendulum_and_target_options():
    """The pendulum falls the way it leans; the target moves on its circle.

    Pendulum (§6.1: 30 cm, 0.18 kg, pin about y): released at 0.05 rad on a robot held still, it
    falls the way it leans. The target moves on its circle at its speed.
    """
    cfg = SimConfig(pendulum=True, pendulum_initial_angle=0.05, target_path="circle",
                    target_center=(1.0, 0.0), target_radius=0.5, target_speed=0.1)
    sim = HexapodSim(CFG, cfg)
    assert sim.model.body("pendulum").mass[0] == pytest.approx(0.18, rel=0.02)  # bob + 2 g rod
    assert np.allclose(sim.model.geom("pendulum_rod").size[1], 0.15)   # half-length 15 cm
    q0 = sim.nominal_joint_angles()
    for _ in range(150):                                      # 0.3 s
        s = sim.state()
        sim.step(60.0 * (q0 - s.q) - 0.15 * s.qd)
    s = sim.state()
    assert s.pendulum_angle > 0.1                             # falling toward +angle
    # Target: arc length = speed * t on a 0.5 m circle about (1, 0).
    angle = 0.1 * s.time / 0.5
    np.testing.assert_allclose(s.p_W_target[:2], [1 + 0.5 * np.cos(angle), 0.5 * np.sin(angle)],
                               atol=1e-3)


def test_push_moves_the_body():
    sim = HexapodSim(CFG, SimConfig())
    q0 = sim.nominal_joint_angles()
    sim.push([0.0, 40.0, 0.0], [0, 0, 0], duration=0.05)     # 2 N*s sideways
    for _ in range(50):
        s = sim.state()
        sim.step(60.0 * (q0 - s.q) - 0.15 * s.qd)
    assert sim.state().p_WB[1] > 0.005
    with pytest.raises(ValueError, match="push duration must be > 0"):
        sim.push([1, 0, 0], [0, 0, 0], 0.0)


def test_same_inputs_give_the_same_numbers_twice():
    def run():
        sim = HexapodSim(CFG, SimConfig(initial_drop=0.01))
        q0 = sim.nominal_joint_angles()
        for _ in range(300):
            s = sim.state()
            sim.step(60.0 * (q0 - s.q) - 0.15 * s.qd)
        return sim.state()
    a, b = run(), run()
    assert np.array_equal(a.q, b.q) and np.array_equal(a.p_WB, b.p_WB)


def test_terrain_box_supports_a_foot():
    """A 3 cm box under the LF foot: standing on it, that foot rests 3 cm higher."""
    nominal = np.array(CFG.nominal_foot_positions)
    x, y = nominal[0, 0], nominal[0, 1]
    cfg = SimConfig(terrain_boxes=((x, y, 0.015, 0.03, 0.03, 0.015),), initial_drop=0.04)
    sim = HexapodSim(CFG, cfg)
    q0 = sim.nominal_joint_angles()
    for _ in range(1500):
        s = sim.state()
        sim.step(60.0 * (q0 - s.q) - 0.15 * s.qd)
    s = sim.state()
    assert s.contact[0] and s.p_WF[0, 2] == pytest.approx(0.03 + 0.005, abs=0.004)
    # The others that touch stand on the floor, not on the box.
    others = np.flatnonzero(s.contact[1:]) + 1
    assert others.size and np.all(np.abs(s.p_WF[others, 2] - 0.005) < 0.004), s.p_WF


def test_compiled_foot_forces_equal_mj_contact_force():
    """The compiled pyramid decoding equals mj_contactForce.

    The compiled pyramid decoding gives the foot forces that mj_contactForce per contact gives (to
    1e-12 N), during a walk with a turn and a sideways component.
    """
    from hexapod_common.conversions import quat_wxyz_to_xyzw
    from hexapod_vmc.core.gait_planner import GaitPlanner
    from hexapod_vmc.core.measurement import measurement_from_state
    from hexapod_vmc.core.walking_controller import WalkingController

    robot = RobotConfig()
    sim = HexapodSim(robot)
    planner, ctl = GaitPlanner(robot), WalkingController(robot)
    planner.set_command(0.4, 0.3, 0.2, 0.0)
    checked, swinging = 0, 0
    for _ in range(750):
        s = sim.state()
        swinging += not s.contact.all()
        if sim.data.ncon:
            np.testing.assert_allclose(s.f_contact_W, sim._foot_forces_general(), rtol=0,
                                       atol=1e-12)
            checked += 1
        meas = measurement_from_state(s.time, s.q, s.qd, s.p_WB[2],
                                      quat_wxyz_to_xyzw(s.quat_WB), s.v_B, s.w_B, s.contact)
        sim.step(ctl.update(meas, planner.update(meas)).torques)
    assert checked > 700 and swinging > 100        # feet were lifted and put down


def test_foot_forces_with_an_elliptic_cone_use_mj_contact_force():
    """An elliptic friction cone takes the general path and still carries the weight.

    Another friction cone takes the general path (mj_contactForce): standing under a joint PD, the
    ground reaction forces still carry the weight.
    """
    sim = HexapodSim(CFG, SimConfig(initial_drop=0.01))
    sim.model.opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    sim._pyramidal = False          # as the constructor finds it for this model
    q0 = sim.nominal_joint_angles()
    for _ in range(1500):
        s = sim.state()
        sim.step(60.0 * (q0 - s.q) - 0.15 * s.qd)
    s = sim.state()
    assert s.contact.all()
    assert s.f_contact_W[:, 2].sum() == pytest.approx(sum(sim.model.body_mass) * 9.81, rel=1e-3)


def test_friction_parameter_sets_feet_and_floor_and_the_foot_sets_the_contact():
    """SimConfig.friction is the contacts' coefficient; solref is the foot's own (0.004 s).

    MuJoCo mixes the parameters of two geoms of equal priority (the larger friction, the
    mean solref); the feet have priority 1, so their own values apply, as documented.
    """
    for mu in (0.4, 1.3):
        sim = HexapodSim(CFG, SimConfig(friction=mu))
        q0 = sim.nominal_joint_angles()
        for _ in range(100):
            s = sim.state()
            sim.step(60.0 * (q0 - s.q) - 0.15 * s.qd)
        d = sim.data
        assert d.ncon >= 6
        np.testing.assert_allclose(d.contact.friction[:d.ncon, 0], mu)
        np.testing.assert_allclose(d.contact.solref[:d.ncon], [[0.004, 1.0]] * d.ncon)


def test_state_after_a_step_is_current():
    """state() after step(): orientation and foot positions belong to the new qpos."""
    import mujoco

    sim = HexapodSim(CFG)
    rng = np.random.default_rng(2)
    for _ in range(20):
        sim.step(rng.normal(scale=0.5, size=18))
    s = sim.state()
    check = mujoco.MjData(sim.model)
    check.qpos[:], check.qvel[:] = sim.data.qpos, sim.data.qvel
    mujoco.mj_forward(sim.model, check)
    np.testing.assert_allclose(s.R_WB, check.xmat[sim.base_id].reshape(3, 3), atol=1e-12)
    np.testing.assert_allclose(s.p_WF, check.site_xpos[sim.foot_sites], atol=1e-12)


def test_state_stamps_stay_on_the_tick_grid_however_long_the_run():
    """The stamps are tick x 2 ms in whole nanoseconds at any length of run.

    MuJoCo's time is a sum of 1 ms timesteps, which drifts off the 2 ms grid: rounded to
    nanoseconds it first differs at tick 90482 (180.964 s), where the scenario driver, which
    looks tick k up by k x 2 ms, lost every later tick of a 300 s run through the nodes. The
    run is put at tick 90481 with the time those 180962 timesteps sum to, as MuJoCo adds them.
    """
    sim = HexapodSim(config=SimConfig())
    summed = 0.0
    for _ in range(2 * 90481):
        summed += sim.model.opt.timestep
    sim.tick, sim.data.time = 90481, summed
    stamps = []
    for _ in range(3):
        sim.step(np.zeros(18))
        s = sim.state()
        stamps.append(s.stamp_ns)
    assert round(s.time * 1e9) != 90484 * 2_000_000          # MuJoCo's time has drifted
    assert stamps == [90482 * 2_000_000, 90483 * 2_000_000, 90484 * 2_000_000]
    assert sim.reset().stamp_ns == 0


def test_state_reads_mujocos_data_as_copies_that_later_ticks_leave_alone():
    """state() (one compiled read) equals MuJoCo's data read field by field with numpy.

    Bit for bit, after a walk-like random torque sequence: joint angles, rates and torques by
    the joints' addresses, the free joint's pose and velocities (linear in {W}, angular in
    {B}; rotated with numpy's matmul), the feet. Each array is the caller's: a later step
    changes none of them.
    """
    sim = HexapodSim(CFG)
    rng = np.random.default_rng(3)
    for _ in range(30):
        sim.step(rng.normal(scale=0.5, size=18))
    s = sim.state()
    d, r, v = sim.data, sim.root_qpos, sim.root_qvel
    R = d.xmat[sim.base_id].reshape(3, 3)
    want = {"q": d.qpos[sim.qpos_adr], "qd": d.qvel[sim.qvel_adr],
            "tau": d.actuator_force[sim.actuator_ids], "p_WB": d.qpos[r:r + 3],
            "quat_WB": d.qpos[r + 3:r + 7], "R_WB": R, "v_W": d.qvel[v:v + 3],
            "w_B": d.qvel[v + 3:v + 6], "w_W": R @ d.qvel[v + 3:v + 6],
            "v_B": R.T @ d.qvel[v:v + 3], "p_WF": d.site_xpos[sim.foot_sites]}
    for name, value in want.items():
        np.testing.assert_array_equal(getattr(s, name), value, err_msg=name)
    kept = {name: getattr(s, name).copy() for name in want}
    sim.step(rng.normal(scale=0.5, size=18))
    for name, value in kept.items():
        np.testing.assert_array_equal(getattr(s, name), value, err_msg=name)
    assert not np.array_equal(sim.state().q, s.q)


def test_touchdowns_are_logged_with_the_speed_the_foot_arrived_with():
    """A robot dropped from 2 cm: every foot's first contact is logged.

    At about the time a 2 cm fall takes, with nearly no speed over the ground.
    """
    sim = HexapodSim(CFG, SimConfig(initial_drop=0.02))
    sim.log_touchdowns()
    q0 = sim.nominal_joint_angles()
    for _ in range(150):
        s = sim.state()
        sim.step(60.0 * (q0 - s.q) - 0.15 * s.qd)
    first = {}
    for t, leg, speed in sim.touchdowns:
        first.setdefault(int(leg), (t, speed))
    assert sorted(first) == list(range(6))
    for t, speed in first.values():
        assert t == pytest.approx(np.sqrt(2 * 0.02 / 9.81), abs=0.02) and speed < 0.05


def test_a_diverging_tick_is_undone_and_never_restarts_time():
    """A 1e30 N force on the body: the tick is undone, time kept, the push cancelled.

    MuJoCo would otherwise reset the simulation to t = 0 (its auto-reset); the divergence is
    recorded, and the next ticks walk on from the restored state.
    """
    sim = HexapodSim(CFG)
    q0 = sim.nominal_joint_angles()
    for _ in range(50):
        s = sim.state()
        sim.step(60.0 * (q0 - s.q) - 0.15 * s.qd)
    before = sim.state()
    sim.push([1e30, 0.0, 0.0], [0.0, 0.0, 0.0], 1.0)
    sim.step(np.zeros(18))
    after = sim.state()
    assert len(sim.divergences) == 1 and sim.divergences[0][0] == pytest.approx(before.time)
    assert after.time == before.time and after.tick == before.tick
    np.testing.assert_array_equal(after.q, before.q)
    np.testing.assert_array_equal(after.p_WB, before.p_WB)
    assert not sim.data.xfrc_applied.any()              # the push is over
    for _ in range(50):
        s = sim.state()
        sim.step(60.0 * (q0 - s.q) - 0.15 * s.qd)
    s = sim.state()
    assert s.time == pytest.approx(before.time + 0.1) and len(sim.divergences) == 1
    assert np.all(np.isfinite(s.q)) and s.p_WB[2] > 0.1


def test_a_runaway_keeps_diverging_yet_time_goes_on():
    """Ticks that diverge in a row: the start, then the start at rest, then the initial pose.

    With ``runaway_speed`` at 1 rad/s and full torque on every joint, every tick diverges:
    time stays put at each one and never goes back, and the third in a row puts the robot
    back at its initial pose (standing, at rest), so a runaway can never freeze the state.
    """
    sim = HexapodSim(CFG, SimConfig(runaway_speed=1.0))
    start = sim.state()
    q0 = sim.nominal_joint_angles()
    sim.data.qpos[sim.qpos_adr] = q0 + 0.3          # away from the initial pose
    mujoco.mj_forward(sim.model, sim.data)
    moved = sim.state()
    for _ in range(3):
        sim.step(np.full(18, 6.0))      # spins the light legs beyond 1 rad/s in one tick
    reasons = [r for _, r in sim.divergences]
    assert len(reasons) == 3 and all(t == start.time for t, _ in sim.divergences)
    assert "at rest" in reasons[1] and "initial pose" in reasons[2], reasons
    assert all("runaway_speed" in r for r in reasons)
    s = sim.state()
    assert s.time == start.time
    np.testing.assert_allclose(s.q, start.q)
    np.testing.assert_allclose(s.p_WB, start.p_WB)
    assert not np.allclose(moved.q, s.q)
    assert np.all(sim.data.qvel == 0.0)


def test_a_tumbling_robot_never_freezes_the_simulation(tmp_path):
    """A 15 N*m roll push for 0.3 s while walking: the robot tumbles and MuJoCo diverges.

    Its unloaded legs spin; each diverged tick is undone, yet the run reaches its end
    (before, the same diverging tick was retried for the rest of the run) and the body
    never leaves the room.
    """
    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import load_scenario

    path = tmp_path / "tumble.yaml"
    # The thesis profile: at the defaults (ground following, reflexes, capture step) the
    # robot still falls, but MuJoCo does not diverge.
    path.write_text("name: tumble\nduration: 8.0\nsettle_time: 1.0\nprofile: thesis\n"
                    "timeline:\n"
                    "  - {t: 0.0, speed: 0.3, heading: 0.0, turn_rate: 0.0}\noptions:\n"
                    "  pushes: [{t: 3.0, force: [0, 0, 0], torque: [15, 0, 0], "
                    "duration: 0.3}]\n")
    sims: list = []
    metrics, arrays = run_inprocess(load_scenario(path), sim_out=sims)
    sim = sims[0]
    assert metrics["fell"]
    assert sim.divergences, "the push no longer makes MuJoCo diverge: pick a harder one"
    assert len(sim.divergences) <= 5, sim.divergences
    assert sim.data.time == pytest.approx(8.0, abs=0.01)
    assert np.all(np.diff(arrays["t"]) >= 0)
    for key in ("x", "y", "z", "vx", "wx"):
        assert np.all(np.isfinite(arrays[key])), key
    # With runaway_speed 1000 the runaway went undetected for 1.9 s: the body flew 1.4 m
    # up and 5 m away before MuJoCo flagged it; at 300 it is caught during the push.
    assert np.abs(arrays["z"]).max() < 0.5 and np.abs(arrays["x"]).max() < 2.0


def _applied(sim) -> np.ndarray:
    return sim.data.ctrl[sim.actuator_ids].copy()


def test_actuator_delay_applies_the_command_of_n_ticks_before():
    """actuator_delay 6 ms (3 ticks): tick k applies command k - 3 (the first stands in)."""
    sim = HexapodSim(CFG, SimConfig(actuator_delay=0.006))
    commands = [np.full(18, 0.1 * k) for k in range(8)]
    applied = []
    for tau in commands:
        sim.step(tau)
        applied.append(_applied(sim))
    for k, a in enumerate(applied):
        np.testing.assert_array_equal(a, commands[max(0, k - 3)])
    with pytest.raises(ValueError, match="actuator_delay"):
        SimConfig(actuator_delay=0.003)


def test_a_lost_command_leaves_the_last_one_that_arrived():
    """command_loss_rate 0.3: that share of the ticks' commands is lost.

    Drawn per tick in tick order from command_fault_seed (numpy's default_rng); the
    actuators keep the last command that arrived, and the first always arrives.
    """
    cfg = SimConfig(command_loss_rate=0.3, command_fault_seed=7)
    sim = HexapodSim(CFG, cfg)
    draws = np.random.default_rng(7).random(400)
    held, lost = None, 0
    for k in range(400):
        tau = np.full(18, 0.001 * (k + 1))
        sim.step(tau)
        if draws[k] < 0.3 and held is not None:
            lost += 1
        else:
            held = tau
        np.testing.assert_array_equal(_applied(sim), held)
    assert sim.lost_commands == lost and 0.25 * 400 <= lost <= 0.35 * 400


def test_a_stall_loses_its_commands_in_a_row_once_a_period():
    """command_stall_period 0.1 s, command_stall_time 0.02 s: ticks 50-59, 100-109, ... lost."""
    sim = HexapodSim(CFG, SimConfig(command_stall_period=0.1, command_stall_time=0.02))
    for k in range(130):
        sim.step(np.full(18, 0.001 * (k + 1)))
        stalled = k >= 50 and k % 50 < 10
        last_arrived = k - (k % 50 + 1) if stalled else k
        np.testing.assert_array_equal(_applied(sim), np.full(18, 0.001 * (last_arrived + 1)))
    assert sim.lost_commands == 20
    sim.reset()
    assert sim.lost_commands == 0
    for bad, match in (({"command_stall_period": 0.1, "command_stall_time": 0.1},
                        "'command_stall_time' = 0.1 s must be shorter"),
                       ({"command_stall_period": 0.101}, "'command_stall_period' = 0.101"),
                       ({"command_stall_time": 0.003}, "'command_stall_time' = 0.003")):
        with pytest.raises(ValueError, match=match):
            SimConfig(**bad)


def test_actuator_lag_follows_a_torque_step_as_a_first_order_system():
    """A 1 N*m step through a 5 ms lag: after t, 1 - exp(-t / 5 ms) of it, per physics step."""
    sim = HexapodSim(CFG, SimConfig(actuator_time_constant=0.005))
    sim.step(np.zeros(18))
    dt = sim.model.opt.timestep
    for k in range(1, 11):
        sim.step(np.ones(18))
        expected = 1.0 - np.exp(-k * sim.config.substeps * dt / 0.005)
        np.testing.assert_allclose(_applied(sim), expected, rtol=1e-12)


def test_torque_speed_curve_limits_driving_torque_only():
    """At half the no-load speed a joint driven along its motion gets half the limit.

    A torque against the motion (braking) keeps the full limit.
    """
    sim = HexapodSim(CFG, SimConfig(actuator_no_load_speed=20.0))
    d = sim.data
    qd = np.zeros(18)
    qd[0], qd[1] = 10.0, 10.0                      # half the no-load speed
    d.qvel[sim.qvel_adr] = qd
    tau = np.zeros(18)
    tau[0], tau[1] = 6.0, -6.0                     # driving, braking
    sim._actuate(tau)
    assert _applied(sim)[0] == pytest.approx(0.5 * CFG.torque_limit, rel=1e-12)
    assert _applied(sim)[1] == -6.0


def test_a_walk_with_a_plausible_actuator_still_walks(tmp_path):
    """8 s at 0.2 m/s with a 4 ms delay, a 2 ms lag and a 30 rad/s torque-speed curve.

    With a 5 ms lag it falls, at 3.8 s (at 3.3 s with the landing's defaults before
    2026-12-20); the thesis walks with a 2 ms delay and a 1 ms lag are in
    test_sensors.test_thesis_walks_with_actuator_models.
    """
    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import load_scenario

    path = tmp_path / "actuated.yaml"
    path.write_text("""
name: actuated
duration: 8.0
settle_time: 1.0
timeline:
  - {t: 0.0, speed: 0.2, heading: 0.0, turn_rate: 0.0}
simulator: {actuator_delay: 0.004, actuator_time_constant: 0.002,
            actuator_no_load_speed: 30.0}
""")
    m, _ = run_inprocess(load_scenario(path))
    assert not m["fell"], m["fell_at"]
    assert m["speed_mean"] == pytest.approx(0.2, rel=0.10)
