"""LQR state feedback on a steady-state Kalman estimate of the plant state (``lqr``).

Discrete form (what runs): discrete LQR on the ZOH plant with per-sample weights ``Q``, ``R``,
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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from maglev_control.controller import LinearController
from maglev_control.errors import LawDesignError
from maglev_control.laws import optimal
from maglev_control.plant_info import command_to_current_gain, zoh
from maglev_control.registry import ControlLaw, register_law
from maglev_control.settings import LawSettings, setting
from maglev_plant.linear import LinearModel

_DEFAULT_COMMAND_NOISE_A = 0.01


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


@register_law
class LQRLaw(ControlLaw):
    """LQR on a steady-state Kalman estimate (controller state = plant-state estimate)."""

    name = "lqr"
    settings_type = LQRSettings
    description = "discrete LQR with a steady-state Kalman current estimator"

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
            y_ref=plant.y_eq,
            u_ref=plant.u_eq,
            command_min=plant.command_min,
            command_max=plant.command_max,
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


def _pairs(values: np.ndarray) -> list[list[float]]:
    """Complex values as JSON-able ``[re, im]`` pairs."""
    return [[float(v.real), float(v.imag)] for v in values]
