"""``maglev experiment``: bad input is refused before anything starts (no bag, no ROS graph).

Also the two things a harmonic run said wrongly: a too-short run's analysis message (it spoke of a
sweep "step"), and its progress line (an ETA from one early update, a last line at "0.000 Hz").
"""

from __future__ import annotations

import io
from types import SimpleNamespace

import pytest
from cli_error_helpers import check

from maglev_experiments.cli.experiment import (
    ExperimentProgress,
    goal_params,
    harmonic_shortfall,
    load_params_file,
    run_summary,
)
from maglev_experiments.progress import MIN_ETA_WALL_S, ProgressLine
from maglev_experiments.protocols import HarmonicProtocol, ProtocolError, SweepProtocol

H = ["--param", "freq_hz=25", "--param", "n_periods=10"]


def _cases(bag: str) -> list[tuple[list[str], list[str]]]:
    e = ["experiment", "harmonic", "--bag", bag]
    return [
        ([*e, "--param", "n_periods=5"], ["freq_hz", "required"]),
        ([*e, "--param", "freq_hz=25", "--param", "n_periods=5.5"], ["n_periods", "whole number"]),
        ([*e, "--param", "freq_hz=nan", "--param", "n_periods=5"], ["freq_hz", "finite"]),
        ([*e, "--params-json", '{"freq_hz": "fast", "n_periods": 5}'], ["freq_hz", "'fast'"]),
        ([*e, *H, "--param", "bogus=1", "--json"], ["bogus", "not a parameter of harmonic"]),
        ([*e, "--params-json", "[1]"], ["--params-json", "JSON object"]),
        ([*e, "--params-json", "{"], ["--params-json", "not valid JSON"]),
        ([*e, *H, "--rate", "nan", "--json"], ["--rate", "Hz"]),
        ([*e, *H, "--rate", "-1"], ["--rate", "Hz"]),
        ([*e, *H, "--timeout", "-1"], ["--timeout", " s"]),
        ([*e, *H, "--jump-ratio", "nan"], ["--jump-ratio"]),
        ([*e, *H, "--model", "nosuch"], ["--model", "nosuch"]),  # was a traceback, after creating the bag
        ([*e, *H, "--params", "nosuch"], ["--params", "nosuch"]),  # (the same)
        ([*e, *H, "--controller", "nosuch"], ["--controller", "nosuch"]),
        ([*e, *H, "--set", "no_such_field=1"], ["--set no_such_field"]),
        ([*e, *H, "--set", "mass_kg=-1"], ["--set mass_kg", "kg"]),
        ([*e, *H, "--set", "pd.kp=nan"], ["--set", "pd.kp", "finite"]),  # was rclpy's exception
        ([*e, *H, "--set", "pd.kp=-1"], ["--set pd.kp", "minimum"]),  # (the same)
        ([*e, *H, "--set", "pd.nosuch=1"], ["--set pd.nosuch", "unknown setting"]),  # was an empty message
        ([*e, *H, "--set", "nosuchlaw.kp=1"], ["--set nosuchlaw.kp", "unknown control law"]),
        (["experiment", "nosuch", "--bag", bag], ["protocol", "'nosuch'"]),
        (["experiment", "harmonic", *H], ["--bag"]),
    ]


CASES = {"experiment": _cases("BAG")}


@pytest.mark.parametrize("index", range(len(CASES["experiment"])), ids=lambda i: " ".join(CASES["experiment"][i][0]))
def test_experiment_refuses_before_anything_starts(index, tmp_path, capsys):
    bag = tmp_path / "bag"
    argv, names = _cases(str(bag))[index]
    check(argv, names, capsys)
    assert not bag.exists()


def test_an_existing_bag_or_a_file_for_plots_is_refused(tmp_path, capsys):
    (tmp_path / "bag").mkdir()
    check(["experiment", "harmonic", *H, "--bag", str(tmp_path / "bag")], ["--bag", "exists already"], capsys)
    (tmp_path / "file").write_text("x")
    argv = ["experiment", "harmonic", *H, "--bag", str(tmp_path / "new"), "--plots", str(tmp_path / "file")]
    check(argv, ["--plots", "not a directory"], capsys)


def test_a_short_harmonic_is_explained_in_its_own_fields():
    # 5 periods at 25 Hz: the analysed second half holds 2, and the sampled dwell one fewer
    short = HarmonicProtocol(freq_hz=25.0, n_periods=5)
    message = short.analysis_shortfall(4)
    assert "n_periods=5" in message and "n_periods >= 10" in message and "step" not in message
    assert HarmonicProtocol(freq_hz=25.0, n_periods=10).analysis_shortfall(4) is None
    by_time = HarmonicProtocol(freq_hz=25.0, duration_s=0.2).analysis_shortfall(4)
    assert "duration_s=0.2" in by_time and "duration_s >= 0.4" in by_time
    # the analysis' own error names its sweep "step"; the CLI says it in the harmonic's words
    error = ValueError("step: the 25.0 Hz up step holds 0 whole periods (< 4)")
    error.argument = "step"
    assert harmonic_shortfall(error, [short]) == message
    other = ValueError("channel: must be >= 0")
    other.argument = "channel"
    assert harmonic_shortfall(other, [short]) is None


class _Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def _feedback(progress: float, freq_hz: float = 25.0, sweep_step: int = 0) -> SimpleNamespace:
    return SimpleNamespace(progress=progress, freq_hz=freq_hz, amplitude_m=1.5e-4, sweep_step=sweep_step)


def test_progress_shows_no_eta_until_the_rate_is_measured():
    clock, stream = _Clock(), io.StringIO()
    line = ProgressLine(stream, enabled=True, clock=clock, min_interval_s=0.0)
    show = ExperimentProgress([HarmonicProtocol(freq_hz=25.0, n_periods=5)], line)
    clock.now += 2.4  # bringing the graph up: the first update comes late and must not make an ETA
    show(0, _feedback(0.05))
    clock.now += 0.05
    show(0, _feedback(0.5))
    assert "ETA" not in stream.getvalue()  # 0.05 s of measured rate is no estimate
    assert "step" not in stream.getvalue()  # a harmonic has no sweep steps
    clock.now += 20 * MIN_ETA_WALL_S
    show(0, _feedback(0.9))
    last = stream.getvalue().rsplit("\r", 1)[-1]
    minutes, seconds = last.split("ETA ")[1].split()[0].split(":")
    # the mean rate since the first update: 0.85 of the work in 20.05 s leaves 0.1 of it
    assert 60 * int(minutes) + int(seconds) == pytest.approx(0.1 * (20 * MIN_ETA_WALL_S + 0.05) / 0.85, abs=1.0)
    show(0, _feedback(1.0, freq_hz=0.0))  # after the forcing: no "0.000 Hz"
    assert "0.000 Hz" not in stream.getvalue()


def test_progress_ends_with_what_ran():
    stream = io.StringIO()
    protocols = [HarmonicProtocol(freq_hz=25.0, n_periods=5)]
    show = ExperimentProgress(protocols, ProgressLine(stream, enabled=True, clock=_Clock()))
    show(0, _feedback(0.5))
    goal = SimpleNamespace(samples=200, wall_s=0.12, summary={"rate_hz": 1000.0})
    session = SimpleNamespace(success=True, message="", samples=200, wall_s=2.5, goals=[goal])
    show.finish(session)
    final = stream.getvalue().splitlines()[-1]  # on a line of its own, below the bar as it stood
    assert final.startswith("harmonic 25 Hz, 5 periods: done; 200 samples (0.2 s of plant time)")
    assert stream.getvalue().endswith(final + "\n") and "Hz 0." not in final
    failed = SimpleNamespace(success=False, message="plant CONTACT\nat 0.1 s", samples=100, wall_s=1.0, goals=[goal])
    assert "stopped: plant CONTACT; at 0.1 s" in run_summary(failed, protocols)


def test_sweep_progress_names_its_step():
    stream = io.StringIO()
    sweep = SweepProtocol(from_hz=15.0, to_hz=14.0, step_hz=-0.5, direction="down", settle_periods=1,
                          measure_periods=1)
    show = ExperimentProgress([sweep], ProgressLine(stream, enabled=True, clock=_Clock()))
    show(0, _feedback(0.4, 14.5, sweep_step=1))
    assert "sweep step 2/3 14.500 Hz" in stream.getvalue()


@pytest.mark.parametrize(
    ("text", "suffix", "names"),
    [
        ("gaps_m: [3.0e-3, 8.0]\n", ".yaml", ["--params-file", "gaps_m[1]", "metres"]),
        ("gaps_m: [3.0e-3]\nstart_voltage_v: [9.0, 45.0]\n", ".yaml",
         ["--params-file", "start_voltage_v", "one value"]),
        ("protocol: coil_sine\ngap_m: 5.0e-3\n", ".yaml", ["--params-file", "protocol", "'coil_sine'"]),
        ("[3.0e-3, 8.0e-3]\n", ".yaml", ["--params-file", "mapping"]),
        ("gaps_m: [3.0e-3\n", ".yaml", ["--params-file", "not valid YAML"]),
        ('{"gaps_m": [0.003], "bogus": 1}', ".json", ["--params-file", "bogus", "not a parameter of force_law"]),
        ('{"gaps_m": ', ".json", ["--params-file", "not valid JSON"]),
    ],
)
def test_a_bad_protocol_file_is_named_with_its_field(text, suffix, names, tmp_path, capsys):
    path = tmp_path / f"protocol{suffix}"
    path.write_text(text)
    bag = tmp_path / "bag"
    check(["experiment", "force_law", "--model", "ball_hata", "--bag", str(bag), "--params-file", str(path)],
          [*names, str(path)], capsys)
    assert not bag.exists()


def test_a_missing_protocol_file_is_refused(tmp_path, capsys):
    check(["experiment", "coil_sine", "--bag", str(tmp_path / "bag"), "--params-file", str(tmp_path / "no.yaml")],
          ["--params-file", "no such file"], capsys)


def test_protocol_file_flags_override_it_and_bare_exponents_are_numbers(tmp_path):
    path = tmp_path / "sine.yaml"
    path.write_text("protocol: coil_sine\nfrequencies_hz: [1, 50]\ngap_m: 5e-3\ncycles: 3\n")
    params = goal_params("coil_sine", ["cycles=4"], '{"amplitude_v": 1.5}', path)
    assert params == {"frequencies_hz": [1, 50], "gap_m": 5e-3, "cycles": 4, "amplitude_v": 1.5}
    assert load_params_file(path, "coil_sine")["gap_m"] == 5e-3  # YAML 1.1 reads 5e-3 as text
    # a bad field given by a flag is the flag's, not the file's
    with pytest.raises(ProtocolError) as info:
        goal_params("coil_sine", ["cycles=0"], None, path)
    assert info.value.field == "cycles"
