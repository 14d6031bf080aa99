"""The simulator's fixture (Hata 1998 ch. 5, the celluloid shims): the body held against a shim at a
known gap until the magnetic force falls below its weight, then free to fall a set travel."""

from __future__ import annotations

import math

import numpy as np
import pytest

from maglev_plant import ParameterError, PlantEvent, load_model
from maglev_plant.models import kernels as kn
from maglev_plant.simulator import Fixture, PlantSimulator

BALL_MODELS = ("ball_inoue", "ball_hata")


def _drop_off_current_a(model, gap_m: float) -> float:
    """Closed form of the drop-off: ``k I*^2 / (X + x0)^2 = M g``, ``I* = (X + x0) sqrt(M g / k)``."""
    p = model.params
    return (gap_m + p.gap_offset_m) * math.sqrt(p.mass_kg * p.gravity_m_s2 / p.force_constant_n_m2_a2)


def test_the_shim_holds_a_ball_hata_body_at_4_mm_and_releases_it_within_a_sample_of_the_drop_off_current():
    """A slow voltage ramp down (-5 V/s at 10 kHz: the current falls about 2e-5 A a sample) from the
    set point's voltage: held at exactly 4 mm while I > I* (F > W), released in the sample whose
    current crosses I* = (X + x0) sqrt(M g / k) = 0.54686 A (hata1998: k = 1.71e-4 N m^2/A^2,
    x0 = -1.76 mm, M = 1.04 kg), then silent on the floor 1 mm below."""
    model = load_model("ball_hata")
    sim = PlantSimulator(model, 10_000.0)
    i_start = float(sim.x[2])
    sim.set_fixture(4.0e-3, 1.0e-3)
    assert sim.fixture == Fixture(4.0e-3, 1.0e-3)
    assert sim.x[0] == 4.0e-3 and sim.x[1] == 0.0 and sim.x[2] == i_start  # seated, coil state unchanged
    i_star = _drop_off_current_a(model, 4.0e-3)
    assert i_star == pytest.approx(0.546864, abs=1e-6) and i_start > i_star
    e0 = model.params.resistance_ohm * i_start
    currents, gaps, events = [float(sim.x[2])], [float(sim.x[0])], []
    for k in range(30_000):
        result = sim.advance(np.array([e0 - 5.0 * k / 10_000.0]))
        currents.append(float(sim.x[2]))
        gaps.append(float(sim.x[0]))
        if result.event is not PlantEvent.NONE:
            events.append((k, result.event, result.detail))
    assert [e for _, e, _ in events] == [PlantEvent.FIXTURE_RELEASED]
    k_release, _, detail = events[0]
    assert "left the fixture's shim at 4.000 mm" in detail
    # held at the shim, to the bit, for every sample before the release, and the force exceeded the weight
    assert all(g == 4.0e-3 for g in gaps[: k_release + 1])
    assert min(currents[: k_release + 1]) >= i_star
    # released in the sample whose current crossed I*: one sample's current step brackets it
    assert currents[k_release] >= i_star > currents[k_release + 1]
    assert currents[k_release] - currents[k_release + 1] < 3e-5
    assert gaps[k_release + 1] > 4.0e-3
    assert gaps[-1] == 5.0e-3 and sim.x[1] == 0.0  # on the floor: no event for landing


@pytest.mark.parametrize("name", BALL_MODELS)
def test_the_shim_catches_a_rising_body_and_says_so(name):
    """Seated with the coil off, the body falls to the floor (FIXTURE_RELEASED); the coil at full
    command pulls it back against the shim (FIXTURE_HELD). No CONTACT, DROP or RECOVERED."""
    model = load_model(name)
    sim = PlantSimulator(model, 1000.0)
    gap = model.params.setpoint_gap_m - 0.5e-3
    sim.set_fixture(gap, 0.5e-3)
    kinds = []
    for command in [0.0] * 300 + [float(sim.params[kn.P_CMD_MAX])] * 300:
        result = sim.advance(np.array([command]))
        if result.event is not PlantEvent.NONE:
            kinds.append(result.event)
    assert kinds == [PlantEvent.FIXTURE_RELEASED, PlantEvent.FIXTURE_HELD]
    assert sim.x[0] == gap


@pytest.mark.parametrize("name", BALL_MODELS)
def test_a_clamp_never_moves_the_gap_and_reports_nothing(name):
    """travel 0 (Hata's coil sine test holds the ball at X = 5 mm): whatever the coil does, the gap
    stays at the clamp to the bit, at rest, and no sample has an event."""
    model = load_model(name)
    sim = PlantSimulator(model, 1000.0)
    sim.set_fixture(5.0e-3, 0.0)
    lo, hi = float(sim.params[kn.P_CMD_MIN]), float(sim.params[kn.P_CMD_MAX])
    rng = np.random.default_rng(15)
    for k in range(2000):
        command = hi * math.sin(2 * math.pi * 20.0 * k / 1000.0) if k < 1000 else rng.uniform(lo, hi)
        result = sim.advance(np.array([command]), force_n=float(rng.normal(0.0, 5.0)))
        assert result.event is PlantEvent.NONE
        assert sim.x[0] == 5.0e-3 and sim.x[1] == 0.0
        assert sim.sample().gap_measured_m[0] == pytest.approx(5.0e-3, abs=model.params.adc_span_m / 2**15)


@pytest.mark.parametrize(
    ("gap_m", "travel_m", "field"),
    [
        (2.5e-3, 1e-3, "fixture_gap_m"),  # at the magnet's own contact gap (hata1998: 2.5 mm)
        (1.0e-3, 1e-3, "fixture_gap_m"),  # above it
        (12.5e-3, 0.0, "fixture_gap_m"),  # below the catcher (drop_gap_m 12 mm)
        (math.nan, 1e-3, "fixture_gap_m"),
        (math.inf, 1e-3, "fixture_gap_m"),
        (11.5e-3, 1e-3, "fixture_travel_m"),  # the floor below the catcher
        (4e-3, -1e-4, "fixture_travel_m"),
        (4e-3, math.nan, "fixture_travel_m"),
    ],
)
def test_a_bad_fixture_is_refused_naming_the_field_and_changes_nothing(gap_m, travel_m, field):
    model = load_model("ball_hata")
    sim = PlantSimulator(model, 1000.0)
    sim.set_series_resistance(1.30)
    sim.advance(sim.command_eq + 1.0)
    x, params, index = sim.x.copy(), sim.params, sim.index
    with pytest.raises(ParameterError, match=field) as info:
        sim.set_fixture(gap_m, travel_m)
    assert info.value.field == field
    assert sim.fixture is None and np.array_equal(sim.x, x) and sim.index == index
    assert np.array_equal(sim.params, params)


def test_a_fixture_at_the_floor_with_no_travel_is_allowed():
    model = load_model("ball_hata")
    sim = PlantSimulator(model, 1000.0)
    sim.set_fixture(model.params.drop_gap_m, 0.0)  # gap + travel <= drop_gap_m: the limit is admitted
    assert sim.x[0] == model.params.drop_gap_m


def test_removing_the_fixture_restores_the_model_stops_and_leaves_the_body_where_it_is():
    model = load_model("ball_hata")
    sim = PlantSimulator(model, 1000.0)
    original = sim.params
    sim.set_series_resistance(1.30)
    sim.set_fixture(4e-3, 1e-3)
    assert sim.params[kn.P_CONTACT] == 4e-3 and sim.params[kn.P_DROP] == 5e-3
    for _ in range(50):
        sim.advance(np.array([0.0]))  # falls to the floor at 5 mm
    x = sim.x.copy()
    sim.set_fixture(None)
    assert sim.fixture is None and np.array_equal(sim.x, x)
    assert sim.params[kn.P_CONTACT] == original[kn.P_CONTACT] and sim.params[kn.P_DROP] == original[kn.P_DROP]
    assert sim.series_resistance_ohm == 1.30  # the resistor stays
    # the model's own stops again: the body falls on to the catcher, a DROP
    kinds = [sim.advance(np.array([0.0])).event for _ in range(300)]
    assert PlantEvent.DROP in kinds and PlantEvent.FIXTURE_RELEASED not in kinds


def test_the_plate_takes_no_fixture():
    sim = PlantSimulator(load_model("plate_hasegawa"), 1000.0)
    x = sim.x.copy()
    with pytest.raises(ParameterError, match="fixture_gap_m: plate_hasegawa takes no fixture"):
        sim.set_fixture(0.3e-3, 0.0)
    assert sim.fixture is None and np.array_equal(sim.x, x)
