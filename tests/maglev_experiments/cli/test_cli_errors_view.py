"""``maglev view``: bad ports, durations and bag options are refused before a server starts."""

from __future__ import annotations

import pytest
from cli_error_helpers import check

CASES = {
    "view": [
        (["--port", "70000"], ["--port", "65535"]),
        (["--port", "http"], ["--port", "not a port"]),
        (["--duration", "-1"], ["--duration", " s"]),
        (["--rate", "2"], ["--rate", "--bag"]),
        (["--loop"], ["--loop", "--bag"]),
        (["--bag", "{d}/nosuch"], ["--bag", "no such directory"]),
        (["--bag", "{d}/notbag", "--json"], ["notbag"]),
        (["--bag", "{d}", "--rate", "0"], ["--rate", "> 0"]),
        (["--max-rate-hz", "-5"], ["--max-rate-hz", "Hz"]),
    ],
    # the view of a rig's own process: refused before the rig (or the experiment's bag) exists
    "rig": [
        (["up", "--view-max-rate-hz", "200"], ["--view-max-rate-hz", "--view"]),
        (["up", "--view", "70000"], ["--view", "65535"]),
        (["up", "--view", "--view-max-rate-hz", "-1"], ["--view-max-rate-hz", "Hz"]),
        (["up", "--view", "--processes", "separate"], ["--view", "--processes one"]),
        (["experiment", "step", "--bag", "{d}/bag", "--view-max-rate-hz", "200"], ["--view-max-rate-hz", "--view"]),
        (["experiment", "step", "--bag", "{d}/bag", "--view", "http"], ["--view", "not a port"]),
    ],
}


@pytest.fixture
def dirs(tmp_path):
    (tmp_path / "notbag").mkdir()
    (tmp_path / "notbag" / "x.txt").write_text("not a bag")
    return tmp_path


@pytest.mark.parametrize("case", CASES["view"], ids=lambda c: " ".join(c[0]))
def test_view_refuses(case, dirs, capsys):
    argv, names = case
    check(["view", *(a.replace("{d}", str(dirs)) for a in argv)], names, capsys)


@pytest.mark.parametrize("case", CASES["rig"], ids=lambda c: " ".join(c[0]))
def test_a_rigs_view_refuses(case, dirs, capsys):
    argv, names = case
    check([a.replace("{d}", str(dirs)) for a in argv], names, capsys)
    assert not (dirs / "bag").exists()  # nothing started: no bag
