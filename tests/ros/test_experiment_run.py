"""The experiment node's ROS-free core: goal validation, per-sample schedule, dwell reports."""

from __future__ import annotations

import math

import numpy as np
import pytest

from maglev_experiments.protocols import HarmonicProtocol, ProtocolError, SetpointProtocol, SweepProtocol
from maglev_experiments.protocols.experiment_run import (
    ExperimentRun,
    StepReport,
    first_sample_at,
    protocol_from_goal,
    samples_for,
)

RATE_HZ = 1000.0


@pytest.mark.parametrize(
    ("protocol", "params_json", "field", "match"),
    [
        ("sweep", "{not json", "params_json", "not valid JSON"),
        ("sweep", "[1, 2]", "params_json", "JSON object"),
        ("chirp", "{}", "protocol", "unknown protocol 'chirp'"),
        ("sweep", '{"from_hz": 13, "to_hz": 12}', "step_hz", "required"),
        ("sweep", '{"from_hz": 13, "to_hz": 12, "step_hz": 0.5}', "step_hz", "must be < 0"),
        ("harmonic", '{"freq_hz": 12, "n_periods": 4, "amplitude_n": -1}', "amplitude_n", ">= 0"),
        ("harmonic", '{"freq_hz": 12, "n_periods": 4, "phase_rad": 1}', "phase_rad", "not a parameter"),
        ("setpoint", '{"setpoint_gaps_m": [4.1], "change_times_s": [1.0]}', "setpoint_gaps_m[0]", "metres"),
    ],
)
def test_bad_goal_names_the_field(protocol: str, params_json: str, field: str, match: str) -> None:
    with pytest.raises(ProtocolError, match=match) as info:
        protocol_from_goal(protocol, params_json)
    assert info.value.field == field


def test_empty_params_mean_the_defaults() -> None:
    assert protocol_from_goal("impulse", "").describe() == protocol_from_goal("impulse", "{}").describe()


def test_excitation_is_the_protocols_at_protocol_time() -> None:
    # Protocol time 0 at start_index: sample k gets excitation((k - start) dt), as run_loop's k - start.
    p = HarmonicProtocol(freq_hz=12.0, n_periods=3)
    run = ExperimentRun(p, rate_hz=RATE_HZ, start_index=40, reference_gap_m=5e-3)
    assert run.n_samples == 250  # 3 / 12 Hz = 0.25 s
    dt = 1.0 / RATE_HZ
    for k in (40, 41, 100, 289):
        assert run.excitation(k).force_n == p.excitation((k - 40) * dt, dt).force_n
    assert run.excitation(39).force_n == 0.0 and run.excitation(290).force_n == 0.0
    assert run.excitation(40).force_n == pytest.approx(0.98, rel=1e-3)  # phase 0: the force starts at f0


def test_samples_and_switch_rule() -> None:
    assert samples_for(1.0, 1000.0) == 1000
    assert samples_for(1.0004, 1000.0) == 1001
    dt = 1.0 / 3000.0
    for t in (0.0, 0.1, 1.0 / 3.0, 0.5, 2.7):  # the runner switches at the first k with k * dt >= t
        k = first_sample_at(t, 3000.0)
        assert k * dt >= t and (k == 0 or (k - 1) * dt < t)


def test_setpoint_changes_are_scheduled_in_samples() -> None:
    p = SetpointProtocol(setpoint_gaps_m=(4.1e-3, 5.9e-3), change_times_s=(0.5, 1.25), duration_s=2.0)
    run = ExperimentRun(p, rate_hz=RATE_HZ, start_index=7, reference_gap_m=5e-3)
    assert [(k, c.value) for k, c in run.changes] == [(507, 4.1e-3), (1257, 5.9e-3)]
    params = run.metadata_params()
    assert params["setpoint_gaps_m"] == (4.1e-3, 5.9e-3)


def test_sweep_dwells_are_reported_when_they_end() -> None:
    # A synthetic period-1 response of amplitude 0.2 mm: each dwell reports 0.2 mm, period 1, no w/2 line.
    p = SweepProtocol(
        from_hz=10.0, to_hz=9.0, step_hz=-1.0, direction="down", settle_periods=2, measure_periods=8
    )
    run = ExperimentRun(p, rate_hz=RATE_HZ, start_index=0, reference_gap_m=5e-3)
    reports: list[StepReport] = []
    for k in range(run.n_samples + 1):
        t = k / RATE_HZ
        step = p.step_at(t)
        x = 0.0 if step is None else 0.2e-3 * math.cos(2 * math.pi * step.freq_hz * (t - step.t_start_s))
        reports += run.observe(k, round(k * 1e9 / RATE_HZ), 5e-3 + x)
        run.observe(k, round(k * 1e9 / RATE_HZ), 1.0)  # a re-sent sample is ignored
    assert run.done
    assert [r.step.freq_hz for r in reports] == [10.0, 9.0]
    for r in reports:
        assert r.period == 1
        assert r.amplitude_m == pytest.approx(0.2e-3, rel=1e-3)
        assert r.half_w_m < 1e-9 and r.spectrum_m[2] == pytest.approx(0.2e-3, rel=1e-3)
    back = StepReport.from_dict(reports[0].to_dict())
    assert back == reports[0]
    assert run.summary()["steps"][1]["freq_hz"] == 9.0


def test_feedback_state_follows_the_samples() -> None:
    p = SweepProtocol(
        from_hz=10.0,
        to_hz=9.0,
        step_hz=-1.0,
        direction="down",
        settle_periods=2,
        measure_periods=4,
        initial_settle_s=0.1,
    )
    run = ExperimentRun(p, rate_hz=RATE_HZ, start_index=0, reference_gap_m=0.0)
    seen = []
    for k in range(run.n_samples + 1):
        run.observe(k, round(k * 1e6), 1e-4 * np.sin(k / 10))
        seen.append((run.sweep_step, run.phase, run.freq_hz))
    assert seen[50] == (-1, "", 0.0)  # initial settle: no step, no forcing
    assert seen[150] == (0, "settle", 10.0)
    assert seen[450] == (0, "measure", 10.0)
    assert seen[800][:2] == (1, "settle") and seen[1000][:2] == (1, "measure")
    assert run.progress == 1.0
    assert 0 < run.amplitude_m <= 1e-4
