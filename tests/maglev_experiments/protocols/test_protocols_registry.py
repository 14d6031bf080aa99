"""Registry: every protocol by name, construction from JSON with field-naming errors, round trips."""

from __future__ import annotations

import json

import pytest

from maglev_experiments.protocols import (
    CoilSineProtocol,
    ForceLawProtocol,
    HarmonicProtocol,
    ImpulseProtocol,
    ProtocolError,
    SetpointProtocol,
    StepProtocol,
    SweepProtocol,
    get_protocol,
    list_protocols,
    protocol_from_dict,
)

EXAMPLES = [
    CoilSineProtocol(frequencies_hz=(1.0, 50.0), cycles=3),
    ForceLawProtocol(gaps_m=(3e-3, 8e-3), start_voltage_v=(9.0, 45.0), end_voltage_v=5.0),
    HarmonicProtocol(freq_hz=12.2, amplitude_a=1.0, force_constant_n_per_a=1.2, n_periods=40, start_s=0.5),
    ImpulseProtocol(count=2, period_s=0.5),
    SetpointProtocol(setpoint_gaps_m=(4.10e-3, 5.90e-3), change_times_s=(0.5, 1.5)),
    StepProtocol(amplitude=2.5, unit_hint="V", hold_s=1.0),
    SweepProtocol(from_hz=13.0, to_hz=11.0, step_hz=-0.1, settle_periods=10, measure_periods=5),
]


def test_every_protocol_is_registered() -> None:
    assert list_protocols() == ["coil_sine", "force_law", "harmonic", "impulse", "setpoint", "step", "sweep"]
    for p in EXAMPLES:
        assert get_protocol(p.name) is type(p)


@pytest.mark.parametrize("protocol", EXAMPLES, ids=lambda p: p.name)
def test_describe_round_trips_through_json(protocol) -> None:
    described = json.loads(json.dumps(protocol.describe()))
    name = described.pop("protocol")
    assert protocol_from_dict(name, described) == protocol


def test_json_ints_become_floats() -> None:
    p = protocol_from_dict("harmonic", {"freq_hz": 12, "amplitude_n": 1, "n_periods": 3})
    assert isinstance(p.freq_hz, float) and isinstance(p.amplitude_n, float) and isinstance(p.n_periods, int)
    s = protocol_from_dict("setpoint", {"setpoint_gaps_m": [0.0041], "change_times_s": [1]})
    assert s.change_times_s == (1.0,) and isinstance(s.change_times_s[0], float)


def test_unknown_field_is_named() -> None:
    with pytest.raises(ProtocolError, match=r"^freq: is not a parameter of harmonic") as info:
        protocol_from_dict("harmonic", {"freq": 12.0, "n_periods": 3})
    assert info.value.field == "freq"


def test_missing_required_field_is_named() -> None:
    with pytest.raises(ProtocolError, match=r"^step_hz: is required by sweep"):
        protocol_from_dict("sweep", {"from_hz": 14.0, "to_hz": 10.0})


def test_invalid_value_through_the_registry_names_the_field() -> None:
    with pytest.raises(ProtocolError, match=r"^freq_hz: must be > 0"):
        protocol_from_dict("harmonic", {"freq_hz": -1, "n_periods": 3})


def test_unknown_protocol() -> None:
    with pytest.raises(ProtocolError, match=r"^protocol: unknown protocol 'chirp'"):
        get_protocol("chirp")
