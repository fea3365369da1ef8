#!/usr/bin/env python3
"""One sweep through the local pool and through a Dask cluster: ./dev bench sweep_executors.

Options: --sweep FILE_OR_NAME (default push_phases_seeds: 210 cases, config/sweeps/),
--workers N (both executors; default every core), --out DIR (default results/sweep_bench).

Runs the sweep twice from scratch, side by side in one run: ``hexapod_scenario sweep``
on its local process pool, then on a Dask distributed LocalCluster this script starts on
localhost (N worker processes, one thread each), and compares the two tables byte for
byte. Prints each run's wall time, cases per second and the ratio, the case counts and
falls, and exits 1 when the tables differ.
"""

from __future__ import annotations

import argparse
import filecmp
import os
from pathlib import Path
import shutil
import subprocess
import sys
import time


def sweep(file: str, out: Path, extra: list[str]) -> tuple[float, str]:
    """Run ``hexapod_scenario sweep`` into ``out`` afresh; return (wall time [s], summary)."""
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    run = subprocess.run([str(Path(sys.executable).parent / "hexapod_scenario"), "sweep",
                          file, "--out", str(out), "--quiet", *extra],
                         capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if run.returncode not in (0, 1):
        sys.exit(f"sweep failed ({run.returncode}):\n{run.stderr}")
    return wall, run.stdout.strip()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sweep", default="push_phases_seeds")
    ap.add_argument("--workers", type=int, default=len(os.sched_getaffinity(0)))
    ap.add_argument("--out", default="results/sweep_bench")
    args = ap.parse_args()
    from distributed import LocalCluster

    from hexapod_bringup.scenario.sweep import load_sweep, sweep_file

    name = load_sweep(sweep_file(args.sweep)).name
    root = Path(args.out)
    local_wall, local_summary = sweep(args.sweep, root / "local",
                                      ["--workers", str(args.workers)])
    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                      host="127.0.0.1", dashboard_address=None) as cluster:
        dask_wall, dask_summary = sweep(args.sweep, root / "dask",
                                        ["--dask", cluster.scheduler_address])
    a, b = root / "local" / name / "table.csv", root / "dask" / name / "table.csv"
    same = filecmp.cmp(a, b, shallow=False)
    cases = sum(1 for _ in open(a)) - 1
    print(f"sweep {name}: {cases} cases, {args.workers} workers each")
    print(f"  local pool:   {local_wall:7.1f} s  ({cases / local_wall:.2f} cases/s)  "
          f"{local_summary}")
    print(f"  Dask cluster: {dask_wall:7.1f} s  ({cases / dask_wall:.2f} cases/s)  "
          f"{dask_summary}")
    print(f"  Dask / local wall time: {dask_wall / local_wall:.2f}")
    print(f"  tables identical byte for byte: {'yes' if same else 'NO'} ({a}, {b})")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
