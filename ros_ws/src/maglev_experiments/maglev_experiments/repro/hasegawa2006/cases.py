"""Hasegawa et al. (2006) sec. 6.3 on the ``plate_hasegawa`` model: controllers, impulse sizing, transients.

Both controllers are designed on the 0.3 mm plate and run unchanged on the 0.18 mm plate. "Unchanged"
means the same feedback dynamics; the operating point (the bias voltages ``u_ref`` and the gap set
points ``y_ref``) is either the levitated plate's own equilibrium (``"levitated"``: what the toolkit's
file laws do, and what a rig operator does by setting the bias currents of the plate on the rig) or
the 0.3 mm design's (``"design"``: fixed bias voltages, too strong for the 40 % lighter 0.18 mm plate).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from maglev_control.controller import LinearController, recentred
from maglev_experiments.protocols import ImpulseProtocol
from maglev_experiments.simulation.runner import LoopRun, run_loop
from maglev_plant.models import PlantModel, load_model

__all__ = [
    "DESIGN_THICKNESS_M", "LQR_SETTINGS", "TEST_THICKNESS_M", "Bias", "ImpulseSizing", "Transient",
    "centre_gap_m", "plate", "recentre", "size_impulse", "transient",
]

DESIGN_THICKNESS_M = 0.3e-3  # sec. 6.1: the design plate
TEST_THICKNESS_M = 0.18e-3  # sec. 6.1: the test plate, same controllers
#: sec. 6.2 eq. (18): Q_opt = I, R_opt = I on the state [xi, xi', i] and the 5 pair voltages; eq. (19): the
#: state fed back is read from the measurements (xi = Phi_s^-1 gaps, eq. 8; its rate differenced; the currents)
LQR_SETTINGS: dict[str, object] = {"q_gap": 1.0, "q_velocity": 1.0, "q_current": 1.0, "r": 1.0,
                                   "estimator": "difference"}
Bias = Literal["levitated", "design"]


def plate(thickness_m: float, rest_gap_m: float | None = None) -> PlantModel:
    """The shipped ``hasegawa2006`` plate with thickness ``thickness_m`` (m), and its supports (the
    catcher, ``drop_gap_m``) at ``rest_gap_m`` (m; None: the shipped catcher)."""
    overrides = {"thickness_m": thickness_m} | ({} if rest_gap_m is None else {"drop_gap_m": rest_gap_m})
    return load_model("plate_hasegawa", overrides=overrides)


def recentre(controller: LinearController, model: PlantModel, bias: Bias = "levitated") -> LinearController:
    """``controller`` at ``model``'s equilibrium (``bias="levitated"``, see
    :func:`maglev_control.controller.recentred`) or unchanged (``"design"``)."""
    if bias == "design":
        return controller
    if bias != "levitated":
        raise ValueError(f"bias: must be 'levitated' or 'design', not {bias!r}")
    return recentred(controller, model.linearize())


def centre_gap_m(model: PlantModel, states: np.ndarray) -> np.ndarray:
    """Gap at the plate centre (x = y = 0), m, for states (N, n) of ``plate_hasegawa``; shape (N,)."""
    phi = model.params.modes().values([0.0], [0.0])[0]  # (n_modes,), 1/sqrt(kg)
    return states[:, : phi.shape[0]] @ phi


@dataclass(frozen=True)
class Transient:
    """One deterministic impulse response: ``time_s`` (N+1,), ``centre_gap_m`` (N+1,), ``gap_m`` (N+1, 5)
    (true sensor gaps), the events, and the settling into ``5 mm +- band_m`` of every gap (None: never).
    ``lift_off_samples``: samples of a lift-off (before the impulse), in which a DROP is no fault."""

    time_s: np.ndarray
    centre_gap_m: np.ndarray
    gap_m: np.ndarray
    events: list[tuple[int, str]]
    settling_time_s: float | None
    peak_centre_m: float
    final_gap_m: np.ndarray
    lift_off_samples: int = 0

    @property
    def faulted(self) -> bool:
        return any(kind == "CONTACT" or (kind == "DROP" and k >= self.lift_off_samples) for k, kind in self.events)


def _impulse(impulse_v_s: float, pulse_s: float, at_s: float, duration_s: float) -> ImpulseProtocol:
    return ImpulseProtocol(impulse=impulse_v_s, pulse_s=pulse_s, at_s=at_s, duration_s=duration_s,
                           target="actuators")


def transient(model: PlantModel, controller: LinearController, *, impulse_v_s: float, pulse_s: float,
              at_s: float, duration_s: float, rate_hz: float, band_m: float, setpoint_m: float = 5e-3,
              hold_s: float = 0.2, start: str = "setpoint") -> Transient:
    """Impulse ``impulse_v_s`` (V s on every pair voltage over ``pulse_s``) at ``at_s`` on the closed loop,
    which starts levitated (``start="setpoint"``) or lifts the plate off its supports first (``"rest"``).

    Settling: the first sample after ``at_s`` from which every true sensor gap stays inside
    ``setpoint_m +- band_m`` to the end, if that lasts at least ``hold_s``; a contact, or a drop after
    the lift-off, never settles (as in the trials).
    """
    run: LoopRun = run_loop(model, controller, rate_hz=rate_hz, duration_s=duration_s,
                            protocol=_impulse(impulse_v_s, pulse_s, at_s, duration_s), start=start)
    gaps = np.array([model.gaps_m(x) for x in run.state])
    centre = centre_gap_m(model, run.state)
    after = run.time_s >= at_s - 0.5 / rate_hz
    dev = np.abs(gaps - setpoint_m).max(axis=1)
    outside = np.flatnonzero(after & (dev > band_m))
    first = int(np.argmax(after)) if outside.size == 0 else int(outside[-1]) + 1
    lift_off = int(np.argmax(after)) if start == "rest" else 0
    out = Transient(run.time_s, centre, gaps, run.events, None, float(np.abs(centre[after] - setpoint_m).max()),
                    gaps[-1].copy(), lift_off)
    settled = not out.faulted and first < run.time_s.size and run.time_s[-1] - run.time_s[first] >= hold_s
    return replace(out, settling_time_s=float(run.time_s[first] - at_s) if settled else None)


@dataclass(frozen=True)
class ImpulseSizing:
    """Result of :func:`size_impulse`: the impulse (V s, signed) and the centre peak deviation it gives (m)."""

    success: bool
    message: str
    impulse_v_s: float
    peak_m: float
    iterations: int


def size_impulse(model: PlantModel, controller: LinearController, *, target_m: float = 1e-3,
                 pulse_s: float = 0.005, at_s: float = 1.0, window_s: float = 1.0, rate_hz: float = 1000.0,
                 sign: float = -1.0, rel_tol: float = 0.005, max_iter: int = 40) -> ImpulseSizing:
    """Bisection on the impulse size so the plate-centre peak deviation after ``at_s`` is ``target_m``.

    Sec. 6.3: the impulse on all control inputs was sized for a 1 mm half amplitude of the plate.
    ``sign`` -1 lowers every pair voltage (the plate first falls away from the magnets). Each step runs
    ``at_s + window_s`` of the loop; a run with a contact or drop counts as too large.
    """
    if not (np.isfinite(target_m) and target_m > 0):
        raise ValueError(f"target_m: must be positive, not {target_m!r}")
    if sign not in (-1.0, 1.0):
        raise ValueError(f"sign: must be -1 or +1, not {sign!r}")
    if not 0 < rel_tol < 1:
        raise ValueError(f"rel_tol: must lie in (0, 1), not {rel_tol!r}")
    duration_s = at_s + window_s

    def peak(size: float) -> float:
        t = transient(model, controller, impulse_v_s=sign * size, pulse_s=pulse_s, at_s=at_s,
                      duration_s=duration_s, rate_hz=rate_hz, band_m=np.inf, hold_s=1.0 / rate_hz)
        return np.inf if t.faulted else t.peak_centre_m

    lo, hi, p_hi, it = 0.0, 0.01, 0.0, 0
    while (p_hi := peak(hi)) < target_m:
        lo, hi, it = hi, 2.0 * hi, it + 1
        if it > 20:
            return ImpulseSizing(False, f"no impulse up to {hi:.3g} V s reaches {target_m} m", sign * hi, p_hi, it)
    for step in range(1, max_iter + 1):
        mid = 0.5 * (lo + hi)
        p_mid = peak(mid)
        if abs(p_mid - target_m) <= rel_tol * target_m:
            return ImpulseSizing(True, f"converged in {it + step + 1} runs", sign * mid, p_mid, it + step + 1)
        lo, hi = (mid, hi) if p_mid < target_m else (lo, mid)
    mid = 0.5 * (lo + hi)
    return ImpulseSizing(False, f"no convergence in {max_iter} bisection steps", sign * mid, peak(mid),
                         it + max_iter + 1)
