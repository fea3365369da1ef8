"""The compiled kernels' on-disk cache (hexapod_common/jit.py)."""

from __future__ import annotations

import subprocess
import sys
import textwrap


def test_prune_removes_the_cache_folders_of_earlier_sources_and_keeps_the_present_one(tmp_path):
    """After an edit the kernel compiles into a new folder; prune leaves only that one.

    A package of one kernel in a temporary folder, run in new processes: before and after
    an edit of its module, each run with the package's own ``__pycache__`` as the cache.
    """
    package = tmp_path / "pkg"
    package.mkdir()
    (package / "__init__.py").write_text("")
    module = package / "mod.py"
    source = textwrap.dedent("""
        from hexapod_common.jit import kernel

        @kernel
        def twice(x):
            return {factor} * x
    """)
    run = textwrap.dedent("""
        import sys
        from hexapod_common.jit import prune_stale_caches
        from pkg.mod import twice
        assert twice(2.0) == {expected}
        print(len(prune_stale_caches()) if sys.argv[1] == "prune" else 0)
    """)
    env_path = [str(tmp_path), *sys.path]
    env = {"PYTHONPATH": ":".join(env_path), "PATH": "/usr/bin:/bin"}

    def call(factor: float, what: str) -> int:
        module.write_text(source.format(factor=factor))
        out = subprocess.run([sys.executable, "-c", run.format(expected=2.0 * factor), what],
                             capture_output=True, text=True, env=env, cwd=tmp_path)
        assert out.returncode == 0, out.stderr
        return int(out.stdout.split()[-1])

    def folders() -> set:
        return {p.name for p in (package / "__pycache__").glob("kernels-*")}

    assert call(2.0, "keep") == 0
    first = folders()
    assert call(3.0, "keep") == 0
    second = folders() - first
    assert len(first) == 1 and len(second) == 1     # one folder per version of the sources
    assert call(3.0, "prune") == 1                   # the first version's folder
    left = folders()
    assert left == second
    # The present sources' folder holds the compiled kernel: a second run reuses it.
    assert any((package / "__pycache__" / second.pop()).iterdir())
    assert call(3.0, "prune") == 0
