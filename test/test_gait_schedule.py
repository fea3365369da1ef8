"""Gaits as data (core/gait_schedule.py): the shipped files' stance sets, errors, switching.

The expected values are the gaits' definitions (which legs swing together, how many feet
stand), not outputs of the code.
"""

from __future__ import annotations

import numpy as np
import pytest

from hexapod_common.robot_config import RobotConfig
from hexapod_vmc.core.gait_schedule import (
    gait_from_mapping,
    layout_gait,
    load_gait,
    shipped_gait,
    switch_phase,
)

LEGS = RobotConfig().leg_names          # LF, LM, LR, RF, RM, RR
PHASES = np.arange(0.0, 1.0, 0.001)


def swinging_sets(gait) -> set:
    """Return the sets of legs in the air over the cycle."""
    return {frozenset(np.asarray(LEGS)[~gait.in_stance(p)]) for p in PHASES}


def test_the_tripod_swings_the_thesis_tripods_in_turn_three_feet_always_down():
    g = shipped_gait("tripod", LEGS)
    cfg = RobotConfig()
    assert g.duty == 0.5 and g.min_stance() == 3
    assert swinging_sets(g) == {frozenset(cfg.tripod_a), frozenset(cfg.tripod_b)}


def test_ripple_swings_two_legs_on_opposite_sides_four_feet_down():
    g = shipped_gait("ripple", LEGS)
    assert g.min_stance() == 4
    for legs in swinging_sets(g):
        assert 1 <= len(legs) <= 2
        if len(legs) == 2:
            assert {leg[0] for leg in legs} == {"L", "R"}, legs


def test_wave_swings_one_leg_at_a_time_back_to_front_five_feet_down():
    g = shipped_gait("wave", LEGS)
    assert g.min_stance() == 5 and g.duty == pytest.approx(5 / 6)
    order = []
    for p in PHASES:
        (leg,) = np.asarray(LEGS)[~g.in_stance(p)]
        if not order or order[-1] != leg:
            order.append(leg)
    assert order == ["LR", "LM", "LF", "RR", "RM", "RF"]


def test_the_custom_tetrapod_swings_diagonal_pairs():
    g = shipped_gait("tetrapod", LEGS)
    assert g.min_stance() == 4
    assert swinging_sets(g) == {frozenset({"LF", "RR"}), frozenset({"LM", "RF"}),
                                frozenset({"LR", "RM"})}


def test_swing_progress_runs_from_lift_off_to_touchdown_and_is_nan_in_stance():
    g = shipped_gait("tripod", LEGS)
    i = LEGS.index("LF")                                   # offset 0, swings 0-0.5
    assert g.swing_progress(0.0)[i] == 0.0
    assert g.swing_progress(0.25)[i] == pytest.approx(0.5)
    assert np.isnan(g.swing_progress(0.75)[i])


@pytest.mark.parametrize("data, message", [
    ({"groups": [["LF", "RM", "LR"], ["RF", "LM"]]}, r"missing: \['RR'\]"),
    ({"groups": [["LF", "RM", "LR", "LF"], ["RF", "LM", "RR"]]}, r"twice: \['LF'\]"),
    ({"groups": [["LF", "RM", "XX"], ["RF", "LM", "RR", "LR"]]}, r"unknown: \['XX'\]"),
    ({"offsets": {leg: 0.0 for leg in LEGS}}, "'duty_factor' is required"),
    ({"duty_factor": 1.2, "offsets": {leg: 0.0 for leg in LEGS}},
     r"duty_factor = 1.2 must be in \(0, 1\)"),
    ({"duty_factor": 0.5, "offsets": {**{leg: 0.0 for leg in LEGS}, "LF": 1.5}},
     r"offset of LF = 1.5 must be in \[0, 1\)"),
    ({"duty_factor": 0.5, "offsets": {leg: 0.0 for leg in LEGS}},
     "only 0 feet on the ground"),                         # every leg lifts at once
    ({"groups": [["LF", "RM", "LR"], ["RF", "LM", "RR"]], "dutty": 0.5},
     r"unknown key\(s\) \['dutty'\]"),
    ({"groups": [LEGS[:3], LEGS[3:]], "offsets": {}}, "either 'offsets' or 'groups'"),
])
def test_a_bad_gait_is_refused_naming_the_key(data, message):
    with pytest.raises(ValueError, match=message):
        gait_from_mapping(data, LEGS, where="bad.yaml")


def test_a_gait_file_error_names_the_file(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("name: mine\ngroups: [[LF, RM, LR], [RF, LM]]\n")
    with pytest.raises(ValueError, match=r"mine.yaml: every leg"):
        load_gait(path, LEGS)


def test_a_switch_lands_and_lifts_feet_only_at_the_ends_of_their_swings():
    gaits = {n: shipped_gait(n, LEGS) for n in ("tripod", "ripple", "wave", "tetrapod")}
    for a in gaits.values():
        for b in gaits.values():
            found = 0
            for pa in np.arange(0.0, 1.0, 0.01):
                pb = switch_phase(a, pa, b)
                if pb is None:
                    continue
                found += 1
                stand_a, stand_b = a.in_stance(pa), b.in_stance(pb)
                landing, lifting = ~stand_a & stand_b, stand_a & ~stand_b
                assert np.all(a.swing_progress(pa)[landing] >= 0.95), (a.name, b.name, pa)
                assert np.all(b.swing_progress(pb)[lifting] <= 0.05), (a.name, b.name, pa)
            # Within every cycle of the old gait there is a point to switch at.
            assert found > 0, (a.name, b.name)
    # The same gait continues at the same phase.
    assert switch_phase(gaits["ripple"], 0.3, gaits["ripple"]) == pytest.approx(0.3)


@pytest.mark.parametrize("name", ["wave", "ripple", "tetrapod"])
def test_each_layout_law_is_its_shipped_file_on_the_thesis_hexapod(name):
    """The law over the legs' layout (layout_gait) stands the file's feet at every phase."""
    law, shipped = layout_gait(name, RobotConfig()), shipped_gait(name, LEGS)
    for p in PHASES:
        assert (law.in_stance(p) == shipped.in_stance(p)).all(), (name, p)


def test_the_tetrapod_law_on_eight_legs_swings_one_leg_a_side_at_a_time():
    """The octopod: four pairs in turn, each a leg of each side, six feet always down."""
    from hexapod_common.robot_config import load_robot_config

    octopod = load_robot_config("octopod")
    gait = layout_gait("tetrapod", octopod)
    names = np.asarray(octopod.leg_names)
    side = dict(zip(octopod.leg_names, octopod.sides))
    sets = {frozenset(names[~gait.in_stance(p)]) for p in PHASES}
    assert len(sets) == 4 and gait.min_stance() == 6
    for legs in sets:
        assert sorted(side[leg] for leg in legs) == [-1, 1]
    assert set().union(*sets) == set(octopod.leg_names)
