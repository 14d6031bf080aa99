"""``maglev demo`` and ``maglev up``: bad numbers, models and domains are refused before a graph starts.

(``maglev up`` lives in cli/up.py: only what fails before its rig probe is tested here.)
"""

from __future__ import annotations

import pytest
from cli_error_helpers import check

CASES = {
    "demo": [
        (["demo", "--rate", "nan"], ["--rate", "Hz"]),
        (["demo", "--rate", "-1", "--json"], ["--rate", "Hz"]),
        (["demo", "--impulse", "--rate", "0"], ["--rate", "Hz"]),  # 0 used to mean the default rate
        (["demo", "--impulse", "--duration", "-1"], ["--duration", " s"]),
        (["demo", "--impulse", "--duration", "nan"], ["--duration", " s"]),
        (["demo", "--impulse", "--duration", "0.5"], ["--duration", "1.004 s"]),  # was the protocol's duration_s
        (["demo", "--impulse", "--impulse-mns", "inf"], ["--impulse-mns", "mN s"]),
        (["demo", "--impulse", "--band-mm", "-1"], ["--band-mm", "mm"]),  # came after the run's log lines
        (["demo", "--impulse", "--model", "nosuch"], ["--model", "nosuch"]),  # was an UnknownModelError traceback
        (["demo", "--model", "ball_hata"], ["--model", "--impulse"]),  # was ignored
        (["demo", "--impulse", "--domain-id", "-1"], ["--domain-id", "232"]),  # was accepted
        (["demo", "--impulse", "--domain-id", "9999", "--json"], ["--domain-id", "232"]),
        (["demo", "--out", "{d}/file"], ["--out", "not a directory"]),  # NotADirectoryError after start-up
        (["demo", "--out", "{d}"], ["--out", "holds a bag already"]),
    ],
    "up": [
        (["up", "--rate", "nan"], ["rate"]),
        (["up", "--rate", "fast"], ["--rate", "'fast'"]),
        (["up", "--duration", "-1", "--json"], ["duration"]),
        (["up", "--set", "pd.kp=nan"], ["--set", "pd.kp"]),
        (["up", "--mode", "sometimes"], ["--mode"]),
        (["up", "--processes", "three"], ["--processes"]),
        (["up", "--set", "pd.kp=-1"], ["--set", "pd.kp", "minimum"]),
        (["up", "--set", "pd.nosuch=1", "--json"], ["--set", "pd.nosuch", "unknown setting"]),
        (["up", "--controller", "nosuch"], ["--controller", "nosuch"]),
        (["up", "--model", "nosuch", "--processes", "separate"], ["--model", "nosuch"]),
        (["up", "--initial-offset-mm", "100"], ["--initial-offset-mm", "between the magnet and the catcher"]),
    ],
}


@pytest.mark.parametrize(("argv", "names"), CASES["demo"], ids=" ".join)
def test_demo_refuses(argv, names, tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    (tmp_path / "bag").mkdir()
    check([a.replace("{d}", str(tmp_path)) for a in argv], names, capsys)


@pytest.mark.parametrize(("argv", "names"), CASES["up"], ids=" ".join)
def test_up_refuses(argv, names, capsys):
    check(argv, names, capsys)
