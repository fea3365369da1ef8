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

import hashlib
from pathlib import Path
import shutil

from numba import config, njit

__all__ = ["kernel", "prune_stale_caches", "state_field"]

_DIGESTS: dict[Path, str] = {}
#: The cache folder each package's kernels use in this process (kernel), by package.
_CACHES: dict[Path, Path] = {}


def _package_root(source: Path) -> Path:
    """Return the top-level package folder of a module file."""
    root = source.parent
    while (root.parent / "__init__.py").is_file():
        root = root.parent
    return root


def _tree_digest(package: Path) -> str:
    """Return a digest of every module of a package (names and contents)."""
    if package not in _DIGESTS:
        digest = hashlib.sha256()
        for path in sorted(package.rglob("*.py")):
            digest.update(str(path.relative_to(package)).encode())
            digest.update(path.read_bytes())
        _DIGESTS[package] = digest.hexdigest()[:16]
    return _DIGESTS[package]


def kernel(fn):
    """Compile ``fn`` in nopython mode with the on-disk cache.

    ``error_model="numpy"``: a division by zero gives inf / NaN as in numpy instead of
    raising, and the callers check finiteness where it matters.

    The cache folder is named after the sources of ``fn``'s package and of this one:
    numba checks only the file that defines a kernel, so a kernel calling kernels of
    other modules would otherwise keep their old code after they change. Any edit of
    either package's modules compiles afresh (a few seconds, once).
    """
    package = _package_root(Path(fn.__code__.co_filename).resolve())
    digest = f"{_tree_digest(_package_root(Path(__file__).resolve()))}-{_tree_digest(package)}"
    base = Path(config.CACHE_DIR) if config.CACHE_DIR else package / "__pycache__"
    previous = config.CACHE_DIR
    config.CACHE_DIR = str(base / f"kernels-{digest}")
    if not previous:
        _CACHES[package] = Path(config.CACHE_DIR)
    try:
        return njit(cache=True, nogil=True, error_model="numpy")(fn)
    finally:
        config.CACHE_DIR = previous


def prune_stale_caches() -> list[Path]:
    """Remove the kernel cache folders left by earlier sources; return those removed.

    Every edit of a package names a new cache folder (kernel), and the old ones stay: a
    working tree collects hundreds of megabytes of them. For each package whose kernels
    this process defined, the ``kernels-*`` folders beside the one its present sources use
    are removed. Folders under a ``NUMBA_CACHE_DIR`` of the user's are left alone.
    ``./dev setup`` calls it after compiling (hexapod_bringup.warm_up).
    """
    removed = []
    for current in _CACHES.values():
        for folder in sorted(current.parent.glob("kernels-*")):
            if folder != current and folder.is_dir():
                shutil.rmtree(folder, ignore_errors=True)
                removed.append(folder)
    return removed


def state_field(index: int, kind=float, doc: str = "", array: str = "vector") -> property:
    """Return a property over entry ``index`` of the instance's ``array`` (a kernel's state).

    A class whose state a compiled kernel advances in one array keeps its named attributes
    as these: read as ``kind`` (float, int, an IntEnum), written into the array.
    """
    def get(self):
        return kind(getattr(self, array)[index])

    def put(self, value) -> None:
        getattr(self, array)[index] = value
    return property(get, put, doc=doc)
