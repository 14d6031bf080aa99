"""The identified parameter set: the base set with k, x0, R0, L0 replaced, loadable as ``--params``,
its notes saying where each value came from; refusals name what is wrong."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from synth_identification import K_N_M2_A2, L0_H, R0_OHM, R_SERIES_OHM, WEIGHT_N, X0_M, ideal_points

from maglev_experiments.identification import IdentificationInputError, coil_parameters, fit_ideal_force_law
from maglev_experiments.identification.parameter_file import identified_parameter_set, write_parameter_set
from maglev_experiments.identification.workflow import CoilIdentification, ForceLawIdentification, RigConstants
from maglev_plant.errors import ParameterError
from maglev_plant.models import load_model

GAPS_M = np.linspace(3e-3, 8.8e-3, 8)
CONSTANTS = RigConstants(1.04, 9.8, 5e-3, 0.0, "given")


def _force_law(k_scale: float = 1.0) -> ForceLawIdentification:
    current = ideal_points(GAPS_M, noise_a=1e-4, seed=2) / np.sqrt(k_scale)
    line = fit_ideal_force_law(GAPS_M, current, WEIGHT_N, operating_gap_m=5e-3)
    return ForceLawIdentification((Path("bags/fl"),), CONSTANTS, (), line, None, None)


def _coil(resistance_ohm: float = R0_OHM) -> CoilIdentification:
    f = np.array([1.0, 2.0, 5.0, 10.0, 50.0])
    z = resistance_ohm + R_SERIES_OHM + 2j * np.pi * f * L0_H
    ratio = R_SERIES_OHM / z
    params = coil_parameters(f, np.abs(ratio), -np.angle(ratio), R_SERIES_OHM)
    return CoilIdentification((Path("bags/coil"),), R_SERIES_OHM, (), params)


def test_the_identified_values_replace_the_base_sets_and_load(tmp_path):
    content = identified_parameter_set("hata1998", model="ball_hata", force_law=_force_law(1.02), coil=_coil(26.0))
    path = write_parameter_set(content, tmp_path / "rig.yaml")
    params = load_model("ball_hata", str(path)).params
    base = load_model("ball_hata", "hata1998").params
    assert params.force_constant_n_m2_a2 == pytest.approx(1.02 * K_N_M2_A2, rel=2e-3)
    assert params.gap_offset_m == pytest.approx(X0_M, rel=5e-3)
    assert params.resistance_ohm == pytest.approx(26.0, rel=1e-9)
    assert params.inductance_h == pytest.approx(L0_H, rel=1e-9)
    assert params.coil_model == "A" and params.mass_kg == base.mass_kg and params.dac_bits == base.dac_bits
    assert content["name"] == "hata1998_identified"
    for text in ("bags/fl", "bags/coil", "95 % CI", "Kept from the base set: adc_bits"):
        assert text in content["notes"]


def test_one_identification_changes_only_its_own_values(tmp_path):
    content = identified_parameter_set("hata1998", model="ball_hata", coil=_coil(), name="coil_only")
    base = load_model("ball_hata", "hata1998").params
    assert content["parameters"]["force_constant_n_m2_a2"] == base.force_constant_n_m2_a2
    assert content["name"] == "coil_only"


def test_refusals_name_what_is_wrong(tmp_path):
    with pytest.raises(IdentificationInputError, match="nothing to put") as info:
        identified_parameter_set("hata1998", model="ball_hata")
    assert info.value.argument == "bags"
    with pytest.raises(IdentificationInputError, match="ball_inoue set, not ball_hata") as info:
        identified_parameter_set("inoue2004_theory", model="ball_hata", coil=_coil())
    assert info.value.argument == "base"
    # an identified value the model refuses (equilibrium current beyond the amplifier's 4 A) names the field
    content = identified_parameter_set("hata1998", model="ball_hata", force_law=_force_law(1e-3))
    with pytest.raises(ParameterError, match="current_max_a"):
        write_parameter_set(content, tmp_path / "bad.yaml")
