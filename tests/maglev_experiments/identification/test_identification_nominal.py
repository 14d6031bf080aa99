"""Kx, Ki and Gnom (Hata eq. (5.6)) in closed form, against the linearisation and the thesis.

Eq. (5.6): Gnom(s) = -28.9 / ((s + 77.8)(s - 77.8)(s + 28.8)) from M = 1.04 kg, k = 1.71e-4,
x0 = -1.76e-3 m, X = 5e-3 m, L0 = 0.859 H, R0 = 24.8 ohm, g = 9.8 (R0 / L0 = 28.87 printed 28.8).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from synth_identification import (
    GRAVITY_M_S2,
    K_N_M2_A2,
    L0_H,
    MASS_KG,
    R0_OHM,
    R_SERIES_OHM,
    WEIGHT_N,
    X0_M,
    ideal_points,
    rl_sine_test,
)

from maglev_experiments.identification import (
    IdentificationInputError,
    coil_parameters_from_responses,
    compare_models,
    fit_ideal_force_law,
    hata_nominal,
    magnet_gains,
    nominal_from_linear,
    sine_response,
)
from maglev_plant.models import load_model

THESIS_POLES = [-77.8, 77.8, -28.8]
THESIS_GAIN = -28.9


def _thesis_nominal():
    g = magnet_gains(k_n_m2_a2=K_N_M2_A2, x0_m=X0_M, gap_m=5e-3, weight_n=MASS_KG * GRAVITY_M_S2)
    return hata_nominal(mass_kg=MASS_KG, kx_n_per_m=g.kx_n_per_m, ki_n_per_a=g.ki_n_per_a,
                        inductance_h=L0_H, resistance_ohm=R0_OHM)


def test_closed_form_reproduces_eq_5_6():
    nom = _thesis_nominal()
    assert nom.relative_degree == 3
    cmp = compare_models(nom.poles_rad_s, nom.high_frequency_gain, THESIS_POLES, THESIS_GAIN)
    assert cmp.max_pole_relative_error < 3e-3  # 28.87 against the printed 28.8
    assert cmp.gain_relative_error < 2e-3
    assert [p.real for p in nom.poles_rad_s] == pytest.approx([-77.78, -R0_OHM / L0_H, 77.78], abs=0.01)


def test_linearisation_of_ball_hata_is_the_closed_form():
    """The toolkit's own nominal model (ball_hata/hata1998 linearize()) against the closed form."""
    nom = nominal_from_linear(load_model("ball_hata", "hata1998").linearize())
    assert nom.relative_degree == 3
    cmp = compare_models(nom.poles_rad_s, nom.high_frequency_gain, _thesis_nominal().poles_rad_s,
                         _thesis_nominal().high_frequency_gain)
    assert cmp.max_pole_relative_error < 1e-9 and cmp.gain_relative_error < 1e-9


def test_identified_model_matches_eq_5_6_within_1_percent():
    """The issue's end check on synthetic records: k, x0 from noisy drop-off points, L0, R0 from the
    sine test, then Gnom within 1 % of eq. (5.6) in poles and gain."""
    gaps = np.tile(np.linspace(2.5e-3, 8.8e-3, 18), 10)
    law = fit_ideal_force_law(gaps, ideal_points(gaps, noise_a=2e-3, seed=7), WEIGHT_N, operating_gap_m=5e-3)
    responses = []
    for f in (1, 2, 3, 5, 7, 10, 30, 100):
        t, vin, vout = rl_sine_test(f, vin_noise_v=10e-3, seed=f)
        responses.append(sine_response(t, vin, vout, f, settle_s=0.5))
    coil = coil_parameters_from_responses(responses, R_SERIES_OHM)
    op = law.operating_point
    assert op is not None
    nom = hata_nominal(mass_kg=MASS_KG, kx_n_per_m=op.kx_n_per_m, ki_n_per_a=op.ki_n_per_a,
                       inductance_h=coil.inductance_h, resistance_ohm=coil.resistance_ohm)
    cmp = compare_models(nom.poles_rad_s, nom.high_frequency_gain, THESIS_POLES, THESIS_GAIN)
    assert cmp.max_pole_relative_error < 0.01 and cmp.gain_relative_error < 0.01


def test_compare_models_pairs_poles_and_is_relative_to_b():
    cmp = compare_models([2.0, -1.0 + 1.0j, -1.0 - 1.0j], 10.0, [-1.0 - 1.1j, 2.2, -1.0 + 1.1j], 8.0)
    assert cmp.poles_b_rad_s == (-1.0 - 1.1j, 2.2, -1.0 + 1.1j)
    assert cmp.poles_a_rad_s == (-1.0 - 1.0j, 2.0, -1.0 + 1.0j)
    assert cmp.pole_relative_errors == pytest.approx((0.1 / abs(1 + 1.1j), 0.2 / 2.2, 0.1 / abs(1 + 1.1j)))
    assert cmp.max_pole_relative_error == pytest.approx(0.2 / 2.2)
    assert cmp.gain_relative_error == pytest.approx(0.25)
    assert cmp.to_dict()["poles_a_rad_s"][1] == [2.0, 0.0]


def test_magnet_gains_closed_forms():
    g = magnet_gains(k_n_m2_a2=K_N_M2_A2, x0_m=X0_M, gap_m=5e-3, weight_n=WEIGHT_N)
    d = 5e-3 + X0_M
    assert g.current_a == pytest.approx(d * math.sqrt(WEIGHT_N / K_N_M2_A2), rel=1e-14)
    assert g.kx_n_per_m == pytest.approx(2 * WEIGHT_N / d, rel=1e-12)  # 2 k I^2 / d^3 = 2 M g / d
    assert g.ki_n_per_a == pytest.approx(2 * WEIGHT_N / g.current_a, rel=1e-12)


def test_bad_input_names_the_argument():
    with pytest.raises(IdentificationInputError, match="gap_m"):
        magnet_gains(k_n_m2_a2=K_N_M2_A2, x0_m=X0_M, gap_m=1.5e-3, weight_n=WEIGHT_N)
    with pytest.raises(IdentificationInputError, match="poles_b"):
        compare_models([1.0, 2.0], 1.0, [1.0], 1.0)
    with pytest.raises(IdentificationInputError, match="poles_b"):
        compare_models([1.0], 1.0, [0.0], 1.0)
    with pytest.raises(IdentificationInputError, match="gain_b"):
        compare_models([1.0], 1.0, [1.0], 0.0)
    with pytest.raises(IdentificationInputError, match="poles_a"):
        compare_models([np.nan], 1.0, [1.0], 1.0)
    with pytest.raises(IdentificationInputError, match="kx_n_per_m"):
        hata_nominal(mass_kg=1.0, kx_n_per_m=-1.0, ki_n_per_a=1.0, inductance_h=1.0, resistance_ohm=1.0)
    lin = load_model("ball_hata", "hata1998").linearize()
    with pytest.raises(IdentificationInputError, match="output"):
        nominal_from_linear(lin, output="voltage_v")
    with pytest.raises(IdentificationInputError, match="input_index"):
        nominal_from_linear(lin, input_index=3)
