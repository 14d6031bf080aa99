"""Frozen option sets of the shooting, continuation and brute-force solvers (validated on creation)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from maglev_experiments.simulation.orbits.errors import OptionError

SEGMENT_CHOICES = (1, 2, 4, 8, 16)  # divisors of the step multiple (see system.STEP_MULTIPLE)


def _positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise OptionError(name, f"must be finite and > 0, not {value}")


def _at_least(name: str, value: int, low: int) -> None:
    if int(value) != value or value < low:
        raise OptionError(name, f"must be an integer >= {low}, not {value}")


@dataclass(frozen=True)
class ShootingOptions:
    """Newton shooting for a k-periodic orbit.

    Attributes
    ----------
    segments_per_period : int
        Shooting segments per forcing period (1 = single shooting); one of 1, 2, 4, 8, 16.
    tol : float
        Convergence when the residual, divided by the state scale, has max-norm below ``tol``.
    noise_tol : float
        Also converged when the scaled residual is below ``noise_tol`` and a Newton step no longer
        halves it: the floor set by round-off in the flow (e.g. a PD realised with a 1 us derivative
        filter amplifies the state's round-off by kD / 1 us).
    max_iter : int
        Newton iterations allowed.
    fd_rel_step : float
        Relative step of the finite-difference derivative in a parameter without analytic sensitivity.
    """

    segments_per_period: int = 4
    tol: float = 1e-10
    noise_tol: float = 1e-7
    max_iter: int = 25
    fd_rel_step: float = 1e-7

    def __post_init__(self) -> None:
        if self.segments_per_period not in SEGMENT_CHOICES:
            raise OptionError(
                "segments_per_period", f"must be one of {SEGMENT_CHOICES}, not {self.segments_per_period}"
            )
        _positive("tol", self.tol)
        if not (math.isfinite(self.noise_tol) and self.noise_tol >= self.tol):
            raise OptionError("noise_tol", f"must be finite and >= tol ({self.tol}), not {self.noise_tol}")
        _at_least("max_iter", self.max_iter, 1)
        _positive("fd_rel_step", self.fd_rel_step)


@dataclass(frozen=True)
class ContinuationOptions:
    """Pseudo-arclength continuation (arclength in state-scale units plus parameter / ``param_scale``).

    Attributes
    ----------
    ds, ds_min, ds_max : float
        Initial, smallest and largest arclength step.
    max_points : int
        Points per branch before stopping.
    param_scale : float
        Parameter change that counts as one unit of arclength (Hz for a frequency).
    max_corrector_iter : int
        Newton iterations of the corrector before the step is halved.
    min_cos_angle : float
        Steps whose tangent turns more than ``acos(min_cos_angle)`` are retried shorter.
    locate_tol : float
        A bifurcation is located when its parameter is known to within ``locate_tol`` (parameter units).
    detect : bool
        Detect and locate folds, period doublings and Neimark-Sacker points.
    """

    ds: float = 0.05
    ds_min: float = 1e-6
    ds_max: float = 0.3
    max_points: int = 600
    param_scale: float = 1.0
    max_corrector_iter: int = 8
    min_cos_angle: float = 0.9
    locate_tol: float = 1e-8
    detect: bool = True

    def __post_init__(self) -> None:
        for name in ("ds", "ds_min", "ds_max", "param_scale", "locate_tol"):
            _positive(name, getattr(self, name))
        if not self.ds_min <= self.ds <= self.ds_max:
            raise OptionError(
                "ds", f"need ds_min <= ds <= ds_max, got {self.ds_min}, {self.ds}, {self.ds_max}"
            )
        _at_least("max_points", self.max_points, 2)
        _at_least("max_corrector_iter", self.max_corrector_iter, 2)
        if not 0.0 < self.min_cos_angle < 1.0:
            raise OptionError("min_cos_angle", f"must be in (0, 1), not {self.min_cos_angle}")


@dataclass(frozen=True)
class DiagramOptions:
    """Brute-force bifurcation diagram by direct integration with carried state.

    Attributes
    ----------
    direction : {"up", "down"}
        Sweep direction in frequency.
    transient_periods : int
        Forcing periods integrated and discarded at each frequency before recording.
    record_periods : int
        Periods recorded per frequency (one Poincare sample and one peak each).
    """

    direction: Literal["up", "down"] = "down"
    transient_periods: int = 200
    record_periods: int = 32

    def __post_init__(self) -> None:
        if self.direction not in ("up", "down"):
            raise OptionError("direction", f"must be 'up' or 'down', not {self.direction!r}")
        _at_least("transient_periods", self.transient_periods, 0)
        _at_least("record_periods", self.record_periods, 1)
