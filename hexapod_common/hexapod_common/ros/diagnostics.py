"""A node's /diagnostics status: the messages it received and could not use, counted.

The controller and the gait planner each publish one DiagnosticStatus once a second (wall
clock) on /diagnostics, named ``<package>: <node's full name>``: level WARN while a message
was skipped in the last ``WINDOW`` seconds (the message says how many and of which kinds),
OK otherwise; ERROR while the node has set an error (``set_error``: the robot has fallen),
published at once when it is set or cleared; its values are the count of every kind since
start-up, plus what the node adds (``extra``). The node logs each skipped message itself
(throttled, naming the field and the value); this is the count a monitor reads.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
import os
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType

from . import topics

#: A skipped message keeps the level at WARN for this long [s, wall time].
WINDOW = 5.0


class SkippedMessages:
    """Counts of the messages a node could not use, published on /diagnostics."""

    def __init__(self, node, package: str, extra: Callable[[], dict] | None = None,
                 period: float = 1.0) -> None:
        self.node = node
        self.name = f"{package}: {node.get_fully_qualified_name()}"
        self.counts: dict[str, int] = {}
        self.recent: deque[tuple[float, str]] = deque()
        self.extra = extra
        self.error: str | None = None
        self.pub = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        node.create_timer(period, self.publish, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def count(self, kind: str) -> int:
        """Count one skipped message of ``kind``; return the count of that kind so far."""
        self.counts[kind] = self.counts.get(kind, 0) + 1
        self.recent.append((time.monotonic(), kind))
        return self.counts[kind]

    def set_error(self, text: str | None) -> None:
        """Report ERROR with ``text`` from now on (None: no error); published at once."""
        if text != self.error:
            self.error = text
            self.publish()

    def status(self) -> DiagnosticStatus:
        now = time.monotonic()
        while self.recent and now - self.recent[0][0] > WINDOW:
            self.recent.popleft()
        st = DiagnosticStatus()
        st.name = self.name
        st.hardware_id = f"pid {os.getpid()}"
        if self.error is not None:
            st.level = DiagnosticStatus.ERROR
            st.message = self.error
        elif self.recent:
            kinds = sorted({k for _, k in self.recent})
            st.level = DiagnosticStatus.WARN
            st.message = (f"{len(self.recent)} messages skipped in the last {WINDOW:g} s: "
                          + ", ".join(kinds))
        else:
            st.level = DiagnosticStatus.OK
            st.message = "ok"
        values = {f"skipped {k}": v for k, v in sorted(self.counts.items())}
        if self.extra is not None:
            values.update(self.extra())
        st.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        return st

    def publish(self) -> None:
        arr = DiagnosticArray()
        arr.header.stamp = self.node.get_clock().now().to_msg()
        arr.status = [self.status()]
        self.pub.publish(arr)
