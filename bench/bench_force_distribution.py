#!/usr/bin/env python3
"""Force distribution and control tick benchmark: ./dev bench bench_force_distribution.

Prints, measured side by side in one run, the time per call of the full K solve (A.10),
the extended partitioned method (A.11-A.18) and the pseudo-inverse variant (A.19-A.22)
at p = 3 (hexapod tripod) and p = 100 (millipede), the fast tripod path, and one control
tick (body state -> wrench -> forces -> 18 torques). Ratios are what to read:
absolute times move with the machine's load.
"""

from __future__ import annotations

import time

import numpy as np

from hexapod_common.robot_config import RobotConfig
from hexapod_vmc.core.force_distribution import solve_full, solve_partitioned, solve_pseudo_inverse
from hexapod_vmc.core.gait_planner import GaitPlan
from hexapod_vmc.core.gait_state_machine import WalkState
from hexapod_vmc.core.measurement import Measurement
from hexapod_vmc.core.multi_leg import millipede_model
from hexapod_vmc.core.stance_distribution import TripodDistributor, tripod_model, tripod_order
from hexapod_vmc.core.walking_controller import WalkingController


def per_call(fn, min_time: float = 0.3, repeats: int = 7) -> tuple[float, float]:
    """(median, p99-ish max over repeats) seconds per call."""
    n = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        if time.perf_counter() - t0 > min_time / repeats:
            break
        n *= 2
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        samples.append((time.perf_counter() - t0) / n)
    return float(np.median(samples)), float(np.max(samples))


def tick_distribution(fn, reps: int = 20000) -> tuple[float, float]:
    """Median and p99 of single-call times [s]."""
    times = np.empty(reps)
    for i in range(reps):
        t0 = time.perf_counter()
        fn()
        times[i] = time.perf_counter() - t0
    return float(np.median(times)), float(np.percentile(times, 99))


def main() -> None:
    cfg = RobotConfig()
    rng = np.random.default_rng(0)
    wrench = np.array([2.0, -1.0, 35.0, 0.3, -0.2, 0.1])
    legs = list(cfg.tripod_indices("A"))
    order = tripod_order(np.array(cfg.sides)[legs])
    p3 = np.array(cfg.nominal_foot_positions)[legs][order]
    tripod = tripod_model(p3)
    milli = millipede_model(100, seed=0)
    print("force distribution, time per call [us] (median of 7 repeats)")
    print(f"{'case':34s} {'full':>10s} {'partitioned':>12s} {'pseudo-inv':>11s} "
          f"{'full/part':>10s} {'part/full':>10s}")
    for name, model, w in (("p = 3   (hexapod tripod)", tripod, wrench),
                           ("p = 100 (millipede, r = 194)", milli, wrench * 5)):
        full = per_call(lambda: solve_full(model, w))[0]
        part = per_call(lambda: solve_partitioned(model, w))[0]
        pinv = per_call(lambda: solve_pseudo_inverse(model, w))[0]
        print(f"{name:34s} {full * 1e6:10.1f} {part * 1e6:12.1f} {pinv * 1e6:11.1f} "
              f"{full / part:10.1f} {part / full:10.2f}")
    fast = TripodDistributor(np.array(cfg.sides)[legs][order])
    fast_t = per_call(lambda: fast.distribute(p3, wrench))[0]
    print(f"{'p = 3 fast eq. 4.13 path':34s} {'':10s} {fast_t * 1e6:12.1f}")

    ctl = WalkingController(cfg)
    kin = ctl.kin
    q = kin.inverse(np.array(cfg.nominal_foot_positions) + rng.uniform(-0.02, 0.02, (6, 3)))
    meas = Measurement(0.0, q, np.zeros((6, 3)), 0.148, np.eye(3), np.array([0.18, 0.01, -0.02]),
                       np.array([0.01, 0.0, 0.02]), np.ones(6, bool))

    def plan(stance, share_a):
        return GaitPlan(0.0, WalkState.DOUBLE_SUPPORT, stance, share_a, (0.2, 0.0), 0.0, 0.15,
                        0.0, 0.0, kin.foot_positions(q), np.zeros((2, 3)), (0.0, 0.0),
                        (0.0, 0.0), 0, 0)

    single = np.zeros(6, bool)
    single[legs] = True
    one, both = plan(single, 1.0), plan(np.ones(6, bool), 0.5)
    med, p99 = tick_distribution(lambda: ctl.update(meas, one))
    print(f"\ncontrol tick (state -> wrench -> forces -> 18 torques), single support: "
          f"median {med * 1e6:.1f} us, p99 {p99 * 1e6:.1f} us")
    med2, p992 = tick_distribution(lambda: ctl.update(meas, both))
    print(f"control tick, double support: median {med2 * 1e6:.1f} us, "
          f"p99 {p992 * 1e6:.1f} us")

if __name__ == "__main__":
    main()
