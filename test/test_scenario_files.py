"""Scenario files: every shipped file parses; bad files get errors naming the line and key."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from hexapod_sim.scenario.spec import ScenarioError, load_scenario

SCENARIOS = sorted((Path(__file__).resolve().parent.parent / "config" / "scenarios").glob("*.yaml"))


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
    ("duration: 5\ntimeline:\n  - {t: 0}\noptions:\n  pendulum: yes please\n",
     r"bad.yaml:5: 'options.pendulum': must be true or false"),
    ("duration: 5\ntimeline:\n  - {t: 0}\noptions:\n  pushes: [{t: 1, force: [1, 2], duration: 0.1}]\n",
     r"bad.yaml:5: 'options.pushes\[0\].force': must be a list of 3 numbers"),
    ("timeline:\n  - {t: 0}\n", r"bad.yaml:1: 'duration': is required"),
])
def test_bad_scenario_names_line_and_key(tmp_path, text, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario(write(tmp_path, text))


def test_timeline_steps_ramps_and_sines(tmp_path):
    sc = load_scenario(write(tmp_path, """
duration: 10
timeline:
  - {t: 0, speed: 0.2, heading: 0.5, turn_rate: 0.0}
  - {t: 2, speed: {ramp_to: 0.6, over: 2.0}}
  - {t: 6, turn_rate: {sine: {amplitude: 0.4, frequency: 0.25}}}
"""))
    tl = sc.timeline()
    assert tl.command(1.0) == (0.2, 0.5, 0.0)
    assert tl.command(3.0)[0] == pytest.approx(0.4)          # half way up the ramp
    assert tl.command(5.0) == (pytest.approx(0.6), 0.5, 0.0)  # held after the ramp
    speed, heading, turn = tl.command(7.0)                    # sine: 0.4 sin(2 pi 0.25 * 1)
    assert speed == pytest.approx(0.6) and heading == 0.5
    assert turn == pytest.approx(0.4 * math.sin(2 * math.pi * 0.25 * 1.0))
    assert tl.is_constant(0) and not tl.is_constant(1)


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
