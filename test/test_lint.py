"""Lint as ROS packages do it (ament_flake8, ament_pep257), with ruff and ruff.toml.

Lint as ROS packages do it (ament_flake8, ament_pep257), with ruff and ruff.toml: 99 columns,
pyflakes and pycodestyle, import order, pep257 where docstrings exist.
"""

from __future__ import annotations

from pathlib import Path
import subprocess
import sys

REPO = Path(__file__).resolve().parent.parent


def test_the_code_is_lint_clean():
    ruff = Path(sys.prefix) / "bin" / "ruff"
    proc = subprocess.run([str(ruff), "check", "--no-cache", "--output-format", "concise", "."],
                          cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-6000:] + proc.stderr[-2000:]
    assert "All checks passed" in proc.stdout


def test_the_linter_reads_the_project_settings():
    """A line of 101 columns and a misordered import are caught (the check is not empty)."""
    ruff = Path(sys.prefix) / "bin" / "ruff"
    bad = 'import sys\nimport os\n\nX = "' + "x" * 95 + '"\nprint(sys, os)\n'
    proc = subprocess.run([str(ruff), "check", "--no-cache", "--output-format", "concise",
                           "--stdin-filename", "probe.py", "-"], cwd=REPO, input=bad,
                          capture_output=True, text=True)
    assert "E501" in proc.stdout and "I001" in proc.stdout, proc.stdout
