"""Messages kept by stamp, for the nodes that join several topics of one state (ROS-free).

A node that needs /joint_states, /odom, ... of the same header.stamp keeps each topic's
recent messages in a StampBuffer. Entries older than ``keep_ns`` behind the newest are
dropped; when time goes back by more than that (a simulator reset) the buffer starts
afresh, so old stamps can neither be joined with new ones nor push the new ones out. An
older stamp within the window (a late or stray message) is kept beside the others and
disturbs none of them. With the simulation clock published (/clock), a TimeBase checks
every stamp against it first, so only the clock can reset a node.
"""

from __future__ import annotations

from typing import Any

#: How far a state's stamp may run ahead of the clock [ns]: the simulator publishes /clock
#: after the state of the same tick, so a state is normally one tick (2 ms) ahead; a node
#: that falls behind (the watchdog steps 50 ticks at once) may see its clock lag further.
CLOCK_AHEAD_NS = 100_000_000


class StampBuffer(dict):
    """stamp [ns] -> message, holding the last ``keep_ns`` of simulated time.

    The entries are kept in stamp order (a late one is sorted in), so the old ones are
    dropped from the front: a put costs the same however many entries the window holds.
    """

    def __init__(self, keep_ns: int) -> None:
        super().__init__()
        if keep_ns < 0:
            raise ValueError(f"keep_ns must be >= 0, got {keep_ns}")
        self.keep_ns = int(keep_ns)
        self.newest = -1

    def put(self, ns: int, value: Any) -> None:
        if ns < self.newest - self.keep_ns:
            self.reset()                    # time went back beyond the window: a reset
        if ns > self.newest:
            self[ns] = value
            self.newest = ns
            cutoff = ns - self.keep_ns
            while (oldest := next(iter(self))) < cutoff:      # ns itself stays
                del self[oldest]
        elif ns in self:
            self[ns] = value
        else:                               # a late stamp: sorted in among the others
            self[ns] = value
            entries = sorted(self.items())
            self.clear()
            self.update(entries)

    def reset(self) -> None:
        """Forget every entry (a reset: time starts afresh)."""
        self.clear()
        self.newest = -1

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


class TimeBase:
    """The simulator's clock (/clock) as a node's own time base, against which it checks stamps.

    The clock is the one source of the simulation's time (as ROS's ``use_sim_time`` trusts
    it). A message stamped more than ``behind_ns`` before it (0, an old run, a stray
    sender) or more than ``ahead_ns`` after it (a wall-clock stamp) is not the state of
    this run: the node refuses it, so it cannot start a node's buffers afresh or move its
    time. Only the clock itself going back by more than ``behind_ns`` is a reset
    (``update``). The messages refused as too old are held aside, the newest ``hold`` of
    them, because around a reset the new run's first states may come before the clock that
    announces it: ``update`` hands back those within the new window.

    Until a clock has come (``now_ns`` = -1: nothing publishes one, e.g. a node driven by
    hand) nothing is refused and the buffers' own reset rule (StampBuffer) applies.
    """

    def __init__(self, behind_ns: int, ahead_ns: int, hold: int = 16) -> None:
        if behind_ns < 0 or ahead_ns < 0 or hold < 0:
            raise ValueError(f"behind_ns, ahead_ns and hold must be >= 0, got {behind_ns}, "
                             f"{ahead_ns}, {hold}")
        self.behind_ns, self.ahead_ns, self.hold = int(behind_ns), int(ahead_ns), int(hold)
        self.now_ns = -1
        self.held: list[tuple[int, str, Any]] = []

    def update(self, ns: int) -> list[tuple[int, str, Any]] | None:
        """Take a clock reading; return None, or on a reset the held messages now in window.

        The returned list (maybe empty) means time went back by more than ``behind_ns``: the
        node starts its buffers afresh and then takes those messages, oldest first.
        """
        if self.now_ns >= 0 and ns < self.now_ns - self.behind_ns:
            self.now_ns = ns
            back = sorted((m for m in self.held if self.problem(m[0]) is None),
                          key=lambda m: m[0])
            self.held = []
            return back
        self.now_ns = max(self.now_ns, ns)
        return None

    def problem(self, ns: int) -> str | None:
        """Say why a message stamped ``ns`` is not of this run, or return None if it is."""
        if self.now_ns < 0:
            return None
        if ns < self.now_ns - self.behind_ns:
            return (f"header.stamp = {ns * 1e-9:.6f} s is more than {self.behind_ns * 1e-9:g} s "
                    f"before the simulation clock ({self.now_ns * 1e-9:.6f} s)")
        if ns > self.now_ns + self.ahead_ns:
            return (f"header.stamp = {ns * 1e-9:.6f} s is more than {self.ahead_ns * 1e-9:g} s "
                    f"after the simulation clock ({self.now_ns * 1e-9:.6f} s)")
        return None

    def refuse(self, ns: int, key: str, msg: Any) -> None:
        """Hold a message refused as too old aside (bounded), in case a reset follows."""
        if ns < self.now_ns and self.hold:
            self.held.append((ns, key, msg))
            del self.held[:-self.hold]
