"""StampBuffer: the nodes' per-stamp message tables."""

from __future__ import annotations

import random

import pytest

from hexapod_vmc.stamp_buffer import StampBuffer, TimeBase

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


def test_a_late_stamp_is_dropped_once_it_leaves_the_window():
    """Old entries go from the front; a late one sorted in goes when its turn comes."""
    buf = StampBuffer(10 * MS)
    for k in (100, 102, 104, 101, 106, 103, 108):
        buf.put(k * MS, k)
    assert list(buf) == [k * MS for k in (100, 101, 102, 103, 104, 106, 108)]
    buf.put(112 * MS, 112)                      # window 102 .. 112 ms
    assert list(buf) == [k * MS for k in (102, 103, 104, 106, 108, 112)]
    buf.put(103 * MS, "again")                  # a stamp already in: replaced in place
    buf.put(114 * MS, 114)                      # window 104 .. 114 ms
    assert dict(buf) == {104 * MS: 104, 106 * MS: 106, 108 * MS: 108, 112 * MS: 112,
                         114 * MS: 114}
    # Against a plain scan of the window, for an irregular order of arrival.
    rng = random.Random(3)
    buf, ref = StampBuffer(10 * MS), {}
    for k in range(2000):
        ns = (k + rng.randint(-6, 0)) * MS // 2
        buf.put(ns, k)
        newest = max(ns, max(ref, default=-1))
        ref[ns] = k
        ref = {t: v for t, v in ref.items() if t >= newest - 10 * MS}
        assert dict(buf) == ref and list(buf) == sorted(ref)


def test_the_clock_refuses_stamps_of_other_runs_and_only_it_resets():
    """Stamps 0, far back or far ahead of the clock are refused; a clock going back resets."""
    tb = TimeBase(behind_ns=100 * MS, ahead_ns=20 * MS, hold=3)
    assert tb.problem(0) is None                    # no clock yet: nothing is refused
    assert tb.update(5000 * MS) is None
    assert tb.problem(4950 * MS) is None and tb.problem(5018 * MS) is None
    assert "before the simulation clock (5.000000 s)" in tb.problem(0)
    assert "0.1 s before" in tb.problem(4899 * MS)
    assert "after the simulation clock" in tb.problem(5021 * MS)
    # An older clock reading within the window is no reset and does not move the time.
    assert tb.update(4950 * MS) is None and tb.now_ns == 5000 * MS
    # Refused old messages are held aside, the newest 3; future ones are not.
    for ns, name in ((0, "a"), (2 * MS, "b"), (1000 * MS, "c"), (4 * MS, "d"),
                     (9000 * MS, "future")):
        tb.refuse(ns, "joint state", name)
    assert [m[2] for m in tb.held] == ["b", "c", "d"]
    # The clock goes back to 2 ms: a reset; the held ones of the new window come back.
    back = tb.update(2 * MS)
    assert back is not None and [(m[0], m[2]) for m in back] == [(2 * MS, "b"), (4 * MS, "d")]
    assert tb.now_ns == 2 * MS and tb.held == []
    with pytest.raises(ValueError, match="behind_ns"):
        TimeBase(-1, 0)
