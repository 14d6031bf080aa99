"""A resistor in series with the coil (Hata 1998 eq. 5.3, the sine test's r = 1.30 ohm):
``e = (R + r) i + L di/dt``."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from maglev_plant import ParameterError, load_model
from maglev_plant.models import BallHata
from maglev_plant.simulator import PlantSimulator

R_SERIES_OHM = 1.30  # Hata 1998 eq. 5.3


def _hata(coil_model: str) -> BallHata:
    base = load_model("ball_hata")
    return BallHata(dataclasses.replace(base.params, coil_model=coil_model))


def _clamped(model, rate_hz: float = 1000.0) -> PlantSimulator:
    """The body clamped at 5 mm (a fixture with no travel), as in Hata's sine test."""
    sim = PlantSimulator(model, rate_hz)
    sim.set_fixture(5.0e-3, 0.0)
    return sim


def test_the_resistor_sets_the_coil_time_constant_to_l_over_r_plus_r():
    """Coil model A, voltage step from the set point's current: ``i(t) = e/(R + r) + (i0 - e/(R + r))
    exp(-t (R + r)/L)`` (R = 24.8 ohm, L = 0.859 H: tau = 32.91 ms with r, 34.64 ms without)."""
    model = _hata("A")
    p = model.params
    for r_ohm in (0.0, R_SERIES_OHM):
        sim = _clamped(model)
        sim.set_series_resistance(r_ohm)
        assert sim.series_resistance_ohm == r_ohm
        i0 = float(sim.x[2])
        result = sim.advance(np.array([10.0]))
        e = float(result.applied_command[0])  # after the 12-bit DAC
        assert e == pytest.approx(10.0, abs=100.0 / 4096)
        tau_s = p.inductance_h / (p.resistance_ohm + r_ohm)
        i_inf = e / (p.resistance_ohm + r_ohm)
        for k in range(1, 200):
            expected = i_inf + (i0 - i_inf) * math.exp(-k * sim.dt_s / tau_s)
            assert sim.x[2] == pytest.approx(expected, rel=1e-10, abs=1e-12), (r_ohm, k)
            sim.advance(np.array([10.0]))


@pytest.mark.parametrize("coil_model", ["A", "B", "eddy"])
def test_the_resistor_sets_the_dc_current_to_e_over_r_plus_r(coil_model):
    """In every coil model the DC current is e/(R + r) (R_f + r for the eddy ladder, whose loop
    currents die out at DC). The voltage is the one that holds the clamped body's weight at 5 mm
    with r, so model B's dL/dX term (velocity inside an RK stage) is nil too."""
    model = _hata(coil_model)
    p = model.params
    sim = _clamped(model)
    sim.set_series_resistance(R_SERIES_OHM)
    volts = (p.resistance_ohm + R_SERIES_OHM) * p.equilibrium_current_a(5.0e-3)
    for _ in range(3000):  # 3 s: about 90 coil time constants
        result = sim.advance(np.array([volts]))
    e = float(result.applied_command[0])
    terminal = float(sim.sample().current_a[0])
    assert terminal == pytest.approx(e / (p.resistance_ohm + R_SERIES_OHM), rel=1e-6)
    assert terminal != pytest.approx(e / p.resistance_ohm, rel=1e-2)


def test_the_resistor_is_refused_by_a_current_driven_model_naming_the_field():
    sim = PlantSimulator(load_model("ball_inoue"), 1000.0)
    params = sim.params
    with pytest.raises(ParameterError, match="series_resistor_ohm: ball_inoue is current-driven") as info:
        sim.set_series_resistance(R_SERIES_OHM)
    assert info.value.field == "series_resistor_ohm"
    assert sim.series_resistance_ohm == 0.0 and np.array_equal(sim.params, params)
    sim.set_series_resistance(0.0)  # none is always fine


@pytest.mark.parametrize("ohm", [-1.0, math.nan, math.inf])
def test_a_bad_resistance_is_refused_and_changes_nothing(ohm):
    sim = PlantSimulator(load_model("ball_hata"), 1000.0)
    sim.set_series_resistance(R_SERIES_OHM)
    params = sim.params
    with pytest.raises(ParameterError, match="series_resistor_ohm"):
        sim.set_series_resistance(ohm)
    assert sim.series_resistance_ohm == R_SERIES_OHM and np.array_equal(sim.params, params)


def test_the_plate_takes_no_series_resistor():
    sim = PlantSimulator(load_model("plate_hasegawa"), 1000.0)
    with pytest.raises(ParameterError, match="series_resistor_ohm: plate_hasegawa has no series-resistor"):
        sim.set_series_resistance(R_SERIES_OHM)
