"""Can any law hold the rig's plate? Its transmission zeros against the magnets' pair pitch (issue 13).

Each pair's two magnets carry one current and one sensor sits between them, so the plate rotating
under a pair (one magnet's gap shrinking as the other's grows) moves neither the sensor nor the
pair's net force, while each magnet pulls harder the nearer the plate: a negative stiffness of about
``2 F d^2 / g`` per pair (``d`` half the pitch) against the plate's bending. Where the magnets win,
the plant from the five pair voltages to the five sensor gaps has a right-half-plane transmission
zero, and it sits next to the unstable poles of the same motion. No law removes a zero; with a zero
``z`` and a pole ``p`` in the right half-plane every stabilising law has (Skogestad & Postlethwaite,
*Multivariable Feedback Control*, 2nd ed., ch. 6, one zero and one pole with output directions
``y_z``, ``y_p``, ``cos(phi) = |y_z^H y_p|``)::

    ||S||_inf >= sqrt(sin(phi)^2 + cos(phi)^2 |z + p|^2 / |z - p|^2)

:func:`pitch_study` reports, per pair pitch and plate thickness, the rig's unstable poles, its
right-half-plane zeros and the largest of these bounds over the zero-pole pairs (1: no zero).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.linalg import eig

from maglev_plant.linear import LinearModel
from maglev_plant.models import load_model
from maglev_plant.models.plate_layout import frame_layout

__all__ = ["PitchRow", "pitch_study", "rhp_zeros", "sensitivity_bound"]

RIG_SET = "hasegawa2006_rig"
#: A pole or zero counts as in the right half-plane above this real part (rad/s): slower than a
#: 100 s time constant is beyond any trial, and the pencil puts the rigid zeros there to round-off.
RHP_TOL_RAD_S = 1e-2
#: Zeros above this modulus (rad/s) are the pencil's rendering of zeros at infinity (the gaps have
#: relative degree 3 in the voltages), far beyond any loop's band (1 kHz sampling: 3142 rad/s).
FINITE_ZERO_LIMIT_RAD_S = 1e5
#: The pair pitches of the study (m): the earlier releases' 100 mm down to the shipped 40 mm.
PITCHES_M = (0.10, 0.08, 0.06, 0.05, 0.04)
#: The plates of the study (m): the paper's two and the thin end of its uncertainty range (0.15 mm).
THICKNESSES_M = (0.3e-3, 0.18e-3, 0.15e-3)


@dataclass(frozen=True)
class PitchRow:
    """One pair pitch (m) and plate thickness (m): the rig's right-half-plane poles and zeros (rad/s,
    real parts, ascending) and the largest pole-zero bound on the sensitivity peak (1: no zero)."""

    pitch_m: float
    thickness_m: float
    rhp_poles_rad_s: tuple[float, ...]
    rhp_zeros_rad_s: tuple[float, ...]
    sensitivity_bound: float

    @property
    def minimum_phase(self) -> bool:
        """No right-half-plane zero: nothing in the plant itself limits how well a law holds it."""
        return not self.rhp_zeros_rad_s


def _gap_rows(lin: LinearModel) -> np.ndarray:
    return np.flatnonzero(np.asarray(lin.output_kinds) == "position")


def _unit_columns(m: np.ndarray) -> np.ndarray:
    norms = np.linalg.norm(m, axis=0)
    return m / np.where(norms > 0, norms, 1.0)


def rhp_zeros(lin: LinearModel) -> tuple[np.ndarray, np.ndarray]:
    """``(zeros, directions)``: the finite right-half-plane transmission zeros (rad/s) of ``lin``'s
    inputs to its gap outputs (a square plant) and their output directions (one unit column each)."""
    rows = _gap_rows(lin)
    a, b, c = lin.A, lin.B, lin.C[rows]
    n, m = a.shape[0], b.shape[1]
    if c.shape[0] != m:
        raise ValueError(f"lin: needs as many gap outputs as inputs, has {c.shape[0]} and {m}")
    pencil = np.block([[a, b], [c, np.zeros((m, m))]])
    mass = np.block([[np.eye(n), np.zeros((n, m))], [np.zeros((m, n + m))]])
    values, left = eig(pencil, mass, left=True, right=False)
    keep = np.isfinite(values) & (np.abs(values) < FINITE_ZERO_LIMIT_RAD_S) & (values.real > RHP_TOL_RAD_S)
    return values[keep], _unit_columns(left[n:, keep])


def _bound(poles: np.ndarray, y_p: np.ndarray, zeros: np.ndarray, y_z: np.ndarray) -> float:
    """The largest one-zero-one-pole bound over the pairs of right-half-plane ``zeros`` and
    ``poles`` with their unit output directions (columns of ``y_z``, ``y_p``); 1.0 if none."""
    bound = 1.0
    for i, z in enumerate(zeros):
        for j, p in enumerate(poles):
            cos2 = float(abs(np.vdot(y_z[:, i], y_p[:, j])) ** 2)
            ratio = abs(z + np.conj(p)) / max(abs(z - p), 1e-300)
            bound = max(bound, float(np.sqrt((1 - cos2) + cos2 * ratio**2)))
    return bound


def _rhp_poles(lin: LinearModel) -> tuple[np.ndarray, np.ndarray]:
    """``(poles, directions)``: the right-half-plane poles of ``lin`` (rad/s) and their unit output
    directions on the gaps."""
    poles, vectors = np.linalg.eig(lin.A)
    keep = poles.real > RHP_TOL_RAD_S
    return poles[keep], _unit_columns(lin.C[_gap_rows(lin)] @ vectors[:, keep])


def sensitivity_bound(lin: LinearModel) -> float:
    """The largest one-zero-one-pole lower bound on ``||S||_inf`` over ``lin``'s right-half-plane
    zero-pole pairs, output directions included (1.0 if it has no such zero or pole)."""
    return _bound(*_rhp_poles(lin), *rhp_zeros(lin))


def pitch_study(pitches_m: Sequence[float] = PITCHES_M, thicknesses_m: Sequence[float] = THICKNESSES_M, *,
                parameter_set: str = RIG_SET) -> list[PitchRow]:
    """The rig plate (``parameter_set``) on the three-frame layout at each pair pitch (m) and
    thickness (m): its right-half-plane poles, zeros and the sensitivity bound."""
    rows = []
    for pitch in pitches_m:
        layout = frame_layout(float(pitch))
        for h in thicknesses_m:
            lin = load_model("plate_hasegawa", parameter_set, {**layout, "thickness_m": float(h)}).linearize()
            poles, y_p = _rhp_poles(lin)
            zeros, y_z = rhp_zeros(lin)
            rows.append(PitchRow(float(pitch), float(h), tuple(np.sort(poles.real)), tuple(np.sort(zeros.real)),
                                 _bound(poles, y_p, zeros, y_z)))
    return rows
