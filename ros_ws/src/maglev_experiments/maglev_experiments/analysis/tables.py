"""CSV and JSON tables of analysis results."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from .bag_analysis import SweepAnalysis, TransientAnalysis


def write_tables(result: SweepAnalysis | TransientAnalysis, outdir: Path) -> list[Path]:
    """``analysis.json`` plus ``steps.csv`` and ``jumps.csv`` (sweep) or ``transient.csv``; returns paths."""
    outdir.mkdir(parents=True, exist_ok=True)
    out = [outdir / "analysis.json"]
    out[0].write_text(json.dumps(result.to_dict(), indent=2), encoding="utf-8")
    if isinstance(result, TransientAnalysis):
        path = outdir / "transient.csv"
        row = result.metrics.to_dict()
        with path.open("w", newline="", encoding="utf-8") as f:
            row_writer = csv.DictWriter(f, fieldnames=list(row))
            row_writer.writeheader()
            row_writer.writerow(row)
        return [*out, path]
    steps = outdir / "steps.csv"
    labels = [ln.label for ln in result.steps[0].spectrum] if result.steps else []
    with steps.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(
            [
                "freq_hz",
                "direction",
                "amplitude_m",
                "period",
                "offset_m",
                "n_periods",
                *[f"line_{lb}_m" for lb in labels],
            ]
        )
        for s in result.steps:
            writer.writerow(
                [
                    s.step.freq_hz,
                    s.step.direction,
                    s.amplitude_m,
                    "aperiodic" if s.period.period is None else s.period.period,
                    s.offset_m,
                    s.n_periods,
                    *[ln.amplitude_m for ln in s.spectrum],
                ]
            )
    jumps = outdir / "jumps.csv"
    with jumps.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(["freq_hz", "direction", "from_freq_hz", "amplitude_before_m", "amplitude_after_m"])
        for j in result.jumps:
            writer.writerow(
                [j.freq_hz, j.direction, j.from_freq_hz, j.amplitude_before_m, j.amplitude_after_m]
            )
    return [*out, steps, jumps]
