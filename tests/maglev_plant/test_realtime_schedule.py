"""Realtime accounting (ROS-free): due samples, lateness, overruns, a rate the machine cannot hold."""

from __future__ import annotations

import math

import pytest

from maglev_plant.realtime import MAX_BURST, WARN_PERIOD_S, RealtimeSchedule


def test_on_time_samples_are_not_overruns() -> None:
    s = RealtimeSchedule(1000.0, start_s=10.0)
    for k in range(1000):
        now = 10.0 + k * 1e-3 + 2e-4  # every sample starts 0.2 ms after it is due
        assert s.due(now) == 1
        s.record(now)
    assert (s.samples, s.overruns) == (1000, 0)
    assert s.max_lateness_s == pytest.approx(2e-4)
    assert not s.behind and s.holds_rate
    assert s.report(10.9995).achieved_rate_hz == pytest.approx(1000.0, rel=2e-3)


def test_a_stall_makes_the_samples_due_and_late() -> None:
    s = RealtimeSchedule(1000.0, start_s=0.0)
    s.record(0.0)
    # 25 ms without a callback: samples 2..26 are due now, computed in one burst.
    due = s.due(0.025)
    assert due == 25
    lateness = [s.record(0.025) for _ in range(due)]
    assert lateness[0] == pytest.approx(0.024) and lateness[-1] == pytest.approx(0.0, abs=1e-12)
    assert s.overruns == 23  # those later than one period (1 ms): 24 ms ... 2 ms late
    assert s.max_lateness_s == pytest.approx(0.024)
    assert s.behind
    assert s.due(0.025) == 0


def test_a_burst_is_capped() -> None:
    s = RealtimeSchedule(20000.0, start_s=0.0)
    assert s.due(1.0) == MAX_BURST


def test_a_rate_the_machine_cannot_hold_is_told_from_a_stall() -> None:
    # Asked for 20 kHz, computing 5 kHz: every sample is later than the one before.
    s = RealtimeSchedule(20000.0, start_s=0.0)
    t = 0.0
    for _ in range(5000):
        s.record(t)
        t += 2e-4
    assert not s.holds_rate
    assert s.report(t).achieved_rate_hz == pytest.approx(5000.0, rel=1e-3)
    # A single stall does not mean the rate cannot be held.
    s2 = RealtimeSchedule(1000.0, start_s=0.0)
    for k in range(1000):
        s2.record(k * 1e-3 + (0.01 if k == 500 else 0.0))
    assert s2.holds_rate and s2.overruns == 1


def test_warnings_at_most_once_a_second_and_only_while_behind() -> None:
    s = RealtimeSchedule(1000.0, start_s=0.0)
    s.record(0.0)
    assert not s.warning_due(0.0)  # on time: nothing to say
    s.record(0.5)  # sample 2 due at 1 ms, computed at 0.5 s
    assert s.warning_due(0.5)
    assert not s.warning_due(0.5 + WARN_PERIOD_S / 2)
    s.record(0.9)
    assert s.warning_due(0.5 + WARN_PERIOD_S)


@pytest.mark.parametrize("rate", [0.0, -1.0, math.inf, math.nan])
def test_bad_rate_is_refused_naming_it(rate: float) -> None:
    with pytest.raises(ValueError, match="rate_hz"):
        RealtimeSchedule(rate, start_s=0.0)


def test_overruns_leave_the_window_a_second_after_they_happened() -> None:
    """`behind` and `holds_rate` count the last second only (kept as samples come and go, not recounted)."""
    s = RealtimeSchedule(1000.0, start_s=0.0, first_index=0)
    for k in range(10):  # ten samples each two periods late, then on time
        s.record(k * 1e-3 + 2e-3)
    assert s.behind and not s.holds_rate and s.overruns == 10
    for k in range(10, 1005):  # (the last overrun started at 0.011 s; the window reaches back to 0.004 s)
        s.record(k * 1e-3)
    assert s.behind, "the last overrun is less than a second old"
    for k in range(1005, 1100):
        s.record(k * 1e-3)
    assert not s.behind and s.holds_rate and s.overruns == 10  # the total stays

