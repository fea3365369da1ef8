"""Terrain courses (hexapod_sim.terrain): their shape in MuJoCo, and walks over them.

The shapes are checked by casting rays down onto the compiled model (mj_ray) and comparing
with the courses' geometry (heights, tan(angle) slopes); the walks run in-process at 0.3
m/s (deterministic, seeded rough ground) with the planner's defaults: ground following, the
swing reflexes, a 4.5 cm step and the capture step (config/gait_planner_terrain.yaml, for
command lines of before, sets the same values).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from scenario_runs import fetch, prefetch
import yaml

from hexapod_bringup.scenario.metrics import derived
from hexapod_common.robot_config import RobotConfig
from hexapod_sim.simulator import HexapodSim, SimConfig
from hexapod_sim.terrain import MIN_THICKNESS
from hexapod_vmc.core.gait_planner import GaitParams

pytestmark = pytest.mark.walk


def ground(sim: HexapodSim, x: float, y: float = 0.0) -> float:
    """Height [m] of the first solid below (x, y) (the robot's own geoms excluded)."""
    m, d = sim.model, sim.data
    robot = m.body("base_link").id
    hit = np.zeros(1, np.int32)
    dist = mujoco.mj_ray(m, d, np.array([x, y, 2.0]), np.array([0.0, 0.0, -1.0]), None, 1,
                         robot, hit)
    assert dist >= 0, (x, y)
    return 2.0 - dist


def course(**kw) -> HexapodSim:
    return HexapodSim(RobotConfig(), SimConfig(**kw))


@pytest.mark.parametrize("kind, kw, profile", [
    ("step_up", {"terrain_height": 0.04}, [(0.55, 0.0), (0.65, 0.04), (3.5, 0.04), (3.7, 0.0)]),
    ("obstacle", {"terrain_height": 0.03, "terrain_length": 0.1},
     [(0.58, 0.0), (0.62, 0.03), (0.68, 0.03), (0.72, 0.0)]),
    ("stairs", {"terrain_height": 0.03, "terrain_length": 0.3},
     [(0.55, 0.0), (0.7, 0.03), (1.0, 0.06), (1.3, 0.09), (3.0, 0.09)]),
    ("slope", {"terrain_angle": math.radians(15), "terrain_length": 1.0},
     [(0.55, 0.0), (0.8, 0.2 * math.tan(math.radians(15))),
      (1.2, 0.6 * math.tan(math.radians(15))), (2.0, math.sin(math.radians(15))),
      (3.0, math.sin(math.radians(15)) - (3.0 - 0.6 - math.cos(math.radians(15)) - 1.0)
       * math.tan(math.radians(15)))]),
])
def test_a_course_has_the_shape_its_parameters_give(kind, kw, profile):
    sim = course(terrain=kind, **kw)
    for x, z in profile:
        assert ground(sim, x) == pytest.approx(z, abs=1e-6), (kind, x)
        assert ground(sim, x, 0.9) == pytest.approx(z, abs=1e-6), (kind, x)     # 2 m wide


def test_a_step_down_starts_on_its_platform():
    sim = course(terrain="step_down", terrain_height=0.04)
    assert ground(sim, 0.0) == pytest.approx(0.04) and ground(sim, 0.7) == pytest.approx(0.0)
    assert sim.state().p_WB[2] == pytest.approx(course().state().p_WB[2] + 0.04)


def test_a_cross_slope_rises_to_the_left_and_the_robot_starts_on_it_parallel():
    a = math.radians(10)
    sim = course(terrain="cross_slope", terrain_angle=a, terrain_length=2.0)
    level = 1.0 * math.tan(a)                           # half of the 2 m width, on the floor
    for x in (-0.9, 0.0, 1.5, 2.5):
        for y in (-0.9, -0.3, 0.0, 0.4, 0.9):
            assert ground(sim, x, y) == pytest.approx(level + y * math.tan(a), abs=1e-6)
    assert ground(sim, 2.7) == pytest.approx(0.0)       # it ends at terrain_start + length
    s = sim.state()
    w, x, _, _ = s.quat_WB
    assert 2 * math.atan2(x, w) == pytest.approx(a)     # rolled parallel to it
    assert s.p_WB[2] > level + 0.15


def test_every_solid_of_a_course_is_thick():
    """Fast feet meet faces and tops at least MIN_THICKNESS deep, never a thin shell."""
    for kind in ("step_up", "step_down", "stairs", "obstacle", "slope", "cross_slope"):
        m = course(terrain=kind).model
        boxes = [g for g in range(m.ngeom) if m.geom(g).name.startswith("course_")]
        assert boxes, kind
        for g in boxes:
            assert 2 * m.geom_size[g, 2] >= MIN_THICKNESS - 1e-12, (kind, m.geom(g).name)
    assert MIN_THICKNESS >= 0.1


def test_rough_ground_is_seeded_and_within_its_amplitude():
    def heights(seed):
        sim = course(terrain="rough", terrain_height=0.02, terrain_length=2.0,
                     terrain_seed=seed)
        return np.array([ground(sim, x, y) for x in np.linspace(0.9, 2.3, 15)
                         for y in np.linspace(-0.5, 0.5, 5)])

    a, b, c = heights(3), heights(3), heights(4)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 0.005                  # another seed, other ground
    for h in (a, c):                                    # +-2 cm about a 2 cm mean level
        assert h.min() >= -1e-9 and h.max() <= 0.04 + 1e-9
        assert 0.01 <= h.mean() <= 0.03 and h.std() >= 0.003


def test_a_bad_terrain_is_refused_with_its_name():
    with pytest.raises(ValueError, match="parameter 'terrain' = 'moon' must be one of"):
        SimConfig(terrain="moon")


def walk(args):
    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import Scenario, Segment, Step

    duration, sim_kw, plan_kw = args
    speed, heading = plan_kw.pop("speed", 0.3), plan_kw.pop("heading", 0.0)
    sc = Scenario(name="terrain", description="", duration=duration, settle_time=2.0,
                  segments=(Segment(0.0, {"speed": Step(speed), "heading": Step(heading),
                                          "turn_rate": Step(0.0)}),),
                  simulator=SimConfig(**sim_kw),
                  planner=dataclasses.replace(GaitParams(), **plan_kw))
    sims = []
    m, a = run_inprocess(sc, sim_out=sims, score_estimator=False)
    sim, planner = sims
    feet = [sim.data.site_xpos[sim.model.site(f"{leg}_foot").id].copy()
            for leg in sim.robot.leg_names]
    r = planner.reflexes
    m["reflexes"] = {"stubs": r.stubs, "early": r.early, "searching": r.searching_ticks}
    return m, a, np.array(feet)


TERRAIN_FILE = Path(__file__).resolve().parent.parent / "config" / "gait_planner_terrain.yaml"


def terrain_settings() -> dict:
    """Return the planner settings of config/gait_planner_terrain.yaml (GaitParams names)."""
    data = yaml.safe_load(TERRAIN_FILE.read_text())["/**/gait_planner"]["ros__parameters"]
    dataclasses.replace(GaitParams(), **data)        # every name is a planner parameter
    return data


SLOPE = math.radians(15)
CROSS = math.radians(10)


WALKS = {"rough": (22.0, {"terrain": "rough", "terrain_height": 0.02,
                          "terrain_length": 7.5, "terrain_seed": 0}, {}),
         "step_down": (12.0, {"terrain": "step_down", "terrain_height": 0.04}, {}),
         "slope": (17.0, {"terrain": "slope", "terrain_angle": SLOPE,
                          "terrain_length": 1.0}, {}),
         "cross_slope": (12.0, {"terrain": "cross_slope", "terrain_angle": CROSS,
                                "terrain_length": 4.0}, {}),
         "step_up": (10.0, {"terrain": "step_up", "terrain_height": 0.04}, {}),
         "obstacle": (10.0, {"terrain": "obstacle", "terrain_height": 0.03,
                             "terrain_length": 0.1}, {}),
         "stairs": (12.0, {"terrain": "stairs", "terrain_height": 0.03,
                           "terrain_length": 0.3, "terrain_steps": 3}, {}),
         "flat_terrain": (8.0, {}, {}),
         "flat_terrain_sideways": (8.0, {}, {"speed": 0.2, "heading": math.pi / 2})}
# In the session's background pool (scenario_runs), beside the tests that need no walk.
prefetch("terrain", walk, WALKS, seconds=lambda job: job[0])


@pytest.fixture(scope="module")
def walks() -> dict:
    return fetch("terrain")


def test_20_s_of_rough_ground_of_2_cm_at_0_3_m_s(walks):
    m, a, feet = walks["rough"]
    x_end = float(a["x"][-1])
    assert not m["fell"], m["fell_at"]
    assert m["speed_mean"] == pytest.approx(0.3, rel=0.15)
    assert x_end >= 0.6 + 20 * 0.3 * 0.95          # 20 s on the rough part, still on it
    assert x_end <= 0.6 + 7.5 - 0.3
    assert np.ptp(feet[:, 2]) >= 0.005              # the feet stand at different heights


def test_a_4_cm_step_down_at_0_3_m_s(walks):
    m, a, _ = walks["step_down"]
    assert not m["fell"], m["fell_at"]
    assert m["speed_mean"] == pytest.approx(0.3, rel=0.15)
    assert a["x"][-1] >= 2.0                        # well past the edge at 0.6 m


def test_a_15_degree_slope_up_and_down_at_0_3_m_s(walks):
    """A 1 m ramp up, a 1 m plateau, a 1 m ramp down: no fall, the far side reached.

    The body follows the slope (ground_following, slope_following 1): nose up on the way
    up, level on the plateau, nose down on the way down.
    """
    m, a, _ = walks["slope"]
    assert not m["fell"], m["fell_at"]
    run = math.cos(SLOPE)
    far = 0.6 + 2 * run + 1.0 + 0.3
    assert a["x"].max() >= far
    t, x, pitch = a["t"], a["x"], derived(a)["pitch"]
    up = (x > 0.6 + 0.4) & (x < 0.6 + run - 0.3)
    down = (x > 0.6 + run + 1.0 + 0.4) & (x < 0.6 + 2 * run + 1.0 - 0.3)
    top = (x > 0.6 + run + 0.4) & (x < 0.6 + run + 0.6)
    assert up.sum() > 100 and down.sum() > 100 and top.sum() > 50, t[-1]
    band = GaitParams().slope_deadband
    assert np.median(pitch[up]) == pytest.approx(-(SLOPE - band), abs=0.02)  # nose up < 0
    assert np.median(pitch[down]) == pytest.approx(SLOPE - band, abs=0.02)
    assert abs(np.median(pitch[top])) <= 0.04
    assert m["speed_mean"] == pytest.approx(0.3, rel=0.1)


def test_a_10_degree_cross_slope_at_0_3_m_s(walks):
    """3 m along a slope rising to the left: no fall, the far side, on its line."""
    m, a, _ = walks["cross_slope"]
    assert not m["fell"], m["fell_at"]
    assert a["x"].max() >= 2.7
    assert np.abs(a["y"]).max() <= 0.15             # the heading hold keeps its line
    after = a["t"] >= 2.0
    band = GaitParams().slope_deadband
    assert np.median(derived(a)["roll"][after]) == pytest.approx(CROSS - band, abs=0.02)
    assert m["speed_mean"] == pytest.approx(0.3, rel=0.15)


def test_the_defaults_are_the_terrain_settings_and_the_terrain_file_changes_nothing():
    assert terrain_settings() == {"ground_following": True, "terrain_reflexes": True,
                                  "step_height": 0.045}
    assert dataclasses.replace(GaitParams(), **terrain_settings()) == GaitParams()


@pytest.mark.parametrize("course, far", [
    ("step_up", 0.6 + 1.5),                      # 1.5 m onto the 4 cm step
    ("obstacle", 0.6 + 0.1 + 0.8),               # 0.8 m past the 3 cm strip
    ("stairs", 0.6 + 3 * 0.3 + 0.8),             # three 3 cm stairs, 0.8 m past the top
    ("step_down", 0.6 + 1.5),                    # 1.5 m below the 4 cm step
])
def test_steps_an_obstacle_and_stairs_at_0_3_m_s_at_the_defaults(walks, course, far):
    """No fall, the far side reached, the mean speed within 15 % of the command's."""
    m, a, _ = walks[course]
    assert not m["fell"], m["fell_at"]
    assert m["speed_mean"] == pytest.approx(0.3, rel=0.15)
    assert a["x"].max() >= far


def test_the_toe_stub_reflex_acts_on_the_step_and_never_on_flat_ground(walks):
    assert walks["step_up"][0]["reflexes"]["stubs"] >= 1
    for flat in ("flat_terrain", "flat_terrain_sideways"):
        m = walks[flat][0]
        assert m["reflexes"]["stubs"] == 0 and m["reflexes"]["early"] == 0, flat


@pytest.mark.parametrize("flat, speed", [("flat_terrain", 0.3),
                                         ("flat_terrain_sideways", 0.2)])
def test_on_flat_ground_the_defaults_keep_the_commanded_speed(walks, flat, speed):
    """Lift first holds each swing foot for a moment: forward and sideways, within 3 %."""
    m, _, _ = walks[flat]
    assert not m["fell"], m["fell_at"]
    assert m["speed_mean"] == pytest.approx(speed, rel=0.03)
