"""D-K iteration and reduction on Hata's problems (sections 7.4, 7.5; Table 7.5.2)."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_control.robust import DKOptions, OptionError, analyze, crossover_frequency, reduce_controller


def test_callback_sees_each_iteration_as_it_is_made(additive_dk, additive_dk_calls):
    assert [record for record, _ in additive_dk_calls] == list(additive_dk.history)
    assert {max_iter for _, max_iter in additive_dk_calls} == {DKOptions().max_iter}


def test_additive_design_meets_robust_performance(additive_problem, additive_dk):
    res = additive_dk
    assert res.success and res.controller is not None
    assert additive_problem.nominal_loop_stable(res.controller)
    assert res.peak_mu < 1.0
    assert res.peak_mu == pytest.approx(min(h.peak_mu for h in res.history))
    # K_add crosses over at 140 rad/s (Table 7.5.2)
    wc = crossover_frequency(additive_problem.nominal, res.controller, np.logspace(0, 4, 400))
    assert 100.0 < wc < 200.0


def test_structured_design_beats_its_first_step_and_meets_rp(structured_problem, structured_dk):
    res = structured_dk
    assert res.success
    first = res.history[0].peak_mu
    assert res.peak_mu < 1.0 < first  # K_mu satisfies RP (Hata 9.2.2: 0.820); D = I does not
    an = analyze(structured_problem, res.controller, mixed=True)
    assert an.nominal_stable
    # mixed mu never exceeds complex mu for the same loop
    assert an.rp.upper_peak <= res.peak_mu * (1 + 1e-6)


def test_balanced_truncation_to_18_keeps_mu(structured_problem, structured_dk):
    # Hata 7.5: K_mu reduced 34 -> 18 by balanced truncation without losing robustness
    red = reduce_controller(structured_problem, structured_dk.controller, 18)
    assert red.nominal_stable and red.order == 18
    assert red.analysis.rp.upper_peak == pytest.approx(structured_dk.peak_mu, rel=0.03)
    too_small = reduce_controller(structured_problem, structured_dk.controller, 2)
    assert not too_small.nominal_stable and too_small.analysis is None


def test_options_are_validated():
    with pytest.raises(OptionError, match="fit_order"):
        DKOptions(fit_order=-1)
    with pytest.raises(OptionError, match="max_iter"):
        DKOptions(max_iter=0)
