"""The identification protocols (Hata 1998 ch. 5): force_law and coil_sine schedules against closed forms,
their segments and parameter changes, and validation that names the field."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from maglev_experiments.protocols import (
    CoilSineProtocol,
    ForceLawProtocol,
    ParameterChange,
    ProtocolError,
    protocol_from_dict,
)
from maglev_experiments.protocols.experiment_run import ExperimentRun

# Two gaps of ball_hata: 9 V held 0.2 s, ramp at 10 V/s to 6 V (0.3 s), 0.1 s tail; then 45 V -> 35 V (1 s).
FORCE_LAW = ForceLawProtocol(gaps_m=(3e-3, 8e-3), start_voltage_v=(9.0, 45.0), end_voltage_v=(6.0, 35.0),
                             ramp_rate_v_s=10.0, hold_s=0.2, tail_s=0.1)
# 10 Hz: 2 settling periods, 3 measured; 50 Hz: 10 settling, 5 measured (min_measure_s 0.1 s).
SINE = CoilSineProtocol(frequencies_hz=(10.0, 50.0), amplitude_v=2.0, bias_voltage_v=20.59, settle_s=0.2,
                        cycles=3, min_measure_s=0.1)


def _offsets(protocol, dt_s: float) -> np.ndarray:
    n = math.ceil(protocol.total_duration_s / dt_s - 1e-9)
    return np.array([protocol.excitation(k * dt_s, dt_s).actuator_offset for k in range(n)])


def test_force_law_schedule_is_hold_ramp_tail_per_gap() -> None:
    dt = 1e-3
    assert FORCE_LAW.total_duration_s == pytest.approx(1.9)
    assert FORCE_LAW.segments() == ((0.0, pytest.approx(0.6), 3e-3), (pytest.approx(0.6), pytest.approx(1.9), 8e-3))
    cases = {
        0: 9.0,  # clamped, at the start voltage
        199: 9.0,
        300: 9.0 - 10.0 * (0.3005 - 0.2),  # inside the ramp: its value at the sample's middle
        499: 6.0 + 10.0 * 0.0005,
        550: 6.0,  # the tail
        700: 45.0,
        1300: 45.0 - 10.0 * (1.3005 - 0.8),
        1899: 35.0,
    }
    for k, volts in cases.items():
        assert FORCE_LAW.excitation(k * dt, dt).actuator_offset == pytest.approx(volts, abs=1e-9), k
        assert FORCE_LAW.excitation(k * dt, dt).force_n == 0.0
    assert FORCE_LAW.excitation(1.9, dt).actuator_offset == 0.0  # after the end
    assert FORCE_LAW.voltage_v(0.35) == pytest.approx(7.5)


@pytest.mark.parametrize("dt_s", [1e-3, 1.0 / 997.0, 2e-4])
def test_force_law_delivers_the_exact_volt_seconds_at_any_rate(dt_s: float) -> None:
    # 0.2 x 9 + 0.3 x 7.5 + 0.1 x 6 + 0.2 x 45 + 1.0 x 40 + 0.1 x 35 = 57.15 V s
    assert _offsets(FORCE_LAW, dt_s).sum() * dt_s == pytest.approx(57.15, abs=1e-9)


def test_force_law_clamps_at_each_shim_then_lets_the_body_against_it() -> None:
    changes = FORCE_LAW.parameter_changes()
    assert [(c.node, c.name, c.value) for c in changes] == [
        ("controller", "open_loop.command", 0.0),  # the coil off, whatever it was left at
        ("controller", "controller", "open_loop"),
        ("plant", "fixture_gap_m", 3e-3),  # seated at rest on the shim
        ("plant", "fixture_travel_m", 0.0),  # and clamped there while the current settles
        ("plant", "fixture_travel_m", 1e-3),  # then only held by the magnet, the floor 1 mm below
        ("plant", "fixture_gap_m", 8e-3),
        ("plant", "fixture_travel_m", 0.0),
        ("plant", "fixture_travel_m", 1e-3),
    ]
    assert [c.time_s for c in changes] == pytest.approx([0.0, 0.0, 0.0, 0.0, 0.2, 0.6, 0.6, 0.8])
    # In samples at 1 kHz: the plant's from 0, 200, 600, 800; the controller's law from the second sample.
    run = ExperimentRun(FORCE_LAW, rate_hz=1000.0, start_index=0, reference_gap_m=None)
    assert [(k, c.node, c.name) for k, c in run.changes][:5] == [
        (0, "controller", "open_loop.command"), (0, "controller", "controller"), (0, "plant", "fixture_gap_m"),
        (0, "plant", "fixture_travel_m"), (200, "plant", "fixture_travel_m")]
    assert [k for k, _ in run.changes[5:]] == [600, 600, 800]


def test_force_law_from_drop_off_currents() -> None:
    # ball_hata, Table 5.1.1: I* = (g + x0) sqrt(M g0 / k) = 0.3027 A at 3 mm
    current = (3e-3 - 1.76e-3) * math.sqrt(1.04 * 9.8 / 1.71e-4)
    p = ForceLawProtocol.for_drop_off_currents((3e-3,), (current,), resistance_ohm=24.8, start_margin=1.1,
                                               end_margin=0.9, hold_s=0.1)
    assert p.start_voltage_v == (pytest.approx(1.1 * current * 24.8),)
    assert p.end_voltage_v == (pytest.approx(0.9 * current * 24.8),)
    assert p.hold_s == 0.1
    with pytest.raises(ProtocolError, match="start_margin"):
        ForceLawProtocol.for_drop_off_currents((3e-3,), (current,), resistance_ohm=24.8, start_margin=0.9)
    with pytest.raises(ProtocolError, match="one current per gap"):
        ForceLawProtocol.for_drop_off_currents((3e-3, 4e-3), (current,), resistance_ohm=24.8)


@pytest.mark.parametrize(
    ("values", "field", "match"),
    [
        ({"gaps_m": []}, "gaps_m", "non-empty"),
        ({"gaps_m": [3.0, 4.0]}, "gaps_m[0]", "metres"),
        ({"gaps_m": [3e-3, -1e-3]}, "gaps_m[1]", "> 0"),
        ({"gaps_m": [3e-3, 4e-3], "start_voltage_v": [9.0]}, "start_voltage_v", "one value or 2"),
        ({"gaps_m": [3e-3, 4e-3], "start_voltage_v": [9.0, "high"]}, "start_voltage_v[1]", "finite"),
        ({"start_voltage_v": 0}, "start_voltage_v", "> 0"),
        ({"end_voltage_v": -1}, "end_voltage_v", ">= 0"),
        ({"end_voltage_v": 46}, "end_voltage_v", "below the start voltage"),
        ({"gaps_m": [3e-3, 4e-3], "start_voltage_v": [9, 20], "end_voltage_v": [5, 25]}, "end_voltage_v[1]",
         "below the start voltage 20.0 V of gap 1"),
        ({"ramp_rate_v_s": 0}, "ramp_rate_v_s", "> 0"),
        ({"hold_s": 0}, "hold_s", "> 0"),
        ({"tail_s": -0.1}, "tail_s", ">= 0"),
        ({"fixture_travel_m": 0}, "fixture_travel_m", "> 0"),
        ({"gap_m": 3e-3}, "gap_m", "not a parameter of force_law"),
    ],
)
def test_force_law_validation_names_the_field(values: dict, field: str, match: str) -> None:
    with pytest.raises(ProtocolError, match=match) as info:
        protocol_from_dict("force_law", values)
    assert info.value.field == field


def test_coil_sine_schedule_is_the_sine_averaged_over_each_sample() -> None:
    dt, w10, w50 = 1e-3, 2 * math.pi * 10.0, 2 * math.pi * 50.0
    assert SINE.total_duration_s == pytest.approx(0.8)
    assert SINE.segments() == ((pytest.approx(0.2), pytest.approx(0.5), 10.0),
                               (pytest.approx(0.7), pytest.approx(0.8), 50.0))
    assert SINE.frequency_starts_s() == (0.0, pytest.approx(0.5))

    def average(t: float, w: float, t0: float) -> float:  # (1/dt) int_t^{t+dt} bias + A sin(w (s - t0)) ds
        return 20.59 + 2.0 * (math.cos(w * (t - t0)) - math.cos(w * (t + dt - t0))) / (w * dt)

    for k in (0, 1, 25, 333, 499):
        assert SINE.excitation(k * dt, dt).actuator_offset == pytest.approx(average(k * dt, w10, 0.0), abs=1e-9)
    for k in (500, 505, 777, 799):
        assert SINE.excitation(k * dt, dt).actuator_offset == pytest.approx(average(k * dt, w50, 0.5), abs=1e-9)
    offsets = _offsets(SINE, dt)
    assert offsets[:100].mean() == pytest.approx(20.59, abs=1e-12)  # one whole 10 Hz period
    assert offsets.sum() * dt == pytest.approx(20.59 * 0.8, abs=1e-9)  # whole periods only
    assert SINE.voltage_v(0.025) == pytest.approx(22.59)  # a quarter period in: the crest
    assert [SINE.forcing_frequency_hz(t) for t in (0.0, 0.49, 0.5, 0.79, 0.8)] == [10.0, 10.0, 50.0, 50.0, 0.0]


def test_coil_sine_clamps_the_body_and_adds_the_resistor_at_the_start() -> None:
    assert CoilSineProtocol().parameter_changes() == [
        ParameterChange(0.0, "plant", "fixture_gap_m", 5.00e-3),
        ParameterChange(0.0, "plant", "fixture_travel_m", 0.0),
        ParameterChange(0.0, "plant", "series_resistor_ohm", 1.30),
        ParameterChange(0.0, "controller", "open_loop.command", 0.0),
        ParameterChange(0.0, "controller", "controller", "open_loop"),
    ]
    # Hata 5.1.3: 2.00 V around I = 0.789 A through r = 1.30 ohm: bias (24.8 + 1.30) 0.789 V
    default = CoilSineProtocol()
    assert (default.amplitude_v, default.series_resistor_ohm, default.gap_m) == (2.0, 1.30, 5.00e-3)
    assert default.bias_voltage_v == pytest.approx(26.1 * 0.789, abs=0.005)


def test_coil_sine_frequencies_must_be_below_the_runs_nyquist_rate() -> None:
    p = CoilSineProtocol(frequencies_hz=(10.0, 499.0, 500.0))
    p.check_rate(1001.0)
    with pytest.raises(ProtocolError, match="Nyquist frequency 500 Hz") as info:
        p.check_rate(1000.0)
    assert info.value.field == "frequencies_hz[2]"
    with pytest.raises(ProtocolError) as info:
        ExperimentRun(p, rate_hz=1000.0, start_index=0, reference_gap_m=None)  # where the rate is known
    assert info.value.field == "frequencies_hz[2]"


@pytest.mark.parametrize(
    ("values", "field", "match"),
    [
        ({"frequencies_hz": []}, "frequencies_hz", "non-empty"),
        ({"frequencies_hz": [1.0, 0.0]}, "frequencies_hz[1]", "> 0"),
        ({"amplitude_v": 0}, "amplitude_v", "> 0"),
        ({"bias_voltage_v": "nan"}, "bias_voltage_v", "finite"),
        ({"series_resistor_ohm": -1.3}, "series_resistor_ohm", ">= 0"),
        ({"gap_m": 5.0}, "gap_m", "metres"),
        ({"settle_s": -1}, "settle_s", ">= 0"),
        ({"cycles": 2.5}, "cycles", "whole number"),
        ({"min_measure_s": -1}, "min_measure_s", ">= 0"),
    ],
)
def test_coil_sine_validation_names_the_field(values: dict, field: str, match: str) -> None:
    with pytest.raises(ProtocolError, match=match) as info:
        protocol_from_dict("coil_sine", values)
    assert info.value.field == field


@pytest.mark.parametrize("protocol", [FORCE_LAW, SINE, ForceLawProtocol(start_voltage_v=40)],
                         ids=["force_law", "coil_sine", "force_law-defaults"])
def test_the_protocol_rebuilt_from_its_bag_metadata_has_the_same_segments(protocol) -> None:
    run = ExperimentRun(protocol, rate_hz=1000.0, start_index=3, reference_gap_m=5e-3)
    run.observe(3, 3_000_000, 5e-3)
    params = json.loads(json.dumps(run.metadata_params()))  # as the bag stores them
    fields = {k: v for k, v in params.items() if k in protocol.describe()}
    rebuilt = protocol_from_dict(protocol.name, fields)
    assert rebuilt == protocol and rebuilt.segments() == protocol.segments()
    t0_ns = params["t0_ns"]  # the stamp of sample 3, protocol time 0
    assert params["segments_ns"] == [[t0_ns + round(a * 1e9), t0_ns + round(b * 1e9), c]
                                     for a, b, c in protocol.segments()]
