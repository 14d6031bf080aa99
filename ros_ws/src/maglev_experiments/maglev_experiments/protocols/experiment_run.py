"""The ROS-free core of the experiment node: one protocol run, sample by sample.

The experiment's state machine (:mod:`.experiment_session`, which the node forwards to) passes every
new gap sample to :meth:`ExperimentRun.observe` and answers it with :meth:`ExperimentRun.force_values`. Protocol time is
``(index - start_index) / rate_hz``, so a run started at sample 0 sees exactly the inputs of
:func:`maglev_experiments.simulation.runner.run_loop` with the same protocol.

Dwells: every sweep step (and, for a harmonic protocol, one dwell over the second half of its
whole periods) is analysed when its last sample has been seen, with the same function the bag
analysis uses (:func:`~maglev_experiments.analysis.response.analyze_step`), on the same samples
(header stamps in ``[t_measure_ns, t_end_ns)``): a step report published during the run equals
the one computed later from the bag.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from maglev_experiments.analysis.errors import AnalysisInputError
from maglev_experiments.analysis.response import SweepOptions, analyze_step
from maglev_experiments.bags.metadata import SweepStep
from maglev_experiments.protocols import (
    Excitation,
    HarmonicProtocol,
    Protocol,
    ProtocolError,
    SweepProtocol,
    protocol_from_dict,
)
from maglev_experiments.protocols.base import NO_EXCITATION, ParameterChange

#: Feedback amplitude window when the protocol has no forcing frequency, s.
QUIET_WINDOW_S = 0.1


def protocol_from_goal(protocol: str, params_json: str) -> Protocol:
    """The protocol of a RunExperiment goal; ``ProtocolError`` names the bad field.

    ``params_json`` is a JSON object of the protocol's parameters (empty text means ``{}``).
    """
    text = params_json.strip() or "{}"
    try:
        values = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ProtocolError("params_json", f"is not valid JSON: {exc}") from None
    if not isinstance(values, dict):
        raise ProtocolError(
            "params_json", f"must be a JSON object of parameters, not {type(values).__name__}"
        )
    return protocol_from_dict(protocol, values)


def samples_for(duration_s: float, rate_hz: float) -> int:
    """Samples that cover ``duration_s`` of plant time at ``rate_hz`` (the last may pass its end)."""
    return max(1, math.ceil(duration_s * rate_hz - 1e-9))


def first_sample_at(time_s: float, rate_hz: float) -> int:
    """Smallest ``k >= 0`` with ``k * (1 / rate_hz) >= time_s`` (the runner's switching rule)."""
    dt = 1.0 / rate_hz
    k = max(0, math.floor(time_s * rate_hz) - 1)
    while k * dt < time_s:
        k += 1
    return k


@dataclass(frozen=True)
class StepReport:
    """Result of one dwell (sweep step): what ``experiment/sweep_step`` carries.

    ``amplitude_m`` is the maximum over the dwell's whole forcing periods of ``max |gap - ref|`` per
    period; ``period`` the response period in forcing periods (``None``: aperiodic or undecidable);
    ``spectrum_m`` the line amplitudes at ``k w / 2``, ``k = 0, 1, ...``.
    """

    index: int
    step: SweepStep
    amplitude_m: float
    period: int | None
    message: str
    spectrum_m: tuple[float, ...] = ()

    @property
    def half_w_m(self) -> float:
        """Amplitude of the w/2 line, m (0 when not computed)."""
        return self.spectrum_m[1] if len(self.spectrum_m) > 1 else 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON object: the step's ``SweepStep`` fields plus the results."""
        s = self.step
        return {
            "index": self.index,
            "freq_hz": s.freq_hz,
            "direction": s.direction,
            "t_start_ns": s.t_start_ns,
            "t_measure_ns": s.t_measure_ns,
            "t_end_ns": s.t_end_ns,
            "amplitude_m": self.amplitude_m,
            "period": self.period,
            "message": self.message,
            "spectrum_m": list(self.spectrum_m),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> StepReport:
        """Inverse of :meth:`to_dict` (``SweepStep`` validates the times and direction)."""
        return cls(
            int(data["index"]),
            SweepStep.from_dict(data),
            float(data["amplitude_m"]),
            None if data.get("period") is None else int(data["period"]),
            str(data.get("message", "")),
            tuple(float(v) for v in data.get("spectrum_m", ())),
        )


def dwells_of(protocol: Protocol, offset_ns: int) -> list[SweepStep]:
    """The analysed dwells of ``protocol`` in ns from ``offset_ns`` (the stamp at protocol time 0).

    A sweep's steps; for a harmonic protocol one dwell measured over the second half of its
    whole forcing periods; none for the others.
    """
    if isinstance(protocol, SweepProtocol):
        return protocol.sweep_steps(offset_ns)
    if isinstance(protocol, HarmonicProtocol):
        end_s = protocol.total_duration_s
        n_total = math.floor((end_s - protocol.start_s) * protocol.freq_hz + 1e-9)
        t_measure_s = protocol.start_s + (n_total - n_total // 2) / protocol.freq_hz
        if n_total < 2:
            t_measure_s = protocol.start_s
        return [
            SweepStep(
                protocol.freq_hz,
                "up",
                offset_ns + round(protocol.start_s * 1e9),
                offset_ns + round(t_measure_s * 1e9),
                offset_ns + round(end_s * 1e9),
            )
        ]
    return []


def analyze_dwell(
    index: int,
    step: SweepStep,
    stamp_ns: Sequence[int],
    gap_m: Sequence[float],
    reference_gap_m: float | None,
    options: SweepOptions | None = None,
) -> StepReport:
    """Report of one dwell from its measured samples (a dwell too short to analyse gets ``period=None``).

    ``reference_gap_m`` ``None``: deviations from the dwell's mean gap.
    """
    stamps = np.asarray(stamp_ns, dtype=np.int64)
    gaps = np.asarray(gap_m, dtype=float)
    try:
        result = analyze_step(stamps, gaps, step, reference_gap_m, options)
    except AnalysisInputError as exc:
        ref = float(np.mean(gaps)) if reference_gap_m is None and gaps.size else reference_gap_m
        peak = float(np.max(np.abs(gaps - ref))) if gaps.size else float("nan")
        return StepReport(index, step, peak, None, f"not analysed: {exc}")
    spectrum = tuple(line.amplitude_m for line in result.spectrum)
    return StepReport(index, step, result.amplitude_m, result.period.period, result.period.message, spectrum)


@dataclass
class _Window:
    """Running max |gap - ref| over ``length`` samples; ``last_m`` is the previous full window's."""

    length: int = 1
    count: int = 0
    peak_m: float = 0.0
    last_m: float = 0.0


@dataclass
class _Collect:
    """Samples of the dwell being measured."""

    stamps: list[int] = field(default_factory=list)
    gaps: list[float] = field(default_factory=list)


class ExperimentRun:
    """One protocol, started at sample ``start_index``, fed one gap sample at a time.

    Parameters
    ----------
    protocol : Protocol
        The validated protocol.
    rate_hz : float
        Sample rate of the plant, Hz.
    start_index : int
        The sample at protocol time 0.
    reference_gap_m : float or None
        Set point the deviations are taken from, m; ``None``: the first observed gap (feedback) and
        each dwell's mean (analysis).
    n_actuators : int
        Actuator inputs an ``actuator_offset`` applies to.
    options : SweepOptions, optional
        Dwell analysis options (as ``maglev bag analyze``).
    """

    def __init__(
        self,
        protocol: Protocol,
        *,
        rate_hz: float,
        start_index: int,
        reference_gap_m: float | None,
        n_actuators: int = 1,
        options: SweepOptions | None = None,
    ) -> None:
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise ValueError(f"rate_hz: must be a positive finite rate, not {rate_hz!r}")
        if start_index < 0:
            raise ValueError(f"start_index: must be >= 0, not {start_index!r}")
        self.protocol = protocol
        self.rate_hz = float(rate_hz)
        self.dt_s = 1.0 / self.rate_hz
        self.start_index = int(start_index)
        self.reference_gap_m = None if reference_gap_m is None else float(reference_gap_m)
        self.n_actuators = int(n_actuators)
        self.options = options
        protocol.check_rate(self.rate_hz)
        self.n_samples = samples_for(protocol.total_duration_s, self.rate_hz)
        self.end_index = self.start_index + self.n_samples
        #: ``(sample index, change)``: each parameter change at the sample whose held input first has
        #: it (:class:`~maglev_experiments.protocols.base.ParameterChange`), in the protocol's order.
        self.changes: list[tuple[int, ParameterChange]] = []
        for i, change in enumerate(protocol.parameter_changes()):
            index = self.start_index + first_sample_at(change.time_s, self.rate_hz)
            if index >= self.end_index:
                raise ProtocolError(f"parameter_changes[{i}]", f"{change.node} {change.name} at "
                                    f"{change.time_s!r} s is not before the run's end "
                                    f"({protocol.total_duration_s!r} s at {self.rate_hz:g} Hz)")
            self.changes.append((index, change))
        self.dwells: list[SweepStep] = []
        self.reports: list[StepReport] = []
        self.last_index = self.start_index - 1
        self.offset_ns: int | None = None
        self._dwell = 0
        self._collect = _Collect()
        self._window = _Window()
        self._ref = 0.0 if reference_gap_m is None else float(reference_gap_m)

    # -- per sample ---------------------------------------------------------------------------
    def excitation(self, index: int) -> Excitation:
        """The excitation held over sample ``index`` (none outside the run)."""
        if not self.start_index <= index < self.end_index:
            return NO_EXCITATION
        return self.protocol.excitation((index - self.start_index) * self.dt_s, self.dt_s)

    def force_values(self, index: int) -> tuple[float, tuple[float, ...]]:
        """``(force_n, actuator_offset per actuator)`` of sample ``index``, as ExternalForce carries them."""
        exc = self.excitation(index)
        return exc.force_n, ((exc.actuator_offset,) * self.n_actuators if exc.actuator_offset else ())

    def observe(self, index: int, stamp_ns: int, gap_m: float) -> list[StepReport]:
        """Account for gap sample ``index`` (stamp in ns, gap in m); returns the dwells it completed.

        Samples at or before the last one observed (lock-step re-sends) are ignored.
        """
        if index <= self.last_index or index < self.start_index:
            return []
        self.last_index = index
        if self.offset_ns is None:  # stamps are the plant's: protocol time 0 is this sample's stamp
            self.offset_ns = stamp_ns - round((index - self.start_index) * 1e9 / self.rate_hz)
            self.dwells = dwells_of(self.protocol, self.offset_ns)
            self._ref = gap_m if self.reference_gap_m is None else self.reference_gap_m
        w = self._window
        w.peak_m = max(w.peak_m, abs(gap_m - self._ref))
        w.count += 1
        if w.count >= w.length:
            w.last_m, w.peak_m, w.count = w.peak_m, 0.0, 0
            freq = self.freq_hz
            w.length = max(1, round(self.rate_hz / freq if freq > 0 else QUIET_WINDOW_S * self.rate_hz))
        done: list[StepReport] = []
        while self._dwell < len(self.dwells):
            step = self.dwells[self._dwell]
            if stamp_ns >= step.t_end_ns:
                done.append(self._finish_dwell(step))
                continue
            if stamp_ns >= step.t_measure_ns:
                self._collect.stamps.append(stamp_ns)
                self._collect.gaps.append(gap_m)
            break
        return done

    def _finish_dwell(self, step: SweepStep) -> StepReport:
        c = self._collect
        report = analyze_dwell(self._dwell, step, c.stamps, c.gaps, self.reference_gap_m, self.options)
        self.reports.append(report)
        self._collect = _Collect()
        self._dwell += 1
        return report

    # -- state --------------------------------------------------------------------------------
    @property
    def done(self) -> bool:
        """True once the sample after the last forced one has been observed."""
        return self.last_index >= self.end_index

    @property
    def time_s(self) -> float:
        """Protocol time of the last observed sample, s."""
        return max(0, self.last_index - self.start_index) * self.dt_s

    @property
    def progress(self) -> float:
        """Fraction of the run's samples observed, 0..1."""
        return min(1.0, max(0, self.last_index - self.start_index) / self.n_samples)

    @property
    def amplitude_m(self) -> float:
        """max |gap - reference| over the last full forcing period (or ``QUIET_WINDOW_S``), m."""
        return self._window.last_m

    @property
    def sweep_step(self) -> int:
        """Index of the dwell running now; -1 outside dwells."""
        if self._dwell < len(self.dwells) and self.offset_ns is not None:
            step = self.dwells[self._dwell]
            stamp = self.offset_ns + round(self.time_s * 1e9)
            if step.t_start_ns <= stamp < step.t_end_ns:
                return self._dwell
        return -1

    @property
    def phase(self) -> str:
        """``"settle"`` or ``"measure"`` inside a dwell, ``""`` outside."""
        i = self.sweep_step
        if i < 0 or self.offset_ns is None:
            return ""
        stamp = self.offset_ns + round(self.time_s * 1e9)
        return "measure" if stamp >= self.dwells[i].t_measure_ns else "settle"

    @property
    def freq_hz(self) -> float:
        """Forcing frequency at the current protocol time, Hz (0 when none)."""
        return self.protocol.forcing_frequency_hz(self.time_s)

    def metadata_params(self) -> dict[str, Any]:
        """Protocol parameters for the bag metadata: ``describe()`` plus the times and reference used.

        Adds ``setpoint_gap_m`` (the reference), ``start_sample_index``, ``t0_ns`` (stamp at protocol
        time 0, when known), ``event_time_ns`` (impulse/step/set-point: the first event),
        ``target_gap_m`` (set-point: the first new set point), ``t_measure_ns`` (harmonic) and
        ``segments_ns`` (force_law, coil_sine: ``[start_ns, end_ns, gap_m or frequency_hz]`` per
        segment, from :meth:`segments`). The session adds the parameter changes made.
        """
        params = {k: v for k, v in self.protocol.describe().items() if k != "protocol"}
        params.update(
            start_sample_index=self.start_index,
            duration_s=params.get("duration_s") or self.protocol.total_duration_s,
        )
        if self.reference_gap_m is not None:
            params["setpoint_gap_m"] = self.reference_gap_m
        if self.offset_ns is None:
            return params
        params["t0_ns"] = self.offset_ns
        event_s = getattr(self.protocol, "at_s", None)
        setpoints = [c for _, c in self.changes if c.node == "controller" and c.name == "setpoint_gap_m"]
        if setpoints:
            event_s = setpoints[0].time_s
            params["target_gap_m"] = setpoints[0].value
        if event_s is not None:
            params["event_time_ns"] = self.offset_ns + round(event_s * 1e9)
        if isinstance(self.protocol, HarmonicProtocol) and self.dwells:
            params["t_measure_ns"] = self.dwells[0].t_measure_ns
        segments = getattr(self.protocol, "segments", None)
        if segments is not None:  # identification runs: each segment's times as stamps, for a reader
            params["segments_ns"] = [[self.offset_ns + round(seg[0] * 1e9), self.offset_ns + round(seg[1] * 1e9),
                                      *seg[2:]] for seg in segments()]
        return params

    def summary(self) -> dict[str, Any]:
        """JSON-able account of the run so far (the action result's ``summary_json``)."""
        return {
            "protocol": self.protocol.describe(),
            "rate_hz": self.rate_hz,
            "start_sample_index": self.start_index,
            "t0_ns": self.offset_ns,
            "samples": max(0, min(self.last_index, self.end_index) - self.start_index),
            "planned_samples": self.n_samples,
            "reference_gap_m": self.reference_gap_m,
            "steps": [r.to_dict() for r in self.reports],
        }
