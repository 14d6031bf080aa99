"""The PD law of Inoue et al. eq. (8), ``Ic = I0 + kP x + kD x'``, per gap/coil channel.

Per channel: ``du = kp e_gap + kd d/dt(e_gap) - kc e_current`` with ``e = y - y_ref``. ``kc`` is an
optional coil-current feedback (zero for Inoue's current amplifier).

- Continuous form: the ideal PD the paper analyses, realised with a vanishing derivative filter
  :data:`IDEAL_DERIVATIVE_FILTER_S` = 1e-7 s (moves Inoue's alpha stability limit kD/kP =
  12.8655 ms by 1.5e-7 s, 1.2e-5 relative; 1e-6 s would move it by 1.2e-4).
- Discrete form: see :mod:`maglev_control.laws.pd_discrete` (default ``hold_compensated``).
- Defaults: current mode -> Inoue eq. (10), kP = 1.368 A/mm, kD = 0.0176 A s/mm, kc = 0. (Inoue
  designed them by LQR on eq. 7 with alpha neglected but gives no weights; Q = diag(1 mm^-2, 0),
  R = 1 A^-2 gives kP = 1.3566 A/mm, kD = 0.01781 A s/mm, within 1.2 %: see design_pd_by_lqr.)
  Voltage mode (ball_hata) -> the continuous full-state LQR gain with the ``lqr`` law's default
  weights (:mod:`maglev_control.laws.optimal`), read as a PD on the gap plus current feedback
  (velocity replaced by the gap derivative). A PD on the gap alone cannot do well there: with a
  voltage-driven coil the closed-loop poles of ``M L s^3 + M R s^2 + (Ki kD - Kx L) s + Ki kP - Kx R``
  always sum to ``-R/L`` = -28.9 rad/s, whatever kP, kD; the current feedback frees that sum.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from maglev_control.controller import FloatArray, LinearController
from maglev_control.errors import LawDesignError
from maglev_control.laws import optimal
from maglev_control.laws.pd_discrete import PD_DISCRETIZATIONS, realise
from maglev_control.plant_info import channel_count, command_to_current_gain, indices, operating_point
from maglev_control.registry import ControlLaw, register_law
from maglev_control.settings import LawSettings, setting
from maglev_plant.linear import LinearModel

IDEAL_DERIVATIVE_FILTER_S = 1.0e-7
INOUE_KP_A_PER_M = 1368.0  # Inoue eq. (10): 1.368 A/mm
INOUE_KD_A_S_PER_M = 17.6  # Inoue eq. (10): 0.0176 A s/mm


@dataclass(frozen=True)
class PDSettings(LawSettings):
    """Gains of the PD law (per channel) and how it is sampled."""

    kp: float = setting(
        INOUE_KP_A_PER_M, "gap gain kP: command per metre of gap error (Inoue eq. 8)", unit="{u}/m", min=0.0
    )
    kd: float = setting(
        INOUE_KD_A_S_PER_M, "derivative gain kD: command per m/s of gap rate (Inoue eq. 8)", unit="{u} s/m",
        min=0.0,
    )
    kc: float = setting(0.0, "coil-current feedback gain, subtracted from the command", unit="{u}/A", min=0.0)
    derivative_filter_s: float = setting(
        1.0e-3, "time constant of the sampled derivative's filter pole exp(-dt/tau); 0: no pole", unit="s",
        min=0.0, max=1.0,
    )
    discretization: str = setting(
        "hold_compensated", "sampled form of kp + kd s", choices=tuple(PD_DISCRETIZATIONS)
    )


@dataclass(frozen=True)
class PDGains:
    """Result of :func:`design_pd_by_lqr`: the gains and the poles of the design model (rad/s)."""

    kp: float
    kd: float
    kc: float
    design_poles: np.ndarray
    residualised: bool


def design_pd_by_lqr(
    plant: LinearModel, q_gap: float, q_velocity: float, r: float, q_current: float | None = None
) -> PDGains:
    """PD gains from a continuous LQR, the way Inoue et al. designed kP and kD.

    Parameters
    ----------
    plant
        Single-channel plant with one gap, one velocity and one current state.
    q_gap, q_velocity
        State weights, 1/m^2 and s^2/m^2.
    r
        Command weight, 1/A^2 or 1/V^2.
    q_current
        ``None`` (Inoue's method): the current dynamics are neglected (the coil state is
        residualised, ``i = -A_ee^-1 (A_em x + B_e u)``, which for ball_inoue is ``i = u``: eq. 7
        with alpha neglected), LQR on (gap, velocity), ``kc = 0``. A number (1/A^2): LQR on all
        three states; the current gain becomes ``kc``.

    Returns
    -------
    PDGains
        ``kp = -K_gap``, ``kd = -K_velocity``, ``kc = K_current`` for ``du = -K x``.
    """
    if channel_count(plant) != 1:
        raise LawDesignError("design_pd_by_lqr handles single-channel plants")
    pos, vel, cur = (indices(plant, k) for k in ("position", "velocity", "current"))
    if not (pos.size == vel.size == cur.size == 1 and plant.n_states == 3):
        raise LawDesignError(f"expected states gap, velocity, current; got {plant.state_names}")
    A, B = plant.A, plant.B
    R = np.array([[float(r)]])
    if q_current is None:
        mech = np.concatenate([pos, vel])
        a_ee_inv = np.linalg.inv(A[np.ix_(cur, cur)])
        a_r = A[np.ix_(mech, mech)] - A[np.ix_(mech, cur)] @ a_ee_inv @ A[np.ix_(cur, mech)]
        b_r = B[mech] - A[np.ix_(mech, cur)] @ a_ee_inv @ B[cur]
        K = optimal.continuous_lqr(a_r, b_r, np.diag([q_gap, q_velocity]), R)
        return PDGains(
            kp=float(-K[0, 0]), kd=float(-K[0, 1]), kc=0.0,
            design_poles=np.linalg.eigvals(a_r - b_r @ K), residualised=True,
        )
    Q = optimal.state_weights(plant, q_gap, q_velocity, q_current)
    K = optimal.continuous_lqr(A, B, Q, R)
    return PDGains(
        kp=float(-K[0, pos[0]]), kd=float(-K[0, vel[0]]), kc=float(K[0, cur[0]]),
        design_poles=np.linalg.eigvals(A - B @ K), residualised=False,
    )


@register_law
class PDLaw(ControlLaw):
    """Inoue eq. (8) PD on each gap, optional coil-current feedback."""

    name = "pd"
    settings_type = PDSettings
    description = "PD on the gap (Inoue 2004 eq. 8) with optional coil-current feedback"

    @classmethod
    def default_settings(cls, plant: LinearModel | None = None) -> PDSettings:
        if plant is None or plant.command_mode == "current":
            return PDSettings()
        gains = design_pd_by_lqr(
            plant,
            q_gap=optimal.DEFAULT_Q_GAP,
            q_velocity=optimal.DEFAULT_Q_VELOCITY,
            q_current=optimal.DEFAULT_Q_CURRENT,
            r=optimal.DEFAULT_R_PER_A2 * command_to_current_gain(plant) ** 2,
        )
        return PDSettings(kp=gains.kp, kd=gains.kd, kc=gains.kc)

    def _design(self, plant: LinearModel, dt_s: float, settings: LawSettings) -> LinearController:
        assert isinstance(settings, PDSettings)
        n = channel_count(plant)
        eye = np.eye(n)
        zero = np.zeros((n, n))
        tau_c = IDEAL_DERIVATIVE_FILTER_S
        kp, kd, kc = settings.kp, settings.kd, settings.kc
        coeffs = PD_DISCRETIZATIONS[settings.discretization](kp, kd, settings.derivative_filter_s, dt_s)
        f_a, f_b, f_c, f_d = realise(coeffs)
        Byd: FloatArray = np.hstack([np.kron(eye, f_b.reshape(2, 1)), np.zeros((2 * n, n))])
        return LinearController(
            name=self.name,
            dt_s=dt_s,
            Ac=-eye / tau_c,
            By=np.hstack([eye / tau_c, zero]),
            Bu=zero,
            Cc=-(kd / tau_c) * eye,
            Dc=np.hstack([(kp + kd / tau_c) * eye, -kc * eye]),
            # np.kron of float64 arrays is float64; numpy's stub widens the dtype to floating[Any]
            Ad=np.kron(eye, f_a),  # type: ignore[arg-type]
            Byd=Byd,
            Bud=np.zeros((2 * n, n)),
            Cd=np.kron(eye, f_c.reshape(1, 2)),  # type: ignore[arg-type]  # as Ad
            Dd=np.hstack([f_d * eye, -kc * eye]),
            **operating_point(plant),
            state_kind="internal",
            metadata={
                "law": self.name,
                **settings.as_dict(),
                "continuous_derivative_filter_s": tau_c,
                "discrete_coefficients_b0_b1_b2_p": list(coeffs),
                "command_mode": plant.command_mode,
            },
        )
