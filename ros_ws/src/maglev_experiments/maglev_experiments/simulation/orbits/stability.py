"""Linear stability of the unforced equilibrium and its boundary in one parameter.

``growth_rate`` is the largest ``log |mu| / tau`` of the equilibrium's map over ``tau`` (one sample
for a sampled-data loop, :data:`PROBE_S` for a continuous one): the largest real part of the
closed-loop poles (1/s), negative when stable. :func:`stability_limit` scans a parameter interval
and refines each sign change with Brent's method.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from maglev_experiments.simulation.orbits.errors import OptionError
from maglev_experiments.simulation.orbits.system import ForcedSystem

FloatArray = NDArray[np.float64]
PROBE_S = 1e-3  # time over which a continuous loop's equilibrium map is linearised
PROBE_STEPS = 64
LOG_FLOOR = -1e6  # growth rate reported for a mode that the map annihilates (|mu| = 0)


def equilibrium(system: ForcedSystem, max_iter: int = 20) -> tuple[FloatArray, FloatArray, bool]:
    """Unforced equilibrium near ``system.z_eq`` (fixed point of the map over the probe time) and the
    map's Jacobian there: ``(z (n,), Phi (n, n), converged)``."""
    tau, steps = (system.sample_period_s, 1) if system.sample_period_s > 0 else (PROBE_S, PROBE_STEPS)
    k = system.kernels
    z = system.z_eq.copy()
    ok = False
    for _ in range(max_iter):
        z1, phi, _, _, _, _ = k.flow_var(z, 0.0, 1.0, steps, tau, 0.0, system.params, system.obs_index)
        r = z1 - z
        if not np.all(np.isfinite(r)):
            break
        if np.max(np.abs(r) / system.state_scale) < 1e-12:
            ok = True
            break
        try:
            z = z - np.linalg.solve(phi - np.eye(z.size), r)
        except np.linalg.LinAlgError:
            break
    return z, phi, ok


def growth_rate(system: ForcedSystem) -> float:
    """Largest real part (1/s) of the equilibrium's closed-loop poles (via the probe map's multipliers)."""
    tau = system.sample_period_s if system.sample_period_s > 0 else PROBE_S
    _, phi, _ = equilibrium(system)
    mods = np.abs(np.linalg.eigvals(phi))
    return float(max(np.log(mods.max()) / tau, LOG_FLOOR)) if mods.max() > 0 else LOG_FLOOR


@dataclass(frozen=True)
class StabilityLimit:
    """Parameter values where the equilibrium changes stability (``limits``) and the scan behind them."""

    success: bool
    message: str
    parameter: str
    limits: tuple[float, ...]
    values: FloatArray
    growth_rates: FloatArray

    def to_dict(self) -> dict[str, object]:
        return {
            "success": self.success,
            "message": self.message,
            "parameter": self.parameter,
            "limits": list(self.limits),
            "values": self.values.tolist(),
            "growth_rates_1_s": self.growth_rates.tolist(),
        }


def stability_limit(
    system: ForcedSystem, parameter: str, lo: float, hi: float, n_scan: int = 41, xtol: float = 1e-12
) -> StabilityLimit:
    """Where the unforced equilibrium loses (or gains) stability as ``parameter`` goes from ``lo`` to ``hi``.

    Parameters
    ----------
    system : ForcedSystem
    parameter : str
        A name of ``system.parameter_names`` other than ``f0_n`` (the equilibrium does not feel the force).
    lo, hi : float
        Scan interval (parameter units).
    n_scan : int
        Scan points; each sign change of the growth rate is refined by Brent's method to ``xtol``.
    """
    if parameter == "f0_n":
        raise OptionError("parameter", "the forcing amplitude does not change the equilibrium's stability")
    system.value(parameter)
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise OptionError("lo", f"need finite lo < hi, got {lo}, {hi}")
    if n_scan < 2:
        raise OptionError("n_scan", f"must be >= 2, not {n_scan}")
    from scipy.optimize import brentq  # here: scipy.optimize costs 0.25 s of every orbits command's start

    values = np.linspace(lo, hi, n_scan)

    def rate(v: float) -> float:
        return growth_rate(system.with_value(parameter, float(v)))

    rates = np.array([rate(v) for v in values])
    limits = []
    for i in np.flatnonzero(np.sign(rates[:-1]) * np.sign(rates[1:]) < 0):
        limits.append(float(brentq(rate, values[i], values[i + 1], xtol=xtol)))
    msg = (
        f"{len(limits)} stability boundary(ies) in [{lo}, {hi}]"
        if limits
        else f"no stability change in [{lo}, {hi}] (growth rate {rates.min():.4g} .. {rates.max():.4g} 1/s)"
    )
    return StabilityLimit(bool(limits), msg, parameter, tuple(limits), values, rates)
