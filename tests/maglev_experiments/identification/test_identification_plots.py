"""The identification figures are written (PNG) where asked; their content is not asserted."""

from __future__ import annotations

import numpy as np
from synth_identification import B_WEIGHT_N, R_SERIES_OHM, appendix_b_points, rl_sine_test

from maglev_experiments.identification import (
    coil_parameters_from_responses,
    fit_ideal_force_law,
    select_force_law,
    sine_response,
)
from maglev_experiments.identification.plots import coil_figure, force_law_figure, model_selection_figure

PNG = b"\x89PNG\r\n\x1a\n"


def test_figures_are_written(tmp_path):
    gaps = np.tile(np.linspace(1.05e-3, 8.8e-3, 18), 3)
    current = appendix_b_points(gaps, noise_a=5e-3, seed=2)
    sigma = np.full(gaps.shape, 5e-3)
    sel = select_force_law(gaps, current, B_WEIGHT_N, current_sigma_a=sigma)
    tangent = fit_ideal_force_law(gaps, current, B_WEIGHT_N, current_sigma_a=sigma, method="tangent",
                                  tangent_degree=3, operating_gap_m=5e-3)
    responses = [sine_response(*rl_sine_test(f, duration_s=1.5, seed=f), f, settle_s=0.5) for f in (1, 3, 10, 100)]
    coil = coil_parameters_from_responses(responses, R_SERIES_OHM)
    written = [
        force_law_figure(sel.ideal, tmp_path / "force_law.png", appendix_b=sel.appendix_b, tangent=tangent),
        model_selection_figure(sel, tmp_path / "selection.png"),
        coil_figure(coil, tmp_path / "coil.png"),
    ]
    assert written == [tmp_path / "force_law.png", tmp_path / "selection.png", tmp_path / "coil.png"]
    for path in written:
        assert path.read_bytes()[:8] == PNG
