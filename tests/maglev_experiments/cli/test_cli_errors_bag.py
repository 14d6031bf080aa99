"""``maglev bag info|analyze|repair``: missing, empty, not-a-bag directories and bad options, one line each.

``bag analyze DIR --json`` printed plain text when it failed; a too-short harmonic bag was explained as
a sweep "step".
"""

from __future__ import annotations

import numpy as np
import pytest
from cli_error_helpers import check

from maglev_experiments.bags import ExperimentMetadata, write_arrays_bag


@pytest.fixture
def dirs(tmp_path):
    (tmp_path / "empty").mkdir()
    (tmp_path / "notbag").mkdir()
    (tmp_path / "notbag" / "x.txt").write_text("not a bag")
    (tmp_path / "file").write_text("not a directory")
    return tmp_path


CASES = {
    f"bag {sub}": [
        ([sub, "{d}/nosuch"], ["DIR", "no such directory"]),
        ([sub, "{d}/empty", "--json"], ["DIR", "is empty"]),
        ([sub, "{d}/file"], ["DIR", "is a file"]),
        ([sub, "{d}/notbag", "--json"], ["notbag"]),
        ([sub], ["DIR"]),
    ]
    for sub in ("info", "analyze", "repair")
}
CASES["bag analyze"] += [
    (["analyze", "{d}/notbag", "--band-fraction", "2"], ["--band-fraction", "< 1"]),
    (["analyze", "{d}/notbag", "--band-m", "nan", "--json"], ["--band-m", " m"]),
    (["analyze", "{d}/notbag", "--tail-s", "-1"], ["--tail-s", " s"]),
    (["analyze", "{d}/notbag", "--reference-gap-m", "inf"], ["--reference-gap-m"]),
    (["analyze", "{d}/notbag", "--jump-ratio", "1"], ["--jump-ratio", "> 1"]),
    (["analyze", "{d}/notbag", "--channel", "-1"], ["--channel"]),
    (["analyze", "{d}/notbag", "--max-multiple", "0"], ["--max-multiple"]),
    (["analyze", "{d}/notbag", "--plots", "{d}/file"], ["--plots", "not a directory"]),
    (["analyze", "{d}/notbag", "--tables", "{d}/file/x"], ["--tables", "not a directory"]),
]
CASES["bag play"] = [
    (["play", "{d}/nosuch"], ["DIR", "no such directory"]),
    (["play", "{d}/notbag", "--json"], ["notbag"]),
    (["play", "--rate", "0", "{d}/empty"], ["--rate", "> 0"]),
    (["play", "--clock-period-s", "-1", "{d}/empty"], ["--clock-period-s", " s"]),
    (["play", "--wait-for-subscribers", "-1", "{d}/empty"], ["--wait-for-subscribers"]),
    (["play"], ["DIR"]),
]


def _run(case, dirs, capsys):
    argv, names = case
    check(["bag", *(a.replace("{d}", str(dirs)) for a in argv)], names, capsys)


@pytest.mark.parametrize("case", CASES["bag info"], ids=lambda c: " ".join(c[0]))
def test_bag_info_refuses(case, dirs, capsys):
    _run(case, dirs, capsys)


@pytest.mark.parametrize("case", CASES["bag play"], ids=lambda c: " ".join(c[0]))
def test_bag_play_refuses(case, dirs, capsys):
    _run(case, dirs, capsys)


@pytest.mark.parametrize("case", CASES["bag analyze"], ids=lambda c: " ".join(c[0]))
def test_bag_analyze_refuses(case, dirs, capsys):
    _run(case, dirs, capsys)


@pytest.mark.parametrize("case", CASES["bag repair"], ids=lambda c: " ".join(c[0]))
def test_bag_repair_refuses(case, dirs, capsys):
    _run(case, dirs, capsys)


def test_a_short_harmonic_bag_is_explained_in_its_fields(tmp_path, capsys):
    # 5 periods at 25 Hz, 1 kHz, the second half measured: what `maglev experiment` records
    stamps = np.arange(201, dtype=np.int64) * 1_000_000
    gap = 5e-3 + 1e-4 * np.cos(2 * np.pi * 25.0 * stamps * 1e-9)
    meta = ExperimentMetadata(
        protocol="harmonic", sample_rate_hz=1000.0, software_version="test",
        protocol_params={"freq_hz": 25.0, "n_periods": 5, "duration_s": 0.2, "start_s": 0.0,
                         "setpoint_gap_m": 5e-3, "t_measure_ns": 120_000_000},
    )
    bag = tmp_path / "harmonic"
    write_arrays_bag(bag, stamps_ns=stamps, gap_m=gap, experiment=meta)
    line = check(["bag", "analyze", str(bag), "--json"], ["harmonic n_periods=5", "n_periods >= 10"], capsys)
    assert "step" not in line
