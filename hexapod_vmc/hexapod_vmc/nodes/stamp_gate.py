"""A node's check of message stamps against the simulation clock, with warnings and counts.

The ROS side of ``stamp_buffer.TimeBase``: a message whose stamp is not of this run is
held aside (TimeBase.refuse), counted on the node's /diagnostics (``node.skipped``, a
hexapod_common.ros.diagnostics.SkippedMessages) and warned about, once a second per kind.
"""

from __future__ import annotations

from hexapod_common.ros.node_main import ThrottledLogger

from ..stamp_buffer import CLOCK_AHEAD_NS, TimeBase


class StampGate:
    """Admit messages stamped within the clock's window (TimeBase) for ``node``."""

    def __init__(self, node, behind_ns: int, ahead_ns: int = CLOCK_AHEAD_NS) -> None:
        self.node = node
        self.time_base = TimeBase(behind_ns, ahead_ns)
        self.throttled = ThrottledLogger(node.get_logger())   # once a second per kind

    def admit(self, key: str, ns: int, value) -> bool:
        """Whether a message of ``key`` stamped ``ns`` belongs to this run."""
        problem = self.time_base.problem(ns)
        if problem is None:
            return True
        self.time_base.refuse(ns, key, value)
        n = self.node.skipped.count(f"{key} stamp")
        self.throttled.warning(key, f"{key} message skipped: {problem} ({n} skipped so far)",
                               1.0)
        return False
