"""The body's gains follow the robot's mass (core/gain_scaling.py; issue 36).

The thesis hexapod keeps the thesis' gains exactly. A body of another mass gets the thesis
robot's gains per kilogram (the masses taken from the descriptions' fields here). Walking,
a hexapod of twice the body mass stands and walks within 1.5 mm of the thesis hexapod's
height with the scaled gains, and sits 2 cm lower with the gains as given.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from hexapod_common.robot_config import RobotConfig, load_robot_config
from hexapod_vmc.core.body_hold import HoldGains
from hexapod_vmc.core.gain_scaling import GainScaling
from hexapod_vmc.core.stance_controller import StanceGains
from hexapod_vmc.core.walking_controller import WalkingController

REPO = Path(__file__).resolve().parent.parent


def heavy_robot(folder: Path) -> Path:
    """Write config/robot.yaml with twice its body mass into ``folder``; return the file."""
    text = yaml.safe_load((REPO / "config" / "robot.yaml").read_text())
    text["robot"]["body_mass"] *= 2.0
    path = folder / "heavy.yaml"
    path.write_text(yaml.safe_dump(text))
    return path


def test_the_thesis_hexapod_keeps_the_thesis_gains_exactly():
    ctl = WalkingController(RobotConfig())
    assert ctl.stance.gains == StanceGains()
    assert ctl.hold.gains == HoldGains()
    assert ctl.mass_ratio == 1.0


SPRINGS_AND_DAMPERS = ("b_x", "b_y", "k_z", "b_z", "f_weight", "k_roll", "b_roll", "k_pitch",
                       "b_pitch", "b_yaw")


def test_a_heavier_body_gets_gains_per_kilogram_as_the_thesis_robots(tmp_path):
    """Every spring, damper and f_weight per kg of total mass as the thesis hexapod's.

    The masses from the descriptions' fields: the height mode keeps its natural frequency
    and damping ratio, f_weight its share of m g; the bounds stay as given; off, all do.
    """
    fields = yaml.safe_load(heavy_robot(tmp_path).read_text())["robot"]
    robot = load_robot_config(tmp_path / "heavy.yaml")
    mass = fields["body_mass"] + len(fields["leg_names"]) * fields["leg_mass"]
    ref = yaml.safe_load((REPO / "config" / "robot.yaml").read_text())["robot"]
    ref_mass = ref["body_mass"] + len(ref["leg_names"]) * ref["leg_mass"]
    given, hold = StanceGains(), HoldGains()
    ctl = WalkingController(robot)
    got = ctl.stance.gains
    for name in SPRINGS_AND_DAMPERS:
        assert getattr(got, name) / mass == pytest.approx(getattr(given, name) / ref_mass,
                                                          rel=1e-12), name
    for name in ("k_path", "k_heading"):
        assert getattr(ctl.hold.gains, name) / mass == pytest.approx(
            getattr(hold, name) / ref_mass, rel=1e-12), name
    assert math.sqrt(got.k_z / mass) == pytest.approx(math.sqrt(given.k_z / ref_mass),
                                                      rel=1e-12)
    assert got.b_z / (2 * math.sqrt(got.k_z * mass)) == pytest.approx(
        given.b_z / (2 * math.sqrt(given.k_z * ref_mass)), rel=1e-12)
    assert got.min_foot_force == given.min_foot_force
    assert ctl.hold.gains.max_path_error == hold.max_path_error
    off = WalkingController(robot, scaling=GainScaling(enabled=False))
    assert off.stance.gains == given and off.hold.gains == hold


def test_a_scaled_gain_beyond_its_range_is_refused_naming_the_ratio(tmp_path):
    """A 100 kg body (26.4 times the mass): k_z 5000 N/m becomes 132000, beyond its 1e5."""
    text = yaml.safe_load((REPO / "config" / "robot.yaml").read_text())
    text["robot"]["body_mass"] = 100.0
    path = tmp_path / "heavy.yaml"
    path.write_text(yaml.safe_dump(text))
    robot = load_robot_config(path)
    ratio = (100.0 + 6 * text["robot"]["leg_mass"]) / 3.8
    with pytest.raises(ValueError, match=r"parameter 'k_z' = 13\d{4}.*outside its range.*"
                                         r"times this robot's mass over the thesis "
                                         rf"hexapod's, {ratio:.4g} \(scaling.enabled false"):
        WalkingController(robot, StanceGains(k_z=5000.0))
    WalkingController(robot)                            # the declared gains fit


@pytest.mark.walk
def test_a_hexapod_of_twice_the_body_mass_stands_and_walks_at_the_thesis_robots_height(
        tmp_path):
    """2 s standing, then 0.2 m/s: the mean height standing and walking (after 3 s).

    With the scaled gains within 1.5 mm of the thesis hexapod's in the same scenario; with
    the gains as given (scaling off) more than 15 mm lower (it carries twice the weight on
    the same spring and f_weight). It walks 0.2 m/s +-10 % either way, without a fall.
    """
    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import load_scenario

    heavy = heavy_robot(tmp_path)

    def run(robot: str, scaled: bool) -> tuple[float, float]:
        path = tmp_path / "walk.yaml"
        path.write_text(f"name: heavy\nrobot: {robot}\nduration: 8.0\nsettle_time: 3.0\n"
                        "timeline:\n  - {t: 0.0, speed: 0.0, heading: 0.0, turn_rate: 0.0}\n"
                        "  - {t: 2.0, speed: 0.2, heading: 0.0, turn_rate: 0.0}\n")
        metrics, a = run_inprocess(load_scenario(path), score_estimator=False,
                                   scaling=GainScaling(enabled=scaled))
        assert not metrics["fell"]
        assert metrics["speed_mean"] == pytest.approx(0.2, rel=0.10)
        t, z = np.asarray(a["t"]), np.asarray(a["z"])
        return float(z[(t > 1.0) & (t < 2.0)].mean()), float(z[t > 3.0].mean())

    thesis = run("hexapod", True)
    scaled, given = run(str(heavy), True), run(str(heavy), False)
    for k in range(2):          # standing, walking
        assert abs(scaled[k] - thesis[k]) < 0.0015, (scaled, thesis)
        assert thesis[k] - given[k] > 0.015, (given, thesis)



def test_the_thesis_hexapod_balances_with_the_thesis_pendulum_model_exactly():
    from hexapod_vmc.core.pendulum_balance import BalanceParams, lqr_gains

    ctl = WalkingController(RobotConfig(), balance=BalanceParams(enabled=True))
    assert ctl.balancer.params == BalanceParams(enabled=True)
    assert np.array_equal(ctl.balancer.K, lqr_gains(BalanceParams(enabled=True)))


@pytest.mark.walk
def test_a_body_three_times_as_heavy_balances_the_pendulum_as_the_thesis_robot_does(
        tmp_path, monkeypatch):
    """Fig. 6-5 (0.2 m/s with the pendulum on the back) on a body of 3 times the mass.

    With eq. 6.1's model mass, force limit and force weight scaled (scaled_balance) the
    pendulum's peak angle is within 5 % of the thesis hexapod's (2026-12-25: 0.0403 rad
    against 0.0400). With the body's gains scaled but the pendulum model as given (its
    3.8 kg pushes the real body too softly) the peak grows by more than a quarter (0.063).
    Neither falls.
    """
    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import load_scenario
    from hexapod_vmc.core import walking_controller

    text = yaml.safe_load((REPO / "config" / "robot.yaml").read_text())
    text["robot"]["body_mass"] *= 3.0
    (tmp_path / "heavy.yaml").write_text(yaml.safe_dump(text))
    base = (REPO / "config" / "scenarios" / "fig6_5_pendulum_straight.yaml").read_text()

    def peak(robot: str) -> float:
        path = tmp_path / "pendulum.yaml"
        path.write_text(base.replace("name: fig6_5_pendulum_straight",
                                     f"name: pendulum\nrobot: {robot}"))
        metrics, a = run_inprocess(load_scenario(path), score_estimator=False)
        assert not metrics["fell"]
        return float(np.abs(np.asarray(a["pendulum"])).max())

    thesis = peak("hexapod")
    scaled = peak(str(tmp_path / "heavy.yaml"))
    monkeypatch.setattr(walking_controller, "scaled_balance", lambda params, ratio: params)
    given = peak(str(tmp_path / "heavy.yaml"))
    assert scaled == pytest.approx(thesis, rel=0.05), (scaled, thesis)
    assert given > 1.25 * thesis, (given, thesis)
