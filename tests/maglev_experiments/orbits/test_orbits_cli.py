"""``maglev orbits ...``: argument parsing and the JSON the typed handlers return."""

from __future__ import annotations

import argparse
import json

import pytest

from maglev_experiments.cli import orbits as cli
from maglev_experiments.cli.common import CliError


def _run(argv: list[str], capsys) -> dict:
    parser = argparse.ArgumentParser(prog="maglev")
    cli.add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    assert args.handler(args) == 0
    return json.loads(capsys.readouterr().out)


def test_stability_limit_json(capsys, inoue_loop) -> None:
    out = _run(
        [
            "orbits",
            "stability-limit",
            "ball_inoue",
            "--param",
            "alpha",
            "--range",
            "0.01:0.016",
            "--scan",
            "4",
            "--json",
        ],
        capsys,
    )
    assert out["parameter"] == "current_lag_s" and out["success"]
    assert out["limits"][0] == pytest.approx(0.0176 / 1.368, abs=1e-6)  # kD / kP, Inoue eq. (10)


def test_response_curve_json_shape(capsys, inoue_loop, tmp_path) -> None:
    out = _run(
        ["orbits", "response-curve", "ball_inoue", "--freq", "15:16", "--json", "--plots", str(tmp_path)],
        capsys,
    )
    assert {"branches", "bifurcations"} <= set(out)
    point = out["branches"][0]["points"][0]
    assert set(point) == {"freq_hz", "amplitude_m", "stable", "multipliers"}
    assert point["freq_hz"] == pytest.approx(16.0) and 1e-4 < point["amplitude_m"] < 1e-2
    assert all(len(mu) == 2 for mu in point["multipliers"])
    assert (tmp_path / "response_curve.png").stat().st_size > 0


def test_diagram_json(capsys, inoue_loop) -> None:
    out = _run(
        [
            "orbits",
            "diagram",
            "ball_inoue",
            "--freq",
            "15.5:16",
            "--step",
            "0.25",
            "--direction",
            "up",
            "--transient",
            "20",
            "--record",
            "4",
            "--json",
        ],
        capsys,
    )
    assert [p["freq_hz"] for p in out["points"]] == [15.5, 15.75, 16.0]
    assert all(len(p["peaks_m"]) == 4 for p in out["points"])


def test_bad_range_is_a_cli_error() -> None:
    with pytest.raises(CliError, match="--freq"):
        cli.parse_range("8-16", "--freq")
    with pytest.raises(CliError, match="--controller is 'pd'"):
        cli.loop_spec("ball_inoue", None, "pd", {"lqr.q": 1.0}, 0.98, "continuous", 1000.0)
