"""Hasegawa et al. (2006) section 6.2: the LQR the paper compares with the mu design.

The paper tuned its LQR "by trial and error" to match the mu design; we tune it to match the mu
loop's noise response: :func:`noise_std_m` is the steady-state gap std of a sampled linear loop,
:func:`tune_lqr_to_match_std` scales the LQR's weights until the two agree.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, TypedDict

import numpy as np

from maglev_control.robust.errors import OptionError
from maglev_experiments.repro.hasegawa2006.problem import N_PAIRS


class _NoiseStd(TypedDict):
    """The noise keywords of :func:`noise_std_m`: std per sample, m, A and N."""

    gap_noise_m: float
    current_noise_a: float
    force_noise_n: float


def noise_std_m(plant: Any, controller: Any, *, gap_noise_m: float, current_noise_a: float,
                force_noise_n: float = 0.0, output: int = N_PAIRS - 1) -> float:
    """Steady-state std (m) of the true gap ``output`` (default 4: the plate centre, pair No. 5)
    of the sampled linear loop ``plant`` (LinearModel) + ``controller`` (LinearController) under
    white sensor noise (std per sample, m on the gaps, A on the currents) and a white external
    force ``force_noise_n`` (N, held per sample, through ``plant.E``); inf if unstable."""
    from scipy.linalg import solve_discrete_lyapunov

    from maglev_control.plant_info import zoh

    phi, gam, gam_e = zoh(plant, controller.dt_s)
    ad, byd, bud, cd, dd = controller.Ad, controller.Byd, controller.Bud, controller.Cd, controller.Dd
    c = plant.C
    acl = np.block([[phi + gam @ dd @ c, gam @ cd], [(byd + bud @ dd) @ c, ad + bud @ cd]])
    bn = np.vstack([gam @ dd, byd + bud @ dd])
    if np.max(np.abs(np.linalg.eigvals(acl))) >= 1:
        return float("inf")
    var = [current_noise_a**2 if kind == "current" else gap_noise_m**2 for kind in plant.output_kinds]
    bf = np.vstack([gam_e, np.zeros((ad.shape[0], gam_e.shape[1]))])
    sigma = solve_discrete_lyapunov(acl, bn @ np.diag(var) @ bn.T + force_noise_n**2 * bf @ bf.T)
    row = np.concatenate([c[output], np.zeros(ad.shape[0])])
    return float(np.sqrt(max(row @ sigma @ row, 0.0)))


@dataclass(frozen=True)
class LqrTuning:
    """Outcome of ``tune_lqr_to_match_std``: the tuned LQR setting ``knob`` = ``value`` and both stds (m)."""

    success: bool
    message: str
    knob: str
    value: float
    std_lqr_m: float
    std_target_m: float
    iterations: int


def tune_lqr_to_match_std(
    plant: Any,
    target: Any,
    *,
    knob: str = "r",
    bounds: tuple[float, float] = (1e-12, 1e3),
    scan: int = 9,
    rate_hz: float = 1000.0,
    base_settings: dict[str, object] | None = None,
    gap_noise_m: float = 1e-6,
    current_noise_a: float = 1e-4,
    force_noise_n: float = 0.0,
    rel_tol: float = 1e-3,
    max_iter: int = 60,
) -> LqrTuning:
    """Sec. 6.2: tune one numeric ``lqr`` setting (``knob``: ``"r"``, the command weight, or an
    estimator setting such as ``"force_noise_n"``) so the plate-centre std of the LQR loop equals
    that of ``target`` (a LinearController, e.g. the mu file law) on ``plant`` (the 0.3 mm
    LinearModel) under the same sensor noise (``gap_noise_m``, ``current_noise_a``, ``force_noise_n``).

    The std need not be monotonic in the knob, so ``scan`` log-spaced values over ``bounds`` look
    for the first sign change, which is then bisected in ``log``; a design the law refuses counts
    as no value. ``Q = I`` and ``R = I`` unless ``base_settings`` or the knob say otherwise.
    """
    from maglev_control.errors import MaglevControlError
    from maglev_control.registry import get_law

    if not (0 < bounds[0] < bounds[1]):
        raise OptionError("bounds", f"need 0 < lo < hi, got {bounds}")
    if not 0 < rel_tol < 1:
        raise OptionError("rel_tol", f"must be in (0, 1), got {rel_tol}")
    if scan < 2:
        raise OptionError("scan", f"must be >= 2, got {scan}")
    law = get_law("lqr")
    base = {"q_gap": 1.0, "q_velocity": 1.0, "q_current": 1.0, "r": 1.0, **(base_settings or {})}
    if knob not in base and knob not in law.default_settings(plant).as_dict():
        raise OptionError("knob", f"{knob!r} is no setting of the lqr law")
    noise: _NoiseStd = {"gap_noise_m": gap_noise_m, "current_noise_a": current_noise_a, "force_noise_n": force_noise_n}
    want = noise_std_m(plant, target, **noise)

    def miss(log_value: float) -> float:
        try:
            ctrl = law.design(plant, 1.0 / rate_hz, law.make_settings(plant, {**base, knob: float(np.exp(log_value))}))
        except MaglevControlError:
            return float("nan")
        return noise_std_m(plant, ctrl, **noise) - want

    grid = np.linspace(np.log(bounds[0]), np.log(bounds[1]), scan)
    values = [miss(g) for g in grid]
    bracket = next(((grid[i], grid[i + 1], values[i]) for i in range(scan - 1)
                    if np.isfinite(values[i]) and np.isfinite(values[i + 1])
                    and np.sign(values[i]) != np.sign(values[i + 1])), None)
    if bracket is None:
        finite = [i for i in range(scan) if np.isfinite(values[i])]
        best = min(finite, key=lambda i: abs(values[i])) if finite else 0
        value = float(np.exp(grid[best]))
        return LqrTuning(False, f"std - target keeps one sign over {knob} in {bounds} ({scan} values)", knob, value,
                         values[best] + want if finite else float("nan"), want, scan)
    lo, hi, f_lo = bracket
    for it in range(1, max_iter + 1):
        mid = 0.5 * (lo + hi)
        f_mid = miss(mid)
        if abs(f_mid) <= rel_tol * want or hi - lo < 1e-9:
            return LqrTuning(True, f"converged in {scan + it} designs", knob, float(np.exp(mid)), f_mid + want,
                             want, scan + it)
        if np.sign(f_mid) == np.sign(f_lo):
            lo, f_lo = mid, f_mid
        else:
            hi = mid
    value = float(np.exp(0.5 * (lo + hi)))
    return LqrTuning(False, f"no convergence in {max_iter} bisection steps", knob, value,
                     miss(0.5 * (lo + hi)) + want, want, scan + max_iter)
