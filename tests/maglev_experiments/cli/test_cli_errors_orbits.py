"""``maglev orbits response-curve|diagram|stability-limit``: ranges, numbers, models and laws, one line each."""

from __future__ import annotations

import pytest
from cli_error_helpers import check, every_case

RC = ["orbits", "response-curve", "ball_inoue"]
DG = ["orbits", "diagram", "ball_inoue"]
SL = ["orbits", "stability-limit", "ball_inoue", "--param", "alpha"]

CASES = {
    "orbits response-curve": [
        ([*RC, "--freq", "16:8"], ["--freq", "reversed"]),  # was accepted silently
        ([*RC, "--freq", "8:8"], ["--freq", "empty"]),
        ([*RC, "--freq", "8"], ["--freq", "FROM:TO"]),
        ([*RC, "--freq", "a:b", "--json"], ["--freq", "FROM:TO"]),
        ([*RC, "--freq", "nan:16"], ["--freq", "finite"]),
        ([*RC, "--freq", "8:inf"], ["--freq", "finite"]),
        ([*RC, "--freq", "0:16"], ["--freq", "> 0 Hz"]),
        ([*RC, "--freq", "8:16", "--period", "3"], ["--period", "'3'"]),  # was accepted silently
        ([*RC, "--freq", "8:16", "--f0", "nan"], ["--f0", " N"]),
        ([*RC, "--freq", "8:16", "--rate", "0", "--form", "sampled"], ["--rate", "Hz"]),  # ZeroDivisionError
        (["orbits", "response-curve", "nosuch", "--freq", "8:16"], ["MODEL", "nosuch"]),  # UnknownModelError
        ([*RC, "--freq", "8:16", "--controller", "nosuch"], ["--controller", "nosuch"]),  # UnknownLawError
        ([*RC, "--freq", "8:16", "--params", "nosuch", "--json"], ["--params", "nosuch"]),
        ([*RC, "--freq", "8:16", "--set", "no_such_field=1"], ["--set no_such_field"]),
        ([*RC, "--freq", "8:16", "--set", "pd.kp=-1"], ["--set pd.kp", "minimum"]),
        ([*RC, "--freq", "8:16", "--set", "lqr.r=1"], ["--set lqr", "--controller is 'pd'"]),
        ([*RC, "--freq", "15:16", "--form", "sampled"], ["sampled-data"]),
    ],
    "orbits diagram": [
        ([*DG, "--freq", "16:8"], ["--freq", "reversed"]),
        ([*DG, "--freq", "8:16", "--step", "0"], ["--step", "Hz"]),
        ([*DG, "--freq", "8:16", "--step", "nan", "--json"], ["--step", "Hz"]),
        ([*DG, "--freq", "8:16", "--transient", "-1"], ["--transient"]),
        ([*DG, "--freq", "8:16", "--record", "0"], ["--record"]),
        ([*DG, "--freq", "8:16", "--direction", "sideways"], ["--direction"]),
        ([*DG], ["--freq"]),
    ],
    "orbits stability-limit": [
        (["orbits", "stability-limit", "ball_inoue", "--param", "nosuch"], ["--param nosuch"]),  # UnknownNameError
        ([*SL, "--range", "3:1"], ["--range", "reversed"]),
        ([*SL, "--range", "1:1", "--json"], ["--range", "empty"]),
        ([*SL, "--range", "x"], ["--range", "FROM:TO"]),
        ([*SL, "--scan", "1"], ["--scan"]),
        ([*SL, "--f0", "inf"], ["--f0"]),
    ],
}


@pytest.mark.parametrize(("argv", "names"), every_case(CASES))
def test_refuses(argv, names, capsys):
    check(argv, names, capsys)
