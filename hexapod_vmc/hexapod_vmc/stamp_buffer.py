"""Messages kept by stamp, for the nodes that join several topics of one state (ROS-free).

A node that needs /joint_states, /odom, ... of the same header.stamp keeps each topic's
recent messages in a StampBuffer. Entries older than ``keep_ns`` behind the newest are
dropped; when time goes backwards (a simulator reset) the buffer starts afresh, so old
stamps can neither be joined with new ones nor push the new ones out.
"""

from __future__ import annotations

from typing import Any


class StampBuffer(dict):
    """stamp [ns] -> message, holding the last ``keep_ns`` of simulated time."""

    def __init__(self, keep_ns: int) -> None:
        super().__init__()
        if keep_ns < 0:
            raise ValueError(f"keep_ns must be >= 0, got {keep_ns}")
        self.keep_ns = int(keep_ns)
        self.newest = -1

    def put(self, ns: int, value: Any) -> None:
        if ns < self.newest:
            self.clear()                    # time went backwards: a reset
        self.newest = ns
        self[ns] = value
        for old in [k for k in self if k < ns - self.keep_ns]:
            del self[old]

    def latest_within(self, ns: int, tolerance_ns: int) -> Any | None:
        """Return the entry at ``ns``, else the newest one at most ``tolerance_ns`` older."""
        if ns in self:
            return self[ns]
        older = [k for k in self if ns - tolerance_ns <= k <= ns]
        return self[max(older)] if older else None

    def drop_newer(self, ns: int) -> None:
        """Forget the entries newer than ``ns``.

        Another topic showed that time went back to ``ns``: they belong to the run before
        the reset.
        """
        for k in [k for k in self if k > ns]:
            del self[k]
        self.newest = max(self, default=-1)
