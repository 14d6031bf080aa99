"""The thesis's closed forms for the nominal model (Hata 1998, eqs. (3.15), (4.8), (5.6), Table 5.1.1).

At the operating gap ``X`` the ideal law ``f = k (I / (X + x0))^2`` balances the weight ``M g`` at
``I = (X + x0) sqrt(M g / k)``, with ``Kx = 2 k I^2 / (X + x0)^3`` (N/m) and
``Ki = 2 k I / (X + x0)^2`` (N/A). With the coil ``L0 di/dt + R0 i = e`` (model A), the voltage ->
gap transfer function is

    Gnom(s) = -Ki / (M L0 (s^2 - Kx / M) (s + R0 / L0)),

the gap growing away from the magnet (more current pulls the body up: the negative gain). With
M = 1.04 kg, k = 1.71e-4, x0 = -1.76e-3 m, X = 5e-3 m, L0 = 0.859 H, R0 = 24.8 ohm, g = 9.8 m/s^2
this is ``-28.9 / ((s + 77.8)(s - 77.8)(s + 28.8))``, eq. (5.6) (28.87 printed as 28.8).

This is the thesis's cross-check. The toolkit's own nominal model of an identified parameter set is
``load_model(...).linearize()`` (``maglev_plant``); :func:`nominal_from_linear` reads its poles and
high-frequency gain, and :func:`compare_models` sets the two side by side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from maglev_plant.linear import LinearModel

from ._common import plain, positive
from .errors import IdentificationInputError

__all__ = [
    "MagnetGains",
    "ModelComparison",
    "NominalModel",
    "compare_models",
    "hata_nominal",
    "magnet_gains",
    "nominal_from_linear",
]


@dataclass(frozen=True)
class MagnetGains:
    """The ideal law linearised at ``gap_m``: equilibrium current (A), ``Kx`` (N/m), ``Ki`` (N/A)."""

    gap_m: float
    current_a: float
    kx_n_per_m: float
    ki_n_per_a: float


def magnet_gains(*, k_n_m2_a2: float, x0_m: float, gap_m: float, weight_n: float) -> MagnetGains:
    """``I = (X + x0) sqrt(f / k)``, ``Kx = 2 k I^2 / (X + x0)^3``, ``Ki = 2 k I / (X + x0)^2``
    (Hata Table 5.1.1; ``f`` = ``weight_n`` = M g). ``gap_m + x0_m`` must be positive."""
    k = positive(k_n_m2_a2, "k_n_m2_a2")
    f = positive(weight_n, "weight_n")
    if not math.isfinite(x0_m):
        raise IdentificationInputError("x0_m", f"must be finite, not {x0_m!r}")
    d = positive(gap_m, "gap_m") + x0_m
    if not d > 0:
        raise IdentificationInputError("gap_m", f"gap_m + x0_m = {d:.6g} m must be positive (the law is singular)")
    current = d * math.sqrt(f / k)
    return MagnetGains(float(gap_m), current, 2.0 * k * current**2 / d**3, 2.0 * k * current / d**2)


@dataclass(frozen=True)
class NominalModel:
    """Poles (rad/s, sorted by real part) and high-frequency gain of a SISO transfer function.

    ``high_frequency_gain`` is ``lim s^r G(s)`` with ``r`` the relative degree (the numerator's
    leading coefficient over a monic denominator): for Gnom (voltage -> gap, r = 3) in m/(V s^3),
    -28.9 in eq. (5.6).
    """

    poles_rad_s: tuple[complex, ...]
    high_frequency_gain: float
    relative_degree: int
    source: str

    def to_dict(self) -> dict[str, object]:
        """JSON-able form (a pole as ``[re, im]``)."""
        out: dict[str, object] = plain(self)
        return out


def _sorted_poles(poles: np.ndarray) -> tuple[complex, ...]:
    return tuple(complex(p) for p in sorted(np.asarray(poles, dtype=complex), key=lambda z: (z.real, z.imag)))


def hata_nominal(
    *, mass_kg: float, kx_n_per_m: float, ki_n_per_a: float, inductance_h: float, resistance_ohm: float
) -> NominalModel:
    """Gnom of eq. (5.6) from ``Kx``, ``Ki`` (e.g. :func:`magnet_gains`) and the coil's L0, R0."""
    m = positive(mass_kg, "mass_kg")
    kx = positive(kx_n_per_m, "kx_n_per_m")
    ki = positive(ki_n_per_a, "ki_n_per_a")
    ll = positive(inductance_h, "inductance_h")
    r = positive(resistance_ohm, "resistance_ohm")
    w = math.sqrt(kx / m)
    return NominalModel(_sorted_poles(np.array([-w, w, -r / ll])), -ki / (m * ll), 3, "Hata eq. (5.6) closed form")


def nominal_from_linear(
    linear: LinearModel, *, output: str = "gap_m", input_index: int = 0, tolerance: float = 1e-9
) -> NominalModel:
    """Poles and high-frequency gain of one channel of a :class:`~maglev_plant.linear.LinearModel`.

    The gain is the first Markov parameter ``C A^(r-1) B`` that is not negligible (relative to
    ``tolerance`` times ``|C| |A|^(r-1) |B|``); ``r`` is the relative degree. The poles are those of
    ``A`` (every state; a state the channel does not see still counts, as in ``linearize().poles()``).
    """
    if output not in linear.output_names:
        raise IdentificationInputError("output", f"{output!r} is not an output of the model: {linear.output_names}")
    if not 0 <= input_index < linear.n_inputs:
        raise IdentificationInputError("input_index", f"must lie in [0, {linear.n_inputs}), not {input_index}")
    c = linear.C[linear.output_names.index(output)]
    b = linear.B[:, input_index]
    a = linear.A
    scale_a = max(float(np.linalg.norm(a, 2)), 1e-300)
    vec = b.copy()
    for r in range(1, linear.n_states + 1):
        gain = float(c @ vec)
        if abs(gain) > tolerance * float(np.linalg.norm(c) * np.linalg.norm(b)) * scale_a ** (r - 1):
            return NominalModel(_sorted_poles(linear.poles()), gain, r, "linearisation (Markov parameters)")
        vec = a @ vec
    raise IdentificationInputError("linear", f"output {output!r} does not depend on input {input_index}")


@dataclass(frozen=True)
class ModelComparison:
    """Relative errors of model a against the reference b: ``|p_a - p_b| / |p_b|`` per pole (poles
    paired to minimise the total distance) and ``|g_a - g_b| / |g_b|`` for the gain."""

    poles_a_rad_s: tuple[complex, ...]
    poles_b_rad_s: tuple[complex, ...]
    pole_relative_errors: tuple[float, ...]
    max_pole_relative_error: float
    gain_relative_error: float

    def to_dict(self) -> dict[str, object]:
        """JSON-able form."""
        out: dict[str, object] = plain(self)
        return out


def compare_models(poles_a: object, gain_a: float, poles_b: object, gain_b: float) -> ModelComparison:
    """Compare model a with the reference b (e.g. the identified model with eq. (5.6)).

    ``poles_a``, ``poles_b``: the same number of poles (rad/s, complex or real); ``gain_b`` and every
    reference pole must be non-zero (the errors are relative to them).
    """
    pa = np.atleast_1d(np.asarray(poles_a, dtype=complex))
    pb = np.atleast_1d(np.asarray(poles_b, dtype=complex))
    for name, p in (("poles_a", pa), ("poles_b", pb)):
        if p.ndim != 1 or p.size == 0 or not np.isfinite(p).all():
            raise IdentificationInputError(name, "must be a non-empty 1-D array of finite poles")
    if pa.size != pb.size:
        raise IdentificationInputError("poles_b", f"has {pb.size} poles, poles_a has {pa.size}")
    if (pb == 0).any():
        raise IdentificationInputError("poles_b", "has a pole at 0: its relative error is undefined")
    for name, g in (("gain_a", gain_a), ("gain_b", gain_b)):
        if not math.isfinite(g):
            raise IdentificationInputError(name, f"must be finite, not {g!r}")
    if gain_b == 0:
        raise IdentificationInputError("gain_b", "must be non-zero (the reference of a relative error)")
    rows, cols = linear_sum_assignment(np.abs(pa[:, None] - pb[None, :]))
    order = np.argsort(cols)
    pa_paired, pb_paired = pa[rows[order]], pb[cols[order]]
    errors = np.abs(pa_paired - pb_paired) / np.abs(pb_paired)
    return ModelComparison(
        tuple(complex(p) for p in pa_paired),
        tuple(complex(p) for p in pb_paired),
        tuple(float(e) for e in errors),
        float(errors.max()),
        abs(float(gain_a) - float(gain_b)) / abs(float(gain_b)),
    )
