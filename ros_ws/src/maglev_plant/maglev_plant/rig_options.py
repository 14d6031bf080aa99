"""The plant node's identification options (Hata 1998 ch. 5) as simulator calls: a fixture, a series
resistor and seeded sensor noise. ROS-free: :class:`~maglev_plant.plant_node.PlantNode` translates its
parameters through here, so their validation and their all-or-nothing application are in one place."""

from __future__ import annotations

import math
from collections.abc import Mapping, Set

from maglev_plant.errors import ParameterError
from maglev_plant.simulator import MeasurementNoise, PlantSimulator

__all__ = ["NOISE_PARAMETERS", "RIG_PARAMETERS", "apply_rig_options", "noise_of"]

#: Parameters that change the rig between two samples (validated and applied by the simulator).
RIG_PARAMETERS = ("fixture_gap_m", "fixture_travel_m", "series_resistor_ohm")
#: MeasurementNoise's fields by the plant parameter that sets them.
NOISE_PARAMETERS = {"gap_noise_m": "gap_m", "current_noise_a": "current_a", "noise_seed": "seed"}


def noise_of(values: Mapping[str, float | int]) -> MeasurementNoise:
    """The sensor noise of the ``NOISE_PARAMETERS`` values (a ParameterError names the node's parameter)."""
    try:
        return MeasurementNoise(**{field: values[name] for name, field in NOISE_PARAMETERS.items()})  # type: ignore[arg-type]
    except ParameterError as exc:
        name = next(name for name, field in NOISE_PARAMETERS.items() if field == exc.field)
        raise ParameterError(name, exc.message) from None


def apply_rig_options(sim: PlantSimulator, values: Mapping[str, float], changed: Set[str]) -> str | None:
    """Set ``sim``'s fixture and series resistor from the ``RIG_PARAMETERS`` ``values``, all or nothing
    (a ParameterError names the parameter; ``sim`` is then unchanged). A set ``fixture_gap_m`` (even to
    its current value: a force-law test seats the body again for its next ramp) engages the fixture
    anew, seating the body on the shim, or removes it (0); so does a set ``fixture_travel_m`` while one
    is engaged. A set ``series_resistor_ohm`` alone leaves the body where it is. Returns what to log
    when the fixture changed, else None."""
    gap_m, travel_m = values["fixture_gap_m"], values["fixture_travel_m"]
    if not (math.isfinite(gap_m) and gap_m >= 0.0):
        raise ParameterError("fixture_gap_m", f"must be a finite gap >= 0 m (0 = no fixture), not {gap_m!r}")
    if not (math.isfinite(travel_m) and travel_m >= 0.0):
        raise ParameterError("fixture_travel_m", f"must be a finite length >= 0 m, not {travel_m!r}")
    engage = "fixture_gap_m" in changed or ("fixture_travel_m" in changed and sim.fixture is not None)
    ohm_before = sim.series_resistance_ohm
    sim.set_series_resistance(values["series_resistor_ohm"])  # (raises before changing anything)
    if not engage:
        return None
    try:
        sim.set_fixture(None if gap_m == 0.0 else gap_m, travel_m)
    except ParameterError:
        sim.set_series_resistance(ohm_before)  # (accepted before: all or nothing)
        raise
    if sim.fixture is None:
        return f"sample {sim.index}: no fixture"
    return (f"sample {sim.index}: fixture engaged: shim at {sim.fixture.gap_m * 1e3:.4g} mm, floor "
            f"{sim.fixture.travel_m * 1e3:.4g} mm below; the body is seated on the shim")
