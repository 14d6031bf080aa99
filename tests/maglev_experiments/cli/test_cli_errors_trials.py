"""``maglev trials run``: every option's bad value, checked before any trial runs (nothing runs here)."""

from __future__ import annotations

import pytest
from cli_error_helpers import check

RUN = ["trials", "run", "--model", "ball_hata", "--law", "pd", "--impulse", "0.01", "--band-m", "1e-4",
       "--duration-s", "1", "--rate-hz", "1000", "--n", "2", "--scheduler", "serial"]


def _without(option: str) -> list[str]:
    i = RUN.index(option)
    return RUN[:i] + RUN[i + 2:]


CASES = {
    "trials run": [
        ([*_without("--model"), "--model", "nosuch"], ["--model", "nosuch"]),
        ([*_without("--law"), "--law", "nosuch"], ["--law", "nosuch"]),
        ([*RUN, "--params", "nosuch"], ["--params", "nosuch"]),  # was an UnknownModelError traceback
        ([*RUN, "--impulse", "nan"], ["--impulse", "N s"]),
        ([*RUN, "--band-m", "inf", "--json"], ["--band-m", " m"]),
        ([*RUN, "--duration-s", "-1"], ["--duration-s", " s"]),
        ([*RUN, "--rate-hz", "nan"], ["--rate-hz", "Hz"]),
        ([*RUN, "--n", "0"], ["--n"]),
        ([*RUN, "--n", "two"], ["--n", "'two'"]),
        ([*RUN, "--pulse-s", "0"], ["--pulse-s", " s"]),
        ([*RUN, "--at-s", "-0.1"], ["--at-s", " s"]),
        ([*RUN, "--at-s", "5"], ["--duration-s"]),
        ([*RUN, "--hold-s", "-1"], ["--hold-s", " s"]),
        ([*RUN, "--noise-m", "nan"], ["--noise-m", " m"]),
        ([*RUN, "--offset-m", "-1"], ["--offset-m", " m"]),
        ([*RUN, "--resistance-drift", "0.2", "--resistance-field", "resistance_ohm"], ["--resistance-drift"]),
        ([*RUN, "--resistance-drift", "0.01", "--resistance-field", "nosuch"], ["--resistance-field"]),
        ([*RUN, "--seed", "-1"], ["--seed"]),
        ([*RUN, "--workers", "0"], ["--workers"]),
        ([*RUN[:-2], "--scheduler", "nowhere"], ["--scheduler", "nowhere"]),
        ([*RUN, "--set", "no_such_field=1"], ["--set no_such_field"]),
        ([*RUN, "--design-set", "no_such_field=1"], ["--design-set no_such_field"]),
        ([*RUN, "--law-set", "kp=nan"], ["--law-set", "finite"]),
        ([*RUN, "--law-set", "nosuch=1"], ["--law-set pd.nosuch"]),  # was a BrokenProcessPool (local)
        ([*RUN, "--law-set", "kp=-1"], ["--law-set pd.kp", "minimum"]),
        ([*RUN, "--controller-file", "/no/such/k.npz"], ["--controller-file", "no such file"]),
        ([*RUN, "--csv", "/no/such/dir/t.csv"], ["--csv", "no directory"]),
        (RUN[:4], ["required"]),
    ],
}


@pytest.mark.parametrize(("argv", "names"), CASES["trials run"], ids=" ".join)
def test_trials_run_refuses(argv, names, capsys):
    check(argv, names, capsys)


def test_a_directory_for_csv_is_refused_before_the_trials(tmp_path, capsys):
    check([*RUN, "--csv", str(tmp_path)], ["--csv", "is a directory"], capsys)  # IsADirectoryError after them
