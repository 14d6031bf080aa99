"""``maglev mu bounds|design|analyze``: files, block specs, orders, one line each (nothing is designed)."""

from __future__ import annotations

import numpy as np
import pytest
from cli_error_helpers import check

PROBLEM = "hata1998-additive"


@pytest.fixture
def files(tmp_path):
    np.savez(tmp_path / "m.npz", M=np.eye(2))
    np.savez(tmp_path / "mnan.npz", M=np.array([[np.nan, 0.0], [0.0, 1.0]]))
    np.savez(tmp_path / "stack.npz", M=np.ones((3, 2, 2)))
    (tmp_path / "junk.npz").write_text("junk")
    (tmp_path / "dir").mkdir()
    return tmp_path


CASES = {
    "mu bounds": [
        (["--npz", "{d}/nosuch.npz", "--blocks", "c1"], ["--npz", "no such file"]),
        (["--npz", "{d}/junk.npz", "--blocks", "c1", "--json"], ["--npz", "not an .npz archive"]),
        (["--npz", "{d}/dir", "--blocks", "c1"], ["--npz", "is a directory"]),
        (["--npz", "{d}/m.npz", "--blocks", "zz"], ["--blocks", "'zz'"]),
        (["--npz", "{d}/m.npz", "--blocks", ""], ["--blocks"]),
        (["--npz", "{d}/m.npz", "--blocks", "c3"], ["--npz", "c3"]),
        (["--npz", "{d}/mnan.npz", "--blocks", "c1 c1"], ["--npz", "non-finite"]),
        (["--npz", "{d}/stack.npz", "--blocks", "c1 c1"], ["--npz", "freq_rad_s"]),
    ],
    "mu design": [
        ([PROBLEM, "--out", "{d}/k.npz", "--order", "-1"], ["--order"]),
        ([PROBLEM, "--out", "{d}/k.npz", "--reduce", "0", "--json"], ["--reduce"]),  # designed, then failed
        ([PROBLEM, "--out", "{d}/k.npz", "--max-iter", "0"], ["--max-iter"]),
        ([PROBLEM, "--out", "{d}/dir"], ["--out", "is a directory"]),  # IsADirectoryError after the design
        ([PROBLEM, "--out", "{d}/m.npz/k.npz"], ["--out", "no directory"]),
        (["nosuch", "--out", "{d}/k.npz"], ["problem", "'nosuch'"]),
        ([PROBLEM, "--out", "{d}/k.npz", "--method", "nosuch"], ["--method"]),
    ],
    "mu analyze": [
        ([PROBLEM, "--controller", "{d}/nosuch.npz"], ["--controller", "no such file"]),
        ([PROBLEM, "--controller", "{d}/junk.npz", "--json"], ["--controller", "junk.npz"]),
        ([PROBLEM, "--controller", "{d}/dir"], ["--controller", "is a directory"]),
        ([PROBLEM, "--controller", "{d}/m.npz"], ["--controller", "A in"]),
        ([PROBLEM, "--controller", "{d}/m.npz", "--plots", "{d}/m.npz"], ["--plots", "not a directory"]),
        ([PROBLEM, "--controller", "{d}/m.npz", "--mu", "real"], ["--mu"]),
    ],
}


def _run(sub, case, files, capsys):
    argv, names = case
    check(["mu", sub, *(a.replace("{d}", str(files)) for a in argv)], names, capsys)


@pytest.mark.parametrize("case", CASES["mu bounds"], ids=lambda c: " ".join(c[0]))
def test_mu_bounds_refuses(case, files, capsys):
    _run("bounds", case, files, capsys)


@pytest.mark.parametrize("case", CASES["mu design"], ids=lambda c: " ".join(c[0]))
def test_mu_design_refuses(case, files, capsys):
    _run("design", case, files, capsys)
    assert not (files / "k.npz").exists()


@pytest.mark.parametrize("case", CASES["mu analyze"], ids=lambda c: " ".join(c[0]))
def test_mu_analyze_refuses(case, files, capsys):
    _run("analyze", case, files, capsys)
