"""Whether any law can hold the rig plate: its right-half-plane zeros against the pair pitch
(repro.hasegawa2006.holding), the pole-zero bound against a closed form, and the shipped pitch."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from maglev_experiments.repro.hasegawa2006.holding import pitch_study, rhp_zeros, sensitivity_bound
from maglev_plant.linear import LinearModel
from maglev_plant.models import load_model
from maglev_plant.models.plate_layout import SHIPPED_PAIR_PITCH_M


def _siso(z: float, p: float) -> LinearModel:
    """(s - z) / ((s - p)(s + 1)(s + 2)) in controllable form: one RHP zero z, one RHP pole p."""
    den = np.poly([p, -1.0, -2.0])
    a = np.zeros((3, 3))
    a[0, :] = -den[1:]
    a[1, 0] = a[2, 1] = 1.0
    c = np.array([[0.0, 1.0, -z]])
    return LinearModel(A=a, B=np.array([[1.0], [0.0], [0.0]]), C=c, D=np.zeros((1, 1)), E=np.zeros((3, 1)),
                       x_eq=np.zeros(3), u_eq=np.zeros(1), y_eq=np.zeros(1),
                       state_names=("x0", "x1", "x2"), input_names=("u",), output_names=("gap_m",),
                       disturbance_names=("force_n",), state_kinds=("velocity", "position", "position"),
                       output_kinds=("position",))


def test_the_bound_is_the_siso_pole_zero_formula() -> None:
    lin = _siso(3.0, 2.0)
    zeros, directions = rhp_zeros(lin)
    assert np.allclose(zeros, [3.0]) and np.allclose(np.abs(directions), 1.0)
    assert sensitivity_bound(lin) == pytest.approx(5.0, rel=1e-9)  # |z + p| / |z - p|
    assert sensitivity_bound(_siso(-3.0, 2.0)) == 1.0  # a left-half-plane zero bounds nothing


def test_a_100_mm_pitch_puts_a_zero_beside_the_rig_plates_unstable_pole() -> None:
    (r03, r018) = pitch_study([0.1], [0.3e-3, 0.18e-3])
    for row in (r03, r018):
        assert not row.minimum_phase
        near = min(abs(z - p) for z in row.rhp_zeros_rad_s for p in row.rhp_poles_rad_s)
        assert near < 3.0  # rad/s: the zero sits on the slow unstable pole of the same rotation
    assert r03.sensitivity_bound > 5 and r018.sensitivity_bound > 1e3


def test_the_shipped_pitch_leaves_the_rig_plate_minimum_phase_over_the_design_range() -> None:
    rows = pitch_study([SHIPPED_PAIR_PITCH_M], [0.3e-3, 0.18e-3, 0.15e-3])
    assert all(r.minimum_phase and r.sensitivity_bound == 1.0 for r in rows)
    # and it is the layout the shipped rig set holds: the same zeros as loading it directly
    lin = load_model("plate_hasegawa", "hasegawa2006_rig", {"thickness_m": 0.18e-3}).linearize()
    assert rhp_zeros(lin)[0].size == 0


def test_the_zeros_need_a_square_plant() -> None:
    lin = load_model("plate_hasegawa", "hasegawa2006").linearize()
    keep = [0, 1, 2]
    cut = dataclasses.replace(lin, B=lin.B[:, keep], D=lin.D[:, keep], u_eq=lin.u_eq[keep],
                              input_names=tuple(lin.input_names[i] for i in keep),
                              command_min=lin.command_min[keep], command_max=lin.command_max[keep])
    with pytest.raises(ValueError, match="lin"):
        rhp_zeros(cut)
