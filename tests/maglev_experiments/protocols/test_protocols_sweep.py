"""SweepProtocol: schedule on whole periods, down-then-up, continuous force, exact sample averages."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from maglev_experiments.bags.metadata import SweepStep
from maglev_experiments.protocols import ProtocolError, SweepProtocol


def _small(**kwargs: object) -> SweepProtocol:
    values = {"from_hz": 12.0, "to_hz": 10.0, "step_hz": -0.5, "direction": "both", "amplitude_n": 0.98,
              "settle_periods": 2, "measure_periods": 3, "initial_settle_s": 0.25}
    values.update(kwargs)
    return SweepProtocol(**values)  # type: ignore[arg-type]


def test_both_runs_down_then_up_over_the_same_grid() -> None:
    # Inoue's main experiment: the branch from high frequency first, then back up.
    steps = _small().steps()
    assert [s.freq_hz for s in steps] == [12.0, 11.5, 11.0, 10.5, 10.0, 10.0, 10.5, 11.0, 11.5, 12.0]
    assert [s.direction for s in steps] == ["down"] * 5 + ["up"] * 5
    assert [s.index for s in steps] == list(range(10))


def test_boundaries_are_on_whole_periods_and_contiguous() -> None:
    protocol = _small(settle_periods=4, measure_periods=7)
    steps = protocol.steps()
    assert steps[0].t_start_s == 0.25
    for a, b in itertools.pairwise(steps):
        assert b.t_start_s == a.t_end_s
    for s in steps:
        assert (s.t_measure_s - s.t_start_s) * s.freq_hz == pytest.approx(4, abs=1e-9)
        assert (s.t_end_s - s.t_measure_s) * s.freq_hz == pytest.approx(7, abs=1e-9)
    assert protocol.total_duration_s == steps[-1].t_end_s
    periods = 2 * sum(11 / f for f in (12, 11.5, 11, 10.5, 10))  # two legs, 4 + 7 periods per step
    assert protocol.total_duration_s == pytest.approx(0.25 + periods)


def test_grid_stops_before_passing_to_hz_and_decimal_steps_land_on_it() -> None:
    up = SweepProtocol(from_hz=10.0, to_hz=11.2, step_hz=0.5, direction="up").steps()
    assert [s.freq_hz for s in up] == [10.0, 10.5, 11.0]
    down = SweepProtocol(from_hz=14.0, to_hz=10.0, step_hz=-0.1, direction="down").steps()
    assert len(down) == 41 and down[-1].freq_hz == 10.0 and down[19].freq_hz == 12.1


def test_step_at() -> None:
    protocol = _small()
    steps = protocol.steps()
    assert protocol.step_at(0.0) is None  # initial settle
    assert protocol.step_at(protocol.total_duration_s) is None
    for s in steps:
        assert protocol.step_at(0.5 * (s.t_start_s + s.t_end_s)) == s
        assert protocol.step_at(s.t_start_s) == s


def test_force_is_continuous_across_steps() -> None:
    protocol = _small()
    for s in protocol.steps()[1:]:
        assert protocol.force_n(s.t_start_s) == pytest.approx(0.98)
        assert protocol.force_n(s.t_start_s - 1e-9) == pytest.approx(0.98, abs=1e-6)
    # sampled: no sample-to-sample change beyond the slope bound f0 w dt (a jump would exceed it)
    dt_s = 1.0 / 997.0
    k0 = math.ceil(protocol.steps()[0].t_start_s / dt_s)
    n = int(protocol.total_duration_s / dt_s)
    forces = np.array([protocol.excitation(k * dt_s, dt_s).force_n for k in range(k0, n)])
    assert np.abs(np.diff(forces)).max() <= 0.98 * 2 * math.pi * 12.0 * dt_s * 1.001


@pytest.mark.parametrize("dt_s", [1e-3, 1.0 / 997.0])
def test_delivered_impulse_is_the_piecewise_integral(dt_s: float) -> None:
    protocol = _small()
    n = int(protocol.total_duration_s / dt_s) + 3
    impulse = np.cumsum([protocol.excitation(k * dt_s, dt_s).force_n for k in range(n)]) * dt_s
    expected = []
    for k in range(n):
        t = (k + 1) * dt_s
        s = protocol.step_at(t)
        w = 2 * math.pi * s.freq_hz if s else 0.0
        expected.append(0.98 / w * math.sin(w * (t - s.t_start_s)) if s else 0.0)  # each step integrates to 0
    np.testing.assert_allclose(impulse, expected, rtol=0, atol=1e-12)


def test_sample_value_inside_a_step_is_the_closed_form() -> None:
    protocol = _small()
    s, dt_s = protocol.steps()[3], 1e-3
    w = 2 * math.pi * s.freq_hz
    t = s.t_start_s + 0.1
    expected = 0.98 / (w * dt_s) * (math.sin(w * (t + dt_s - s.t_start_s)) - math.sin(w * (t - s.t_start_s)))
    assert protocol.excitation(t, dt_s).force_n == pytest.approx(expected, rel=1e-12)
    assert protocol.excitation(0.1, dt_s).force_n == 0.0  # initial settle


def test_sweep_steps_are_bag_metadata_in_ns() -> None:
    protocol = _small()
    meta = protocol.sweep_steps(offset_ns=1_000)
    assert all(isinstance(m, SweepStep) for m in meta)
    for plan, m in zip(protocol.steps(), meta, strict=True):
        assert (m.freq_hz, m.direction) == (plan.freq_hz, plan.direction)
        assert m.t_start_ns == 1_000 + round(plan.t_start_s * 1e9)
        assert m.t_measure_ns == 1_000 + round(plan.t_measure_s * 1e9)
        assert m.t_end_ns == 1_000 + round(plan.t_end_s * 1e9)
    assert meta[0].t_start_ns == 250_001_000


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"from_hz": -12.0}, "from_hz"),
        ({"to_hz": 0.0}, "to_hz"),
        ({"step_hz": 0.5}, "step_hz"),  # both starts down
        ({"direction": "down", "step_hz": 0.5}, "step_hz"),
        ({"direction": "up", "step_hz": -0.5}, "step_hz"),
        ({"step_hz": 0.0}, "step_hz"),
        ({"direction": "up", "step_hz": 0.5}, "to_hz"),  # 12 -> 10 is not up
        ({"step_hz": -1e-5}, "step_hz"),  # 200,001 steps: a unit mistake
        ({"direction": "sideways"}, "direction"),
        ({"measure_periods": 0}, "measure_periods"),
        ({"settle_periods": 1.5}, "settle_periods"),
        ({"amplitude_n": -1.0}, "amplitude_n"),
        ({"initial_settle_s": math.inf}, "initial_settle_s"),
    ],
)
def test_validation_names_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ProtocolError, match=f"^{field}:") as info:
        _small(**kwargs)
    assert info.value.field == field
