"""``maglev up --mode realtime --json`` accounts for time: samples, overruns, worst lateness."""

from __future__ import annotations

import json

from maglev_experiments.cli.main import main


def test_realtime_run_reports_its_accounting(capfd) -> None:
    code = main(["up", "--mode", "realtime", "--duration", "0.5", "--json"])
    out = json.loads(capfd.readouterr().out)
    assert "realtime" in out, out
    rt = out["realtime"]
    assert set(rt) >= {"samples", "overruns", "max_lateness_s"}
    assert rt["samples"] == 500 and 0 <= rt["overruns"] <= rt["samples"]
    assert rt["max_lateness_s"] >= 0.0 and rt["rate_hz"] == 1000.0
    assert code == (0 if rt["holds_rate"] else 1)


def test_a_rate_this_machine_cannot_hold_is_said(capfd) -> None:
    # 50 kHz in real time through the Python graph: about 6-8k samples/s here, far from it.
    code = main(["up", "--mode", "realtime", "--rate", "50000", "--duration", "0.5", "--json"])
    captured = capfd.readouterr()
    rt = json.loads(captured.out)["realtime"]
    assert rt["holds_rate"] is False and rt["overruns"] > 0 and rt["achieved_rate_hz"] < 50000
    assert "could not hold 50000 Hz in real time" in captured.err
    assert code == 1
