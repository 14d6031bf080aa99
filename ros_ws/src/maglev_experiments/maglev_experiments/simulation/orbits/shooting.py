"""Single and multiple shooting for kT-periodic orbits of a forced system, Newton on the variational
equations.

The orbit of period ``k T`` (``T = 1 / freq_hz``) is cut into ``m = k * segments_per_period`` segments
of equal phase length ``k / m``; the unknowns are the segment initial states ``u = [z_0, ..., z_{m-1}]``
and the residual is ``r_j = phi_j(z_j) - z_{j+1}`` (``z_m = z_0``: the forcing has the same phase after
k periods). The Floquet multipliers are the eigenvalues of the product of the segment monodromies,
which does not depend on ``m`` (the segments partition one step grid).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from maglev_experiments.simulation.orbits.errors import OptionError
from maglev_experiments.simulation.orbits.floquet import ComplexArray, is_stable, monodromy, multipliers
from maglev_experiments.simulation.orbits.options import ShootingOptions
from maglev_experiments.simulation.orbits.system import FORCE_AMPLITUDE, FREQUENCY, ForcedSystem

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Evaluation:
    """Residual and derivatives of the shooting equations at ``(u, lam)``.

    ``residual`` (m n,), ``ju`` (m n, m n), ``jl`` (m n,) = d residual / d lam, ``phis`` (m, n, n)
    segment monodromies, ``ends`` (m, n) segment end states, ``peaks`` (m,) max |obs - ref| per segment.
    """

    residual: FloatArray
    ju: FloatArray | None
    jl: FloatArray | None
    phis: FloatArray | None
    ends: FloatArray
    peaks: FloatArray


@dataclass(frozen=True)
class OrbitResult:
    """A converged (or not: ``success``) k-periodic orbit.

    ``states`` (m, n) are the segment initial states, ``states[0]`` at forcing phase 0; ``monodromy``
    (n, n) over the whole ``k T``; ``multipliers`` (n,) by decreasing modulus; ``amplitude_m`` is
    ``max |z[obs] - obs_ref|`` over the orbit; ``peaks_m`` (k,) the same per forcing period.
    """

    success: bool
    message: str
    freq_hz: float
    period: int
    value: float
    states: FloatArray
    monodromy: FloatArray
    multipliers: ComplexArray
    amplitude_m: float
    peaks_m: FloatArray
    iterations: int
    residual: float

    @property
    def stable(self) -> bool:
        return is_stable(self.multipliers)


class ShootingProblem:
    """Shooting equations of a k-periodic orbit as a function of unknowns ``u`` and one parameter ``lam``.

    Parameters
    ----------
    system : ForcedSystem
    period : int
        k, the orbit period in forcing periods.
    parameter : str
        ``"freq_hz"`` (then ``lam`` is the forcing frequency in Hz) or a name of ``system.parameter_names``.
    freq_hz : float or None
        Fixed forcing frequency when ``parameter`` is not the frequency.
    options : ShootingOptions
    """

    def __init__(
        self,
        system: ForcedSystem,
        period: int,
        parameter: str = FREQUENCY,
        freq_hz: float | None = None,
        options: ShootingOptions | None = None,
    ) -> None:
        if int(period) != period or period < 1:
            raise OptionError("period", f"must be an integer >= 1, not {period}")
        if parameter != FREQUENCY:
            system.value(parameter)  # raises UnknownNameError for a bad name
            if freq_hz is None:
                raise OptionError("freq_hz", f"a fixed frequency is needed to continue in {parameter!r}")
            system.steps_per_period_at(freq_hz)
        self.system = system
        self.period = int(period)
        self.parameter = parameter
        self.fixed_freq_hz = freq_hz
        self.options = options or ShootingOptions()
        self.n = system.n_states
        self.m = self.period * self.options.segments_per_period
        self.scale = np.tile(system.state_scale, self.m)
        self._cache: tuple[float, ForcedSystem] | None = None

    def at(self, lam: float) -> tuple[ForcedSystem, float]:
        """The system and the forcing frequency (Hz) at parameter value ``lam``."""
        if self.parameter == FREQUENCY:
            return self.system, float(lam)
        if self._cache is None or self._cache[0] != lam:
            self._cache = (lam, self.system.with_value(self.parameter, lam))
        return self._cache[1], float(self.fixed_freq_hz)  # type: ignore[arg-type]

    def admissible(self, lam: float) -> bool:
        """Whether the parameter value can be evaluated (a positive frequency; a setter that accepts it)."""
        if not np.isfinite(lam):
            return False
        if self.parameter == FREQUENCY:
            return lam > 0.0
        try:
            self.at(lam)
        except ValueError:
            return False
        return True

    def _segment(self, system: ForcedSystem, freq_hz: float, j: int) -> tuple[float, float, int]:
        """Phase interval and steps of segment ``j``: the segments partition one grid of steps."""
        per_period = system.steps_per_period_at(freq_hz)
        total = per_period * self.period
        i0, i1 = j * total // self.m, (j + 1) * total // self.m
        return i0 / per_period, i1 / per_period, i1 - i0

    def flow(self, u: FloatArray, lam: float) -> tuple[FloatArray, FloatArray]:
        """Segment end states (m, n) and peaks (m,) without derivatives."""
        system, freq = self.at(lam)
        z = u.reshape(self.m, self.n)
        ends = np.empty_like(z)
        peaks = np.empty(self.m)
        k = system.kernels
        for j in range(self.m):
            s0, s1, steps = self._segment(system, freq, j)
            ends[j], hi, lo = k.flow(
                z[j], s0, s1, steps, 1.0 / freq, system.f0_n, system.params, system.obs_index
            )
            peaks[j] = system.amplitude(hi, lo)
        return ends, peaks

    def evaluate(self, u: FloatArray, lam: float, jacobian: bool = True) -> Evaluation:
        """Residual and (if ``jacobian``) its derivatives in ``u`` and ``lam``."""
        m, n = self.m, self.n
        z = u.reshape(m, n)
        if not jacobian:
            ends, peaks = self.flow(u, lam)
            return Evaluation((ends - np.roll(z, -1, axis=0)).reshape(-1), None, None, None, ends, peaks)
        system, freq = self.at(lam)
        period_s = 1.0 / freq
        k = system.kernels
        ends = np.empty((m, n))
        phis = np.empty((m, n, n))
        dl = np.empty((m, n))
        peaks = np.empty(m)
        for j in range(m):
            s0, s1, steps = self._segment(system, freq, j)
            ends[j], phis[j], dzdt, dzdf, hi, lo = k.flow_var(
                z[j], s0, s1, steps, period_s, system.f0_n, system.params, system.obs_index
            )
            peaks[j] = system.amplitude(hi, lo)
            if self.parameter == FREQUENCY:
                dl[j] = -dzdt * period_s**2
            elif self.parameter == FORCE_AMPLITUDE:
                dl[j] = dzdf
        if self.parameter not in (FREQUENCY, FORCE_AMPLITUDE):
            h = self.options.fd_rel_step * max(abs(lam), 1e-3)
            ends_h, _ = self.flow(u, lam + h)
            dl = (ends_h - ends) / h
        ju = np.zeros((m * n, m * n))
        eye = np.eye(n)
        for j in range(m):
            ju[j * n : (j + 1) * n, j * n : (j + 1) * n] += phis[j]
            nxt = (j + 1) % m
            ju[j * n : (j + 1) * n, nxt * n : (nxt + 1) * n] -= eye
        residual = (ends - np.roll(z, -1, axis=0)).reshape(-1)
        return Evaluation(residual, ju, dl.reshape(-1), phis, ends, peaks)

    def residual_norm(self, residual: FloatArray) -> float:
        """Max-norm of the residual in state-scale units."""
        return float(np.max(np.abs(residual / self.scale)))

    def converged(self, norm: float, previous: float) -> bool:
        """Below ``tol``, or below ``noise_tol`` and no longer halving (the round-off floor)."""
        opts = self.options
        return norm < opts.tol or (norm < opts.noise_tol and norm > 0.5 * previous)

    def mesh_from(self, z0: FloatArray, lam: float) -> FloatArray:
        """Unknowns ``u`` (m n,) obtained by flowing one state ``z0`` (n,) through the segments."""
        system, freq = self.at(lam)
        k = system.kernels
        u = np.empty((self.m, self.n))
        z = np.asarray(z0, dtype=float).copy()
        for j in range(self.m):
            u[j] = z
            s0, s1, steps = self._segment(system, freq, j)
            z, _, _ = k.flow(z, s0, s1, steps, 1.0 / freq, system.f0_n, system.params, system.obs_index)
        return u.reshape(-1)

    def result(
        self, u: FloatArray, lam: float, ev: Evaluation, success: bool, message: str, iterations: int
    ) -> OrbitResult:
        """Package a solution (``ev`` must carry the monodromies)."""
        assert ev.phis is not None
        mono = monodromy(ev.phis)
        finite = bool(np.all(np.isfinite(mono)))
        mu = multipliers(mono) if finite else np.full(self.n, np.nan + 0j)
        if not finite:
            success, message = False, f"{message}; the flow diverged (non-finite monodromy)"
        spp = self.options.segments_per_period
        peaks = ev.peaks.reshape(self.period, spp).max(axis=1)
        _, freq = self.at(lam)
        return OrbitResult(
            success,
            message,
            freq,
            self.period,
            float(lam),
            u.reshape(self.m, self.n).copy(),
            mono,
            mu,
            float(peaks.max()),
            peaks,
            iterations,
            self.residual_norm(ev.residual),
        )

    def newton(self, u0: FloatArray, lam: float) -> tuple[FloatArray, Evaluation, bool, str, int]:
        """Newton at fixed ``lam`` from ``u0`` (with residual backtracking)."""
        u = np.asarray(u0, dtype=float).copy()
        ev = self.evaluate(u, lam)
        norm = self.residual_norm(ev.residual)
        if not np.isfinite(norm):
            return u, ev, False, "the flow from the initial guess diverged", 0
        if norm < self.options.tol:
            return u, ev, True, "converged in 0 Newton iterations", 0
        for it in range(1, self.options.max_iter + 1):
            assert ev.ju is not None
            try:
                step = np.linalg.solve(ev.ju, -ev.residual)
            except (np.linalg.LinAlgError, ValueError):
                return u, ev, False, "singular shooting Jacobian", it
            for _ in range(6):
                trial = u + step
                ev_t = self.evaluate(trial, lam)
                norm_t = self.residual_norm(ev_t.residual)
                if np.isfinite(norm_t) and (norm_t < norm or norm_t < self.options.noise_tol):
                    break
                step = 0.5 * step
            else:
                return u, ev, False, f"Newton stalled at scaled residual {norm:.3e}", it
            previous = norm
            u, ev, norm = trial, ev_t, norm_t
            if self.converged(norm, previous):
                return u, ev, True, f"converged in {it} Newton iterations", it
        return u, ev, False, f"no convergence in {self.options.max_iter} iterations (residual {norm:.3e})", it


def solve_orbit(
    system: ForcedSystem,
    freq_hz: float,
    period: int = 1,
    guess: FloatArray | None = None,
    options: ShootingOptions | None = None,
) -> OrbitResult:
    """Find the ``period * T`` periodic orbit at ``freq_hz`` by Newton shooting.

    Parameters
    ----------
    system : ForcedSystem
    freq_hz : float
        Forcing frequency (Hz), ``T = 1 / freq_hz``.
    period : int
        k of the kT-periodic orbit.
    guess : ndarray (n,) or (m, n), optional
        State at phase 0 (flowed through the segments to make the mesh) or the whole mesh;
        default the unforced equilibrium.
    options : ShootingOptions, optional

    Returns
    -------
    OrbitResult
        ``success`` False with a ``message`` when Newton does not converge.
    """
    problem = ShootingProblem(system, period, options=options)
    system.steps_per_period_at(freq_hz)
    g = system.z_eq if guess is None else np.asarray(guess, dtype=float)
    if g.shape == (system.n_states,):
        u0 = problem.mesh_from(g, freq_hz)
    elif g.shape == (problem.m, system.n_states):
        u0 = g.reshape(-1)
    else:
        raise OptionError(
            "guess", f"shape {g.shape}, expected ({system.n_states},) or ({problem.m}, {system.n_states})"
        )
    u, ev, ok, msg, it = problem.newton(u0, freq_hz)
    return problem.result(u, freq_hz, ev, ok, msg, it)
