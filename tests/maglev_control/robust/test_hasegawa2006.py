"""The Hasegawa (2006) plate mu problem, its D-K design and the controller file on the plate."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from maglev_control.errors import LawDesignError
from maglev_control.robust import get_problem, save_controller_file
from maglev_control.robust.errors import OptionError
from maglev_experiments.protocols import ImpulseProtocol
from maglev_experiments.repro.hasegawa2006 import problem as hz
from maglev_experiments.simulation.runner import design, run_loop
from maglev_plant.models import load_model


@pytest.fixture(scope="module")
def mu_design(tmp_path_factory):
    path = tmp_path_factory.mktemp("plate") / "plate_mu.npz"
    return hz.design_plate_mu(path)


def test_problem_registered_with_eq10_dimensions():
    prob = get_problem("hasegawa2006")
    assert prob.structure.spec == "f5x5 f5x5"
    # 15 plate states + 5 Wza + 5 Wzm states; [w, d, v] -> [z, e, y], 5 each
    assert prob.plant.nstates == 25
    assert prob.plant.ninputs == prob.plant.noutputs == 15
    # the current loop v = v_mu - k_i i moves the coil poles to about -(R + k_i) / L_pair
    poles = np.linalg.eigvals(prob.nominal.A)
    assert np.sum(poles.real < -200.0) == 5
    assert np.sum(poles.real > 0) == 5  # the plate stays open-loop unstable


def test_weights_as_printed():
    # section 6: Wzm1..4(0) = 100, Wzm5(0) = 384, Wza1..4(0) = 1e-4, Wza5(0) = 3 / 4400
    assert [ct.dcgain(w) for w in hz.wzm()] == pytest.approx([100.0] * 4 + [384.0])
    assert [ct.dcgain(w) for w in hz.wza()] == pytest.approx([1e-4] * 4 + [3.0 / 4400.0])
    # high-frequency gains 15, 148.4, 1, 0.02
    hf = [w.num[0][0][0] / w.den[0][0][0] for w in hz.wzm() + hz.wza()]
    assert hf == pytest.approx([15.0] * 4 + [56400 / 380] + [1.0] * 4 + [0.02])


def test_additive_uncertainty_covers_the_thickness_sweep():
    checks = hz.uncertainty_check()
    assert [c.thickness_m for c in checks] == list(hz.SWEEP_THICKNESS_M[1:])
    assert all(c.holds for c in checks)  # eq. (14) holds over 0.1..1e5 rad/s
    ratios = [c.sigma_ratio for c in checks]
    assert ratios == sorted(ratios)  # the thinner the plate, the larger the error
    assert 0.1 < ratios[-1] < 0.3  # measured 0.176 at 0.15 mm (worst at DC)


def test_options_validate():
    with pytest.raises(OptionError, match="sweep_thickness_m"):
        hz.PlateMuOptions(sweep_thickness_m=(0.3e-3, 0.2e-3))
    with pytest.raises(OptionError, match="current_gain_v_per_a"):
        hz.PlateMuOptions(current_gain_v_per_a=-1.0)


def test_dk_design_is_robust_and_reduced(mu_design):
    assert mu_design.success, mu_design.message
    assert len(mu_design.history) == 4  # the paper's four D-K iterations
    assert mu_design.order < mu_design.full_order
    assert mu_design.rs_peak < 1.0 and mu_design.rp_peak < 1.0


@pytest.mark.parametrize("thickness_m", [0.3e-3, 0.18e-3])
def test_file_stabilises_linear_plate(mu_design, thickness_m):
    k = hz.export_controller(mu_design.controller)
    assert np.max(hz.loop_poles(k, thickness_m).real) < 0


@pytest.mark.parametrize("thickness_m", [0.3e-3, 0.18e-3])
def test_file_levitates_nonlinear_plate_after_impulse(mu_design, thickness_m):
    model = load_model("plate_hasegawa", overrides={"thickness_m": thickness_m})
    controller = design(model, "mu", 1000.0, {"controller_file": str(mu_design.path)})
    impulse = ImpulseProtocol(impulse=-0.05, pulse_s=0.005, target="actuators", duration_s=2.0)
    run = run_loop(model, controller, rate_hz=1000.0, duration_s=2.0, protocol=impulse)
    assert not run.faulted, run.events
    assert np.abs(run.gap_m - 5e-3).max() > 0.2e-3  # the impulse did move the plate
    assert np.abs(run.gap_m[-1] - 5e-3).max() < 0.1e-3


def test_wrong_dimension_file_rejected(tmp_path):
    path = tmp_path / "ball.npz"
    ball = ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    save_controller_file(path, ct.ss([[-10.0]], [[1.0]], [[1.0]], [[0.0]]), ball, kind="mu",
                         input_names=("gap_error_m",), output_names=("coil_voltage_dev_v",),
                         operating_point={"gap_m": 5e-3})
    with pytest.raises(LawDesignError, match="1 commands, the plant takes 5"):
        design(load_model("plate_hasegawa"), "mu", 1000.0, {"controller_file": str(path)})


def test_generic_design_command_writes_a_plate_file(tmp_path) -> None:
    # `maglev mu design hasegawa2006 --method dk --out F`: the problem's own export writes the 10-input file
    from maglev_control.robust.synthesis import design_controller_file
    from maglev_experiments.simulation.runner import design
    from maglev_plant.models import load_model

    path = tmp_path / "plate.npz"
    summary = design_controller_file("hasegawa2006", "dk", path, max_iter=1)
    assert summary["success"], summary
    controller = design(load_model("plate_hasegawa"), "mu", 1000.0, {"controller_file": str(path)})
    assert controller.n_inputs == 5 and controller.n_outputs == 10
