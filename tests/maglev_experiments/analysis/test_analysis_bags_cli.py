"""End to end: synthetic bags -> analyze_bag / `maglev bag ...` (JSON as the issue specifies, PNG, CSV)."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest
from synth_signals import FS_HZ, fold_frequencies, harmonic_signal, sweep_branch, sweep_record

from maglev_experiments.analysis import AnalysisInputError, AnalyzeOptions, SweepAnalysis, analyze_bag
from maglev_experiments.bags import ExperimentMetadata, write_arrays_bag
from maglev_experiments.cli import bag as bag_cli

FREQS = np.arange(14.0, 20.0, 0.25)
REF_M = 5e-3


def meta(protocol: str, **params) -> ExperimentMetadata:
    return ExperimentMetadata(
        protocol=protocol,
        sample_rate_hz=FS_HZ,
        software_version="test",
        protocol_params={"setpoint_gap_m": REF_M, **params},
    )


@pytest.fixture(scope="module")
def sweep_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "bag"
    stamps, gap, steps = sweep_record(FREQS, reference_gap_m=REF_M)
    write_arrays_bag(path, stamps_ns=stamps, gap_m=gap, experiment=meta("sweep"), sweep_steps=steps)
    return path


def run_cli(argv: list[str], capsys) -> tuple[int, str]:
    parser = argparse.ArgumentParser(prog="maglev")
    bag_cli.add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    code = args.handler(args)
    return code, capsys.readouterr().out


def test_softening_sweep_jumps_and_hysteresis(sweep_bag):
    """Up sweep jumps up past the upper fold, down sweep jumps down past the lower fold (Inoue Fig. 12)."""
    lo, hi = fold_frequencies()
    expect_up = FREQS[FREQS > hi][0]
    expect_down = FREQS[FREQS < lo][-1]
    result = analyze_bag(sweep_bag).result
    assert isinstance(result, SweepAnalysis)
    assert [(j.direction, j.freq_hz) for j in result.jumps] == [("up", expect_up), ("down", expect_down)]
    assert result.jumps[0].upward and not result.jumps[1].upward
    assert result.bands_hz == [(expect_down, expect_up)]
    up = [s.amplitude_m for s in result.steps if s.step.direction == "up"]
    np.testing.assert_allclose(up, sweep_branch(FREQS, "up"), rtol=3e-3)  # sampling at 1 kHz: < 0.3 %
    assert all(s.period.period == 1 for s in result.steps)


def test_cli_analyze_json_matches_the_issue_schema(sweep_bag, capsys, tmp_path):
    code, out = run_cli(["bag", "analyze", str(sweep_bag), "--json", "--tables", str(tmp_path / "t")], capsys)
    data = json.loads(out)
    assert code == 0
    assert set(data) >= {"steps", "jumps"}
    step = data["steps"][0]
    assert set(step) == {"freq_hz", "direction", "amplitude_m", "period", "spectrum"}
    assert set(step["spectrum"][0]) == {"multiple_of_half_w", "amplitude_m"}
    assert {tuple(j) for j in (j.values() for j in data["jumps"])} >= {(17.25, "up")}
    w_line = {ln["multiple_of_half_w"]: ln["amplitude_m"] for ln in step["spectrum"]}
    assert w_line[2] == pytest.approx(step["amplitude_m"], rel=3e-3) and w_line[1] < 1e-9
    assert (tmp_path / "t" / "steps.csv").read_text().count("\n") == 2 * FREQS.size + 1


def test_json_keeps_stderr_quiet_unless_progress_is_asked(sweep_bag, capsys):
    from maglev_experiments.cli.main import main

    assert main(["bag", "analyze", str(sweep_bag), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) and capsys.readouterr().err == ""
    assert main(["bag", "analyze", str(sweep_bag), "--json", "--progress"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["steps"]  # stdout stays pure JSON
    assert "read gap |" in captured.err and "100.0 %" in captured.err


def test_harmonic_period2_bag_with_plots(tmp_path, capsys):
    """Inoue Fig. 8(b) at 6.87 Hz: w/2, 3w/2, 5w/2 lines beside const, w, 2w; period 2."""
    f = 6.87
    t_ns = np.arange(0, int(8e9), 1_000_000)
    t = t_ns * 1e-9
    lines = {0: (3e-5, 0.0), 1: (1.5e-4, 0.2), 2: (6e-4, 0.0), 3: (8e-5, 1.0), 4: (4e-4, 0.5), 5: (3e-5, 0.0)}
    x = harmonic_signal(t, f, lines)
    bag = tmp_path / "harm"
    write_arrays_bag(bag, stamps_ns=t_ns, gap_m=REF_M + x, experiment=meta("harmonic", freq_hz=f))
    _, out = run_cli(["bag", "analyze", str(bag), "--json", "--plots", str(tmp_path / "png")], capsys)
    data = json.loads(out)
    (step,) = data["steps"]
    assert step["period"] == 2
    got = {ln["multiple_of_half_w"]: ln["amplitude_m"] for ln in step["spectrum"]}
    for k, (amp, _) in lines.items():
        assert got[k] == pytest.approx(amp, abs=2e-7)
    pngs = sorted(p.name for p in (tmp_path / "png").glob("*.png"))
    assert pngs[0] == "response_curve.png" and len(pngs) == 2
    assert (tmp_path / "png" / pngs[1]).read_bytes()[:4] == b"\x89PNG"


def test_impulse_bag_event_from_force_topic(tmp_path, capsys):
    """The impulse time comes from the first non-zero ExternalForce sample; decay tau = 0.1 s, 2 % band."""
    t_ns = np.arange(0, int(3e9), 1_000_000)
    t = t_ns * 1e-9
    force = np.where(t_ns == 1_000_000_000, 5.0, 0.0)
    gap = REF_M + np.where(t >= 1.0, 1e-3 * np.exp(-(t - 1.0) / 0.1), 0.0)
    bag = tmp_path / "imp"
    write_arrays_bag(bag, stamps_ns=t_ns, gap_m=gap, force_n=force, experiment=meta("impulse"))
    _, out = run_cli(["bag", "analyze", str(bag), "--json"], capsys)
    m = json.loads(out)["transient"]
    assert m["settling_time_s"] == pytest.approx(0.1 * np.log(50), abs=1.5e-3)
    assert m["peak_deviation_m"] == pytest.approx(1e-3)
    assert m["steady_state_error_m"] == pytest.approx(0.0, abs=1e-9)


def test_cli_info_and_repair_text(sweep_bag, capsys):
    code, out = run_cli(["bag", "info", str(sweep_bag)], capsys)
    assert code == 0 and "status   OK" in out and "/gap" in out
    code, out = run_cli(["bag", "repair", str(sweep_bag), "--json"], capsys)
    assert json.loads(out)["repaired"] is False


def test_unknown_protocol_without_steps_raises(tmp_path):
    bag = tmp_path / "b"
    write_arrays_bag(
        bag, stamps_ns=np.arange(100) * 1_000_000, gap_m=np.full(100, REF_M), experiment=meta("demo")
    )
    with pytest.raises(AnalysisInputError, match="protocol"):
        analyze_bag(bag)
    with pytest.raises(AnalysisInputError, match="channel"):
        analyze_bag(bag, options=AnalyzeOptions(channel=3))
