"""Messages kept by stamp, for the nodes that join several topics of one state (ROS-free).

A node that needs /joint_states, /odom, ... of the same header.stamp keeps each topic's
recent messages in a StampBuffer. Entries older than ``keep_ns`` behind the newest are
dropped; when time goes back by more than that (a simulator reset) the buffer starts
afresh, so old stamps can neither be joined with new ones nor push the new ones out. An
older stamp within the window (a late or stray message) is kept beside the others and
disturbs none of them.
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
        if ns < self.newest - self.keep_ns:
            self.clear()                    # time went back beyond the window: a reset
            self.newest = -1
        self[ns] = value
        if ns > self.newest:
            self.newest = ns
            for old in [k for k in self if k < ns - self.keep_ns]:
                del self[old]

    def went_back(self, ns: int) -> bool:
        """Whether a message at ``ns`` would start the buffer afresh (a reset, put())."""
        return self.newest >= 0 and ns < self.newest - self.keep_ns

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
