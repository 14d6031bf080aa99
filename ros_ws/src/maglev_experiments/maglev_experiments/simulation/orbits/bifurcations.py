"""Location of folds, period doublings and Neimark-Sacker points on a branch, and branch switching
at a period doubling onto the branch of doubled period (with a doubled shooting mesh).

Location: between two points whose numbers of unstable multipliers differ, the branch is re-solved at
``y(sigma) = corrector(y_prev + sigma * step * t_prev)``; the test function is ``log |mu|`` of the
multiplier of rank ``r`` by decreasing modulus, ``r`` the smaller of the two counts, which changes
sign on the crossing. Illinois regula falsi in ``sigma`` until the arclength bracket, hence the
parameter, is known to ``locate_tol``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from maglev_experiments.simulation.orbits.continuation import BranchPoint, Scaling, corrector, make_point, tangent
from maglev_experiments.simulation.orbits.floquet import ComplexArray, CrossingKind, classify
from maglev_experiments.simulation.orbits.options import ContinuationOptions
from maglev_experiments.simulation.orbits.shooting import ShootingProblem

MAX_LOCATE_ITER = 60


@dataclass(frozen=True)
class Bifurcation:
    """A located bifurcation of a k-periodic orbit.

    ``value`` is the continuation parameter there (Hz for a frequency), ``freq_hz`` the forcing frequency,
    ``multiplier`` the critical Floquet multiplier and ``eigenvector`` (n,) its eigenvector of the
    monodromy at forcing phase 0; ``bracket`` the parameter interval known to contain it.
    """

    kind: CrossingKind
    value: float
    freq_hz: float
    amplitude_m: float
    period: int
    multiplier: complex
    eigenvector: ComplexArray
    point: BranchPoint
    bracket: tuple[float, float]
    located: bool


def _psi(point: BranchPoint, rank: int) -> float:
    mods = np.sort(np.abs(point.multipliers))[::-1]
    return float(np.log(mods[rank]))


def locate(
    problem: ShootingProblem,
    scaling: Scaling,
    prev: BranchPoint,
    step: float,
    rank: int,
    options: ContinuationOptions,
    end: BranchPoint | None = None,
) -> Bifurcation | None:
    """Locate the crossing between ``prev`` and ``end``, the point a (scaled) arclength ``step`` further
    on along ``prev.tangent`` (re-solved when not given)."""
    y_prev = scaling.y(prev.u, prev.lam)
    t = prev.tangent

    def solve(sigma: float) -> BranchPoint | None:
        y, ev, ok, _ = corrector(problem, scaling, y_prev + sigma * step * t, t, options.max_corrector_iter)
        if not ok or ev is None:
            return None
        return make_point(problem, scaling, y, ev, tangent(scaling.jacobian(ev), t))

    end = end if end is not None else solve(1.0)
    if end is None:
        return None
    sa, pa, fa = 0.0, prev, _psi(prev, rank)
    sb, pb, fb = 1.0, end, _psi(end, rank)
    if fa * fb > 0.0:
        return None
    side = 0
    arc_tol = options.locate_tol * scaling.wl
    for _ in range(MAX_LOCATE_ITER):
        if abs(sb - sa) * abs(step) < arc_tol or min(abs(fa), abs(fb)) < 1e-13:
            break
        sc = (sa * fb - sb * fa) / (fb - fa)
        if not min(sa, sb) < sc < max(sa, sb):
            sc = 0.5 * (sa + sb)
        pc = solve(sc)
        if pc is None:
            break
        fc = _psi(pc, rank)
        if fc * fb < 0.0:
            sa, pa, fa = sb, pb, fb
            side = 0
        else:
            fa = 0.5 * fa if side == 1 else fa  # Illinois: halve the retained end's value
            side = 1
        sb, pb, fb = sc, pc, fc
    best = pa if abs(fa) < abs(fb) else pb
    located = abs(sb - sa) * abs(step) < arc_tol or min(abs(fa), abs(fb)) < 1e-13
    mods = np.sort(np.abs(best.multipliers))[::-1]
    idx = int(np.argmin(np.abs(np.abs(best.multipliers) - mods[rank])))
    mu = complex(best.multipliers[idx])
    vals, vecs = np.linalg.eig(best.monodromy)
    vec = vecs[:, int(np.argmin(np.abs(vals - mu)))]
    _, freq = problem.at(best.lam)
    bracket = (min(pa.lam, pb.lam), max(pa.lam, pb.lam))
    return Bifurcation(
        classify(mu), best.lam, freq, best.amplitude_m, problem.period, mu, vec, best, bracket, located
    )


def doubled_problem(problem: ShootingProblem) -> ShootingProblem:
    """The shooting problem of period ``2k`` on the doubled mesh (same segments per forcing period)."""
    return ShootingProblem(
        problem.system, 2 * problem.period, problem.parameter, problem.fixed_freq_hz, problem.options
    )


def switch_period_doubling(
    problem: ShootingProblem,
    bif: Bifurcation,
    options: ContinuationOptions,
) -> tuple[ShootingProblem, BranchPoint]:
    """Start of the 2k-periodic branch born at the period doubling ``bif`` of the k-periodic branch.

    The k-orbit is repeated on the doubled mesh and the critical eigenvector ``v`` (multiplier -1) is
    carried through the segments (``delta_{j+1} = Phi_j delta_j``), alternating sign between the two
    halves; the returned point is the doubled orbit with tangent ``(delta, 0)``, from which the first
    pseudo-arclength step leaves the k-branch for the 2k-branch (pitchfork of the doubled map).
    """
    if bif.kind != "period_doubling":
        raise ValueError(f"bif: branch switching needs a period doubling, got {bif.kind!r}")
    new = doubled_problem(problem)
    n, m = problem.n, problem.m
    base = bif.point.u.reshape(m, n)
    lam = bif.point.lam
    ev = problem.evaluate(bif.point.u, lam)
    assert ev.phis is not None
    delta = np.empty((2 * m, n))
    d = np.real(bif.eigenvector).astype(float)
    for j in range(2 * m):
        delta[j] = d
        d = ev.phis[j % m] @ d
    u2 = np.tile(base, (2, 1)).reshape(-1)
    scaling = Scaling.of(new, options)
    t = np.append(delta.reshape(-1) * scaling.wu, 0.0)
    t /= np.linalg.norm(t)
    ev2 = new.evaluate(u2, lam)
    return new, make_point(new, scaling, scaling.y(u2, lam), ev2, t)


def shift_distance(problem: ShootingProblem, point: BranchPoint) -> float:
    """Scaled distance between the orbit's state at phase 0 and after ``k / 2`` periods (0 for an orbit
    whose period is really ``k / 2``): the check that a doubled branch is genuine."""
    m, n = problem.m, problem.n
    z = point.u.reshape(m, n)
    return float(np.max(np.abs(z[0] - z[m // 2]) / problem.system.state_scale))
