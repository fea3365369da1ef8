"""StampBuffer: the nodes' per-stamp message tables."""

from __future__ import annotations

from hexapod_vmc.stamp_buffer import StampBuffer

MS = 1_000_000


def test_keeps_a_window_behind_the_newest():
    buf = StampBuffer(10 * MS)
    for k in range(0, 30, 2):
        buf.put(k * MS, k)
    assert sorted(buf) == [k * MS for k in range(18, 30, 2)]   # 18 ms .. 28 ms kept


def test_time_going_backwards_starts_afresh():
    """After a simulator reset the new, smaller stamps are kept and old ones are gone."""
    buf = StampBuffer(10 * MS)
    for k in range(0, 200, 2):
        buf.put(k * MS, "before")
    buf.put(0, "after")
    buf.put(2 * MS, "after")
    assert dict(buf) == {0: "after", 2 * MS: "after"}


def test_latest_within_tolerance():
    buf = StampBuffer(100 * MS)
    buf.put(10 * MS, "a")
    buf.put(20 * MS, "b")
    assert buf.latest_within(20 * MS, 0) == "b"
    assert buf.latest_within(24 * MS, 5 * MS) == "b"
    assert buf.latest_within(24 * MS, 3 * MS) is None
    assert buf.latest_within(24 * MS, 0) is None


def test_an_older_stamp_within_the_window_is_kept_beside_the_others():
    """A late or stray message between two ticks neither wipes nor moves the buffer."""
    buf = StampBuffer(10 * MS)
    for k in range(100, 120, 2):
        buf.put(k * MS, k)
    before = dict(buf)
    buf.put(113 * MS + 1, "stray")
    assert buf.newest == 118 * MS and dict(buf) == {**before, 113 * MS + 1: "stray"}
    assert not buf.went_back(109 * MS) and buf.went_back(107 * MS)
