#!/usr/bin/env python3
"""How often each mechanism that is not in the thesis acts: ./dev bench bench_departures.

For every thesis scenario (in-process, deterministic; one process per scenario on all
cores) it counts, per control tick:
- the QP of admissible_distribution: ticks whose thesis forces were not admissible (a
  foot pulling or outside its friction cone), so the QP chose them, of all ticks and of
  the double-support ticks; ticks whose eq. 5.1 wrench could not be produced at all
  (then scaled down), and the largest friction use asked of a foot;
- the landing feet: ticks with a swing foot whose damper acts over the ground, and Down
  ticks with a swing foot already handed to the stance distribution (down, no load);
- the stability guard: swing tripods put down early because the body centre came within
  ``min_support_margin`` of the support triangle's edge, of all steps;
- the torque limit: ticks with at least one joint saturated;
- the least-squares fallback of a singular tripod: ticks that used it;
- the heading hold and path spring (body_hold): ticks where the path spring pushes with
  more than 1 N or the yaw spring with more than 0.1 N*m, and their largest force and
  moment;
- the fast swing (swing_controller, gait_planner): ticks with a swing foot while the fast
  share is above 0 (desired speed above careful_landing_start), and of them in full;
- the swing damper's limit (swing_controller.swing_force_kernel, damper_min_time): ticks
  with a free swing foot (not landing) whose damper is limited along some principal
  direction of the foot's inertia;
- ground following (support_plane): ticks whose desired pitch or roll is not level (the
  support plane's slope beyond slope_deadband), and the largest shift of the desired
  height from body_height (the support plane's level) [mm];
and, with ``--thesis``, the thesis method's unilateral limit instead (ticks whose wrench
beyond weight support was scaled, of all and of double-support ticks, median scale).
The README's "as built" section quotes these tables.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
import math
from pathlib import Path
import sys

import numpy as np

SCENARIOS = sorted((Path(__file__).resolve().parent.parent / "config" / "scenarios")
                   .glob("*.yaml"))


def damper_limited(ctl, meas, plan, landing) -> bool:
    """Whether the tick limits a free swing foot's damper (swing_force_kernel's rule)."""
    from hexapod_vmc.core.swing_controller import foot_inertia_kernel

    s, inv_m, min_time = ctl.swing.shaping
    if min_time <= 0.0:
        return False
    b = ctl.swing.linear_terms[1]
    q = np.asarray(meas.q, dtype=float).reshape(-1, 3)
    _, j_v = ctl.kin.foot_positions_and_swing_jacobians(q)
    r = ctl.robot
    for leg in np.flatnonzero(~np.asarray(plan.stance, dtype=bool) & ~landing):
        lam = np.empty((3, 3))
        foot_inertia_kernel(q[leg, 1], q[leg, 2], j_v, leg, r.thigh_length, r.shank_length,
                            r.thigh_mass, r.shank_mass, r.joint_armature, lam)
        masses, axes = np.linalg.eigh(0.5 * (lam + lam.T))
        gains = (axes ** 2).T @ b * ((1.0 - s) + s * masses * inv_m)
        if np.any(masses < min_time * gains):
            return True
    return False


def measure(args: tuple[Path, str]) -> tuple[str, dict]:
    path, method = args
    from hexapod_bringup.scenario.inprocess import run_inprocess
    from hexapod_bringup.scenario.spec import load_scenario
    from hexapod_common.conversions import roll_pitch_yaw
    from hexapod_common.robot_config import RobotConfig
    from hexapod_vmc.core import gait_planner, walking_controller
    from hexapod_vmc.core.admissible_distribution import DistributionParams

    walking_controller.warm_up_kernels(RobotConfig())     # its ticks are not counted
    keys = ("scale", "double", "saturated", "fallback", "qp", "exact", "use", "landing",
            "down", "handed", "hold_f", "hold_n", "tilted", "level", "fast",
            "fast_full", "damper")
    ticks = {k: [] for k in keys}
    planners = []       # the run's planner: its state machine counts the guard's steps
    tick = walking_controller.WalkingController.update
    plan = gait_planner.GaitPlanner.update

    def counted_tick(self, meas, plan):
        out = tick(self, meas, plan)
        ticks["scale"].append(out.wrench_scale)
        ticks["double"].append(0.0 < plan.share_a < 1.0)
        ticks["saturated"].append(bool(out.saturated.any()))
        ticks["fallback"].append(out.fallback)
        ticks["qp"].append(out.qp_solved)
        ticks["exact"].append(out.admissible)
        ticks["use"].append(float(out.friction_use.max()))
        landing = plan.landing if plan.landing is not None else np.zeros(6, bool)
        ticks["landing"].append(bool(np.any(landing & ~np.asarray(plan.stance))))
        down = plan.walk_state.phase == "down"
        ticks["down"].append(down)
        swing = plan.walk_state.swing_tripod
        idx = list(self.robot.tripod_indices(swing)) if swing else []
        ticks["handed"].append(down and bool(np.any(np.asarray(plan.stance)[idx])))
        # The springs' pull, from their set points after the tick (body_hold).
        g, mem = self.hold.gains, self.hold.memory
        yaw = roll_pitch_yaw(np.asarray(meas.R_WB))[2]
        ticks["hold_f"].append(g.k_path * math.hypot(mem[0] - meas.p_xy[0],
                                                     mem[1] - meas.p_xy[1]))
        ticks["hold_n"].append(g.k_heading * abs(math.remainder(mem[2] - yaw, 2 * math.pi)))
        ticks["tilted"].append(plan.pitch != 0.0 or plan.roll != 0.0)
        ticks["level"].append(abs(plan.height - sc.planner.body_height))
        swinging = not bool(np.all(plan.stance))
        ticks["fast"].append(swinging and self.swing.shaping[0] > 0.0)
        ticks["fast_full"].append(swinging and self.swing.shaping[0] >= 1.0)
        ticks["damper"].append(damper_limited(self, meas, plan, landing))
        return out

    def kept_plan(self, meas):
        if not planners:
            planners.append(self)
        return plan(self, meas)

    walking_controller.WalkingController.update = counted_tick
    gait_planner.GaitPlanner.update = kept_plan
    sc = load_scenario(path)
    metrics, _ = run_inprocess(sc, distribution=DistributionParams(
        method=method, friction_coefficient=sc.simulator.friction))
    t = {k: np.array(v) for k, v in ticks.items()}
    acting = t["scale"] < 1.0
    double = t["double"]
    return path.stem, {
        "ticks": len(t["scale"]),
        "scaled": acting.mean(),
        "scaled_double": acting[double].mean() if double.any() else float("nan"),
        "median_scale": float(np.median(t["scale"][acting])) if acting.any() else float("nan"),
        "qp": t["qp"].mean(), "qp_double": t["qp"][double].mean() if double.any() else 0.0,
        "not_produced": 1.0 - t["exact"].mean(), "max_use": t["use"].max(),
        "landing": t["landing"].mean(),
        "handed": t["handed"][t["down"]].mean() if t["down"].any() else 0.0,
        "guards": planners[0].machine.guards, "steps": metrics["gait_cycles"],
        "saturated": t["saturated"].mean(), "fallback": t["fallback"].mean(),
        "hold": ((t["hold_f"] > 1.0) | (t["hold_n"] > 0.1)).mean(),
        "hold_f": t["hold_f"].max(), "hold_n": t["hold_n"].max(),
        "tilted": t["tilted"].mean(), "level": t["level"].max(),
        "fast": t["fast"].mean(), "fast_full": t["fast_full"].mean(),
        "damper": t["damper"].mean(),
        "fell": metrics["fell"],
    }


def main() -> int:
    method = "thesis" if "--thesis" in sys.argv else "qp"
    with ProcessPoolExecutor() as pool:
        rows = list(pool.map(measure, [(p, method) for p in SCENARIOS]))
    print(f"mechanisms not in the thesis, how often they act (in-process, every tick; "
          f"distribution method {method})\n")
    if method == "thesis":
        print(f"{'scenario':30s} {'unilateral':>10s} {'in double':>10s} {'median':>7s}")
        for name, r in rows:
            print(f"{name:30s} {100 * r['scaled']:9.1f}% {100 * r['scaled_double']:9.1f}% "
                  f"{r['median_scale']:7.2f}" + ("  FELL" if r["fell"] else ""))
        return 0
    print(f"{'scenario':28s} {'QP':>6s} {'in dbl':>7s} {'not made':>8s} {'max use':>7s} "
          f"{'landing':>7s} {'handed':>7s} {'guard/steps':>11s} {'sat.':>5s} {'fallb.':>6s} "
          f"{'hold':>6s} {'max N':>6s} {'max Nm':>6s} {'tilted':>6s} "
          f"{'level mm':>8s} {'fast swing':>10s} {'in full':>7s} {'damper':>6s}")
    for name, r in rows:
        print(f"{name:28s} {100 * r['qp']:5.1f}% {100 * r['qp_double']:6.1f}% "
              f"{100 * r['not_produced']:7.2f}% {r['max_use']:7.2f} "
              f"{100 * r['landing']:6.1f}% {100 * r['handed']:6.1f}% "
              f"{r['guards']:4d} / {r['steps']:<4d} {100 * r['saturated']:4.1f}% "
              f"{100 * r['fallback']:5.2f}% {100 * r['hold']:5.1f}% {r['hold_f']:6.1f} "
              f"{r['hold_n']:6.2f} {100 * r['tilted']:5.1f}% "
              f"{1000 * r['level']:8.2f} {100 * r['fast']:9.1f}% {100 * r['fast_full']:6.1f}% "
              f"{100 * r['damper']:5.1f}%" + ("  FELL" if r["fell"] else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
