"""The realtime plant's metronome and pacer: ticks on a thread of their own under the sample lock, one
at a time, a clean stop, failures that end the run as a result (no timing asserted: speed and
lateness are bench_realtime's)."""

from __future__ import annotations

import sys
import threading
import time

import pytest

from maglev_plant.metronome import Metronome, RealtimePacer, set_timer_slack


def test_it_ticks_on_its_own_thread_holding_the_lock_one_tick_at_a_time() -> None:
    lock = threading.RLock()
    seen: list[tuple[int, bool]] = []
    inside = [0]
    overlapped = [False]
    enough = threading.Event()

    def tick() -> None:
        inside[0] += 1
        overlapped[0] |= inside[0] > 1
        seen.append((threading.get_ident(), lock._is_owned()))  # type: ignore[attr-defined]
        inside[0] -= 1
        if len(seen) >= 20:
            enough.set()

    m = Metronome(lambda: 0.0, tick, lock=lock)  # every sample long due: it ticks back to back
    m.start()
    try:
        assert enough.wait(10.0)
    finally:
        assert m.stop(timeout_s=10.0)
    assert {ident for ident, _ in seen} == {m._thread.ident} != threading.get_ident()
    assert all(held for _, held in seen) and not overlapped[0]
    assert m.error is None and m.ticks >= 20


def test_a_callback_holding_the_lock_keeps_the_next_tick_out_until_it_is_done() -> None:
    lock = threading.RLock()
    ticked = threading.Event()
    m = Metronome(lambda: 0.0, ticked.set, lock=lock)
    with lock:  # (what a controller's law switch does on the executor's thread)
        m.start()
        assert not ticked.wait(0.2)
    assert ticked.wait(10.0)
    assert m.stop(timeout_s=10.0)


def test_it_never_ticks_before_the_due_time() -> None:
    due_s = time.monotonic() + 0.2
    ticked_at: list[float] = []
    done = threading.Event()

    def tick() -> None:
        ticked_at.append(time.monotonic())
        done.set()

    m = Metronome(lambda: due_s if not ticked_at else due_s + 3600.0, tick, lock=threading.RLock())
    m.start()
    try:
        assert done.wait(10.0)
        assert ticked_at[0] >= due_s  # (how long after depends on the machine)
    finally:
        assert m.stop(timeout_s=10.0)


def test_stop_ends_a_thread_that_waits_for_a_far_due_time() -> None:
    far = Metronome(lambda: time.monotonic() + 3600.0, lambda: None, lock=threading.RLock())
    far.start()
    assert far.running and far.stop(timeout_s=10.0) and not far.running
    assert far.ticks == 0


def test_a_tick_that_raises_ends_the_thread_and_is_kept() -> None:
    def gone() -> None:
        raise RuntimeError("publisher destroyed")

    m = Metronome(lambda: 0.0, gone, lock=threading.RLock())
    m.start()
    m._thread.join(10.0)
    assert not m.running and m.ticks == 0 and isinstance(m.error, RuntimeError)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl(PR_SET_TIMERSLACK) is Linux's")
def test_the_fine_timer_slack_is_set_on_linux() -> None:
    result: list[bool] = []
    t = threading.Thread(target=lambda: result.append(set_timer_slack(1000)))
    t.start()
    t.join(10.0)
    assert result == [True]


def _pacer(advance, finished=lambda: False):  # type: ignore[no-untyped-def]
    behind: list[str] = []
    failed: list[BaseException] = []
    pacer = RealtimePacer(1000.0, advance=advance, finished=finished, behind=behind.append, failed=failed.append)
    return pacer, behind, failed


def test_the_pacer_computes_every_sample_due_and_stops_when_the_run_is_over() -> None:
    count = [0]
    pacer, _, failed = _pacer(lambda: count.__setitem__(0, count[0] + 1), finished=lambda: count[0] >= 50)
    pacer.start(threading.RLock(), name="metronome test")
    assert pacer.metronome is not None
    pacer.metronome._thread.join(30.0)
    assert not pacer.metronome.running and count[0] == 50 and not failed
    report = pacer.report()
    assert report.samples == 50 and report.rate_hz == 1000.0


def test_a_sample_that_raises_is_reported_once_and_ends_the_pacing() -> None:
    def advance() -> None:
        raise ValueError("non-finite state")

    pacer, _, failed = _pacer(advance)
    pacer.start(threading.RLock(), name="metronome test")
    assert pacer.metronome is not None
    pacer.metronome._thread.join(30.0)
    assert not pacer.metronome.running
    assert len(failed) == 1 and isinstance(failed[0], ValueError)


def test_a_pacer_not_started_reports_nothing_yet() -> None:
    pacer, _, _ = _pacer(lambda: None)
    report = pacer.report()
    assert report.samples == 0 and report.holds_rate
    pacer.stop()  # (nothing to stop: no error)


def test_a_behind_report_that_raises_ends_the_pacing_through_failed_too() -> None:
    def behind(_why: str) -> None:
        raise RuntimeError("events publisher destroyed")

    failed: list[BaseException] = []
    slow = [0]

    def advance() -> None:  # late from the start: the first tick is behind, and says so
        slow[0] += 1
        time.sleep(0.003)

    pacer = RealtimePacer(1000.0, advance=advance, finished=lambda: False, behind=behind, failed=failed.append)
    pacer.start(threading.RLock(), name="metronome test")
    assert pacer.metronome is not None
    pacer.metronome._thread.join(30.0)
    assert not pacer.metronome.running and len(failed) == 1 and isinstance(failed[0], RuntimeError)
