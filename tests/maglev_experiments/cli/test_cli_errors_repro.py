"""``maglev repro PAPER``: counts, schedulers, output paths and options of other papers, one line each."""

from __future__ import annotations

import pytest
from cli_error_helpers import check

CASES = {
    "repro": [
        (["repro", "hasegawa2006", "--trials", "0"], ["--trials"]),
        (["repro", "hasegawa2006", "--trials", "many", "--json"], ["--trials", "'many'"]),
        (["repro", "hasegawa2006", "--workers", "0"], ["--workers"]),
        (["repro", "hasegawa2006", "--scheduler", "nowhere", "--trials", "1", "--out", "{d}"], ["scheduler"]),
        (["repro", "hata1998", "--trials", "3", "--out", "{d}"], ["--trials", "hata1998"]),
        (["repro", "inoue2004", "--out", "{d}/file"], ["--out", "not a directory"]),  # was FileExistsError
        (["repro", "nosuch"], ["paper", "'nosuch'"]),
    ],
}


@pytest.mark.parametrize(("argv", "names"), CASES["repro"], ids=" ".join)
def test_repro_refuses(argv, names, tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    check([a.replace("{d}", str(tmp_path)) for a in argv], names, capsys)
