"""LQR state feedback (``lqr``) on a steady-state Kalman estimate of the plant state
(``estimator = "kalman"``, the default) or on the state read from the measurements
(``estimator = "difference"``, the form of Hasegawa et al. 2006 eq. 19, below).

Kalman form. Discrete form (what runs): discrete LQR on the ZOH plant with per-sample weights ``Q``, ``R``,
and the *current* estimator (Franklin, Powell & Workman's form), which uses the sample's own
measurement. The controller state is the a-priori estimate ``x_prior`` of ``x - x_eq``::

    x_post = x_prior + M (e - C x_prior)          du = -K x_post
    x_prior' = Phi x_post + Gamma sat(du)

hence ``Ad = Phi (I - M C)``, ``Byd = Phi M``, ``Bud = Gamma``, ``Cd = -K (I - M C)``, ``Dd = -K M``.
Continuous form (analysis): continuous LQR with the same ``Q``, ``R`` and the Kalman-Bucy
observer with the noise intensities below: ``Ac = A - L C``, ``By = L``, ``Bu = B``, ``Cc = -K_c``.

Noise model (it only shapes the estimator): a white force of standard deviation
``force_noise_n`` per sample enters through ``E``, a white command error ``command_noise`` through
``B``; the sensors add ``gap_noise_m`` and ``current_noise_a``. The continuous intensities are the
per-sample variances times ``dt_s``, and the discrete covariances follow by Van Loan's integral, so
both forms describe the same noise and the discrete estimator tends to the continuous one.
For voltage-mode plants the command is a voltage; the default ``r`` and ``command_noise`` are
scaled by the coil's DC current-per-command (1/R), so they weigh the current the voltage drives.

Difference form: ``du = -K_c [q; q'; i]`` with the continuous LQR gain ``K_c`` (eq. 20), the
positions ``q = C_q^+ e_pos`` read from the position outputs (``Phi_s^-1`` gaps on the plate, eq. 8),
their rates by a sampled derivative, the currents measured: no estimator, as a DSP rig runs the
paper's optimal law. The derivative is the ``pd`` law's (:mod:`maglev_control.laws.pd_discrete`,
``discretization`` and ``derivative_filter_s`` as there), applied to the position as well so both
get the same hold compensation; the continuous form is the ideal state feedback (a 1e-7 s filter,
as ``pd``). It needs a plant whose states are positions, their rates and currents, with every
position seen by the position outputs (5 modes on the plate, not a rig's 21). The estimator's
noise settings do not enter it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from maglev_control.controller import LinearController
from maglev_control.errors import LawDesignError
from maglev_control.laws import optimal
from maglev_control.laws.pd_discrete import PD_DISCRETIZATIONS, position_and_rate
from maglev_control.plant_info import command_to_current_gain, indices, operating_point, zoh
from maglev_control.registry import ControlLaw, register_law
from maglev_control.settings import LawSettings, setting
from maglev_plant.linear import LinearModel

_DEFAULT_COMMAND_NOISE_A = 0.01
#: the continuous form's derivative filter in the difference form: the ideal law (as ``pd``'s)
_IDEAL_DERIVATIVE_FILTER_S = 1.0e-7
ESTIMATORS = ("kalman", "difference")


@dataclass(frozen=True)
class LQRSettings(LawSettings):
    """Diagonal LQR weights (SI) and the estimator's noise levels."""

    q_gap: float = setting(optimal.DEFAULT_Q_GAP, "LQR weight on gap deviation", unit="1/m^2", min=0.0)
    q_velocity: float = setting(
        optimal.DEFAULT_Q_VELOCITY, "LQR weight on velocity deviation", unit="s^2/m^2", min=0.0
    )
    q_current: float = setting(
        optimal.DEFAULT_Q_CURRENT, "LQR weight on coil-current deviation", unit="1/A^2", min=0.0
    )
    r: float = setting(optimal.DEFAULT_R_PER_A2, "LQR weight on the command deviation", unit="1/{u}^2",
                       min=1.0e-12)
    force_noise_n: float = setting(1.0, "estimator: white force disturbance, std per sample", unit="N",
                                   min=1.0e-12)
    command_noise: float = setting(_DEFAULT_COMMAND_NOISE_A, "estimator: white command error, std per sample",
                                   unit="{u}", min=0.0)
    gap_noise_m: float = setting(2.0e-6, "estimator: gap sensor noise, std per sample", unit="m", min=1.0e-12)
    current_noise_a: float = setting(1.0e-3, "estimator: current sensor noise, std per sample", unit="A",
                                     min=1.0e-12)
    estimator: str = setting("kalman", "where the state comes from: a steady-state Kalman estimate, or "
                             "'difference': positions from the gaps, rates by a sampled derivative, currents "
                             "measured (Hasegawa eq. 19)", choices=ESTIMATORS)
    derivative_filter_s: float = setting(
        1.0e-3, "difference form: time constant of the sampled derivative's filter pole; 0: no pole", unit="s",
        min=0.0, max=1.0,
    )
    discretization: str = setting("hold_compensated", "difference form: sampled form of the position and its "
                                  "rate (as the pd law's)", choices=tuple(PD_DISCRETIZATIONS))


@register_law
class LQRLaw(ControlLaw):
    """LQR on a steady-state Kalman estimate (controller state = plant-state estimate)."""

    name = "lqr"
    settings_type = LQRSettings
    description = "LQR on a steady-state Kalman estimate, or on the measured state (estimator = difference)"

    @classmethod
    def default_settings(cls, plant: LinearModel | None = None) -> LQRSettings:
        if plant is None:
            return LQRSettings()
        g = command_to_current_gain(plant)
        return LQRSettings(r=optimal.DEFAULT_R_PER_A2 * g**2, command_noise=_DEFAULT_COMMAND_NOISE_A / g)

    def _design(self, plant: LinearModel, dt_s: float, settings: LawSettings) -> LinearController:
        assert isinstance(settings, LQRSettings)
        if np.any(plant.D != 0.0):
            raise LawDesignError("the lqr law needs a plant without feedthrough (D = 0)")
        n, m = plant.B.shape
        A, B, C = plant.A, plant.B, plant.C
        Q = optimal.state_weights(plant, settings.q_gap, settings.q_velocity, settings.q_current)
        R = settings.r * np.eye(m)
        if settings.estimator == "difference":
            return self._difference_form(plant, dt_s, settings, optimal.continuous_lqr(A, B, Q, R))
        G = np.hstack([plant.E, B])
        w_var = np.array([settings.force_noise_n**2] * plant.E.shape[1] + [settings.command_noise**2] * m)
        y_var = np.array(
            [settings.current_noise_a**2 if kind == "current" else settings.gap_noise_m**2
             for kind in plant.output_kinds]
        )
        W = G @ np.diag(w_var * dt_s) @ G.T
        V = np.diag(y_var * dt_s)

        K_c = optimal.continuous_lqr(A, B, Q, R)
        L_c = optimal.continuous_kalman(A, C, W, V)

        Phi, Gamma, _ = zoh(plant, dt_s)
        K = optimal.discrete_lqr(Phi, Gamma, Q, R)
        M = optimal.discrete_kalman(Phi, C, optimal.van_loan_covariance(A, W, dt_s), np.diag(y_var))
        i_mc = np.eye(n) - M @ C
        return LinearController(
            name=self.name,
            dt_s=dt_s,
            Ac=A - L_c @ C,
            By=L_c,
            Bu=B,
            Cc=-K_c,
            Dc=np.zeros((m, C.shape[0])),
            Ad=Phi @ i_mc,
            Byd=Phi @ M,
            Bud=Gamma,
            Cd=-K @ i_mc,
            Dd=-K @ M,
            **operating_point(plant),
            state_kind="plant_estimate",
            x_ref=plant.x_eq,
            metadata={
                "law": self.name,
                **settings.as_dict(),
                "state_names": list(plant.state_names),
                "K": K.tolist(),
                "K_continuous": K_c.tolist(),
                "M": M.tolist(),
                "L_continuous": L_c.tolist(),
                "regulator_poles_z": _pairs(np.linalg.eigvals(Phi - Gamma @ K)),
                "estimator_poles_z": _pairs(np.linalg.eigvals(Phi @ i_mc)),
                "regulator_poles_continuous": _pairs(np.linalg.eigvals(A - B @ K_c)),
                "estimator_poles_continuous": _pairs(np.linalg.eigvals(A - L_c @ C)),
                "command_mode": plant.command_mode,
            },
        )


    def _difference_form(self, plant: LinearModel, dt_s: float, settings: LQRSettings,
                         K_c: np.ndarray) -> LinearController:
        """``du = -K_c [q; q'; i]`` from the measurements (module docstring)."""
        to_q, to_i = _measured_state(plant)
        pos, vel, cur = (indices(plant, k) for k in ("position", "velocity", "current"))
        k_q, k_v, k_i = K_c[:, pos], K_c[:, vel], K_c[:, cur]
        npos, m = pos.size, plant.n_inputs
        eye = np.eye(npos)
        f_a, f_b, f_c, f_d = position_and_rate(settings.derivative_filter_s, dt_s, settings.discretization)
        sampled_q: np.ndarray = np.kron(eye, f_c[0:1])  # (npos, 2 npos): the sampled positions
        sampled_v: np.ndarray = np.kron(eye, f_c[1:2])  # and their sampled rates
        tau_c = _IDEAL_DERIVATIVE_FILTER_S
        return LinearController(
            name=self.name,
            dt_s=dt_s,
            Ac=-eye / tau_c,
            By=to_q / tau_c,
            Bu=np.zeros((npos, m)),
            Cc=k_v / tau_c,
            Dc=-(k_q + k_v / tau_c) @ to_q - k_i @ to_i,
            Ad=np.kron(eye, f_a),  # type: ignore[arg-type]  # np.kron of float64 is float64
            Byd=np.kron(eye, f_b.reshape(2, 1)) @ to_q,
            Bud=np.zeros((2 * npos, m)),
            Cd=-(k_q @ sampled_q + k_v @ sampled_v),
            Dd=-(f_d[0] * k_q + f_d[1] * k_v) @ to_q - k_i @ to_i,
            **operating_point(plant),
            state_kind="internal",
            metadata={
                "law": self.name,
                **settings.as_dict(),
                "state_names": list(plant.state_names),
                "K_continuous": K_c.tolist(),
                "regulator_poles_continuous": _pairs(np.linalg.eigvals(plant.A - plant.B @ K_c)),
                "command_mode": plant.command_mode,
            },
        )


def _measured_state(plant: LinearModel) -> tuple[np.ndarray, np.ndarray]:
    """``(T_q (npos, p), T_i (ncur, p))``: the position and current states from the outputs' deviations,
    for a plant whose states are positions, their rates (``d pos_j/dt = vel_j``) and currents, and
    whose position outputs see the positions only, every one of them (LawDesignError otherwise)."""
    pos, vel, cur = (indices(plant, k) for k in ("position", "velocity", "current"))
    kinds = np.asarray(plant.output_kinds)
    y_pos, y_cur = np.flatnonzero(kinds == "position"), np.flatnonzero(kinds == "current")
    A, C = plant.A, plant.C
    if pos.size + vel.size + cur.size != plant.n_states or pos.size != vel.size:
        counts = ", ".join(f"{sum(k == kind for k in plant.state_kinds)} {kind}"
                           for kind in dict.fromkeys(plant.state_kinds))
        raise LawDesignError("estimator 'difference' needs states that are positions, their rates and currents "
                             f"only, got {counts} (the Kalman form takes any plant)")
    others = np.setdiff1d(np.arange(plant.n_states), vel)
    if not (np.array_equal(A[np.ix_(pos, vel)], np.eye(pos.size)) and not A[np.ix_(pos, others)].any()):
        raise LawDesignError("estimator 'difference' needs each velocity state to be the rate of its position")
    c_q = C[np.ix_(y_pos, pos)]
    if C[np.ix_(y_pos, np.setdiff1d(np.arange(plant.n_states), pos))].any() or (
            np.linalg.matrix_rank(c_q) < pos.size):
        raise LawDesignError(f"estimator 'difference' needs the {y_pos.size} position outputs to see all "
                             f"{pos.size} positions and nothing else (a plant with more modes than sensors "
                             "needs the Kalman form)")
    c_i = C[np.ix_(y_cur, cur)]
    if C[np.ix_(y_cur, np.setdiff1d(np.arange(plant.n_states), cur))].any() or (
            np.linalg.matrix_rank(c_i) < cur.size):
        raise LawDesignError("estimator 'difference' needs every coil current measured")
    to_q = np.zeros((pos.size, C.shape[0]))
    to_q[:, y_pos] = np.linalg.pinv(c_q)
    to_i = np.zeros((cur.size, C.shape[0]))
    to_i[:, y_cur] = np.linalg.pinv(c_i)
    return to_q, to_i


def _pairs(values: np.ndarray) -> list[list[float]]:
    """Complex values as JSON-able ``[re, im]`` pairs."""
    return [[float(v.real), float(v.imag)] for v in values]
