"""``maglev identify``: every bad input is one named line, exit 2 (JSON under --json). Cases that
need a real identification bag (the wrong protocol, a set of another model) are in
``tests/ros/test_identify_demo.py``."""

from __future__ import annotations

import pytest
from cli_error_helpers import check

CASES = {
    "identify force-law": [
        (["identify", "force-law", "/no/such/bag"], ["BAG", "/no/such/bag", "no such directory"]),
        (["identify", "force-law", "/no/such/bag", "--json"], ["BAG", "no such directory"]),
        (["identify", "force-law", "{tmp}", "--mass-kg", "-1"], ["--mass-kg", "kg"]),
        (["identify", "force-law", "{tmp}", "--operating-gap-mm", "nan"], ["--operating-gap-mm", "mm"]),
        (["identify", "force-law", "{tmp}", "--gap-noise-um", "-0.1"], ["--gap-noise-um", "um"]),
        (["identify", "force-law", "{tmp}"], ["{tmp}", "metadata.yaml"]),  # a directory that is no bag
        (["identify", "force-law"], ["BAG"]),
    ],
    "identify coil": [
        (["identify", "coil", "/no/such/bag"], ["BAG", "no such directory"]),
        (["identify", "coil", "{tmp}", "--nominal-below-hz", "0"], ["--nominal-below-hz", "Hz"]),
        (["identify", "coil", "{tmp}", "--hold", "nope"], ["--hold", "'nope'"]),
    ],
    "identify model": [
        (["identify", "model", "{tmp}"], ["--out"]),
        (["identify", "model", "{tmp}", "--out", "{tmp}"], ["--out", "is a directory"]),
        (["identify", "model", "{tmp}", "--out", "{tmp}/rig.yaml"], ["{tmp}", "metadata.yaml"]),
        (["identify", "model", "{tmp}", "--out", "{tmp}/rig.yaml", "--mass-kg", "0"], ["--mass-kg", "kg"]),
    ],
    "identify demo": [
        (["identify", "demo", "--model", "nosuch"], ["--model", "nosuch"]),
        (["identify", "demo", "--model", "ball_inoue"], ["--model ball_inoue", "voltage-driven"]),
        (["identify", "demo", "--params", "nosuch", "--json"], ["--params", "nosuch"]),
        (["identify", "demo", "--gap-noise-um", "-1"], ["--gap-noise-um", "um"]),
        (["identify", "demo", "--current-noise-ma", "inf"], ["--current-noise-ma", "mA"]),
        (["identify", "demo", "--seed", "x"], ["--seed", "'x'"]),
    ],
}


def _filled(argv, names, tmp_path):
    (tmp_path / "stray.txt").write_text("not a bag")  # (an empty directory is refused as empty)
    fill = lambda text: text.replace("{tmp}", str(tmp_path))  # noqa: E731
    return [fill(a) for a in argv], [fill(n) for n in names]


@pytest.mark.parametrize("command", sorted(CASES))
def test_identify_refuses(command, capsys, tmp_path):
    for argv, names in CASES[command]:
        check(*_filled(argv, names, tmp_path), capsys)
