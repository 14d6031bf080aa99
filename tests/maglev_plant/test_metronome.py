"""The realtime plant's metronome: one tick in the executor at a time, a clean stop (no timing asserted:
speed and lateness are bench_realtime's)."""

from __future__ import annotations

import threading
import time

import pytest

from maglev_plant.metronome import Metronome


def test_it_posts_one_tick_and_waits_until_that_tick_has_run() -> None:
    posted = threading.Event()
    calls: list[float] = []

    def post() -> None:
        calls.append(time.monotonic())
        posted.set()

    m = Metronome(lambda: 0.0, post, lead_s=0.0)  # every sample long due: it would post at once, always
    m.start()
    try:
        assert posted.wait(10.0)
        time.sleep(0.05)  # (room to post again, which it must not do before the tick ran)
        assert len(calls) == 1 and m.posts == 1
        posted.clear()
        m.taken()
        assert posted.wait(10.0)
        assert len(calls) == 2
    finally:
        assert m.stop(timeout_s=10.0)


def test_it_posts_the_lead_before_the_due_time() -> None:
    due_s = time.monotonic() + 0.2
    posted_at: list[float] = []
    done = threading.Event()

    def post() -> None:
        posted_at.append(time.monotonic())
        done.set()

    m = Metronome(lambda: due_s, post, lead_s=0.05)
    m.start()
    try:
        assert done.wait(10.0)
        assert posted_at[0] >= due_s - 0.05  # never before its time (when after it depends on the machine)
    finally:
        assert m.stop(timeout_s=10.0)


def test_stop_ends_a_thread_that_waits_for_a_far_due_time_or_an_untaken_tick() -> None:
    far = Metronome(lambda: time.monotonic() + 3600.0, lambda: None, lead_s=0.0)
    far.start()
    assert far.running and far.stop(timeout_s=10.0) and not far.running
    posted = threading.Event()
    stuck = Metronome(lambda: 0.0, posted.set, lead_s=0.0)
    stuck.start()
    assert posted.wait(10.0)  # its tick is never taken
    assert stuck.stop(timeout_s=10.0) and not stuck.running


def test_a_post_that_fails_ends_the_thread() -> None:
    def gone() -> None:
        raise RuntimeError("executor shut down")

    m = Metronome(lambda: 0.0, gone, lead_s=0.0)
    m.start()
    m._thread.join(10.0)
    assert not m.running and m.posts == 0


@pytest.mark.parametrize("lead_s", [-1e-6, float("nan"), float("inf")])
def test_a_bad_lead_is_refused_naming_it(lead_s: float) -> None:
    with pytest.raises(ValueError, match="lead_s"):
        Metronome(lambda: 0.0, lambda: None, lead_s=lead_s)
