"""The three-frame magnet layout of plate_hasegawa: the construction reproduces the shipped positions
and the zero-static-load conditions it is built from, and refuses what it cannot build."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_plant.errors import ModelArgumentError
from maglev_plant.models import load_model
from maglev_plant.models.plate_layout import SHIPPED_PAIR_PITCH_M, frame_layout
from maglev_plant.models.plate_modes import beam_function

TABLE1_MAGNET_FORCES_N = np.repeat([1.85, 1.85, 1.85, 1.85, 3.21], 2) / 2


@pytest.mark.parametrize("parameter_set", ["hasegawa2006", "hasegawa2006_rig"])
def test_the_shipped_sets_hold_the_construction_at_the_shipped_pitch(parameter_set) -> None:
    p = load_model("plate_hasegawa", parameter_set).params
    for key, values in frame_layout(SHIPPED_PAIR_PITCH_M).items():
        assert np.allclose(getattr(p, key), values, rtol=0, atol=1e-15), key


@pytest.mark.parametrize("pitch_m", [0.1, 0.06, 0.04, 0.02])
def test_each_pitch_zeroes_the_static_load_on_both_first_bending_modes(pitch_m) -> None:
    lay = frame_layout(pitch_m)
    x, y = np.asarray(lay["magnet_x_m"]), np.asarray(lay["magnet_y_m"])
    assert abs(TABLE1_MAGNET_FORCES_N @ beam_function(2, x / 0.8)) < 1e-13
    assert abs(TABLE1_MAGNET_FORCES_N @ beam_function(2, y / 0.6)) < 1e-13
    # a pair's magnets straddle its sensor at the pitch, along x
    mx, my = x.reshape(5, 2), y.reshape(5, 2)
    assert np.allclose(mx[:, 1] - mx[:, 0], pitch_m, atol=1e-15) and np.all(my[:, 0] == my[:, 1])
    assert np.allclose(mx.mean(axis=1), lay["sensor_x_m"], atol=1e-15)
    assert np.allclose(my[:, 0], lay["sensor_y_m"], atol=1e-15)


def test_the_earlier_100_mm_layout_is_the_same_construction() -> None:
    lay = frame_layout(0.1)
    assert lay["sensor_x_m"][0] == pytest.approx(0.2665675605858202, abs=1e-15)
    assert lay["sensor_y_m"][0] == pytest.approx(0.20339389300017363, abs=1e-15)


@pytest.mark.parametrize("pitch_m", [0.0, -0.01, 0.3, float("nan")])
def test_a_pitch_outside_the_plate_names_the_argument(pitch_m) -> None:
    with pytest.raises(ModelArgumentError, match="pair_pitch_m"):
        frame_layout(pitch_m)
