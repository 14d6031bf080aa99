"""Analytic forced systems used as closed-form references (linear oscillator, Duffing)."""

from __future__ import annotations

import numba as nb
import numpy as np

from maglev_experiments.simulation.orbits.system import ForcedSystem


@nb.njit(cache=True)
def duffing_field(t, z, force, p):
    """x'' + 2 zeta w0 x' + w0^2 x + k3 x^3 = force; p = [w0_rad_s, zeta, k3]."""
    out = np.empty(2)
    out[0] = z[1]
    out[1] = force - 2.0 * p[1] * p[0] * z[1] - p[0] ** 2 * z[0] - p[2] * z[0] ** 3
    return out


@nb.njit(cache=True)
def duffing_jac(t, z, force, p):
    jz = np.zeros((2, 2))
    jz[0, 1] = 1.0
    jz[1, 0] = -(p[0] ** 2) - 3.0 * p[2] * z[0] ** 2
    jz[1, 1] = -2.0 * p[1] * p[0]
    e = np.array([0.0, 1.0])
    return jz, e


def duffing(
    w0_rad_s: float = 2 * np.pi,
    zeta: float = 0.02,
    k3: float = 0.0,
    f0_n: float = 1.0,
    steps_per_period: int = 256,
) -> ForcedSystem:
    """Unit-mass Duffing oscillator (k3 = 0: the linear forced oscillator); zeta and k3 continuable."""
    base = np.array([w0_rad_s, zeta, k3])

    def setter(index: int):
        def set_(value: float) -> np.ndarray:
            p = base.copy()
            p[index] = value
            return p

        return set_

    scale = f0_n / w0_rad_s**2
    return ForcedSystem.continuous(
        "duffing",
        duffing_field,
        duffing_jac,
        base,
        state_names=("x_m", "v_m_s"),
        z_eq=np.zeros(2),
        obs_index=0,
        obs_ref=0.0,
        state_scale=np.array([scale, scale * w0_rad_s]),
        f0_n=f0_n,
        steps_per_period=steps_per_period,
        param_setters={"zeta": setter(1), "k3": setter(2)},
        param_values={"zeta": zeta, "k3": k3},
    )


def linear_response(w0_rad_s: float, zeta: float, f0_n: float, freq_hz: float) -> complex:
    """Complex amplitude X of x = Re(X exp(i w t)) for the unit-mass linear oscillator."""
    w = 2 * np.pi * freq_hz
    return f0_n / (w0_rad_s**2 - w**2 + 2j * zeta * w0_rad_s * w)


@nb.njit(cache=True)
def vdp_field(t, z, force, p):
    """Forced van der Pol x'' - mu (1 - x^2) x' + w0^2 x = force; p = [mu, w0_rad_s]."""
    out = np.empty(2)
    out[0] = z[1]
    out[1] = force + p[0] * (1.0 - z[0] ** 2) * z[1] - p[1] ** 2 * z[0]
    return out


@nb.njit(cache=True)
def vdp_jac(t, z, force, p):
    jz = np.zeros((2, 2))
    jz[0, 1] = 1.0
    jz[1, 0] = -2.0 * p[0] * z[0] * z[1] - p[1] ** 2
    jz[1, 1] = p[0] * (1.0 - z[0] ** 2)
    return jz, np.array([0.0, 1.0])


def van_der_pol(mu: float = -0.2, f0_n: float = 0.05) -> ForcedSystem:
    """Forced van der Pol oscillator (w0 = 2 pi); ``mu`` continuable: a Neimark-Sacker point near mu = 0."""
    base = np.array([mu, 2 * np.pi])

    def set_mu(value: float) -> np.ndarray:
        return np.array([value, 2 * np.pi])

    return ForcedSystem.continuous(
        "vdp",
        vdp_field,
        vdp_jac,
        base,
        state_names=("x_m", "v_m_s"),
        z_eq=np.zeros(2),
        obs_index=0,
        obs_ref=0.0,
        state_scale=np.array([0.01, 0.06]),
        f0_n=f0_n,
        steps_per_period=128,
        param_setters={"mu": set_mu},
        param_values={"mu": mu},
    )
