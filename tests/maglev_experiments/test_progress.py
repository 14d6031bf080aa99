"""The one progress bar: when it draws (the policy) and what it shows."""

from __future__ import annotations

import io
from types import SimpleNamespace

from maglev_experiments.progress import (
    ProgressLine,
    continuation_progress,
    iteration_progress,
    progress_enabled,
    progress_policy,
)


class _Clock:
    def __init__(self) -> None:
        self.now = 50.0

    def __call__(self) -> float:
        return self.now


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_policy_decides_where_bars_draw() -> None:
    log, terminal = io.StringIO(), _Terminal()
    assert not progress_enabled(log) and progress_enabled(terminal)  # default: terminals only
    with progress_policy(False):  # --json
        assert not progress_enabled(terminal)
        ProgressLine(terminal).update("quiet", 1, 2)
        with progress_policy(True):  # --progress (nested: the innermost wins)
            assert progress_enabled(log)
        assert not progress_enabled(log)
    assert terminal.getvalue() == ""
    with progress_policy(True):
        line = ProgressLine(log)
        line.update("loud", 1, 2)
        line.finish("loud: done")
    assert "loud |" in log.getvalue() and log.getvalue().endswith("\nloud: done\n")


def test_a_new_total_starts_the_next_stage_on_a_new_line() -> None:
    stream, clock = io.StringIO(), _Clock()
    line = ProgressLine(stream, enabled=True, clock=clock, min_interval_s=0.0)
    line.update("read gap", 512, 1024)
    line.update("analyse steps", 1, 3)
    line.finish()
    first, second = stream.getvalue().rstrip("\n").split("\n")
    assert first.rsplit("\r", 1)[-1].startswith("read gap |") and "50.0 %" in first
    assert second.rsplit("\r", 1)[-1].startswith("analyse steps |") and "33.3 %" in second


def test_iteration_and_continuation_adapters() -> None:
    stream, clock = io.StringIO(), _Clock()
    line = ProgressLine(stream, enabled=True, clock=clock, min_interval_s=0.0, unit="iterations")
    show = iteration_progress(line, "dk hata1998-additive")
    for k, mu in enumerate((2.0, 1.2, 0.98), start=1):
        clock.now += 5.0
        show(SimpleNamespace(iteration=k, peak_mu=mu, gamma=1.5 * mu), 8)
    line.finish()
    last = stream.getvalue().rsplit("\r", 1)[-1]
    assert "37.5 %" in last and "iteration 3/8, peak mu 0.98, gamma 1.47" in last
    assert "ETA 00:25" in last  # 2 iterations in 10 s since the first one: 5 left at 5 s each

    stream = io.StringIO()
    line = ProgressLine(stream, enabled=True, clock=clock, min_interval_s=0.0, unit="points")
    follow = continuation_progress(line, "response curve")
    for k in range(4):
        clock.now += 0.5
        follow(2, SimpleNamespace(lam=14.0 - 0.01 * k))
    line.finish()
    last = stream.getvalue().rsplit("\r", 1)[-1]
    assert last.startswith("response curve 2T at 13.97 Hz: 4 points") and "ETA" not in last
