"""Gap sensor range + ADC and DAC + amplifier limits."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_plant import ModelDimensionError, load_model

ADC_STEP_M = 20e-3 / 65536  # Hata Table A.2: 16-bit +-10 V ADC, sensor 1 V/mm (A.2)
DAC_STEP_V = 100.0 / 4096  # Hata Table A.3: 12-bit +-10 V DAC, amplifier +-50 V (Table A.1)


def _state(gap_m):
    return np.array([gap_m, 0.0, 0.8])


def test_hata_sensor_quantisation_step():
    model = load_model("ball_hata")
    gaps = np.linspace(4.99e-3, 5.01e-3, 2001)
    measured = np.array([model.sense(_state(g))[0][0] for g in gaps])
    counts = measured / ADC_STEP_M
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)  # on the ADC grid
    assert np.max(np.abs(measured - gaps)) <= ADC_STEP_M / 2 * (1 + 1e-9)
    steps = np.diff(np.unique(measured))
    np.testing.assert_allclose(steps, ADC_STEP_M, rtol=1e-9)  # adjacent codes one count apart
    assert len(steps) == pytest.approx(0.02e-3 / ADC_STEP_M, abs=2)


def test_hata_sensor_range():
    model = load_model("ball_hata")
    gap, in_range = model.sense(_state(11.0e-3))  # past the 10 mm end of the laser sensor (A.2)
    assert not in_range[0]
    assert gap[0] == pytest.approx(32767 * ADC_STEP_M)  # the ADC's top code, just below 10 mm
    gap, in_range = model.sense(_state(5.0e-3))
    assert in_range[0] and in_range.dtype == np.bool_


def test_hata_dac_quantisation_and_limits():
    model = load_model("ball_hata")
    commands = np.linspace(-1.0, 1.0, 4001)
    applied = np.array([model.actuate([c])[0][0] for c in commands])
    np.testing.assert_allclose(applied / DAC_STEP_V, np.round(applied / DAC_STEP_V), atol=1e-9)
    np.testing.assert_allclose(np.diff(np.unique(applied)), DAC_STEP_V, rtol=1e-9)
    # the offset is a disturbance added ahead of the DAC (Hata 8.1.1): the sum is quantised
    applied, saturated = model.actuate([0.01], offset=[19.6])
    assert applied[0] == pytest.approx(round(19.61 / DAC_STEP_V) * DAC_STEP_V) and not saturated[0]
    # a command beyond the DAC range plus an opposite disturbance: the sum is inside, nothing clips
    applied, saturated = model.actuate([70.0], offset=[-28.0])
    assert applied[0] == pytest.approx(round(42.0 / DAC_STEP_V) * DAC_STEP_V)
    assert not saturated[0]
    # DAC codes -2048..2047: the bipolar converter reaches -50 V but tops out one count below +50 V
    for command, expected in ((60.0, 2047 * DAC_STEP_V), (np.inf, 2047 * DAC_STEP_V), (-1e300, -50.0)):
        applied, saturated = model.actuate([command])
        assert applied[0] == expected and saturated[0]
    applied, saturated = model.actuate([40.0], offset=[19.6])  # 40 V + 19.6 V: the DAC's top code
    assert applied[0] == pytest.approx(2047 * DAC_STEP_V) and saturated[0]
    applied, saturated = model.actuate([49.97])  # rounds to the top DAC code 2047 (49.976 V): no clipping
    assert applied[0] == pytest.approx(2047 * DAC_STEP_V) and not saturated[0]
    with pytest.raises(ModelDimensionError, match="command has NaN"):
        model.actuate([np.nan])


def test_inoue_converters_are_ideal():
    model = load_model("ball_inoue")
    for gap in (1.234567e-3, 5.25e-3, 10.4e-3):
        measured, in_range = model.sense(_state(gap))
        assert measured[0] == gap and in_range[0]
    applied, saturated = model.actuate([2.2915341137])
    assert applied[0] == 2.2915341137 and not saturated[0]
    applied, saturated = model.actuate([-0.5])  # Ic >= 0 (inoue2004_theory.yaml)
    assert applied[0] == 0.0 and saturated[0]


def test_kernel_actuate_treats_nan_as_fault():
    kern = load_model("ball_hata").kernels()
    applied, saturated = kern.actuate(np.array([np.nan]), np.zeros(1), kern.params)
    assert applied[0] == 0.0 and saturated[0]
