"""Compiled kernels for the per-tick hot paths (numba).

The control loop runs 500 times a second, and at that rate the cost of many small numpy
calls (~1 us each) dominates the arithmetic. The hot paths (leg kinematics, the tripod
distribution, the swing and joint-torque maps) are therefore written as scalar loops and
compiled with numba's ``njit``. The compiled code is cached on disk next to the source
(``__pycache__``), so only the first run after a change pays the compile time (a few
seconds); every later process loads the cache.

``NUMBA_DISABLE_JIT=1`` runs the same functions as plain Python (slow, but steppable in
a debugger); the tests compare the kernels against the general numpy implementations.
"""

from __future__ import annotations

from numba import njit

__all__ = ["kernel"]


def kernel(fn):
    """Compile ``fn`` in nopython mode with the on-disk cache.

    ``error_model="numpy"``: a division by zero gives inf / NaN as in numpy instead of
    raising, and the callers check finiteness where it matters.
    """
    return njit(cache=True, nogil=True, error_model="numpy")(fn)
