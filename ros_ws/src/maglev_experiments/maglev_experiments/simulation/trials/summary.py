"""Statistics of a set of trials (success rate, settling time over successes) and its JSON/CSV forms.

Hasegawa et al. 2006, Sec. 6.3 report per case the share of impulse trials that reached steady
levitation (LQR about 30 %, mu about 100 % at h = 0.18 mm) and the settling time.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from maglev_experiments.simulation.trials.errors import TrialSpecError
from maglev_experiments.simulation.trials.run import FailureReason, TrialResult
from maglev_experiments.simulation.trials.spec import TrialSpec

__all__ = ["TrialSet", "TrialSummary", "summarise"]


@dataclass(frozen=True)
class TrialSummary:
    """Counts and settling-time statistics (over successful trials only; None when there are none).

    Quartiles use numpy's default (linear) interpolation.
    """

    n_trials: int
    n_success: int
    success_rate: float
    failures: dict[str, int]
    settling_median_s: float | None
    settling_q1_s: float | None
    settling_q3_s: float | None
    settling_mean_s: float | None
    peak_deviation_median_m: float | None
    n_steady: int = 0
    steady_rate: float = 0.0
    final_offset_median_m: float | None = None
    n_levitated: int | None = None  # lift-off trials: how many reached the set point at all
    levitated_median_s: float | None = None  # ... and when, from the start (median), s

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form."""
        return dict(self.__dict__)


def summarise(results: Sequence[TrialResult]) -> TrialSummary:
    """Summary of ``results`` (at least one); the lift-off counts when any trial started at rest."""
    if not results:
        raise TrialSpecError("results", "needs at least one trial")
    settle = np.array([r.settling_time_s for r in results if r.success], dtype=float)
    failures = {reason.value: sum(r.failure is reason for r in results) for reason in FailureReason}
    n_ok = int(settle.size)
    lift_off = any(r.conditions.rest_gap_m is not None for r in results)

    def stat(values: np.ndarray, q: float | None) -> float | None:
        if values.size == 0:
            return None
        return float(np.mean(values)) if q is None else float(np.percentile(values, q))

    return TrialSummary(
        n_trials=len(results),
        n_success=n_ok,
        success_rate=n_ok / len(results),
        failures=failures,
        settling_median_s=stat(settle, 50.0),
        settling_q1_s=stat(settle, 25.0),
        settling_q3_s=stat(settle, 75.0),
        settling_mean_s=stat(settle, None),
        peak_deviation_median_m=stat(np.array([r.peak_deviation_m for r in results]), 50.0),
        n_steady=sum(bool(r.steady) for r in results),
        steady_rate=sum(bool(r.steady) for r in results) / len(results),
        final_offset_median_m=stat(np.array([r.final_offset_m for r in results if r.steady]), 50.0),
        n_levitated=sum(r.levitated_s is not None for r in results) if lift_off else None,
        levitated_median_s=stat(np.array([r.levitated_s for r in results if r.levitated_s is not None]), 50.0)
        if lift_off else None,
    )


_CSV_FIELDS = ("index", "success", "failure", "settling_time_s", "peak_deviation_m", "final_rms_m",
               "steady", "final_offset_m", "fault_time_s", "resistance_scale", "impulse_time_s", "sensor_noise_std_m",
               "rest_gap_m", "levitated_s")


@dataclass(frozen=True)
class TrialSet:
    """The results of ``run_trials``, ordered by trial index, with their spec."""

    spec: TrialSpec
    results: tuple[TrialResult, ...]
    scheduler: str = ""
    wall_s: float = 0.0

    @property
    def summary(self) -> TrialSummary:
        return summarise(self.results)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form: spec, scheduler, wall time (s), summary, per-trial results."""
        return {"spec": self.spec.to_dict(), "scheduler": self.scheduler, "wall_s": self.wall_s,
                "summary": self.summary.to_dict(), "trials": [r.to_dict() for r in self.results]}

    def write_csv(self, path: str | Path) -> Path:
        """One row per trial; initial offsets as ``initial_gap_offset_<c>_m`` columns. Returns the path."""
        out = Path(path)
        n_ch = len(self.results[0].conditions.initial_gap_offset_m) if self.results else 0
        header = [*_CSV_FIELDS, *(f"initial_gap_offset_{c}_m" for c in range(n_ch))]
        with out.open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(header)
            for r in self.results:
                c = r.conditions
                row = [r.index, int(r.success), "" if r.failure is None else r.failure.value,
                       _cell(r.settling_time_s), repr(r.peak_deviation_m), repr(r.final_rms_m),
                       int(r.steady), repr(r.final_offset_m), _cell(r.fault_time_s),
                       repr(c.resistance_scale), repr(c.impulse_time_s),
                       repr(c.sensor_noise_std_m), _cell(c.rest_gap_m), _cell(r.levitated_s),
                       *map(repr, c.initial_gap_offset_m)]
                writer.writerow(row)
        return out


def _cell(value: float | None) -> str:
    return "" if value is None else repr(value)
