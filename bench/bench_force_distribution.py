#!/usr/bin/env python3
"""Force distribution and control tick benchmark: ./dev bench bench_force_distribution.

Prints, measured side by side in one run, the time per call of the full K solve (A.10),
the extended partitioned method (A.11-A.18) and the pseudo-inverse variant (A.19-A.22)
at p = 3 (hexapod tripod) and p = 100 (millipede), the fast tripod path, and one control
tick (body state -> wrench -> forces -> 18 torques; also at 0.8 m/s, with the fast swing's
inertia shaping). Then the distribution over all feet
in contact (admissible_distribution): one QP solve by DAQP (the project's solver) and by
quadprog, beside the thesis' closed form, for 3 and 6 feet (median and p99 of single
solves), and the control tick with and without the QP. Ratios are what to read: absolute
times move with the machine's load.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import quadprog

from hexapod_common.robot_config import RobotConfig
from hexapod_vmc.core import admissible_distribution as ad
from hexapod_vmc.core.force_distribution import solve_full, solve_partitioned, solve_pseudo_inverse
from hexapod_vmc.core.gait_planner import GaitPlan
from hexapod_vmc.core.gait_state_machine import WalkState
from hexapod_vmc.core.measurement import Measurement
from hexapod_vmc.core.multi_leg import millipede_model
from hexapod_vmc.core.stance_distribution import (
    HexapodForceDistribution,
    TripodDistributor,
    tripod_model,
    tripod_order,
)
from hexapod_vmc.core.swing_controller import SwingGains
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
    # At 0.8 m/s (the body moving so), with and without the fast swing's inertia shaping
    # of the three swing feet.
    fast = dataclasses.replace(one, v_xy=(0.8, 0.0))
    moving = dataclasses.replace(meas, v_B=np.array([0.8, 0.01, -0.02]))
    plain = WalkingController(cfg, swing_gains=SwingGains(reference_mass=0.0))
    for name, c_ in (("with inertia shaping", ctl), ("without (reference_mass 0)", plain)):
        assert not c_.update(moving, fast).qp_solved
        med3, p993 = tick_distribution(lambda: c_.update(moving, fast))
        print(f"control tick, single support at 0.8 m/s, {name}: median "
              f"{med3 * 1e6:.1f} us, p99 {p993 * 1e6:.1f} us")

    qp_solves(cfg)
    thesis = WalkingController(cfg, distribution=ad.DistributionParams(method="thesis"))
    skew = plan(np.ones(6, bool), 0.7)
    for pitch in (0.05, 0.08, 0.1, 0.12):
        c, s = np.cos(pitch), np.sin(pitch)
        pitched = Measurement(0.0, q, np.zeros((6, 3)), 0.148,
                              np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
                              np.array([0.18, 0.01, -0.02]), np.array([0.01, 0.0, 0.02]),
                              np.ones(6, bool))
        if ctl.update(pitched, skew).qp_solved:
            break
    assert ctl.update(pitched, skew).qp_solved
    print("\ncontrol tick, double support where the thesis' forces pull (pitched body):")
    for name, c_ in (("qp method (QP solved)", ctl), ("thesis method", thesis)):
        med, p99 = tick_distribution(lambda: c_.update(pitched, skew))
        print(f"  {name:28s} median {med * 1e6:6.1f} us, p99 {p99 * 1e6:6.1f} us")


def qp_problem(cfg, n: int):
    """Build a QP of n feet: solve_qp's arguments and the same problem for quadprog.

    3 feet: tripod A alone; 6: double support at share 0.7; a wrench whose thesis forces
    need the QP.
    """
    feet = np.array(cfg.nominal_foot_positions, dtype=float)
    share_a = 1.0 if n == 3 else 0.7
    wrench = np.array([4.0, 1.5, 34.0, 1.0, -4.0 if n == 6 else -1.0, 0.4])
    a = np.array(cfg.tripod_indices("A"))
    share = np.where(np.isin(np.arange(6), a), share_a, 1.0 - share_a)
    ref = HexapodForceDistribution(cfg.sides, cfg.tripod_indices("A"),
                                   cfg.tripod_indices("B")).distribute(feet, wrench, share_a)
    legs = np.flatnonzero(share > 0).astype(np.int64)
    frame = np.empty((3, 3))
    ad.ground_frame_kernel(np.eye(3), frame)
    params = ad.DistributionParams(friction_coefficient=0.6)
    args = (ad.QPWorkspace(), feet, legs, legs.size, share, ref.forces, wrench, frame, 1.0,
            params.max_foot_force, params.mu)
    H, g, A, bu, bl, sense = args[0].problems[legs.size, ad.EXACT]
    ad.qp_problem_kernel(*args[1:], ad.EXACT, ad.PRIORITY, H, g, A, bu, bl, sense)
    # quadprog: min 1/2 x'Gx - a'x, C'x >= b, the first meq rows equalities.
    rows = [A[:6]]
    bounds = [bu[:6]]
    for r in range(6, A.shape[0]):
        if bl[r] > -1e29:
            rows.append(A[r:r + 1])
            bounds.append(bl[r:r + 1])
        rows.append(-A[r:r + 1])
        bounds.append(-bu[r:r + 1])
    C, b = np.vstack(rows).T.copy(), np.concatenate(bounds)
    return args, (H.copy(), -g.copy(), C, b, 6), ref, wrench, feet, share_a


def qp_solves(cfg) -> None:
    print("\nforce distribution over all feet in contact, one solve [us] (median / p99 of "
          "20000)")
    print(f"{'feet':>5s} {'closed form':>15s} {'DAQP':>15s} {'quadprog':>15s} "
          f"{'DAQP/closed':>12s} {'quadprog/DAQP':>14s}")
    for n in (3, 6):
        args, qp_args, ref, wrench, feet, share_a = qp_problem(cfg, n)
        x, mode = ad.solve_qp(*args)
        assert mode == ad.EXACT
        x_qp = quadprog.solve_qp(*qp_args)[0]
        assert np.abs(x - x_qp).max() < 1e-6        # the same optimum
        dist = HexapodForceDistribution(cfg.sides, cfg.tripod_indices("A"),
                                        cfg.tripod_indices("B"))
        closed = tick_distribution(lambda: dist.distribute(feet, wrench, share_a))
        daqp_t = tick_distribution(lambda: ad.solve_qp(*args))
        quad_t = tick_distribution(lambda: quadprog.solve_qp(*qp_args))
        cell = lambda t: f"{t[0] * 1e6:6.1f} / {t[1] * 1e6:6.1f}"  # noqa: E731
        print(f"{n:5d} {cell(closed):>15s} {cell(daqp_t):>15s} {cell(quad_t):>15s} "
              f"{daqp_t[0] / closed[0]:12.1f} {quad_t[0] / daqp_t[0]:14.1f}")


if __name__ == "__main__":
    main()
