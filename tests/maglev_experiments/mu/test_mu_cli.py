"""``maglev mu bounds|design|analyze`` through its own argparse sub-parser (no ROS needed)."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from maglev_experiments.cli import mu
from maglev_experiments.cli.common import CliError


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> dict:
    parser = argparse.ArgumentParser(prog="maglev")
    mu.add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    assert args.handler(args) == 0
    return json.loads(capsys.readouterr().out)


def test_bounds_of_a_stack_with_frequencies(tmp_path, capsys):
    rng = np.random.default_rng(3)
    m = rng.normal(size=(6, 3, 3)) + 1j * rng.normal(size=(6, 3, 3))
    np.savez(tmp_path / "m.npz", M=m, freq_rad_s=np.logspace(0, 1, 6))
    out = _run(["mu", "bounds", "--npz", str(tmp_path / "m.npz"), "--blocks", "f3x3", "--json"], capsys)
    np.testing.assert_allclose(out["upper"], np.linalg.norm(m, 2, axis=(1, 2)), rtol=1e-9)
    assert len(out["lower"]) == 6 and out["freq_rad_s"][0] == pytest.approx(1.0)


def test_bounds_errors_name_the_problem(tmp_path):
    np.savez(tmp_path / "x.npz", N=np.eye(2))
    with pytest.raises(CliError, match="has no array 'M'"):
        mu.mu_bounds_file(tmp_path / "x.npz", "c1 c1")
    np.savez(tmp_path / "s.npz", M=np.ones((2, 1, 1)))
    with pytest.raises(CliError, match="needs 'freq_rad_s'"):
        mu.mu_bounds_file(tmp_path / "s.npz", "c1")
    with pytest.raises(CliError, match="no such file"):
        mu.mu_bounds_file(tmp_path / "none.npz", "c1")


def test_design_then_analyze_the_additive_problem(tmp_path, capsys):
    path = tmp_path / "kadd.npz"
    design = _run(
        [
            "mu",
            "design",
            "hata1998-additive",
            "--method",
            "dk",
            "--max-iter",
            "3",
            "--out",
            str(path),
            "--json",
        ],
        capsys,
    )
    assert design["success"] and path.exists()
    out = _run(
        [
            "mu",
            "analyze",
            "hata1998-additive",
            "--controller",
            str(path),
            "--json",
            "--plots",
            str(tmp_path / "plots"),
        ],
        capsys,
    )
    assert set(out) >= {"robust_stability", "robust_performance", "order"}
    assert out["order"] == design["order"]
    assert out["robust_performance"]["upper_peak"] == pytest.approx(
        design["mixed"]["robust_performance"]["upper_peak"], rel=1e-6
    )
    assert (tmp_path / "plots" / "robust_stability.png").exists()
