"""The rig plate (``hasegawa2006_rig``): the modes and the eddy-current drag the 5-mode design leaves
out, checked against closed forms; the paper's set stays the 5-mode model without eddy drag."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_plant.models import load_model
from maglev_plant.models.plate_hasegawa import EQUILIBRIUM_RESIDUAL_TOL


@pytest.fixture(scope="module")
def rig():
    return load_model("plate_hasegawa", "hasegawa2006_rig")


def test_the_paper_set_is_unchanged_five_modes_and_no_eddy_drag() -> None:
    paper = load_model("plate_hasegawa")
    assert paper.n_modes == 5 and paper.params.eddy_damping_n_s_m == 0.0
    assert np.array_equal(paper.params.modal_damping(), paper.params.modes().damping)


def test_the_rig_has_every_mode_up_to_30_hz_with_the_papers_five_first(rig) -> None:
    pairs = rig.params.index_pairs
    assert pairs[:5] == ((0, 0), (1, 0), (0, 1), (1, 1), (0, 2)) and len(pairs) == 21
    freq_hz = np.sqrt(np.clip(np.diag(rig.params.modes().stiffness), 0.0, None)) / (2 * np.pi)
    assert freq_hz.max() <= 30.0
    # every product (i, j), i, j <= 4, below 30 Hz is in: the left-out ones are all above
    left_out = [(i, j) for i in range(5) for j in range(5) if (i, j) not in pairs]
    others = load_model("plate_hasegawa", "hasegawa2006_rig", {
        "mode_x_index": (*(i for i, _ in left_out), 0), "mode_y_index": (*(j for _, j in left_out), 0)})
    assert np.sqrt(np.diag(others.params.modes().stiffness)[:-1]).min() / (2 * np.pi) > 30.0


def test_eddy_drag_is_c_phi_transpose_phi_on_the_modal_rates(rig) -> None:
    p = rig.params
    phi_m = rig.magnet_shapes  # (10, n)
    expected = p.modes().damping + p.eddy_damping_n_s_m * phi_m.T @ phi_m
    assert np.allclose(p.modal_damping(), expected, rtol=0, atol=1e-15)
    # heave: every magnet sees 1/sqrt(m), so the drag on the heave rate is 10 c / m
    assert p.modal_damping()[0, 0] == pytest.approx(10 * p.eddy_damping_n_s_m / p.mass_kg, rel=1e-9)
    # and it is what the linearisation carries (one source for the equations: the flat parameters)
    lin = rig.linearize()
    n = rig.n_modes
    assert np.allclose(-lin.A[n:2 * n, n:2 * n], p.modal_damping(), rtol=1e-9, atol=1e-12)


def test_the_rig_equilibrium_balances_the_bent_plate_with_every_sensor_at_5_mm(rig) -> None:
    eq = rig.solve_equilibrium()
    assert eq.success and eq.residual <= EQUILIBRIUM_RESIDUAL_TOL
    assert np.allclose(rig.gaps_m(eq.x), 5e-3, atol=1e-12)
    gaps = rig.magnet_gaps_m(eq.x)
    # the 0.3 mm plate bends under its pairs (0.39 mm across a pair at the 40 mm pitch): not flat any more
    assert gaps.max() - gaps.min() > 0.3e-3
    # the magnets carry the weight: sum of F = (Leff / 2)(i / g)^2 over the ten magnets = m g
    p = rig.params
    currents = eq.x[2 * rig.n_modes:]
    pair_of = np.repeat(np.arange(5), 2)
    forces = 0.5 * p.effective_inductance_h_m * (currents[pair_of] / gaps) ** 2
    assert forces.sum() == pytest.approx(p.mass_kg * p.gravity_m_s2, rel=1e-9)


def test_the_thin_rig_plate_balances_too() -> None:
    thin = load_model("plate_hasegawa", "hasegawa2006_rig", {"thickness_m": 0.18e-3})
    x, volts = thin.equilibrium()
    assert np.allclose(thin.gaps_m(x), 5e-3, atol=1e-12) and np.all(volts > 0)
