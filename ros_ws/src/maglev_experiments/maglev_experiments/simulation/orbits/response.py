"""Response curves: every branch of T-, 2T-, 4T-, ... periodic orbits over a frequency range, with
stability and located bifurcations, by continuation from the small-amplitude end and branch
switching at each period doubling (up to ``max_period``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from maglev_experiments.simulation.orbits.bifurcations import (
    Bifurcation,
    locate,
    shift_distance,
    switch_period_doubling,
)
from maglev_experiments.simulation.orbits.continuation import (
    Branch,
    BranchPoint,
    PointCallback,
    continue_branch,
    start_point,
)
from maglev_experiments.simulation.orbits.errors import OptionError, UnsupportedOperationError
from maglev_experiments.simulation.orbits.floquet import as_pairs
from maglev_experiments.simulation.orbits.options import ContinuationOptions, ShootingOptions
from maglev_experiments.simulation.orbits.shooting import ShootingProblem
from maglev_experiments.simulation.orbits.system import FREQUENCY, ForcedSystem

HOMOTOPY_START = 0.05  # fraction of f0 where the f0-homotopy to a first orbit starts
SETTLE_PERIODS = 100  # integration before a second Newton attempt when the first orbit is not found
COLLAPSE_FRACTION = 0.5  # a doubled branch whose T-shift distance falls below this x its start has rejoined


@dataclass(frozen=True)
class ResponseCurve:
    """Branches (period k, points) and bifurcations of a forced system over ``freq_range_hz``."""

    branches: tuple[Branch, ...]
    bifurcations: tuple[Bifurcation, ...]
    freq_range_hz: tuple[float, float]
    f0_n: float
    success: bool
    message: str

    def to_dict(self) -> dict[str, Any]:
        """The CLI's JSON form (amplitudes in m, frequencies in Hz, multipliers as [re, im])."""
        return {
            "f0_n": self.f0_n,
            "freq_range_hz": list(self.freq_range_hz),
            "success": self.success,
            "message": self.message,
            "branches": [
                {
                    "period": b.period,
                    "success": b.success,
                    "message": b.message,
                    "points": [
                        {
                            "freq_hz": p.lam,
                            "amplitude_m": p.amplitude_m,
                            "stable": p.stable,
                            "multipliers": as_pairs(p.multipliers),
                        }
                        for p in b.points
                    ],
                }
                for b in self.branches
            ],
            "bifurcations": [
                {
                    "kind": f.kind,
                    "freq_hz": f.freq_hz,
                    "amplitude_m": f.amplitude_m,
                    "period": f.period,
                    "multiplier": [f.multiplier.real, f.multiplier.imag],
                    "located": f.located,
                }
                for f in self.bifurcations
            ],
        }


def response_curve(
    system: ForcedSystem,
    freq_from_hz: float,
    freq_to_hz: float,
    *,
    max_period: int = 4,
    shooting: ShootingOptions | None = None,
    continuation: ContinuationOptions | None = None,
    callback: PointCallback | None = None,
) -> ResponseCurve:
    """Compute all branches of periodic orbits between two forcing frequencies.

    Parameters
    ----------
    system : ForcedSystem
    freq_from_hz, freq_to_hz : float
        Frequency range (Hz); the T-branch starts at the higher end (small response) and is continued
        toward the lower one through folds and unstable parts.
    max_period : int
        Highest orbit period (in forcing periods) followed by branch switching: 1 gives the T-branch only,
        4 the T-, 2T- and 4T-branches. Period doublings of the highest branches are still located.
    shooting, continuation : options
    callback : callable, optional
        ``callback(period, point)`` after every continuation point of every branch (progress).

    Raises
    ------
    UnsupportedOperationError
        For a sampled-data loop (see :mod:`.sampled`).

    Returns
    -------
    ResponseCurve
        ``success`` False (with ``message``) if the first orbit cannot be found or a branch stops early.
    """
    if system.sample_period_s > 0.0:
        raise UnsupportedOperationError(
            "frequency continuation of a sampled-data loop: its forced orbits exist where T is a whole "
            "number of samples, so the shooting map jumps where round(T / dt) changes; use solve_orbit at "
            "1 / (N dt), continue_in_parameter at a fixed frequency, or the brute-force diagram"
        )
    lo, hi = sorted((float(freq_from_hz), float(freq_to_hz)))
    if not lo > 0.0 or lo == hi:
        raise OptionError("freq_hz", f"need 0 < FROM != TO, got {freq_from_hz}:{freq_to_hz}")
    if int(max_period) != max_period or max_period < 1:
        raise OptionError("max_period", f"must be an integer >= 1, not {max_period}")
    shooting = shooting or ShootingOptions()
    continuation = continuation or ContinuationOptions()
    problem = ShootingProblem(system, 1, FREQUENCY, options=shooting)
    branches: list[Branch] = []
    failures: list[str] = []
    for freq, direction in ((hi, -1.0), (lo, 1.0)):  # from both ends: the small-response orbit there
        first, msg = start_point(problem, problem.mesh_from(system.z_eq, freq), freq, continuation, direction)
        for fallback in (homotopy, settle):  # Newton from the equilibrium failed
            if first is not None:
                break
            z = fallback(system, freq)
            if z is not None:
                first, msg = start_point(problem, problem.mesh_from(z, freq), freq, continuation, direction)
        if first is None:
            failures.append(f"no T-periodic orbit found at {freq} Hz: {msg}")
            continue
        if not any(_on_branch(problem, first, b) for b in branches):
            branches.append(continue_branch(problem, first, continuation, (lo, hi), locate=locate,
                                            callback=callback))
    if not branches:
        return ResponseCurve((), (), (lo, hi), system.f0_n, False, "; ".join(failures))
    pending = [(br, b) for br in branches for b in br.bifurcations if b.kind == "period_doubling"]
    while pending:
        parent, bif = pending.pop(0)
        if 2 * parent.period > max_period:
            continue
        child = _doubled_branch(parent.problem, bif, continuation, (lo, hi), callback)
        branches.append(child)
        end = child.points[-1].lam
        if child.message.startswith("rejoined"):  # the other end of a period-doubling bubble
            pending = [(p, b) for p, b in pending if not (p is parent and abs(b.value - end) < 1e-4)]
        pending += [(child, b) for b in child.bifurcations if b.kind == "period_doubling"]
    bifs = tuple(b for br in branches for b in br.bifurcations)
    ok = all(b.success for b in branches)
    message = "; ".join([f"{b.period}T: {b.message}" for b in branches] + failures)
    return ResponseCurve(tuple(branches), bifs, (lo, hi), system.f0_n, ok, message)


def homotopy(system: ForcedSystem, freq_hz: float) -> np.ndarray | None:
    """Phase-0 state of the T-orbit at ``freq_hz``, reached by continuation in ``f0_n`` from a small force."""
    from maglev_experiments.simulation.orbits.parameter import continue_in_parameter

    if system.f0_n == 0.0:
        return None
    small = system.with_value("f0_n", system.f0_n * HOMOTOPY_START)
    branch = continue_in_parameter(
        small,
        "f0_n",
        freq_hz,
        system.f0_n,
        continuation=ContinuationOptions(param_scale=system.f0_n / 4.0, detect=False),
    )
    if not branch.points or abs(branch.points[-1].lam - system.f0_n) > 1e-9 * system.f0_n:
        return None
    return branch.points[-1].u.reshape(branch.problem.m, -1)[0]


def settle(system: ForcedSystem, freq_hz: float, periods: int = SETTLE_PERIODS) -> np.ndarray | None:
    """State at forcing phase 0 after ``periods`` periods from the equilibrium (None if it diverged)."""
    steps = system.steps_per_period_at(freq_hz)
    z, _, _ = system.kernels.flow(
        system.z_eq.copy(),
        0.0,
        float(periods),
        steps * periods,
        1.0 / freq_hz,
        system.f0_n,
        system.params,
        system.obs_index,
    )
    return z if np.all(np.isfinite(z)) else None


def _on_branch(problem: ShootingProblem, point: BranchPoint, branch: Branch, tol: float = 1e-6) -> bool:
    """True when ``point`` is (to ``tol`` in state-scale units) one of the end points of ``branch``."""
    for end in (branch.points[0], branch.points[-1]):
        if abs(end.lam - point.lam) < 1e-9 * max(1.0, abs(point.lam)):
            d = np.max(np.abs(end.u - point.u) / problem.scale)
            if d < tol:
                return True
    return False


def _doubled_branch(
    problem: ShootingProblem, bif: Bifurcation, options: ContinuationOptions, bounds: tuple[float, float],
    callback: PointCallback | None = None,
) -> Branch:
    new, start = switch_period_doubling(problem, bif, options)
    d_start: list[float] = []

    def rejoined(point: BranchPoint) -> str | None:
        d = shift_distance(new, point)
        d_start.append(d)
        if len(d_start) > 3 and d < COLLAPSE_FRACTION * max(d_start[:3]):
            return f"rejoined the {problem.period}T branch at {point.lam:.9g} Hz"
        return None

    first_step = ContinuationOptions(**{**options.__dict__, "ds": min(options.ds, 0.2 * options.ds_max)})
    return continue_branch(new, start, first_step, bounds, stop=rejoined, locate=locate, detect_from=1,
                           callback=callback)
