"""Scenario files: every shipped file parses; bad files get errors naming the line and key."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from hexapod_bringup.scenario.spec import Ramp, ScenarioError, Sine, load_scenario
from hexapod_sim.simulator import SimConfig
from hexapod_vmc.core.gait_planner import GaitParams

REPO = Path(__file__).resolve().parent.parent
SCENARIOS = sorted((Path(__file__).resolve().parent.parent / "config" / "scenarios")
                   .glob("*.yaml"))


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_shipped_scenarios_parse(path):
    sc = load_scenario(path)
    assert sc.name == path.stem and sc.duration > 0 and sc.segments[0].t == 0.0
    assert sc.description


def write(tmp_path, text: str) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("text, message", [
    ("duration: 5\ntimeline:\n  - {t: 0, speed: 0.2}\nspeeed: 3\n",
     r"bad.yaml:4: 'speeed': unknown key"),
    ("duration: -1.0\ntimeline:\n  - {t: 0, speed: 0.2}\n",
     r"bad.yaml:1: 'duration': must be > 0.0, got -1.0"),
    ("duration: ten\ntimeline:\n  - {t: 0, speed: 0.2}\n",
     r"bad.yaml:1: 'duration': must be a number, got 'ten'"),
    ("duration: 5\ntimeline:\n  - {t: 0, speed: 0.2}\n  - {t: 2, sped: 0.4}\n",
     r"bad.yaml:4: 'timeline\[1\].sped': unknown key"),
    ("duration: 5\ntimeline:\n  - {t: 0, speed: 0.2}\n  - {t: 0, speed: 0.4}\n",
     r"bad.yaml:4: 'timeline\[1\].t': must be later than the previous segment"),
    ("duration: 5\ntimeline:\n  - {t: 0, turn_rate: {sine: {amplitude: 1}}}\n",
     r"bad.yaml:3: 'timeline\[0\].turn_rate.sine': needs 'frequency'"),
    ("duration: 5\ntimeline:\n  - {t: 0}\noptions:\n  balance: yes please\n",
     r"bad.yaml:5: 'options.balance': must be true or false"),
    ("duration: 5\ntimeline:\n  - {t: 0}\noptions:\n  balance: true\n",
     r"bad.yaml:5: 'options.balance': needs the pendulum: set simulator.pendulum: true"),
    ("duration: 5\ntimeline:\n  - {t: 0}\noptions:\n  pendulum: true\n",
     r"bad.yaml:5: 'options.pendulum': unknown key; known: "
     r"\['balance', 'estimator', 'pushes', 'track'\]"),
    ("duration: 5\ntimeline:\n  - {t: 0}\nsimulator:\n  frictoin: 0.5\n",
     r"bad.yaml:5: 'simulator': simulator.: unknown key\(s\) \['frictoin'\]"),
    ("duration: 5\ntimeline:\n  - {t: 0}\nsimulator: {friction: 9.0}\n",
     r"bad.yaml:4: 'simulator': parameter 'simulator.friction' = 9.0 is outside its range"),
    ("duration: 5\ntimeline:\n  - {t: 0}\nplanner: {max_speed: fast}\n",
     r"bad.yaml:4: 'planner': parameter 'planner.max_speed' = 'fast' must be a number"),
    ("duration: 5\ntimeline:\n  - {t: 0}\nplanner: {stance_time: -1.0}\n",
     r"bad.yaml:4: 'planner': parameter 'planner.stance_time' = -1.0 is outside its range"),
    ("duration: 5\ntimeline:\n  - {t: 0}\noptions:\n"
     "  pushes: [{t: 1, force: [1, 2], duration: 0.1}]\n",
     r"bad.yaml:5: 'options.pushes\[0\].force': must be a list of 3 numbers"),
    ("timeline:\n  - {t: 0}\n", r"bad.yaml:1: 'duration': is required"),
    # Found by a hostile-but-fair user: each used to crash, write elsewhere or pass silently.
    ("duration: 1.0\nsettle_time: 1.5\ntimeline:\n  - {t: 0}\n",
     r"bad.yaml:2: 'settle_time': 1.5 s leaves nothing to measure in a duration of 1.0 s"),
    ("name: ../../x\nduration: 5\ntimeline:\n  - {t: 0}\n",
     r"bad.yaml:1: 'name': '../../x' must be letters, digits"),
    ("duration: 5\nduration: 6\ntimeline:\n  - {t: 0}\n",
     r"bad.yaml:2: 'duration': appears twice \(first on line 1\)"),
    ("duration: 5\ntimeline:\n  - {t: 0, speed: 5.0}\n",
     r"'timeline\[0\].speed': 5.0 is beyond the planner's limit 0.8"),
    # 0.6 m/s sideways: within max_speed, beyond the envelope's 0.4 m/s there.
    ("duration: 5\ntimeline:\n  - {t: 0}\n  - {t: 1, speed: 0.6, heading: 1.5708}\n",
     r"bad.yaml:4: 'timeline\[1\]': speed 0.600 m/s at t = 1.00 s \(heading 1.571 rad, "
     r"turn rate 0.000 rad/s\) is beyond the planner's command envelope there, 0.400 m/s"),
    ("duration: 5\ntimeline:\n  - {t: 0, heading: 90}\n",
     r"'timeline\[0\].heading': 90.0 is beyond \+-2 pi: headings are in radians"),
    ("duration: 5\ntimeline:\n  - {t: 0}\n  - {t: 7, speed: 0.2}\n",
     r"bad.yaml:4: 'timeline\[1\].t': 7.0 s is not before the end"),
    ("duration: 5\ntimeline:\n  - {t: 0, speed: {ramp_to: -5.0, over: 1.0}}\n",
     r"'timeline\[0\].speed': must be >= 0"),
    ("duration: 5\ntimeline:\n  - {t: 0}\noptions:\n"
     "  pushes: [{t: 9, force: [0, 20, 0], duration: 0.1}]\n",
     r"'options.pushes\[0\].t': 9.0 s is not before the end"),
    ("duration: 5\ntimeline:\n  - {t: 0}\noptions:\n"
     "  pushes: [{t: 1, force: [0, 20, 0], duration: 0.1, walk_state: 7}]\n",
     r"'options.pushes\[0\].walk_state': must be <= 6.0, got 7.0"),
    ("duration: 5\ntimeline:\n  - {t: 0}\noptions:\n"
     "  pushes: [{t: 1, force: [0, 20, 0], duration: 0.1, walk_state: 2.5}]\n",
     r"'options.pushes\[0\].walk_state': 2.5 is not a walk state number"),
])
def test_bad_scenario_names_line_and_key(tmp_path, text, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario(write(tmp_path, text))


def test_a_number_in_exponent_form_is_a_number(tmp_path):
    """YAML 1.1 reads 1.0e12 (no sign in the exponent) as text; here it is a number."""
    sc = load_scenario(write(tmp_path, "duration: 1.0e1\ntimeline:\n  - {t: 0}\n"))
    assert sc.duration == 10.0


def test_an_unwritable_out_folder_stops_the_run_before_it_starts(tmp_path, capsys):
    from hexapod_bringup.scenario.cli import main

    blocker = tmp_path / "a_file"
    blocker.write_text("")
    code = main(["run", str(SCENARIOS[0]), "--out", str(blocker / "results"), "--quiet"])
    assert code == 2
    assert "--out" in capsys.readouterr().err and not (blocker.parent / "results").exists()


def test_unreadable_files_are_named(tmp_path):
    with pytest.raises(ScenarioError, match=r": cannot read: Is a directory"):
        load_scenario(tmp_path)
    bad = tmp_path / "latin1.yaml"
    bad.write_bytes("name: caf\xe9\n".encode("latin-1"))
    with pytest.raises(ScenarioError, match=r"latin1.yaml: not UTF-8 text"):
        load_scenario(bad)


def test_timeline_steps_ramps_and_sines(tmp_path):
    sc = load_scenario(write(tmp_path, """
duration: 10
timeline:
  - {t: 0, speed: 0.2, heading: 0.3, turn_rate: 0.0}
  - {t: 2, speed: {ramp_to: 0.6, over: 2.0}}
  - {t: 6, turn_rate: {sine: {amplitude: 0.2, frequency: 0.25}}}
"""))
    tl = sc.timeline()
    assert tl.command(1.0) == (0.2, 0.3, 0.0)
    assert tl.command(3.0)[0] == pytest.approx(0.4)          # half way up the ramp
    assert tl.command(5.0) == (pytest.approx(0.6), 0.3, 0.0)  # held after the ramp
    speed, heading, turn = tl.command(7.0)                    # sine: 0.2 sin(2 pi 0.25 * 1)
    assert speed == pytest.approx(0.6) and heading == 0.3
    assert turn == pytest.approx(0.2 * math.sin(2 * math.pi * 0.25 * 1.0))
    assert tl.is_constant(0) and not tl.is_constant(1)
    assert sc.segments[1].values["speed"] == Ramp(to=0.6, over=2.0)
    assert sc.segments[2].values["turn_rate"] == Sine(amplitude=0.2, frequency=0.25)


def test_simulator_and_planner_sections_are_the_nodes_parameters(tmp_path):
    """The simulator and planner sections give the declared dataclasses.

    The sections give the declared dataclasses, the defaults elsewhere; a list of boxes becomes
    rows of six.
    """
    sc = load_scenario(write(tmp_path, """
duration: 5
timeline:
  - {t: 0, speed: 0.2}
simulator: {friction: 0.6, pendulum: true, terrain_boxes: [[1, 0, 0, 0.1, 0.5, 0.01]]}
planner: {accel_limit: 0.2}
"""))
    assert sc.simulator == SimConfig(friction=0.6, pendulum=True,
                                     terrain_boxes=((1.0, 0.0, 0.0, 0.1, 0.5, 0.01),))
    assert sc.planner == GaitParams(accel_limit=0.2)
    assert load_scenario(write(tmp_path, "duration: 2\ntimeline:\n  - {t: 0}\n")).planner == \
        GaitParams()


def test_a_profile_is_the_planners_base_and_its_section_overrides_it(tmp_path):
    """``profile: thesis`` loads config/profiles/thesis.yaml under the planner section."""
    thesis = yaml.safe_load((REPO / "config/profiles/thesis.yaml").read_text())[
        "/**/gait_planner"]["ros__parameters"]
    sc = load_scenario(write(tmp_path, "duration: 2\nprofile: thesis\ntimeline:\n"
                                       "  - {t: 0}\nplanner: {step_height: 0.04}\n"))
    assert sc.profile == "thesis"
    assert sc.planner == GaitParams(**{**thesis, "step_height": 0.04})
    assert not sc.planner.ground_following and sc.planner.capture_gain == 0.0
    with pytest.raises(ScenarioError, match=r":2: 'profile': 'robust' is no profile; known: "
                                            r"thesis"):
        load_scenario(write(tmp_path, "duration: 2\nprofile: robust\ntimeline:\n"
                                      "  - {t: 0}\n"))


def test_an_old_file_beyond_the_defaults_envelope_is_told_to_name_the_thesis_profile(tmp_path):
    """Before 2026-12-23 a file without a profile walked the thesis profile's envelope.

    A command within that envelope but beyond the defaults' is refused with the change
    named; with ``profile: thesis`` the same file loads; beyond both, no such hint.
    """
    old = "duration: 5\ntimeline:\n  - {t: 0}\n  - {t: 1, speed: 0.43, heading: 1.5708}\n"
    with pytest.raises(ScenarioError, match=r"0.400 m/s .*add 'profile: thesis' to keep "
                                            r"that walk"):
        load_scenario(write(tmp_path, old))
    assert load_scenario(write(tmp_path, "profile: thesis\n" + old)).profile == "thesis"
    turn = "duration: 5\ntimeline:\n  - {t: 0, turn_rate: 1.2}\n"
    with pytest.raises(ScenarioError, match=r"1.2 is beyond the planner's limit 1.0 .*add "
                                            r"'profile: thesis'"):
        load_scenario(write(tmp_path, turn))
    with pytest.raises(ScenarioError) as beyond_both:
        load_scenario(write(tmp_path, "duration: 5\ntimeline:\n  - {t: 0}\n"
                                      "  - {t: 1, speed: 0.6, heading: 1.5708}\n"))
    assert "profile" not in str(beyond_both.value)


def test_every_thesis_scenario_loads_the_thesis_profile():
    for path in sorted((REPO / "config" / "scenarios").glob("*.yaml")):
        assert load_scenario(path).profile == "thesis", path.name


def test_a_ramp_goes_on_through_segments_that_set_other_inputs(tmp_path):
    sc = load_scenario(write(tmp_path, """
duration: 10
timeline:
  - {t: 0, speed: {ramp_to: 0.4, over: 4.0}, heading: 0.0, turn_rate: 0.0}
  - {t: 0.5, turn_rate: 0.75}
"""))
    tl = sc.timeline()
    assert tl.command(2.0) == (pytest.approx(0.2), 0.0, 0.75)
    assert tl.command(6.0) == (pytest.approx(0.4), 0.0, 0.75)
    assert not tl.is_constant(1)


def test_a_push_at_a_gait_phase_is_refused_by_the_ros_backend(tmp_path):
    """The driver would stamp it from a gait command after the simulator may have passed it."""
    from hexapod_bringup.scenario.ros_backend import run_ros

    sc = load_scenario(write(tmp_path, "duration: 5\ntimeline:\n  - {t: 0}\noptions:\n"
                             "  pushes: [{t: 1, force: [0, 20, 0], duration: 0.1, "
                             "walk_state: 2}]\n"))
    assert sc.pushes[0].walk_state == 2
    with pytest.raises(ValueError, match=r"pushes\[0\] has a walk_state; pushes at a gait "
                                         r"phase run in-process only"):
        run_ros(sc, tmp_path / "out")
    assert not (tmp_path / "out").exists()          # refused before anything started


def test_a_scenario_with_no_measured_window_reports_null_figures_and_says_why(tmp_path, capsys):
    """settle_time 2 s with 1 s segments: the run ends normally with null windowed figures."""
    import json

    from hexapod_bringup.scenario.cli import main

    path = write(tmp_path, "name: nowindow\nduration: 3.0\nsettle_time: 2.0\ntimeline:\n"
                           "  - {t: 0.0, speed: 0.2}\n  - {t: 1.0, speed: 0.3}\n"
                           "  - {t: 2.0, speed: 0.2}\n")
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    said = capsys.readouterr().out
    assert "nothing measured: no segment is longer than settle_time (2 s)" in said, said
    metrics = json.loads((tmp_path / "out" / "nowindow" / "metrics.json").read_text())
    assert metrics["speed_mean"] is None and metrics["turn_rate_mean"] is None
    assert not metrics["fell"] and metrics["displacement"] > 0.3      # it walked


def test_a_scenario_that_takes_a_leg_out_keeps_its_name(tmp_path):
    """The leg names of leg_out / leg_in are checked without renaming the scenario."""
    path = tmp_path / "legs.yaml"
    path.write_text("name: legs_walk\nduration: 2.0\ntimeline:\n"
                    "  - {t: 0.0, speed: 0.1, leg_out: RM}\n  - {t: 1.0, leg_in: RM}\n")
    sc = load_scenario(path)
    assert sc.name == "legs_walk"
    assert [seg.legs for seg in sc.segments] == [(("RM", False),), (("RM", True),)]
