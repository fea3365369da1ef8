"""Bad-input reports are throttled before the logger is called (ThrottledLogger).

rclpy's own ``throttle_duration_sec`` looks up the caller's source line before it
throttles (docs/performance.md): a flood of bad messages cost the nodes milliseconds each.
"""

from __future__ import annotations

import pytest

pytest.importorskip("rclpy")
from hexapod_common.ros import node_main  # noqa: E402
from hexapod_common.ros.node_main import ThrottledLogger  # noqa: E402


class Recorder:
    """A logger that records what reaches it."""

    def __init__(self) -> None:
        self.lines: list[tuple[str, str]] = []

    def warning(self, text: str) -> None:
        self.lines.append(("warning", text))

    def error(self, text: str) -> None:
        self.lines.append(("error", text))


def test_one_report_per_key_and_period_and_none_reaches_the_logger_in_between(monkeypatch):
    now = [100.0]
    monkeypatch.setattr(node_main.time, "monotonic", lambda: now[0])
    log = Recorder()
    throttled = ThrottledLogger(log)
    assert [throttled.warning("a", f"bad {i}", 1.0) for i in range(1000)] == [True] + [False] * 999
    assert throttled.error("b", "other kind", 2.0)          # another key is its own
    now[0] += 0.999
    assert not throttled.warning("a", "still within the period", 1.0)
    now[0] += 0.002
    assert throttled.warning("a", "due again", 1.0)
    assert not throttled.error("b", "within its 2 s", 2.0)
    now[0] += 1.0
    assert throttled.error("b", "due again", 2.0)
    assert log.lines == [("warning", "bad 0"), ("error", "other kind"), ("warning", "due again"),
                         ("error", "due again")]
