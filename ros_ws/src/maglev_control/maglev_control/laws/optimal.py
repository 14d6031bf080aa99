"""Riccati-based gains shared by the ``lqr`` law and the LQR design of PD gains.

Sign convention: regulators return ``K`` for ``du = -K dx``; estimators return the gain that
multiplies the innovation ``e - C x_hat``. Riccati failures become :class:`LawDesignError`.

Default weights (SI, Bryson-style, used by ``lqr`` and by the voltage-mode ``pd`` defaults):
gap 1e7 1/m^2 (about 0.3 mm), velocity 1e3 s^2/m^2 (about 30 mm/s), current 1 1/A^2, and a
command weight of 1 per A^2 of the coil current the command drives at DC (``r = g_dc^2`` with
:func:`maglev_control.plant_info.command_to_current_gain`, so a voltage command is weighted
as the current it drives). With these, both balls close at about 100-150 rad/s, well damped.
"""

from __future__ import annotations

import numpy as np

from maglev_control.controller import FloatArray
from maglev_control.errors import LawDesignError
from maglev_control.plant_info import state_kinds
from maglev_plant.linear import LinearModel

DEFAULT_Q_GAP = 1.0e7  # 1/m^2
DEFAULT_Q_VELOCITY = 1.0e3  # s^2/m^2
DEFAULT_Q_CURRENT = 1.0  # 1/A^2
DEFAULT_R_PER_A2 = 1.0  # per A^2 of the current driven by the command


def _linalg():  # scipy.linalg on first use: 0.2 s that a command needing no Riccati solve must not pay
    import scipy.linalg

    return scipy.linalg


def state_weights(plant: LinearModel, q_gap: float, q_velocity: float, q_current: float) -> FloatArray:
    """Diagonal state weight (n, n): ``q_gap`` on position-like, ``q_velocity`` on velocity,
    ``q_current`` on current states (the kinds the plant declares); an amplifier's output voltage
    gets none (the command weight ``R`` already prices what drives it)."""
    by_kind = {"position": q_gap, "velocity": q_velocity, "current": q_current, "voltage": 0.0}
    return np.diag([by_kind[k] for k in state_kinds(plant)])


def _check_care_inputs(name: str, *arrays: FloatArray) -> None:
    for arr in arrays:
        if not np.all(np.isfinite(arr)):
            raise LawDesignError(f"{name}: non-finite weight or model entry")


def continuous_lqr(A: FloatArray, B: FloatArray, Q: FloatArray, R: FloatArray) -> FloatArray:
    """Continuous LQR gain ``K`` (m, n) minimising the integral of ``x'Qx + u'Ru``."""
    _check_care_inputs("continuous LQR", A, B, Q, R)
    try:
        P = _linalg().solve_continuous_are(A, B, Q, R)
        K = np.linalg.solve(R, B.T @ P)
    except (np.linalg.LinAlgError, ValueError) as err:
        raise LawDesignError(f"continuous LQR Riccati equation has no stabilising solution: {err}") from None
    return _stabilising(K, np.linalg.eigvals(A - B @ K).real.max() < 0, "continuous LQR")


def discrete_lqr(Phi: FloatArray, Gamma: FloatArray, Q: FloatArray, R: FloatArray) -> FloatArray:
    """Discrete LQR gain ``K`` (m, n) minimising the sum of ``x_k'Qx_k + u_k'Ru_k``."""
    _check_care_inputs("discrete LQR", Phi, Gamma, Q, R)
    try:
        P = _linalg().solve_discrete_are(Phi, Gamma, Q, R)
        K = np.linalg.solve(R + Gamma.T @ P @ Gamma, Gamma.T @ P @ Phi)
    except (np.linalg.LinAlgError, ValueError) as err:
        raise LawDesignError(f"discrete LQR Riccati equation has no stabilising solution: {err}") from None
    return _stabilising(K, np.abs(np.linalg.eigvals(Phi - Gamma @ K)).max() < 1, "discrete LQR")


def continuous_kalman(A: FloatArray, C: FloatArray, W: FloatArray, V: FloatArray) -> FloatArray:
    """Steady-state Kalman-Bucy gain ``L`` (n, p) for process noise intensity ``W`` (n, n) on the
    state and measurement noise intensity ``V`` (p, p)."""
    _check_care_inputs("continuous Kalman", A, C, W, V)
    try:
        Cw, scale = _whiten(C, V)
        P = _linalg().solve_continuous_are(A.T, Cw.T, W / scale, np.eye(C.shape[0]))
        L = P @ Cw.T @ np.linalg.inv(np.linalg.cholesky(V / scale))
    except (np.linalg.LinAlgError, ValueError) as err:
        raise LawDesignError(f"continuous Kalman Riccati equation not solvable: {err}") from None
    return _stabilising(L, np.linalg.eigvals(A - L @ C).real.max() < 0, "continuous Kalman")


def discrete_kalman(Phi: FloatArray, C: FloatArray, Qd: FloatArray, Rd: FloatArray) -> FloatArray:
    """Steady-state filter gain ``M`` (n, p) of the current (a-posteriori) estimator.

    ``x_post = x_prior + M (e - C x_prior)``; ``Qd`` (n, n), ``Rd`` (p, p) are the per-sample
    process and measurement noise covariances.
    """
    _check_care_inputs("discrete Kalman", Phi, C, Qd, Rd)
    try:
        Cw, scale = _whiten(C, Rd)
        P = _linalg().solve_discrete_are(Phi.T, Cw.T, Qd / scale, np.eye(C.shape[0]))
        M = np.linalg.solve(C @ P @ C.T + Rd / scale, C @ P).T
    except (np.linalg.LinAlgError, ValueError) as err:
        raise LawDesignError(f"discrete Kalman Riccati equation has no stabilising solution: {err}") from None
    n = Phi.shape[0]
    ok = np.abs(np.linalg.eigvals(Phi @ (np.eye(n) - M @ C))).max() < 1
    return _stabilising(M, ok, "discrete Kalman")


def van_loan_covariance(A: FloatArray, W: FloatArray, dt_s: float) -> FloatArray:
    """Covariance (n, n) gathered over ``dt_s`` by white noise of intensity ``W`` (n, n) on ``x' = A x``.

    ``integral_0^dt exp(A t) W exp(A' t) dt`` by Van Loan's block exponential.
    """
    n = A.shape[0]
    big = np.zeros((2 * n, 2 * n))
    big[:n, :n] = -A
    big[:n, n:] = W
    big[n:, n:] = A.T
    ex = _linalg().expm(big * dt_s)
    Qd = ex[n:, n:].T @ ex[:n, n:]
    return 0.5 * (Qd + Qd.T)


def _whiten(C: FloatArray, V: FloatArray) -> tuple[FloatArray, float]:
    """``(chol(V/s)^-1 C, s)`` with ``s = max diag V``: unit measurement noise for the Riccati solver.

    Scaling the noise intensities by a common ``s`` leaves the Kalman gain unchanged; whitening
    keeps the equation well conditioned when sensor variances are ~1e-12 m^2.
    """
    scale = float(np.max(np.diag(V)))
    if not scale > 0.0:
        raise np.linalg.LinAlgError("measurement noise covariance must be positive definite")
    chol = np.linalg.cholesky(V / scale)
    return np.linalg.solve(chol, C), scale


def _stabilising(gain: FloatArray, ok: bool, name: str) -> FloatArray:
    if not ok or not np.all(np.isfinite(gain)):
        raise LawDesignError(f"{name}: the Riccati solution does not give a stable loop")
    return gain
