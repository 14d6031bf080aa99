"""From a bag to results: find the gap topic by type, read the experiment metadata, dispatch.

Protocols (``maglev.experiment`` custom data, or the ``steps`` argument):

- sweep steps present (``maglev.sweep_steps`` or ``steps=``) -> :class:`SweepAnalysis`;
- ``harmonic``: one step at ``protocol_params["freq_hz"]``, measured from
  ``protocol_params["t_measure_ns"]`` (default: the second half of the record) -> :class:`SweepAnalysis`;
- ``impulse`` / ``step`` / ``setpoint`` -> :class:`TransientAnalysis`; the event time is
  ``protocol_params["event_time_ns"]``, else the first non-zero sample of the ExternalForce topic.

The deviation reference is ``reference_gap_m`` if given, else ``protocol_params["setpoint_gap_m"]``,
else the dwell mean.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from maglev_experiments.bags.bulk import McapBag, read_topic_arrays
from maglev_experiments.bags.errors import TopicSelectionError
from maglev_experiments.bags.manifest import read_manifest
from maglev_experiments.bags.metadata import BagMetadata, SweepStep, parse_custom_data
from maglev_experiments.bags.typestore import EXTERNAL_FORCE, GAP_MEASUREMENT

from .errors import AnalysisInputError
from .response import Jump, StepResult, SweepOptions, analyze_step, detect_jumps, hysteresis_bands
from .transient import TransientMetrics, TransientOptions, transient_metrics

ProgressFn = Callable[[str, float, float], None]  # (label, done, total)


@dataclass(frozen=True)
class AnalyzeOptions:
    """What :func:`analyze_bag` reads and how it analyses.

    ``topic`` selects among several GapMeasurement topics; ``channel`` the sensor (0: first).
    """

    topic: str | None = None
    channel: int = 0
    reference_gap_m: float | None = None
    sweep: SweepOptions = field(default_factory=SweepOptions)
    transient: TransientOptions = field(default_factory=TransientOptions)
    event_time_ns: int | None = None
    target_gap_m: float | None = None

    def __post_init__(self) -> None:
        if self.channel < 0:
            raise AnalysisInputError("channel", f"must be >= 0, not {self.channel!r}")


@dataclass(frozen=True)
class GapSeries:
    """One gap channel of a bag: ``stamp_ns`` (n,) int64 header stamps, ``gap_m`` (n,)."""

    topic: str
    stamp_ns: np.ndarray
    gap_m: np.ndarray


def load_gap(
    bag_dir: Path | str, *, topic: str | None = None, channel: int = 0, progress: ProgressFn | None = None
) -> GapSeries:
    """The gap of sensor ``channel`` from the bag's GapMeasurement topic, ordered by stamp, one per stamp."""
    with McapBag(bag_dir) as bag:
        name = bag.topic_of_type(GAP_MEASUREMENT, topic)
    arrays = read_topic_arrays(
        bag_dir, name, progress=None if progress is None else (lambda d, t: progress("read gap", d, t))
    )
    if len(arrays) < 2:
        raise AnalysisInputError("topic", f"{name} holds {len(arrays)} messages; need at least 2")
    gaps = arrays.fields["gap_m"]
    if channel >= gaps.shape[1]:
        raise AnalysisInputError("channel", f"{channel} >= the {gaps.shape[1]} sensors of {name}")
    stamp = arrays.stamp_ns
    order = np.argsort(stamp, kind="stable")
    stamp, gap = stamp[order], gaps[order, channel]
    keep = np.concatenate(([True], np.diff(stamp) != 0))  # a lock-step plant re-sends a stalled sample
    return GapSeries(name, stamp[keep], gap[keep])


def bag_metadata(bag_dir: Path | str) -> BagMetadata:
    """The ``maglev.*`` custom data of a bag's ``metadata.yaml``."""
    return parse_custom_data(read_manifest(Path(bag_dir)).get("custom_data"))


@dataclass(frozen=True)
class SweepAnalysis:
    """Steps in run order, jumps, hysteresis bands."""

    steps: list[StepResult]
    jumps: list[Jump]
    bands_hz: list[tuple[float, float]]
    kind: str = "sweep"

    def to_dict(self) -> dict[str, Any]:
        """``{"steps": [...], "jumps": [{"freq_hz", "direction"}], "hysteresis_bands_hz": [[lo, hi]]}``."""
        return {
            "steps": [s.to_dict() for s in self.steps],
            "jumps": [{"freq_hz": j.freq_hz, "direction": j.direction} for j in self.jumps],
            "hysteresis_bands_hz": [list(b) for b in self.bands_hz],
        }


@dataclass(frozen=True)
class TransientAnalysis:
    """Metrics of an impulse/step response with the signal they came from (t from the event, s)."""

    metrics: TransientMetrics
    t_s: np.ndarray
    gap_m: np.ndarray
    protocol: str
    kind: str = "transient"

    def to_dict(self) -> dict[str, Any]:
        """``{"protocol": ..., "transient": {metrics}}``."""
        return {"protocol": self.protocol, "transient": self.metrics.to_dict()}


@dataclass(frozen=True)
class BagAnalysis:
    """What :func:`analyze_bag` found: the gap topic, the metadata used, and the result."""

    path: Path
    topic: str
    metadata: BagMetadata
    result: SweepAnalysis | TransientAnalysis
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """The result's dict (the ``bag analyze --json`` output)."""
        return self.result.to_dict()


def analyze_sweep(
    series: GapSeries,
    steps: Sequence[SweepStep],
    reference_gap_m: float | None,
    options: SweepOptions | None = None,
    progress: ProgressFn | None = None,
) -> SweepAnalysis:
    """Analyse every step, then find jumps and hysteresis bands."""
    opts = options or SweepOptions()
    results = []
    for k, step in enumerate(steps):
        results.append(analyze_step(series.stamp_ns, series.gap_m, step, reference_gap_m, opts))
        if progress is not None:
            progress("analyse steps", k + 1, len(steps))
    jumps = detect_jumps(results, opts.jump_ratio)
    return SweepAnalysis(results, jumps, hysteresis_bands(jumps))


def _event_time_ns(bag_dir: Path | str, params: dict[str, Any], options: AnalyzeOptions) -> int:
    if options.event_time_ns is not None:
        return int(options.event_time_ns)
    if "event_time_ns" in params:
        return int(params["event_time_ns"])
    with McapBag(bag_dir) as bag:
        try:
            name = bag.topic_of_type(EXTERNAL_FORCE)
        except TopicSelectionError:
            name = None
    if name is not None:
        force = read_topic_arrays(bag_dir, name)
        nz = np.flatnonzero(force.fields["force_n"] != 0)
        if nz.size:
            return int(force.stamp_ns[nz].min())
    raise AnalysisInputError(
        "event_time_ns", "not in the metadata, not given, and no non-zero ExternalForce sample"
    )


def analyze_bag(
    bag_dir: Path | str,
    *,
    steps: Sequence[SweepStep] | None = None,
    options: AnalyzeOptions | None = None,
    progress: ProgressFn | None = None,
) -> BagAnalysis:
    """Analyse a recorded experiment (see the module docstring for how the protocol is chosen)."""
    opts = options or AnalyzeOptions()
    meta = bag_metadata(bag_dir)
    series = load_gap(bag_dir, topic=opts.topic, channel=opts.channel, progress=progress)
    params = dict(meta.experiment.protocol_params) if meta.experiment else {}
    protocol = meta.experiment.protocol if meta.experiment else ""
    ref = opts.reference_gap_m if opts.reference_gap_m is not None else params.get("setpoint_gap_m")
    notes = [] if ref is not None else ["no reference gap: deviations are from each dwell's mean"]
    use_steps = tuple(steps) if steps is not None else meta.sweep_steps
    if not use_steps and protocol == "harmonic":
        if "freq_hz" not in params:
            raise AnalysisInputError(
                "protocol_params.freq_hz", "a harmonic experiment needs its forcing frequency"
            )
        t_first, t_last = int(series.stamp_ns[0]), int(series.stamp_ns[-1]) + 1
        t_meas = int(params.get("t_measure_ns", (t_first + t_last) // 2))
        use_steps = (SweepStep(float(params["freq_hz"]), "up", t_first, t_meas, t_last),)
    if use_steps:
        result: SweepAnalysis | TransientAnalysis = analyze_sweep(
            series, use_steps, ref, opts.sweep, progress
        )
    elif protocol in ("impulse", "step", "setpoint"):
        t_event = _event_time_ns(bag_dir, params, opts)
        target = opts.target_gap_m if opts.target_gap_m is not None else params.get("target_gap_m", ref)
        t = (series.stamp_ns - t_event) * 1e-9
        metrics = transient_metrics(t, series.gap_m, t_event_s=0.0, target_m=target, options=opts.transient)
        result = TransientAnalysis(metrics, t, series.gap_m, protocol)
    else:
        raise AnalysisInputError(
            "protocol",
            f"{protocol or 'unknown'!r}: no sweep steps in the bag or given, and not harmonic/impulse/step",
        )
    return BagAnalysis(Path(bag_dir), series.topic, meta, result, notes)
