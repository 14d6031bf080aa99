"""LQR with Q = I, R = I on the plate (Hasegawa 2006 eqs. 18-21) and the std matching of 6.2."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_control.robust.errors import OptionError
from maglev_experiments.protocols import ImpulseProtocol
from maglev_experiments.repro.hasegawa2006 import study
from maglev_experiments.simulation.runner import design, run_loop
from maglev_plant.models import load_model

# Q = I on [xi, xi', i] (state kinds position, velocity, current), R = I on the pair voltages
LQR_QI_RI = {"q_gap": 1.0, "q_velocity": 1.0, "q_current": 1.0, "r": 1.0}


@pytest.fixture(scope="module")
def plate():
    return load_model("plate_hasegawa")


def test_lqr_identity_weights_levitate_the_03mm_plate(plate):
    controller = design(plate, "lqr", 1000.0, LQR_QI_RI)
    k = np.asarray(controller.metadata["K"])
    assert k.shape == (5, 15)
    impulse = ImpulseProtocol(impulse=-0.05, pulse_s=0.005, target="actuators", duration_s=2.0)
    run = run_loop(plate, controller, rate_hz=1000.0, duration_s=2.0, protocol=impulse)
    assert not run.faulted, run.events
    assert np.abs(run.gap_m - 5e-3).max() > 0.2e-3
    assert np.abs(run.gap_m[-1] - 5e-3).max() < 0.1e-3


def test_noise_std_scales_with_the_noise(plate):
    lin = plate.linearize()
    controller = design(plate, "lqr", 1000.0, LQR_QI_RI)
    s1 = study.noise_std_m(lin, controller, gap_noise_m=1e-6, current_noise_a=1e-4)
    s2 = study.noise_std_m(lin, controller, gap_noise_m=2e-6, current_noise_a=2e-4)
    assert 0 < s1 < 1e-5
    assert s2 == pytest.approx(2 * s1, rel=1e-9)  # linear covariance: std is linear in the noise std


def test_tune_lqr_matches_itself(plate):
    lin = plate.linearize()
    target = design(plate, "lqr", 1000.0, {**LQR_QI_RI, "r": 1e-3})
    res = study.tune_lqr_to_match_std(lin, target, bounds=(1e-6, 1.0), rel_tol=1e-4)
    assert res.success, res.message
    assert res.std_lqr_m == pytest.approx(res.std_target_m, rel=1e-3)
    assert res.knob == "r" and res.value == pytest.approx(1e-3, rel=0.05)


def test_tune_lqr_estimator_to_match_mu(plate, tmp_path):
    # sec. 6.2: R scaling cannot make the LQR as noisy as mu; the estimator's force-noise level can
    from maglev_control.robust.synthesis import design_controller_file

    path = tmp_path / "plate.npz"
    assert design_controller_file("hasegawa2006", "dk", path, max_iter=1)["success"]
    mu = design(plate, "mu", 1000.0, {"controller_file": str(path)})
    by_r = study.tune_lqr_to_match_std(plate.linearize(), mu, bounds=(1e-6, 1e3))
    assert not by_r.success and "one sign" in by_r.message
    res = study.tune_lqr_to_match_std(plate.linearize(), mu, knob="force_noise_n", bounds=(1e-4, 1e4), rel_tol=1e-3)
    assert res.success, res.message
    assert res.std_lqr_m == pytest.approx(res.std_target_m, rel=2e-3)


def test_tune_lqr_rejects_bad_bounds(plate):
    target = design(plate, "lqr", 1000.0, LQR_QI_RI)
    with pytest.raises(OptionError, match="bounds"):
        study.tune_lqr_to_match_std(plate.linearize(), target, bounds=(1.0, 0.1))
    with pytest.raises(OptionError, match="knob"):
        study.tune_lqr_to_match_std(plate.linearize(), target, knob="no_such_setting")
