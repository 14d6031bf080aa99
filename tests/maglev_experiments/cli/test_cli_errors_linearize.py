"""``maglev linearize``: every bad input is one named line, exit 2 (JSON under --json)."""

from __future__ import annotations

import pytest
from cli_error_helpers import check

CASES = {
    "linearize": [
        (["linearize", "nosuch"], ["MODEL", "nosuch"]),  # was an UnknownModelError traceback
        (["linearize", "nosuch", "--json"], ["MODEL", "nosuch"]),
        (["linearize", "ball_inoue", "--params", "nosuch"], ["--params", "nosuch"]),
        (["linearize", "ball_inoue", "--params", "/no/such/set.yaml"], ["--params", "no such file"]),
        (["linearize", "ball_inoue", "--controller", "nosuch"], ["--controller", "nosuch"]),  # was UnknownLawError
        (["linearize", "ball_inoue", "--controller", "pd", "--rate", "0"], ["--rate", "Hz"]),  # ZeroDivisionError
        (["linearize", "ball_inoue", "--rate", "nan", "--json"], ["--rate", "Hz"]),
        (["linearize", "ball_inoue", "--rate", "-inf"], ["--rate"]),
        (["linearize", "ball_inoue", "--rate", "fast"], ["--rate", "'fast'"]),
        (["linearize", "ball_inoue", "--set", "mass_kg=nan"], ["--set", "mass_kg", "finite"]),
        (["linearize", "ball_inoue", "--set", "mass_kg=-1"], ["--set mass_kg", "kg"]),
        (["linearize", "ball_inoue", "--set", "no_such_field=1"], ["--set no_such_field"]),
        (["linearize", "ball_inoue", "--set", "mass_kg"], ["--set", "name=value"]),
        (["linearize", "ball_inoue", "--controller", "pd", "--set", "pd.kp=-1"], ["--set pd.kp", "A/m"]),
        (["linearize", "ball_inoue", "--controller", "pd", "--set", "pd.nosuch=1"], ["--set pd.nosuch"]),
        (["linearize", "ball_inoue", "--controller", "lqr", "--set", "pd.kp=1"], ["--set pd.kp", "'lqr'"]),
        (["linearize", "ball_inoue", "--set", "pd.kp=1"], ["--set pd.kp", "--controller"]),
        (["linearize", "ball_inoue", "--controller", "hinf"], ["controller_file"]),
        (["linearize"], ["MODEL"]),
    ],
}


@pytest.mark.parametrize(("argv", "names"), CASES["linearize"], ids=" ".join)
def test_linearize_refuses(argv, names, capsys):
    check(argv, names, capsys)
