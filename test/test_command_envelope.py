"""Commands the planner accepts are commands the robot walks (the command envelope).

Each command below is an extreme the planner must limit (the issue's examples: 0.8 m/s
sideways, 0.8 m/s at 1.5 rad/s, 100 m/s sideways; and the envelope's corners between
them). It goes through the planner's envelope (GaitPlanner.limit_command, as every walk
command and /cmd_vel does) and is walked in the in-process backend, deterministic and the
same numbers as the nodes in lockstep, for 4 s after its ramp-up on flat ground: the robot
must not fall and must move the way it was told.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexapod_bringup.scenario.inprocess import run_inprocess
from hexapod_bringup.scenario.spec import load_scenario

pytestmark = pytest.mark.walk

# (speed [m/s], heading [rad], turn rate [rad/s]) as a user sends them.
EXTREMES = [
    (0.8, math.pi / 2, 0.0),          # fell before the envelope (issue 14, item 3)
    (0.8, 0.0, 1.5),                  # fell before the envelope
    (100.0, math.pi / 2, 0.0),        # clamped to 0.8 sideways before: fell
    (100.0, 3 * math.pi / 4, -1.5),
    (100.0, math.pi / 4, 1.0),
    (100.0, math.pi, 1.5),
]
HOLD = 4.0          # [s] walked at the limited command after the ramp


@pytest.mark.parametrize("speed, heading, turn", EXTREMES)
def test_a_limited_extreme_command_walks_without_falling(tmp_path, speed, heading, turn):
    from hexapod_common.robot_config import RobotConfig
    from hexapod_vmc.core.gait_planner import GaitParams, GaitPlanner

    params = GaitParams()
    # As the node limits it (a scenario file refuses commands beyond the envelope).
    v, h, w = GaitPlanner(RobotConfig(), params).limit_command(speed, heading, turn)
    assert v < 0.8 or w < 1.5                   # the envelope acted
    ramp = max(v / params.accel_limit, abs(w) / params.yaw_accel_limit)
    path = tmp_path / "envelope.yaml"
    path.write_text(f"""
name: envelope
duration: {1.0 + ramp + HOLD}
settle_time: {ramp + 0.5}
timeline:
  - {{t: 0.0, speed: 0.0, heading: 0.0, turn_rate: 0.0}}
  - {{t: 1.0, speed: {v!r}, heading: {h!r}, turn_rate: {w!r}}}
""")
    metrics, arrays = run_inprocess(load_scenario(path), score_estimator=False)
    assert not metrics["fell"], (v, h, w, metrics["fell_at"])
    assert arrays["z"].min() >= 0.10
    # It walked that way: the mean body-frame velocity over the last 2 s points along the
    # limited heading and is at least half the limited speed.
    t = arrays["t"]
    last = t >= t[-1] - 2.0
    vx, vy = np.mean(arrays["vx"][last]), np.mean(arrays["vy"][last])
    assert math.hypot(vx, vy) >= 0.5 * v, (vx, vy, v)
    err = math.atan2(math.sin(math.atan2(vy, vx) - h), math.cos(math.atan2(vy, vx) - h))
    assert abs(err) <= 0.5, (vx, vy, h)
