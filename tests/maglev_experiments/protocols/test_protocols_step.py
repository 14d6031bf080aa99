"""StepProtocol, SetpointProtocol and ImpulseProtocol: delivered areas, edges, validation."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from maglev_experiments.protocols import (
    ImpulseProtocol,
    ParameterChange,
    ProtocolError,
    SetpointProtocol,
    StepProtocol,
)


def _series(protocol, dt_s: float, attr: str) -> np.ndarray:
    n = round(protocol.total_duration_s / dt_s)
    return np.array([getattr(protocol.excitation(k * dt_s, dt_s), attr) for k in range(n)])


@pytest.mark.parametrize("dt_s", [1e-3, 1.0 / 997.0, 1e-4])
def test_step_area_is_exact_at_any_rate(dt_s: float) -> None:
    protocol = StepProtocol(amplitude=-3.5, unit_hint="V", at_s=0.2037, hold_s=0.31, duration_s=1.0)
    offsets = _series(protocol, dt_s, "actuator_offset")
    assert offsets.sum() * dt_s == pytest.approx(-3.5 * 0.31, rel=1e-12)
    assert np.all(offsets >= -3.5 - 1e-12) and np.all(offsets <= 0.0)
    assert not _series(protocol, dt_s, "force_n").any()


def test_step_on_a_sample_instant_is_clean_and_held_to_the_end() -> None:
    dt_s = 1e-3
    protocol = StepProtocol(amplitude=2.0, target="voice_coil", at_s=0.3, duration_s=1.0)
    forces = _series(protocol, dt_s, "force_n")
    k0 = round(0.3 / dt_s)
    assert not forces[:k0].any()
    assert np.all(forces[k0:] == 2.0)
    assert protocol.end_s == 1.0


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"amplitude": math.nan}, "amplitude"),
        ({"amplitude": 1.0, "target": "ground"}, "target"),
        ({"amplitude": 1.0, "target": "voice_coil", "unit_hint": "V"}, "unit_hint"),
        ({"amplitude": 1.0, "at_s": 3.0, "duration_s": 3.0}, "at_s"),
        ({"amplitude": 1.0, "at_s": 2.0, "hold_s": 1.5, "duration_s": 3.0}, "hold_s"),
        ({"amplitude": 1.0, "hold_s": -0.1}, "hold_s"),
    ],
)
def test_step_validation_names_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ProtocolError, match=f"^{field}:"):
        StepProtocol(**kwargs)


def test_setpoint_changes_hata_table_8_2_1() -> None:
    # Hata Table 8.2.1: set-point changes from 5.00 mm to 4.10 mm and to 5.90 mm.
    protocol = SetpointProtocol(setpoint_gaps_m=(4.10e-3, 5.00e-3, 5.90e-3), change_times_s=(0.5, 2.0, 3.5),
                                duration_s=5.0)
    assert protocol.parameter_changes() == [ParameterChange(t, "controller", "setpoint_gap_m", g)
                                            for t, g in ((0.5, 4.10e-3), (2.0, 5.00e-3), (3.5, 5.90e-3))]
    assert protocol.excitation(0.5, 1e-3).force_n == 0.0
    assert protocol.excitation(0.5, 1e-3).actuator_offset == 0.0
    assert StepProtocol(amplitude=1.0).parameter_changes() == []


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"setpoint_gaps_m": (4.1e-3,), "change_times_s": (0.5, 1.0)}, "change_times_s"),
        ({"setpoint_gaps_m": (), "change_times_s": ()}, "setpoint_gaps_m"),
        ({"setpoint_gaps_m": (4.10,), "change_times_s": (0.5,)}, r"setpoint_gaps_m\[0\]"),  # mm, not m
        ({"setpoint_gaps_m": (4e-3, -1e-3), "change_times_s": (0.5, 1.0)}, r"setpoint_gaps_m\[1\]"),
        ({"setpoint_gaps_m": (4e-3, 5e-3), "change_times_s": (1.0, 1.0)}, r"change_times_s\[1\]"),
        ({"setpoint_gaps_m": (4e-3,), "change_times_s": (3.0,)}, r"change_times_s\[0\]"),
    ],
)
def test_setpoint_validation_names_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ProtocolError, match=f"^{field}:"):
        SetpointProtocol(**kwargs)


@pytest.mark.parametrize("dt_s", [1e-3, 1.0 / 997.0, 2.5e-4])
def test_impulse_area_is_exact(dt_s: float) -> None:
    protocol = ImpulseProtocol(impulse=0.002, pulse_s=0.002, at_s=0.1, count=3, period_s=0.25, duration_s=1.0)
    assert _series(protocol, dt_s, "force_n").sum() * dt_s == pytest.approx(3 * 0.002, rel=1e-12)
    on_actuators = ImpulseProtocol(impulse=0.05, target="actuators", duration_s=0.5)
    assert _series(on_actuators, dt_s, "actuator_offset").sum() * dt_s == pytest.approx(0.05, rel=1e-12)


def _impulse_reference(p: ImpulseProtocol, k: int, dt_s: float) -> bool:
    """The schedule by a loop over every pulse (what the O(1) lookup must reproduce)."""
    n = max(1, round(p.pulse_s / dt_s))
    return any(round((p.at_s + i * p.period_s) / dt_s) <= k < round((p.at_s + i * p.period_s) / dt_s) + n
               for i in range(p.count))


def test_impulse_lookup_matches_the_loop_over_pulses() -> None:
    rng = random.Random(3)
    for _ in range(40):
        dt_s = rng.choice([1e-3, 1.0 / 997.0, 3e-3])
        pulse_s = rng.uniform(0.2, 3.0) * dt_s
        period_s = pulse_s * rng.uniform(1.0, 4.0)
        count = rng.randint(1, 6)
        at_s = rng.uniform(0.0, 0.05)
        p = ImpulseProtocol(impulse=1.0, pulse_s=pulse_s, at_s=at_s, count=count, period_s=period_s,
                            duration_s=at_s + count * period_s + 0.01)
        for k in range(round(p.duration_s / dt_s)):
            assert (p.excitation(k * dt_s, dt_s).force_n != 0.0) == _impulse_reference(p, k, dt_s)
