"""ROS-free analysis of recorded experiments: response curves, periods, spectra, phase planes, transients."""

from .bag_analysis import (
    AnalyzeOptions,
    BagAnalysis,
    GapSeries,
    SweepAnalysis,
    TransientAnalysis,
    analyze_bag,
    analyze_sweep,
    load_gap,
)
from .errors import AnalysisError, AnalysisInputError
from .period import PeriodOptions, PeriodResult, detect_period
from .periodic import period_maxima, poincare_samples, whole_periods
from .phase import PhasePlane, phase_plane, velocity
from .response import Jump, StepResult, SweepOptions, analyze_step, detect_jumps, hysteresis_bands
from .spectrum import HarmonicLine, half_harmonic_spectrum, harmonic_label
from .transient import TransientMetrics, TransientOptions, transient_metrics

__all__ = [
    "AnalysisError",
    "AnalysisInputError",
    "AnalyzeOptions",
    "BagAnalysis",
    "GapSeries",
    "HarmonicLine",
    "Jump",
    "PeriodOptions",
    "PeriodResult",
    "PhasePlane",
    "StepResult",
    "SweepAnalysis",
    "SweepOptions",
    "TransientAnalysis",
    "TransientMetrics",
    "TransientOptions",
    "analyze_bag",
    "analyze_step",
    "analyze_sweep",
    "detect_jumps",
    "detect_period",
    "half_harmonic_spectrum",
    "harmonic_label",
    "hysteresis_bands",
    "load_gap",
    "period_maxima",
    "phase_plane",
    "poincare_samples",
    "transient_metrics",
    "velocity",
    "whole_periods",
]
