"""What the single-magnet ball models share: the common parameters (force law
``k I^2 / (gap + offset)^2``, stops, sensor, converters, substep) and the equilibrium.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np

from maglev_plant.errors import ModelArgumentError, ParameterError
from maglev_plant.models import kernels as kn
from maglev_plant.models.base import FloatArray, PlantEvent, PlantModel
from maglev_plant.params import count, quantity, validate_fields

__all__ = ["BallModel", "BallParameters"]


@dataclass(frozen=True)
class BallParameters:
    """Parameters common to the ball models (SI). Subclasses add the coil and command
    fields and name their command fields in ``_COMMAND_FIELDS``."""

    gravity_m_s2: float = quantity("m/s^2", doc="gravitational acceleration")
    mass_kg: float = quantity("kg", doc="(equivalent) mass of the levitated body")
    force_constant_n_m2_a2: float = quantity("N m^2/A^2", doc="k of F = k I^2 / (gap + offset)^2")
    gap_offset_m: float = quantity("m", "finite", doc="offset of F = k I^2 / (gap + offset)^2")
    setpoint_gap_m: float = quantity("m", doc="nominal levitation gap (default operating point)")
    contact_gap_m: float = quantity("m", "nonnegative", doc="gap at which the body is held at the magnet")
    drop_gap_m: float = quantity("m", doc="gap at which the body rests on the catcher")
    sensor_min_m: float = quantity("m", "finite", doc="lower end of the gap sensor range")
    sensor_max_m: float = quantity("m", "finite", doc="upper end of the gap sensor range")
    adc_bits: int = count(doc="ADC resolution (0: no quantisation)")
    adc_span_m: float = quantity("m", doc="ADC full scale referred to the gap (bipolar, zero-centred)")
    dac_bits: int = count(doc="DAC resolution (0: no quantisation)")
    max_substep_s: float = quantity("s", doc="longest RK4 substep inside a sample")

    # names of (command_min, command_max, dac_span) in the subclass, then its other fields
    _COMMAND_FIELDS: ClassVar[tuple[str, str, str]]
    _SPECIFIC_FIELDS: ClassVar[tuple[str, ...]]

    def __post_init__(self) -> None:
        validate_fields(self)
        self._check_relations()

    def _check_relations(self) -> None:
        if not self.contact_gap_m < self.setpoint_gap_m < self.drop_gap_m:
            raise ParameterError(
                "setpoint_gap_m",
                f"must satisfy contact_gap_m ({self.contact_gap_m}) < setpoint_gap_m "
                f"({self.setpoint_gap_m}) < drop_gap_m ({self.drop_gap_m})",
            )
        if self.contact_gap_m + self.gap_offset_m <= 0.0:
            raise ParameterError(
                "contact_gap_m",
                f"contact_gap_m + gap_offset_m = {self.contact_gap_m + self.gap_offset_m} m must be > 0 "
                "(the force law is singular at gap = -gap_offset_m)",
            )
        if not self.sensor_min_m < self.sensor_max_m:
            raise ParameterError("sensor_max_m", "must be > sensor_min_m")
        lo_name, hi_name, _ = self._COMMAND_FIELDS
        if not getattr(self, lo_name) < getattr(self, hi_name):
            raise ParameterError(hi_name, f"must be > {lo_name}")

    def equilibrium_current_a(self, gap_m: float) -> float:
        """Coil current (A) whose force balances the weight at ``gap_m`` (Inoue eq. 3)."""
        return (gap_m + self.gap_offset_m) * math.sqrt(
            self.mass_kg * self.gravity_m_s2 / self.force_constant_n_m2_a2
        )

    def to_array(self) -> FloatArray:
        """Flat ``float64`` vector: the ``kernels.P_*`` header, then ``_SPECIFIC_FIELDS``
        (choice fields as the index of their value)."""
        cmd_min, cmd_max, dac_span = (getattr(self, name) for name in self._COMMAND_FIELDS)
        header = [
            self.gravity_m_s2, self.mass_kg, self.force_constant_n_m2_a2, self.gap_offset_m,
            self.contact_gap_m, self.drop_gap_m, self.sensor_min_m, self.sensor_max_m,
            self.adc_bits, self.adc_span_m, cmd_min, cmd_max, self.dac_bits, dac_span,
            self.max_substep_s,
        ]
        assert len(header) == kn.N_COMMON
        meta = {f.name: f.metadata for f in fields(self)}
        specific = []
        for name in self._SPECIFIC_FIELDS:
            value = getattr(self, name)
            if meta[name].get("kind") == "choice":
                value = meta[name]["choices"].index(value)
            specific.append(value)
        return np.array(header + specific, dtype=np.float64)


class BallModel(PlantModel):
    """A body below one magnet; state ``[gap_m, velocity_m_s, <coil states>]``."""

    n_channels = 1
    params: BallParameters

    def _gap(self, gap_m: float | None) -> float:
        if gap_m is None:
            return self.params.setpoint_gap_m
        gap = self._scalar(gap_m, "gap_m")
        if not self.params.contact_gap_m < gap < self.params.drop_gap_m:
            raise ModelArgumentError(
                "gap_m",
                f"{gap} m is outside (contact_gap_m, drop_gap_m) = "
                f"({self.params.contact_gap_m}, {self.params.drop_gap_m})",
            )
        return gap

    # -- a fixture (Hata 1998 ch. 5: the body pulled against a celluloid shim) -------------------
    def fixture_parameters(self, params: FloatArray, gap_m: float, travel_m: float) -> FloatArray:
        """``params`` with the magnet-side stop at ``gap_m`` (the shim, instead of ``contact_gap_m``)
        and the floor at ``gap_m + travel_m`` (instead of ``drop_gap_m``): the kernels' own stops
        (``kernels.apply_stops``) then hold the body against the shim while the magnetic force
        exceeds its weight. ``travel_m = 0`` clamps the body at ``gap_m``.

        Raises
        ------
        ParameterError
            ``fixture_gap_m`` not finite or outside ``(contact_gap_m, drop_gap_m]``;
            ``fixture_travel_m`` not finite, negative, or reaching below ``drop_gap_m``.
        """
        p = self.params
        gap, travel = float(gap_m), float(travel_m)
        if not math.isfinite(gap):
            raise ParameterError("fixture_gap_m", f"must be a finite gap in m, not {gap_m!r}")
        if not (math.isfinite(travel) and travel >= 0.0):
            raise ParameterError("fixture_travel_m", f"must be a finite length >= 0 m, not {travel_m!r}")
        if not p.contact_gap_m < gap <= p.drop_gap_m:
            raise ParameterError("fixture_gap_m", f"{gap!r} m must lie in (contact_gap_m, drop_gap_m] = "
                                 f"({p.contact_gap_m!r}, {p.drop_gap_m!r}] m")
        if gap + travel > p.drop_gap_m:
            raise ParameterError("fixture_travel_m", f"the fixture's floor fixture_gap_m + fixture_travel_m = "
                                 f"{gap!r} + {travel!r} = {gap + travel!r} m lies beyond drop_gap_m "
                                 f"({p.drop_gap_m!r} m)")
        out = np.array(params, dtype=np.float64, copy=True)
        out[kn.P_CONTACT] = gap
        out[kn.P_DROP] = gap + travel
        return out

    def seated_state(self, x: FloatArray, gap_m: float) -> FloatArray:
        """``x`` with the body at rest at ``gap_m`` (velocity 0), the coil states unchanged."""
        out = np.array(x, dtype=np.float64, copy=True)
        out[0] = float(gap_m)
        out[1] = 0.0
        return out

    def fixture_event(self, params: FloatArray, x_before: FloatArray, x_after: FloatArray) -> tuple[PlantEvent, str]:
        """FIXTURE_HELD when the body came against the shim during the sample, FIXTURE_RELEASED when it
        left it (whether or not it also reached the floor in that sample), else NONE: landing on or
        leaving the fixture's floor is no event."""
        shim = params[kn.P_CONTACT]
        held_before = kn.stop_status(x_before[0], params) == kn.STATUS_CONTACT
        held_after = kn.stop_status(x_after[0], params) == kn.STATUS_CONTACT
        current = float((self.current_matrix @ x_before)[0])
        if held_after and not held_before:
            return PlantEvent.FIXTURE_HELD, (f"body came against the fixture's shim at {shim * 1e3:.3f} mm "
                                             f"(coil current {current:.6g} A at the sample's start)")
        if held_before and not held_after:
            return PlantEvent.FIXTURE_RELEASED, (
                f"body left the fixture's shim at {shim * 1e3:.3f} mm: the drop-off, coil current "
                f"{current:.6g} A at the sample's start, {float((self.current_matrix @ x_after)[0]):.6g} A at its end")
        return PlantEvent.NONE, ""

    @staticmethod
    def _check_limit(name: str, value: float, lo: float, hi: float, unit: str) -> None:
        if not lo <= value <= hi:
            raise ModelArgumentError("gap_m", f"equilibrium {name} {value:.6g} {unit} outside [{lo}, {hi}]")
