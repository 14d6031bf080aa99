"""Pseudo-arclength continuation of shooting solutions, through folds and along unstable branches.

Unknowns are scaled, ``y = (u / (scale sqrt(m)), lam / param_scale)``, so that the arclength counts
state changes in units of the system's ``state_scale`` (averaged over the m segments) and parameter
changes in units of ``param_scale``. Predictor: the unit tangent; corrector: Newton on the shooting
residual plus the constraint ``t . (y - y_pred) = 0``. Bifurcations are detected by a change of the
number of unstable Floquet multipliers between consecutive points and located by :mod:`.bifurcations`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from maglev_experiments.simulation.orbits.floquet import ComplexArray, is_stable, monodromy, multipliers, n_unstable
from maglev_experiments.simulation.orbits.options import ContinuationOptions
from maglev_experiments.simulation.orbits.shooting import Evaluation, ShootingProblem

FloatArray = NDArray[np.float64]
STEP_TOL = 1e-9  # a corrector update this small (scaled units) ends the iteration at the last evaluation
GOOD_ITER, BAD_ITER = 4, 6  # corrector iterations below which the step grows / above which it shrinks
MAX_CORRECTION = 0.3  # a corrector landing farther than this x ds from the predictor may have jumped to a
# neighbouring branch: the step is retried shorter


@dataclass(frozen=True)
class BranchPoint:
    """One solution on a branch: parameter ``lam``, unknowns ``u`` (m n,), unit tangent (scaled, m n + 1)."""

    lam: float
    u: FloatArray
    tangent: FloatArray
    monodromy: FloatArray
    multipliers: ComplexArray
    amplitude_m: float
    peaks_m: FloatArray

    @property
    def stable(self) -> bool:
        return is_stable(self.multipliers)


@dataclass(frozen=True)
class Scaling:
    """Maps ``(u, lam)`` to the scaled unknowns ``y`` of the continuation and back."""

    wu: FloatArray
    wl: float

    @classmethod
    def of(cls, problem: ShootingProblem, options: ContinuationOptions) -> Scaling:
        return cls(1.0 / (problem.scale * np.sqrt(problem.m)), 1.0 / options.param_scale)

    def y(self, u: FloatArray, lam: float) -> FloatArray:
        return np.append(u * self.wu, lam * self.wl)

    def split(self, y: FloatArray) -> tuple[FloatArray, float]:
        return y[:-1] / self.wu, float(y[-1] / self.wl)

    def jacobian(self, ev: Evaluation) -> FloatArray:
        """``[d r / d y]`` (m n, m n + 1) in scaled unknowns."""
        assert ev.ju is not None and ev.jl is not None
        return np.hstack([ev.ju / self.wu[None, :], (ev.jl / self.wl)[:, None]])


def tangent(jy: FloatArray, previous: FloatArray | None, direction: float = 1.0) -> FloatArray:
    """Unit tangent of ``r(y) = 0`` from its Jacobian ``jy`` (N, N + 1), oriented along ``previous``
    (or, without one, so that its parameter component has the sign of ``direction``)."""
    if previous is None:
        _, _, vt = np.linalg.svd(jy)
        t = vt[-1]
        return t if np.sign(t[-1]) == np.sign(direction) or t[-1] == 0.0 else -t
    rhs = np.zeros(jy.shape[0] + 1)
    rhs[-1] = 1.0
    try:
        t = np.linalg.solve(np.vstack([jy, previous]), rhs)
    except np.linalg.LinAlgError:
        _, _, vt = np.linalg.svd(jy)
        t = vt[-1]
    t = t / np.linalg.norm(t)
    return t if t @ previous >= 0.0 else -t


def corrector(
    problem: ShootingProblem, scaling: Scaling, y_pred: FloatArray, t: FloatArray, max_iter: int
) -> tuple[FloatArray, Evaluation | None, bool, int]:
    """Newton on ``[r(y); t . (y - y_pred)] = 0`` from ``y_pred``; returns the last iterate, its evaluation,
    whether it converged and the iteration count."""
    y = y_pred.copy()
    tol = problem.options.tol
    previous = np.inf
    ev = None
    for it in range(max_iter + 1):
        u, lam = scaling.split(y)
        if not problem.admissible(lam):
            return y, ev, False, it
        ev = problem.evaluate(u, lam)
        constraint = float(t @ (y - y_pred))
        if not np.all(np.isfinite(ev.residual)):
            return y, ev, False, it
        norm = problem.residual_norm(ev.residual)
        if abs(constraint) < tol and (norm < tol or (it > 0 and problem.converged(norm, previous))):
            return y, ev, True, it
        previous = norm
        if it == max_iter:
            break
        lhs = np.vstack([scaling.jacobian(ev), t])
        try:
            dy = np.linalg.solve(lhs, -np.append(ev.residual, constraint))
        except np.linalg.LinAlgError:
            return y, ev, False, it
        if norm < problem.options.noise_tol and np.max(np.abs(dy)) < STEP_TOL:
            return y, ev, True, it + 1  # quadratic convergence: the update is below the floor
        y = y + dy
    return y, ev, False, max_iter


def make_point(
    problem: ShootingProblem, scaling: Scaling, y: FloatArray, ev: Evaluation, t: FloatArray
) -> BranchPoint:
    """A :class:`BranchPoint` from a converged ``y`` and its evaluation."""
    assert ev.phis is not None
    u, lam = scaling.split(y)
    mono = monodromy(ev.phis)
    peaks = ev.peaks.reshape(problem.period, -1).max(axis=1)
    return BranchPoint(lam, u, t, mono, multipliers(mono), float(peaks.max()), peaks)


@dataclass(frozen=True)
class Branch:
    """A continued branch of k-periodic orbits in parameter ``parameter`` (``freq_hz`` or a named one)."""

    period: int
    parameter: str
    points: tuple[BranchPoint, ...]
    bifurcations: tuple  # of bifurcations.Bifurcation
    success: bool
    message: str
    problem: ShootingProblem


StopTest = Callable[[BranchPoint], str | None]
Locator = Callable[..., object]


#: ``callback(period, point)``: the orbit period (in forcing periods) and the point just added.
PointCallback = Callable[[int, BranchPoint], None]


def continue_branch(
    problem: ShootingProblem,
    start: BranchPoint,
    options: ContinuationOptions,
    bounds: tuple[float, float],
    *,
    stop: StopTest | None = None,
    locate: Locator | None = None,
    detect_from: int = 0,
    callback: PointCallback | None = None,
) -> Branch:
    """Continue from the converged ``start`` (its tangent gives the direction) until the parameter leaves
    ``bounds``, ``max_points`` is reached, the step falls below ``ds_min`` or ``stop`` returns a reason.
    ``callback(period, point)`` sees every point after ``start`` as it is added (progress of a long run).

    ``locate(problem, scaling, prev, ds, rank, options)`` is called when the number of unstable
    multipliers changes between two points (from point ``detect_from`` on) and returns a bifurcation.
    """
    lo, hi = min(bounds), max(bounds)
    scaling = Scaling.of(problem, options)
    points = [start]

    def add(point: BranchPoint) -> None:
        points.append(point)
        if callback is not None:
            callback(problem.period, point)

    found: list[object] = []
    ds = options.ds
    message, success = "reached max_points", True
    while len(points) < options.max_points:
        prev = points[-1]
        y0 = scaling.y(prev.u, prev.lam)
        y, ev, ok, iters = corrector(
            problem, scaling, y0 + ds * prev.tangent, prev.tangent, options.max_corrector_iter
        )
        t_new = tangent(scaling.jacobian(ev), prev.tangent) if ok and ev is not None else prev.tangent
        jumped = ok and np.linalg.norm(y - y0 - ds * prev.tangent) > MAX_CORRECTION * ds
        if not ok or jumped or t_new @ prev.tangent < options.min_cos_angle:
            ds *= 0.5
            if ds < options.ds_min:
                message, success = f"step fell below ds_min at {problem.parameter} = {prev.lam:.9g}", False
                break
            continue
        assert ev is not None  # a converged corrector has evaluated its last iterate
        point = make_point(problem, scaling, y, ev, t_new)
        if not lo <= point.lam <= hi:
            end = _end_point(problem, scaling, prev, point, hi if point.lam > hi else lo)
            if end is not None:
                _detect(problem, scaling, points, end, ds, options, locate, found, detect_from)
                add(end)
            message = f"left the range at {problem.parameter} = {point.lam:.9g}"
            break
        reason = stop(point) if stop is not None else None
        if reason is not None:
            add(point)
            message = reason
            break
        _detect(problem, scaling, points, point, ds, options, locate, found, detect_from)
        add(point)
        if iters <= GOOD_ITER:
            ds = min(options.ds_max, ds * 1.5)
        elif iters >= BAD_ITER:
            ds = max(options.ds_min, ds * 0.7)
    return Branch(problem.period, problem.parameter, tuple(points), tuple(found), success, message, problem)


def _detect(
    problem: ShootingProblem,
    scaling: Scaling,
    points: list[BranchPoint],
    new: BranchPoint,
    ds: float,
    options: ContinuationOptions,
    locate: Locator | None,
    found: list[object],
    detect_from: int,
) -> None:
    prev = points[-1]
    if locate is None or not options.detect or len(points) <= detect_from:
        return
    a, b = n_unstable(prev.multipliers), n_unstable(new.multipliers)
    if a == b:
        return
    y_prev, y_new = scaling.y(prev.u, prev.lam), scaling.y(new.u, new.lam)
    step = float(prev.tangent @ (y_new - y_prev))
    bif = locate(problem, scaling, prev, step, min(a, b), options, new)
    if bif is not None:
        found.append(bif)


def _end_point(
    problem: ShootingProblem, scaling: Scaling, prev: BranchPoint, point: BranchPoint, bound: float
) -> BranchPoint | None:
    """The solution at exactly ``lam = bound`` between ``prev`` (inside) and ``point`` (outside)."""
    frac = (bound - prev.lam) / (point.lam - prev.lam)
    u0 = prev.u + frac * (point.u - prev.u)
    u, ev, ok, _, _ = problem.newton(u0, bound)
    if not ok:
        return None
    return make_point(problem, scaling, scaling.y(u, bound), ev, point.tangent)


def start_point(
    problem: ShootingProblem, u0: FloatArray, lam0: float, options: ContinuationOptions, direction: float
) -> tuple[BranchPoint | None, str]:
    """Converge ``u0`` at ``lam0`` and give it the tangent pointing to increasing (``direction`` > 0)
    or decreasing parameter; ``None`` and the reason when Newton fails."""
    u, ev, ok, msg, _ = problem.newton(u0, lam0)
    if not ok:
        return None, msg
    scaling = Scaling.of(problem, options)
    t = tangent(scaling.jacobian(ev), None, direction)
    return make_point(problem, scaling, scaling.y(u, lam0), ev, t), msg
