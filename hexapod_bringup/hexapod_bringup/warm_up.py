"""Compile every per-tick kernel into numba's on-disk cache: ``python -m hexapod_bringup.warm_up``.

The kernels (``hexapod_common/jit.py``) compile on first use and are cached next to their
sources, under a name that changes with any edit of their package. Without a cache the
first node to start compiles for about half a minute before it is ready (and several nodes
starting together each compile the same kernels). ``./dev setup`` runs this once after the
sources change, so a node started afterwards loads compiled code (about a second). After a
``colcon build``, run it once in the installed environment (``ros2 run`` works without it;
the first start is then the slow one). The cache folders of earlier sources are removed
(hexapod_common.jit.prune_stale_caches).

It runs a short walk in-process: the simulator, the gait planner, the controller with the
pendulum balance, and the state estimator in the loop, so every kernel a node calls per
tick is compiled with the signatures it is called with.
"""

from __future__ import annotations

import sys
import tempfile
import textwrap
import time

#: A short walk that touches every per-tick path (estimator in the loop, pendulum balance).
_SCENARIO = textwrap.dedent("""
    name: warm_up
    duration: 0.4
    settle_time: 0.1
    timeline:
      - {t: 0.0, speed: 0.3, heading: 0.3, turn_rate: 0.2}
    simulator: {pendulum: true}
    options: {balance: true, estimator: true}
""")


def warm_up() -> float:
    """Compile (or load) every kernel; return the seconds it took."""
    from hexapod_common.robot_config import RobotConfig
    from hexapod_vmc.core.state_estimator import warm_up_estimator

    from .scenario.inprocess import run_inprocess
    from .scenario.spec import load_scenario

    start = time.monotonic()
    warm_up_estimator(RobotConfig())        # as the estimator node calls it at start-up
    # run_inprocess calls walking_controller.warm_up_kernels first, as the nodes do.
    with tempfile.NamedTemporaryFile("w", suffix=".yaml") as f:
        f.write(_SCENARIO)
        f.flush()
        run_inprocess(load_scenario(f.name))
    return time.monotonic() - start


def main(argv: list[str] | None = None) -> int:
    from hexapod_common.jit import prune_stale_caches

    seconds = warm_up()
    stale = prune_stale_caches()
    print(f"kernels compiled and cached in {seconds:.1f} s; {len(stale)} cache folders of "
          "earlier sources removed")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
