"""H-infinity synthesis over slycot's SB10AD with pre-checks and a bounded gamma bisection.

``python-control``'s ``hinfsyn`` starts SB10AD at ``gamma = 1e100`` and lets SLICOT search,
which is very slow when no stabilising controller exists (python-control issue #152),
and its results differ from MATLAB's where MATLAB silently regularises (issue #367).
Here the assumptions of the Glover-Doyle formulas are checked first and explained
(``check_hinf_assumptions``), an optional regularisation of rank-deficient ``D12``/``D21``
is applied and *reported*, and gamma is searched from an explicit, bounded start with SB10AD's "suboptimal
controller for this gamma" mode (``job=4``): doubling from ``gamma_max`` (up to
``gamma_cap``) until a controller is found, then a geometric ladder below and a
bisection. Near the optimum SB10AD is erratic (a request can fail or return a controller
that misses it; SLICOT's own scan, ``job=3``, can take minutes), so every candidate's
closed-loop norm is measured (AB13DD) and the stabilising controller with the lowest
*achieved* norm is returned; that norm is the reported gamma.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control as ct
import numpy as np

from maglev_control.robust.errors import DimensionError, OptionError, SynthesisInputError
from maglev_control.robust.systems import as_ss, is_stable, lft_lower


@dataclass(frozen=True)
class HinfOptions:
    """Options of ``hinf_synthesis``.

    ``gamma_max`` is the first gamma requested (doubled up to ``gamma_cap`` while SB10AD
    finds no controller); ``ladder`` requests at ratios ``ladder_ratio`` below the best
    norm follow, then a bisection until the bracket is narrower than ``rel_tol``;
    ``max_iter`` bounds the SB10AD calls; ``regularize`` adds ``epsilon`` times the
    missing directions to rank-deficient ``D12``/``D21`` (reported in the result) instead
    of raising; ``rank_tol`` / ``axis_tol`` are the tolerances of the pre-checks.
    """

    gamma_min: float = 0.0
    gamma_max: float = 10.0
    gamma_cap: float = 1e8
    rel_tol: float = 1e-3
    max_iter: int = 80
    regularize: bool = False
    epsilon: float = 1e-6
    rank_tol: float = 1e-9
    axis_tol: float = 1e-7
    ladder: int = 8
    ladder_ratio: float = 0.8

    def __post_init__(self) -> None:
        if not (0.0 <= self.gamma_min < self.gamma_max <= self.gamma_cap):
            raise OptionError(
                "gamma_max",
                f"need 0 <= gamma_min < gamma_max <= gamma_cap, got "
                f"{self.gamma_min}, {self.gamma_max}, {self.gamma_cap}",
            )
        if not (0.0 < self.rel_tol < 1.0):
            raise OptionError("rel_tol", f"must be in (0, 1), got {self.rel_tol}")
        if self.max_iter < 1:
            raise OptionError("max_iter", f"must be >= 1, got {self.max_iter}")
        if not (0.0 < self.epsilon < 1.0):
            raise OptionError("epsilon", f"must be in (0, 1), got {self.epsilon}")
        if self.ladder < 0 or not (0.0 < self.ladder_ratio < 1.0):
            raise OptionError(
                "ladder",
                f"need ladder >= 0 and ladder_ratio in (0, 1), got {self.ladder}, {self.ladder_ratio}",
            )


@dataclass(frozen=True)
class HinfCheck:
    """One synthesis assumption: its name, whether it holds and an explanation."""

    name: str
    ok: bool
    message: str


@dataclass(frozen=True)
class HinfResult:
    """Outcome of ``hinf_synthesis``: ``controller`` (u = K y) and ``closed_loop`` F_l(P, K)
    are ``None`` when ``success`` is False; ``message`` says why."""

    success: bool
    message: str
    controller: ct.StateSpace | None
    closed_loop: ct.StateSpace | None
    gamma: float
    gamma_bounds: tuple[float, float]
    iterations: int
    checks: tuple[HinfCheck, ...]
    regularization: tuple[str, ...] = field(default_factory=tuple)


def _partition(p: ct.StateSpace, nmeas: int, ncon: int) -> tuple[np.ndarray, ...]:
    nz, nw = p.noutputs - nmeas, p.ninputs - ncon
    if nz < 1 or nw < 1 or nmeas < 1 or ncon < 1:
        raise DimensionError(
            "P", f"{p.noutputs}x{p.ninputs} leaves no performance channels for nmeas={nmeas}, ncon={ncon}"
        )
    if ncon > nz or nmeas > nw:
        raise SynthesisInputError(
            "dimensions",
            f"needs ncon <= n_z and nmeas <= n_w (got ncon={ncon}, "
            f"n_z={nz}, nmeas={nmeas}, n_w={nw}): D12/D21 cannot have full rank",
        )
    a, b, c, d = p.A, p.B, p.C, p.D
    return a, b[:, :nw], b[:, nw:], c[:nz], c[nz:], d[:nz, :nw], d[:nz, nw:], d[nz:, :nw], d[nz:, nw:]


def _rank_ok(m: np.ndarray, tol: float) -> bool:
    """Full rank of ``m`` relative to its own largest singular value (scale-free)."""
    s = np.linalg.svd(m, compute_uv=False)
    return bool(s.size and s[0] > 0 and s[-1] > tol * s[0])


def _pbh(a: np.ndarray, b: np.ndarray, tol: float) -> list[complex]:
    """Unstable/marginal eigenvalues of ``a`` whose left eigenvector is orthogonal to ``b``."""
    from scipy.linalg import eig

    lam, vl = eig(a, left=True, right=False)
    bn = max(float(np.linalg.norm(b)), 1e-300)
    bad = []
    for i, li in enumerate(lam):
        if li.real >= -tol * (1 + abs(li)):
            v = vl[:, i]
            if np.linalg.norm(v.conj() @ b) <= 1e-9 * bn * np.linalg.norm(v):
                bad.append(complex(li))
    return bad


def _axis_zeros(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, tol: float) -> list[complex]:
    """Invariant zeros of ``(a, b, c, d)`` on the imaginary axis."""
    try:
        zeros = ct.ss(a, b, c, d).zeros()
    except Exception:
        zeros = np.array([])
    return [complex(z) for z in np.atleast_1d(zeros) if np.isfinite(z) and abs(z.real) <= tol * (1 + abs(z))]


def check_hinf_assumptions(
    p: ct.StateSpace, nmeas: int, ncon: int, options: HinfOptions | None = None
) -> tuple[HinfCheck, ...]:
    """Check (A1)-(A4) of SB10AD for ``P`` and explain each failure."""
    opts = options or HinfOptions()
    p = as_ss(p, "P")
    a, b1, b2, c1, c2, _d11, d12, d21, _d22 = _partition(p, nmeas, ncon)
    checks = []
    ok = _rank_ok(d12, opts.rank_tol)
    checks.append(
        HinfCheck(
            "D12 rank",
            ok,
            "D12 has full column rank"
            if ok
            else "D12 is column-rank deficient: some control input is not penalised at high "
            "frequency; add a (small) control weight to z or use regularize=True",
        )
    )
    ok = _rank_ok(d21.T, opts.rank_tol)
    checks.append(
        HinfCheck(
            "D21 rank",
            ok,
            "D21 has full row rank"
            if ok
            else "D21 is row-rank deficient: some measurement is noise-free at high frequency; "
            "add sensor noise to w or use regularize=True",
        )
    )
    bad = _pbh(a, b2, opts.axis_tol)
    checks.append(
        HinfCheck(
            "stabilizability",
            not bad,
            "(A, B2) is stabilisable"
            if not bad
            else f"modes {bad} cannot be moved by the control input (no controller stabilises P)",
        )
    )
    bad = _pbh(a.T, c2.T, opts.axis_tol)
    checks.append(
        HinfCheck(
            "detectability",
            not bad,
            "(C2, A) is detectable"
            if not bad
            else f"modes {bad} are not seen by the measurement (no controller stabilises P)",
        )
    )
    if _rank_ok(d12, opts.rank_tol):
        z = _axis_zeros(a, b2, c1, d12, opts.axis_tol)
        checks.append(
            HinfCheck(
                "imaginary-axis zeros P12",
                not z,
                "P12 has no zeros on the imaginary axis"
                if not z
                else f"P12 has zeros {z} on the imaginary axis (e.g. a weight with a "
                "pole at s = 0 shared with the plant); move them into the left half plane",
            )
        )
    if _rank_ok(d21.T, opts.rank_tol):
        z = _axis_zeros(a, b1, c2, d21, opts.axis_tol)
        checks.append(
            HinfCheck(
                "imaginary-axis zeros P21",
                not z,
                "P21 has no zeros on the imaginary axis"
                if not z
                else f"P21 has zeros {z} on the imaginary axis; move them into the "
                "left half plane (e.g. a pure integrator in a disturbance weight)",
            )
        )
    return tuple(checks)


def regularize(
    p: ct.StateSpace, nmeas: int, ncon: int, epsilon: float, tol: float = 1e-9
) -> tuple[ct.StateSpace, tuple[str, ...], int, int]:
    """Append ``epsilon u`` to ``z`` / ``epsilon n`` to ``y`` where ``D12`` / ``D21`` lack rank.

    Returns the regularised plant, a description of each change and the numbers of
    added performance outputs and disturbance inputs (they are placed before ``y``/``u``).
    """
    a, b1, b2, c1, c2, d11, d12, d21, d22 = _partition(p, nmeas, ncon)
    notes = []
    add_z = add_w = 0
    if not _rank_ok(d12, tol):
        c1 = np.vstack([c1, np.zeros((ncon, a.shape[0]))])
        d11 = np.vstack([d11, np.zeros((ncon, d11.shape[1]))])
        d12 = np.vstack([d12, epsilon * np.eye(ncon)])
        add_z = ncon
        notes.append(f"appended {epsilon:g} * u to the performance outputs (D12 was rank deficient)")
    if not _rank_ok(d21.T, tol):
        b1 = np.hstack([b1, np.zeros((a.shape[0], nmeas))])
        d11 = np.hstack([d11, np.zeros((d11.shape[0], nmeas))])
        d21 = np.hstack([d21, epsilon * np.eye(nmeas)])
        add_w = nmeas
        notes.append(f"appended {epsilon:g} * n (sensor noise) to the measurements (D21 was rank deficient)")
    b = np.hstack([b1, b2])
    c = np.vstack([c1, c2])
    d = np.block([[d11, d12], [d21, d22]])
    return ct.ss(a, b, c, d), tuple(notes), add_z, add_w


def balance(p: ct.StateSpace) -> ct.StateSpace:
    """Diagonal similarity (SLICOT TB01ID) equalising the row/column norms of ``[A B; C 0]``.

    Same input-output behaviour, much better conditioned SB10AD runs for plants whose
    states span decades (D-scale filters next to the plant).
    """
    from slycot import tb01id

    if p.nstates == 0:
        return p
    _, a, b, c, _ = tb01id(p.nstates, p.ninputs, p.noutputs, 0.0, p.A.copy(), p.B.copy(), p.C.copy(), job="A")
    return ct.ss(a, b, c, p.D)


def _sb10ad(p: ct.StateSpace, nmeas: int, ncon: int, gamma: float, job: int) -> tuple | None:
    from slycot import sb10ad
    from slycot.exceptions import SlycotError

    try:
        return sb10ad(p.nstates, p.ninputs, p.noutputs, ncon, nmeas, gamma, p.A, p.B, p.C, p.D, job=job)
    except (SlycotError, ValueError, ArithmeticError):
        return None


def hinf_norm(sys: ct.StateSpace) -> float:
    """H-infinity norm of a stable system (SLICOT AB13DD, with equilibration)."""
    from slycot import ab13dd
    from slycot.exceptions import SlycotError

    s = as_ss(sys)
    if s.nstates == 0:
        return float(np.linalg.norm(s.D, 2))
    try:
        gpeak, _ = ab13dd(
            "C", "I", "S", "D", s.nstates, s.ninputs, s.noutputs, s.A, np.eye(s.nstates), s.B, s.C, s.D
        )
        return float(gpeak)
    except (SlycotError, ValueError, ArithmeticError):  # fall back to a dense grid
        from maglev_control.robust.systems import freqresp

        w = np.logspace(-4, 7, 3000)
        return float(np.max(np.linalg.svd(freqresp(s, w), compute_uv=False)[:, 0]))


def _attempt(p: ct.StateSpace, nmeas: int, ncon: int, gamma: float) -> tuple[ct.StateSpace, float] | None:
    """A stabilising SB10AD controller for ``gamma`` (job 4) and its measured closed-loop norm.

    Near the optimum SB10AD's central controllers are erratic: a request can fail, or
    return a controller whose norm exceeds the requested gamma; the realisation matters
    too. So both the plant as given and its balanced realisation are tried, and the
    achieved norm (AB13DD) -- not the requested gamma -- is returned.
    """
    best = None
    for q in (p, balance(p)):
        out = _sb10ad(q, nmeas, ncon, gamma, 4)
        if out is None:
            continue
        k = ct.ss(out[1], out[2], out[3], out[4])
        cl = lft_lower(q, k, nmeas, ncon)
        if not is_stable(cl):
            continue
        achieved = hinf_norm(cl)
        if best is None or achieved < best[1]:
            best = (k, achieved)
        if achieved <= gamma * (1.0 + 1e-6):
            break
    return best


def hinf_synthesis(p: ct.StateSpace, nmeas: int, ncon: int, options: HinfOptions | None = None) -> HinfResult:
    """H-infinity controller ``u = K y`` minimising ``||F_l(P, K)||_inf`` (bounded bisection).

    Raises ``SynthesisInputError`` naming the failed check when an assumption does not
    hold and cannot (or may not) be regularised; a gamma search that finds no controller
    below ``gamma_cap`` is returned with ``success=False``.
    """
    opts = options or HinfOptions()
    p = as_ss(p, "P")
    checks = check_hinf_assumptions(p, nmeas, ncon, opts)
    notes: tuple[str, ...] = ()
    add_z = add_w = 0
    failed = [c for c in checks if not c.ok]
    if any(c.name in ("D12 rank", "D21 rank") for c in failed) and opts.regularize:
        p, notes, add_z, add_w = regularize(p, nmeas, ncon, opts.epsilon, opts.rank_tol)
        checks = check_hinf_assumptions(p, nmeas, ncon, opts)
        failed = [c for c in checks if not c.ok]
    if failed:
        raise SynthesisInputError(failed[0].name, "; ".join(c.message for c in failed))
    # 1) a stabilising controller: doubling from gamma_max until SB10AD finds one
    k_hi, hi, iterations = None, np.inf, 0
    g = opts.gamma_max
    while iterations < opts.max_iter:
        iterations += 1
        found = _attempt(p, nmeas, ncon, g)
        if found is not None:
            k_hi, hi = found
            break
        if g >= opts.gamma_cap:
            break
        g = min(2.0 * g, opts.gamma_cap)
    if k_hi is None:
        return HinfResult(
            False,
            f"no stabilising controller with gamma <= {g:g}",
            None,
            None,
            np.inf,
            (g, np.inf),
            iterations,
            checks,
            notes,
        )
    # 2) a geometric ladder below the best achieved norm, then a bisection between the lowest
    #    request that still gave a controller and the highest that did not; SB10AD's outcome
    #    is not monotone in gamma, so the best *achieved* norm is kept throughout
    lo = max(opts.gamma_min, 0.0)
    g, misses = hi, 0
    for _ in range(opts.ladder):
        g *= opts.ladder_ratio
        if g <= lo or iterations >= opts.max_iter:
            break
        iterations += 1
        found = _attempt(p, nmeas, ncon, g)
        if found is None:
            misses += 1
            lo = max(lo, g) if misses >= 2 else lo
            if misses >= 2:
                break
            continue
        misses = 0
        if found[1] < hi:
            k_hi, hi = found
    lo = min(lo, hi)
    while iterations < opts.max_iter and hi - lo > opts.rel_tol * hi:
        iterations += 1
        mid = np.sqrt(lo * hi) if lo > 0 and hi / lo > 4.0 else (0.5 * (lo + hi) if lo > 0 else 0.5 * hi)
        found = _attempt(p, nmeas, ncon, mid)
        if found is None:
            lo = mid
        elif found[1] < hi:
            k_hi, hi = found
        else:
            lo = mid  # a controller, but no better than the best: search lower no more
        if lo == 0.0 and hi < 1e-12:
            break
    converged = hi - lo <= opts.rel_tol * hi
    k_hi = balance(k_hi)  # SB10AD realisations of D-scaled problems can have entries ~1e14
    cl = lft_lower(p, k_hi, nmeas, ncon)
    if add_z or add_w:
        nz0, nw0 = cl.noutputs - add_z, cl.ninputs - add_w
        cl = ct.ss(cl.A, cl.B[:, :nw0], cl.C[:nz0], cl.D[:nz0, :nw0])
    msg = (
        f"gamma = {hi:.6g} (bracket [{lo:.6g}, {hi:.6g}])"
        if converged
        else f"gamma bisection stopped after {iterations} iterations at bracket [{lo:.6g}, {hi:.6g}]"
    )
    return HinfResult(True, msg, k_hi, cl, float(hi), (float(lo), float(hi)), iterations, checks, notes)
