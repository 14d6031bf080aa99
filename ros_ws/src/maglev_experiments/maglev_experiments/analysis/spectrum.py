"""Line spectra of a forced response at multiples of w/2 (Inoue et al. Figs. 6, 8, 13).

The window is an even number of whole forcing periods, so every multiple of w/2 is a line of the
window's Fourier series. Amplitudes are fitted by least squares on ``1, cos(k w t / 2),
sin(k w t / 2)`` (k = 1 .. K), which is exact for sums of those lines whatever the sample rate.
Labels: ``const, w/2, w, 3w/2, 2w, 5w/2, 3w, ...``.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from .errors import AnalysisInputError
from .periodic import check_signal


@dataclass(frozen=True)
class HarmonicLine:
    """One spectral line: ``multiple_of_half_w`` k (frequency k f / 2), its label, amplitude, phase."""

    multiple_of_half_w: int
    label: str
    freq_hz: float
    amplitude_m: float
    phase_rad: float


def harmonic_label(k: int) -> str:
    """Label of the k-th multiple of w/2: 0 -> ``const``, 1 -> ``w/2``, 2 -> ``w``, 3 -> ``3w/2``."""
    if k < 0:
        raise AnalysisInputError("k", f"must be >= 0, not {k}")
    if k == 0:
        return "const"
    frac = Fraction(k, 2)
    num = "" if frac.numerator == 1 else str(frac.numerator)
    return f"{num}w" if frac.denominator == 1 else f"{num}w/2"


def half_harmonic_spectrum(
    t_s: np.ndarray, x: np.ndarray, freq_hz: float, *, max_multiple: int = 8
) -> tuple[HarmonicLine, ...]:
    """Amplitudes of ``x`` at ``k f / 2``, ``k = 0 .. max_multiple``.

    Parameters
    ----------
    t_s, x : ndarray, shape (n,)
        Window of the signal, s and m. It should span an even number of forcing periods
        (use :func:`~.periodic.whole_periods` with ``multiple=2``); lines are then orthogonal.
    freq_hz : float
        Forcing frequency f = w / 2 pi, Hz.
    max_multiple : int
        Highest multiple of w/2 (8 -> up to 4w).

    Returns
    -------
    tuple of HarmonicLine
        ``amplitude_m`` is ``|mean|`` for k = 0 and ``sqrt(a^2 + b^2)`` of ``a cos + b sin`` otherwise.
    """
    t, v = check_signal(t_s, x)
    if max_multiple < 1:
        raise AnalysisInputError("max_multiple", f"must be >= 1, not {max_multiple}")
    if t.shape[0] < 2 * max_multiple + 1:
        raise AnalysisInputError(
            "t_s", f"need at least {2 * max_multiple + 1} samples for {max_multiple} lines"
        )
    w_half = np.pi * freq_hz  # rad/s of w/2
    tau = t - t[0]
    ks = np.arange(1, max_multiple + 1)
    phase = np.outer(tau, ks * w_half)
    basis = np.column_stack([np.ones_like(tau), np.cos(phase), np.sin(phase)])
    # normal equations: (2K+1)^2 Gram matrix, well conditioned over whole periods (lstsq's SVD is ~50x slower)
    coef = np.linalg.solve(basis.T @ basis, basis.T @ v)
    a, b = coef[1 : max_multiple + 1], coef[max_multiple + 1 :]
    lines = [HarmonicLine(0, "const", 0.0, float(abs(coef[0])), 0.0 if coef[0] >= 0 else float(np.pi))]
    for k, ak, bk in zip(ks, a, b, strict=True):
        lines.append(
            HarmonicLine(
                int(k),
                harmonic_label(int(k)),
                float(k * freq_hz / 2),
                float(np.hypot(ak, bk)),
                float(np.arctan2(-bk, ak)),
            )
        )
    return tuple(lines)
