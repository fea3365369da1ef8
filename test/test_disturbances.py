"""Closed loop, in-process: steady speed and turn rate on command, pushes survived.

Deterministic (in-process, fixed push times and gait phases), two runs at a time. The
expected values are the commands and the pushes' sizes from issue 13, not outputs of the
code: the steady speed along the commanded direction within 3 % of the command (the mean
velocity over the measured window, from the body's positions), the steady turn rate within
3 % (the slope of its yaw), and pushes of 5 N*s (25 N for 0.2 s; issue 13 asked 4 N*s)
sideways and forward at 0.3 m/s, at every walk state, survived with the heading back within
0.1 rad of its line.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scenario_runs import fetch, prefetch

pytestmark = pytest.mark.walk

SETTLE = 2.5        # [s] ramp and settling before the measured window
WINDOW = 3.0        # [s] measured

# (speed [m/s], heading [rad], turn rate [rad/s]) as commanded: the ends of issue 13's
# ranges (bench/steady_speed.py walks more of them, with and without the hold).
STEADY = [
    (0.2, 0.0, 0.0), (0.8, 0.0, 0.0),                                   # forward
    (0.2, math.pi / 2, 0.0), (0.4, -math.pi / 2, 0.0),                  # sideways
    (0.4, math.pi, 0.0),                                                # backward
    (0.2, math.pi / 4, 0.0), (0.4, -3 * math.pi / 4, 0.0),              # diagonal
    (0.0, 0.0, 0.3), (0.0, 0.0, -0.8),                                  # on the spot
]


def _scenario(tmp_dir: str | None, text: str):
    """Load a scenario from ``text``, by way of a file in ``tmp_dir`` (None: a fresh one)."""
    import os
    import tempfile

    from hexapod_bringup.scenario.spec import load_scenario

    if tmp_dir is None:
        with tempfile.TemporaryDirectory() as fresh:
            return _scenario(fresh, text)

    fd, path = tempfile.mkstemp(suffix=".yaml", dir=tmp_dir)
    os.write(fd, text.encode())
    os.close(fd)
    return load_scenario(path)


def steady_walk(args) -> dict:
    """Walk a constant command; the measured window's mean velocity and turn rate."""
    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.metrics import derived

    tmp_dir, (v, h, w) = args
    sc = _scenario(tmp_dir, f"""
name: steady
duration: {SETTLE + WINDOW}
settle_time: {SETTLE}
timeline:
  - {{t: 0.0, speed: {v!r}, heading: {h!r}, turn_rate: {w!r}}}
""")
    m, a = run_inprocess(sc, score_estimator=False)
    t = a["t"]
    sel = t >= SETTLE
    d = derived(a)
    yaw = np.unwrap(d["yaw"][sel])
    # The steady turn rate: the least-squares slope of the yaw over the window (the heading
    # sways by a few hundredths of a radian with the steps).
    # World velocity from positions, expressed in the heading frame tick by tick.
    vx_w, vy_w = np.gradient(a["x"][sel], t[sel]), np.gradient(a["y"][sel], t[sel])
    c, s = np.cos(d["yaw"][sel]), np.sin(d["yaw"][sel])
    v_h = np.array([np.mean(c * vx_w + s * vy_w), np.mean(-s * vx_w + c * vy_w)])
    return {"fell": m["fell"], "v_h": v_h,
            "turn": float(np.polyfit(t[sel], yaw, 1)[0])}


# In the session's background pool (scenario_runs), beside the tests that need no walk.
prefetch("steady", steady_walk, {c: (None, c) for c in STEADY}, seconds=SETTLE + WINDOW)


@pytest.fixture(scope="module")
def steady() -> dict:
    return fetch("steady")


@pytest.mark.parametrize("command", STEADY, ids=lambda c: "v%.1f_h%.2f_w%.1f" % c)
def test_steady_speed_and_turn_rate_within_3_percent_of_the_command(steady, command):
    v, h, w = command
    r = steady[command]
    assert not r["fell"]
    along = r["v_h"] @ (math.cos(h), math.sin(h))
    across = r["v_h"] @ (-math.sin(h), math.cos(h))
    if v > 0:
        assert along == pytest.approx(v, rel=0.03), r
        assert abs(across) <= 0.03 * v, r
    else:
        assert np.hypot(*r["v_h"]) <= 0.01, r
    if w != 0:
        assert r["turn"] == pytest.approx(w, rel=0.03), r
    else:
        assert abs(r["turn"]) <= 0.01, r


PUSH_T = 2.0            # [s] the push starts at the first tick from here in its walk state
PUSHES = [((0.0, 25.0, 0.0), s) for s in range(7)] + [((25.0, 0.0, 0.0), s) for s in range(7)]


def pushed_walk(args) -> dict:
    """Walk 0.3 m/s straight; push at a walk state; the heading against the line before it."""
    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.metrics import derived

    tmp_dir, force, state, torque, hold = args
    sc = _scenario(tmp_dir, f"""
name: push
duration: 5.5
settle_time: 1.0
timeline:
  - {{t: 0.0, speed: 0.3, heading: 0.0, turn_rate: 0.0}}
options:
  pushes: [{{t: {PUSH_T}, force: {list(force)}, torque: {list(torque)}, duration: 0.2,
             walk_state: {state}}}]
""")
    kw = {}
    if hold is not None:
        from hexapod_vmc.core.body_hold import HoldGains
        kw["hold"] = HoldGains(**hold)
    m, a = run_inprocess(sc, score_estimator=False, **kw)
    t = a["t"]
    yaw = np.unwrap(derived(a)["yaw"])
    line = yaw[(t >= PUSH_T - 0.5) & (t < PUSH_T)].mean()
    last = t >= t[-1] - 0.5
    dx, dy = a["x"][-1] - a["x"][last][0], a["y"][-1] - a["y"][last][0]
    return {"fell": m["fell"], "fell_at": m["fell_at"], "pushes": a["pushes"],
            "state_at_push": [int(a["walk_state"][np.searchsorted(t, p)])
                              for p in a["pushes"][:, 0]],
            "heading_end": float(np.max(np.abs(yaw[last] - line))),
            "speed_end": math.hypot(dx, dy) / (t[-1] - t[last][0])}


prefetch("pushed", pushed_walk, {(f, s): (None, f, s, (0.0, 0.0, 0.0), None)
                                  for f, s in PUSHES}, seconds=5.5)


@pytest.fixture(scope="module")
def pushed() -> dict:
    return fetch("pushed")


@pytest.mark.parametrize("force, state", PUSHES,
                         ids=[f"{'sideways' if f[1] else 'forward'}-state{s}" for f, s in PUSHES])
def test_a_5_Ns_push_at_any_walk_state_is_survived_on_its_line(pushed, force, state):
    r = pushed[(force, state)]
    assert not r["fell"], f"fell at t = {r['fell_at']}"
    # The push was applied once, from PUSH_T, in the chosen walk state.
    assert r["pushes"].shape == (1, 2) and r["pushes"][0, 0] >= PUSH_T
    assert r["state_at_push"] == [state]
    assert r["heading_end"] <= 0.1, r
    assert r["speed_end"] == pytest.approx(0.3, rel=0.10), r


prefetch("yaw_push", pushed_walk, {
    "held": (None, (0.0, 0.0, 0.0), 0, (0.0, 0.0, 3.0), None),
    "thesis": (None, (0.0, 0.0, 0.0), 0, (0.0, 0.0, 3.0), {"k_heading": 0.0, "k_path": 0.0})},
    seconds=5.5)


def test_the_heading_hold_turns_the_body_back_after_a_yaw_push():
    """3 N*m for 0.2 s about z at 0.3 m/s: back on the line with the hold, not without it."""
    runs = fetch("yaw_push")
    held, thesis = runs["held"], runs["thesis"]
    assert not held["fell"] and not thesis["fell"]
    assert held["heading_end"] <= 0.02, held
    assert thesis["heading_end"] >= 0.05, thesis     # eq. 5.1's yaw damper alone: a new line


def capture_walk(args) -> bool:
    """Walk 0.3 m/s straight, push in a walk state; whether the robot fell."""
    from hexapod_bringup.scenario.inprocess import run_inprocess

    tmp_dir, force, state, gain = args
    sc = _scenario(tmp_dir, f"""
name: capture
profile: thesis
duration: 5.5
settle_time: 1.0
timeline:
  - {{t: 0.0, speed: 0.3, heading: 0.0, turn_rate: 0.0}}
planner: {{capture_gain: {gain}}}
options:
  pushes: [{{t: {PUSH_T}, force: {list(force)}, duration: 0.2, walk_state: {state}}}]
""")
    m, a = run_inprocess(sc, score_estimator=False)
    assert a["pushes"].shape == (1, 2)
    return bool(m["fell"])


CAPTURE_PUSHES = [((32.5, 0.0, 0.0), 3), ((0.0, 30.0, 0.0), 5)]
prefetch("capture", capture_walk, {(force, state, gain): (None, force, state, gain)
                                   for force, state in CAPTURE_PUSHES for gain in (0.0, 1.0)},
         seconds=5.5)


@pytest.mark.parametrize("force, state", CAPTURE_PUSHES,
                         ids=["forward-6.5Ns-state3", "sideways-6Ns-state5"])
def test_the_capture_step_catches_a_push_that_fells_the_thesis_walk(force, state):
    """6.5 N*s forward in walk state 3 and 6 N*s sideways in state 5.

    Without the capture step the walk falls from 6.0 N*s forward and 5.5 N*s sideways
    there; with it, it stands up to 7.0 and 6.0 (0.5 N*s steps, runs by hand).
    """
    runs = fetch("capture")
    fell_without, fell_with = runs[(force, state, 0.0)], runs[(force, state, 1.0)]
    assert fell_without and not fell_with
