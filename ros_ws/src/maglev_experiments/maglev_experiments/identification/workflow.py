"""From identification bags to Hata's tables: what ``maglev identify force-law | coil`` compute.

:func:`identify_force_law` cuts every ``force_law`` recording into its shim segments (the protocol
rebuilt from the bag says where they are), finds each drop-off current (:func:`.drop_off_current`),
and fits the ideal law (5.2) weighted by the drop-offs' standard errors, Hata's tangent at the
operating gap, and the appendix-B law, with the choice between them (:func:`.select_force_law`).
:func:`identify_coil` fits the gain and phase of every measured sine of every ``coil_sine``
recording and turns them into L and R (eq. 5.3), L0 and R0 (Table 5.1.5). ROS-free.

The weight ``f = M g`` of the force law is the recorded rig's (its parameter set, named in the bag)
unless given: a real rig's user weighs the body and passes ``mass_kg``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from maglev_experiments.identification._common import plain
from maglev_experiments.identification.coil import (
    CoilParameters,
    SineResponse,
    coil_parameters_from_responses,
    sine_response,
)
from maglev_experiments.identification.drop_off import DropOffOptions, DropOffResult, drop_off_current
from maglev_experiments.identification.errors import IdentificationInputError, RecordingError
from maglev_experiments.identification.force_law import IdealForceLawFit, fit_ideal_force_law
from maglev_experiments.identification.recordings import IdentificationRecording, load_recording
from maglev_experiments.identification.selection import ForceLawSelection, select_force_law
from maglev_experiments.protocols.coil_sine import CoilSineProtocol
from maglev_experiments.protocols.force_law import ForceLawProtocol

__all__ = ["CoilIdentification", "ForceLawIdentification", "RigConstants", "identify_coil", "identify_force_law",
           "rig_constants"]

FORCE_LAW = "force_law"
COIL_SINE = "coil_sine"


@dataclass(frozen=True)
class RigConstants:
    """What the identification takes from the recorded rig rather than the data: the body's mass (kg),
    gravity (m/s^2), the operating gap (m: where Kx, Ki and I are given, Hata's X = 5.00 mm) and the
    gap sensor's quantisation step (m, 0: none); ``source`` says where they came from."""

    mass_kg: float
    gravity_m_s2: float
    operating_gap_m: float
    gap_quantum_m: float
    source: str

    @property
    def weight_n(self) -> float:
        return self.mass_kg * self.gravity_m_s2


def rig_constants(recording: IdentificationRecording, *, mass_kg: float | None = None,
                  gravity_m_s2: float | None = None, operating_gap_m: float | None = None) -> RigConstants:
    """The rig's constants: given ones as they are, the rest from the parameter set the bag names.

    Raises
    ------
    RecordingError
        A constant is not given and the bag's parameter set cannot be loaded here (``mass_kg`` etc.
        are then needed).
    """
    meta = recording.metadata
    params: Any = None
    if mass_kg is None or gravity_m_s2 is None or operating_gap_m is None:
        from maglev_plant.errors import MaglevPlantError
        from maglev_plant.models import load_model

        try:
            params = load_model(meta.model, meta.param_set or None).params
        except (MaglevPlantError, OSError, ValueError, KeyError) as exc:
            missing = "mass_kg" if mass_kg is None else "gravity_m_s2" if gravity_m_s2 is None else "operating_gap_m"
            raise RecordingError(missing, f"not given, and the recorded rig's parameter set "
                                          f"{meta.model}/{meta.param_set} cannot be loaded here: {exc}") from None
    quantum = 0.0
    if params is not None and int(getattr(params, "adc_bits", 0)):
        quantum = float(params.adc_span_m) / 2 ** int(params.adc_bits)
    return RigConstants(
        mass_kg=float(mass_kg if mass_kg is not None else params.mass_kg),
        gravity_m_s2=float(gravity_m_s2 if gravity_m_s2 is not None else params.gravity_m_s2),
        operating_gap_m=float(operating_gap_m if operating_gap_m is not None else params.setpoint_gap_m),
        gap_quantum_m=quantum,
        source="given" if params is None else f"{meta.model}/{meta.param_set or 'default'}",
    )


@dataclass(frozen=True, eq=False)
class ForceLawIdentification:
    """Drop-off currents of every shim segment, the ideal law (line, and Hata's tangent at the
    operating gap) and the appendix-B law with the choice between them (:attr:`selection`)."""

    bags: tuple[Path, ...]
    constants: RigConstants
    drop_offs: tuple[DropOffResult, ...]
    line: IdealForceLawFit
    tangent: IdealForceLawFit | None
    selection: ForceLawSelection | None

    @property
    def success(self) -> bool:
        return self.line.success

    def summary(self) -> dict[str, Any]:
        """The quantities of Table 5.1.1 with ``<name>_ci`` intervals, SI units in the names."""
        fit, op = self.line, self.line.operating_point
        out: dict[str, Any] = {
            "success": fit.success, "message": fit.message, "method": "least-squares line, eq. (5.2)",
            "k_n_m2_a2": fit.k_n_m2_a2, "k_n_m2_a2_ci": list(fit.k_n_m2_a2_ci),
            "x0_m": fit.x0_m, "x0_m_ci": list(fit.x0_m_ci),
            "confidence": fit.confidence, "weight_n": self.constants.weight_n, "mass_kg": self.constants.mass_kg,
            "constants_from": self.constants.source, "rms_residual_a": fit.rms_residual_a,
            "points": [{"shim_gap_m": d.shim_gap_m, "drop_current_a": d.drop_current_a,
                        "drop_current_a_ci": list(d.drop_current_a_ci), "success": d.success, "message": d.message}
                       for d in self.drop_offs],
        }
        if op is not None:
            out.update(operating_gap_m=op.gap_m, current_a=op.current_a, current_a_ci=list(op.current_a_ci),
                       kx_n_per_m=op.kx_n_per_m, kx_n_per_m_ci=list(op.kx_n_per_m_ci),
                       ki_n_per_a=op.ki_n_per_a, ki_n_per_a_ci=list(op.ki_n_per_a_ci))
        if self.tangent is not None:
            out["tangent"] = {"k_n_m2_a2": self.tangent.k_n_m2_a2, "k_n_m2_a2_ci": list(self.tangent.k_n_m2_a2_ci),
                              "x0_m": self.tangent.x0_m, "x0_m_ci": list(self.tangent.x0_m_ci),
                              "success": self.tangent.success, "message": self.tangent.message}
        if self.selection is not None:
            s, b = self.selection, self.selection.appendix_b
            out["appendix_b"] = plain({k: getattr(b, k) for k in b.__dataclass_fields__
                                       if k not in ("gap_m", "current_a", "current_sigma_a", "residuals_a",
                                                    "covariance")})
            out["selection"] = {"preferred": s.preferred, "evidence": s.evidence, "criterion": s.criterion,
                                "delta_aic": s.delta_aic, "delta_bic": s.delta_bic,
                                "b1_ci_contains_zero": s.b1_ci_contains_zero, "message": s.message}
        return out


def _recordings(bags: Sequence[Path | str], protocol: str) -> list[IdentificationRecording]:
    if not bags:
        raise IdentificationInputError("bags", f"need at least one {protocol} bag")
    resolved = [Path(b).resolve() for b in bags]
    twice = next((b for i, b in enumerate(resolved) if b in resolved[:i]), None)
    if twice is not None:  # (its points would count twice, and the intervals shrink for nothing)
        raise IdentificationInputError("bags", f"{twice} is given twice")
    return [load_recording(bag, protocol) for bag in bags]


def identify_force_law(bags: Sequence[Path | str], *, mass_kg: float | None = None,
                       gravity_m_s2: float | None = None, operating_gap_m: float | None = None,
                       gap_noise_m: float | None = None, confidence: float = 0.95) -> ForceLawIdentification:
    """Hata 5.1.1 from ``force_law`` recordings (several bags: their points are pooled, as Hata's ten
    runs of 18 gaps). ``gap_noise_m``: the gap sensor's noise rms, if known (else estimated).

    Raises
    ------
    RecordingError, IdentificationInputError
        A bag is not a force-law recording, or fewer than three segments (at two gaps) gave a drop-off
        current.
    """
    recordings = _recordings(bags, FORCE_LAW)
    constants = rig_constants(recordings[0], mass_kg=mass_kg, gravity_m_s2=gravity_m_s2,
                              operating_gap_m=operating_gap_m)
    options = DropOffOptions(gap_noise_m=gap_noise_m, gap_quantum_m=constants.gap_quantum_m, confidence=confidence)
    drop_offs: list[DropOffResult] = []
    for rec in recordings:
        assert isinstance(rec.protocol, ForceLawProtocol)  # (load_recording checked the name)
        for seg in rec.protocol.segments():
            window = rec.window(seg.start_s + rec.protocol.hold_s, seg.end_s)  # (the clamp opens after hold_s)
            drop_offs.append(drop_off_current(rec.time_s[window], rec.gap_m[window], rec.current_a[window],
                                              seg.shim_gap_m, options=options))
    good = [d for d in drop_offs if d.success]
    if len(good) < 3 or len({d.shim_gap_m for d in good}) < 2:  # (a line with intervals: one dof at least)
        failed = "; ".join(f"{d.shim_gap_m * 1e3:.3f} mm: {d.message}" for d in drop_offs if not d.success)
        raise IdentificationInputError("bags", f"{len(good)} of {len(drop_offs)} shim segments gave a drop-off "
                                               "current; the line (5.2) with its intervals needs 3 or more, at 2 "
                                               f"gaps or more{f' ({failed})' if failed else ''}")
    gap = np.array([d.shim_gap_m for d in good])
    current = np.array([d.drop_current_a for d in good])
    se = np.array([d.drop_current_a_se for d in good])
    sigma = se if np.all(np.isfinite(se) & (se > 0)) else None
    weight, at = constants.weight_n, constants.operating_gap_m
    line = fit_ideal_force_law(gap, current, weight, current_sigma_a=sigma, operating_gap_m=at, confidence=confidence)
    distinct = len(set(gap.tolist()))
    tangent = None
    if distinct >= 3:  # (a tangent of a quadratic needs three gaps)
        tangent = fit_ideal_force_law(gap, current, weight, current_sigma_a=sigma, method="tangent",
                                      operating_gap_m=at, confidence=confidence)
    selection = None
    if distinct >= 4:  # (B.11's three parameters, and one degree of freedom)
        selection = select_force_law(gap, current, weight, current_sigma_a=sigma, confidence=confidence)
    return ForceLawIdentification(tuple(r.bag for r in recordings), constants, tuple(drop_offs), line, tangent,
                                  selection)


@dataclass(frozen=True, eq=False)
class CoilIdentification:
    """Gain and phase at every measured frequency and the coil's L and R from them (eq. 5.3)."""

    bags: tuple[Path, ...]
    series_resistor_ohm: float
    responses: tuple[SineResponse, ...]
    parameters: CoilParameters

    @property
    def success(self) -> bool:
        return self.parameters.success

    def summary(self) -> dict[str, Any]:
        """The quantities of Table 5.1.5 with ``<name>_ci`` intervals, SI units in the names."""
        p = self.parameters
        return {
            "success": p.success, "message": p.message, "series_resistor_ohm": self.series_resistor_ohm,
            "inductance_h": p.inductance_h, "inductance_h_ci": list(p.inductance_h_ci),
            "resistance_ohm": p.resistance_ohm, "resistance_ohm_ci": list(p.resistance_ohm_ci),
            "nominal_below_hz": p.nominal_below_hz, "n_nominal": p.n_nominal, "confidence": p.confidence,
            "inductance_min_h": p.inductance_min_h, "inductance_max_h": p.inductance_max_h,
            "resistance_min_ohm": p.resistance_min_ohm, "resistance_max_ohm": p.resistance_max_ohm,
            "points": [{"frequency_hz": f, "gain": s.gain, "phase_rad": s.phase_rad, "inductance_h": ll,
                        "resistance_ohm": r}
                       for f, s, ll, r in zip(p.frequency_hz.tolist(), [s for s in self.responses if s.success],
                                              p.inductance_per_frequency_h.tolist(),
                                              p.resistance_per_frequency_ohm.tolist(), strict=True)],
        }


def identify_coil(bags: Sequence[Path | str], *, nominal_below_hz: float = 10.0,
                  hold: Literal["none", "half_sample", "zoh_rl"] = "zoh_rl",
                  confidence: float = 0.95) -> CoilIdentification:
    """Hata 5.1.3 from ``coil_sine`` recordings: Vin is the coil voltage asked for, Vout = r i.

    ``hold``: how the sampled drive is read (:func:`.sine_response`); the plant holds each sample's
    voltage over the sample (a zero-order hold), which ``"zoh_rl"`` undoes exactly for an R-L coil.

    Raises
    ------
    RecordingError, IdentificationInputError
        A bag is not a coil recording, the bags used different series resistors, or no sine could be fitted.
    """
    recordings = _recordings(bags, COIL_SINE)
    protocols = [r.protocol for r in recordings]
    assert all(isinstance(p, CoilSineProtocol) for p in protocols)  # (load_recording checked the name)
    resistors = {float(p.series_resistor_ohm) for p in protocols}  # type: ignore[attr-defined]
    if len(resistors) != 1 or not all(math.isfinite(r) and r > 0 for r in resistors):
        raise RecordingError("series_resistor_ohm", f"the recordings used the series resistors {sorted(resistors)} "
                                                    "ohm: one positive resistor for all is needed")
    r_ohm = resistors.pop()
    responses: list[SineResponse] = []
    for rec in recordings:
        assert isinstance(rec.protocol, CoilSineProtocol)
        for seg in rec.protocol.segments():
            window = rec.window(seg.start_s, seg.end_s)
            responses.append(sine_response(rec.time_s[window], rec.voltage_v[window], r_ohm * rec.current_a[window],
                                           seg.frequency_hz, hold=hold))
    parameters = coil_parameters_from_responses(responses, r_ohm, nominal_below_hz, confidence=confidence)
    return CoilIdentification(tuple(r.bag for r in recordings), r_ohm, tuple(responses), parameters)

