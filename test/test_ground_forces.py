"""Closed loop: what the stance feet are asked for stays within what the ground can give.

Every scenario of config/scenarios runs once in-process (deterministic; one per core,
shared with test_walking and test_pendulum: scenario_runs), with each control tick's
output recorded: the share of ticks whose eq. 5.1 wrench was produced, the feet's friction
use, and MuJoCo's foot velocities at touchdown.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from scenario_runs import fetch, need, prefetch, run

SCENARIOS = Path(__file__).resolve().parent.parent / "config" / "scenarios"
# The thesis' experiments (and its circle tracking); not the friction ones (mu*) nor the
# tracking walks beyond the thesis (test_tracking).
THESIS_SCENARIOS = sorted(p.stem for p in SCENARIOS.glob("*.yaml")
                          if not p.stem.startswith(("mu", "tracking_"))
                          or p.stem == "tracking_circle_pendulum")


need(*THESIS_SCENARIOS, "mu04_straight", "mu06_top_speed")


@pytest.fixture(scope="module")
def runs() -> dict:
    """Return the scenarios' runs, shared with test_walking and test_pendulum (scenario_runs)."""
    return {name: run(name) for name in (*THESIS_SCENARIOS, "mu04_straight", "mu06_top_speed")}


def test_fig6_2_produces_the_commanded_wrench_in_98_percent_of_ticks(runs):
    r = runs["fig6_2_straight_steps"]
    assert not r["metrics"]["fell"]
    assert r["admissible"].mean() >= 0.98, r["admissible"].mean()
    # On friction 0.4 the thesis' forces leave the cone in double support: the QP acts,
    # and the wrench is still made in 99 % of the ticks.
    r = runs["mu04_straight"]
    assert r["qp"].sum() >= 50 and r["admissible"].mean() >= 0.99, r["admissible"].mean()


@pytest.mark.parametrize("name", THESIS_SCENARIOS)
def test_no_stance_foot_is_asked_beyond_its_friction_cone(runs, name):
    """In every thesis scenario, every loaded foot's |f_t| <= (1 - margin) mu f_n."""
    r = runs[name]
    assert not r["metrics"]["fell"]
    assert r["friction_use"].max() <= 1.0 + 1e-6, r["friction_use"].max()


@pytest.mark.parametrize(("name", "speed"), [("mu04_straight", 0.5), ("mu06_top_speed", 0.8)])
def test_walks_fast_on_low_friction(runs, name, speed):
    """Feet and floor at mu = 0.4 (0.5 m/s) and 0.6 (0.8 m/s): walked within 10 %, no fall."""
    m = runs[name]["metrics"]
    assert not m["fell"]
    assert m["speed_mean"] == pytest.approx(speed, rel=0.10)
    assert runs[name]["friction_use"].max() <= 1.0 + 1e-6


def test_feet_land_slower_over_the_ground(runs):
    """Every contact start measured from MuJoCo, about 3 per step; slow with the careful landing.

    Median speed over the ground at top speed < 0.15 m/s (with the fast swing: 0.117
    measured 2026-12-22; 0.211 with the thesis' swing there, 0.55 without the landing
    damper and hand-over; bounces of loaded feet count here), and in Fig. 6-2 (up to 0.5
    m/s, the careful landing in full) the median < 0.05 m/s (0.024; 0.375 with the thesis'
    swing targets) and the 90th percentile < 0.2 m/s (0.08).
    """
    fig = runs["fig6_2_straight_steps"]
    assert fig["slip"]["count"] >= 3 * 0.9 * fig["metrics"]["gait_cycles"] * (10.5 / 12.0)
    assert fig["slip"]["median"] < 0.05, fig["slip"]
    assert fig["slip"]["p90"] < 0.2, fig["slip"]
    assert runs["top_speed"]["slip"]["median"] < 0.15, runs["top_speed"]["slip"]


def test_each_swings_first_contact_is_found_from_the_swing_roles():
    """swing_touchdown_slip on a hand-built run: the first contact start of each swing.

    2 ms ticks 0-11. Leg 0 swings over ticks 2-4 (4-8 ms) and 8-9 (16-18 ms), leg 1 over
    5-6 (10-12 ms) and 10-11 (20-22 ms, no contact). Contact starts: leg 0 at 4.5 ms (0.3
    m/s, its first swing's first), 7 ms (0.9: not the first), 19 ms (0.1: its second
    swing's), 30 ms (5.0: after every swing and its 4 ms grace); leg 1 at 13 ms (0.2: 1 ms
    after its swing's last tick, within the grace). So the swings' first contacts are 0.3,
    0.2 and 0.1 m/s; a settle time of 5 ms leaves out leg 0's first swing.
    """
    import numpy as np

    from hexapod_bringup.scenario.inprocess import swing_touchdown_slip

    times = np.arange(12) * 0.002
    swinging = np.zeros((12, 2), dtype=bool)
    swinging[2:5, 0] = swinging[8:10, 0] = True
    swinging[5:7, 1] = swinging[10:12, 1] = True
    td = np.array([[0.0045, 0, 0.3], [0.007, 0, 0.9], [0.013, 1, 0.2], [0.019, 0, 0.1],
                   [0.030, 0, 5.0]])
    r = swing_touchdown_slip(td, times, swinging, settle_time=0.003)
    assert r["count"] == 3
    assert r["median"] == pytest.approx(0.2, abs=1e-12)
    assert r["p90"] == pytest.approx(0.28, abs=1e-12)      # numpy's linear percentile
    r = swing_touchdown_slip(td, times, swinging, settle_time=0.005)
    assert r["count"] == 2 and r["median"] == pytest.approx(0.15, abs=1e-12)
    assert swing_touchdown_slip(td[:0], times, swinging, 0.0)["count"] == 0


@pytest.mark.parametrize(("name", "bound"), [
    ("fig6_1_arc", 0.035), ("fig6_1_backward", 0.035), ("fig6_1_diagonal", 0.035),
    ("fig6_1_sideways", 0.035), ("fig6_1_turn_on_spot", 0.035),
    ("fig6_3_circle_facing_centre", 0.035), ("fig6_5_pendulum_straight", 0.035),
    ("fig6_6_pendulum_diamond", 0.035), ("tracking_circle_pendulum", 0.035),
    ("fig6_2_straight_steps", 0.05), ("fig6_7_pendulum_complex", 0.06),
    ("top_speed", 0.05), ("mu06_top_speed", 0.06)])
def test_swing_feet_first_contacts(runs, name, bound):
    """Each swing's first contact over the ground (issue 12's touchdown), median <= bound.

    About one per swing foot and step; issue 12 asks for 0.05 m/s in Fig. 6-2 and at top
    speed. Measured 2026-12-20: 0.012-0.026 m/s at 0.2 m/s (the careful landing in full),
    Fig. 6-2 0.022 and Fig. 6-7 0.037 m/s (before: 0.037-0.052, 0.175, 0.139). Measured
    2026-12-22 with the fast swing (swing_controller, gait_planner): top speed 0.044 and
    friction 0.6 at 0.8 m/s 0.048; with the thesis' swing there they were 0.386 and 0.331
    (42 % of the first contacts scuffs within 30 ms of lift-off, median 2.3 m/s).
    """
    from hexapod_bringup.scenario.spec import load_scenario

    r = runs[name]
    sc = load_scenario(SCENARIOS / f"{name}.yaml")
    swing = r["swing_slip"]
    after_settle = (sc.duration - sc.settle_time) / sc.duration
    assert swing["count"] >= 0.9 * 3 * r["metrics"]["gait_cycles"] * after_settle, swing
    assert swing["median"] <= bound, swing


SLOW = [n for n in THESIS_SCENARIOS if n.startswith(("fig6_1", "fig6_3", "fig6_5", "fig6_6",
                                                     "tracking"))]


@pytest.mark.parametrize("name", SLOW)
def test_at_the_thesis_walking_speed_feet_land_almost_at_rest(runs, name):
    """0.2 m/s scenarios: touchdown speed over the ground median <= 0.035, p90 <= 0.12 m/s.

    The swing path ends moving with the ground, comes down near its end, descends at 0.3
    m/s in Down and is damped over the ground at 10 N*s/m along x, y (the careful landing,
    in full up to 0.5 m/s, and up to 0.2 m/s across the heading). Measured 2026-12-20:
    medians 0.010-0.027, p90 up to 0.10 (Fig. 6-3). With the thesis' targets these medians
    were 0.24-0.41 m/s.
    """
    slip = runs[name]["slip"]
    assert not runs[name]["metrics"]["fell"]
    assert slip["median"] <= 0.035 and slip["p90"] <= 0.12, slip


def walk_with_lead(args: tuple[str, float]) -> tuple[bool, float]:
    """Run a scenario with another touchdown_lead; (fell, speed_mean)."""
    import dataclasses

    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import load_scenario

    name, lead = args
    sc = load_scenario(SCENARIOS / f"{name}.yaml")
    sc = dataclasses.replace(sc, planner=dataclasses.replace(sc.planner, touchdown_lead=lead))
    m, _ = run_inprocess(sc, score_estimator=False)
    return m["fell"], m["speed_mean"]


prefetch("leads", walk_with_lead, {(name, lead): (name, lead)
                                   for name in ("top_speed", "mu06_top_speed")
                                   for lead in (0.04, 0.07)},
         seconds=7.0)             # top_speed.yaml and mu06_top_speed.yaml


def test_the_0_8_m_s_walks_are_not_a_lucky_run():
    """0.8 m/s on mu 1.0 and 0.6 also walks with touchdown_lead 0.04 and 0.07 s.

    (0.05 s is the default, run above; 0.07 was the default before 2026-12-20.) The edge
    these walks sit on is a band, not one setting.
    """
    for (name, lead), (fell, speed) in fetch("leads").items():
        assert not fell and speed == pytest.approx(0.8, rel=0.10), (name, lead, speed)
