#!/usr/bin/env python3
"""Command envelope sweep: ./dev bench command_envelope [--seconds 6] [--gait G] [...].

Options: --seconds, --workers N, --gait G, --actuator-delay S.

Which walk commands the robot walks without falling, measured: for every heading (body
frame, 0 = forward) and turn rate of a grid, the largest speed (searched on SPEEDS) that
walks ``--seconds`` after the ramp-up without falling, in the in-process backend (the
same numbers as the nodes in lockstep) on flat ground, friction 1.0 (the default). A run
stops at its fall (z outside [0.08, 0.25] m or tilted more than 0.6 rad: metrics'
criteria, with the tilt for roll and pitch).

It then checks the planner's envelope (GaitPlanner.limit_command, the one place the
commands are limited): every grid command limited by it must have walked. Prints the
table of largest speeds and each envelope command that fell (none expected).
Independent runs go to ``--workers`` processes (default: all cores). ``--gait G`` walks
gait G (config/gaits; default the tripod): the planner limits its commands to its top speed
too, so only the envelope check runs (the grid's commands, limited). ``--actuator-delay S``
gives the simulator that transport delay of the torques (SimConfig.actuator_delay, whole
control ticks).
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
import math
import os
import time

HEADINGS = [0.0, math.pi / 4, math.pi / 2, 3 * math.pi / 4, math.pi]
TURN_RATES = [0.0, 0.5, 1.0, 1.5]
SPEEDS = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]
SETTLE = 1.0            # [s] standing before the command
FALL_Z = (0.08, 0.25)
FALL_ANGLE = 0.6


def walks(speed: float, heading: float, turn: float, seconds: float,
          limit: bool = False, gait: str = "tripod",
          actuator_delay: float = 0.0) -> tuple[bool, float]:
    """Whether the command walks ``seconds`` after its ramp without a fall; (ok, fall time).

    With ``limit``, the planner's envelope limits the command first (as the node does).
    """
    from hexapod_common.conversions import quat_wxyz_to_xyzw
    from hexapod_common.robot_config import RobotConfig
    from hexapod_sim.simulator import HexapodSim, SimConfig
    from hexapod_vmc.core.gait_planner import GaitParams, GaitPlanner
    from hexapod_vmc.core.measurement import measurement_from_state
    from hexapod_vmc.core.walking_controller import WalkingController

    robot = RobotConfig()
    sim = HexapodSim(robot, SimConfig(actuator_delay=actuator_delay))
    params = GaitParams(gait=gait)
    if not limit:
        # The raw command: the sweep measures beyond today's limits (not a gait's top speed,
        # which its clock sets).
        params = GaitParams(max_speed=3.0, max_speed_sideways=3.0, turn_speed_reduction=0.0,
                            max_turn_rate=6.0, gait=gait)
    planner, ctl = GaitPlanner(robot, params), WalkingController(robot)
    ramp = max(speed / params.accel_limit, abs(turn) / params.yaw_accel_limit)
    end = SETTLE + ramp + seconds
    previous = None
    period = sim.config.control_period
    for k in range(int(round(end / period))):
        s = sim.state()
        t = s.stamp_ns * 1e-9
        quat = quat_wxyz_to_xyzw(s.quat_WB)
        # The body's tilt from upright (>= max(|roll|, |pitch|)): up axis z = 1 - 2(qx² + qy²).
        up_z = 1.0 - 2.0 * (quat[0] ** 2 + quat[1] ** 2)
        z = s.p_WB[2]
        if not (FALL_Z[0] <= z <= FALL_Z[1]) or up_z < math.cos(FALL_ANGLE):
            return False, t
        meas = measurement_from_state(t, s.q, s.qd, z, quat, s.v_B, s.w_B, s.contact)
        if t >= SETTLE:
            planner.set_command(speed, heading, turn, t)
        else:
            planner.set_command(0.0, 0.0, 0.0, t)
        plan = planner.update(meas)
        out = ctl.update(meas, plan if previous is None else previous)
        previous = plan
        sim.step(out.torques)
    return True, end


def _job(args):
    return args, walks(*args)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=6.0)
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--gait", default="tripod")
    parser.add_argument("--actuator-delay", type=float, default=0.0)
    args = parser.parse_args()
    t0 = time.monotonic()
    jobs = [(v, h, w, args.seconds, False, args.gait, args.actuator_delay) for h in HEADINGS
            for w in TURN_RATES for v in SPEEDS if v > 0 or w > 0]
    ok: dict[tuple, bool] = {}
    if args.gait != "tripod":
        # A gait of the gait engine: its top speed limits every command (its clock), so the
        # raw sweep would only repeat the envelope check; the grid is checked limited.
        ok = {job[:3]: True for job in jobs}
        jobs = []
    with ProcessPoolExecutor(args.workers) as pool:
        for (v, h, w, *_), (walked, _) in pool.map(_job, jobs):
            ok[(v, h, w)] = walked
    if args.gait == "tripod":
        print(f"largest speed walked {args.seconds:g} s without a fall (m/s; grid {SPEEDS}); "
              "'-' = fell at every speed; '*' = a lower speed fell too")
        print("heading [deg] " + "".join(f"  w={w:<4g}" for w in TURN_RATES))
    else:
        print(f"gait {args.gait}: no raw sweep (its top speed limits every command)")
    for h in HEADINGS if args.gait == "tripod" else ():
        row = []
        for w in TURN_RATES:
            good = [v for v in SPEEDS if ok.get((v, h, w), True)]
            best = max((v for v in SPEEDS
                        if all(ok.get((u, h, w), True) for u in SPEEDS if u <= v)),
                       default=None)
            mark = "*" if good and best is not None and max(good) > best else " "
            row.append(f"  {best if best is not None else '-':<5}{mark}")
        print(f"{math.degrees(h):13.0f} " + "".join(row))
    odd = [(v, h, w) for (v, h, w), walked in sorted(ok.items()) if not walked
           and any(ok.get((u, h, w), False) for u in SPEEDS if u > v)]
    for v, h, w in odd:
        print(f"  fell below a speed that walked: speed {v} heading {math.degrees(h):.0f} deg "
              f"turn {w}")
    # The envelope: each grid command as the planner limits it must walk.
    from hexapod_common.robot_config import RobotConfig
    from hexapod_vmc.core.gait_planner import GaitParams, GaitPlanner
    planner = GaitPlanner(RobotConfig(), GaitParams(gait=args.gait))
    checks = []
    for (v, h, w) in ok:
        for sign in (1.0, -1.0):
            lv, lh, lw = planner.limit_command(v, h, sign * w)
            checks.append((lv, lh, lw, args.seconds, True, args.gait, args.actuator_delay))
    checks = sorted(set((round(a, 6), round(b, 6), round(c, 6), *rest)
                        for a, b, c, *rest in checks))
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(_limited_job, checks))
    fell = [c for c, (walked, _) in zip(checks, results) if not walked]
    print(f"envelope check: {len(checks)} limited commands, {len(fell)} fell"
          + "".join(f"\n  fell: speed {c[0]:.3f} heading {c[1]:.3f} turn {c[2]:.3f}"
                    for c in fell))
    print(f"({time.monotonic() - t0:.0f} s wall, {args.workers} workers)")


def _limited_job(c):
    return walks(*c)


if __name__ == "__main__":
    main()
