"""Closed loop: what the stance feet are asked for stays within what the ground can give.

Every scenario of config/scenarios runs once in-process (deterministic; one per core,
shared with test_walking and test_pendulum: scenario_runs), with each control tick's
output recorded: the share of ticks whose eq. 5.1 wrench was produced, the feet's friction
use, and MuJoCo's foot velocities at touchdown.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest
from scenario_runs import need, run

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
    assert r["qp"].any()            # the QP did act (double support), yet the wrench was made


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
    """Touchdowns measured from MuJoCo, about 3 per step; slower with the careful landing.

    Median speed over the ground at touchdown at top speed < 0.3 m/s (0.55 without the
    landing damper and hand-over; the careful landing has faded out there), and in Fig. 6-2
    (0.36 m/s, the careful landing at 70 %) the median < 0.2 m/s (0.375 with the thesis'
    swing targets) and the 90th percentile < 1 m/s. Issue 12's 0.05 m/s is not reached in
    either.
    """
    fig = runs["fig6_2_straight_steps"]
    assert fig["slip"]["count"] >= 3 * 0.9 * fig["metrics"]["gait_cycles"] * (10.5 / 12.0)
    assert fig["slip"]["median"] < 0.2, fig["slip"]
    assert fig["slip"]["p90"] < 1.0, fig["slip"]
    assert runs["top_speed"]["slip"]["median"] < 0.3, runs["top_speed"]["slip"]


SLOW = [n for n in THESIS_SCENARIOS if n.startswith(("fig6_1", "fig6_3", "fig6_5", "fig6_6",
                                                     "tracking"))]


@pytest.mark.parametrize("name", SLOW)
def test_at_the_thesis_walking_speed_feet_land_almost_at_rest(runs, name):
    """0.2 m/s scenarios: touchdown speed over the ground median <= 0.07, p90 <= 0.12 m/s.

    The swing path ends moving with the ground, comes down near its end, descends at 0.5
    m/s in Down and is damped over the ground at 10 N*s/m along x, y (the careful landing,
    in full below 0.3 m/s). With the thesis' targets these medians were 0.24-0.41 m/s.
    """
    slip = runs[name]["slip"]
    assert not runs[name]["metrics"]["fell"]
    assert slip["median"] <= 0.07 and slip["p90"] <= 0.12, slip


def walk_with_lead(args: tuple[str, float]) -> tuple[bool, float]:
    """Run a scenario with another touchdown_lead; (fell, speed_mean)."""
    import dataclasses

    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import load_scenario

    name, lead = args
    sc = load_scenario(SCENARIOS / f"{name}.yaml")
    sc = dataclasses.replace(sc, planner=dataclasses.replace(sc.planner, touchdown_lead=lead))
    m, _ = run_inprocess(sc)
    return m["fell"], m["speed_mean"]


def test_the_0_8_m_s_walks_are_not_a_lucky_run():
    """0.8 m/s on mu 1.0 and 0.6 also walks with touchdown_lead 0.06 and 0.08 s.

    (0.07 s is the default, run above.) The edge these walks sit on is a band, not one
    setting.
    """
    jobs = [(name, lead) for name in ("top_speed", "mu06_top_speed") for lead in (0.06, 0.08)]
    with ProcessPoolExecutor(2) as pool:
        for (name, lead), (fell, speed) in zip(jobs, pool.map(walk_with_lead, jobs)):
            assert not fell and speed == pytest.approx(0.8, rel=0.10), (name, lead, speed)
